"""Speed of ``tetherdyn.mission.dispersion`` (design --dispersion): prints figures, asserts nothing.

    PYTHONPATH=src python benchmarks/dispersion_speed.py [--samples 100000] [--repeat 3]

For N planar samples of the TSS-1R retrieval (10:1 in 3 h, c~ = 0.184, a 4 min stop ramp)
with errors in theta0, rate, c and L_f, it prints the wall time of the whole dispersion
(threads: all cores); the planar engine by method (lock-step blocks, or one fast_row row
per sample), with and without the tension pass, on one thread and on all cores (those at an
abrupt stop, as before the ramp's fewest steps); and, as a yardstick
measured in the same conditions, a map of the same number of cells around the same c~
(lock-step rows of 1000 cells). The machine may be shared: the ratio to the map is the
figure that travels; the load average is printed beside it. ``--spatial N`` also times N
3-D samples (0.5 deg out of plane), with their CPU time.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np

from tetherdyn.maps.api import retrieval_map
from tetherdyn.mission import dispersion as disp
from tetherdyn.mission import dispersion_planar as planar
from tetherdyn.mission.spec import Mission

#: A 4 min stop ramp, explicit (the default "auto" would time the ramp's own sizing too):
#: the engine steps it at least ``dispersion_planar.RAMP_STEPS_MIN`` times.
MISSION = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
                  length_final=2.07e3, duration=3 * 3600.0, stop_ramp=240.0)
SIGMAS = disp.Sigmas(theta=math.radians(2.0), rate=math.radians(5e-4), c=0.02,
                     length_final=0.01)


def best(f, repeat: int) -> float:
    out = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        out = min(out, time.perf_counter() - t0)
    return out


def parts(r: disp.Dispersion, repeat: int) -> dict[str, float]:
    """Times of the planar engine by method, with and without the tension pass."""
    s = r.data
    e_lim = 1.5  # the mission's limit is 90 deg

    def run(method: str, tension: bool, threads: int | None) -> None:
        planar.planar_engine(s, "exponential", 0.0, e_lim, 0.0, True, method=method,
                           tension=tension, threads=threads)

    out = {}
    for method in planar.PLANAR_METHODS:
        for tension in (False, True):
            for threads in (1, None):
                key = (f"{method:8s} {'verdict + tension' if tension else 'verdict only':17s}"
                       f" {'1 thread' if threads == 1 else 'all cores'}")
                out[key] = best(lambda m=method, t=tension, k=threads: run(m, t, k), repeat)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--spatial", type=int, default=0, metavar="N",
                    help="also time N 3-D samples (out-of-plane errors too)")
    a = ap.parse_args()
    n = a.samples
    t0 = time.perf_counter()
    disp.dispersion(MISSION, 100, SIGMAS, seed=0)
    retrieval_map(np.linspace(-0.3, 0.3, 10), [0.18], 10.0)
    print(f"warm-up (compile or load the numba cache): {time.perf_counter() - t0:.2f} s")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    holder: dict[str, disp.Dispersion] = {}

    def run_disp() -> None:
        holder["r"] = disp.dispersion(MISSION, n, SIGMAS, seed=1)

    t_disp = best(run_disp, a.repeat)
    r = holder["r"]
    cols = 1000
    rows = max(1, n // cols)
    th = np.linspace(-0.2, 0.5, cols)
    cs = np.linspace(0.17, 0.20, rows)
    t_map = best(lambda: retrieval_map(th, cs, MISSION.length_initial / MISSION.length_final),
                 a.repeat)
    print(f"dispersion, {n} planar samples, all cores: {t_disp:.3f} s "
          f"({1e6 * t_disp / n:.2f} us/sample); P(spin) = {r.p_spin:.4g}, "
          f"{r.rechecked} verdicts and {r.tension_rechecked} tension extremes rechecked; "
          f"P(slack) = {r.p_slack:.4g}, P(fail) = {r.p_fail:.4g}")
    print(f"map of {rows * cols} cells around the same c~, all cores: {t_map:.3f} s "
          f"({1e6 * t_map / (rows * cols):.2f} us/cell); dispersion / map = "
          f"{t_disp / t_map:.2f}")
    for k, v in parts(r, a.repeat).items():
        print(f"  {k}: {v:.3f} s")
    if a.spatial:
        sig3 = disp.Sigmas(**{**SIGMAS.as_dict(), "phi": math.radians(0.5),
                              "phi_rate": math.radians(1e-4)})
        n3 = a.spatial
        c0 = time.process_time()
        t3 = best(lambda: holder.update(r3=disp.dispersion(MISSION, n3, sig3, seed=1)), 1)
        cpu = time.process_time() - c0  # CPU of all threads: what a shared machine hides
        r3 = holder["r3"]
        print(f"3-D dispersion, {n3} samples (sigma phi 0.5 deg), all cores: {t3:.3f} s "
              f"({1e6 * t3 / n3:.1f} us/sample), CPU {cpu:.2f} s "
              f"(~{cpu / (os.cpu_count() or 1):.1f} s on free cores); "
              f"P(spin) = {r3.p_spin:.4g}, P(slack) = {r3.p_slack:.4g}, "
              f"{r3.rechecked} samples rechecked")
    print(f"load average {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
