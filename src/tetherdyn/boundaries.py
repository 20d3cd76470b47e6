"""Class boundaries of a retrieval map, refined far below the grid spacing.

Along each c~ row, wherever two neighbouring cells differ in state, the theta0 of the change
is refined by bisection with the compiled DOP853 reference integrator (rtol 1e-12) until the
bracket is narrower than ``tol`` (default 1e-10 rad). Rows have several crossings, some
closer than 1e-3 rad, so the table says more than any picture of the grid.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from . import _checks
from .maps import MapSpec, classify_states, make_spec, reference

COLUMNS = ("c", "theta0_boundary", "state_below", "state_above", "bracket")


def spec_from_dataset(ds: Any) -> MapSpec:
    """Rebuild the :class:`MapSpec` a map was computed with from its coords and attrs."""
    a = ds.attrs
    return make_spec(ds["theta0"].values, ds["c"].values, float(a["ratio"]),
                     float(a["omega0"]), law=str(a["law"]), criterion=str(a["criterion"]),
                     hold=float(a["hold"]) if a["criterion"] == "sign-change" else None,
                     step=float(a["step"]), margin=float(a["margin"]))


def classify_cell(spec: MapSpec, c: float, theta0: float) -> int:
    """State of one cell (0, 1, 2) by the reference integrator."""
    e, _, x2, _, signs, _, _ = reference(spec, c, theta0)
    return int(classify_states(spec, e, x2, signs))


def _bisect(spec: MapSpec, c: float, lo: float, hi: float, s_lo: int, s_hi: int,
            tol: float) -> tuple[float, int, int, float]:
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        s = classify_cell(spec, c, mid)
        if s == s_lo:
            lo = mid
        else:  # s_hi, or a third state: keep the side that still changes
            hi, s_hi = mid, s
    return 0.5 * (lo + hi), s_lo, s_hi, hi - lo


def boundaries(ds: Any, *, tol: float = 1e-10, workers: int | None = None) -> Any:
    """Table of class changes along every c~ row of map ``ds``, refined to ``tol`` rad.

    Returns a ``pandas.DataFrame`` with columns c, theta0_boundary, state_below,
    state_above and bracket (final bracket width, <= tol).
    """
    import pandas as pd

    tol = _checks.positive("tol", tol)
    spec = spec_from_dataset(ds)
    state = np.asarray(ds["state"].values)
    th = spec.theta0
    jobs = []
    for i, c in enumerate(spec.c):
        for j in np.nonzero(state[i, 1:] != state[i, :-1])[0]:
            jobs.append((float(c), float(th[j]), float(th[j + 1]), int(state[i, j]),
                         int(state[i, j + 1])))

    def work(job: tuple[float, float, float, int, int]) -> tuple[float, ...]:
        c, lo, hi, s_lo, s_hi = job
        # the grid's classes come from the fast pass; re-evaluate the ends with the reference
        s_lo, s_hi = classify_cell(spec, c, lo), classify_cell(spec, c, hi)
        if s_lo == s_hi:
            return (c, math.nan, s_lo, s_hi, math.nan)
        x, a, b, width = _bisect(spec, c, lo, hi, s_lo, s_hi, tol)
        return (c, x, a, b, width)

    with ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
        rows = [r for r in pool.map(work, jobs) if not math.isnan(r[1])]
    df = pd.DataFrame(rows, columns=list(COLUMNS))
    return df.astype({"state_below": "int8", "state_above": "int8"})
