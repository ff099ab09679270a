# LCM: the loop over LCM, its monitoring and its tests.
#
#   make spy        lcm-spy with build/satmd-lcmtypes.jar (every SATMD_* channel decodes),
#                   watching a live real-time fw-davbg loop, all inside a private network
#                   namespace; SPY_DEMO=0 for the spy alone, SPY_MODEL=... for another model
#   make test-lcm   tests/lcm: lockstep bit-identity and indices, online tuning in real
#                   time, Java decode of a log, bad input / silent controller (part of make test)
#   make bench-lcm  only the LCM benchmarks (make bench runs them too: satmd_tools/bench/bench_lcm.py
#                   is discovered by satmd_tools.bench)
LCM_JAR   := $(BUILD)/satmd-lcmtypes.jar
SPY_DEMO  ?= 1
SPY_MODEL ?= fw-davbg

.PHONY: spy live test-lcm bench-lcm
spy: build
	SATMD_BUILD=$(CURDIR)/$(BUILD) $(PY) -m satmd_tools.live.lcm_spy --jar $(LCM_JAR) \
	  $(if $(filter 0,$(SPY_DEMO)),--no-demo,--demo $(SPY_MODEL))

# `make live`: ./satmd live (a real-time loop to tune by hand; LIVE_ARGS="--model ... --freq ...")
live: build
	./satmd live $(LIVE_ARGS)

# Serial by default, in one pytest run (the tests marked `alone` last: tests/lcm/conftest.py).
# LCM_PYTEST_JOBS=2: two pytest-xdist workers, one running the tests marked `realtime` one
# after the other, the other the rest beside them; then the `alone` tests by themselves.
# Measured back to back at load 11-13 (08:35-08:44 UTC, the other lanes' work running):
# two workers 276 s wall, 94 s CPU; serial 273 s, 74 s: on a saturated machine the lane is
# CPU-bound and the second worker only adds CPU (earlier, at load 1-3.5: serial 139.9 s,
# two workers 137.3 and 161.3 s, when the groups did not yet take effect)
LCM_PYTEST_JOBS ?= 0
LCM_PYTEST = SATMD_BUILD=$(CURDIR)/$(BUILD) $(PY) -m pytest -q
# (with workers both passes run whatever the first one's outcome; the step fails if either failed)
test-lcm: build
	@rc=0; set -x; \
	if [ "$(LCM_PYTEST_JOBS)" = 0 ]; then $(LCM_PYTEST) tests/lcm || rc=1; else \
	$(LCM_PYTEST) -n $(LCM_PYTEST_JOBS) --dist loadgroup -m 'not alone' tests/lcm || rc=1; \
	$(LCM_PYTEST) -m alone tests/lcm || rc=1; fi; \
	exit $$rc

bench-lcm: build
	SATMD_BUILD=$(CURDIR)/$(BUILD) $(PY) -m satmd_tools.bench --only lcm

TEST_TARGETS += test-lcm
