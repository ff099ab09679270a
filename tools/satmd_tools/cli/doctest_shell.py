"""The doc-test: run every shell line of README.md and docs/*.md that is safe to run.

    python -m satmd_tools.cli.doctest_shell [--list] [--timeout S] [FILE.md ...]   (make test-docs)

A shell line is a line of a code block (indented by four spaces after a blank line, or
fenced with ``` / ```sh / ```bash / ```shell / ```console) that starts with a command of
this project: ./satmd, make, build/bin/..., .venv/bin/..., python, dask, sudo, candump,
cansend, mkdir, cd, export, nice (a leading "$ " is dropped; a trailing backslash joins
the next line). Lines of diagrams, formulas and JSON in code blocks are not shell lines.

What is not run, and is counted and listed as skipped:
  * a block marked unsafe: an HTML comment (invisible on the rendered page) on the line
    before the block, or before it with only blank lines between:
        <!-- doctest: skip REASON -->
    e.g. "VM only (SocketCAN)", "long: a 200-run study", "live loop", "runs make test".
    The mark covers the whole block: keep safe and unsafe lines in separate blocks.
  * a synopsis: a line with placeholders ([--option], "...", KEY=VALUE, A|B) is a
    usage line, not a command.
Everything else runs, in order, from the repository root, with bash (set -e per line),
PYTHONPATH=tools, a timeout each (default 300 s). A line fails when its exit status is
not 0; the test then fails naming the file and line. Commands that other branches add to
the docs are picked up as they are: a new long or unsafe block needs its mark.

Each line's result is printed with its wall time and CPU (user + system of its process
tree). At the end: "doc-test: ran N commands from F files in T s (C s CPU), all passed;
skipped S (...)".
"""

from __future__ import annotations

import argparse
import glob
import os
import re
import resource
import subprocess
import sys
import time
from dataclasses import dataclass

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
FILES = ("README.md", "docs/*.md")
COMMAND = re.compile(r"^(\./satmd|make|build/bin/|build[\w-]*/bin/|\.venv/bin/|python3?\b|"
                     r"dask\b|sudo\b|candump\b|cansend\b|mkdir\b|cd\b|export\b|nice\b)")
SKIP_MARK = re.compile(r"<!--\s*doctest:\s*skip\b\s*(.*?)\s*-->")
FENCE = re.compile(r"^```\s*(\w*)")
SHELL_FENCES = ("", "sh", "bash", "shell", "console")
SYNOPSIS = re.compile(r"\[[^\]]*\]|\.\.\.|\bKEY=VALUE\b|\bKEY\b|\bFILE\b|\bDIR\b|"
                      r"\w\|\w|<[A-Za-z_]+>")


@dataclass
class Line:
    file: str
    line: int
    command: str
    skip: str | None = None       # why it is not run


def _strip_comment(cmd: str) -> str:
    """The command without a trailing '# comment' (outside quotes, a rough but safe cut)."""
    out, quote = [], None
    for i, ch in enumerate(cmd):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or cmd[i - 1].isspace()):
            break
        out.append(ch)
    return "".join(out).rstrip()


def blocks(text: str):
    """(first line number, [lines], skip reason or None) of each code block."""
    lines = text.splitlines()
    mark = None
    i = 0
    while i < len(lines):
        ln = lines[i]
        m = SKIP_MARK.search(ln) if not ln.startswith("    ") else None
        if m:
            mark = m.group(1) or "marked skip"
            i += 1
            continue
        f = FENCE.match(ln)
        if f:
            lang = f.group(1).lower()
            body, start = [], i + 2
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            if lang in SHELL_FENCES:
                yield start, body, mark
            mark = None
            i += 1
            continue
        if ln.startswith("    ") and ln.strip() and (i == 0 or not lines[i - 1].strip()):
            body, start = [], i + 1
            while i < len(lines) and (lines[i].startswith("    ") or not lines[i].strip()):
                body.append(lines[i][4:])
                i += 1
            while body and not body[-1].strip():
                body.pop()
            yield start, body, mark
            mark = None
            continue
        if ln.strip():
            mark = None if not SKIP_MARK.search(ln) else mark
        i += 1


def shell_lines(path: str) -> list:
    rel = os.path.relpath(path, ROOT)
    with open(path, encoding="utf-8") as fh:
        text = fh.read()
    out = []
    for start, body, mark in blocks(text):
        j = 0
        while j < len(body):
            raw = body[j].strip()
            no = start + j
            if raw.startswith("$ "):
                raw = raw[2:]
            while raw.endswith("\\") and j + 1 < len(body):
                j += 1
                raw = raw[:-1].rstrip() + " " + body[j].strip()
            j += 1
            if not COMMAND.match(raw):
                continue
            cmd = _strip_comment(raw)
            skip = mark
            if skip is None and SYNOPSIS.search(cmd):
                skip = "synopsis (placeholders)"
            out.append(Line(rel, no, cmd, skip))
    return out


def collect(files=None) -> list:
    paths = []
    for pat in files or FILES:
        paths += sorted(glob.glob(os.path.join(ROOT, pat))) if not os.path.isabs(pat) \
            else [pat]
    return [ln for p in paths for ln in shell_lines(p)]


def _children_cpu_s() -> float:
    """User + system CPU of this process's ended children (a command's whole tree: bash
    waits for its own, so each command's share is the difference across it)."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def run(lines, timeout: float = 300.0, out=None) -> int:
    out = out or sys.stdout
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "tools"))
    t0 = time.perf_counter()
    ran, failed, cpu_all = 0, [], 0.0
    for ln in lines:
        if ln.skip:
            continue
        t1, c1 = time.perf_counter(), _children_cpu_s()
        try:
            p = subprocess.run(["bash", "-e", "-o", "pipefail", "-c", ln.command], cwd=ROOT,
                               env=env, capture_output=True, text=True, timeout=timeout,
                               stdin=subprocess.DEVNULL)
            rc, err = p.returncode, (p.stderr.strip().splitlines() or [""])[-1]
        except subprocess.TimeoutExpired:
            rc, err = "timeout", f"no exit after {timeout:g} s (mark the block: long)"
        ran += 1
        dt, cpu = time.perf_counter() - t1, _children_cpu_s() - c1
        cpu_all += cpu
        status = "ok  " if rc == 0 else "FAIL"
        print(f"{status} {ln.file}:{ln.line}: {ln.command}   ({dt:.1f} s, {cpu:.1f} s CPU)",
              file=out)
        if rc != 0:
            failed.append((ln, rc, err))
    skipped = [ln for ln in lines if ln.skip]
    reasons = {}
    for ln in skipped:
        reasons[ln.skip] = reasons.get(ln.skip, 0) + 1
    files = len({ln.file for ln in lines})
    for ln, rc, err in failed:
        print(f"doc-test: {ln.file}:{ln.line}: `{ln.command}` exited {rc}: {err}", file=out)
    verdict = "all passed" if not failed else f"{len(failed)} FAILED"
    print(f"doc-test: ran {ran} commands from {files} files in "
          f"{time.perf_counter() - t0:.1f} s ({cpu_all:.1f} s CPU), {verdict}; skipped {len(skipped)} ("
          + "; ".join(f"{n} {r}" for r, n in sorted(reasons.items(), key=lambda x: -x[1]))
          + ")", file=out)
    return 1 if failed else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m satmd_tools.cli.doctest_shell",
                                 description="run the safe shell lines of the docs")
    ap.add_argument("files", nargs="*", metavar="FILE.md", help="default README.md docs/*.md")
    ap.add_argument("--list", action="store_true", help="list the lines, run nothing")
    ap.add_argument("--timeout", type=float, default=300.0, metavar="S")
    a = ap.parse_args(argv)
    lines = collect([os.path.abspath(f) for f in a.files] or None)
    if a.list:
        for ln in lines:
            print(f"{'skip' if ln.skip else 'run '} {ln.file}:{ln.line}: {ln.command}"
                  + (f"   [{ln.skip}]" if ln.skip else ""))
        print(f"{sum(not ln.skip for ln in lines)} to run, {sum(bool(ln.skip) for ln in lines)} "
              f"skipped")
        return 0
    return run(lines, a.timeout)


if __name__ == "__main__":
    sys.exit(main())
