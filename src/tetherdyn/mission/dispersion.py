"""Monte Carlo dispersions of a retrieval design: the probability of ending spinning.

Plain SI floats in and out (rad, rad/s, relative fractions, N); units are parsed at the CLI
edge. A mission's nominal start (its ``theta0``, or the recommended start: the lower
equilibrium) is perturbed by independent Gaussian errors of

- the start angle theta0 (``theta``, rad) and the start rate d theta/dt (``rate``, rad/s);
- the reel rate c (``c``, relative: c~ = c/Omega and tau_r = ln R / c~ change);
- the final length L_f (``length_final``, relative: R = L_i/L_f and tau_r change; the reel
  runs at rate c until the length reaches L_f);
- the out-of-plane angle and rate (``phi``, ``phi_rate``): with either sigma > 0 every
  sample runs in 3-D (:func:`spatial_engine`, through :data:`ENGINES`: the compiled
  unit-vector DOP853 of the 3-D map, :mod:`tetherdyn.maps.kernels3d`), which adds
  P(undetermined) (E3 >= 3/2 without a passage of pi/2 within the 3-D hold) and the
  out-of-plane amplitude; the 3-D engine computes no tension (P(slack) is None there).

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

Probabilities carry Wilson score intervals (95 %). The same seed gives the same numbers:
the draws come from ``numpy.random.default_rng(seed)`` as one (6, N) standard-normal array
in the order of :data:`SIGMA_NAMES`, whatever sigmas are zero.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Any

import numba as nb
import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import scaling
from tetherdyn.core.model import SEPARATRIX_ENERGY, spin_exit_energy
from tetherdyn.maps import kernels, kernels3d
from tetherdyn.maps.api import DEFAULT_STEP, SPIN_EXIT_MARGIN, MapSpec
from tetherdyn.maps.kernels3d import _A as _A3
from tetherdyn.maps.kernels3d import _B as _B3
from tetherdyn.maps.kernels3d import _C as _C3
from tetherdyn.maps.kernels3d import _E3 as _E33
from tetherdyn.maps.kernels3d import _E5 as _E53

#: The error sources, in the order of the rows of the standard-normal draws.
SIGMA_NAMES = ("theta", "rate", "c", "length_final", "phi", "phi_rate")
#: Relative sigmas (fractions) among them.
RELATIVE = ("c", "length_final")
#: Out-of-plane sigmas: need the 3-D engine.
OUT_OF_PLANE = ("phi", "phi_rate")
#: Largest relative sigma: at 0.2 a sample needs a 5-sigma error to reach c <= 0 or
#: L_f <= 0; larger ones are not small errors, and such samples would be meaningless.
MAX_RELATIVE_SIGMA = 0.2
#: Largest sample count (about 100 MB of per-sample arrays).
MAX_SAMPLES = 10**7
#: Percentiles reported (order statistics, ``method="inverted_cdf"``: no interpolation, so a
#: spinning sample's infinite amplitude stays infinite).
PERCENTILES = (5, 50, 95, 99)
#: Two-sided 95 % normal quantile of the Wilson intervals.
Z95 = 1.959963984540054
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


def parse_relative(text: Any, name: str) -> float:
    """A relative sigma: a plain fraction (``0.02``) or a percentage (``2%``), >= 0."""
    s = str(text).strip()
    scale = 1.0
    if s.endswith("%"):
        s, scale = s[:-1].strip(), 0.01
    try:
        value = float(s) * scale
    except ValueError:
        raise ValueError(f"{name}: cannot read {text!r} as a relative error (a fraction "
                         "such as 0.02, or a percentage such as 2%)") from None
    if not math.isfinite(value) or value < 0.0:
        raise ValueError(f"{name}: must be a finite relative error >= 0, got {text!r}")
    return value


@dataclass(frozen=True)
class Sigmas:
    """Standard deviations of the independent Gaussian errors (SI; relative for c, L_f)."""

    theta: float = 0.0
    """Start angle, rad."""
    rate: float = 0.0
    """Start rate d theta/dt, rad/s."""
    c: float = 0.0
    """Reel rate c, relative (0.02 for 2 %)."""
    length_final: float = 0.0
    """Final length L_f, relative."""
    phi: float = 0.0
    """Out-of-plane start angle, rad (3-D engine)."""
    phi_rate: float = 0.0
    """Out-of-plane start rate, rad/s (3-D engine)."""

    def validated(self) -> Sigmas:
        for k in SIGMA_NAMES:
            v = _checks.nonnegative(f"sigma {k}", getattr(self, k))
            if k in RELATIVE and v > MAX_RELATIVE_SIGMA:
                raise ValueError(f"sigma {k} must be at most {MAX_RELATIVE_SIGMA:g} "
                                 f"({100 * MAX_RELATIVE_SIGMA:g} %), got {v:g}: a larger "
                                 "relative error reaches zero within a few sigma")
        return self

    @property
    def out_of_plane(self) -> bool:
        return any(getattr(self, k) > 0.0 for k in OUT_OF_PLANE)

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in SIGMA_NAMES}


def check_samples(samples: Any) -> int:
    """A sample count: an integer from 1 to ``MAX_SAMPLES``."""
    if (isinstance(samples, bool) or not isinstance(samples, (int, np.integer))
            or not 1 <= samples <= MAX_SAMPLES):
        raise ValueError(f"samples must be an integer from 1 to {MAX_SAMPLES:g}, got "
                         f"{samples!r}")
    return int(samples)


def engine_for(sigmas: Sigmas) -> str:
    """The engine a set of sigmas needs ("planar" or "spatial"); an error if that engine
    is not available."""
    name = "spatial" if sigmas.out_of_plane else "planar"
    if name not in ENGINES:
        raise ValueError("out-of-plane dispersions (sigma phi, sigma phi rate) need the 3-D "
                         "engine (tetherdyn.dynamics.spatial), which this version does not have; "
                         "give "
                         "them as 0")
    return name


def draws(samples: int, seed: int | None) -> np.ndarray:
    """The standard-normal draws of ``samples`` samples: shape (6, samples), rows in the
    order of :data:`SIGMA_NAMES`, from ``numpy.random.default_rng(seed)``."""
    return np.random.default_rng(seed).standard_normal((len(SIGMA_NAMES), samples))


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (no continuity correction)."""
    if n <= 0:
        raise ValueError(f"n must be >= 1, got {n!r}")
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2.0 * n)) / den
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / den
    return max(0.0, mid - half), min(1.0, mid + half)


def hold_bracket_min(e: Any, x2: Any) -> np.ndarray:
    """Least x2^2 + 2 x2 + 3 cos^2 x1 over the hold at energy ``e`` (x2's sign: direction).

    With s = sin^2 x1 and x2 = +-sqrt(2E - 3 s) the bracket is
    f(s) = 2E + 3 - 6 s +- 2 sqrt(2E - 3 s), s in [0, min(1, 2E/3)]. The retrograde branch
    is convex with its least at sqrt(2E - 3 s) = 1/2 (value 5/2 - 2E) when that s lies in
    the range, else at its end: s = 0 for a libration with 2E < 1/4
    (:func:`tetherdyn.mission.design.hold_tension_factor`), s = 1 for a rotation
    (2E - 3 - 2 sqrt(2E - 3)). A libration visits both branches; a rotation only the one
    of its direction, and the prograde branch decreases in s: 2E - 3 + 2 sqrt(2E - 3).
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
def _parabola_min(t0: float, y0: float, t1: float, y1: float, t2: float, y2: float) -> float:
    """Least value of the parabola through three samples whose middle one is a local
    minimum (else the middle sample)."""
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
            t_min = min(t_min, _parabola_min(ta, ya, tb, yb, tc, yc))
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
        evals += kernels.fast_row(th, omega0[i], law, lawp, (n_main, n_ramp, 0, 0.0),
                                  spin_energy, (drift, kick), (e1, a1, b1, tum1, stop1, sg1))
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
def _lawp_of(c: float, ratio: float, stop_ramp: float, out: np.ndarray) -> None:
    """:func:`kernels.law_params` into ``out`` (compiled)."""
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
                               _parabola_min(tp[j], yp[j], tq[j], yq[j], tc, yc))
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
        _lawp_of(c[j], ratio[j], stop_ramp, lawp[j])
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


#: Hold over which a 3-D sample's out-of-plane amplitude (max |phi|) is measured: 2 pi,
#: at least one out-of-plane period 2 pi / sqrt(1 + 3 cos^2 theta) (pi to 1.3 pi).
PHI_AMPLITUDE_HOLD = 2.0 * math.pi
#: |phi| is sampled at this many evenly spaced times over that hold (0.26 apart), each
#: local maximum refined by the parabola through it and its neighbours (error ~(w dt)^4/64,
#: ~1e-3 relative at the out-of-plane frequency w <= 2; fewer DOP853 restarts than dense
#: sampling, which cost twice the reel-in at 64 samples).
PHI_AMPLITUDE_SAMPLES = 24
#: Tolerances of the 3-D samples: those of the 3-D map (:func:`maps3d.spatial_map`).
RTOL_3D, ATOL_3D = 1e-10, 1e-12


@nb.njit(cache=True)
def _phi_of(y: np.ndarray) -> float:
    return math.atan2(y[2], math.sqrt(y[0] * y[0] + y[1] * y[1]))


@nb.njit(cache=True)
def _dop3(law: int, lawp: np.ndarray, t0: float, t1: float, y: np.ndarray, rtol: float,
          atol: float, stop_at_passage: bool, exit_energy: float, passed: bool
          ) -> tuple[bool, int, bool, bool]:
    """:func:`kernels3d._dop853` with its DOP853 tableau."""
    return kernels3d._dop853(law, lawp, t0, t1, y, rtol, atol, stop_at_passage, exit_energy,
                             passed, _A3, _B3, _C3, _E33, _E53)


@nb.njit(cache=True, nogil=True)
def _spatial_batch(theta0: np.ndarray, omega0: np.ndarray, phi0: np.ndarray,
                   dphi0: np.ndarray, c: np.ndarray, ratio: np.ndarray, law: int,
                   stop_ramp: float, hold: float, rtol: float, atol: float,
                   exit_energy: float, energy: np.ndarray, state: np.ndarray,
                   phi_amp: np.ndarray, failed: np.ndarray) -> int:
    """Every sample through the 3-D unit-vector kernel (as :func:`kernels3d.cell`: reel-in,
    then a hold of up to ``hold`` ended at the first passage for E3 >= 3/2), plus, for the
    oscillating ones, max |phi| over a hold of ``PHI_AMPLITUDE_HOLD``."""
    n = theta0.size
    lawp = np.empty(4)
    y = np.empty(6)
    evals = 0
    for i in range(n):
        _lawp_of(c[i], ratio[i], stop_ramp, lawp)
        cp, sp = math.cos(phi0[i]), math.sin(phi0[i])
        ct, st = math.cos(theta0[i]), math.sin(theta0[i])
        y[0], y[1], y[2] = cp * ct, cp * st, sp
        y[3] = -sp * ct * dphi0[i] - cp * st * omega0[i]
        y[4] = -sp * st * dphi0[i] + cp * ct * omega0[i]
        y[5] = cp * dphi0[i]
        t1, d = lawp[kernels.P_RAMP_START], lawp[kernels.P_RAMP]
        tum, nf, ok, stopped = _dop3(law, lawp, 0.0, t1, y, rtol, atol, False, exit_energy,
                                     False)
        evals += nf
        if d > 0.0 and ok and not stopped:
            tum, nf, ok, stopped = _dop3(law, lawp, t1, t1 + d, y, rtol, atol, False,
                                         exit_energy, tum)
            evals += nf
        e = kernels3d._energy3(y)
        energy[i] = e
        omega_end = y[0] * y[4] - y[1] * y[3]
        phi_amp[i] = math.inf
        if e < SEPARATRIX_ENERGY:
            state[i] = kernels3d.OSCILLATING
            t = t1 + d
            dt = PHI_AMPLITUDE_HOLD / PHI_AMPLITUDE_SAMPLES
            ya = -math.inf
            yb = -abs(_phi_of(y))
            low = yb  # least of -|phi|: the maximum of |phi|, refined by parabolas
            for k in range(PHI_AMPLITUDE_SAMPLES):
                _, nf, ok2, _ = _dop3(kernels.LAW_HOLD, lawp, t, t + dt, y, rtol, atol,
                                      False, math.inf, False)
                evals += nf
                ok = ok and ok2
                t += dt
                yc = -abs(_phi_of(y))
                low = min(low, yc)
                if k > 0:
                    low = min(low, _parabola_min(-dt, ya, 0.0, yb, dt, yc))
                ya, yb = yb, yc
            phi_amp[i] = -low
        else:
            passed = tum
            if not passed and hold > 0.0 and ok:
                passed, nf, ok, _ = _dop3(kernels.LAW_HOLD, lawp, t1 + d, t1 + d + hold, y,
                                          rtol, atol, True, math.inf, False)
                evals += nf
            if not passed:
                state[i] = kernels3d.UNDETERMINED
            else:
                state[i] = kernels3d.PROGRADE if omega_end > 0.0 else kernels3d.RETROGRADE
        failed[i] = not ok
    return evals


# --------------------------------------------------------------------------- results


@dataclass
class Samples:
    """The perturbed starts and manoeuvres, nondimensional (tau = Omega t)."""

    theta0: np.ndarray
    omega0: np.ndarray
    """d theta/d tau."""
    c_tilde: np.ndarray
    ratio: np.ndarray
    phi0: np.ndarray
    phi_rate0: np.ndarray
    """d phi/d tau."""


@dataclass
class Outcomes:
    """What an engine returns per sample (nondimensional)."""

    energy: np.ndarray
    """End-of-reel-in energy (E, or E3 in 3-D); a lower bound where the fast pass retired
    the sample as certainly spinning."""
    spin: np.ndarray
    """Ends spinning (planar: E >= 3/2)."""
    amplitude: np.ndarray
    """Final in-plane libration amplitude, rad (inf when spinning)."""
    tension_min: np.ndarray
    """Least rigid tension over the reel-in and hold, T / (m_bar Omega^2 L_i)."""
    out_of_plane_amplitude: np.ndarray | None = None
    """Max |phi| over a hold after the reel-in, rad (3-D; inf unless oscillating)."""
    undetermined: np.ndarray | None = None
    """3-D: E3 >= 3/2 and no passage of pi/2 within the hold (neither verdict certain)."""
    rechecked: int = 0
    tension_rechecked: int = 0
    failed: int = 0
    evals: int = 0


@dataclass
class Dispersion:
    """Monte Carlo dispersion of a design (SI: rad, N; probabilities with Wilson 95 %)."""

    samples: int
    seed: int | None
    sigmas: dict[str, float]
    theta0: float
    """Nominal start angle, rad."""
    omega0: float
    """Nominal start rate, rad/s."""
    engine: str
    p_spin: float
    p_spin_ci: tuple[float, float]
    p_exceed: float
    """P(amplitude > limit), spinning samples included."""
    p_exceed_ci: tuple[float, float]
    p_slack: float | None
    """P(least tension <= the tension limit over the reel-in and hold); None in 3-D (the
    3-D engine does not compute the tension)."""
    p_slack_ci: tuple[float, float] | None
    p_undetermined: float
    """3-D: P(E3 >= 3/2 without a passage within the hold); 0 in the plane."""
    p_undetermined_ci: tuple[float, float]
    percentiles: dict[str, dict[str, float | None]]
    rechecked: int
    """Samples whose verdict was recomputed with the DOP853 reference."""
    tension_rechecked: int
    failed: int
    """Reference integrations that failed (step too small); their samples keep the fast
    values."""
    evaluations: int
    seconds: float
    tension_scale: float = 1.0
    """N per unit of the nondimensional tension, m_bar Omega^2 L_i."""
    interval: str = "wilson"
    data: Samples | None = field(default=None, repr=False)
    outcomes: Outcomes | None = field(default=None, repr=False)

    def summary(self) -> dict[str, Any]:
        """The JSON ``dispersion`` object (no per-sample arrays)."""
        return {k: getattr(self, k) for k in (
            "samples", "seed", "sigmas", "theta0", "omega0", "engine", "p_spin",
            "p_spin_ci", "p_exceed", "p_exceed_ci", "p_slack", "p_slack_ci",
            "p_undetermined", "p_undetermined_ci", "percentiles",
            "interval", "rechecked", "tension_rechecked", "failed", "evaluations",
            "seconds")}


# --------------------------------------------------------------------------- engines


def planar_engine(s: Samples, law: str, stop_ramp: float, e_limit: float,
                  t_limit: float, hold: bool, *, step: float = DEFAULT_STEP,
                  threads: int | None = None, tension: bool = True,
                  method: str = "lockstep") -> Outcomes:
    """The planar dumbbell through the batch engine (module docstring).

    ``stop_ramp`` (nondimensional) and ``t_limit`` (nondimensional tension) are shared;
    ``hold``: the length is held after the reel-in (its tension enters the minimum).
    ``tension=False`` skips the tension pass: verdicts only, the tension minimum NaN.
    ``method``: "lockstep" (default) advances blocks of ``BLOCK_CELLS`` samples sorted by
    tau_r in lock-step, each cell with its own c~, R and step (:func:`_lockstep_block`);
    "rows" runs every sample as its own one-cell row of :func:`kernels.fast_row`
    (:func:`_planar_batch`; with the map's early exit). Both use the map's SRKN_6^b at a
    step <= ``step`` and the same reference rechecks.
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


def spatial_engine(s: Samples, law: str, stop_ramp: float, e_limit: float, t_limit: float,
                   hold: bool, *, step: float = DEFAULT_STEP, threads: int | None = None,
                   method: str = "lockstep") -> Outcomes:
    """The 3-D dumbbell (:mod:`tetherdyn.dynamics.spatial`): every sample through the compiled
    unit-vector DOP853 of the 3-D map (:mod:`tetherdyn.maps.kernels3d`, rtol 1e-10, the hold
    :data:`tetherdyn.dynamics.spatial.DEFAULT_HOLD_3D` ended at the first passage for E3 >= 3/2).

    Spin: a passage of theta through pi/2 seen; ``undetermined``: E3 >= 3/2 without one.
    The in-plane amplitude is the 3-D map's bound asin sqrt(2 E3 / 3) (|theta| cannot exceed
    it while E3 is conserved; exact in the plane) where oscillating, inf otherwise; the
    out-of-plane amplitude is max |phi| over ``PHI_AMPLITUDE_HOLD`` after the reel-in. The
    tension is not computed in 3-D (NaN). ``step``, ``method``, ``e_limit``, ``t_limit`` and
    ``hold`` do not apply (the hold is the 3-D one).
    """
    from tetherdyn.dynamics.spatial import DEFAULT_HOLD_3D

    n = s.theta0.size
    energy, phi_amp = np.empty(n), np.empty(n)
    state = np.empty(n, np.int8)
    failed = np.zeros(n, np.bool_)
    code = kernels.LAW_CODES[law]
    arrays = [np.ascontiguousarray(a) for a in (s.theta0, s.omega0, s.phi0, s.phi_rate0,
                                                 s.c_tilde, s.ratio)]
    outs = (energy, state, phi_amp, failed)
    workers = max(1, min(threads or os.cpu_count() or 1, n))
    bounds = np.linspace(0, n, 4 * workers + 1).astype(int)

    def run(k: int) -> int:
        sl = slice(bounds[k], bounds[k + 1])
        return int(_spatial_batch(*(a[sl] for a in arrays), code, stop_ramp, DEFAULT_HOLD_3D,
                                  RTOL_3D, ATOL_3D, kernels3d.SPIN_EXIT_ENERGY_3D,
                                  *(o[sl] for o in outs)))

    with ThreadPoolExecutor(workers) as pool:
        evals = sum(pool.map(run, range(bounds.size - 1)))
    osc = state == kernels3d.OSCILLATING
    with np.errstate(invalid="ignore"):
        amp = np.where(osc, np.arcsin(np.sqrt(np.clip(2.0 * energy / 3.0, 0.0, 1.0))), np.inf)
    return Outcomes(energy=energy, spin=(state == kernels3d.PROGRADE)
                    | (state == kernels3d.RETROGRADE), amplitude=amp,
                    tension_min=np.full(n, np.nan), out_of_plane_amplitude=phi_amp,
                    undetermined=state == kernels3d.UNDETERMINED, failed=int(failed.sum()),
                    evals=int(evals))


#: Engines by dimension: a function (samples, law, stop_ramp, e_limit, t_limit, hold, *,
#: step, threads, method) -> :class:`Outcomes` (``out_of_plane_amplitude`` filled in 3-D;
#: ``method`` may be ignored). The 3-D engine plugs in as "spatial": e.g. a compiled loop
#: over the samples calling the 3-D per-cell kernel with each sample's law parameters
#: (:func:`_lawp_of`), ``spin`` = a passage of pi/2 seen, E3 < 3/2 a certain libration.
ENGINES: dict[str, Callable[..., Outcomes]] = {"planar": planar_engine,
                                               "spatial": spatial_engine}


def _nominal_start(m: Any, ct: float) -> float:
    """The mission's theta0, or the recommended start (the lower equilibrium; 0 when the
    reel-in is too fast for one), as :func:`tetherdyn.mission.design.design` takes it."""
    from tetherdyn.core.equilibria import equilibria

    if m.theta0 is not None:
        return float(m.theta0)
    eqs = equilibria(ct)
    return next((e.theta for e in eqs if e.branch in ("lower", "merged")), 0.0)


def _samples(m: Any, sig: Sigmas, z: np.ndarray, n: int) -> Samples:
    """The perturbed samples of a validated mission around its nominal start."""
    from .design import nondimensional

    omega, c, ct, _ = nondimensional(m)
    theta0 = _nominal_start(m, ct)
    c_i = c * (1.0 + sig.c * z[2])
    lf_i = m.length_final * (1.0 + sig.length_final * z[3])
    if np.any(c_i <= 0.0) or np.any(lf_i <= 0.0) or np.any(lf_i >= m.length_initial):
        raise ValueError("a sample drew a reel rate c <= 0 or a final length outside "
                         "(0, L_i): the relative sigmas are too large for this mission")
    s = Samples(theta0=theta0 + sig.theta * z[0], omega0=(m.omega0 + sig.rate * z[1]) / omega,
                c_tilde=c_i / omega, ratio=m.length_initial / lf_i,
                phi0=sig.phi * z[4], phi_rate0=sig.phi_rate * z[5] / omega)
    tau_r = np.log(s.ratio) / s.c_tilde
    if m.stop_ramp * omega > 2.0 * float(tau_r.min()):
        raise ValueError(f"the stop ramp ({m.stop_ramp:g} s) is longer than twice the "
                         f"shortest sampled reel-in ({2 * tau_r.min() / omega:g} s)")
    return s


def _percentiles(x: np.ndarray) -> dict[str, float | None]:
    vals = np.percentile(x, PERCENTILES, method="inverted_cdf")
    return {str(p): float(v) for p, v in zip(PERCENTILES, vals, strict=True)}


def dispersion(mission: Any, samples: int, sigmas: Sigmas, seed: int | None = 0, *,
               z: np.ndarray | None = None, threads: int | None = None,
               step: float = DEFAULT_STEP, method: str = "lockstep") -> Dispersion:
    """Monte Carlo dispersion of a retrieval around its nominal start.

    Parameters
    ----------
    mission
        A :class:`tetherdyn.mission.design.Mission` (its ``duration`` or ``rate`` fixes c~).
    samples
        Number of samples N (1 to ``MAX_SAMPLES``).
    sigmas
        :class:`Sigmas` (rad, rad/s, relative).
    seed
        Seed of ``numpy.random.default_rng``; the same seed gives the same numbers.
    z
        Standard-normal draws of shape (6, N) to use instead of :func:`draws` (rows in the
        order of :data:`SIGMA_NAMES`).
    threads
        Worker threads (default: all cores); results do not depend on it.
    step, method
        Fast-pass step and the planar engine's method (:func:`planar_engine`).

    Returns
    -------
    Dispersion
        Probabilities with Wilson 95 % intervals, percentiles of the final amplitude (rad
        and deg; inf where spinning) and of the least tension (N), counters.
    """
    from .design import energy_limit, nondimensional, validate

    t_start = time.perf_counter()
    m = validate(mission)
    if not isinstance(sigmas, Sigmas):
        raise TypeError(f"sigmas must be a Sigmas, got {sigmas!r}")
    sig = sigmas.validated()
    n = check_samples(samples)
    name = engine_for(sig)
    if seed is not None and (isinstance(seed, bool) or int(seed) != seed or seed < 0):
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if z is None:
        z = draws(n, seed)
    z = np.asarray(z, dtype=float)
    if z.shape != (len(SIGMA_NAMES), n):
        raise ValueError(f"z must have shape ({len(SIGMA_NAMES)}, {n}), got {z.shape}")
    omega, _, ct, _ = nondimensional(m)
    theta0 = _nominal_start(m, ct)
    s = _samples(m, sig, z, n)
    ramp = m.stop_ramp * omega
    scale = scaling.tension_scale(scaling.reduced_mass(m.mass_a, m.mass_b), omega,
                                  m.length_initial)
    hold = m.hold is None or m.hold > 0.0
    out = ENGINES[name](s, m.law, ramp, energy_limit(m.amplitude_limit),
                        m.tension_limit / scale, hold, step=step, threads=threads,
                        method=method)
    k_spin = int(out.spin.sum())
    exceed = ~np.isfinite(out.amplitude) | (out.energy > energy_limit(m.amplitude_limit))
    t_n = out.tension_min * scale
    has_tension = not np.all(np.isnan(t_n))
    slack = t_n <= m.tension_limit
    k_und = 0 if out.undetermined is None else int(out.undetermined.sum())
    pct: dict[str, dict[str, float | None]] = {
        "amplitude": _percentiles(out.amplitude),
        "amplitude_deg": {k: (None if v is None else math.degrees(v))
                          for k, v in _percentiles(out.amplitude).items()},
        "out_of_plane_amplitude": (None if out.out_of_plane_amplitude is None  # type: ignore[dict-item]
                                   else _percentiles(out.out_of_plane_amplitude)),
        "tension_min": _percentiles(t_n) if has_tension else None,  # type: ignore[dict-item]
    }
    return Dispersion(
        samples=n, seed=None if seed is None else int(seed), sigmas=sig.as_dict(),
        theta0=float(theta0), omega0=float(m.omega0), engine=name, p_spin=k_spin / n,
        p_spin_ci=wilson(k_spin, n), p_exceed=float(exceed.mean()),
        p_exceed_ci=wilson(int(exceed.sum()), n),
        p_slack=float(slack.mean()) if has_tension else None,
        p_slack_ci=wilson(int(slack.sum()), n) if has_tension else None,
        p_undetermined=k_und / n, p_undetermined_ci=wilson(k_und, n), percentiles=pct,
        rechecked=out.rechecked,
        tension_rechecked=out.tension_rechecked, failed=out.failed, evaluations=out.evals,
        seconds=time.perf_counter() - t_start, tension_scale=scale, data=s, outcomes=out)


# --------------------------------------------------------------------------- fastest

#: Samples per scan row of :func:`fastest_p_spin`, in units of z^2 / target: with no spin
#: among N = 4 z^2 / target samples the Wilson upper end is target / 4, so a rate passes
#: while up to about half the target's share of samples spin (N = 15,366 for 1e-3).
SAMPLES_PER_TARGET = 4.0
#: Largest target P(spin) accepted (beyond it "required P(spin)" is no design goal).
MAX_P_SPIN_TARGET = 0.5


def check_p_spin_target(p_spin_max: Any) -> float:
    """A required P(spin): a number in (0, ``MAX_P_SPIN_TARGET``]."""
    target = _checks.finite("p_spin_max", p_spin_max)
    if not 0.0 < target <= MAX_P_SPIN_TARGET:
        raise ValueError(f"p_spin_max must be in (0, {MAX_P_SPIN_TARGET:g}], got {target:g}")
    return target


@dataclass
class FastestPSpin:
    """The shortest reel-in whose P(spin) (upper end of its 95 % Wilson interval, over the
    given dispersions) is at most a target."""

    c_tilde: float
    c: float
    """Reel rate, 1/s."""
    t_reel: float
    """Reel-in time, s."""
    p_spin_max: float
    samples: int
    """Samples per scan row and edge test (the same draws at every rate)."""
    p_spin: float
    p_spin_ci: tuple[float, float]
    next_c_tilde: float
    """The nearest faster rate found infeasible (within ``EDGE_TOL``), or 3/4."""
    rows: int
    """Reel rates tested (scan rows and bisection)."""
    dispersion: dict[str, Any] = field(default_factory=dict)
    """The full dispersion (tension included) at the answer."""


def fastest_p_spin(m: Any, p_spin_max: float, sigmas: Sigmas, seed: int | None = 0, *,
                   samples: int | None = None, threads: int | None = None,
                   progress: Callable[[int, int], None] | None = None) -> FastestPSpin:
    """Largest c~ (shortest t_r) whose P(spin) upper bound is <= ``p_spin_max``.

    The rows of :func:`tetherdyn.mission.design.scan_grid` (the band scan of
    :func:`tetherdyn.mission.design.fastest`) are tested from the fastest (3/4) down, each with
    ``samples`` draws (the same standard-normal draws at every rate: common random
    numbers, so neighbouring rates differ by their dynamics, not by the sampling) around
    the recommended start at that rate (the lower equilibrium; the mission's ``theta0``
    is ignored, as in ``fastest``) with the verdict-only planar engine. The first row that
    passes is the top of the highest feasible band: its edge with the row above is
    bisected to ``EDGE_TOL``. Slower bands are not searched (the answer is the fastest).
    A feasible sliver narrower than a row spacing can be missed, as in ``fastest``.

    ``samples`` default: ceil(``SAMPLES_PER_TARGET`` z^2 / ``p_spin_max``).
    """
    from .design import EDGE_TOL, energy_limit, nondimensional, scan_grid, validate

    target = check_p_spin_target(p_spin_max)
    sig = sigmas.validated()
    engine_for(sig)
    if sig.out_of_plane:
        raise ValueError("fastest by P(spin) is planar only here")
    n = check_samples(math.ceil(SAMPLES_PER_TARGET * Z95**2 / target)
                      if samples is None else samples)
    base = validate(replace(m, duration=None, rate=1.0, theta0=None))
    omega = nondimensional(base)[0]
    z = draws(n, seed)
    e_lim = energy_limit(base.amplitude_limit)
    tested = 0

    def p_upper(ct: float) -> tuple[float, int]:
        nonlocal tested
        tested += 1
        mm = replace(base, rate=ct * omega)
        s = _samples(mm, sig, z, n)
        out = planar_engine(s, mm.law, mm.stop_ramp * omega, e_lim, 0.0, False,
                            threads=threads, tension=False)
        k = int(out.spin.sum())
        return wilson(k, n)[1], k

    grid = scan_grid(base.length_initial / base.length_final)
    hi = None
    found = None
    for i, ct in enumerate(grid[::-1]):
        if progress is not None:
            progress(i + 1, grid.size)
        if p_upper(float(ct))[0] <= target:
            found = float(ct)
            break
        hi = float(ct)
    if found is None:
        raise ValueError(f"no reel rate from c~ = {grid[0]:g} to 3/4 keeps P(spin) <= "
                         f"{target:g} (95 % upper bound, {n} samples) with these sigmas")
    lo = found
    if hi is not None:
        while hi - lo > EDGE_TOL:
            mid = 0.5 * (lo + hi)
            if p_upper(mid)[0] <= target:
                lo = mid
            else:
                hi = mid
    c = lo * omega
    final = dispersion(replace(base, rate=c), n, sig, seed, threads=threads)
    return FastestPSpin(c_tilde=lo, c=c, t_reel=math.log(base.length_initial /
                                                         base.length_final) / c,
                        p_spin_max=target, samples=n, p_spin=final.p_spin,
                        p_spin_ci=final.p_spin_ci,
                        next_c_tilde=hi if hi is not None else float(grid[-1]), rows=tested,
                        dispersion=final.summary())
