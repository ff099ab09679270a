"""./satmd: evaluate, sweep, analyse and list (see shared/spec/interfaces.md).

    satmd eval [--model NAME] [--config FILE.toml] [--set KEY=VALUE]... [--json]
    satmd run-all --out DIR [--models M ...] [--transport inproc|lcm]
    satmd analyze LOG [LOG ...] [--json] [--plot PNG]
    satmd plot RUN [RUN ...] --out PNG
    satmd params [--json] | satmd models [--json]

Exit status: 0 success, 2 bad input (one line on stderr naming what), 1 other failure.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time

from . import frm, lcm_set, reference, rundata, runner

DEFAULT_MODEL = "fw-davbg"
PROG = "satmd"


class UsageError(Exception):
    """Bad input from the user: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    # argparse prints usage plus the message; the contract is one clear line.
    def error(self, message):
        raise UsageError(f"{self.prog}: error: {message} (see `{self.prog} --help`)")


def _band(values):
    lo, hi = values
    try:
        return frm._check_band((float(lo), float(hi)))
    except (ValueError, frm.AnalysisError) as e:
        raise UsageError(f"{PROG}: error: --band {lo} {hi}: {e}") from None


def _check_sets(sets):
    for s in sets:
        key, eq, val = s.partition("=")
        if not eq or not key.strip() or not val.strip():
            raise UsageError(f"{PROG}: error: --set '{s}': expected KEY=VALUE, "
                             f"e.g. --set controller.w=115")
    return list(sets)


def _check_config(path):
    if path is None:
        return None
    if not os.path.isfile(path):
        raise UsageError(f"{PROG}: error: cannot read config file '{path}': no such file")
    try:
        with open(path, "rb") as fh:
            fh.read(1)
    except OSError as e:
        raise UsageError(f"{PROG}: error: cannot read config file '{path}': "
                         f"{e.strerror}") from None
    return os.path.abspath(path)


def _fmt(v, nd=2):
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{nd}f}"


def _fmt_pct(v):
    return "-" if v is None else f"{v:+.1f} %"


def _result(run: rundata.RunData, band, analysis_rate_hz, total_wall_s=None,
            transport="inproc") -> dict:
    """Indices of one run as the JSON object eval / analyze print."""
    a = frm.analyse(run["force_N"], run["x_m"], run.rate_hz, run.k_Npm, run.f_primary_hz,
                    band=band, analysis_rate_hz=analysis_rate_hz)
    d = {"model": run.model, "I1": a.indices.I1, "I2": a.indices.I2}
    ref = reference.thesis(run.model)
    if ref is not None and tuple(band) == tuple(ref.band):
        d["thesis"] = {"I1": ref.I1, "I2": ref.I2}
        d["deviation_pct"] = {"I1": reference.deviation_pct(a.indices.I1, ref.I1),
                              "I2": reference.deviation_pct(a.indices.I2, ref.I2)}
    else:
        d["thesis"] = None
        d["deviation_pct"] = None
    d.update(r_peak=a.indices.r_peak, band=list(a.indices.band),
             analysis_rate_hz=a.analysis_rate_hz, data_rate_hz=a.input_rate_hz,
             n_segments=a.n_segments, nperseg=frm.NPERSEG, transport=transport)
    m = run.meta
    for key in ("wall_s", "sim_s", "sim_rate_hz", "k_Npm"):
        if key in m:
            d[key] = m[key]
    if total_wall_s is not None:
        d["total_wall_s"] = total_wall_s
    d["params"] = m.get("params", {})
    if "counters" in m:
        d["counters"] = m["counters"]
    d["source"] = run.source
    d["warnings"] = (list(m.get("warnings", ())) +
                     _warnings(d["params"], run.f_primary_hz, band, a.analysis_rate_hz))
    d["_curve"] = (a.r, a.H)  # removed before printing
    return d


def _warnings(params: dict, f_primary_hz: float, band, rate_hz: float) -> list:
    """Conditions under which the indices are computed but do not mean what the thesis's do."""
    w = []
    kind = params.get("excitation.kind", "chirp")
    if kind != "chirp":
        w.append(f"excitation.kind={kind}: the FRM needs a sweep; H is only valid near the "
                 f"excitation frequency")
    f0, f1 = params.get("excitation.f_start"), params.get("excitation.f_stop")
    if kind == "chirp" and f0 is not None and f1 is not None:
        lo_hz, hi_hz = band[0] * f_primary_hz, band[1] * f_primary_hz
        if min(f0, f1) > lo_hz * 1.001 or max(f0, f1) < hi_hz * 0.999:
            w.append(f"the sweep {f0:g}-{f1:g} Hz does not cover the band "
                     f"{lo_hz:.4g}-{hi_hz:.4g} Hz: unexcited bins enter the indices")
    dur = params.get("excitation.duration_s")
    if kind == "chirp" and dur is not None and dur < 100.0:
        w.append(f"excitation.duration_s={dur:g}: sweeps under 100 s are not quasi-steady; "
                 f"the indices differ from the 200 s reference")
    if not 2000.0 <= rate_hz <= 2500.0:
        w.append(f"analysis rate {rate_hz:g} Hz: I1 depends on it; the thesis values "
                 f"correspond to 2000-2500 Hz")
    return w


def _warn(d: dict):
    for w in d.get("warnings", ()):
        print(f"{PROG}: warning: {d['model']}: {w}", file=sys.stderr)


def _public(d: dict) -> dict:
    return {k: v for k, v in d.items() if not k.startswith("_")}


def _print_one(d: dict):
    print(f"model {d['model']}   (analysis rate {d['analysis_rate_hz']:g} Hz, "
          f"band {d['band'][0]:g} <= r <= {d['band'][1]:g}, {d['n_segments']} segments)")
    th = d.get("thesis") or {}
    dev = d.get("deviation_pct") or {}
    print(f"  {'index':<6}{'value':>8}{'thesis':>9}{'dev':>10}")
    for k in ("I1", "I2"):
        print(f"  {k:<6}{d[k]:>8.3f}{_fmt(th.get(k)):>9}{_fmt_pct(dev.get(k)):>10}")
    extra = []
    if "wall_s" in d:
        extra.append(f"emulator wall {d['wall_s']:.3f} s")
    if "sim_s" in d:
        extra.append(f"simulated {d['sim_s']:g} s")
    if "total_wall_s" in d:
        extra.append(f"total {d['total_wall_s']:.2f} s")
    if extra:
        print("  " + ", ".join(extra))


# ---------------------------------------------------------------------- eval

def cmd_eval(args) -> int:
    sets = _check_sets(args.set)
    config = _check_config(args.config)
    band = _band(args.band)
    run_fn = runner.get_runner(args.transport)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="satmd-eval-") as tmp:
        out_dir = args.keep or tmp
        os.makedirs(out_dir, exist_ok=True)
        run = run_fn(args.model, sets, config, out_dir)
        d = _result(run, band, args.analysis_rate, transport=args.transport)
    d["total_wall_s"] = time.perf_counter() - t0
    _warn(d)
    if args.json:
        print(json.dumps(_public(d)))
    else:
        _print_one(d)
    return 0


# ---------------------------------------------------------------------- run-all

def _run_and_analyse(run_fn, model, sets, config, out_dir, band, rate):
    t0 = time.perf_counter()
    try:
        run = run_fn(model, sets, config, out_dir)
        return _result(run, band, rate, time.perf_counter() - t0)
    except (runner.EmuError, frm.AnalysisError, rundata.RunDataError) as e:
        return {"model": model, "error": str(e)}


def cmd_run_all(args) -> int:
    from concurrent.futures import ThreadPoolExecutor

    sets = _check_sets(args.set)
    config = _check_config(args.config)
    band = _band(args.band)
    run_fn = runner.get_runner(args.transport)
    os.makedirs(args.out, exist_ok=True)
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        futs = [ex.submit(_run_and_analyse, run_fn, m, sets, config, args.out, band,
                          args.analysis_rate) for m in args.models]
        results = [f.result() for f in futs]
    total = time.perf_counter() - t0
    for d in results:
        d["transport"] = args.transport
    ok = [d for d in results if "error" not in d]
    failed = [d for d in results if "error" in d]
    for d in ok:
        _warn(d)

    rate = ok[0]["analysis_rate_hz"] if ok else None
    print(f"satmd run-all: {len(args.models)} models, transport {args.transport}, "
          f"analysis rate {_fmt(rate, 0)} Hz, band {band[0]:g} <= r <= {band[1]:g}")
    hdr = f"{'model':<10}{'I1':>8}{'thesis':>8}{'dev':>9}   {'I2':>7}{'thesis':>8}{'dev':>9}   {'wall_s':>7}"
    print(hdr)
    print("-" * len(hdr))
    for d in results:
        if "error" in d:
            print(f"{d['model']:<10}  FAILED: {d['error']}")
            continue
        th = d.get("thesis") or {}
        dev = d.get("deviation_pct") or {}
        print(f"{d['model']:<10}{d['I1']:>8.2f}{_fmt(th.get('I1')):>8}{_fmt_pct(dev.get('I1')):>9}"
              f"   {d['I2']:>7.3f}{_fmt(th.get('I2')):>8}{_fmt_pct(dev.get('I2')):>9}"
              f"   {d.get('wall_s', float('nan')):>7.2f}")
    by_model = {d["model"]: d for d in ok}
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
    if ok:
        from . import plot
        png = os.path.join(args.out, "frm.png")
        plot.frm_plot([(d["model"], *d["_curve"], d["I1"], d["I2"]) for d in ok], png,
                      band=band, rate_hz=rate, yscale=args.yscale)
        print(f"wrote {png}")
    doc = {"models": [_public(d) for d in results], "total_wall_s": total, **summary}
    with open(os.path.join(args.out, "indices.json"), "w") as fh:
        json.dump(doc, fh, indent=1)
    print(f"total wall time {total:.1f} s")
    if args.json:
        print(json.dumps(doc))
    return 1 if failed else 0


# ---------------------------------------------------------------------- sweep

def cmd_sweep(args) -> int:
    """One model, one key, several values: I1/I2 for each (e.g. tuning controller.w)."""
    from concurrent.futures import ThreadPoolExecutor

    sets = _check_sets(args.set)
    config = _check_config(args.config)
    band = _band(args.band)
    run_fn = runner.get_runner(args.transport)
    if "=" in args.key:
        raise UsageError(f"{PROG}: error: sweep KEY: '{args.key}' must be a key, e.g. "
                         f"controller.w (values follow it)")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="satmd-sweep-") as tmp:
        def one(i_v):
            i, v = i_v
            d = os.path.join(tmp, str(i))
            os.makedirs(d)
            return _run_and_analyse(run_fn, args.model, sets + [f"{args.key}={v}"], config,
                                    d, band, args.analysis_rate)
        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
            results = list(ex.map(one, enumerate(args.values)))
    bad = [d for d in results if "error" in d]
    if bad and all("error" in d for d in results):
        raise runner.EmuError(bad[0]["error"], 2)
    rows = []
    print(f"satmd sweep: {args.model}, {args.key} over {len(args.values)} values "
          f"(analysis rate {_fmt(next((d['analysis_rate_hz'] for d in results if 'I1' in d), None), 0)} Hz)")
    print(f"{args.key:>16}{'I1':>9}{'I2':>9}")
    for v, d in zip(args.values, results):
        if "error" in d:
            print(f"{v:>16}  FAILED: {d['error']}")
            continue
        rows.append({"value": v, "I1": d["I1"], "I2": d["I2"], "r_peak": d["r_peak"]})
        print(f"{v:>16}{d['I1']:>9.3f}{d['I2']:>9.3f}")
    doc = {"model": args.model, "key": args.key, "rows": rows,
           "total_wall_s": time.perf_counter() - t0}
    if rows:
        b1 = min(rows, key=lambda r: r["I1"])
        b2 = min(rows, key=lambda r: r["I2"])
        doc.update(best_I1=b1, best_I2=b2)
        print(f"best I1: {args.key}={b1['value']} (I1 {b1['I1']:.3f}, I2 {b1['I2']:.3f}); "
              f"best I2: {args.key}={b2['value']} (I1 {b2['I1']:.3f}, I2 {b2['I2']:.3f})")
    if args.json:
        print(json.dumps(doc))
    return 1 if bad else 0


# ---------------------------------------------------------------------- analyze / plot

def _load_runs(paths, args):
    out = []
    for p in paths:
        if not os.path.exists(p) and not os.path.exists(p + ".npy"):
            raise UsageError(f"{PROG}: error: cannot read '{p}': no such file")
        try:
            out.append(runner.load(p, allow_gaps=args.allow_gaps))
        except rundata.RunDataError as e:
            raise UsageError(f"{PROG}: error: {e}") from None
    return out


def _rms_block(run: rundata.RunData, settle_s: float) -> dict:
    """Steady-state RMS of the primary's velocity and displacement: over the whole run
    after settling, and per controller setting when the log records changes (ctrl_status:
    e.g. a live change of w at a fixed excitation frequency)."""
    t = run["t_s"]
    epochs = run.meta.get("ctrl_epochs") or []
    edges = [t[0]] + [e["t_from_s"] for e in epochs[1:]] + [t[-1] + 1e-9]
    xd = frm.segment_rms(t, run["xd_mps"], edges, settle_s)
    x = frm.segment_rms(t, run["x_m"], edges, settle_s)
    spans = []
    for i, ((a, b, v), (_, _, d)) in enumerate(zip(xd, x)):
        e = epochs[i] if i < len(epochs) else {}
        spans.append({"t_from_s": float(a), "t_to_s": float(min(b, t[-1])),
                      "law": e.get("law"), "w_per_s": e.get("w_per_s"),
                      "xd_rms_mps": v, "x_rms_m": d})
    return {"settle_s": settle_s, "spans": spans}


def _print_rms(rb: dict):
    print(f"  steady-state RMS (each span after {rb['settle_s']:g} s settling):")
    print(f"    {'from_s':>8}{'to_s':>8}  {'law':<8}{'w_1/s':>9}{'xd mm/s':>10}{'x mm':>9}")
    for sp in rb["spans"]:
        v = "-" if sp["xd_rms_mps"] is None else f"{1e3 * sp['xd_rms_mps']:.3f}"
        d = "-" if sp["x_rms_m"] is None else f"{1e3 * sp['x_rms_m']:.4f}"
        w = "-" if sp["w_per_s"] is None else f"{sp['w_per_s']:g}"
        print(f"    {sp['t_from_s']:>8.2f}{sp['t_to_s']:>8.2f}  {str(sp['law'] or '-'):<8}"
              f"{w:>9}{v:>10}{d:>9}")


def cmd_analyze(args) -> int:
    band = _band(args.band)
    runs = _load_runs(args.logs, args)
    results = [_result(r, band, args.analysis_rate, transport="log") for r in runs]
    for run, d in zip(runs, results):
        if args.rms or d["params"].get("excitation.kind") == "sine":
            d["rms"] = _rms_block(run, args.settle)
    for d in results:
        _warn(d)
    if args.plot != "none":
        from . import plot
        sine = all(d["params"].get("excitation.kind") == "sine" for d in results)
        png = args.plot or (os.path.splitext(args.logs[0])[0] +
                            (".rms.png" if sine else ".frm.png"))
        if sine:  # the FRM of a fixed-frequency run means nothing: RMS against time
            f_hz = results[0]["params"].get("excitation.freq_hz")
            plot.rms_plot([(d["model"], r["t_s"], r["xd_mps"], d["rms"]["spans"])
                           for r, d in zip(runs, results)], png,
                          title=f"Primary velocity RMS, sine {f_hz:g} Hz" if f_hz else None)
        else:
            plot.frm_plot([(d["model"], *d["_curve"], d["I1"], d["I2"]) for d in results], png,
                          band=band, rate_hz=results[0]["analysis_rate_hz"],
                          yscale=args.yscale)
    if args.json:
        pub = [_public(d) for d in results]
        for d in pub:
            if args.brief:
                d.pop("params", None)
            if args.plot != "none":
                d["plot"] = png
        print(json.dumps(pub[0] if len(pub) == 1 else {"runs": pub}))
    else:
        for d in results:
            _print_one(d)
            if "rms" in d:
                _print_rms(d["rms"])
        if args.plot != "none":
            print(f"wrote {png}")
    return 0


def cmd_plot(args) -> int:
    args.plot = args.out
    args.json = False
    args.brief = False
    args.allow_gaps = False
    args.rms = False
    args.settle = 3.0
    return cmd_analyze(args)


# ---------------------------------------------------------------------- listings

def cmd_passthrough(args) -> int:
    p = runner.rig_emu([args.cmd] + (["--json"] if args.json else []))
    sys.stdout.write(p.stdout)
    return 0


# ---------------------------------------------------------------------- main

def _add_common(p, sweep=True):
    p.add_argument("--band", nargs=2, metavar=("R_LO", "R_HI"), default=frm.DEFAULT_BAND,
                   help="index band in r = f/f_primary (default 0.5 1.5; the rig used 0.6 1.4)")
    p.add_argument("--analysis-rate", type=float, default=None, metavar="HZ",
                   help="resample to this rate before the 8192-point estimate "
                        "(default: the data's rate, rig-emu writes 2000 Hz)")
    if sweep:
        p.add_argument("--config", metavar="FILE.toml", help="parameter file passed to rig-emu")
        p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="override one parameter (repeatable); see `satmd params`")
        p.add_argument("--transport", default="inproc", choices=sorted(runner.RUNNERS),
                       help="inproc: rig-emu alone; lcm: emulator + firmware over LCM")


def make_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog=PROG, description="satmd: evaluate the semi-active TMD against the "
                                        "thesis's indices I1/I2 (see tools/README.md)")
    sub = ap.add_subparsers(dest="cmd", metavar="COMMAND", required=True, parser_class=_Parser)

    p = sub.add_parser("eval", help="run one closed-loop sweep and print I1, I2")
    p.add_argument("--model", default=DEFAULT_MODEL, help=f"model name (default {DEFAULT_MODEL})")
    p.add_argument("--json", action="store_true", help="last stdout line: one JSON object")
    p.add_argument("--keep", metavar="DIR", help="keep the run's files in DIR")
    _add_common(p)
    p.set_defaults(fn=cmd_eval)

    p = sub.add_parser("run-all", help="all reference models + fw-davbg, table and out/frm.png")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--models", nargs="+", default=list(reference.ALL_MODELS))
    p.add_argument("--jobs", type=int, default=2, help="sweeps in parallel (default 2)")
    p.add_argument("--json", action="store_true", help="also print all results as one JSON line")
    p.add_argument("--yscale", default="auto", choices=("auto", "linear", "log"))
    _add_common(p)
    p.set_defaults(fn=cmd_run_all)

    p = sub.add_parser("sweep", help="one key over several values: I1/I2 each (tuning)")
    p.add_argument("key", metavar="KEY", help="parameter key, e.g. controller.w")
    p.add_argument("values", nargs="+", metavar="VALUE")
    p.add_argument("--model", default=DEFAULT_MODEL, help=f"model name (default {DEFAULT_MODEL})")
    p.add_argument("--jobs", type=int, default=2, help="sweeps in parallel (default 2)")
    p.add_argument("--json", action="store_true", help="last stdout line: one JSON object")
    _add_common(p)
    p.set_defaults(fn=cmd_sweep)

    p = sub.add_parser("analyze", help="indices and plot from a run's data (.npy+.json or .lcm)")
    p.add_argument("logs", nargs="+", metavar="LOG")
    p.add_argument("--json", action="store_true")
    p.add_argument("--brief", action="store_true", help="omit params from the JSON")
    p.add_argument("--plot", metavar="PNG", default=None,
                   help="plot file (default LOG.frm.png; 'none' for no plot)")
    p.add_argument("--yscale", default="auto", choices=("auto", "linear", "log"))
    p.add_argument("--rms", action="store_true",
                   help="also steady-state RMS of x and x' per controller setting "
                        "(automatic for excitation.kind=sine)")
    p.add_argument("--settle", type=float, default=3.0, metavar="S",
                   help="RMS: seconds skipped after the start and each setting change")
    p.add_argument("--allow-gaps", action="store_true",
                   help="LCM log: interpolate across gaps too long to reconstruct (warns)")
    _add_common(p, sweep=False)
    p.set_defaults(fn=cmd_analyze)

    p = sub.add_parser("plot", help="plot several runs' FRM on one axis")
    p.add_argument("logs", nargs="+", metavar="RUN")
    p.add_argument("--out", required=True, metavar="PNG")
    p.add_argument("--yscale", default="auto", choices=("auto", "linear", "log"))
    _add_common(p, sweep=False)
    p.set_defaults(fn=cmd_plot)

    lcm_set.add_parser(sub)  # `set`: online parameters over LCM

    for name in ("params", "models"):
        p = sub.add_parser(name, help=f"list the emulator's {name} (rig-emu {name})")
        p.add_argument("--json", action="store_true")
        p.set_defaults(fn=cmd_passthrough)
    return ap


def main(argv=None) -> int:
    try:
        args = make_parser().parse_args(argv)
        return args.fn(args)
    except UsageError as e:
        print(str(e), file=sys.stderr)
        return 2
    except runner.EmuError as e:
        print(str(e), file=sys.stderr)
        return 2 if e.status == 2 else 1
    except (frm.AnalysisError, rundata.RunDataError) as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
