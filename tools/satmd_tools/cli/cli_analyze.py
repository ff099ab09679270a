"""./satmd analyze and plot: indices, RMS and plots from a run's files (.npy+.json or .lcm)."""

from __future__ import annotations

import json
import os

from ..analysis import frm, logcheck, paramspans, rundata
from ..run import runner
from .cli_args import PROG, UsageError, add_common, check_band
from .results import print_one, public, result, warn


def _load_runs(paths, args):
    out = []
    for p in paths:
        if os.path.isdir(p):
            raise UsageError(f"{PROG}: error: cannot read '{p}': is a directory")
        if not os.path.exists(p) and not os.path.exists(p + ".npy"):
            raise UsageError(f"{PROG}: error: cannot read '{p}': no such file")
        try:
            out.append(runner.load(p, allow_gaps=args.allow_gaps,
                                   allow_partial=args.allow_partial))
        except rundata.RunDataError as e:
            raise UsageError(f"{PROG}: error: {e}") from None
    return out


def _band_for(run, band, args):
    """The index band: the requested one, or for an incomplete run (--allow-partial) the
    part of it the samples cover; an error if they cover none of it."""
    if not run.meta.get("incomplete"):
        return band
    rate = args.analysis_rate or run.rate_hz
    lo, hi = logcheck.covered_band(run, band, frm.NPERSEG / rate)
    if not hi > lo:
        raise UsageError(f"{PROG}: error: '{run.source}': incomplete and its samples cover "
                         f"none of the band {band[0]:g} <= r <= {band[1]:g}")
    return lo, hi


def _check_plot_path(png: str):
    d = os.path.dirname(os.path.abspath(png))
    parent = d
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent) or (os.path.exists(d) and not os.path.isdir(d)):
        raise UsageError(f"{PROG}: error: --plot '{png}': '{parent}' is not a directory")
    if not os.path.isdir(d):
        raise UsageError(f"{PROG}: error: --plot '{png}': no directory '{d}'")
    if os.path.isdir(png):
        raise UsageError(f"{PROG}: error: --plot '{png}': is a directory")


def _rms_block(run: rundata.RunData, settle_s: float, pspans=None) -> dict:
    """Steady-state RMS of the primary's velocity and displacement: over the whole run
    after settling, and per controller setting when the log records changes: at every
    change the controller announced (the spans of param_spans: a cmd_on_V change or a
    reinit splits as a change of w does), else at each law / w change of its ctrl_status."""
    t = run["t_s"]
    epochs = run.meta.get("ctrl_epochs") or []
    if pspans and run.meta.get("param_changes"):
        epochs = [{"t_from_s": sp["t_from_s"], "law": sp["in_force"].get("law"),
                   "w_per_s": sp["in_force"].get("w_per_s"),
                   "changed": [f"{c['key']} {c['old']} -> {c['new']}" for c in sp["changed"]]}
                  for sp in pspans]
    edges = [t[0]] + [e["t_from_s"] for e in epochs[1:]] + [t[-1] + 1e-9]
    xd = frm.segment_rms(t, run["xd_mps"], edges, settle_s)
    x = frm.segment_rms(t, run["x_m"], edges, settle_s)
    spans = []
    for i, ((a, b, v), (_, _, d)) in enumerate(zip(xd, x)):
        e = epochs[i] if i < len(epochs) else {}
        spans.append({"t_from_s": float(a), "t_to_s": float(min(b, t[-1])),
                      "law": e.get("law"), "w_per_s": e.get("w_per_s"),
                      "xd_rms_mps": v, "x_rms_m": d,
                      **({"changed": e["changed"]} if e.get("changed") else {})})
    return {"settle_s": settle_s, "spans": spans}


def _print_rms(rb: dict):
    print(f"  steady-state RMS (each span after {rb['settle_s']:g} s settling):")
    print(f"    {'from_s':>8}{'to_s':>8}  {'law':<8}{'w_1/s':>9}{'xd mm/s':>10}{'x mm':>9}")
    for sp in rb["spans"]:
        v = "-" if sp["xd_rms_mps"] is None else f"{1e3 * sp['xd_rms_mps']:.3f}"
        d = "-" if sp["x_rms_m"] is None else f"{1e3 * sp['x_rms_m']:.4f}"
        w = "-" if sp["w_per_s"] is None else f"{sp['w_per_s']:g}"
        print(f"    {sp['t_from_s']:>8.2f}{sp['t_to_s']:>8.2f}  {str(sp['law'] or '-'):<8}"
              f"{w:>9}{v:>10}{d:>9}" + (f"  after {', '.join(sp['changed'])}"
                                          if sp.get("changed") else ""))


def _draw(args, runs, results, band) -> str:
    """The plot file: FRM, or RMS against time for fixed-frequency runs. A write error
    (disk full ...) names the file."""
    from ..analysis import plot  # matplotlib: imported only when a plot is drawn
    sine = all("I1" not in d for d in results)  # no FRM (tones, dwells, narrow random)
    png = args.plot or (os.path.splitext(args.logs[0])[0] + (".rms.png" if sine else ".frm.png"))
    _check_plot_path(png)
    from ..analysis.figures import FigureError, check_format, with_format
    try:
        fmt = check_format(getattr(args, "format", None), png)
    except FigureError as e:
        raise UsageError(f"{PROG}: error: {e}") from None
    if not png.lower().endswith("." + fmt):
        png = with_format(png, fmt)
    labels = getattr(args, "label", None) or []
    if len(labels) > len(results):
        raise UsageError(f"{PROG}: error: --label given {len(labels)} times for "
                         f"{len(results)} runs; allowed: at most one per run, in order")
    try:
        if sine:  # the FRM of a fixed-frequency run means nothing: RMS against time
            f_hz = (results[0]["params"].get("excitation.freq_hz")
                    if results[0]["params"].get("excitation.kind") == "sine"
                    and not float(results[0]["params"].get("excitation.amplitude2_n", 0) or 0)
                    else None)
            plot.rms_plot([(d["model"], r["t_s"], r["xd_mps"], d["rms"]["spans"])
                           for r, d in zip(runs, results)], png,
                          title=f"Primary velocity RMS, sine {f_hz:g} Hz" if f_hz else None)
        else:
            plot.frm_plot([(d["model"], *d["_curve"], d["I1"], d["I2"]) for d in results], png,
                          band=band, rate_hz=results[0]["analysis_rate_hz"],
                          yscale=args.yscale, title=getattr(args, "title", None),
                          labels=getattr(args, "label", None),
                          fmt=getattr(args, "format", None))
    except OSError as e:
        raise OSError(e.errno, e.strerror or str(e), png) from None
    return png


def cmd_analyze(args) -> int:
    if getattr(args, "follow", False):  # `plot` comes here too, without the option
        from ..live.lcm_follow import cmd_follow
        return cmd_follow(args)
    if not args.logs:
        raise UsageError(f"{PROG}: error: analyze: give a LOG (.npy+.json or .lcm), or --follow for a live loop")
    band = check_band(args.band)
    frm_path = getattr(args, "frm", None)
    if frm_path:
        from .cli_runs import _check_frm
        _check_frm(frm_path)
    runs = _load_runs(args.logs, args)
    results = [result(r, _band_for(r, band, args), args.analysis_rate, transport="log")
               for r in runs]
    for run, d in zip(runs, results):
        if run.meta.get("incomplete"):
            d["incomplete"] = run.meta["incomplete"]
            d["band_requested"] = list(band)
        if run.meta.get("ctrl_start") or run.meta.get("param_changes"):
            # the controller's own parameters, split at its logged changes
            d["controller"] = {"start": run.meta.get("ctrl_start"),
                               "changes": len(run.meta.get("param_changes") or [])}
            d["param_spans"] = paramspans.spans(run, d["band"], args.analysis_rate)
            d["warnings"] += paramspans.rig_mismatch(run)
            if len(d["param_spans"]) > 1:
                d["warnings"].append(
                    f"the controller's parameters changed during the run "
                    f"({d['controller']['changes']} changes): the whole-run indices mix "
                    f"{len(d['param_spans'])} settings; param_spans has each span's")
        if args.rms or "I1" not in d:  # no FRM: the RMS per span is the result
            d["rms"] = _rms_block(run, args.settle, d.get("param_spans"))
    for d in results:
        warn(d)
    png = _draw(args, runs, results, band) if args.plot != "none" else None
    if frm_path:
        from .cli_runs import _write_frm
        _write_frm(frm_path, results)
        for d in results:
            d["frm"] = frm_path
    if args.json:
        pub = [public(d) for d in results]
        for d in pub:
            if args.brief:
                d.pop("params", None)
            if args.plot != "none":
                d["plot"] = png
        print(json.dumps(pub[0] if len(pub) == 1 else {"runs": pub}))
    else:
        for d in results:
            print_one(d)
            if "param_spans" in d:
                paramspans.print_spans(d["param_spans"])
            if "rms" in d:
                _print_rms(d["rms"])
        if args.plot != "none":
            print(f"wrote {png}")
        if frm_path:
            print(f"wrote {frm_path}")
    return 0


def cmd_plot(args) -> int:
    args.plot = args.out
    args.json = False
    args.brief = False
    args.allow_gaps = False
    args.allow_partial = False
    args.rms = False
    args.settle = 3.0
    return cmd_analyze(args)


def add_parsers(sub) -> None:
    p = sub.add_parser("analyze", help="indices and plot from a run's data (.npy+.json or .lcm)")
    p.add_argument("logs", nargs="*", metavar="LOG")
    p.add_argument("--json", action="store_true")
    p.add_argument("--brief", action="store_true", help="omit params from the JSON")
    p.add_argument("--follow", action="store_true",
                   help="no LOG: the live loop's RMS per span from the bus (joins `./satmd live`)")
    p.add_argument("--span", type=float, default=2.0, metavar="S", help="--follow: span [s]")
    p.add_argument("--spans", type=int, default=None, metavar="N",
                   help="--follow: stop after N spans (default: until Ctrl-C or silence)")
    p.add_argument("--idle", type=float, default=10.0, metavar="S",
                   help="--follow: stop after S seconds without a message")
    p.add_argument("--lcm-url", default=None, help="--follow: LCM provider (default: the live loop's)")
    p.add_argument("--plot", metavar="PNG", default=None,
                   help="plot file (default LOG.frm.png; 'none' for no plot)")
    p.add_argument("--yscale", default="auto", choices=("auto", "linear", "log"))
    p.add_argument("--frm", metavar="FILE", help="write the FRM curve of each LOG (r, f_hz, "
                                                 "H, coherence) to FILE.csv or FILE.parquet")
    p.add_argument("--rms", action="store_true",
                   help="also steady-state RMS of x and x' per controller setting "
                        "(automatic for excitation.kind=sine)")
    p.add_argument("--settle", type=float, default=3.0, metavar="S",
                   help="RMS: seconds skipped after the start and each setting change")
    p.add_argument("--allow-gaps", action="store_true",
                   help="LCM log: interpolate across gaps too long to reconstruct (warns)")
    p.add_argument("--allow-partial", action="store_true",
                   help="accept an incomplete run (no end record, cut short, overlapping "
                        "batches, sweep not covered): the indices over the band its samples "
                        "cover only (warns)")
    add_common(p, sweep=False)
    p.set_defaults(fn=cmd_analyze)

    p = sub.add_parser("plot", help="plot several runs' FRM on one axis")
    p.add_argument("logs", nargs="+", metavar="RUN")
    p.add_argument("--out", required=True, metavar="FILE",
                   help="the figure: FILE.pdf, .svg or .png (the format from the extension)")
    p.add_argument("--format", choices=("pdf", "svg", "png"),
                   help="figure format (default: --out's extension)")
    p.add_argument("--title", metavar="TEXT", help="the figure's title (default: none)")
    p.add_argument("--label", action="append", metavar="TEXT",
                   help="the legend name of a RUN (repeat, in RUN order; default the model)")
    p.add_argument("--frm", metavar="FILE", help="also write the curves to FILE.csv|.parquet")
    p.add_argument("--yscale", default="auto", choices=("auto", "linear", "log"))
    add_common(p, sweep=False)
    p.set_defaults(fn=cmd_plot)
