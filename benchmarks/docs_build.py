"""The documentation build (issue 28): CI's Sphinx command, wall time, next to the same build
with nothing executed (the baseline, measured in the same run).

    python benchmarks/docs_build.py             # both builds (~3-8 min here)
    python benchmarks/docs_build.py --only-full

Each build runs on a fresh copy of ``docs/`` in a temporary folder (the generated gallery,
API pages and executed notebooks of an earlier build do not count, and the checkout is left
as it is), with the command of ``.ci/run``: ``sphinx -W --keep-going -b html``, every
tutorial notebook and gallery script executed. The baseline turns execution off
(``nb_execution_mode=off``, ``plot_gallery=0``), so the difference is what running the
tutorials and the gallery costs; the rest is Sphinx, autodoc and autosummary. The target
(2 quiet cores): the full build <= 3 min. The load average is printed with the figures.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The target of issue 28 for the full build (s).
TARGET_SECONDS = 180.0
#: What the baseline build turns off: notebook and gallery execution.
NO_EXECUTION = ("-D", "nb_execution_mode=off", "-D", "plot_gallery=0")


def build(extra: tuple[str, ...]) -> float:
    """One build on a fresh copy of docs/ (beside a link to src/), wall seconds."""
    with tempfile.TemporaryDirectory(prefix="tetherdyn-docs-") as tmp:
        work = Path(tmp)
        shutil.copytree(ROOT / "docs", work / "docs", ignore=shutil.ignore_patterns(
            "_build", "auto_examples", "generated", "jupyter_execute"))
        (work / "src").symlink_to(ROOT / "src")
        env = {**os.environ, "MPLBACKEND": "Agg", "CI": "true",
               "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b",
                        "html", *extra, "docs", "docs/_build/html"], cwd=work, env=env,
                       check=True, stdin=subprocess.DEVNULL)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only-full", action="store_true", help="skip the baseline build")
    a = ap.parse_args()
    load = os.getloadavg()
    base = None if a.only_full else build(NO_EXECUTION)
    full = build(())
    print(f"load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; after: "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if base is not None:
        print(f"docs, nothing executed (baseline): {base:7.1f} s")
    print(f"docs, as CI builds them:           {full:7.1f} s (target <= {TARGET_SECONDS:.0f} "
          f"s: {'met' if full <= TARGET_SECONDS else 'not met'})")
    if base is not None:
        print(f"executing the tutorials and the gallery: {full - base:.1f} s "
              f"({full / base:.2f}x the baseline)")


if __name__ == "__main__":
    main()
