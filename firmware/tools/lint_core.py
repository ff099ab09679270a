#!/usr/bin/env python3
"""Static analysis of the firmware core: cppcheck with its MISRA C:2012 addon
(rule numbers only, no rule texts) and clang-tidy (.clang-tidy at the root).

Prints the findings per rule / check, marks MISRA rules that have a recorded
deviation in firmware/MISRA.md, and exits 1 if a MISRA rule
shows up that is neither fixed nor recorded there. Run: make lint-core
"""
import collections
import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[2]
CORE = ROOT / "firmware" / "core"
APP = ROOT / "firmware" / "app"  # the loop body and request queue: core rules apply
WIRE = ROOT / "firmware" / "wire"  # the CAN codec and node: core rules apply
DEVIATIONS = ROOT / "firmware" / "MISRA.md"


def run(cmd):
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)


def main():
    with tempfile.TemporaryDirectory() as gen:  # the CAN database, generated from the DBC
        subprocess.run([sys.executable, "tools/satmd_tools/bus/gen_wire.py", "msgs/satmd.dbc",
                        f"{gen}/satmd/can_wire_db.h"], cwd=ROOT, check=True)
        return lint(gen)


def lint(gen):
    sources = sorted(str(p.relative_to(ROOT)) for d in (CORE, APP, WIRE) for p in (d / "src").glob("*.c"))
    cpp = run(["cppcheck", "--addon=misra", "--std=c99", "--platform=arm32-wchar_t4", "-q",
               "--enable=warning,style,performance,portability", "--inline-suppr",
               "-I", "firmware/core/include", "-I", "firmware/app/include", "-I", "firmware/wire/include", "-I", gen, "--template={file}:{line}:{id}"] + sources)
    misra = collections.Counter()
    other = collections.Counter()
    for line in cpp.stderr.splitlines():
        m = re.match(r"^(.*):(\d+):(\S+)$", line)
        if not m:
            continue
        rid = m.group(3)
        if rid.startswith("misra-c2012-"):
            misra[rid[len("misra-c2012-"):]] += 1
        else:
            other[rid] += 1

    tidy = run(["clang-tidy", "--quiet"] + sources +
               ["--", "-std=c99", "-Ifirmware/core/include", "-Ifirmware/app/include", "-Ifirmware/wire/include",
                f"-I{gen}", "-ffp-contract=off"])
    tidy_counts = collections.Counter(
        m.group(1) for m in re.finditer(r"warning: .*\[([\w.,-]+)\]$", tidy.stdout, re.M))
    padding = len(re.findall(r"warning: Excessive padding", tidy.stdout))
    if padding:
        tidy_counts["clang-analyzer-optin.performance.Padding"] += padding

    deviated = set(re.findall(r"^\|\s*(\d+\.\d+)\s*\|", DEVIATIONS.read_text(), re.M))
    print(f"cppcheck {run(['cppcheck', '--version']).stdout.strip()} MISRA C:2012 addon, "
          f"{len(sources)} core and wire files: {sum(misra.values())} findings, {len(misra)} rules")
    undocumented = []
    for rule, n in sorted(misra.items(), key=lambda kv: [int(x) for x in kv[0].split(".")]):
        mark = "deviation recorded" if rule in deviated else "NOT RECORDED"
        if rule not in deviated:
            undocumented.append(rule)
        print(f"  rule {rule:6s} {n:4d}  {mark}")
    print(f"cppcheck other checks: {sum(other.values())} " + ", ".join(
        f"{k} {v}" for k, v in sorted(other.items())))
    print(f"clang-tidy: {sum(tidy_counts.values())} warnings " + ", ".join(
        f"{k} {v}" for k, v in sorted(tidy_counts.items())))
    if undocumented:
        print("MISRA rules without a recorded deviation: " + ", ".join(undocumented))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
