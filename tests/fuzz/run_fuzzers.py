"""Run libFuzzer harnesses for a bounded time each and print what they did.

    python tests/fuzz/run_fuzzers.py --bin build-fuzz/bin --seeds tests/fuzz/corpus \
        --corpus build-fuzz/corpus --seconds 150 [--jobs 2] fuzz_can_node fuzz_lcm ...

--jobs N runs N harnesses at a time (one process each: a core each), in the order given.

Each harness starts from its kept seeds (SEEDS/<harness>, read only) and its working corpus
(CORPUS/<harness>, new inputs land there). A crash, leak, sanitizer report or timeout makes
libFuzzer exit non-zero and write the input to CORPUS/../artifacts/<harness>-*; this script
then prints the report's summary and exits 1. Per harness it prints executions, executions
per second, edge coverage (cov), features (ft) and the corpus size, then the total.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
import re
import subprocess
import sys


def run_one(exe: str, seeds: str, corpus: str, artifacts: str, seconds: float) -> dict:
    os.makedirs(corpus, exist_ok=True)
    os.makedirs(artifacts, exist_ok=True)
    name = os.path.basename(exe)
    dirs = [corpus] + ([seeds] if os.path.isdir(seeds) else [])
    argv = [exe, f"-max_total_time={int(max(1, seconds))}", "-print_final_stats=1",
            "-timeout=10", "-rss_limit_mb=2048", "-max_len=8192",
            f"-artifact_prefix={os.path.join(artifacts, name)}-", *dirs]
    p = subprocess.run(argv, capture_output=True, text=True,
                       env=dict(os.environ, ASAN_OPTIONS="detect_leaks=1",
                                UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"))
    err = p.stderr
    execs = re.search(r"stat::number_of_executed_units:\s*(\d+)", err)
    rate = re.search(r"stat::average_exec_per_sec:\s*(\d+)", err)
    done = re.findall(r"cov: (\d+) ft: (\d+) corp: (\d+)/(\S+)", err)
    out = {"name": name, "status": p.returncode, "execs": int(execs.group(1)) if execs else 0,
           "per_s": int(rate.group(1)) if rate else 0}
    if done:
        cov, ft, n, size = done[-1]
        out.update(cov=int(cov), ft=int(ft), corpus=f"{n} inputs, {size}")
    if p.returncode != 0:
        summary = [ln for ln in err.splitlines()
                   if "SUMMARY" in ln or "ERROR" in ln or "Test unit written" in ln]
        out["report"] = "\n".join(summary[-6:]) or err[-2000:]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--seeds", required=True)
    ap.add_argument("--corpus", required=True)
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--jobs", type=int, default=1, help="harnesses run at a time")
    ap.add_argument("harness", nargs="+")
    a = ap.parse_args(argv)
    artifacts = os.path.join(os.path.dirname(os.path.abspath(a.corpus)), "artifacts")
    total, failed = 0, []
    print(f"fuzz: {len(a.harness)} harnesses, {a.seconds:g} s each, {a.jobs} at a time")
    for h in a.harness:
        if not os.access(os.path.join(a.bin, h), os.X_OK):
            print(f"fuzz: {h}: not built at {os.path.join(a.bin, h)} (make fuzz-build)",
                  file=sys.stderr)
            return 2
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
        runs = [pool.submit(run_one, os.path.join(a.bin, h), os.path.join(a.seeds, h),
                            os.path.join(a.corpus, h), artifacts, a.seconds) for h in a.harness]
        for h, fut in zip(a.harness, runs):
            r = fut.result()
            total += r["execs"]
            print(f"  {h:<18} {r['execs']:>10} execs  {r['per_s']:>7}/s  cov {r.get('cov', '-'):>5}"
                  f"  ft {r.get('ft', '-'):>6}  corpus {r.get('corpus', '-')}"
                  f"{'' if r['status'] == 0 else '  FAILED'}", flush=True)
            if r["status"] != 0:
                failed.append(h)
                print(r["report"])
    print(f"fuzz: {total} executions in total; "
          f"{'no crash, leak or sanitizer report' if not failed else 'FAILED: ' + ', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
