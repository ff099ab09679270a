"""The board runs the product configuration by default, the same as the product model: one
definition (ctl_config_product, firmware/core/src/ctl_product.c) that the boards' main() calls,
satmd-ctrl --product starts from and the emulator's fw-auto model takes its controller keys
from. Field by field: the model's controller configuration (rig-emu ctl-config) equals the
product's (satmd-ctrl --product --print-config). The board's own answers equal
satmd-ctrl --product's bit for bit in test_target.py (HIL replay)."""

import os
import re
import subprocess

from conftest import ROOT

from satmd_tools import binaries
from satmd_tools.bus import lcm_run


def lines(cmd):
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=30).stdout
    return [ln for ln in out.splitlines() if ln and not ln.startswith("#")]


def test_product_model_equals_the_product_configuration(rig_emu):
    model = lines([binaries.rig_emu_path(), "ctl-config", "--model", "fw-auto"])
    product = lines([lcm_run.satmd_ctrl_path(), "--product", "--print-config"])
    assert len(model) == len(product) > 40
    diff = [(a, b) for a, b in zip(model, product) if a != b]
    assert diff == [], diff
    assert "law=auto" in product and "failsafe_rearm=manual" in product


def test_table_defaults_are_not_the_product():
    # satmd-ctrl without --product keeps the neutral defaults (the other models build on them)
    default = lines([lcm_run.satmd_ctrl_path(), "--print-config"])
    assert "law=davbg" in default and "failsafe_rearm=auto" in default


def _body(src, head):
    body = src[src.index(head):]
    return body[: body.index("\n}\n")]


def test_every_board_main_starts_from_the_product():
    # the template's main() runs the product; a Cortex-M board's main() boots through
    # port_cm_boot_config, which runs a valid stored block or else the product (what a board
    # with an empty store runs is checked in qemu: tests/python/test_target_store.py)
    tmpl = _body(open(os.path.join(ROOT, "firmware/port/template/port_template.c")).read(),
                 "int main(void)")
    assert re.search(r"ctl_config_product\(&cfg\)", tmpl)
    cm = open(os.path.join(ROOT, "firmware/port/cortexm/port_cortexm.c")).read()
    assert re.search(r"port_cm_boot_config\(&app, &cfg\)", _body(cm, "int main(void)"))
    boot = _body(open(os.path.join(ROOT, "firmware/port/cortexm/port_cortexm_cfg.c")).read(),
                 "ctl_status_t port_cm_boot_config(")
    assert re.search(r"if \(st != CTL_STORE_OK\) \{\s*ctl_config_product\(cfg\);", boot)
    for body in (tmpl, _body(cm, "int main(void)"), boot):
        assert "ctl_config_default" not in body
