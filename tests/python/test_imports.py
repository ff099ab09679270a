"""satmd_tools is layered: every module imports, and its import graph has no cycle.

The graph is read from the source (ast), so imports inside functions count too: a cycle
hidden by a function-level import is still a cycle here.
"""

import ast
import importlib
import os
import pkgutil

import pytest

import satmd_tools

PKG = "satmd_tools"
PKG_DIR = os.path.dirname(satmd_tools.__file__)
MODULES = sorted(i.name for i in pkgutil.iter_modules([PKG_DIR]))


def _imports(name: str) -> set:
    """satmd_tools modules that module `name` imports anywhere in its source (for a
    subpackage: in any of its files, `from .. import x` naming satmd_tools.x)."""
    sub = os.path.join(PKG_DIR, name)
    if os.path.isdir(sub):
        out = set()
        for f in sorted(os.listdir(sub)):
            if f.endswith(".py"):
                with open(os.path.join(sub, f)) as fh:
                    out |= _imports_in(fh.read(), name, level=2)
        return out
    with open(os.path.join(PKG_DIR, name + ".py")) as fh:
        return _imports_in(fh.read(), name)


def _imports_in(src: str, name: str, level: int = 1) -> set:
    tree = ast.parse(src, filename=name + ".py")
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith(PKG + "."):
                    out.add(a.name.split(".")[1])
        elif isinstance(node, ast.ImportFrom):
            absolute = node.level == 0 and (node.module or "").startswith(PKG)
            if not (node.level == level or absolute):
                continue
            mod = (node.module or "").removeprefix(PKG).lstrip(".") if absolute \
                else (node.module or "")
            if mod:
                out.add(mod.split(".")[0])
            else:  # `from . import a, b`: modules, or names of the package itself
                out.update(a.name for a in node.names if a.name in MODULES)
    out.discard(name)
    return out


def _cycle(graph: dict):
    """One cycle as a list of module names, or None."""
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


@pytest.mark.parametrize("name", MODULES)
def test_module_imports(name):
    importlib.import_module(f"{PKG}.{name}")


def test_import_graph_is_acyclic():
    graph = {m: _imports(m) for m in MODULES}
    assert all(graph[m] <= set(MODULES) for m in MODULES)
    c = _cycle(graph)
    assert c is None, "import cycle: " + " -> ".join(c)


def _inside(sub: str) -> dict:
    """The import graph between the modules of subpackage sub (imports inside functions
    counted, `from .m import x` and `from . import m` alike)."""
    d = os.path.join(PKG_DIR, sub)
    names = sorted(f[:-3] for f in os.listdir(d) if f.endswith(".py") and f != "__init__.py")
    graph = {}
    for n in names:
        with open(os.path.join(d, n + ".py")) as fh:
            tree = ast.parse(fh.read(), filename=n + ".py")
        graph[n] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                graph[n] |= {node.module.split(".")[0]} if node.module else \
                    {a.name for a in node.names}
        graph[n] &= set(names) - {n}
    return graph


@pytest.mark.parametrize("sub", sorted(m for m in MODULES if os.path.isdir(os.path.join(PKG_DIR, m))))
def test_no_cycle_inside_a_subpackage(sub):
    """The package graph above counts a subpackage as one node: its own modules are
    layered too (study/spec.py <-> optimize.py <-> search.py were not; their shared names
    are study/vocab.py)."""
    graph = _inside(sub)
    c = _cycle(graph)
    assert c is None, f"import cycle in {sub}/: " + " -> ".join(c)
    if sub == "study":  # the finder reads lazy imports: kind_optimise imports optimize in a
        # function; the kinds reach spec's checks through its parse context, not an import
        assert "optimize" in graph["kind_optimise"] and "vocab" in graph["search"]
        assert not {"spec", "kinds"} & set().union(*(graph[k] for k in graph if
                                                     k.startswith("kind_")))


def test_cycle_finder_sees_a_function_level_cycle():
    # the finder itself: imports inside functions count, and a cycle through them is reported
    src = ("import os\nfrom . import frm\n\ndef f():\n    from . import runner\n"
           "    from satmd_tools.analysis.lcmlog import load\n    import satmd_tools.analysis.rundata\n")
    assert _imports_in(src, "x") == {"frm", "runner", "lcmlog", "rundata"}
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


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
    other = {"satmd_tools.bus.lcm_transport", "satmd_tools.analysis.lcmlog", "satmd_tools.live.can_config",
             "satmd_tools.bus.can_wire", "satmd_tools.live.dashboard", "satmd_tools.study",
             "satmd_tools.cli.cli_suite", "satmd_tools.cli.cli_analyze", "satmd_tools.live", "pandas"}
    assert not loaded & other, f"the sweep parser imports {sorted(loaded & other)}"
