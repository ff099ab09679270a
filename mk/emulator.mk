# Emulator (rig physics): benchmark of full reference sweeps, firmware in the loop.
#   make bench-emu     best-of-5 wall time per model, M steps/s, ratio to the 0.5 s target
#   make emu-reference the thesis models through rig-emu + the index table (tools/satmd_tools/analysis/frm.py)
.PHONY: bench-emu emu-reference
bench-emu: build
	@$(BUILD)/bin/emu-bench 5

emu-reference: build
	@mkdir -p $(OUT)/emu
	@for m in bare ref-op ref-isa ref-dbg ref-vbg davbg fw-davbg; do \
	  $(BUILD)/bin/rig-emu run --model $$m --out $(OUT)/emu/$$m --quiet >/dev/null || exit 1; done
	@$(PY) emulator/tools/index_table.py $(OUT)/emu/{bare,ref-op,ref-isa,ref-dbg,ref-vbg,davbg,fw-davbg}

BENCH_TARGETS += bench-emu
