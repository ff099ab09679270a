# make test: the set-up, then every step as soon as what it needs is there, the steps side by
# side on the 2 cores, in lanes:
#
#   set-up      configure: the Debian packages, a .venv with the pinned uv and lcm
#               (scripts/bootstrap.sh --lcm-first) and cmake of build/ (all the C/C++ build
#               needs), its output as it comes, before anything else; then build-early, also
#               shown as it runs: the rest of the venv (bootstrap.sh) beside only what the VM and
#               the LCM tests run (TEST_EARLY_BUILD) and the bytecode of tools/ and tests/
#   lane vm     make test-vcan: the qemu VM (one emulated CPU, ~3 min), after build-early
#   lane lcm    make test-lcm: the LCM loop's real-time tests (mostly waiting on the wall
#               clock: ~3 min for ~1.2 min of CPU), after build-early, so that their waiting
#               overlaps the CPU-bound steps instead of queueing behind them
#   lane fuzz   fuzz-build (the clang ASan/UBSan tree build-fuzz/, ~130 s of CPU: it needs only
#               cmake, so it starts right after configure, beside build-early, and takes the
#               CPU build-early leaves), then make test-sanitize and make test-fuzz
#   lane main   build (the rest of the host build: the unit tests' binaries, the boards, ...)
#               and make test-unit (CTest -j, pytest -n PYTEST_JOBS with pytest-xdist)
#   the pool    TEST_POOL: test-docs, test-target and every other TEST_TARGETS entry, longest
#               first: each lane, once its own steps and the build have ended, takes the next
#               one left, so that the lanes end together whatever each step costs this time
# Each step's output is kept in $(BUILD)/test-logs/<step>.log and printed in one block when
# it ends; the end is a table of every step that ran, passed, FAILED or was skipped (a step
# whose prerequisite step did not pass: TEST_NEEDS), with its wall time and its CPU time
# (user + system of the step's whole process tree, from bash's `times`: independent of how
# loaded the machine is), the sums per lane, and the count line.
# The VM's guest and test-lcm run real-time steps (the VM under a hard timeout,
# tests/can/vcan_run.py, 420 s, + 240 s with its opt-in dashboard step, SATMD_VCAN_DASH=1):
# every other step after configure but build-early (TEST_NICE_STEPS: the builds, the
# sanitizer's tests, the unit tests, the ARM images, the doc-test, ...) runs at nice
# TEST_LANE_NICE (10) so that the VM keeps its core and the LCM loops meet their clock (one
# clean-clone run with every step at the same priority on a loaded machine timed the VM out
# at 420 s), and fuzz-build takes only the CPU that build-early leaves.
# A failed step does not stop the other steps or lanes (a failed configure stops all: no
# test can run); the exit status is 0 only if every step passed.
TEST_LOGS      := $(BUILD)/test-logs
PYTEST_JOBS    ?= $(JOBS)
# what the VM's image (tests/can/vcan_run.py: satmd-ctrl, rig-emu, satmd-logger, the generated
# LCM Python types) and tests/lcm (the same, the types' jar and the stall probe) need from the host build
TEST_EARLY_BUILD := satmd-ctrl rig-emu satmd-logger satmd-stall-probe satmd_lcm_python satmd_lcm_jar
TEST_LANE_VM   := test-vcan
TEST_LANE_LCM  := test-lcm
TEST_LANE_FUZZ := fuzz-build test-sanitize test-fuzz
TEST_LANE_MAIN := build test-unit
TEST_LANES     := vm lcm fuzz main
# longest first (the doc-test ~70 s, test-target ~20 s on a loaded machine), then the rest
TEST_POOL       = $(filter test-docs,$(TEST_TARGETS)) $(filter test-target,$(TEST_TARGETS)) \
                  $(filter-out $(TEST_LANE_VM) $(TEST_LANE_LCM) $(TEST_LANE_FUZZ) $(TEST_LANE_MAIN) \
                  test-docs test-target,$(TEST_TARGETS))
TEST_STEPS      = build-early $(TEST_LANE_VM) $(TEST_LANE_LCM) $(TEST_LANE_FUZZ) $(TEST_LANE_MAIN) $(TEST_POOL)
TEST_LANE_NICE ?= 10
TEST_NICE_STEPS = $(filter-out build-early $(TEST_LANE_VM) $(TEST_LANE_LCM),$(TEST_STEPS))
# the steps a step needs (it is skipped if one of them did not pass): the VM, the LCM tests and
# the rest of the build need build-early; the sanitizer's tests the full venv too; every
# other step the build
TEST_NEEDS      = $(if $(filter build-early fuzz-build,$(1)),,$(if $(filter $(TEST_LANE_VM) $(TEST_LANE_LCM) \
                  build,$(1)),build-early,$(if $(filter test-sanitize test-fuzz,$(1)),build-early fuzz-build,build)))
test_lane_of    = $(if $(filter $(1),build-early),setup,$(if $(filter $(1),$(TEST_LANE_VM)),vm,$(if \
                  $(filter $(1),$(TEST_LANE_LCM)),lcm,$(if $(filter $(1),$(TEST_LANE_FUZZ)),fuzz,main))))

# seconds of CPU in the last line of bash's `times` (children: "1m2.345s 0m6.789s"); `times`
# itself must not run in a pipeline (a forked subshell has no children yet: 0 s)
TEST_CPU_S = awk '{n = 0; for (i = 1; i <= 2; i++) { split($$i, a, /[ms]/); n += a[1] * 60 + a[2] } printf "%d", n + 0.5}'

# one step: its own make, output to its log, then the block and one summary line
# ($(3) = tee: a set-up step, whose output is shown as it comes; tee or real: a step that runs
# the bootstrap and the build for real, not as the no-ops of a lane)
define test_step
t0=$$SECONDS; \
if ( set -o pipefail; $(if $(filter $(1),$(TEST_NICE_STEPS)),nice -n $(TEST_LANE_NICE)) $(MAKE) --no-print-directory \
       $(if $(3),,SATMD_IN_TEST_LANE=1) $(1) 2>&1 $(if $(filter tee,$(3)),| tee $(TEST_LOGS)/$(1).log,>$(TEST_LOGS)/$(1).log); \
     rc=$$?; times >$(TEST_LOGS)/$(1).cpu; exit $$rc ); then st=passed; else st=FAILED; fi; \
dt=$$((SECONDS - t0)); cpu=$$(tail -n 1 $(TEST_LOGS)/$(1).cpu | $(TEST_CPU_S)); \
{ flock 9; echo "==== make $(1): $$st in $$dt s, $$cpu s CPU ($(TEST_LOGS)/$(1).log)"; \
  $(if $(filter tee,$(3)),,cat $(TEST_LOGS)/$(1).log;) \
  printf '%-18s %-7s %5d s %6d s  %s\n' $(1) $$st $$dt $$cpu $(2) >>$(TEST_LOGS)/summary; } \
  9>$(TEST_LOGS)/.lock; \
[ $$st = passed ] || : >$(TEST_LOGS)/$(1).failed; [ $$st = passed ]
endef

# a step, or its line "skipped (S did not pass)" if a step S it needs did not pass
# ($(1) the step, $(2) its lane)
define test_run
need=; for s in $(call TEST_NEEDS,$(1)); do [ -e $(TEST_LOGS)/$$s.failed ] && { need=$$s; break; }; done; \
if [ -n "$$need" ]; then \
  { flock 9; echo "==== make $(1): skipped ($$need did not pass)"; \
    printf '%-18s %-7s %5d s %6d s  %s\n' $(1) skipped 0 0 $(2) >>$(TEST_LOGS)/summary; } 9>$(TEST_LOGS)/.lock; \
  : >$(TEST_LOGS)/$(1).failed; \
else { $(call test_step,$(1),$(2),$(if $(filter build-early,$(1)),tee,$(if $(filter build,$(1)),real))); } || :; fi
endef

# the table: one line per step (set-up first, then by lane), the sums per lane, the counts
define test_table
echo "==== make test: every step ($$(( $$(date +%s) - T0 )) s wall)"; \
printf '%-18s %-7s %7s %8s  %s\n' step status wall cpu lane; \
{ grep ' setup$$' $(TEST_LOGS)/summary; grep -v ' setup$$' $(TEST_LOGS)/summary | sort -s -k7,7; } \
  >$(TEST_LOGS)/table; cat $(TEST_LOGS)/table; \
awk '{w[$$7] += $$3; c[$$7] += $$5; if (!($$7 in o)) { o[$$7] = ++k; l[k] = $$7 } t += $$5} \
  END {s = "lanes (wall and CPU of their steps):"; for (i = 1; i <= k; i++) \
  s = s sprintf(" %s %d s / %d s CPU%s", l[i], w[l[i]], c[l[i]], i < k ? ";" : ""); print s; \
  printf "CPU of every step: %d s (%d s on 2 cores at best)\n", t, t / 2}' $(TEST_LOGS)/table; \
n=$$(grep -c -e ' FAILED ' -e ' skipped ' $(TEST_LOGS)/summary); p=$$(grep -c ' passed ' $(TEST_LOGS)/summary)
endef

# the set-up: configure (the Debian packages, the venv's uv and lcm wheel: scripts/bootstrap.sh
# --lcm-first; cmake of build/), then build-early: the rest of the venv (bootstrap.sh: uv, the
# bytecode of site-packages, mostly both cores) beside the binaries of TEST_EARLY_BUILD (the rest
# of the build is the step `build`, beside the VM and the LCM tests) and the bytecode of tools/
# and tests/ (Makefile: pycache), before the VM and the LCM tests start: every step's Python
# processes then load it, and none writes it while the VM's image copies tools/.
# `make build-early` is the whole set-up.
.PHONY: configure build-early build-early-bins
configure:
	@$(if $(SATMD_IN_TEST_LANE),:,scripts/bootstrap.sh --lcm-first)
	+@$(if $(SATMD_IN_TEST_LANE),:,$(MAKE) --no-print-directory SATMD_IN_TEST_LANE=1 $(BUILD)/build.ninja)

build-early: configure
	+@$(if $(SATMD_IN_TEST_LANE),:,$(MAKE) --no-print-directory -j2 bootstrap build-early-bins)

# (cmake through the rule of $(BUILD)/build.ninja, without waiting for its full bootstrap)
build-early-bins:
	+@$(MAKE) --no-print-directory SATMD_IN_TEST_LANE=1 $(BUILD)/build.ninja
	cmake --build $(BUILD) -j $(JOBS) --target $(TEST_EARLY_BUILD)
	+@$(MAKE) --no-print-directory pycache

# every step of a lane is a target test-step-NAME; the order inside a lane and what a step
# needs are its prerequisites, so make -j starts each step as soon as the ones before it have
# ended. Each lane then has a taker test-pool-LANE that starts once the lane's steps and the
# build have ended and runs the pool's steps (test-run-NAME: no prerequisites), taking the
# first one left from $(TEST_LOGS)/pool under a lock, until none is left.
# A step's recipe always succeeds (its status is in the summary): a failed step does not
# keep the next one of its lane from running; a step that needs one that did not pass is
# listed as skipped.
test_chain = $(if $(word 2,$(1)),$(eval test-step-$(word 2,$(1)): test-step-$(word 1,$(1)))$(call \
             test_chain,$(wordlist 2,$(words $(1)),$(1))))
$(call test_chain,$(TEST_LANE_FUZZ))
$(call test_chain,$(TEST_LANE_MAIN))
$(foreach t,$(filter-out $(TEST_POOL),$(TEST_STEPS)),$(foreach n,$(call TEST_NEEDS,$(t)),$(eval test-step-$(t): test-step-$(n))))
test_lane_steps = $(TEST_LANE_$(shell echo $(1) | tr a-z A-Z))
$(foreach l,$(TEST_LANES),$(eval test-pool-$(l): test-step-$(lastword $(call test_lane_steps,$(l))) test-step-build))

# (not .PHONY: make looks up no pattern rule for a phony target; no file of that name is made)
test-step-%:
	+@$(call test_run,$*,$(call test_lane_of,$*))

test-run-%:
	+@$(call test_run,$*,$(TEST_STEP_LANE))

test-pool-%:
	+@while n=$$({ flock 9; n=$$(head -n 1 $(TEST_LOGS)/pool); [ -z "$$n" ] || sed -i 1d $(TEST_LOGS)/pool; \
	         echo "$$n"; } 9>$(TEST_LOGS)/.pool-lock); [ -n "$$n" ]; do \
	  $(MAKE) --no-print-directory TEST_STEP_LANE=$* test-run-$$n; done

.PHONY: test test-steps
test-steps: $(addprefix test-step-,$(filter-out $(TEST_POOL),$(TEST_STEPS))) $(addprefix test-pool-,$(TEST_LANES))

test:
	@rm -rf $(TEST_LOGS) && mkdir -p $(TEST_LOGS) && : >$(TEST_LOGS)/summary && printf '%s\n' $(TEST_POOL) >$(TEST_LOGS)/pool
	@echo "make test: set-up (configure: bootstrap, cmake; build-early: the venv, $(TEST_EARLY_BUILD)), then lanes" \
	  "side by side -- vm: $(TEST_LANE_VM) | lcm: $(TEST_LANE_LCM) | fuzz: $(TEST_LANE_FUZZ) (from configure on)" \
	  "| main: $(TEST_LANE_MAIN) | then, each in the first lane free after the build: $(TEST_POOL)"
	+@T0=$$(date +%s); \
	  if ! { $(call test_step,configure,setup,tee); }; then \
	    $(test_table); echo "make test: the set-up FAILED, no test ran"; echo "steps: $$p passed, $$n failed"; exit 1; fi; \
	  $(MAKE) --no-print-directory -k -j$(words $(TEST_STEPS) $(TEST_LANES)) test-steps; rc=$$?; \
	  $(test_table); \
	  if [ $$rc -ne 0 ] || [ $$n -ne 0 ]; then echo "make test: $$n step(s) FAILED or skipped"; echo "steps: $$p passed, $$n failed"; exit 1; fi; \
	  echo "make test: all $$(wc -l <$(TEST_LOGS)/summary) steps passed"; echo "steps: $$p passed, 0 failed"
