# SocketCAN: the closed loop over vcan0 inside a VM that boots Debian's own kernel
# (can, can-raw, vcan modules) under qemu TCG, because this machine's kernel has no CAN.
# Kernel and initramfs are cached in .cache/vm/ (the image is rebuilt when a binary changes);
# results land in $(BUILD)/vcan/ (console.log, candump recordings, the runs' npy/json/csv).
.PHONY: test-vcan
test-vcan: build
	SATMD_BUILD=$(abspath $(BUILD)) $(PY) -m pytest -q -s tests/can

TEST_TARGETS += test-vcan
