"""./satmd suite: the scenario suite (examples/suite/*.toml) for several models side by side
(satmd_tools.suite; options: `./satmd suite --help`, docs/suite.md). Runs are stored in DIR
(default out/suite) and reused by a rerun.
"""

from __future__ import annotations

import json
import os

from .cli_args import PROG, UsageError


def _overrides(items) -> dict:
    from ..params import emu
    out = {}
    for it in items or ():
        model, sep, kv = it.partition(":")
        key, eq, val = kv.partition("=")
        if not sep or not eq or not model or not key:
            raise UsageError(f"{PROG}: error: --model-set '{it}': expected MODEL:KEY=VALUE "
                             f"(e.g. fw-auto:controller.auto_alpha=0.3)")
        try:
            v = float(val)
            if emu.param_table().get(key, {}).get("kind") in ("enum", "text"):
                v = val
        except ValueError:
            v = val
        out.setdefault(model, {})[key] = v
    return out


def cmd_suite(args) -> int:
    from .. import suite
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"{PROG}: error: --workers {args.workers}: allowed: an integer >= 1")
    try:
        fams = suite.load_families(args.files or None)
        res = suite.run_suite(fams, models=args.models, split=args.split, quick=args.quick,
                              only=args.only, overrides=_overrides(args.model_set),
                              executor=args.executor, workers=args.workers,
                              scheduler=args.scheduler, out_dir=args.out,
                              progress=not args.quiet, reuse=tuple(args.reuse_stored or ()))
    except suite.SuiteError as e:
        raise UsageError(f"{PROG}: error: {e}") from None
    except ValueError as e:  # an executor's refusal
        raise UsageError(f"{PROG}: error: {e}") from None
    a = res.attrs
    print(f"satmd suite: {a['n_scenarios']} scenarios ({args.split}{', quick' if args.quick else ''}),"
          f" models {' '.join(res.models)}: {a['n_runs']} runs, {a['n_run_now']} run now, "
          f"{a['wall_s']:.1f} s; ratios /op = to ref-op, /dv = to fw-davbg (< 1 better)")
    print(suite.format_table(res))
    doc = res.to_json()
    os.makedirs(a["out_dir"], exist_ok=True)
    path = os.path.join(a["out_dir"], "suite.json")
    with open(path, "w") as fh:
        json.dump(doc, fh, indent=1)
    print(f"wrote {path}")
    if args.report:
        png = suite.heatmap(res, os.path.join(a["out_dir"], "suite_heatmap.png"))
        print(f"wrote {png}")
    if args.json:
        print(json.dumps(doc))
    failed = sum(1 for r in res.runs if isinstance(r.get("error"), str))
    return 1 if failed and failed == len(res.runs) else 0


def add_parser(sub) -> None:
    from ..analysis.reference import SUITE_MODELS as DEFAULT_MODELS
    p = sub.add_parser("suite", help="the scenario suite (examples/suite/*.toml): every model "
                                     "on every scenario, ratios to ref-op and fw-davbg")
    p.add_argument("--models", nargs="+", metavar="M", default=list(DEFAULT_MODELS),
                   help=f"models to compare (default {' '.join(DEFAULT_MODELS)}; ref-op and "
                        f"fw-davbg are always run for the ratios)")
    p.add_argument("--set", dest="split", choices=("tuning", "test", "all"), default="all",
                   help="which scenarios: the tuning set (fit constants on it only), the "
                        "held-out test set, or all (default)")
    p.add_argument("--quick", action="store_true",
                   help="only the scenarios marked quick (a tuning loop's subset, ~1 min)")
    p.add_argument("--only", nargs="+", metavar="PATTERN",
                   help="only scenarios whose FAMILY/NAME or family matches (fnmatch)")
    p.add_argument("--model-set", action="append", metavar="MODEL:KEY=VALUE",
                   help="a rig-emu key for one model's runs only (repeatable)")
    p.add_argument("--reuse-stored", nargs="+", metavar="M",
                   help="take these models' stored runs whatever rig-emu binary made them "
                        "(e.g. the references while only fw-auto's law is rebuilt)")
    p.add_argument("--files", nargs="+", metavar="FILE.toml",
                   help="family files (default examples/suite/*.toml)")
    p.add_argument("--out", metavar="DIR", help="the run store (default out/suite)")
    p.add_argument("--executor", choices=("dask", "local", "serial"), default="local",
                   help="local: a process pool (default: the runs are short); dask: an "
                        "embedded LocalCluster or --scheduler's; serial: this process")
    p.add_argument("--workers", type=int, metavar="N", help="worker processes (default: CPUs)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="an existing Dask scheduler")
    p.add_argument("--report", action="store_true",
                   help="draw the table as a heat map (DIR/suite_heatmap.png)")
    p.add_argument("--json", action="store_true", help="the whole result as JSON, last line")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(fn=cmd_suite)
