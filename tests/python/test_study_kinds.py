"""A study kind is one module (satmd_tools/study/kind_<name>.py): its table, its parsing,
its run, its summary and its plots; nothing else in satmd_tools compares a kind by name."""

import ast
import os
import shutil
import subprocess
import sys
import textwrap

import satmd_tools
from satmd_tools.study import kinds

PKG_DIR = os.path.dirname(satmd_tools.__file__)


def _kind_compares(path):
    """Lines of `<x>.kind == "..."` / `kind in (...)` against a kind's name in a file."""
    with open(path) as fh:
        tree = ast.parse(fh.read())
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Compare):
            names = [n for n in (node.left, *node.comparators)
                     if (isinstance(n, ast.Attribute) and n.attr == "kind") or
                     (isinstance(n, ast.Name) and n.id == "kind")]
            consts = {c.value for n in (node.left, *node.comparators)
                      for c in ast.walk(n) if isinstance(c, ast.Constant)}
            if names and consts & set(kinds.KINDS):
                out.append(node.lineno)
    return out


def test_no_module_branches_on_a_kind_name():
    hits = []
    for root, _, files in os.walk(PKG_DIR):
        for f in files:
            if f.endswith(".py") and not f.startswith("kind_"):
                p = os.path.join(root, f)
                hits += [f"{os.path.relpath(p, PKG_DIR)}:{n}" for n in _kind_compares(p)]
    assert hits == [], "branches on a study kind outside its module: " + ", ".join(hits)
    assert kinds.KINDS == ("grid", "optimise", "montecarlo")


NEW_KIND = '''
"""kind = "repeat": one point, [repeat] times (a kind added as one module)."""
NAME, ORDER, ALIASES = "repeat", 9, {"again": "repeat"}
TABLE, TABLE_ALIASES, KEYS = "repeat", (), ("times", "point")
SET_MAY_OVERLAP = False

def parse(ctx, d, spec):
    t = ctx.table(d, TABLE, NAME, "repeat.toml", KEYS)
    spec.repeat = (ctx.int(("repeat", "times"), t.get("times", 2), 1),
                   {ctx.check_key(("repeat", "point"), k, v): v
                    for k, v in ctx.flatten(t.get("point", {})).items()})

def varied(spec):
    return list(spec.repeat[1])

def total(spec):
    return spec.repeat[0]

def run(spec, study, out_dir, workers):
    study.evaluate([dict(spec.repeat[1], **{"sim.seed": n + 1}) for n in range(spec.repeat[0])])
    return {"message": "repeated"}

def summary(s):
    s.ranked()

def report(r, df, keys, indices, out_dir, spec):
    return []
'''

SCRIPT = '''
import io, sys
from satmd_tools.study import load, run_study, SpecError
from satmd_tools.cli.cli_study import summarise

def fake(model, params):
    return {"I1": 3.0 + params["tmd.beta"] + 0.01 * params["sim.seed"], "I2": 1.0}

spec = load({"study": {"name": "rep", "model": "fw-davbg", "kind": "again"},
             "repeat": {"times": 3, "point": {"tmd.beta": 0.9}}})
df = run_study(spec, "serial", sys.argv[1], progress=False, evaluate=fake)
out = io.StringIO()
summarise(df, spec, out)
print(spec.kind, len(df), list(df["sim.seed"]), df.attrs["message"])
print(out.getvalue())
try:
    load({"study": {"name": "rep", "model": "fw-davbg", "kind": "sweep"}})
except SpecError as e:
    print(e)
try:
    load({"study": {"name": "rep", "model": "fw-davbg", "kind": "repeat"},
          "repeat": {"times": 0}})
except SpecError as e:
    print(e)
'''


def test_a_new_kind_is_one_module(tmp_path, rig_emu):
    """A copy of satmd_tools with one more file, study/kind_repeat.py: load() knows its name,
    its alias and its table, run_study runs it and `./satmd study`'s summary prints it."""
    pkg = tmp_path / "tools" / "satmd_tools"
    shutil.copytree(PKG_DIR, pkg, ignore=shutil.ignore_patterns("__pycache__"))
    (pkg / "study" / "kind_repeat.py").write_text(textwrap.dedent(NEW_KIND))
    p = subprocess.run([sys.executable, "-c", SCRIPT, str(tmp_path / "out")],
                       capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, PYTHONPATH=str(tmp_path / "tools"),
                                SATMD_RIG_EMU=str(rig_emu)))
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == "repeat 3 [1.0, 2.0, 3.0] repeated"
    assert "best (I1): tmd.beta=0.9: I1 3.91" in p.stdout
    assert "all runs, best first:" in p.stdout
    assert 'allowed: "grid", "optimise", "montecarlo", "repeat"' in p.stdout
    assert "<dict>: [repeat] times = 0: must be an integer; allowed: an integer >= 1" in p.stdout
