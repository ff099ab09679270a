"""Study files: every bad input is one error naming file:line, the key, the value and what
is allowed; grid axes and their product; Monte Carlo draws are seeded."""

import math

import numpy as np
import pytest

from satmd_tools.study import SpecError, spaces
from satmd_tools.study import spec as S

HEAD = '''[study]
name = "t"
model = "fw-davbg"
kind = "{kind}"
[set]
"excitation.duration_s" = 20
'''


def _text(kind, body, head=HEAD):
    return head.format(kind=kind) + body


# (case, study text, line of the error, words the message must hold)
BAD = [
    ("unknown key in a table", _text("grid", '[grid]\n"tmd.beta" = [0.8]\nfoo = 3\n'), 9,
     ["foo", "unknown rig-emu key", "satmd params"]),
    ("unknown [study] key", HEAD.replace('name = "t"', 'nmae = "t"').format(kind="grid")
     + '[grid]\n"tmd.beta" = [0.8]\n', 2, ["nmae", "name, model, kind"]),
    ("misspelt rig-emu key", _text("grid", '[grid]\n"tmd.betta" = [0.8]\n'), 8,
     ["tmd.betta", "did you mean tmd.beta"]),
    ("bare dotted key in [set]", _text("grid", 'tmd.zetta = 1\n[grid]\n"tmd.beta" = [0.8]\n'),
     7, ["tmd.zetta"]),
    ("value out of the key's range", HEAD.replace("= 20", "= -1").format(kind="grid")
     + '[grid]\n"tmd.beta" = [0.8]\n', 6, ["excitation.duration_s", "-1", "0.001 <= value"]),
    ("linspace with two numbers", _text("grid", '[grid]\n"tmd.beta" = { linspace = [0.8, 0.9] }\n'),
     8, ["linspace", "three numbers", "[a, b, n]"]),
    ("linspace n < 2", _text("grid", '[grid]\n"tmd.beta" = { linspace = [0.8, 0.9, 1] }\n'), 8,
     ["n >= 2", "got 1"]),
    ("range step of the wrong sign",
     _text("grid", '[grid]\n"tmd.beta" = { range = [0.8, 0.9, -0.1] }\n'), 8, ["step -0.1"]),
    ("unknown axis form", _text("grid", '[grid]\n"tmd.beta" = { linspan = [0.8, 0.9, 3] }\n'), 8,
     ["not an axis", "logspace"]),
    ("logspace given values, not decades",
     _text("grid", '[grid]\n"controller.w_per_s" = { logspace = [10, 1000, 3] }\n'), 8,
     ["exponents (decades)", "10 .. 1000"]),
    ("logspace leaving the key's range",
     _text("grid", '[grid]\n"controller.w_per_s" = { logspace = [1, 7, 3] }\n'), 8,
     ["1e+07", "out of range", "1e+06"]),
    ("grid value out of range", _text("grid", '[grid]\n"tmd.beta" = { linspace = [0.8, 1.6, 3] }\n'),
     8, ["1.6", "0.5 <= value <= 1.5"]),
    ("unknown distribution", _text("montecarlo", '[montecarlo]\nruns = 3\n[montecarlo.vary]\n'
                                   '"damper.f_max" = { tol = 0.2, dist = "gauss" }\n'), 10,
     ["gauss", "unknown distribution", '"uniform", "normal"']),
    ("tol outside 0..1", _text("montecarlo", '[montecarlo]\nruns = 3\n[montecarlo.vary]\n'
                               '"damper.f_max" = { tol = 1.5 }\n'), 10, ["1.5", "0 < tol <= 1"]),
    ("percentage tolerance over 100 %", _text("montecarlo", '[montecarlo]\nruns = 3\n'
                                              '[montecarlo.vary]\n"damper.f_max" = "±150 %"\n'),
     10, ["150 %", "outside 0..1"]),
    ("seed on a real key", _text("montecarlo", '[montecarlo]\nruns = 3\n[montecarlo.vary]\n'
                                 '"damper.f_max" = { dist = "seed" }\n'), 10, ["integer key"]),
    ("unknown index name", HEAD.replace("kind = ", 'indices = ["I1", "I3"]\nkind = ').format(kind="grid")
     + '[grid]\n"tmd.beta" = [0.8]\n', 4, ["I3", "unknown index", "I2"]),
    ("unknown method", _text("optimise", '[optimise]\nmethod = "bfgs"\nstart = { "tmd.beta" = 0.85 }'
                             '\nbounds = { "tmd.beta" = [0.7, 1.0] }\n'), 8,
     ["bfgs", '"nelder-mead", "cma-es"']),
    ("unknown objective index", _text("optimise", '[optimise]\nstart = { "tmd.beta" = 0.85 }\n'
                                      'bounds = { "tmd.beta" = [0.7, 1.0] }\n'
                                      'objective = { I1 = 1, I7 = 2 }\n'), 10, ["I7"]),
    ("start outside its bounds", _text("optimise", '[optimise]\nstart = { "tmd.beta" = 0.65 }\n'
                                       'bounds = { "tmd.beta" = [0.7, 1.0] }\n'), 8,
     ["0.65", "0.7 <= start <= 1"]),
    ("a start key without bounds",
     _text("optimise", '[optimise]\nstart = { "tmd.beta" = 0.85, "controller.w_per_s" = 15 }\n'
                       'bounds = { "tmd.beta" = [0.7, 1.0] }\n'), 9, ["controller.w_per_s"]),
    ("max_evals 0", _text("optimise", '[optimise]\nstart = { "tmd.beta" = 0.85 }\nbounds = '
                          '{ "tmd.beta" = [0.7, 1.0] }\nmax_evals = 0\n'), 10, ["max_evals", ">= 1"]),
    ("unknown model", HEAD.replace("fw-davbg", "fw-xx").format(kind="grid"), 3,
     ["fw-xx", "fw-davbg"]),
    ("unknown kind", HEAD.format(kind="sweep"), 4, ["sweep", '"grid", "optimise"']),
    ("unknown table", _text("grid", '[grid]\n"tmd.beta" = [0.8]\n[extra]\na = 1\n'), 9,
     ["[extra]", "[montecarlo]"]),
    ("a key both fixed and varied", _text("grid", '"tmd.beta" = 0.9\n[grid]\n"tmd.beta" = [0.8]\n'),
     7, ["also varied"]),
    ("TOML syntax", _text("grid", "[grid\n"), 7, ["not valid TOML"]),
]


@pytest.mark.parametrize("case,text,line,words", BAD, ids=[b[0] for b in BAD])
def test_bad_study_files_name_the_line(rig_emu, case, text, line, words):
    with pytest.raises(SpecError) as ei:
        S.parse_text(text, "bad.toml")
    msg = str(ei.value)
    assert msg.startswith(f"bad.toml:{line}: "), msg
    assert ei.value.line == line
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_a_dict_works_and_its_errors_name_the_key(rig_emu):
    d = {"study": {"name": "d", "model": "fw-davbg", "kind": "grid"},
         "grid": {"tmd.beta": {"linspace": [0.8, 0.9, 3]}}}
    assert S.load(d).grid == {"tmd.beta": [0.8, 0.85, 0.9]}
    d["grid"]["tmd.beta"] = {"linspace": [0.8, 0.9, 1]}
    with pytest.raises(SpecError, match=r'^<dict>: \[grid\] "tmd.beta" = .*n >= 2'):
        S.load(d)


def test_axes():
    assert spaces.axis_values({"linspace": [0.8, 0.95, 4]}) == pytest.approx([0.8, 0.85, 0.9, 0.95])
    assert spaces.axis_values({"logspace": [1, 3, 3]}) == [10.0, 100.0, 1000.0]
    assert spaces.axis_values({"logspace": [0, 1, 5]})[1] == pytest.approx(10 ** 0.25)
    # stop included when on the step; the float noise of start + i*step is gone
    assert spaces.axis_values({"range": [0, 1, 0.1]}) == [round(0.1 * i, 10) for i in range(11)]
    assert spaces.axis_values({"range": [10, 0, -5]}) == [10.0, 5.0, 0.0]
    assert spaces.axis_values({"range": [0, 1, 0.3]}) == [0.0, 0.3, 0.6, 0.9]
    assert spaces.axis_values({"list": [0, 5, "x"]}) == [0.0, 5.0, "x"]
    assert spaces.axis_values([3, 1]) == [3.0, 1.0]


def test_grid_product_in_key_order(rig_emu):
    spec = S.parse_text(_text("grid", '[grid]\n"tmd.beta" = { linspace = [0.8, 0.9, 3] }\n'
                                      'controller.w_per_s = [0, 15]\n'
                                      '"damper.f_max" = { range = [100, 120, 20] }\n'), "g.toml")
    assert list(spec.grid) == ["tmd.beta", "controller.w_per_s", "damper.f_max"]
    pts = spaces.expand_grid(spec.grid)
    assert len(pts) == 3 * 2 * 2 == spaces.grid_size(spec.grid)
    # the first key varies slowest, the last fastest
    assert [tuple(p.values()) for p in pts[:5]] == [
        (0.8, 0.0, 100.0), (0.8, 0.0, 120.0), (0.8, 15.0, 100.0), (0.8, 15.0, 120.0),
        (0.85, 0.0, 100.0)]
    assert pts[-1] == {"tmd.beta": 0.9, "controller.w_per_s": 15.0, "damper.f_max": 120.0}


MC = _text("montecarlo", '"sensors.accel_noise_mps2" = 0.01\n[montecarlo]\nruns = {runs}\n'
           'seed = {seed}\n[montecarlo.vary]\n"damper.f_max" = {{ tol = 0.20 }}\n'
           '"damper.sigma0" = {{ tol = "±50 %", dist = "triangular" }}\n'
           '"primary.zeta" = {{ tol = 0.5, dist = "normal" }}\n'
           '"damper.sigma1" = {{ low = 100, high = 400, dist = "loguniform" }}\n'
           '"sim.seed" = {{ dist = "seed" }}\n')


def _draws(runs, seed):
    mc = S.parse_text(MC.format(runs=runs, seed=seed), "mc.toml").montecarlo
    return spaces.draw_montecarlo(mc.vary, mc.runs, mc.seed), mc


def test_montecarlo_is_seeded(rig_emu):
    a, mc = _draws(2000, 7)
    b, _ = _draws(2000, 7)
    assert a == b                                   # the same study, the same draws
    c, _ = _draws(2000, 8)
    assert a[0] != c[0]                             # another seed, other draws
    assert _draws(10, 7)[0] == a[:10]               # more runs keep the first ones
    f = np.array([p["damper.f_max"] for p in a])    # nominal 130 N +- 20 %, uniform
    assert f.min() >= 104.0 and f.max() <= 156.0 and abs(f.mean() - 130.0) < 1.5
    s0 = np.array([p["damper.sigma0"] for p in a])  # triangular 6e5 +- 50 %, mode 6e5
    assert s0.min() >= 3e5 and s0.max() <= 9e5 and abs(np.median(s0) - 6e5) < 1.5e4
    z = np.array([p["primary.zeta"] for p in a])    # normal, sd = tol * nominal / 3
    assert z.min() >= 0.005 and z.max() <= 0.015
    assert abs(z.std() - 0.01 * 0.5 / 3) < 2e-4
    s1 = np.array([p["damper.sigma1"] for p in a])  # log-uniform 100..400: median 200
    assert s1.min() >= 100 and s1.max() <= 400 and abs(np.median(s1) - 200) < 12
    seeds = [p["sim.seed"] for p in a]
    assert all(isinstance(s, int) and 0 <= s <= 2**32 - 1 for s in seeds)
    assert len(set(seeds)) == len(seeds)
    assert mc.vary["damper.f_max"]["low"] == pytest.approx(104.0)


def test_tolerance_forms():
    for text, want in (("±20 %", 0.2), ("+-20%", 0.2), ("20 %", 0.2), (0.2, 0.2), ("0.5", 0.5)):
        assert math.isclose(spaces.parse_tol(text), want)
    assert spaces.parse_tol("twenty") is None


def test_montecarlo_nominal_is_the_set_value_and_optimize_is_spelt_either_way(rig_emu):
    mc = S.parse_text(_text("montecarlo", '"damper.f_max" = 100\n[montecarlo]\nruns = 2\n'
                            '[montecarlo.vary]\n"damper.f_max" = "±10 %"\n'), "m.toml").montecarlo
    assert mc.vary["damper.f_max"]["low"] == pytest.approx(90.0)
    assert mc.vary["damper.f_max"]["high"] == pytest.approx(110.0)
    text = _text("optimize", '[optimize]\nstart = { "tmd.beta" = 0.65 }\n'
                             'bounds = { "tmd.beta" = [0.7, 1.0] }\n')
    with pytest.raises(SpecError, match=r"^o.toml:8: \[optimise\] start"):
        S.parse_text(text, "o.toml")
