"""Speed of the bead tether (``tetherdyn.fidelity.beads``, ``validate --beads``): prints
figures, asserts nothing.

    PYTHONPATH=src python benchmarks/beads_speed.py [--beads 20] [--repeat 3]

The TSS-like retrieval (300 km, 1e5 kg and 500 kg, 20 km to 2 km in 3 h, a 10 min stop
ramp, then validate's default hold of two orbits) with a tether of 8 g/m and EA = 1e6 N:
the wall time of the bead model (after one warm-up run that compiles the kernel), its
Verlet steps and the time per body-step; and, as a yardstick measured in the same run, the
two-mass elastic model of the same EA (scipy DOP853) on the same manoeuvre. The machine
may be shared: the ratio to the elastic model is the figure that travels; the load
average is printed beside it. The issue's target: a 20-bead 3-hour retrieval in <= 5 s.
"""

from __future__ import annotations

import argparse
import math
import os
import time

from tetherdyn.fidelity import Manoeuvre, simulate_elastic
from tetherdyn.fidelity.beads import BeadTether, simulate_beads
from tetherdyn.fidelity.inputs import manoeuvre_from_options


def mission() -> Manoeuvre:
    return manoeuvre_from_options(altitude="300 km", mass_a="1e5 kg", mass_b="500 kg",
                                  length_initial="20 km", length_final="2 km",
                                  duration="3 h", theta0=0.12, stop_ramp="10 min")


def best(f, repeat: int) -> tuple[float, object]:
    out, value = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = f()
        out = min(out, time.perf_counter() - t0)
    return out, value


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beads", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    m = mission()
    tether = BeadTether(args.beads, 8e-3, 1e6)
    t0 = time.perf_counter()
    simulate_beads(Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
                             ratio=2.0, c=0.5, theta0=0.1, hold=0.1), BeadTether(2, 8e-3, 1e6))
    warm = time.perf_counter() - t0
    beads_s, run = best(lambda: simulate_beads(m, tether), args.repeat)
    elastic_s, _ = best(lambda: simulate_elastic(m, 1e6), args.repeat)
    steps = run.extra["steps"]
    hours = (m.t_reel + m.hold / m.orbit_rate) / 3600.0
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; "
          f"first call (compile or cache load) {warm:.2f} s")
    print(f"retrieval {m.t_reel / 3600:.2f} h + hold {m.hold / m.orbit_rate / 3600:.2f} h "
          f"({hours:.2f} h), c~ = {m.c:.4f}, R = {m.ratio:g}")
    print(f"bead model, N = {args.beads} (8 g/m, EA 1e6 N): {beads_s:.3f} s, {steps:,} Verlet "
          f"steps, {beads_s / (steps * (args.beads + 2)) * 1e9:.1f} ns per body-step; "
          f"{run.extra['beads_left'][-1]} beads left, best of {args.repeat}")
    print(f"two-mass elastic model (EA 1e6 N, DOP853): {elastic_s:.3f} s, best of "
          f"{args.repeat}")
    print(f"bead model / elastic model: {beads_s / elastic_s:.2f}; target <= 5 s: "
          f"{'met' if beads_s <= 5.0 else 'NOT met'}")


if __name__ == "__main__":
    main()
