"""A newcomer's first run (issue 28): ``tetherdyn figures`` from a cold and a warm kernel
cache, and the README's default test command, each as a fresh process, wall time.

    python benchmarks/first_run.py              # figures cold and warm
    python benchmarks/first_run.py --suite      # also the default suite (~1-2 min)

Cold: numba's cache pointed at an empty folder (``NUMBA_CACHE_DIR``), so every kernel the
command needs compiles, as on a fresh clone. Warm: the same folder, now filled. The
baseline, measured in the same run, is ``tetherdyn --help`` (interpreter and CLI start-up
only), so the ratios say what the command costs beyond starting Python. Targets (2 quiet
cores): figures <= 20 s cold, <= 6 s warm; the suite <= 90 s. The machine's load average
is printed with the figures: on a loaded machine they are not the targets' figures.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXE = Path(sys.executable).with_name("tetherdyn")
#: Issue 28's targets, s.
TARGET = {"figures (cold cache)": 20.0, "figures (warm cache)": 6.0, "default suite": 90.0}


def wall(cmd: list[str], env: dict[str, str], cwd: Path) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, env=env, cwd=cwd, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", action="store_true", help="also time the default suite")
    args = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba"), "MPLBACKEND": "Agg"}
        base = wall([str(EXE), "--help"], env, Path(tmp))
        rows = [("tetherdyn --help (baseline)", base)]
        for label in ("figures (cold cache)", "figures (warm cache)"):
            out = Path(tmp) / label.split()[1].strip("(")
            rows.append((label, wall([str(EXE), "figures", "--out", str(out)], env,
                                     Path(tmp))))
        if args.suite:
            rows.append(("default suite", wall([sys.executable, "-m", "pytest", "-q"],
                                               dict(os.environ), ROOT)))
    for label, seconds in rows:
        target = TARGET.get(label)
        extra = "" if target is None else f"  (target <= {target:g} s: " \
            f"{'met' if seconds <= target else 'not met'})"
        print(f"  {label:30s} {seconds:7.1f} s  {seconds / base:6.1f}x start-up{extra}")


if __name__ == "__main__":
    main()
