"""The controller's configuration over LCM (`./satmd config`), against a running satmd-ctrl
in a private namespace: every entry of the parameter table written and read back,
out-of-range and unknown writes refused with the reason, staged entries applied only on
reinit, a re-arm refused while nothing is latched (a controller that never ran does not latch),
save -> controller restart -> the same configuration, a corrupted block detected
and the defaults loaded."""

import json
import os
import subprocess
import sys
import textwrap

from conftest import ROOT
from satmd_tools.bus import lcm_netns, lcm_run
from satmd_tools.params import paramtable

SATMD = os.path.join(ROOT, "satmd")


def other_value(p) -> float:
    """A valid value of entry p that differs from its default."""
    if p.type == "enum":
        d = p.values.index(p.default) if isinstance(p.default, str) else int(p.default)
        return float((d + 1) % len(p.values))
    d = float(p.default)
    if p.type in ("u8", "u32"):
        v = d + 1
        return v if p.in_range(v, 500.0) else d - 1
    cands = [d * 1.1 if d else 0.5, d * 0.9, d + 0.25, d + 0.01, d + 1e-3]
    if p.min is not None and p.max is not None:
        cands += [0.5 * (p.min + p.max), p.min + 0.25 * (p.max - p.min), p.max]
    for v in cands:
        if p.in_range(v, 500.0) and v != d:
            return v
    raise AssertionError(f"no other value for {p.key}")


SCRIPT = textwrap.dedent("""
    import json, os, subprocess, sys, tempfile, time
    ctrl, satmd, block, plan = sys.argv[1], sys.argv[2], sys.argv[3], json.loads(sys.argv[4])
    def start():
        p = subprocess.Popen([ctrl, "--mode", "fixed", "--rt", "off", "--config-file", block,
                              "--allow-writes", "1",
                              "--duration", "30"], stderr=ERR)
        time.sleep(0.4)
        return p
    def config(*args):
        p = subprocess.run([satmd, "config", *args, "--json"], capture_output=True, text=True)
        return p.returncode, [json.loads(l) for l in p.stdout.splitlines() if l.strip()], p.stderr
    ERR = tempfile.TemporaryFile(mode="w+")  # a file, not a pipe read only at the end
    out = {}
    c = start()
    out["set"] = config("set", *[f"{k}={v!r}" for k, v in plan.items()])
    out["staged"] = config("get", *plan)
    out["reinit"] = config("reinit")
    time.sleep(0.2)  # no rig: stale, but never run: failsafe_rearm manual does not latch yet
    out["rearm"] = config("rearm")
    out["bad"] = config("set", "cmd_on_V=12", "no_such_key=1", "hp_order=2.5")
    out["save"] = config("save")
    c.terminate(); c.wait()
    c = start()
    out["after_restart"] = config("get", *plan)
    c.terminate(); c.wait()
    with open(block, "r+b") as f:
        f.seek(20); b = f.read(1); f.seek(20); f.write(bytes([b[0] ^ 0x04]))
    c = start()
    out["corrupt"] = config("get", "w_per_s")
    out["load"] = config("load")
    c.terminate(); c.wait()
    ERR.seek(0); out["stderr"] = ERR.read()
    print(json.dumps(out))
""")


def test_every_entry_over_lcm_saved_restarted_and_corrupted(built, tmp_path):
    plan = {p.key: other_value(p) for p in paramtable.params()}
    plan["rate_hz"] = 500.0  # the loop keeps its rate (the timer does not follow a reinit)
    block = str(tmp_path / "ctrl.cfg")
    p = lcm_netns.run([sys.executable, "-c", SCRIPT, lcm_run.satmd_ctrl_path(), SATMD, block,
                       json.dumps(plan)], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-3000:]
    out = json.loads(p.stdout.splitlines()[-1])
    rc, acks, err = out["set"]
    assert rc == 0, err + json.dumps(acks)
    for a in acks:
        want = plan[a["key"]]
        assert abs(a["value"] - want) <= 1e-6 * max(1.0, abs(want)), a
        assert a["result"] == ("ok" if paramtable.param(a["key"]).online else "pending"), a
    assert all(abs(a["value"] - plan[a["key"]]) <= 1e-6 * max(1.0, abs(plan[a["key"]]))
               for a in out["staged"][1])
    assert out["reinit"][0] == 0 and out["reinit"][1][0]["result"] == "ok"
    assert plan["failsafe_rearm"] == 1.0  # manual
    rc, rearm, _ = out["rearm"]  # nothing latched: refused, and said so
    assert rc == 1 and rearm[0]["result"] == "range" and "not latched" in rearm[0]["reason"]
    rc, bad, _ = out["bad"]
    assert rc == 1 and [a["result"] for a in bad] == ["range", "unknown", "range"]
    assert "cmd_on_V=12 outside 0 .. 10" in bad[0]["reason"]
    assert "no_such_key" in bad[1]["reason"]
    assert out["save"][1][0]["result"] == "written"
    rc, again, _ = out["after_restart"]
    assert rc == 0 and again[0]["store_boot"] == "ok"
    for a in again:
        assert abs(a["value"] - plan[a["key"]]) <= 1e-6 * max(1.0, abs(plan[a["key"]])), a
    rc, corrupt, _ = out["corrupt"]
    assert corrupt[0]["store_boot"] == "crc"
    assert corrupt[0]["value"] == float(paramtable.param("w_per_s").default)
    assert out["load"][1][0]["result"] == "store" and "crc" in out["load"][1][0]["reason"]
    assert "stored configuration refused (crc)" in out["stderr"]


DEFAULTS_SCRIPT = textwrap.dedent("""
    import json, subprocess, sys, time
    ctrl, satmd, product = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
    p = subprocess.Popen([ctrl, "--mode", "fixed", "--rt", "off", "--allow-writes", "1",
                          "--duration", "30"] + (["--product"] if product else []),
                         stderr=subprocess.PIPE, text=True)
    time.sleep(0.4)
    def config(*args):
        r = subprocess.run([satmd, "config", *args, "--json"], capture_output=True, text=True)
        return r.returncode, [json.loads(l) for l in r.stdout.splitlines() if l.strip()]
    out = {"set": config("set", "hp_order=2"), "defaults": config("defaults"),
           "get": config("get", "law", "hp_order", "relvel_src")}
    p.terminate(); p.wait()
    print(json.dumps(out))
""")


def test_defaults_stage_the_product_under_product(built):
    """DEFAULTS stages what the controller stands for: the product configuration under
    --product (as on a board), the table's defaults otherwise."""
    def staged(product):
        p = lcm_netns.run([sys.executable, "-c", DEFAULTS_SCRIPT, lcm_run.satmd_ctrl_path(), SATMD,
                           "1" if product else "0"], capture_output=True, text=True, timeout=60)
        assert p.returncode == 0, p.stderr[-3000:]
        out = json.loads(p.stdout.splitlines()[-1])
        assert out["set"][0] == 0 and out["defaults"][1][0]["result"] == "pending", out
        return {a["key"]: a["value"] for a in out["get"][1]}
    prod = staged(True)
    table = staged(False)
    # product: automatic law (4), 4th-order high-pass, accelerometer relative velocity (1)
    assert prod == {"law": 4.0, "hp_order": 4.0, "relvel_src": 1.0}, prod
    assert table == {"law": 3.0, "hp_order": 3.0, "relvel_src": 0.0}, table
