# satmd: the front door. `make run` and `make test` do all set-up on a fresh Debian 12.
SHELL := /bin/bash
BUILD ?= build
VENV  := .venv
PY    := $(VENV)/bin/python
OUT   := out
export PYTHONPATH := $(CURDIR)/tools
# Python writes bytecode for what it imports, even where the environment says not to (this
# project's CI sets PYTHONDONTWRITEBYTECODE): each module of the venv and of tools/ is then
# compiled once, by the first process that imports it, not by every process, and nothing is
# compiled that nothing imports. (The set-up compiled all 4 000 modules of site-packages
# ahead: 16 s of CPU and ~9 s on the set-up's critical path; ./satmd does the same.)
unexport PYTHONDONTWRITEBYTECODE
JOBS  ?= $(shell nproc)

# site-packages of the pinned lcm wheel (bin/, include/, lib/, share/java/ live there)
LCM_PREFIX = $(shell $(PY) -c 'import lcm,os;print(os.path.dirname(os.path.dirname(lcm.__file__)))' 2>/dev/null)

# Component fragments add their own targets and append to TEST_TARGETS / BENCH_TARGETS.
TEST_TARGETS :=
BENCH_TARGETS :=
-include mk/*.mk

.PHONY: all bootstrap build run test-unit bench clean
all: build

# SATMD_IN_TEST_LANE: a step of `make test` (mk/test.mk), which built everything first: its
# lanes do not run the set-up and the build again side by side in the same tree
bootstrap:
	@$(if $(SATMD_IN_TEST_LANE),:,scripts/bootstrap.sh)

# a top dir whose CMakeLists.txt appeared after the first configure must re-run cmake (the
# root CMakeLists adds subdirs only if present, so cmake itself does not watch for them)
$(BUILD)/build.ninja: CMakeLists.txt $(wildcard */CMakeLists.txt) $(wildcard tests/*/CMakeLists.txt) | bootstrap
	cmake -S . -B $(BUILD) -G Ninja -DCMAKE_BUILD_TYPE=Release -DSATMD_LCM_PREFIX="$(LCM_PREFIX)" >/dev/null

build: bootstrap $(BUILD)/build.ninja
	@$(if $(SATMD_IN_TEST_LANE),:,cmake --build $(BUILD) -j $(JOBS))
	@$(if $(SATMD_IN_TEST_LANE),:,$(MAKE) --no-print-directory pycache)

# bytecode of tools/ and tests/ in their __pycache__ ahead, on both cores: before make
# test's lanes start, so that their first processes do not each compile the same modules
# of tools/ (the venv's are compiled by their first importer: PYTHONDONTWRITEBYTECODE is
# not passed on, above). A stale file is recompiled (mtime and size checked).
.PHONY: pycache
pycache:
	@$(PY) -m compileall -q -j 0 tools/satmd_tools tests >/dev/null

# RUN_FLAGS= (empty) keeps every model's LCM log out/<model>.lcm and the .npy copies (~450 MB)
RUN_FLAGS ?= --compact
run: build
	./satmd run-all --out $(OUT) --transport lcm $(RUN_FLAGS)

# test_target.py and test_target_store.py are run by their own target (mk/arm.mk:
# test-target, in TEST_TARGETS), not twice; pytest-xdist spreads the rest over PYTEST_JOBS
# processes. `make test` (mk/test.mk) runs this and every TEST_TARGETS entry in lanes.
test-unit: build pycache
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)
	$(PY) -m pytest -q -n $(PYTEST_JOBS) --dist loadgroup tests/python --ignore=tests/python/test_target.py \
	  --ignore=tests/python/test_target_store.py

bench: build $(BENCH_TARGETS)
	$(PY) -m satmd_tools.bench

clean:
	rm -rf $(BUILD) $(OUT)
