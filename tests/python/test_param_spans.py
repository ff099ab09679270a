"""./satmd analyze LOG.lcm with the controller's parameter changes in the log
(ctrl_param_change, as satmd-ctrl announces them): the run is reported per span between
changes, each with the keys that changed (old -> new), the controller's parameters in
force (its ctrl_status, not the rig's controller.* params: the rig said davbg while the
controller ran passive), the span's RMS and peak, and I1 / I2 only for the span that
covers the whole band. Before the change log (the same log without these reports),
analyze printed the rig's parameters and one set of indices for the whole run."""

import numpy as np
import pytest

from conftest import last_json, run_satmd
from test_frm import FN_HZ, M_KG, sdof_sweep

from satmd_tools.analysis import frm, lcmlog, rundata
import log_writer

BATCH = 40  # samples per rig_truth batch (20 ms at 2000 Hz)


@pytest.fixture(scope="module")
def log(tmp_path_factory):
    f, x, k = sdof_sweep(0.05, dur_s=200.0)
    n = f.size
    cols = {c: np.zeros(n) for c in lcmlog.TRUTH_COLUMNS}
    cols["t_s"] = np.arange(n) / 2000.0
    cols["force_N"], cols["x_m"] = f, x
    cols["xd_mps"] = np.gradient(x, cols["t_s"])
    params = {"primary.mass": M_KG, "primary.freq_hz": FN_HZ, "excitation.kind": "chirp",
              "excitation.f_start": 11.0, "excitation.f_stop": 35.0,
              "excitation.duration_s": 200.0, "controller.law": "davbg",
              "controller.w_per_s": 115.0}
    run = rundata.RunData("sdof-spans", cols, 2000.0, k, FN_HZ, {"params": params}, "synthetic")
    path = str(tmp_path_factory.mktemp("spans") / "spans.lcm")
    b185, b190 = int(185.0 * 2000 / BATCH) - 1, int(190.0 * 2000 / BATCH) - 1
    # the controller (its status: law passive, w 115) changes w at 185 s, law + cmd_on at 190 s
    log_writer.write_run(path, run, batch=BATCH, status={0: (0, 115.0)},
                     changes={b185: [("w_per_s", 115.0, 30.0)],
                              b190: [("law", 0, 3), ("cmd_on_V", 10.0, 8.0)]})
    return path, run


def test_spans_between_the_controllers_changes(log):
    path, run = log
    p = run_satmd("analyze", path, "--json", "--plot", "none", "--band", "0.6", "1.4")
    assert p.returncode == 0, p.stderr
    d = last_json(p.stdout)
    sp = d["param_spans"]
    # each change at the end of the last batch logged before it (the sample before 185 s)
    ms = pytest.approx
    assert [(s["t_from_s"], s["t_to_s"]) for s in sp] == [
        (0.0, ms(185.0, abs=1e-3)), (ms(185.0, abs=1e-3), ms(190.0, abs=1e-3)),
        (ms(190.0, abs=1e-3), ms(200.0, abs=1e-3))]
    assert sp[0]["changed"] == []
    assert [(c["key"], c["old"], c["new"]) for c in sp[1]["changed"]] == [("w_per_s", 115.0, 30.0)]
    assert [(c["key"], c["old"], c["new"]) for c in sp[2]["changed"]] == [
        ("law", "passive", "davbg"), ("cmd_on_V", 10.0, 8.0)]
    assert sp[1]["changed"][0]["sender"] == 1
    # in force: the controller's own values (passive), not the rig's controller.law=davbg
    assert sp[0]["in_force"]["law"] == "passive" and sp[0]["in_force"]["w_per_s"] == 115.0
    assert sp[1]["in_force"]["w_per_s"] == 30.0 and sp[1]["in_force"]["law"] == "passive"
    assert sp[2]["in_force"]["law"] == "davbg" and sp[2]["in_force"]["cmd_on_V"] == 8.0
    assert any("the controller ran law=passive" in w for w in d["warnings"])
    assert any("the whole-run indices mix 3 settings" in w for w in d["warnings"])
    assert d["controller"]["start"]["law"] == "passive" and d["controller"]["changes"] == 3
    # per-span response
    sel = (run["t_s"] >= sp[1]["t_from_s"]) & (run["t_s"] < sp[1]["t_to_s"])
    assert sp[1]["x_rms_m"] == pytest.approx(frm.rms(run["x_m"][sel]), rel=1e-3)
    assert sp[1]["x_peak_m"] == pytest.approx(float(np.max(np.abs(run["x_m"][sel]))), rel=1e-9)
    # the indices only where a span covers the band: the first (the sweep reaches 1.4 f0
    # at 177 s), close to the whole run's
    assert sp[0]["I1"] == pytest.approx(d["I1"], rel=0.03) and sp[0]["I2"] is not None
    assert sp[1]["I1"] is None and "covers" in sp[1]["why"]
    assert sp[2]["I1"] is None


def test_spans_printed(log):
    path, _ = log
    p = run_satmd("analyze", path, "--plot", "none", "--band", "0.6", "1.4")
    assert p.returncode == 0, p.stderr
    assert "parameters in force (the controller's), per span:" in p.stdout
    assert "changed: w_per_s 115 -> 30" in p.stdout
    assert "changed: law passive -> davbg, cmd_on_V 10 -> 8" in p.stdout
