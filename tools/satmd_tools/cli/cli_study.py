"""./satmd study FILE.toml: run a grid, an optimisation or a Monte Carlo study.

Results go to DIR (default out/study/<name>): Parquet parts written as runs finish,
results.parquet (and results.csv with --csv) at the end; a rerun skips the runs already
there. Progress is on stderr; the best point and a short table on stdout at the end.
The study file format: tools/README.md, "Studies", and the examples/ folder.
"""

from __future__ import annotations

import math
import os
import sys

from .cli_args import PROG, UsageError


def _cell(v) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return "-"
        return str(int(v)) if v.is_integer() and abs(v) >= 1e4 else f"{v:.4g}"
    return str(v)


def _print_table(rows, cols, out=None):
    out = out or sys.stdout
    cells = [[_cell(r[c]) for c in cols] for _, r in rows.iterrows()]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(cols)]
    print("  ".join(c.rjust(w) for c, w in zip(cols, widths)), file=out)
    for row in cells:
        print("  ".join(v.rjust(w) for v, w in zip(row, widths)), file=out)


def summarise(df, spec, out=None) -> None:
    """The best point and a short table: the 10 best rows (grid, optimisation) or the
    distribution of each index (Monte Carlo)."""
    from ..study.runner import best_row
    out = out or sys.stdout
    weights = spec.objective
    a = df.attrs
    print(f"satmd study: {spec.name} ({spec.kind}, {spec.model}): {a.get('n_points', len(df))} "
          f"points, {a.get('n_evaluated', '?')} run, {a.get('n_skipped', 0)} from the store, "
          f"{a.get('wall_s', float('nan')):.1f} s", file=out)
    if "message" in a:
        print(f"optimiser: {a['message']}", file=out)
    n_err = int(df["error"].notna().sum()) if "error" in df else 0
    if n_err:
        first = df.loc[df["error"].notna(), "error"].iloc[0]
        print(f"{n_err} runs failed, e.g.: {first}", file=out)
    best = best_row(df, weights)
    indices = [ix for ix in dict.fromkeys(list(weights) + list(spec.indices)) if ix in df]
    if best is None:
        print("no successful run", file=out)
        return
    objectives = spec.objectives
    if objectives and df[objectives[0]].notna().any():  # several: the front's lowest first
        best = df.loc[df[objectives[0]].idxmin()]
    pt = ", ".join(f"{k}={_cell(best[k])}" for k in spec.varied)
    vals = ", ".join(f"{ix} {_cell(best[ix])}" for ix in indices)
    print(f"best ({' + '.join(f'{w:g}*{k}' if w != 1 else k for k, w in weights.items())}): "
          if not objectives else f"lowest {objectives[0]} on the front: ", end="", file=out)
    print(f"{pt}: {vals} (point {int(best['point'])})", file=out)
    ok = df[df["error"].isna()] if "error" in df else df
    from ..study import kinds
    kinds.of(spec).summary(_Summary(df, ok, spec, indices, out))


class _Summary:
    """The parts a kind's summary (study/kind_*.py summary(s)) is made of."""

    def __init__(self, df, ok, spec, indices, out):
        self.df, self.ok, self.spec, self.indices, self.out = df, ok, spec, indices, out

    def table(self, rows, cols):
        _print_table(rows, cols, self.out)

    def collapse(self, rows):
        from ..study import insight
        return insight.collapse(rows, self.indices)

    def inert(self):
        from ..study import insight
        for key, why in insight.inert(self.ok, self.spec.varied, self.indices).items():
            print(f"inert: {key}: {why}", file=self.out)

    def importance(self):
        """Main-effect shares of the first index, with two or more keys and 8 runs."""
        from ..study import insight
        varied, ix = self.spec.varied, self.indices[0]
        if len(varied) >= 2 and len(self.ok) >= 8:
            imp = insight.importances(self.ok, varied, ix)
            print(f"importance (main-effect share of the variance of {ix}): " +
                  ", ".join(f"{k} {100 * v:.0f} %" for k, v in imp.items()), file=self.out)

    def front(self, objectives):
        """The Pareto front over several objectives, the best of the first one first."""
        from ..study.report import pareto_mask
        ok = self.ok
        print(f"Pareto front over {' and '.join(objectives)} "
              f"({len(self.df.attrs.get('pareto') or [])} trials, best {objectives[0]} first):",
              file=self.out)
        front = ok[pareto_mask(ok[objectives[0]], ok[objectives[1]])] if len(objectives) == 2 \
            else ok
        front, n_dup = self.collapse(front.sort_values(objectives[0]))
        self.table(front, ["point", *self.spec.varied, *self.indices])
        if n_dup:
            print(f"({n_dup} rows with the same indices as one above not shown)", file=self.out)

    def ranked(self):
        """The 10 best runs by the objective (runs with equal indices collapsed)."""
        ok = self.ok
        obj = sum(w * ok[ix] for ix, w in self.spec.objective.items())
        ranked, n_dup = self.collapse(ok.loc[obj.sort_values().index])
        print("the 10 best:" if len(ranked) > 10 else "all runs, best first:", file=self.out)
        self.table(ranked.head(10), ["point", *self.spec.varied, *self.indices])
        if n_dup:
            print(f"({n_dup} rows with the same indices as a better-listed one collapsed)",
                  file=self.out)


def cmd_study(args) -> int:
    from ..study import SpecError, load
    try:
        spec = load(args.file)
    except SpecError as e:
        raise UsageError(f"{PROG}: error: {e}") from None
    from ..study import run_study  # pandas and the runner: only for a file load() took
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"{PROG}: error: --workers {args.workers}: allowed: an integer >= 1")
    if args.scheduler and not args.scheduler.startswith("tcp://"):
        raise UsageError(f"{PROG}: error: --scheduler {args.scheduler}: allowed: "
                         f"tcp://HOST:PORT")
    kind = args.executor  # None: local on one machine, dask with --scheduler
    try:
        df = run_study(spec, kind, out_dir=args.out, workers=args.workers,
                       scheduler=args.scheduler, progress=not args.quiet, csv=args.csv)
    except ValueError as e:  # the executor's refusal (e.g. an unreachable --scheduler)
        raise UsageError(f"{PROG}: error: {e}") from None
    except KeyboardInterrupt as e:  # Ctrl-C: one line, what is stored (StudyInterrupted)
        print(f"{PROG} study: {str(e) or 'interrupted; rerun to resume'}", file=sys.stderr)
        # out at once: the store is flushed and the executor closed (run_study's finally);
        # pyarrow's thread pool, torn down at interpreter exit after a Ctrl-C, can abort
        # the process ("terminate called without an active exception", SIGABRT: seen in
        # a clean-clone make test; apache/arrow#34314 describes the same abort at exit)
        main = sys.modules.get("__main__")
        if getattr(getattr(main, "__spec__", None), "name", "") == "satmd_tools.cli.__main__":
            sys.stdout.flush()  # the ./satmd process only (a notebook's kernel lives on)
            sys.stderr.flush()
            os._exit(130)
        return 130
    summarise(df, spec)
    for what, path in df.attrs.get("paths", {}).items():
        print(f"wrote {path}")
    if args.report:
        from ..study import report
        for path in report.make_report(df, spec, df.attrs["out_dir"], fmt=args.format):
            print(f"wrote {path}")
    if "error" in df and df["error"].notna().all() and len(df):
        return 1
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("study", help="run a study file: grid, optimisation or Monte Carlo "
                                     "(Parquet results, resumable)")
    p.add_argument("file", metavar="FILE.toml", help="the study file (examples/*.toml)")
    p.add_argument("--out", metavar="DIR", help="result folder (default out/study/<name>)")
    p.add_argument("--executor", choices=("dask", "local", "serial"),
                   help="local: a process pool (the default on one machine: the fastest, "
                        "measured in docs/studies.md); dask: --scheduler's cluster, or an "
                        "embedded LocalCluster; serial: this process (default with "
                        "--scheduler: dask)")
    p.add_argument("--workers", type=int, metavar="N", help="worker processes "
                                                             "(default: the CPU count)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="an existing Dask "
                                                                   "scheduler to run on")
    p.add_argument("--report", action="store_true", help="draw the study's plots "
                                                         "(satmd_tools.study.report)")
    p.add_argument("--format", choices=("pdf", "svg", "png"), default="pdf",
                   help="--report's figure format (default pdf: vector, for papers)")
    p.add_argument("--csv", action="store_true", help="also write results.csv")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(fn=cmd_study)
