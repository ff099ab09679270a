"""./satmd: evaluate, sweep, analyse and list (the commands: tools/README.md, `./satmd --help`).

Exit status: 0 success, 2 bad input (one line on stderr naming what), 1 other failure.
The subcommands live in cli_runs, cli_analyze, cli_study, cli_suite and the live/ modules;
this module only puts the parser together and maps errors to exit codes.
"""

from __future__ import annotations

import argparse
import sys

from .cli_args import PROG, Parser, UsageError

# A command line builds only its command's parser, with that module's imports: ./satmd
# sweep does not import LCM, CAN or the dashboard, ./satmd set not the analysis, and numpy
# comes at its first use (satmd_tools._lazy). `./satmd --help`, an option first or an
# unknown command build the whole parser. Every command, in the order --help lists them:
COMMANDS = ("eval", "run-all", "sweep", "analyze", "plot", "study", "suite", "set", "live",
            "log", "config", "dashboard", "params", "models")
# the multi-run commands (the fast path, satmd_tools.multirun)
RUN_COMMANDS = ("eval", "run-all", "sweep")


def cmd_passthrough(args) -> int:
    from ..run import runner
    p = runner.rig_emu([args.cmd] + (["--json"] if args.json else []))
    sys.stdout.write(p.stdout)
    return 0


def _command(argv) -> str | None:
    """The subcommand of argv (its first word), or None when an option comes first."""
    argv = sys.argv[1:] if argv is None else argv
    return argv[0] if argv and not argv[0].startswith("-") else None


def make_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of `command` alone when it is one of COMMANDS, else the whole parser."""
    ap = Parser(prog=PROG, description="satmd: evaluate the semi-active TMD against the "
                                       "thesis's indices I1/I2 (see tools/README.md)")
    sub = ap.add_subparsers(dest="cmd", metavar="COMMAND", required=True, parser_class=Parser)
    known = command in COMMANDS

    def want(*names):
        return not known or command in names

    if want("eval", "run-all", "sweep"):
        from . import cli_runs
        cli_runs.add_parsers(sub)
    if want("analyze", "plot"):
        from . import cli_analyze
        cli_analyze.add_parsers(sub)
    if want("study"):
        from . import cli_study
        cli_study.add_parser(sub)  # grids, optimisations, Monte Carlo
    if want("suite"):
        from . import cli_suite
        cli_suite.add_parser(sub)  # the scenario suite, every model side by side
    if want("set"):
        from ..live import lcm_set
        lcm_set.add_parser(sub)  # online parameters over LCM
    if want("live", "log"):
        from .. import live
        live.add_parsers(sub)  # a real-time loop to tune by hand
    if want("config"):
        from ..live import lcm_config
        lcm_config.add_parser(sub)  # the controller's whole configuration over LCM
    if want("dashboard"):
        from ..live import dashboard
        dashboard.add_parser(sub)  # the live loop in a browser (127.0.0.1)
    if want("config", "set"):
        from ..live import can_config
        can_config.extend(sub)  # `config --can IFACE`, `set --can IFACE`: the same over CAN
    for name in ("params", "models"):
        if want(name):
            p = sub.add_parser(name, help=f"list the emulator's {name} (rig-emu {name})")
            p.add_argument("--json", action="store_true")
            p.set_defaults(fn=cmd_passthrough)
    return ap


def main(argv=None) -> int:
    try:
        args = make_parser(_command(argv)).parse_args(argv)
        return args.fn(args)
    except UsageError as e:
        print(str(e), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except Exception as e:
        from .. import live
        from ..analysis import frm, rundata
        from ..run import runner  # already imported by any command that raises these
        if isinstance(e, live.LiveError):  # no live loop to join (set, config, log)
            print(f"{PROG}: error: {e}", file=sys.stderr)
            return 1
        if isinstance(e, runner.EmuError):
            print(str(e), file=sys.stderr)
            return 2 if e.status == 2 else 1
        if isinstance(e, (frm.AnalysisError, rundata.RunDataError)):
            print(f"{PROG}: error: {e}", file=sys.stderr)
            return 2
        if isinstance(e, BrokenPipeError):
            return 0
        if isinstance(e, OSError):  # a write error (disk full, read-only, ...): the output is incomplete
            where = f"'{e.filename}'" if e.filename else "output"
            print(f"{PROG}: error: cannot write {where}: {e.strerror or e}", file=sys.stderr)
            return 1
        raise


if __name__ == "__main__":
    sys.exit(main())
