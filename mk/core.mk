# Firmware core: benchmark figures (host ns per ctl_step, design time).
.PHONY: bench-core
bench-core: build
	@echo "firmware core (bench_core):"
	@$(BUILD)/bin/bench_core
BENCH_TARGETS += bench-core
