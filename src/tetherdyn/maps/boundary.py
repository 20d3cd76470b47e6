"""Class boundaries of a retrieval map, refined far below the grid spacing.

Along each c~ row, wherever two neighbouring cells differ in state, the theta0 of the change
is refined. Rows have several crossings, some closer than 1e-3 rad, so the table says more
than any picture of the grid.

How (energy criterion): a class change is the root of a smooth function of theta0 (the
solution of the equations of motion depends smoothly on its initial state):

- oscillating | spinning: f = E - 3/2, E the energy at the end of the reel-in;
- spinning prograde | retrograde: f = theta' at the end of the reel-in. Where f = 0 the end
  state is at the pendulum's saddle (E = 3/2 exactly), or E dips below 3/2 around it: then
  an oscillating sliver thinner than the grid sits there, and its two edges (roots of
  E - 3/2 on either side) are reported instead.

All the crossings of a row are refined together, in lock-step, by the vectorised fast
kernel (:func:`tetherdyn.numerics.planar.fast_row`) at step ``BOUNDARY_STEP``, with the Illinois
variant of regula falsi (superlinear, and the root stays bracketed) until the bracket or
the step is below ``tol``. The integration error of each root is estimated by evaluating f
there at twice the step too (Richardson, order 4: err ~ |f_2h - f_h| / 15 / |f'|); roots
whose estimate exceeds ``tol`` are refined again at a quarter of the step, then a
sixteenth (``FINER_STEPS``), and finally with the DOP853 reference (rtol 1e-12), each by the
same regula falsi on a bracket of a few estimated errors. The table reports the estimate
(``error``) and which integrator settled each root (``method``).

The sign-change criterion has no smooth function behind its classes, nor has the 3-D model
(a passage of theta within the hold decides spinning from undetermined): their crossings are
bisected with the model's reference integrator (:mod:`tetherdyn.maps.models`).

**Root finding for the boundaries: a vectorised Illinois regula falsi on many brackets**.

Plain numpy on arrays of brackets, each with its own function (one of two, chosen per root).

**The table of class boundaries as a CSV file that says what its numbers are**.

The file opens with ``#`` comment lines: what it is, the unit of every column, the meaning of
each state name, and the map's parameters; then one header row of column names and one row
per boundary, with the states by name (``oscillating``, ``spinning_prograde``,
``spinning_retrograde``) rather than by code. Read it with
``pandas.read_csv(path, comment="#")`` (or the csv module, skipping lines that start with
``#``).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn._version import __version__
from tetherdyn.core import checks as _checks
from tetherdyn.core.model import SEPARATRIX_ENERGY

from .block import RICHARDSON, _fast, reference
from .criteria import CRITERIA
from .inputs import make_spec
from .models import model_of
from .schema import STATE_NAMES, STATE_NAMES_3D
from .spec import MapSpec

COLUMNS = ("c", "theta0_boundary", "state_below", "state_above", "bracket", "error",
           "method")
#: Fast-kernel step of the refinement: SRKN_6^b's energy error there is ~1e-6 at worst and
#: ~1e-9 typically (a quarter of the map's step), so most roots need no reference.
BOUNDARY_STEP = 0.05
#: Step of the coarse first search (the map's default step: a quarter of the cost), and the
#: bracket it stops at, in units of ``tol``.
COARSE_STEP = 0.2
COARSE_TOL_FACTOR = 1e3
#: Finer fast-kernel steps for roots whose error estimate still exceeds ``tol`` (each a
#: quarter of the last: 256 times less error), before the reference integrator.
FINER_STEPS = (BOUNDARY_STEP / 4.0, BOUNDARY_STEP / 16.0)
#: Half-width of the bracket around a root for its finer refinement, in estimated errors.
REFERENCE_BRACKET = 8.0


def spec_from_dataset(ds: Any, ratio: float | None = None, omega0: float | None = None,
                      phi0: float | None = None) -> MapSpec:
    """Rebuild the :class:`~.spec.MapSpec` a map (or one slice of a sweep) was computed with
    (a :class:`~.spec.SpatialSpec` for a 3-D one, whose attrs have ``phi_rate0``).

    Parameters
    ----------
    ds : xarray.Dataset
        A map or sweep (its attrs hold the parameters).
    ratio, omega0, phi0 : float, optional
        R (1), omega0 (1) and phi0 (rad) of the slice, where they are dimensions of a
        sweep.

    Returns
    -------
    MapSpec

    Examples
    --------
    >>> import tetherdyn as td
    >>> spec = spec_from_dataset(td.retrieval_map([0.1, 1.4], [0.3], 10.0))
    >>> spec.ratio, spec.shape
    (10.0, (1, 2))
    """
    a = ds.attrs
    if "phi_rate0" in a:  # a 3-D map or sweep
        from .schema import criterion_3d
        from .spatial_inputs import make_sweep3d

        return make_sweep3d(ds["theta0"].values, ds["c"].values,
                            float(a["ratio"] if ratio is None else ratio),
                            float(a["omega0"] if omega0 is None else omega0),
                            float(a["phi0"] if phi0 is None else phi0),
                            phi_rate0=float(a["phi_rate0"]), law=str(a["law"]),
                            criterion=criterion_3d(str(a["criterion"])),
                            hold=float(a["hold"]), step=float(a["step"]),
                            margin=float(a["margin"]),
                            stop_ramp=float(a.get("stop_ramp", 0.0)), max_steps=None).base
    return make_spec(ds["theta0"].values, ds["c"].values,
                     float(a["ratio"] if ratio is None else ratio),
                     float(a["omega0"] if omega0 is None else omega0),
                     law=str(a["law"]), criterion=str(a["criterion"]),
                     hold=float(a["hold"]) if CRITERIA[str(a["criterion"])].needs_hold
                     else None,
                     step=float(a["step"]), margin=float(a["margin"]),
                     stop_ramp=float(a.get("stop_ramp", 0.0)))


def classify_cell(spec: MapSpec, c: float, theta0: float) -> int:
    """State of one cell by the reference integrator.

    Parameters
    ----------
    spec : MapSpec
    c, theta0 : float
        The cell's reel rate c~ (1) and initial angle (rad).

    Returns
    -------
    int
        0 oscillating, 1 spinning prograde, 2 spinning retrograde (3 undetermined: a 3-D
        map's), by the map's model (:func:`tetherdyn.maps.models.model_of`).

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_spec
    >>> classify_cell(make_spec([0.5], [0.6], 2.0), 0.6, 0.5)
    0
    """
    return model_of(spec).classify_cell(spec, c, theta0)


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


# ---- root finding on many brackets ---------------------------------------------------
#: Two functions of many points at once: ``f(x) -> (g0(x), g1(x))``.
Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
#: Most regula-falsi iterations before a root is taken as it stands (each gains several
#: digits once close; 60 bisections would already reach 1e-18 of a grid cell).
MAX_ITERATIONS = 60


def _pick(values: tuple[np.ndarray, np.ndarray], use_rate: np.ndarray) -> np.ndarray:
    """Per point, the second function's value where ``use_rate``, else the first's."""
    return np.where(use_rate, values[1], values[0])


def regula_falsi(f: Evaluate, lo: np.ndarray, hi: np.ndarray, f_lo: np.ndarray,
                 f_hi: np.ndarray, use_rate: np.ndarray, tol: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised Illinois regula falsi on brackets with f_lo f_hi < 0.

    Parameters
    ----------
    f : callable
        ``f(x) -> (g0, g1)``: two functions of the points ``x`` (for the boundaries:
        E - 3/2 and the end rate theta').
    lo, hi : numpy.ndarray
        The brackets.
    f_lo, f_hi : numpy.ndarray
        The chosen function at their ends, of opposite signs.
    use_rate : numpy.ndarray of bool
        Per root, whether the function is g1 (else g0).
    tol : float
        Stop once a bracket or the last change is below this (same unit as x).

    Returns
    -------
    tuple of numpy.ndarray
        (root, its last change: how far the iteration still moved it, slope f' there,
        f at the root).

    Examples
    --------
    >>> import numpy as np
    >>> f = lambda x: (x * x - 2.0, x - 1.0)
    >>> lo, hi = np.array([1.0, 0.0]), np.array([2.0, 3.0])
    >>> use_rate = np.array([False, True])  # the roots of x^2 - 2 and of x - 1
    >>> x, *_ = regula_falsi(f, lo, hi, np.array([-1.0, -1.0]), np.array([2.0, 2.0]),
    ...                      use_rate, 1e-12)
    >>> np.round(x, 10).tolist()
    [1.4142135624, 1.0]
    """
    lo, hi, f_lo, f_hi = (np.array(a, dtype=float) for a in (lo, hi, f_lo, f_hi))
    x = 0.5 * (lo + hi)
    fxs = np.full(lo.size, np.nan)
    side = np.zeros(lo.size, np.int8)  # which end stayed last time (Illinois)
    active = np.ones(lo.size, np.bool_)
    prev = np.full(lo.size, np.inf)
    for _ in range(MAX_ITERATIONS):
        k = np.nonzero(active)[0]
        if k.size == 0:
            break
        denom = f_hi[k] - f_lo[k]
        xs = np.where(denom != 0.0, lo[k] - f_lo[k] * (hi[k] - lo[k]) / denom,
                      0.5 * (lo[k] + hi[k]))
        bad = ~((xs > lo[k]) & (xs < hi[k]))
        xs[bad] = 0.5 * (lo[k] + hi[k])[bad]
        fx = _pick(f(xs), use_rate[k])
        left = np.sign(fx) == np.sign(f_lo[k])
        # Illinois: halve the function value of an end that stays twice in a row
        i_l, i_r = k[left], k[~left]
        f_hi[i_l] = np.where(side[i_l] == 1, 0.5 * f_hi[i_l], f_hi[i_l])
        f_lo[i_r] = np.where(side[i_r] == -1, 0.5 * f_lo[i_r], f_lo[i_r])
        lo[i_l], f_lo[i_l], side[i_l] = xs[left], fx[left], 1
        hi[i_r], f_hi[i_r], side[i_r] = xs[~left], fx[~left], -1
        done = (hi[k] - lo[k] <= tol) | (np.abs(xs - prev[k]) <= 0.5 * tol) | (fx == 0.0)
        x[k], prev[k], fxs[k] = xs, xs, fx
        active[k[done]] = False
    slope = (f_hi - f_lo) / np.where(hi > lo, hi - lo, np.inf)
    moved = np.minimum(np.abs(x - prev), hi - lo)
    return x, np.where(np.isfinite(moved), moved, hi - lo), slope, fxs



# ---- the functions of theta0 whose roots are the boundaries -----------------------

def _fast_eval(spec: MapSpec, c: float, step: float) -> Evaluate:
    """(E - 3/2, theta') at the end of the reel-in for many theta0 of one row, fast kernel."""
    def f(th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        e, x2, *_ = _fast(spec, c, np.ascontiguousarray(th, dtype=float), step)
        return e - SEPARATRIX_ENERGY, x2
    return f


def _reference_eval(spec: MapSpec, c: float) -> Evaluate:
    def f(th: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = [reference(spec, c, float(x)) for x in th]
        return (np.array([o[0] for o in out]) - SEPARATRIX_ENERGY,
                np.array([o[2] for o in out]))
    return f


def _error_estimate(spec: MapSpec, c: float, x: np.ndarray, rate: np.ndarray,
                    slope: np.ndarray, width: np.ndarray, step: float,
                    fine: np.ndarray) -> np.ndarray:
    """Integration error of roots ``x`` found at ``step`` (where f is ``fine``): f at twice
    the step too, Richardson for order 4, over the slope; never below the root's last
    change ``width``."""
    coarse = _pick(_fast_eval(spec, c, 2.0 * step)(x), rate)
    fine = np.array(fine, dtype=float)
    missing = ~np.isfinite(fine)
    if missing.any():
        fine[missing] = _pick(_fast_eval(spec, c, step)(x[missing]), rate[missing])
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.abs(coarse - fine) / RICHARDSON / np.abs(slope)
    return np.maximum(np.where(np.isfinite(err), err, width), width)


def _refine(spec: MapSpec, c: float, lo: np.ndarray, hi: np.ndarray, f_lo: np.ndarray,
            f_hi: np.ndarray, use_rate: np.ndarray, tol: float
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Roots in the brackets [lo, hi] (f_lo, f_hi at ``BOUNDARY_STEP``, of opposite signs),
    coarse to fine: regula falsi at the map's ``COARSE_STEP`` to ``COARSE_TOL_FACTOR`` x tol
    (a quarter of the cost an evaluation), then one secant step at ``BOUNDARY_STEP`` from
    that root and a point twice as far the other way: where the two bracket the fine root,
    regula falsi finishes in that tiny bracket; elsewhere in the original bracket, shrunk by
    both points. Every bracket is kept by fine-step signs, so the coarse step's error only
    costs iterations, never correctness. Returns (root, last change, slope, f there)."""
    fine = _fast_eval(spec, c, BOUNDARY_STEP)
    coarse = _fast_eval(spec, c, COARSE_STEP)
    lo, hi, f_lo, f_hi = (np.array(a, dtype=float) for a in (lo, hi, f_lo, f_hi))
    xc, _, sc, _ = regula_falsi(coarse, lo, hi, f_lo, f_hi, use_rate,
                                COARSE_TOL_FACTOR * tol)
    f1 = _pick(fine(xc), use_rate)
    with np.errstate(divide="ignore", invalid="ignore"):
        step = np.where(np.isfinite(sc) & (sc != 0.0), f1 / sc, 0.0)
    x3 = np.clip(xc - 2.0 * step, lo, hi)
    x3 = np.where(x3 == xc, np.clip(xc + np.where(f1 * f_lo > 0, tol, -tol), lo, hi), x3)
    f3 = _pick(fine(x3), use_rate)
    for x, fx in ((xc, f1), (x3, f3)):  # shrink each bracket by the points it contains
        left = (np.sign(fx) == np.sign(f_lo)) & (x > lo) & (x < hi)
        right = (np.sign(fx) == np.sign(f_hi)) & (x > lo) & (x < hi)
        lo, f_lo = np.where(left, x, lo), np.where(left, fx, f_lo)
        hi, f_hi = np.where(right, x, hi), np.where(right, fx, f_hi)
    exact = (f1 == 0.0) | (f3 == 0.0)
    x, moved, slope, fx = regula_falsi(fine, lo, hi, f_lo, f_hi, use_rate, tol)
    x = np.where(f1 == 0.0, xc, np.where(f3 == 0.0, x3, x))
    fx = np.where(exact, 0.0, fx)
    return x, np.where(exact, 0.0, moved), slope, fx


@dataclass(frozen=True)
class _Brackets:
    """The grid's class changes of one row, as the fast kernel at ``BOUNDARY_STEP`` sees
    them: bracket ends ``lo``, ``hi`` (rad) and their grid states, (E - 3/2, theta') there
    (``g_lo``, ``g_hi``), whether the root is one of theta' (spin | spin), the root
    function at the ends and whether it changes sign (``ok``)."""

    lo: np.ndarray
    hi: np.ndarray
    s_lo: np.ndarray
    s_hi: np.ndarray
    g_lo: tuple[np.ndarray, np.ndarray]
    g_hi: tuple[np.ndarray, np.ndarray]
    use_rate: np.ndarray
    f_lo: np.ndarray
    f_hi: np.ndarray
    ok: np.ndarray


def _brackets(spec: MapSpec, c: float, state: np.ndarray, j: np.ndarray) -> _Brackets:
    """The brackets [theta0[j], theta0[j + 1]] of row ``state`` (at c~ ``c``)."""
    th = spec.theta0
    fast = _fast_eval(spec, c, BOUNDARY_STEP)
    s_lo, s_hi = state[j].astype(int), state[j + 1].astype(int)
    lo, hi = th[j].astype(float), th[j + 1].astype(float)
    g_lo, g_hi = fast(lo), fast(hi)
    use_rate = (s_lo != 0) & (s_hi != 0)
    f_lo, f_hi = _pick(g_lo, use_rate), _pick(g_hi, use_rate)
    return _Brackets(lo=lo, hi=hi, s_lo=s_lo, s_hi=s_hi, g_lo=g_lo, g_hi=g_hi,
                     use_rate=use_rate, f_lo=f_lo, f_hi=f_hi,
                     ok=np.sign(f_lo) * np.sign(f_hi) < 0)


def _reference_crossings(spec: MapSpec, c: float, br: _Brackets, tol: float
                         ) -> list[tuple[Any, ...]]:
    """Rows of the brackets whose ends the finer integration no longer separates: the two
    ends agree at this step (the map's accuracy pass settled them at the reference's
    precision), so those are bisected with the reference."""
    rows: list[tuple[Any, ...]] = []
    for jj in np.nonzero(~br.ok)[0]:
        a, b = classify_cell(spec, c, br.lo[jj]), classify_cell(spec, c, br.hi[jj])
        if a != b:
            x, a, b, w = _bisect(spec, c, float(br.lo[jj]), float(br.hi[jj]), a, b, tol)
            rows.append((c, x, a, b, w, w, "reference"))
    return rows


def _fast_roots(spec: MapSpec, c: float, br: _Brackets, k: np.ndarray, tol: float
                ) -> tuple[np.ndarray, ...]:
    """Roots of the brackets ``k`` (:func:`_refine`), a spin | spin root that has E < 3/2
    (an oscillating sliver) replaced by the sliver's two edges (:func:`_sliver_edges`).
    Returns (root, state below, state above, use_rate, last change, slope, f there)."""
    x, width, slope, fx = _refine(spec, c, br.lo[k], br.hi[k], br.f_lo[k], br.f_hi[k],
                                  br.use_rate[k], tol)
    # spin | spin through an oscillating sliver: E < 3/2 at the root of theta'
    e_root, _ = _fast_eval(spec, c, BOUNDARY_STEP)(x)
    sliver = br.use_rate[k] & (e_root < 0.0)
    keep = ~sliver
    parts = [(x[keep], br.s_lo[k][keep], br.s_hi[k][keep], br.use_rate[k][keep],
              width[keep], slope[keep], fx[keep])]
    if np.any(sliver):
        parts += _sliver_edges(spec, c, br, k[sliver], x[sliver], e_root[sliver], tol)
    return tuple(np.concatenate(column) for column in zip(*parts, strict=True))


def _sliver_edges(spec: MapSpec, c: float, br: _Brackets, ks: np.ndarray, xr: np.ndarray,
                  er: np.ndarray, tol: float) -> list[tuple[np.ndarray, ...]]:
    """The two edges (roots of E - 3/2) of the oscillating slivers at the roots ``xr``
    (where E - 3/2 is ``er``) of the brackets ``ks``, as :func:`_fast_roots`' columns."""
    el, eh = br.g_lo[0][ks], br.g_hi[0][ks]
    no_rate = np.zeros(ks.size, np.bool_)
    xa, wa, sa, fa = _refine(spec, c, br.lo[ks], xr, el, er, no_rate, tol)
    xb, wb, sb, fb = _refine(spec, c, xr, br.hi[ks], er, eh, no_rate, tol)
    zero = np.zeros(ks.size, int)
    return [(xa, br.s_lo[ks], zero, no_rate, wa, sa, fa),
            (xb, zero, br.s_hi[ks], no_rate, wb, sb, fb)]


def _polish(spec: MapSpec, c: float, x: np.ndarray, rate: np.ndarray, width: np.ndarray,
            err: np.ndarray, tol: float) -> np.ndarray:
    """Roots ``x`` whose error estimate ``err`` exceeds ``tol`` refined again at each of
    ``FINER_STEPS``, then with the reference, on a bracket of a few estimated errors;
    ``x``, ``width`` and ``err`` are updated in place. Returns the method of each root."""
    th = spec.theta0
    method = np.full(x.size, "fast", dtype=object)
    for step in (*FINER_STEPS, None):
        redo = np.nonzero(err > tol)[0]
        if redo.size == 0:
            break
        f = _reference_eval(spec, c) if step is None else _fast_eval(spec, c, step)
        half = np.maximum(REFERENCE_BRACKET * err[redo], 4.0 * tol)
        a_ = np.maximum(x[redo] - half, th[0])
        b_ = np.minimum(x[redo] + half, th[-1])
        fa, fb = _pick(f(a_), rate[redo]), _pick(f(b_), rate[redo])
        good = np.sign(fa) * np.sign(fb) < 0
        if not np.any(good):
            continue
        g = redo[good]
        xr, wr, sr, fr = regula_falsi(f, a_[good], b_[good], fa[good], fb[good], rate[g],
                                      tol)
        x[g], width[g] = xr, wr
        if step is None:
            err[g], method[g] = wr, "reference"
        else:
            err[g] = _error_estimate(spec, c, xr, rate[g], sr, wr, step, fr)
            method[g] = f"fast h={step:g}"
    return method


def _row_boundaries(spec: MapSpec, i: int, state: np.ndarray, tol: float
                    ) -> list[tuple[Any, ...]]:
    """Refined crossings of row ``i`` (energy criterion): each grid change bracketed
    (:func:`_brackets`); where the fast kernel no longer separates its ends, bisected with
    the reference (:func:`_reference_crossings`); elsewhere its roots found
    (:func:`_fast_roots`), their errors estimated and refined to ``tol``
    (:func:`_polish`)."""
    c = float(spec.c[i])
    j = np.nonzero(state[1:] != state[:-1])[0]
    if j.size == 0:
        return []
    br = _brackets(spec, c, state, j)
    rows = _reference_crossings(spec, c, br, tol)
    k = np.nonzero(br.ok)[0]
    if k.size == 0:
        return rows
    x, below, above, rate, width, slope, fx = _fast_roots(spec, c, br, k, tol)
    err = _error_estimate(spec, c, x, rate, slope, width, BOUNDARY_STEP, fx)
    method = _polish(spec, c, x, rate, width, err, tol)
    for n in range(x.size):
        rows.append((c, float(x[n]), int(below[n]), int(above[n]), float(width[n]),
                     float(err[n]), str(method[n])))
    return rows


def _row_boundaries_sign_change(spec: MapSpec, i: int, state: np.ndarray, tol: float
                                ) -> list[tuple[Any, ...]]:
    c = float(spec.c[i])
    th = spec.theta0
    rows = []
    for j in np.nonzero(state[1:] != state[:-1])[0]:
        lo, hi = float(th[j]), float(th[j + 1])
        # the grid's classes come from the fast pass; re-evaluate the ends with the reference
        s_lo, s_hi = classify_cell(spec, c, lo), classify_cell(spec, c, hi)
        if s_lo == s_hi:
            continue
        x, a, b, width = _bisect(spec, c, lo, hi, s_lo, s_hi, tol)
        rows.append((c, x, a, b, width, width, "reference"))
    return rows


def _slices(ds: Any) -> list[tuple[dict[str, float], MapSpec, np.ndarray]]:
    """(lead coordinates, spec, state) for the map or every (R, omega0, phi0) slice of a
    sweep."""
    lead = [d for d in ds["state"].dims if d not in ("c", "theta0")]
    if not lead:
        return [({}, spec_from_dataset(ds), np.asarray(ds["state"].values))]
    out = []
    stacked = ds["state"].stack(_lead=lead)
    for k in range(stacked.sizes["_lead"]):
        one = stacked.isel(_lead=k)
        coords = {d: float(one[d].values) for d in lead}
        spec = spec_from_dataset(ds, ratio=coords.get("ratio"), omega0=coords.get("omega0"),
                                 phi0=coords.get("phi0"))
        out.append((coords, spec, np.asarray(one.transpose("c", "theta0").values)))
    return out


def boundaries(ds: Any, *, tol: float = 1e-10, workers: int | None = None,
               progress: Callable[[int, int], None] | None = None) -> Any:
    """Table of class changes along every c~ row of map (or sweep) ``ds``, refined to ``tol``.

    Parameters
    ----------
    ds
        A map or sweep Dataset (from :func:`tetherdyn.retrieval_map`, :func:`tetherdyn.sweep`
        or :func:`tetherdyn.open_map`).
    tol
        Target accuracy of each boundary, rad.
    workers
        Threads (default: all cores).
    progress
        Called as ``progress(rows done, rows)``.

    Returns
    -------
    pandas.DataFrame
        Columns (ratio, omega0 for a sweep's dimensions,) c, theta0_boundary (rad),
        state_below, state_above (0 oscillating, 1/2 spinning pro/retrograde), bracket (how
        far the last iteration still moved the root, rad: its convergence), error (estimated
        error of the boundary, rad: the convergence where the reference settled it, else the
        fast kernel's Richardson estimate at its step) and method ("fast", "fast h=STEP"
        for a finer step, or "reference").


    Examples
    --------
    >>> import numpy as np, tetherdyn as td
    >>> theta0 = np.linspace(-np.pi / 2, np.pi / 2, 41)
    >>> ds = td.retrieval_map(theta0, np.linspace(0.05, 0.75, 15), 10.0)
    >>> table = td.boundaries(ds, tol=1e-10)
    >>> list(table.columns)
    ['c', 'theta0_boundary', 'state_below', 'state_above', 'bracket', 'error', 'method']
    >>> row = table.iloc[0]  # the first class change on the slowest row
    >>> float(row.c), round(float(row.theta0_boundary), 6)
    (0.05, -0.94632)
    >>> int(row.state_below), int(row.state_above)  # prograde spin | retrograde spin
    (1, 2)
    """
    import pandas as pd

    tol = _checks.positive("tol", tol)
    jobs = []
    for coords, spec, state in _slices(ds):
        # the energy criterion's classes are roots of smooth functions of theta0 in the
        # plane; the sign-change criterion's and the 3-D model's (a passage within the
        # hold decides) are bisected with the model's reference
        smooth = spec.rule.smooth and model_of(spec).name == "planar"
        row_fn = _row_boundaries if smooth else _row_boundaries_sign_change
        for i in range(spec.c.size):
            if np.any(state[i, 1:] != state[i, :-1]):
                jobs.append((coords, spec, i, state[i], row_fn))
    done = 0

    def work(job: Any) -> list[tuple[Any, ...]]:
        coords, spec, i, row, fn = job
        return [(*coords.values(), *r) for r in fn(spec, i, row, tol)]

    rows: list[tuple[Any, ...]] = []
    with ThreadPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
        for part in pool.map(work, jobs):
            rows += part
            done += 1
            if progress is not None:
                progress(done, len(jobs))
    lead = list(jobs[0][0]) if jobs else [d for d in ds["state"].dims
                                          if d not in ("c", "theta0")]
    df = pd.DataFrame(rows, columns=[*lead, *COLUMNS])
    df = df.sort_values([*lead, "c", "theta0_boundary"], kind="stable", ignore_index=True)
    return df.astype({"state_below": "int8", "state_above": "int8"})


# ---- the table of boundaries as a CSV file -------------------------------------------
#: The unit of every column a boundaries table may have ("1": nondimensional).
COLUMN_UNITS = {
    "ratio": "1 (R = L_i / L_f)",
    "omega0": "1 (initial d theta / d tau, tau = Omega t)",
    "phi0": "rad (initial angle out of the orbital plane; a 3-D sweep)",
    "c": "1 (c~ = c / Omega)",
    "theta0_boundary": "rad (initial angle where the state changes)",
    "state_below": "state name just below theta0_boundary",
    "state_above": "state name just above theta0_boundary",
    "bracket": "rad (how far the last iteration still moved the root)",
    "error": "rad (estimated error of theta0_boundary)",
    "method": "which integrator settled the root: fast, fast h=STEP or reference",
}
#: The map parameters echoed in the header.
ECHOED_ATTRS = ("ratio", "omega0", "law", "criterion", "hold", "step", "stop_ramp", "phi0",
                "phi_rate0")
#: Significant figures of a parameter in the header (a comment to read; the map file and
#: the data columns keep full precision).
HEADER_DIGITS = 6


def header_value(value: Any) -> str:
    """A parameter as the header shows it: a float rounded to :data:`HEADER_DIGITS`
    significant figures (shown as Python shows that float: 10.0, 62.8319), anything else
    as it is.

    Parameters
    ----------
    value
        The parameter.

    Returns
    -------
    str

    Examples
    --------
    >>> import math
    >>> header_value(20 * math.pi), header_value(10.0), header_value("uniform")
    ('62.8319', '10.0', 'uniform')
    """
    if isinstance(value, float | np.floating):  # rounded, then as Python shows a float
        return repr(float(f"{float(value):.{HEADER_DIGITS}g}"))
    return str(value)


def header_lines(table: Any, attrs: dict[str, Any] | None = None) -> list[str]:
    """The comment lines that open a boundaries CSV file.

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`tetherdyn.maps.boundary.boundaries`.
    attrs : dict, optional
        The map's attrs, whose parameters are echoed.

    Returns
    -------
    list of str
        Lines starting with ``#``, without line ends.

    Examples
    --------
    >>> import pandas as pd
    >>> header_lines(pd.DataFrame(columns=["c", "theta0_boundary"]))[2]
    '# c: 1 (c~ = c / Omega)'
    """
    lines = [f"# tetherdyn {__version__}: class boundaries of a theta0-c~ retrieval map",
             "# columns and units:"]
    lines += [f"# {k}: {COLUMN_UNITS[k]}" for k in table.columns if k in COLUMN_UNITS]
    names = STATE_NAMES_3D if attrs and "phi_rate0" in attrs else STATE_NAMES  # a 3-D map's
    lines.append("# states: " + ", ".join(f"{name} ({code})"
                                          for code, name in enumerate(names)))
    echoed = [f"{k}={header_value(attrs[k])}" for k in ECHOED_ATTRS if attrs and k in attrs]
    if echoed:
        lines.append("# map: " + " ".join(echoed))
    return lines


def named_states(table: Any) -> Any:
    """A copy of ``table`` with the state columns as names instead of codes.

    Parameters
    ----------
    table : pandas.DataFrame

    Returns
    -------
    pandas.DataFrame

    Examples
    --------
    >>> import pandas as pd
    >>> named_states(pd.DataFrame({"state_below": [0], "state_above": [2]})).iloc[0].tolist()
    ['oscillating', 'spinning_retrograde']
    """
    out = table.copy()
    for k in ("state_below", "state_above"):
        if k in out:
            out[k] = [STATE_NAMES_3D[int(s)] for s in out[k]]  # 3: a 3-D map's
    return out


def write_csv(table: Any, path: str | os.PathLike[str], attrs: dict[str, Any] | None = None
              ) -> None:
    """Write a boundaries table to ``path`` as CSV: the header of :func:`header_lines`,
    then the table with the states named (:func:`named_states`).

    Parameters
    ----------
    table : pandas.DataFrame
        From :func:`tetherdyn.maps.boundary.boundaries`.
    path : str or os.PathLike
        The file (written as it is: make it atomic with
        :func:`tetherdyn.files.atomic.atomic_path`).
    attrs : dict, optional
        The map's attrs, whose parameters are echoed in the header.

    Examples
    --------
    >>> import os, tempfile, pandas as pd
    >>> path = os.path.join(tempfile.mkdtemp(), "b.csv")
    >>> write_csv(pd.DataFrame({"c": [0.3], "theta0_boundary": [1.1], "state_below": [0],
    ...                         "state_above": [1]}), path)
    >>> row = pd.read_csv(path, comment="#").to_dict("records")[0]
    >>> row["theta0_boundary"], row["state_below"], row["state_above"]
    (1.1, 'oscillating', 'spinning_prograde')
    """
    with open(path, "w", newline="") as fh:
        fh.write("\n".join(header_lines(table, attrs)) + "\n")
        named_states(table).to_csv(fh, index=False)  # floats as repr: exact round trip
