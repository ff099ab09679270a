"""./satmd's start-up imports only what the command uses (issue 18): `./satmd set` sends
its change without importing numpy (0.13-0.25 s of its start-up before), `./satmd sweep`'s
own process neither (the workers analyse), and each command's own parser is the one the
whole parser holds."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ENV = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "tools"))


def _py(code: str):
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=ENV, cwd=ROOT, timeout=120)


def test_set_sends_without_importing_numpy():
    # memq:// (in process, no packet leaves it): no controller answers, so exit status 1
    p = _py("import sys; from satmd_tools import cli; "
            "rc = cli.main(['set', 'w=115', '--lcm-url', 'memq://', '--timeout', '0.05']); "
            "print(rc, 'numpy' in sys.modules)")
    assert p.stdout.split() == ["1", "False"], (p.stdout, p.stderr)
    assert "published w_per_s=115" in p.stderr and "no answer for w_per_s" in p.stderr


def test_a_bad_set_is_refused_without_importing_numpy():
    p = _py("import sys; from satmd_tools import cli; "
            "rc = cli.main(['set', 'w=1e9', '--lcm-url', 'memq://']); "
            "print(rc, 'numpy' in sys.modules)")
    assert p.stdout.split() == ["2", "False"], (p.stdout, p.stderr)
    assert "set 'w=1e9': w_per_s=1e9 outside 0 .. " in p.stderr, p.stderr


def test_sweep_process_does_not_import_numpy():
    p = _py("import sys; from satmd_tools import cli; "
            "rc = cli.main(['sweep', 'controller.w_per_s', '15', '115', '--json']); "
            "print(rc, 'numpy' in sys.modules)")
    assert p.stdout.split()[-2:] == ["0", "False"], (p.stdout, p.stderr)
    assert p.stdout.count("FAILED") == 0 and "best I1: controller.w_per_s=" in p.stdout


def test_every_command_has_its_own_parser_equal_to_the_whole_parsers():
    from satmd_tools import cli
    whole = cli.make_parser()
    sub = next(a for a in whole._actions if a.dest == "cmd")
    assert tuple(sub.choices) == cli.COMMANDS  # a new command is listed in cli.COMMANDS
    for name in cli.COMMANDS:
        own = cli.make_parser(name)
        own_sub = next(a for a in own._actions if a.dest == "cmd")
        # its own, with those registered by the same module (eval, run-all, sweep)
        assert name in own_sub.choices and len(own_sub.choices) < len(sub.choices), name
        assert own_sub.choices[name].format_help() == sub.choices[name].format_help(), name


@pytest.mark.parametrize("argv", [["set", "--help"], ["sweep", "--help"], ["--help"]])
def test_help_starts_without_numpy(argv):
    p = _py("import sys; from satmd_tools import cli\n"
            f"try:\n    cli.main({argv!r})\nexcept SystemExit:\n    pass\n"
            "print('numpy' in sys.modules, file=sys.stderr)")
    assert p.stderr.split()[-1] == "False", p.stderr
    assert "usage: satmd" in p.stdout
