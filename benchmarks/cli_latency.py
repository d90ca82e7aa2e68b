"""Median wall time of the CLI's start-up paths, over cold process starts.

    python benchmarks/cli_latency.py [--runs 7]

Measures, each in a fresh process:
- ``maglev --help``
- ``maglev design specs/inteco_mls.yaml --json`` served from the design cache (the normal repeat case)
- the same with ``--no-cache`` (the full computation: YAML, sympy linearisation, every design)

Budget on a 2-core machine (issue 2): help <= 0.25 s, design <= 0.5 s.  The cache lives in a temporary
directory made for this run, so the first cached run below fills it.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUDGET = {"help": 0.25, "design (cached)": 0.5}


def maglev() -> list[str]:
    exe = shutil.which("maglev", path=str(Path(sys.executable).parent)) or shutil.which("maglev")
    return [exe] if exe else [sys.executable, "-m", "maglev_design"]


def timed(cmd: list[str], env: dict) -> float:
    start = time.perf_counter()
    subprocess.run(
        cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True
    )
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="process starts per case (>= 5)")
    args = parser.parse_args()
    runs = max(args.runs, 5)
    base = maglev()
    spec = "specs/inteco_mls.yaml"
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "MAGLEV_CACHE_DIR": cache}
        cases = {
            "help": base + ["--help"],
            "design (cached)": base + ["design", spec, "--json"],
            "design (no cache)": base + ["design", spec, "--json", "--no-cache"],
        }
        timed(cases["design (cached)"], env)  # fill the cache
        print(f"{'case':<20} {'median s':>9} {'min s':>7} {'budget':>7}  runs={runs}")
        worst = 0
        for name, cmd in cases.items():
            n = runs if name != "design (no cache)" else max(3, runs // 2)
            times = [timed(cmd, env) for _ in range(n)]
            med = statistics.median(times)
            budget = BUDGET.get(name)
            flag = "" if budget is None else ("ok" if med <= budget else "OVER")
            worst |= flag == "OVER"
            print(
                f"{name:<20} {med:9.3f} {min(times):7.3f} {'' if budget is None else budget:>7}  {flag}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
