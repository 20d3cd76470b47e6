"""Speed of what a designer runs: ``tetherdyn design`` (nominal) and ``design --fastest``,
each next to a single ``tetherdyn simulate`` of the same mission (the baseline, in the same
run), as fresh processes from the shell, wall time, best and median of N.

    python benchmarks/design_speed.py            # 3 runs each
    python benchmarks/design_speed.py --runs 5

Issue 22's targets, on 2 quiet cores: a nominal design <= 3 s, ``--fastest`` <= 10 s. The
mission: the TSS-1R preset (20.7 km -> 2.07 km in 3 h at 300 km); ``--fastest`` with a
25 deg amplitude limit and a 1 deg start error. The baseline simulate is the design's own
reel-in (c~ = ln 10 / (3 h Omega), R = 10, from the lower equilibrium, hold one orbit), so
the ratios say what the design costs beyond one trajectory (process start-up included in
both: numba's on-disk cache is warm after a first, unmeasured, run of each command).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import subprocess
import sys
import time

#: Issue 22's targets, s.
TARGET = {"design": 3.0, "fastest": 10.0}
OMEGA = math.sqrt(3.986004418e14 / (6378137.0 + 300e3) ** 3)
C_TILDE = math.log(10.0) / (3 * 3600.0) / OMEGA
EXE = os.path.join(os.path.dirname(sys.executable), "tetherdyn")

COMMANDS = {
    "simulate": [EXE, "simulate", "--c", repr(C_TILDE), "--ratio", "10", "--theta0",
                 repr(0.5 * math.asin(4 * C_TILDE / 3)), "--hold", repr(2 * math.pi),
                 "--json"],
    "design": [EXE, "design", "--preset", "tss-1r", "--json"],
    "fastest": [EXE, "design", "--preset", "tss-1r", "--amplitude-limit", "25deg",
                "--angle-error", "1deg", "--fastest", "--json"],
}


def wall(cmd: list[str]) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    for cmd in COMMANDS.values():  # warm numba's cache (not measured)
        wall(cmd)
    times = {k: [] for k in COMMANDS}
    for _ in range(args.runs):  # interleaved, so a load spike hits every command alike
        for k, cmd in COMMANDS.items():
            times[k].append(wall(cmd))
    base = min(times["simulate"])
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; {args.runs} runs")
    print(f"{'command':<10} {'best s':>8} {'median s':>9} {'x simulate':>11} {'target':>8}")
    for k, ts in times.items():
        target = f"<= {TARGET[k]:g} s" if k in TARGET else "baseline"
        ok = "" if k not in TARGET else ("  met" if min(ts) <= TARGET[k] else "  MISSED")
        print(f"{k:<10} {min(ts):8.2f} {statistics.median(ts):9.2f} {min(ts) / base:11.2f} "
              f"{target:>8}{ok}")


if __name__ == "__main__":
    main()
