"""Speed of controlled maps (issue 25): each controller's map, per cell, next to the
open-loop map of the same grid (the baseline, measured in the same run), and an audit of the
lock-step fast pass against the tight flight.

    python benchmarks/control_speed.py            # 200 x 200 cells, best of 5
    python benchmarks/control_speed.py --points 400 --laws rate-damping,rupp
    python benchmarks/control_speed.py --audit    # 16 x 16 grids against the tight flight

The issue's target: a controlled map within 5x the open-loop map's time per cell. Both
engines advance many cells at once: the open-loop one with a fixed-step splitting over a
row's cells, then an accuracy pass; the controlled one with a lock-step DOP853 (each cell
its own step, rtol 1e-6), then its doubtful cells again in lock-step at rtol 1e-9 and the
few left one by one at rtol 1e-12
(:mod:`tetherdyn.numerics.control`). Kernels are compiled (or loaded from numba's
cache) by a first, unmeasured, call. The cases are timed in turn, round after round, and
each keeps its best round, so a change of the machine's load during the run falls on all of
them alike; still quote ``uptime`` with the figures (2 shared cores).

The audit flies 16 x 16 (theta0, c~) grids of every controller, with gains near the
stability edge, stiff gains, a floor and a ceiling active, a negative k, R = 3, 10 and 30,
with and without a stop ramp and starts to +-1.55 rad. It prints the worst end-energy error
of the lock-step passes against :func:`tetherdyn.maps.control.control_cells` at rtol 1e-12
over the cells within 0.5 of E = 3/2 (the fast pass's apart for the cells whose tension met
a limit, which the map flies again within 0.25 of 3/2), and the map's verdict changes
against that tight flight.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from tetherdyn.core.control import RATE, TENSION, get_controller
from tetherdyn.maps.api import retrieval_map
from tetherdyn.maps.control import control_cells, control_map
from tetherdyn.maps.lawcodes import LAWS
from tetherdyn.numerics import control as ck

#: The issue's target ratio (controlled / open-loop time per cell).
TARGET_RATIO = 5.0
#: The controllers timed, with their gains.
LAWS_TIMED = {
    "rate-damping": {"k": 0.6},
    "rupp": {"a": 4.0, "b": 1.0},
    "kissel": {"a": 4.0, "b": 1.0, "g": -1.0},
    "saturated": {"a": 4.0, "b": 1.0, "t_min": 0.0, "t_max": 6.0},
}
#: The audit's cases: (controller, gains, R, stop ramp D).
AUDIT_CASES = (
    ("rate-damping", {"k": 0.6}, 10.0, 0.0),
    ("rate-damping", {"k": -0.3}, 10.0, 0.0),
    ("rate-damping", {"k": 1.5}, 3.0, 0.0),
    ("rate-damping", {"k": 0.6}, 30.0, 0.0),
    ("rate-damping", {"k": 0.31}, 10.0, 1.5),
    ("rate-damping", {"k": 0.6}, 10.0, 1.5),
    ("rupp", {"a": 4, "b": 1}, 10.0, 0.0),
    ("rupp", {"a": 6, "b": 2, "t_min": 2.0}, 10.0, 0.0),
    ("rupp", {"a": 3.05, "b": 0.05}, 10.0, 0.0),
    ("rupp", {"a": 40, "b": 5}, 10.0, 0.0),
    ("rupp", {"a": 4, "b": 1}, 3.0, 0.0),
    ("rupp", {"a": 4, "b": 1}, 30.0, 1.0),
    ("saturated", {"a": 4, "b": 1, "t_min": 0.2, "t_max": 2.0}, 10.0, 0.0),
    ("kissel", {"a": 4, "b": 1, "g": -1.5}, 10.0, 0.0),
    ("kissel", {"a": 6, "b": 0.5, "g": 1.9, "t_min": 1.0}, 10.0, 0.0),
)
#: The audit's grid: points per axis, the start angles' bound (rad) and the c~ range.
AUDIT_POINTS, AUDIT_THETA, AUDIT_C = 16, 1.55, (0.05, 0.74)
#: The audit's band around E = 3/2 over which energy errors are reported.
AUDIT_BAND = 0.5
#: The hold of a tension law's map (nondimensional time: one orbit).
HOLD = 2.0 * math.pi


def timings(cases: dict, runs: int) -> dict[str, float]:
    """Each case's best time over ``runs`` rounds, the cases timed in turn each round."""
    best = dict.fromkeys(cases, math.inf)
    for _ in range(runs):
        for name, fn in cases.items():
            t = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - t)
    return best


def speed(n: int, runs: int, laws: list[str]) -> None:
    th = np.linspace(-1.5, 1.5, n)
    c = np.linspace(0.02, 0.74, n)
    timed = {name: LAWS_TIMED[name] for name in laws}
    cases = {"open loop": lambda: retrieval_map(th, c, 10.0)}
    for name, gains in timed.items():
        cases[name] = (lambda name=name, gains=gains:
                       control_map(th, c, 10.0, name, gains))
    retrieval_map(th[:4], c[:2], 10.0)  # compile (or load) the kernels
    for name, gains in timed.items():
        control_map(th[:4], c[:2], 10.0, name, gains)
    best = timings(cases, runs)
    cells = n * n
    base = best["open loop"] / cells
    print(f"{n} x {n} = {cells:,} cells, R = 10, best of {runs} interleaved rounds")
    print(f"  {'open loop (retrieval_map)':34s} {best['open loop']:7.3f} s "
          f"{base * 1e6:7.2f} us/cell")
    for name, gains in timed.items():
        per = best[name] / cells
        label = name + " " + " ".join(f"{k}={v:g}" for k, v in gains.items())
        verdict = "meets" if per / base <= TARGET_RATIO else "MISSES"
        print(f"  {label:34s} {best[name]:7.3f} s {per * 1e6:7.2f} us/cell "
              f"{per / base:5.1f}x open loop (target <= {TARGET_RATIO:g}x: {verdict})")


def audit() -> None:
    th = np.linspace(-AUDIT_THETA, AUDIT_THETA, AUDIT_POINTS)
    cs = np.linspace(*AUDIT_C, AUDIT_POINTS)
    law = LAWS["exponential"]
    print(f"{AUDIT_POINTS} x {AUDIT_POINTS} grids, theta0 within +-{AUDIT_THETA} rad, "
          f"c~ {AUDIT_C[0]:g}..{AUDIT_C[1]:g}: end-energy errors against the tight flight "
          f"(rtol {ck.REFERENCE_RTOL:g}) over the cells within {AUDIT_BAND} of 3/2")
    worst = {}
    for control, gains, ratio, ramp in AUDIT_CASES:
        ctl = get_controller(control)
        gp = ctl.params(gains)
        hold = HOLD if ctl.kind == TENSION else 0.0
        fast_rtol = ck.FAST_RTOL
        e_fast, e_second, e_tight = (np.empty((cs.size, th.size)) for _ in range(3))
        early = np.zeros((cs.size, th.size), bool)
        kinked = np.zeros((cs.size, th.size), bool)
        for i, c in enumerate(cs):
            lawp = law.params(c, ratio, ramp)
            for rtol, dst in ((fast_rtol, e_fast), (ck.MEDIUM_RTOL, e_second)):
                out = np.empty((th.size, ck.N_FIELDS))
                ok = np.empty(th.size, np.bool_)
                ck.lockstep_cells(ctl.kind == RATE, th, 0.0, gp, law.code, lawp, ratio, hold,
                                  rtol, out, ok)
                dst[i] = np.where(ok, out[:, ck.F_E], np.nan)
                early[i] |= out[:, ck.F_EARLY] == 1.0
                if rtol == fast_rtol and ctl.kind == TENSION:  # a tension met a limit
                    kinked[i] = (out[:, ck.F_TMIN] <= gp[2]) | (out[:, ck.F_TMAX] >= gp[3])
            e_tight[i] = control_cells(th, c, ratio, control, gains, stop_ramp=ramp,
                                       hold=hold, rtol=ck.REFERENCE_RTOL)["energy_end"]
        ds = control_map(th, cs, ratio, control, gains, stop_ramp=ramp, hold=HOLD)
        tight = np.where(e_tight < 1.5, 0, 1)
        changes = int(np.sum(np.where(ds["state"].values == 0, 0, 1) != tight))
        near = (np.abs(e_tight - 1.5) < AUDIT_BAND) & ~early

        def worst_of(err, mask):
            return float(np.nanmax(err[mask])) if mask.any() else 0.0

        fast = worst_of(np.abs(e_fast - e_tight), near & ~kinked)
        fast_k = worst_of(np.abs(e_fast - e_tight), near & kinked)
        second = worst_of(np.abs(e_second - e_tight), near)
        label = f"{control} {' '.join(f'{k}={v:g}' for k, v in gains.items())}"
        print(f"  {label:36s} R={ratio:<3g} D={ramp:<3g} fast {fast:8.1e} (at a limit "
              f"{fast_k:8.1e})  second {second:8.1e}  ({int(near.sum()):3d} near, "
              f"{int((near & kinked).sum()):3d} at a limit)  verdict changes {changes}"
              f"  closest |E - 3/2| {np.min(np.abs(e_tight - 1.5)):.1e}", flush=True)
        for key, v in (("fast", fast), ("at a limit", fast_k), ("second", second),
                       ("changes", changes)):
            worst[key] = max(worst.get(key, 0.0), v)
    print(f"worst: fast {worst['fast']:.1e} (at a limit {worst['at a limit']:.1e}, flown "
          f"again), second {worst['second']:.1e}, verdict changes {int(worst['changes'])}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--laws", default=",".join(LAWS_TIMED),
                    help=f"controllers to time, comma-separated (of {', '.join(LAWS_TIMED)})")
    ap.add_argument("--audit", action="store_true", help="audit the fast pass instead")
    args = ap.parse_args()
    if args.audit:
        audit()
    else:
        speed(args.points, args.runs, args.laws.split(","))


if __name__ == "__main__":
    main()
