# Soak: the loop over LCM for an hour of rig time and ten minutes of real time, with faults.
#
#   make soak    phase A: SOAK_SIM_S (default 3600) s of rig time in lockstep, phase B:
#                SOAK_RT_S (default 600) s in real time at 500 Hz; fw-davbg under a
#                band-limited random force, rig-emu and satmd-ctrl on two LCM URLs with
#                the fault relay between them (tools/satmd_tools/soak/soak_relay.py: loss,
#                bursts, duplicates, reordering, NaN, out of range, delays, forged seq
#                jumps, non-LCM datagrams, controller restarts; seeded by SOAK_SEED).
#                Prints RSS start/end/max, the books and every fault class injected vs
#                seen; writes $(SOAK_OUT)/soak.json; fails on any failed check.
#                The short version is tests/lcm/test_soak.py (part of make test-lcm).
SOAK_SIM_S ?= 3600
SOAK_RT_S  ?= 600
SOAK_SEED  ?= 1
SOAK_OUT   ?= out/soak

.PHONY: soak
soak: build
	SATMD_BUILD=$(CURDIR)/$(BUILD) $(PY) -m satmd_tools.soak --sim-s $(SOAK_SIM_S) \
	  --rt-s $(SOAK_RT_S) --seed $(SOAK_SEED) --out $(SOAK_OUT)
