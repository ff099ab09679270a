"""Which Python files the test VM carries, so that ./satmd and the CAN tools run in the guest.

    guest_trees(root) -> (interpreter, [paths for scripts/vm/vm.sh image --tree])

The interpreter is the repository's .venv/bin/python3 (vm.sh copies the binary behind it with
its libraries and a trimmed standard library, and makes it the guest's python3). The venv itself goes in at its own path
(pyvenv.cfg, bin/python*) with only the site-packages entries that the guest's modules
import: found by importing GUEST_MODULES in that venv and keeping the top-level package of
every loaded file under site-packages (plus its `X.libs` directory of bundled shared
libraries and its dist-info, which importlib.metadata reads). Then tools/, the DBC, the
./satmd script and the build's generated LCM Python types, at their own paths.
"""

import json
import os
import subprocess

# what the guest runs: the CLI, numpy (the tools import it at its first use, satmd_tools._lazy,
# so importing them does not load it: analyze --follow needs it), cantools with python-can
# (the DBC), LCM's Python module (analyze --follow), and the CAN tools that exist on this branch
GUEST_MODULES = ["satmd_tools.cli", "numpy", "cantools", "can", "socket", "lcm", "satmd_tools.live.lcm_follow",
                 "satmd_tools.live.live_can", "satmd_tools.live.can_config", "satmd_tools.bus.can_wire",
                 "satmd_tools.can_set",
                 "satmd_tools.can_bus", "satmd_tools.can_link"]
# with the dashboard step (vcan_run): the bridge and `./satmd dashboard --serve-bridge` (the
# page's server, tornado, runs on the host)
DASH_MODULES = ["satmd_tools.live.dashboard", "satmd_tools.live.dash_bridge"]

_PROBE = r"""
import importlib, json, sys, sysconfig
missing = []
for m in sys.argv[1:]:
    try:
        importlib.import_module(m)
    except ImportError:
        missing.append(m)
files = sorted({f for f in (getattr(v, "__file__", None) for v in list(sys.modules.values())) if f})
print(json.dumps({"files": files, "missing": missing, "purelib": sysconfig.get_path("purelib"),
                  "executable": sys.executable, "base": sys._base_executable}))
"""


def _dist_infos(site, tops):
    """dist-info directories whose RECORD names one of the top-level entries."""
    out = []
    for d in sorted(os.listdir(site)):
        if not d.endswith(".dist-info"):
            continue
        try:
            with open(os.path.join(site, d, "RECORD")) as f:
                names = {ln.split(",")[0].split("/")[0] for ln in f}
        except OSError:
            continue
        if names & tops:
            out.append(d)
    return out


def probe(root, modules=GUEST_MODULES):
    py = os.path.join(root, ".venv", "bin", "python")
    env = dict(os.environ, PYTHONPATH=os.path.join(root, "tools"))
    out = subprocess.run([py, "-c", _PROBE, *modules], check=True, capture_output=True, text=True,
                         env=env, cwd=root).stdout
    return json.loads(out)


def guest_trees(root, modules=GUEST_MODULES, build=None):
    info = probe(root, modules)
    site = info["purelib"]
    tops = set()
    for f in info["files"]:
        if f.startswith(site + os.sep):
            tops.add(os.path.relpath(f, site).split(os.sep)[0])
    tops.discard("_distutils_hack")  # setuptools' .pth hook (not copied)
    tops |= {t + ".libs" for t in list(tops) if os.path.isdir(os.path.join(site, t + ".libs"))}
    venv = os.path.join(root, ".venv")
    trees = [os.path.join(venv, "pyvenv.cfg")]
    trees += [os.path.join(venv, "bin", b) for b in sorted(os.listdir(os.path.join(venv, "bin")))
              if b.startswith("python")]
    trees += [os.path.join(site, t) for t in sorted(tops)]
    trees += [os.path.join(site, d) for d in _dist_infos(site, tops)]
    trees += [os.path.join(root, "tools", "satmd_tools"), os.path.join(root, "msgs", "satmd.dbc"),
              os.path.join(root, "satmd")]
    config_steps = os.path.join(root, "tests", "can", "vcan_config.py")  # the configuration over vcan0
    if os.path.exists(config_steps):
        trees.append(config_steps)
        # its slow store's env (the shim itself is built on the host: no compiler in the guest)
        trees.append(os.path.join(root, "tests", "lcm", "slow_fsync.py"))
    uplot = os.path.join(root, "tools", "web", "node_modules", "uplot", "dist")  # the page's plots
    if os.path.isdir(uplot) and "satmd_tools.live.dashboard" in modules:
        trees.append(uplot)
    lcmtypes = os.path.join(build or os.path.join(root, "build"), "msgs", "python")
    if os.path.isdir(lcmtypes):  # the generated LCM types (analyze --follow decodes with them)
        trees.append(lcmtypes)
    return os.path.join(venv, "bin", "python3"), trees, info["missing"]


if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    py, trees, missing = guest_trees(os.path.dirname(os.path.dirname(here)))
    print(py)
    print("\n".join(trees))
    print("not on this branch:", missing)
