# make test: the set-up and build (one step, its output as it comes), then every test target
# in lanes that run side by side (2 cores).
#
#   lane vm     make test-vcan: the qemu VM (one emulated CPU, ~4 min: the longest step);
#               started first, it runs beside everything else
#   lane fuzz   the clang ASan/UBSan build, then make test-sanitize and make test-fuzz, then
#               the short CPU-bound targets of TEST_LANE_FUZZ_AFTER (test-target, test-docs):
#               the sanitizer build is cheap now (mk/fuzz.mk: line tables, -O1, only what its
#               tests run), so this lane has room for them
#   lane main   make test-unit (CTest -j, pytest -n PYTEST_JOBS with pytest-xdist), then
#               every other TEST_TARGETS entry in order (test-lcm, ...: the LCM loop's
#               real-time tests after the unit tests, not beside them)
# Each step's output is kept in $(BUILD)/test-logs/<step>.log and printed in one block when
# it ends; the end is a table of every step that ran, passed or FAILED, with its wall time
# and its CPU time (user + system of the step's whole process tree, from bash's `times`:
# independent of how loaded the machine is), the sums per lane, and the count line.
# The VM is the longest step and its guest runs real-time steps under a hard timeout
# (tests/can/vcan_run.py, 420 s, + 240 s with its opt-in dashboard step, SATMD_VCAN_DASH=1): the CPU-bound steps beside it (TEST_NICE_STEPS: the
# sanitizer build and its tests, the unit tests, the ARM images, the doc-test) run at nice
# TEST_LANE_NICE (10) so that the VM keeps its core; test-lcm's real-time steps keep their
# priority (one clean-clone run with every step at the same priority on a loaded machine
# timed the VM out at 420 s).
# A failed step does not stop the other steps or lanes (make -k); the exit status is 0 only
# if every step passed. A target added to TEST_TARGETS by a fragment runs in lane main
# unless it is listed in TEST_LANE_VM / TEST_LANE_FUZZ / TEST_LANE_FUZZ_AFTER.
TEST_LOGS      := $(BUILD)/test-logs
PYTEST_JOBS    ?= $(JOBS)
TEST_LANE_VM   := test-vcan
TEST_LANE_NICE ?= 10
TEST_NICE_STEPS := test-sanitize test-fuzz test-unit test-target test-docs
TEST_LANE_FUZZ_AFTER := $(filter test-target test-docs,$(TEST_TARGETS))
TEST_LANE_FUZZ := test-sanitize test-fuzz $(TEST_LANE_FUZZ_AFTER)
TEST_LANE_MAIN  = test-unit $(filter-out $(TEST_LANE_VM) $(TEST_LANE_FUZZ) test-unit,$(TEST_TARGETS))

# seconds of CPU in the last line of bash's `times` (children: "1m2.345s 0m6.789s"); `times`
# itself must not run in a pipeline (a forked subshell has no children yet: 0 s)
TEST_CPU_S = awk '{n = 0; for (i = 1; i <= 2; i++) { split($$i, a, /[ms]/); n += a[1] * 60 + a[2] } printf "%d", n + 0.5}'

# one step: its own make, output to its log, then the block and one summary line
# ($(3) = 1: the set-up and build, whose output is shown as it comes and which runs the
# bootstrap and the build for real, not as the no-ops of a lane)
define test_step
t0=$$SECONDS; \
if ( set -o pipefail; $(if $(filter $(1),$(TEST_NICE_STEPS)),nice -n $(TEST_LANE_NICE)) $(MAKE) --no-print-directory \
       $(if $(3),,SATMD_IN_TEST_LANE=1) $(1) 2>&1 $(if $(3),| tee $(TEST_LOGS)/$(1).log,>$(TEST_LOGS)/$(1).log); \
     rc=$$?; times >$(TEST_LOGS)/$(1).cpu; exit $$rc ); then st=passed; else st=FAILED; fi; \
dt=$$((SECONDS - t0)); cpu=$$(tail -n 1 $(TEST_LOGS)/$(1).cpu | $(TEST_CPU_S)); \
{ flock 9; echo "==== make $(1): $$st in $$dt s, $$cpu s CPU ($(TEST_LOGS)/$(1).log)"; \
  $(if $(3),,cat $(TEST_LOGS)/$(1).log;) \
  printf '%-18s %-7s %5d s %6d s  %s\n' $(1) $$st $$dt $$cpu $(2) >>$(TEST_LOGS)/summary; } \
  9>$(TEST_LOGS)/.lock; \
[ $$st = passed ]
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
n=$$(grep -c ' FAILED ' $(TEST_LOGS)/summary); p=$$(grep -c ' passed ' $(TEST_LOGS)/summary)
endef

.PHONY: test test-lane-vm test-lane-fuzz test-lane-main
test:
	@rm -rf $(TEST_LOGS) && mkdir -p $(TEST_LOGS) && : >$(TEST_LOGS)/summary
	@echo "make test: set-up and build, then lanes side by side -- vm: $(TEST_LANE_VM) | fuzz: $(TEST_LANE_FUZZ) | main: $(TEST_LANE_MAIN)"
	+@T0=$$(date +%s); \
	  if ! { $(call test_step,build,setup,1); }; then \
	    $(test_table); echo "make test: the build FAILED, no test ran"; echo "steps: $$p passed, $$n failed"; exit 1; fi; \
	  $(MAKE) --no-print-directory -k -j3 test-lane-vm test-lane-fuzz test-lane-main; rc=$$?; \
	  $(test_table); \
	  if [ $$rc -ne 0 ] || [ $$n -ne 0 ]; then echo "make test: $$n step(s) FAILED"; echo "steps: $$p passed, $$n failed"; exit 1; fi; \
	  echo "make test: all $$(wc -l <$(TEST_LOGS)/summary) steps passed"; echo "steps: $$p passed, 0 failed"

test-lane-vm:
	+@ok=0; $(foreach t,$(TEST_LANE_VM),{ $(call test_step,$(t),vm); } || ok=1;) exit $$ok

test-lane-fuzz:
	+@ok=0; $(foreach t,$(TEST_LANE_FUZZ),{ $(call test_step,$(t),fuzz); } || ok=1;) exit $$ok

test-lane-main:
	+@ok=0; $(foreach t,$(TEST_LANE_MAIN),{ $(call test_step,$(t),main); } || ok=1;) exit $$ok
