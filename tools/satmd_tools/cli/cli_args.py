"""Argument checks shared by the ./satmd subcommands: bad input is one line, exit status 2."""

from __future__ import annotations

import argparse
import os

DEFAULT_MODEL = "fw-davbg"
PROG = "satmd"


class UsageError(Exception):
    """Bad input from the user: printed as one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    # argparse prints usage plus the message; the contract is one clear line.
    def error(self, message):
        raise UsageError(f"{self.prog}: error: {message} (see `{self.prog} --help`)")


def check_band(values):
    from ..analysis import frm
    lo, hi = values
    try:
        return frm._check_band((float(lo), float(hi)))
    except (ValueError, frm.AnalysisError) as e:
        raise UsageError(f"{PROG}: error: --band {lo} {hi}: {e}") from None


def check_sets(sets):
    for s in sets:
        key, eq, val = s.partition("=")
        if not eq or not key.strip() or not val.strip():
            raise UsageError(f"{PROG}: error: --set '{s}': expected KEY=VALUE, "
                             f"e.g. --set controller.w_per_s=115")
    return list(sets)


def check_config(path):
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


def add_common(p, sweep=True):
    from ..analysis import frm
    from ..run import runner  # the commands that run or analyse: not every command's start-up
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
