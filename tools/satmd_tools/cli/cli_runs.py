"""./satmd eval, run-all and sweep: closed-loop sweeps through a transport, then indices.

With --transport inproc (the default) the runs go through the persistent rig-emu serve
workers (satmd_tools.run.multirun; tools/README.md says what they keep bit-identical to the
single-run path, which the other transports and SATMD_MULTIRUN=off still take).
"""

from __future__ import annotations

import functools
import json
import os
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

from ..analysis import frm, reference
from ..run import multirun, runner
from .cli_args import (DEFAULT_MODEL, PROG, UsageError, add_common, check_band,
                       check_config, check_sets)
from .results import fmt, fmt_pct, print_one, public, result, run_and_analyse, warn


def _analysed(run, band, rate):
    """results.result of one worker run (multirun.run_points' analyse), timed."""
    t0 = time.perf_counter()
    d = result(run, band, rate)
    d["total_wall_s"] = float(run.meta.get("wall_s", 0.0)) + time.perf_counter() - t0
    return d


def _sweep_row(meta, model):
    """sweep's row of a run the worker analysed itself (multirun.run_points' pre)."""
    a = meta["analysis"]
    return {"model": model, "I1": float(a["I1"]), "I2": float(a["I2"]),
            "r_peak": float(a["r_peak"]), "analysis_rate_hz": float(meta["analysis_rate_hz"])}


def _on_worker(args) -> bool:
    """The persistent worker serves this command: transport inproc as built in (and not
    SATMD_MULTIRUN=off, which keeps the single-run path: make bench compares the two)."""
    return (args.transport == "inproc" and runner.RUNNERS.get("inproc") is runner.run_inproc
            and os.environ.get("SATMD_MULTIRUN", "on") != "off")


def _checked(args):
    """The options every run command shares, checked in this order: sets, config, band, runner."""
    return (check_sets(args.set), check_config(args.config), check_band(args.band),
            runner.get_runner(args.transport))


def cmd_eval(args) -> int:
    sets, config, band, run_fn = _checked(args)
    if args.frm:
        _check_frm(args.frm)
    t0 = time.perf_counter()
    if _on_worker(args):
        pt = {"model": args.model, "sets": sets, "config": config}
        if args.keep:
            os.makedirs(args.keep, exist_ok=True)
            pt["out"] = os.path.join(os.path.abspath(args.keep), args.model)
        d = multirun.run_points([pt], functools.partial(_analysed, band=band,
                                                        rate=args.analysis_rate), jobs=1)[0]
        if "error" in d:
            raise runner.EmuError(d["error"], 2 if d["error"].startswith("rig-emu: error:") else 1)
    else:
        with tempfile.TemporaryDirectory(prefix="satmd-eval-") as tmp:
            out_dir = args.keep or tmp
            os.makedirs(out_dir, exist_ok=True)
            run = run_fn(args.model, sets, config, out_dir)
            d = result(run, band, args.analysis_rate, transport=args.transport)
    d["total_wall_s"] = time.perf_counter() - t0
    warn(d)
    if args.frm:
        d["frm"] = _write_frm(args.frm, [d])
    if args.json:
        print(json.dumps(public(d)))
    else:
        print_one(d)
        if args.frm:
            print(f"wrote {d['frm']}")
    return 0


def _check_frm(path):
    from ..analysis.curves import CurveError, check_path
    try:
        check_path(path)
    except CurveError as e:
        raise UsageError(f"{PROG}: error: {e}") from None


def _write_frm(path, results):
    from ..analysis.curves import CurveError
    from .results import write_frm
    try:
        return write_frm(path, results)
    except CurveError as e:
        raise UsageError(f"{PROG}: error: {e}") from None


def cmd_run_all(args) -> int:
    sets, config, band, run_fn = _checked(args)
    os.makedirs(args.out, exist_ok=True)
    t0 = time.perf_counter()
    if _on_worker(args):
        out = os.path.abspath(args.out)
        pts = [{"model": m, "sets": sets, "config": config, "out": os.path.join(out, m)}
               for m in args.models]
        results = multirun.run_points(pts, functools.partial(
            _analysed, band=band, rate=args.analysis_rate), jobs=args.jobs)
    else:
        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
            futs = [ex.submit(run_and_analyse, run_fn, m, sets, config, args.out, band,
                              args.analysis_rate) for m in args.models]
            results = [f.result() for f in futs]
    total = time.perf_counter() - t0
    for d in results:
        d["transport"] = args.transport
    ok = [d for d in results if "error" not in d]
    failed = [d for d in results if "error" in d]
    for d in ok:
        warn(d)

    rate = ok[0]["analysis_rate_hz"] if ok else None
    print(f"satmd run-all: {len(args.models)} models, transport {args.transport}, "
          f"analysis rate {fmt(rate, 0)} Hz, band {band[0]:g} <= r <= {band[1]:g}")
    hdr = f"{'model':<10}{'I1':>8}{'thesis':>8}{'dev':>9}   {'I2':>7}{'thesis':>8}{'dev':>9}   {'wall_s':>7}"
    print(hdr)
    print("-" * len(hdr))
    for d in results:
        if "error" in d:
            print(f"{d['model']:<10}  FAILED: {d['error']}")
            continue
        th = d.get("thesis") or {}
        dev = d.get("deviation_pct") or {}
        print(f"{d['model']:<10}{fmt(d.get('I1')):>8}{fmt(th.get('I1')):>8}{fmt_pct(dev.get('I1')):>9}"
              f"   {fmt(d.get('I2'), 3):>7}{fmt(th.get('I2')):>8}{fmt_pct(dev.get('I2')):>9}"
              f"   {d.get('wall_s', float('nan')):>7.2f}")
    # the FRM comparisons only between runs that have I1 and I2 (honest indices)
    by_model = {d["model"]: d for d in ok if d.get("I1") is not None and d.get("I2") is not None}
    summary = {}
    for idx in ("I1", "I2"):
        holds, got, want = reference.ordering_holds(by_model, idx)
        if len(want) >= 2:
            summary[f"ordering_{idx}_holds"] = holds
            print(f"thesis ordering of {idx} ({' < '.join(want)}): "
                  f"{'HOLDS' if holds else 'DOES NOT HOLD, measured ' + ' < '.join(got)}")
    if "fw-davbg" in by_model and "ref-op" in by_model:
        fw, op = by_model["fw-davbg"], by_model["ref-op"]
        beats = fw["I1"] < op["I1"] and fw["I2"] < op["I2"]
        summary["fw_davbg_beats_ref_op"] = beats
        print(f"fw-davbg vs ref-op (optimal passive): I1 {fw['I1']:.2f} vs {op['I1']:.2f}, "
              f"I2 {fw['I2']:.3f} vs {op['I2']:.3f}: {'BEATS it' if beats else 'does NOT beat it'}")
    if "fw-auto" in by_model and "ref-isa" in by_model:
        pa, isa = by_model["fw-auto"], by_model["ref-isa"]
        g1, g2 = reference.PRODUCT_GOAL
        met = pa["I1"] <= g1 and pa["I2"] <= g2
        summary["fw_auto_meets_goal"] = met
        print(f"fw-auto (product) vs ref-isa (ideal actuator): I1 {pa['I1']:.2f} vs {isa['I1']:.2f}, "
              f"I2 {pa['I2']:.3f} vs {isa['I2']:.3f}; goal I1 <= {g1:.2f}, I2 <= {g2:.2f}: "
              f"{'MET' if met else 'NOT met'}")
    if by_model:
        from ..analysis import plot  # matplotlib: imported only when a plot is drawn
        png = os.path.join(args.out, "frm.png")
        plot.frm_plot([(d["model"], *d["_curve"], d["I1"], d["I2"]) for d in by_model.values()], png,
                      band=band, rate_hz=rate, yscale=args.yscale)
        print(f"wrote {png}")
    doc = {"models": [public(d) for d in results], "total_wall_s": total, **summary}
    with open(os.path.join(args.out, "indices.json"), "w") as fh:
        json.dump(doc, fh, indent=1)
    if getattr(args, "compact", False):
        from ..analysis.compact import compact
        c = compact(args.out, ok, tuple(args.keep_logs))
        print(f"compact: {len(c['kept'])} curves ({{model}}.frm.csv), "
              f"{len(c['compressed'])} log(s) gzipped ({', '.join(os.path.basename(p) for p in c['compressed']) or 'none'}), "
              f"{len(c['dropped'])} files dropped (.npy copies, other logs); "
              f"{args.out} holds {c['bytes'] / 1e6:.1f} MB")
    print(f"total wall time {total:.1f} s")
    if args.json:
        print(json.dumps(doc))
    return 1 if failed else 0


def cmd_sweep(args) -> int:
    """One model, one key, several values: I1/I2 for each (e.g. tuning controller.w_per_s)."""
    sets, config, band, run_fn = _checked(args)
    if "=" in args.key:
        raise UsageError(f"{PROG}: error: sweep KEY: '{args.key}' must be a key, e.g. "
                         f"controller.w_per_s (values follow it)")
    t0 = time.perf_counter()
    if _on_worker(args):
        pts = [{"model": args.model, "sets": sets + [f"{args.key}={v}"], "config": config}
               for v in args.values]
        # a chirp at the default band and rate: analysed in the worker, no series sent
        own = tuple(band) == tuple(frm.DEFAULT_BAND) and args.analysis_rate is None
        results = multirun.run_points(pts, functools.partial(
            _analysed, band=band, rate=args.analysis_rate), jobs=args.jobs,
            pre=functools.partial(_sweep_row, model=args.model) if own else None)
    else:
        with tempfile.TemporaryDirectory(prefix="satmd-sweep-") as tmp:
            def one(i_v):
                i, v = i_v
                d = os.path.join(tmp, str(i))
                os.makedirs(d)
                return run_and_analyse(run_fn, args.model, sets + [f"{args.key}={v}"], config,
                                       d, band, args.analysis_rate)
            with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
                results = list(ex.map(one, enumerate(args.values)))
    bad = [d for d in results if "error" in d]
    if bad and all("error" in d for d in results):
        raise runner.EmuError(bad[0]["error"], 2)
    rows = []
    print(f"satmd sweep: {args.model}, {args.key} over {len(args.values)} values "
          f"(analysis rate {fmt(next((d['analysis_rate_hz'] for d in results if 'I1' in d), None), 0)} Hz)")
    print(f"{args.key:>16}{'I1':>9}{'I2':>9}")
    for v, d in zip(args.values, results):
        if "error" in d:
            print(f"{v:>16}  FAILED: {d['error']}")
            continue
        rows.append({"value": v, "I1": d.get("I1"), "I2": d.get("I2"), "r_peak": d.get("r_peak")})
        print(f"{v:>16}{fmt(d.get('I1'), 3):>9}{fmt(d.get('I2'), 3):>9}")
    doc = {"model": args.model, "key": args.key, "rows": rows,
           "total_wall_s": time.perf_counter() - t0}
    if rows and all(r["I1"] is not None and r["I2"] is not None for r in rows):
        b1 = min(rows, key=lambda r: r["I1"])
        b2 = min(rows, key=lambda r: r["I2"])
        doc.update(best_I1=b1, best_I2=b2)
        print(f"best I1: {args.key}={b1['value']} (I1 {b1['I1']:.3f}, I2 {b1['I2']:.3f}); "
              f"best I2: {args.key}={b2['value']} (I1 {b2['I1']:.3f}, I2 {b2['I2']:.3f})")
    if args.json:
        print(json.dumps(doc))
    return 1 if bad else 0


def add_parsers(sub) -> None:
    p = sub.add_parser("eval", help="run one closed-loop sweep and print I1, I2")
    p.add_argument("--model", default=DEFAULT_MODEL, help=f"model name (default {DEFAULT_MODEL})")
    p.add_argument("--json", action="store_true", help="last stdout line: one JSON object")
    p.add_argument("--keep", metavar="DIR", help="keep the run's files in DIR")
    p.add_argument("--frm", metavar="FILE", help="write the FRM curve (r, f_hz, H, coherence) "
                                                 "to FILE.csv or FILE.parquet")
    add_common(p)
    p.set_defaults(fn=cmd_eval)

    p = sub.add_parser("run-all", help="all reference models + fw-davbg, table and out/frm.png")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--models", nargs="+", default=list(reference.ALL_MODELS))
    p.add_argument("--jobs", type=int, default=2, help="sweeps in parallel (default 2)")
    p.add_argument("--json", action="store_true", help="also print all results as one JSON line")
    p.add_argument("--yscale", default="auto", choices=("auto", "linear", "log"))
    p.add_argument("--compact", action="store_true",
                   help="keep DIR small (make run): each model's curve as DIR/MODEL.frm.csv, "
                        "the --keep-logs logs gzipped, the other logs and the .npy copies "
                        "dropped (satmd_tools.analysis.compact)")
    p.add_argument("--keep-logs", nargs="*", default=["fw-davbg"], metavar="MODEL",
                   help="--compact: the models whose LCM log is kept, gzipped "
                        "(default fw-davbg)")
    add_common(p)
    p.set_defaults(fn=cmd_run_all)

    p = sub.add_parser("sweep", help="one key over several values: I1/I2 each (tuning)")
    p.add_argument("key", metavar="KEY", help="parameter key, e.g. controller.w_per_s")
    p.add_argument("values", nargs="+", metavar="VALUE")
    p.add_argument("--model", default=DEFAULT_MODEL, help=f"model name (default {DEFAULT_MODEL})")
    p.add_argument("--jobs", type=int, default=2, help="sweeps in parallel (default 2)")
    p.add_argument("--json", action="store_true", help="last stdout line: one JSON object")
    add_common(p)
    p.set_defaults(fn=cmd_sweep)
