"""satmd_tools is layered: every module imports; neither the modules, nor the packages by
concern (analysis/, bus/, live/, ...), nor the modules inside one package import each other
in a circle; the modules' names before the packages still import as the same objects.

The graph is read from the source (ast), so imports inside functions count too: a cycle
hidden by a function-level import is still a cycle here.
"""

import ast
import functools
import importlib
import os
import re
import subprocess
import sys

import pytest

import satmd_tools

PKG = "satmd_tools"
PKG_DIR = os.path.dirname(satmd_tools.__file__)
ROOT = os.path.dirname(os.path.dirname(PKG_DIR))


def _modules() -> dict:
    """Every module of the package: dotted name -> (file, is a package)."""
    out = {}
    for d, dirs, files in os.walk(PKG_DIR):
        dirs[:] = sorted(x for x in dirs if os.path.isfile(os.path.join(d, x, "__init__.py")))
        rel = os.path.relpath(d, os.path.dirname(PKG_DIR)).replace(os.sep, ".")
        for f in sorted(files):
            if f.endswith(".py") and f != "__main__.py":
                name = rel if f == "__init__.py" else f"{rel}.{f[:-3]}"
                out[name] = (os.path.join(d, f), f == "__init__.py")
    return out


MODULES = _modules()


def _target(name: str, known) -> str | None:
    """The module a dotted name means: itself, or the longest known module above it (an
    attribute of a module or package)."""
    while name and name not in known:
        name = name.rpartition(".")[0]
    return name or None


def _from_base(node: ast.ImportFrom, context: str):
    """The absolute BASE of `from BASE import ...` in a module whose package is `context`
    (a relative one resolved), or None when BASE is outside satmd_tools."""
    if node.level:
        parts = context.split(".")
        return ".".join(parts[:len(parts) - node.level + 1] + ([node.module] if node.module
                                                                else []))
    if (node.module or "").split(".")[0] == PKG:
        return node.module
    return None


def _imports_in(src: str, name: str, is_pkg: bool = False, known=None) -> set:
    """satmd_tools modules that module `name` imports anywhere in its source."""
    known = MODULES if known is None else known
    context = name if is_pkg else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(src, filename=name)):
        if isinstance(node, ast.Import):
            out |= {_target(a.name, known) for a in node.names if a.name.startswith(PKG + ".")}
        elif isinstance(node, ast.ImportFrom):
            base = _from_base(node, context)
            if base is not None:
                out |= {_target(f"{base}.{a.name}", known) for a in node.names}
    out.discard(None)
    out.discard(name)
    return out


@functools.lru_cache(maxsize=None)
def _graph() -> dict:
    graph = {}
    for name, (path, is_pkg) in MODULES.items():
        with open(path) as fh:
            graph[name] = _imports_in(fh.read(), name, is_pkg)
    return graph


def _concern(name: str) -> str:
    """The package by concern a module belongs to, or the module itself at the top."""
    return name.split(".")[1] if "." in name else name


def _cycle(graph: dict):
    """One cycle as a list of node names, or None."""
    state = {}

    def visit(n, path):
        state[n] = "open"
        for m in sorted(graph.get(n, ())):
            if state.get(m) == "open":
                return path[path.index(m):] + [m]
            if m not in state:
                c = visit(m, path + [m])
                if c:
                    return c
        state[n] = "done"
        return None

    for n in sorted(graph):
        if n not in state:
            c = visit(n, [n])
            if c:
                return c
    return None


def package_graph() -> dict:
    """concern -> the concerns it imports (docs/design.md, "The tools' packages")."""
    out = {}
    for a, deps in _graph().items():
        if a == PKG:
            continue
        out.setdefault(_concern(a), set()).update(_concern(b) for b in deps
                                                  if b != PKG and _concern(b) != _concern(a))
    return out


@pytest.mark.parametrize("name", sorted(MODULES))
def test_module_imports(name):
    importlib.import_module(name)


def test_import_graph_is_acyclic():
    graph = _graph()
    assert all(graph[m] <= set(MODULES) for m in MODULES)
    c = _cycle(graph)
    assert c is None, "import cycle: " + " -> ".join(c)


def test_packages_import_each_other_without_a_circle():
    graph = package_graph()
    c = _cycle(graph)
    assert c is None, "packages in a circle: " + " -> ".join(c)
    # the layers of satmd_tools/__init__.py: the bottom imports nothing above it
    assert graph["binaries"] == set() and graph["errors"] == set()
    assert graph["params"] <= {"binaries"}
    assert not graph["analysis"] & {"bus", "run", "live", "study", "cli", "api"}


SUBPACKAGES = sorted(m for m, (_, is_pkg) in MODULES.items() if is_pkg and m != PKG)


@pytest.mark.parametrize("sub", SUBPACKAGES)
def test_no_cycle_inside_a_package(sub):
    """The modules of one package (its __init__ included) do not import each other in a
    circle (study/spec.py <-> optimize.py <-> search.py did; their shared names are
    study/vocab.py)."""
    graph = {m: d for m, d in _graph().items() if m == sub or m.rpartition(".")[0] == sub}
    graph = {m: d & set(graph) for m, d in graph.items()}
    c = _cycle(graph)
    assert c is None, f"import cycle in {sub}: " + " -> ".join(c)
    if sub == f"{PKG}.study":  # the finder reads lazy imports: kind_optimise imports optimize
        # in a function; the kinds reach spec's checks through its parse context, not an import
        s = f"{PKG}.study."
        assert s + "optimize" in graph[s + "kind_optimise"] and s + "vocab" in graph[s + "search"]
        kinds = set().union(*(graph[k] for k in graph if k.startswith(s + "kind_")))
        assert not {s + "spec", s + "kinds"} & kinds


def _from_imports(name: str, path: str, is_pkg: bool):
    """(line, BASE, NAME) of every `from BASE import NAME` of satmd_tools in a module,
    relative ones resolved, those inside functions included."""
    context = name if is_pkg else name.rpartition(".")[0]
    with open(path) as fh:
        tree = ast.parse(fh.read(), filename=path)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = _from_base(node, context)
            if base is not None:
                for a in node.names:
                    yield node.lineno, base, a.name


def test_every_import_in_a_function_resolves_too():
    """A lazy `from . import x` names a module or an attribute that exists: after a module
    moved into a package, an import left as written before would fail only when its
    function runs (a `from . import runner` in cli/ means satmd_tools.cli.runner). The
    package itself uses the new names only."""
    bad = []
    for name, (path, is_pkg) in sorted(MODULES.items()):
        for line, base, attr in _from_imports(name, path, is_pkg):
            short = f"{base}.{attr}".removeprefix(PKG + ".")
            if short in satmd_tools.MOVED or base.removeprefix(PKG + ".") in satmd_tools.MOVED:
                bad.append(f"{os.path.relpath(path, ROOT)}:{line}: {PKG}.{short}: a name "
                           "from before the packages")
                continue
            if f"{base}.{attr}" in MODULES:
                continue
            if base not in MODULES or not hasattr(importlib.import_module(base), attr):
                bad.append(f"{os.path.relpath(path, ROOT)}:{line}: from {base} import {attr}")
    assert not bad, "imports that do not resolve:\n" + "\n".join(bad)


def test_cycle_finder_sees_a_function_level_cycle():
    # the finder itself: imports inside functions count, relative ones resolved from the
    # module's package, and a cycle through them is reported
    known = {"satmd_tools", "satmd_tools.analysis", "satmd_tools.analysis.frm",
             "satmd_tools.analysis.lcmlog", "satmd_tools.run", "satmd_tools.run.runner",
             "satmd_tools.live", "satmd_tools.live.x"}
    src = ("import os\nfrom . import frm\n\ndef f():\n    from ..run import runner\n"
           "    from satmd_tools.analysis.lcmlog import load\n    import satmd_tools.live\n"
           "    from .. import live\n")
    assert _imports_in(src, "satmd_tools.analysis.x", known=known) == {
        "satmd_tools.analysis.frm", "satmd_tools.run.runner", "satmd_tools.analysis.lcmlog",
        "satmd_tools.live"}
    assert _imports_in("from . import x\n", "satmd_tools.live", True, known) == \
        {"satmd_tools.live.x"}
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


# ---- the names before the packages

@pytest.mark.parametrize("old", sorted(satmd_tools.MOVED))
def test_an_old_name_is_the_new_module(old):
    new = importlib.import_module(f"{PKG}.{satmd_tools.MOVED[old]}")
    mod = importlib.import_module(f"{PKG}.{old}")
    assert mod is new and sys.modules[f"{PKG}.{old}"] is new
    assert mod.__spec__.name == new.__name__  # the module keeps its own spec
    pkg, _, leaf = f"{PKG}.{old}".rpartition(".")
    assert getattr(importlib.import_module(pkg), leaf) is new  # `from satmd_tools import frm`


def test_monkeypatching_an_old_name_patches_the_new(monkeypatch):
    from satmd_tools import curves
    from satmd_tools.analysis import curves as new
    monkeypatch.setattr("satmd_tools.curves.CurveError", KeyError)
    assert new.CurveError is KeyError
    monkeypatch.setattr(new, "check_path", len)
    assert curves.check_path is len


def _interface_names():
    """The satmd_tools names that docs/interfaces.md gives (modules and their attributes)."""
    with open(os.path.join(ROOT, "docs", "interfaces.md")) as fh:
        text = fh.read()
    return sorted(set(re.findall(r"\bsatmd_tools(?:\.\w+)+", text)))


def test_every_name_in_the_interfaces_doc_resolves():
    names = _interface_names()
    assert "satmd_tools.curves.FrmCurve" in names and "satmd_tools.suite.run_suite" in names
    for name in names:
        parts = name.split(".")
        for i in range(len(parts), 0, -1):  # the longest importable prefix, then attributes
            try:
                obj = importlib.import_module(".".join(parts[:i]))
                break
            except ImportError:
                continue
        for a in parts[i:]:
            obj = getattr(obj, a)  # AttributeError names what is missing


OLD_MAINS = ["soak", "dash_bridge", "doctest_shell", "bench", "dashboard", "lcm_run",
             "live_can", "bench_executors"]


def test_python_m_of_the_old_names_runs():
    """`python -m satmd_tools.OLD --help` for the documented entry points: the new module
    runs as __main__ under its own package (its relative imports work); bench --list."""
    env = dict(os.environ, PYTHONPATH=os.path.dirname(PKG_DIR))
    for old in OLD_MAINS[:-1]:
        arg = "--list" if old == "bench" else "--help"
        p = subprocess.run([sys.executable, "-m", f"{PKG}.{old}", arg], capture_output=True,
                           text=True, env=env, timeout=120)
        assert p.returncode == 0, f"python -m {PKG}.{old} {arg}: {p.stderr[-800:]}"
        assert ("usage:" in p.stdout) if arg == "--help" else ("bench_" in p.stdout), old
    # the spec a module runs under: its own package, the old name kept for re-imports (spawn)
    code = ("import runpy, sys; import importlib.util as u; s = u.find_spec("
            "'satmd_tools.bench_executors'); print(s.name, s.parent, s.origin)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, check=True).stdout.split()
    assert out[:2] == [f"{PKG}.bench_executors", f"{PKG}.bench"]
    assert out[2].endswith(os.path.join("bench", "bench_executors.py"))


def test_the_cli_parser_loads_only_what_the_vm_guest_carries():
    """`./satmd --help` and every subcommand's parser run in the VM's guest (make test-vcan),
    whose Python has numpy, cantools, python-can and LCM but not the study stack: building
    the parser must not import scipy, pandas, pyarrow, dask, optuna, matplotlib or the web
    server (a parser that did stopped every ./satmd command in the guest)."""
    import subprocess
    import sys
    code = ("import sys; import satmd_tools.cli as c; c.make_parser(); "
            "print(' '.join(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=dict(os.environ, PYTHONPATH=os.path.dirname(PKG_DIR)))
    loaded = set(out.stdout.split())
    heavy = {"scipy", "pandas", "pyarrow", "dask", "distributed", "optuna", "matplotlib",
             "tornado", "selenium"}
    assert not loaded & heavy, f"the CLI parser imports {sorted(loaded & heavy)}"


def test_the_run_commands_parser_loads_no_other_commands_modules():
    """./satmd sweep / eval / run-all build only their own parser (cli.RUN_COMMANDS): their
    start-up does not import the LCM transport and log reader, CAN, the dashboard, the study
    and suite layers or pandas (issue 18: the start-up is part of a 16-point sweep's time)."""
    import subprocess
    import sys
    code = ("import sys; import satmd_tools.cli as c; c.make_parser('sweep'); "
            "print(' '.join(sorted(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env=dict(os.environ, PYTHONPATH=os.path.dirname(PKG_DIR)))
    loaded = set(out.stdout.split())
    other = {"satmd_tools.bus.lcm_transport", "satmd_tools.analysis.lcmlog",
             "satmd_tools.live.can_config", "satmd_tools.bus.can_wire",
             "satmd_tools.live.dashboard", "satmd_tools.study", "satmd_tools.cli.cli_suite",
             "satmd_tools.cli.cli_analyze", "satmd_tools.live", "pandas"}
    assert not loaded & other, f"the sweep parser imports {sorted(loaded & other)}"
