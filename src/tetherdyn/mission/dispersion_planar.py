"""The planar engine of the Monte Carlo dispersions: every sample through the batch map
engine's integrator, its verdict and its minimum tension.

Every sample is integrated through its reel-in by the batch map engine's integrator
(:mod:`tetherdyn.maps.kernels`: the conformally symplectic SRKN_6^b splitting with exact drifts,
the polynomial sine). Once c or L_f is dispersed no two samples share c~ and R, while a
:func:`tetherdyn.maps.kernels.fast_row` row's cells share its rate, so (no binning, which would
approximate):

- ``method="lockstep"`` (default): samples sorted by tau_r are cut into blocks of
  ``BLOCK_CELLS``; a block advances in lock-step like a map row, with per-cell drift
  factors, kicks and step (each h = tau_1 / n <= ``step``, n shared by the block), the
  innermost loop over cells (:func:`_lockstep_block`);
- ``method="rows"``: each sample is its own one-cell row of ``fast_row`` (with the map's
  early exit), called from a compiled loop (:func:`_planar_batch`).

Measured (``benchmarks/dispersion_speed.py``): lockstep is about 4.7 times faster. Both
run on threads (the kernels release the GIL) and agree to the fast pass's error.
The verdict is the map's: the end energy E against 3/2 (exact for the planar hold, model
notes section 4) and against the amplitude limit's energy; a sample whose fast-pass E lies
within ``ENERGY_MARGIN`` of either is recomputed with the DOP853 reference
(:func:`tetherdyn.maps.kernels.reference_cell`, the map's tolerances), so the probabilities are
exact up to the Monte Carlo error. The mission's smooth stop is flown by every sample.

Minimum tension, per sample (nondimensional T / (m_bar Omega^2 L_i), then N):

- reel-in (stop ramp included): the same SRKN_6^b steps sample the rigid tension
  L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~'' at every step point and refine each local minimum
  by the parabola through it and its two neighbours (error O(h^3): at most ~1 % of the
  hanging tension 3/R at step 0.2, measured in the tests against solve_ivp); a sample whose
  minimum lies within ``TENSION_RECHECK`` (of 3/R) of the limit is integrated again at
  step / ``TENSION_REFINE`` (error ~500 times smaller; the DOP853 reference
  :func:`tetherdyn.maps.kernels.reference_tension_min` samples 0.05 apart, which misses the
  minimum by more, see ``design.TENSION_SAMPLE_ERROR``);
- hold (if the mission holds): closed form over the whole libration or rotation at the
  end energy, :func:`hold_bracket_min` / R;
- the abrupt stop's impulse (a push, :attr:`tetherdyn.mission.design.Design.stop_slack`) is the
  same for every sample and is reported by the design itself, not counted here.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numba as nb
import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core.model import SEPARATRIX_ENERGY, spin_exit_energy
from tetherdyn.maps import kernels
from tetherdyn.maps.api import DEFAULT_STEP, SPIN_EXIT_MARGIN, MapSpec

from .dispersion_sampling import Outcomes, Samples

#: Fast-pass E within this of 3/2 or of the amplitude limit's energy: recomputed with the
#: reference (the map's ``margin``: ten times the fast pass's worst energy error, ~1e-3).
ENERGY_MARGIN = MapSpec.margin
#: A reel-in tension minimum within this fraction of the hanging tension at the final
#: length (3/R, nondimensional) from the limit is recomputed with the reference: several
#: times the worst sampling error of the step-point parabola measured in the tests.
TENSION_RECHECK = 0.05
#: Step divisor of the second tension pass on the samples near the limit: the step-point
#: parabola's error falls as h^3 (512 times at 8).
TENSION_REFINE = 8
#: Samples per lock-step block: sorted by tau_r, neighbours differ little in it, so few
#: steps are wasted; small enough that the working arrays stay in cache.
BLOCK_CELLS = 256
#: Ways the planar engine can run (:func:`planar_engine`).
PLANAR_METHODS = ("lockstep", "rows")


def hold_bracket_min(e: Any, x2: Any) -> np.ndarray:
    """Least x2^2 + 2 x2 + 3 cos^2 x1 over the hold at energy ``e`` (x2's sign: direction).

    With s = sin^2 x1 and x2 = +-sqrt(2E - 3 s) the bracket is
    f(s) = 2E + 3 - 6 s +- 2 sqrt(2E - 3 s), s in [0, min(1, 2E/3)]. The retrograde branch
    is convex with its least at sqrt(2E - 3 s) = 1/2 (value 5/2 - 2E) when that s lies in
    the range, else at its end: s = 0 for a libration with 2E < 1/4
    (:func:`tetherdyn.mission.design.hold_tension_factor`), s = 1 for a rotation
    (2E - 3 - 2 sqrt(2E - 3)). A libration visits both branches; a rotation only the one
    of its direction, and the prograde branch decreases in s: 2E - 3 + 2 sqrt(2E - 3).

    Parameters
    ----------
    e
        Pendulum energy E of the hold (nondimensional; per sample).
    x2
        theta' at the start of the hold (its sign is a rotation's direction).

    Returns
    -------
    numpy.ndarray
        The least bracket (nondimensional); the least hold tension is it times L~ = 1/R,
        in m_bar Omega^2 L_i.

    Examples
    --------
    At rest on the vertical the bracket is 3 (the hanging tension 3/R):

    >>> float(hold_bracket_min(0.0, 0.0))
    3.0
    """
    e = np.asarray(e, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    two_e = 2.0 * e
    libr = e < SEPARATRIX_ENERGY
    small = np.where(two_e >= 0.25, 2.5 - two_e,
                     two_e + 3.0 - 2.0 * np.sqrt(np.maximum(two_e, 0.0)))
    y = np.sqrt(np.maximum(two_e - 3.0, 0.0))
    retro = np.where(two_e - 0.25 <= 3.0, 2.5 - two_e, y * y - 2.0 * y)
    pro = y * y + 2.0 * y
    return np.where(libr, small, np.where(x2 < 0.0, retro, pro))


# --------------------------------------------------------------------------- compiled


@nb.njit(cache=True)
def _tension_at(law: int, lawp: np.ndarray, t: float, a: float, b: float) -> float:
    ell, acc = kernels._length_accel(law, lawp, t)
    cs = math.cos(a)
    return ell * (b * b + 2.0 * b + 3.0 * cs * cs) - acc


@nb.njit(cache=True)
def parabola_min(t0: float, y0: float, t1: float, y1: float, t2: float, y2: float) -> float:
    """Least value of the parabola through three samples whose middle one is a local
    minimum (else the middle sample). Compiled (numba).

    Parameters
    ----------
    t0, y0, t1, y1, t2, y2
        The samples (t increasing; any units; y0 not finite: no left neighbour).

    Returns
    -------
    float
        The parabola's least value on [t0, t2], at most y1.

    Examples
    --------
    >>> parabola_min(-1.0, 1.0, 0.5, 0.25, 1.0, 1.0)  # samples of t^2
    0.0
    """
    if not (math.isfinite(y0) and y1 <= y0 and y1 <= y2):
        return y1
    d1 = (y1 - y0) / (t1 - t0)
    d2 = (y2 - y1) / (t2 - t1)
    a = (d2 - d1) / (t2 - t0)
    if a <= 0.0:
        return y1
    ts = 0.5 * (t0 + t1) - d1 / (2.0 * a)
    ts = min(max(ts, t0), t2)
    return min(y1, y0 + d1 * (ts - t0) + a * (ts - t0) * (ts - t1))


@nb.njit(cache=True)
def _reel_tension(theta0: float, omega0: float, law: int, lawp: np.ndarray, n_main: int,
                  n_ramp: int, drift: np.ndarray, kick: np.ndarray
                  ) -> tuple[float, float, float, float]:
    """The reel-in with the fast pass's steps (as :func:`kernels.fast_row`, no early exit):
    (least tension, E, x1, x2 at the end of the reel-in)."""
    x = np.array([theta0])
    u = np.array([1.0 + omega0])
    tum = np.zeros(1, dtype=np.bool_)
    g = np.empty(drift.size)
    q = np.empty(drift.size)
    t1, d = lawp[kernels.P_RAMP_START], lawp[kernels.P_RAMP]
    h1 = t1 / n_main if n_main > 0 else 0.0
    h2 = d / n_ramp if n_ramp > 0 else 0.0
    if n_main > 0:
        kernels._factors(law, lawp, 0.0, h1, False, drift, g, q)
    ta, ya = 0.0, _tension_at(law, lawp, 0.0, theta0, omega0)
    tb, yb = ta, ya
    t_min = ya
    for s in range(n_main + n_ramp):
        ramp = s >= n_main
        h = h2 if ramp else h1
        t = t1 + (s - n_main) * h2 if ramp else s * h1
        if ramp or law == kernels.LAW_UNIFORM:
            kernels._factors(law, lawp, t, h, ramp, drift, g, q)
        kernels._advance(x, u, tum, 1, h, drift, kick, g, q)
        tc, yc = t + h, _tension_at(law, lawp, t + h, x[0], u[0] - 1.0)
        if s > 0:
            t_min = min(t_min, parabola_min(ta, ya, tb, yb, tc, yc))
        t_min = min(t_min, yc)
        ta, ya, tb, yb = tb, yb, tc, yc
    v = u[0] - 1.0
    sn = math.sin(x[0])
    return t_min, 0.5 * v * v + 1.5 * sn * sn, x[0], v


@nb.njit(cache=True, nogil=True)
def _planar_batch(theta0: np.ndarray, omega0: np.ndarray, c: np.ndarray, ratio: np.ndarray,
                  law: int, stop_ramp: float, step: float, spin_energy: float,
                  e_limit: float, margin: float, t_limit: float, t_margin: float,
                  rtol: float, atol: float, with_tension: bool, drift: np.ndarray,
                  kick: np.ndarray, energy: np.ndarray, e_end: np.ndarray, x2_end: np.ndarray,
                  t_reel: np.ndarray, rechecked: np.ndarray, t_rechecked: np.ndarray,
                  failed: np.ndarray) -> int:
    """Every sample as its own one-cell row of :func:`kernels.fast_row`, the doubtful ones
    rechecked with the reference, plus (``with_tension``) the tension pass; without it
    ``t_reel`` is NaN and ``e_end``/``x2_end`` come from the verdict. Returns the function
    evaluations."""
    n = theta0.size
    evals = 0
    lawp = np.empty(4)
    th = np.empty(1)
    e1, a1, b1 = np.empty(1), np.empty(1), np.empty(1)
    tum1, stop1 = np.zeros(1, np.bool_), np.zeros(1, np.bool_)
    sg1 = np.zeros(1, np.int64)
    for i in range(n):
        tau_r = math.log(ratio[i]) / c[i]
        lawp[kernels.P_C] = c[i]
        lawp[kernels.P_SLOPE] = -(1.0 - 1.0 / ratio[i]) / tau_r
        lawp[kernels.P_RAMP_START] = tau_r - 0.5 * stop_ramp
        lawp[kernels.P_RAMP] = stop_ramp
        t1 = lawp[kernels.P_RAMP_START]
        n_main = math.ceil(t1 / step) if t1 > 0.0 else 0
        n_ramp = math.ceil(stop_ramp / step) if stop_ramp > 0.0 else 0
        th[0] = theta0[i]
        evals += kernels.fast_row(th, omega0[i], law, lawp, n_main, n_ramp, 0.0, 0,
                                  spin_energy, drift, kick, e1, a1, b1, tum1, stop1, sg1)
        e = e1[0]
        if not stop1[0] and (abs(e - SEPARATRIX_ENERGY) < margin
                             or abs(e - e_limit) < margin):
            er, _, _, _, _, nf, ok = kernels.reference_cell(theta0[i], omega0[i], law, lawp,
                                                            0.0, rtol, atol)
            evals += nf
            e = er
            rechecked[i] = True
            failed[i] = failed[i] or not ok
        energy[i] = e
        if not with_tension:
            t_reel[i], e_end[i], x2_end[i] = math.nan, e, b1[0]
            continue
        tm, ee, _, vv = _reel_tension(theta0[i], omega0[i], law, lawp, n_main, n_ramp,
                                      drift, kick)
        evals += (n_main + n_ramp) * kick.size
        t_rechecked[i] = abs(tm - t_limit) < t_margin * 3.0 / ratio[i]
        t_reel[i] = tm
        e_end[i] = e if rechecked[i] else ee
        x2_end[i] = vv
    return evals


@nb.njit(cache=True)
def lawp_of(c: float, ratio: float, stop_ramp: float, out: np.ndarray) -> None:
    """The kernels' law parameters (:func:`tetherdyn.maps.kernels.law_params`) into
    ``out``, compiled.

    Parameters
    ----------
    c
        Reel rate c~ (nondimensional, > 0).
    ratio
        R = L_i / L_f (> 1).
    stop_ramp
        Duration of the smooth stop (nondimensional).
    out
        Array of 4 to fill: c~, the uniform law's slope, the ramp's start, its duration.

    Returns
    -------
    None

    Examples
    --------
    >>> import numpy as np
    >>> p = np.empty(4)
    >>> lawp_of(0.5, float(np.exp(1.0)), 0.0, p)
    >>> [round(float(v), 6) for v in p]
    [0.5, -0.31606, 2.0, 0.0]
    """
    tau_r = math.log(ratio) / c
    out[kernels.P_C] = c
    out[kernels.P_SLOPE] = -(1.0 - 1.0 / ratio) / tau_r
    out[kernels.P_RAMP_START] = tau_r - 0.5 * stop_ramp
    out[kernels.P_RAMP] = stop_ramp


@nb.njit(cache=True, nogil=True, fastmath=True)
def _lockstep_steps(x: np.ndarray, u: np.ndarray, law: int, lawp: np.ndarray,
                    n_steps: int, h: np.ndarray, t0: np.ndarray, ramp: bool, fixed: bool,
                    with_tension: bool, drift: np.ndarray, kick: np.ndarray,
                    tp: np.ndarray, yp: np.ndarray, tq: np.ndarray, yq: np.ndarray,
                    t_min: np.ndarray) -> None:
    """``n_steps`` SRKN_6^b steps of every cell j at its own step h[j] from tau = t0[j],
    its own law parameters lawp[j]; ``fixed``: the drift factors do not depend on tau
    (exponential law at full rate), so they are computed once. Tension samples after each
    step refine ``t_min`` (the parabola through the last three, ``tp/yp``, ``tq/yq``)."""
    n = x.size
    m = kick.size
    g = np.empty((m + 1, n))
    q = np.empty((m + 1, n))
    dd = np.empty((m + 1, n))
    kk = np.empty((m, n))
    for j in range(n):
        for i in range(m + 1):
            dd[i, j] = drift[i] * h[j]
        for i in range(m):
            kk[i, j] = 1.5 * kick[i] * h[j]
    for s in range(n_steps):
        if s == 0 or not fixed:
            for j in range(n):
                t = t0[j] + s * h[j]
                for i in range(m + 1):
                    g[i, j], q[i, j] = kernels._drift_factors(law, lawp[j], t, dd[i, j], ramp)
                    t += dd[i, j]
        for i in range(m):
            for j in range(n):
                xj = x[j] + u[j] * q[i, j] - dd[i, j]
                x[j] = xj
                u[j] = u[j] * g[i, j] - kk[i, j] * kernels._sin(2.0 * xj)
        for j in range(n):
            x[j] = x[j] + u[j] * q[m, j] - dd[m, j]
            u[j] *= g[m, j]
        if with_tension:
            for j in range(n):
                tc = t0[j] + (s + 1) * h[j]
                yc = _tension_at(law, lawp[j], tc, x[j], u[j] - 1.0)
                t_min[j] = min(t_min[j], yc,
                               parabola_min(tp[j], yp[j], tq[j], yq[j], tc, yc))
                tp[j], yp[j], tq[j], yq[j] = tq[j], yq[j], tc, yc


@nb.njit(cache=True, nogil=True)
def _lockstep_block(theta0: np.ndarray, omega0: np.ndarray, c: np.ndarray,
                    ratio: np.ndarray, law: int, stop_ramp: float, step: float,
                    e_limit: float, margin: float, t_limit: float, t_margin: float,
                    rtol: float, atol: float, with_tension: bool, drift: np.ndarray,
                    kick: np.ndarray, energy: np.ndarray, e_end: np.ndarray,
                    x2_end: np.ndarray, t_reel: np.ndarray, rechecked: np.ndarray,
                    t_rechecked: np.ndarray, failed: np.ndarray) -> int:
    """A block of samples in lock-step (one fast_row-like row whose cells each carry their
    own c~, R and step), then the reference rechecks of :func:`_planar_batch`. All cells
    take the same number of steps, ceil(max tau_1 / step) at full rate (each its own
    h = tau_1 / steps <= step) and ceil(D / step) on the stop ramp; sort a block by tau_1
    so that few cells step finer than they need."""
    n = theta0.size
    lawp = np.empty((n, 4))
    t1 = np.empty(n)
    for j in range(n):
        lawp_of(c[j], ratio[j], stop_ramp, lawp[j])
        t1[j] = lawp[j, kernels.P_RAMP_START]
    t1_max = t1.max()
    n_main = math.ceil(t1_max / step) if t1_max > 0.0 else 0
    n_ramp = math.ceil(stop_ramp / step) if stop_ramp > 0.0 else 0
    x = theta0.copy()
    u = 1.0 + omega0
    t_min = np.empty(n)
    tp, yp, tq, yq = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    for j in range(n):
        y0 = _tension_at(law, lawp[j], 0.0, theta0[j], omega0[j])
        t_min[j] = y0
        tp[j], yp[j] = -1.0, math.inf  # no left neighbour at tau = 0
        yq[j] = y0
    h = t1 / n_main if n_main > 0 else np.zeros(n)
    evals = 0
    if n_main > 0:
        _lockstep_steps(x, u, law, lawp, n_main, h, np.zeros(n), False,
                        law == kernels.LAW_EXPONENTIAL, with_tension, drift, kick, tp, yp,
                        tq, yq, t_min)
        evals += n * n_main * kick.size
    if n_ramp > 0:
        h2 = np.full(n, stop_ramp / n_ramp)
        _lockstep_steps(x, u, law, lawp, n_ramp, h2, t1, True, False, with_tension, drift,
                        kick, tp, yp, tq, yq, t_min)
        evals += n * n_ramp * kick.size
    for j in range(n):
        v = u[j] - 1.0
        sn = math.sin(x[j])
        e = 0.5 * v * v + 1.5 * sn * sn
        e_end[j], x2_end[j] = e, v
        if abs(e - SEPARATRIX_ENERGY) < margin or abs(e - e_limit) < margin:
            er, _, xr2, _, _, nf, ok = kernels.reference_cell(theta0[j], omega0[j], law,
                                                              lawp[j], 0.0, rtol, atol)
            evals += nf
            e, e_end[j], x2_end[j] = er, er, xr2
            rechecked[j] = True
            failed[j] = failed[j] or not ok
        energy[j] = e
        tm = t_min[j] if with_tension else math.nan
        t_rechecked[j] = with_tension and abs(tm - t_limit) < t_margin * 3.0 / ratio[j]
        t_reel[j] = tm
    return evals


# --------------------------------------------------------------------------- engines


def planar_engine(s: Samples, law: str, stop_ramp: float, e_limit: float,
                  t_limit: float, hold: bool, *, step: float = DEFAULT_STEP,
                  threads: int | None = None, tension: bool = True,
                  method: str = "lockstep") -> Outcomes:
    """The planar dumbbell through the batch engine (module docstring).

    Parameters
    ----------
    s
        The samples (nondimensional; ``phi0`` and ``phi_rate0`` must be zero).
    law
        "exponential" or "uniform".
    stop_ramp
        Duration of the smooth stop, nondimensional (0: abrupt).
    e_limit
        Energy of the amplitude limit, (3/2) sin^2(limit): samples near it are rechecked.
    t_limit
        Tension limit, nondimensional (T / (m_bar Omega^2 L_i)): minima near it are redone
        at a finer step.
    hold
        The length is held after the reel-in (its closed-form tension enters the minimum).
    step
        Largest fast-pass step (nondimensional).
    threads
        Worker threads (default: all cores); results do not depend on it.
    tension
        False skips the tension pass: verdicts only, the tension minimum NaN.
    method
        "lockstep" (default) advances blocks of ``BLOCK_CELLS`` samples sorted by tau_r in
        lock-step, each cell with its own c~, R and step (:func:`_lockstep_block`); "rows"
        runs every sample as its own one-cell row of
        :func:`tetherdyn.maps.kernels.fast_row` (:func:`_planar_batch`; with the map's
        early exit). Both use the map's SRKN_6^b and the same reference rechecks.

    Returns
    -------
    Outcomes
        E, spin (E >= 3/2), the final amplitude (rad, inf when spinning) and the least
        tension (nondimensional) per sample, with the recheck counters.

    Examples
    --------
    >>> import numpy as np
    >>> one = np.ones(2)
    >>> s = Samples(theta0=np.array([0.14, 1.2]), omega0=0 * one, c_tilde=0.2 * one,
    ...             ratio=10 * one, phi0=0 * one, phi_rate0=0 * one)
    >>> o = planar_engine(s, "exponential", 0.0, 1.5, 0.0, True)
    >>> o.spin.tolist(), round(float(o.tension_min[0]), 2)
    ([False, True], 0.25)
    """
    _checks.choice("method", method, PLANAR_METHODS)
    if s.phi0.any() or s.phi_rate0.any():
        raise ValueError("the planar engine cannot disperse phi or phi' (out of the plane)")
    n = s.theta0.size
    energy, e_end, x2_end, t_reel = (np.empty(n) for _ in range(4))
    rechecked, t_rechecked, failed = (np.zeros(n, np.bool_) for _ in range(3))
    code = kernels.LAW_CODES[law]
    spin_e = spin_exit_energy(True, SPIN_EXIT_MARGIN)
    arrays = [np.ascontiguousarray(a) for a in (s.theta0, s.omega0, s.c_tilde, s.ratio)]
    outs = (energy, e_end, x2_end, t_reel, rechecked, t_rechecked, failed)
    workers = max(1, min(threads or os.cpu_count() or 1, n))
    if method == "rows":
        bounds = np.linspace(0, n, workers + 1).astype(int)
        blocks = [np.arange(bounds[k], bounds[k + 1]) for k in range(workers)]
    else:
        order = np.argsort(np.log(s.ratio) / s.c_tilde, kind="stable")
        blocks = [order[k:k + BLOCK_CELLS] for k in range(0, n, BLOCK_CELLS)]

    def run(idx: np.ndarray) -> int:
        ins = [a[idx] for a in arrays]
        res = [o[idx] for o in outs]
        if method == "rows":
            ev = _planar_batch(*ins, code, stop_ramp, step, spin_e, e_limit, ENERGY_MARGIN,
                               t_limit, TENSION_RECHECK, MapSpec.ref_rtol, MapSpec.ref_atol,
                               tension, kernels.DRIFT, kernels.KICK, *res)
        else:
            ev = _lockstep_block(*ins, code, stop_ramp, step, e_limit, ENERGY_MARGIN,
                                 t_limit, TENSION_RECHECK, MapSpec.ref_rtol,
                                 MapSpec.ref_atol, tension, kernels.DRIFT, kernels.KICK,
                                 *res)
        for o, r in zip(outs, res, strict=True):
            o[idx] = r
        return int(ev)

    if workers == 1:
        evals = sum(run(b) for b in blocks)
    else:
        with ThreadPoolExecutor(workers) as pool:
            evals = sum(pool.map(run, blocks))
    near = np.flatnonzero(t_rechecked)
    if near.size:
        # tension minima near the limit: again at step / TENSION_REFINE (the parabola's
        # error falls as h^3, ~500 times), in lock-step blocks; verdicts unchanged
        sub = [a[near] for a in arrays]
        t2 = np.empty(near.size)
        order = np.argsort(np.log(sub[3]) / sub[2], kind="stable")
        for k in range(0, near.size, BLOCK_CELLS):
            idx = order[k:k + BLOCK_CELLS]
            res = [np.empty(idx.size) for _ in range(4)] + [
                np.zeros(idx.size, np.bool_) for _ in range(3)]
            evals += _lockstep_block(*(a[idx] for a in sub), code, stop_ramp,
                                     step / TENSION_REFINE, e_limit, 0.0, t_limit, 0.0,
                                     MapSpec.ref_rtol, MapSpec.ref_atol, True, kernels.DRIFT,
                                     kernels.KICK, *res)
            t2[idx] = res[3]
        t_reel[near] = t2
    spin = energy >= SEPARATRIX_ENERGY
    with np.errstate(invalid="ignore"):
        amp = np.where(spin, np.inf,
                       np.arcsin(np.sqrt(np.clip(2.0 * energy / 3.0, 0.0, 1.0))))
    t_min = t_reel.copy()
    if hold:
        t_min = np.minimum(t_min, hold_bracket_min(e_end, x2_end) / s.ratio)
    return Outcomes(energy=energy, spin=spin, amplitude=amp, tension_min=t_min,
                    rechecked=int(rechecked.sum()), tension_rechecked=int(t_rechecked.sum()),
                    failed=int(failed.sum()), evals=int(evals))
