# make test: one set-up step (bootstrap, cmake, and only what the VM and the LCM tests run:
# TEST_EARLY_BUILD), its output as it comes; then every step as soon as what it needs is
# there, the steps side by side on the 2 cores, in lanes:
#
#   lane vm     make test-vcan: the qemu VM (one emulated CPU, ~4 min: the longest step),
#               started right after the set-up, beside everything else
#   lane lcm    make test-lcm: the LCM loop's real-time tests (mostly waiting on the wall
#               clock: ~2.5-3 min for ~1.5 min of CPU; LCM_PYTEST_JOBS=2 for two xdist workers),
#               also right after the set-up, so that their waiting overlaps the CPU-bound
#               steps instead of queueing behind them
#   lane fuzz   make test-sanitize (the clang ASan/UBSan build of its own tree build-fuzz/,
#               which needs only the set-up, then its tests) and make test-fuzz, then the
#               short CPU-bound targets of TEST_LANE_FUZZ_AFTER (test-target, test-docs) once
#               the build has ended
#   lane main   build (the rest of the host build: the unit tests' binaries, the boards, ...),
#               make test-unit (CTest -j, pytest -n PYTEST_JOBS with pytest-xdist), then every
#               other TEST_TARGETS entry in order
# Each step's output is kept in $(BUILD)/test-logs/<step>.log and printed in one block when
# it ends; the end is a table of every step that ran, passed, FAILED or was skipped (a step
# after a failed build), with its wall time and its CPU time (user + system of the step's
# whole process tree, from bash's `times`: independent of how loaded the machine is), the
# sums per lane, and the count line.
# The VM's guest and test-lcm run real-time steps (the VM under a hard timeout,
# tests/can/vcan_run.py, 420 s, + 240 s with its opt-in dashboard step, SATMD_VCAN_DASH=1):
# the CPU-bound steps beside them (TEST_NICE_STEPS: the rest of the build, the sanitizer
# build and its tests, the unit tests, the ARM images, the doc-test) run at nice
# TEST_LANE_NICE (10) so that the VM keeps its core and the LCM loops meet their clock (one
# clean-clone run with every step at the same priority on a loaded machine timed the VM out
# at 420 s).
# A failed step does not stop the other steps or lanes; the exit status is 0 only if every
# step passed. A target added to TEST_TARGETS by a fragment runs in lane main (after the
# build) unless it is listed in TEST_LANE_VM / TEST_LANE_LCM / TEST_LANE_FUZZ /
# TEST_LANE_FUZZ_AFTER.
TEST_LOGS      := $(BUILD)/test-logs
PYTEST_JOBS    ?= $(JOBS)
# what the VM's image (tests/can/vcan_run.py: satmd-ctrl, rig-emu, satmd-logger, the generated
# LCM Python types) and tests/lcm (the same and the types' jar) need from the host build
TEST_EARLY_BUILD := satmd-ctrl rig-emu satmd-logger satmd_lcm_python satmd_lcm_jar
TEST_LANE_VM   := test-vcan
TEST_LANE_LCM  := test-lcm
TEST_LANE_NICE ?= 10
TEST_NICE_STEPS := build test-sanitize test-fuzz test-unit test-target test-docs
TEST_LANE_FUZZ_AFTER := $(filter test-target test-docs,$(TEST_TARGETS))
TEST_LANE_FUZZ := test-sanitize test-fuzz $(TEST_LANE_FUZZ_AFTER)
TEST_LANE_MAIN  = build test-unit $(filter-out $(TEST_LANE_VM) $(TEST_LANE_LCM) $(TEST_LANE_FUZZ) test-unit,$(TEST_TARGETS))
# the steps that need only the set-up; every other one starts after the step `build`
TEST_EARLY_STEPS := $(TEST_LANE_VM) $(TEST_LANE_LCM) test-sanitize test-fuzz build
TEST_STEPS      = $(TEST_LANE_VM) $(TEST_LANE_LCM) $(TEST_LANE_FUZZ) $(TEST_LANE_MAIN)
test_lane_of    = $(if $(filter $(1),$(TEST_LANE_VM)),vm,$(if $(filter $(1),$(TEST_LANE_LCM)),lcm,$(if \
                  $(filter $(1),$(TEST_LANE_FUZZ)),fuzz,main)))

# seconds of CPU in the last line of bash's `times` (children: "1m2.345s 0m6.789s"); `times`
# itself must not run in a pipeline (a forked subshell has no children yet: 0 s)
TEST_CPU_S = awk '{n = 0; for (i = 1; i <= 2; i++) { split($$i, a, /[ms]/); n += a[1] * 60 + a[2] } printf "%d", n + 0.5}'

# one step: its own make, output to its log, then the block and one summary line
# ($(3) = tee: the set-up, whose output is shown as it comes; tee or real: a step that runs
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

# the set-up step: the Debian packages and the lcm wheel (scripts/bootstrap.sh --lcm-first),
# then the rest of the bootstrap (pip, mostly one core) beside cmake and the binaries of
# TEST_EARLY_BUILD (the rest of the build is the step `build`, beside the VM and the LCM tests),
# and the bytecode of tools/ and tests/ (Makefile: pycache), before any lane starts: every
# step's Python processes then load it, and none writes it while the VM's image copies tools/
.PHONY: build-early build-early-bins
build-early:
	@$(if $(SATMD_IN_TEST_LANE),:,scripts/bootstrap.sh --lcm-first)
	+@$(if $(SATMD_IN_TEST_LANE),:,$(MAKE) --no-print-directory -j2 bootstrap build-early-bins)

# (cmake through the rule of $(BUILD)/build.ninja, without waiting for its full bootstrap)
build-early-bins:
	+@$(MAKE) --no-print-directory SATMD_IN_TEST_LANE=1 $(BUILD)/build.ninja
	cmake --build $(BUILD) -j $(JOBS) --target $(TEST_EARLY_BUILD)
	+@$(MAKE) --no-print-directory pycache

# every step is a target test-step-NAME; the order inside a lane and "after the build" are
# its prerequisites, so make -j starts each step as soon as the ones before it have ended.
# A step's recipe always succeeds (its status is in the summary): a failed step does not
# keep the next one of its lane from running. After a failed build the steps that need it
# are listed as skipped.
test_chain = $(if $(word 2,$(1)),$(eval test-step-$(word 2,$(1)): test-step-$(word 1,$(1)))$(call \
             test_chain,$(wordlist 2,$(words $(1)),$(1))))
$(call test_chain,$(TEST_LANE_FUZZ))
$(call test_chain,$(TEST_LANE_MAIN))
$(foreach t,$(filter-out $(TEST_EARLY_STEPS),$(TEST_STEPS)),$(eval test-step-$(t): test-step-build))

# (not .PHONY: make looks up no pattern rule for a phony target; no file of that name is made)
test-step-%:
	+@if [ -e $(TEST_LOGS)/build.failed ] && [ -z "$(filter $*,$(TEST_EARLY_STEPS))" ]; then \
	  { flock 9; echo "==== make $*: skipped (the build FAILED)"; \
	    printf '%-18s %-7s %5d s %6d s  %s\n' $* skipped 0 0 $(call test_lane_of,$*) >>$(TEST_LOGS)/summary; } \
	    9>$(TEST_LOGS)/.lock; \
	else { $(call test_step,$*,$(call test_lane_of,$*),$(if $(filter build,$*),real)); } || :; fi

.PHONY: test test-steps
test-steps: $(addprefix test-step-,$(TEST_STEPS))

test:
	@rm -rf $(TEST_LOGS) && mkdir -p $(TEST_LOGS) && : >$(TEST_LOGS)/summary
	@echo "make test: set-up (bootstrap, cmake, $(TEST_EARLY_BUILD)), then lanes side by side --" \
	  "vm: $(TEST_LANE_VM) | lcm: $(TEST_LANE_LCM) | fuzz: $(TEST_LANE_FUZZ) (after the build: $(TEST_LANE_FUZZ_AFTER))" \
	  "| main: $(TEST_LANE_MAIN)"
	+@T0=$$(date +%s); \
	  if ! { $(call test_step,build-early,setup,tee); }; then \
	    $(test_table); echo "make test: the set-up FAILED, no test ran"; echo "steps: $$p passed, $$n failed"; exit 1; fi; \
	  $(MAKE) --no-print-directory -k -j$(words $(TEST_STEPS)) test-steps; rc=$$?; \
	  $(test_table); \
	  if [ $$rc -ne 0 ] || [ $$n -ne 0 ]; then echo "make test: $$n step(s) FAILED or skipped"; echo "steps: $$p passed, $$n failed"; exit 1; fi; \
	  echo "make test: all $$(wc -l <$(TEST_LOGS)/summary) steps passed"; echo "steps: $$p passed, 0 failed"
