"""The planar engine of the Monte Carlo dispersions: every sample through the batch map
engine's integrator, its verdict and its minimum tension.

Every sample is integrated through its reel-in by the batch map engine's integrator
(:mod:`tetherdyn.numerics.planar`: the conformally symplectic SRKN_6^b splitting with exact drifts,
the polynomial sine). Once c or L_f is dispersed no two samples share c~ and R, while a
:func:`tetherdyn.numerics.planar.fast_row` row's cells share its rate, so (no binning, which would
approximate):

- ``method="lockstep"`` (default): samples sorted by tau_r are cut into blocks of
  ``BLOCK_CELLS``; a block advances in lock-step like a map row, with per-cell drift
  factors, kicks and step (each h = tau_1 / n <= ``step``, n shared by the block), the
  innermost loop over cells (:func:`tetherdyn.numerics.planar.lockstep_block`);
- ``method="rows"``: each sample is its own one-cell row of ``fast_row`` (with the map's
  early exit), called from a compiled loop (:func:`tetherdyn.numerics.planar.planar_batch`).

Measured (``benchmarks/dispersion_speed.py``): lockstep is about 4.7 times faster. Both
run on threads (the kernels release the GIL) and agree to the fast pass's error.
The verdict is the map's: the end energy E against 3/2 (exact for the planar hold, model
notes section 4) and against the amplitude limit's energy; a sample whose fast-pass E lies
within ``ENERGY_MARGIN`` of either is recomputed with the DOP853 reference
(:func:`tetherdyn.numerics.planar.reference_cell`, the map's tolerances), so the probabilities are
exact up to the Monte Carlo error. The mission's smooth stop is flown by every sample.

Least and largest tension, per sample (nondimensional T / (m_bar Omega^2 L_i), then N):

- reel-in: the full rate and the stop ramp are two pieces, stepped with steps aligned to
  both edges of the ramp, no parabola spanning them (the tension has a kink at the ramp's
  start). The rigid tension L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~'' is sampled at every step
  point at full rate and at ``RAMP_SUBSTEPS`` points of each of at least
  ``RAMP_STEPS_MIN`` ramp steps (the state between step points by cubic Hermite
  interpolation, L~'' exact): at least 16 samples over a ramp of any length, so its dip
  (-L~'' ~ -c~ L~ (pi / 2D) sin(pi sigma), as narrow as the ramp) is seen. Each local
  extreme is refined by the parabola through it and its two neighbours, and carries an
  error bound from the third difference of the samples around it (the parabola through
  three samples h apart is within max|T'''| h^3 / (9 sqrt 3) of T; ``ERROR_SAFETY`` = 2
  times the estimate).
- **Error bound** (tested against scipy's DOP853 at rtol 1e-11 of an independent model,
  tests/mission/test_dispersion_ramp.py, ramps 1 s to 300 s at TSS-1R): every reported reel-in
  extreme is within its own bound plus 1e-4 of 3/R (the interpolated state and the
  integrator), and within ``TENSION_TOL`` = 1 % of 3/R, because a sample whose bound
  exceeds that, or whose extreme lies within ``TENSION_RECHECK`` (5 % of 3/R) or twice its
  bound of a limit (``t_limit``, ``t_max_limit``), is integrated again at step /
  ``TENSION_REFINE`` with ``REFINE_SUBSTEPS`` samples a step (its error then 1e-5 of 3/R
  or better; measured 2e-6 near the limit). Measured: median 1e-6 of 3/R, the largest
  0.5 % (a libration at step 0.2, not refined since its bound was under 1 %); before
  this the step-point parabola alone was off by up to 5 % of 3/R for fast spins and a
  ramp shorter than a step had its dip unseen (issue 23.1).
- hold (if the mission holds): closed form over the whole libration or rotation at the
  end energy, :func:`hold_bracket_min` / R and :func:`hold_bracket_max` / R;
- the abrupt stop's impulse (a push, -c~/R for the exponential law) makes every sample
  slack: counted by :func:`tetherdyn.mission.dispersion.dispersion` (``stop_push``), not
  in the tension here. The start's pull (an impulse too) is not in the largest tension.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core.model import SEPARATRIX_ENERGY, spin_exit_energy, turning_angle
from tetherdyn.core.parallel import map_threads
from tetherdyn.maps.lawcodes import LAW_CODES, LAWS
from tetherdyn.maps.spec import DEFAULT_STEP, SPIN_EXIT_MARGIN, MapSpec
from tetherdyn.numerics.planar import (
    DRIFT,
    KICK,
    N_TENSION,
    T_MAIN,
    T_MAX,
    T_MAX_ERR,
    T_MIN,
    T_MIN_ERR,
    T_RAMP,
    lockstep_block,
    planar_batch,
)

from .bands import BOTTOM_LEAST_2E, hold_tension_factor
from .dispersion_result import Outcomes
from .dispersion_sampling import Samples

#: Fast-pass E within this of 3/2 or of the amplitude limit's energy: recomputed with the
#: reference (the map's ``margin``: ten times the fast pass's worst energy error, ~1e-3).
ENERGY_MARGIN = MapSpec.margin
#: A reel-in tension extreme within this fraction of the hanging tension at the final
#: length (3/R, nondimensional) of a limit (the least tension of ``t_limit``, the largest
#: of ``t_max_limit``), or within ``ERROR_MARGIN`` times its own error bound of it, is
#: recomputed at step / ``TENSION_REFINE``.
TENSION_RECHECK = 0.05
#: ... and the margin on the error bound (the bound is already twice the estimate).
ERROR_MARGIN = 2.0
#: A reel-in tension extreme whose error bound exceeds this fraction of 3/R is recomputed
#: too, wherever it lies (fast spins: T ~ L~ x2^2 curves fast between step points), so
#: that every reported tension keeps this accuracy.
TENSION_TOL = 1e-2
#: Step divisor of the second tension pass (the samples near a limit, or whose error
#: bound is above ``TENSION_TOL``): the integrator's error falls as h^4 or faster, and
#: with ``REFINE_SUBSTEPS`` Hermite samples a step the parabola's error as (h/8)^3
#: (512 times smaller); the ramp's fewest steps are multiplied by it too.
TENSION_REFINE = 2
#: Tension samples per step of the second pass at full rate (the state between step
#: points by cubic Hermite interpolation, error O(h^4)).
REFINE_SUBSTEPS = 4
#: Fewest steps of the stop ramp, whatever its duration D (aligned to both its edges).
RAMP_STEPS_MIN = 2
#: Tension samples per step on the stop ramp (Hermite-interpolated state, the law's
#: L~'' exact at each): the ramp is sampled at least N = RAMP_STEPS_MIN * RAMP_SUBSTEPS
#: = 16 times. The ramp's dip -L~'' = -c~ L~ [c~ s^2 + (pi / 2D) sin(pi sigma)] is as
#: wide as the ramp: the parabola through the samples around its bottom is within
#: max|T'''| (D/N)^3 / (9 sqrt 3) of the least tension, and the dip's term
#: B sin(pi sigma), B = c~ L~ pi / (2D), has |T'''| = B (pi / D)^3: an error of at most
#: B pi^3 / (9 sqrt 3 N^3) = 4.9e-4 B for a ramp of any length (a short ramp's dip is
#: deep, B >> 3/R, and far below any limit); plus the interpolated state's O(h^4) error
#: in the bracket L~ (x2^2 + 2 x2 + 3 cos^2 x1).
RAMP_SUBSTEPS = 8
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
    (:func:`tetherdyn.mission.bands.hold_tension_factor`), s = 1 for a rotation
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
    small = hold_tension_factor(e)
    y = np.sqrt(np.maximum(two_e - 3.0, 0.0))
    retro = np.where(two_e - BOTTOM_LEAST_2E <= 3.0, 2.5 - two_e, y * y - 2.0 * y)
    pro = y * y + 2.0 * y
    return np.where(libr, small, np.where(x2 < 0.0, retro, pro))



def hold_bracket_max(e: Any, x2: Any) -> np.ndarray:
    """Largest x2^2 + 2 x2 + 3 cos^2 x1 over the hold at energy ``e``.

    With s = sin^2 x1 and y = sqrt(2E - 3 s), the bracket is 3 - 2E + 2 y^2 +- 2 y: the
    prograde branch (+) grows with y, so its largest is at s = 0 (x1 = 0, which every
    libration and rotation passes), 2E + 3 + 2 sqrt(2E); a retrograde rotation (-)
    is convex in y, its largest at an end, and the s = 0 end (2E + 3 - 2 sqrt(2E)) beats
    the s = 1 end (2E - 3 - 2 sqrt(2E - 3)) by 6 - 2 (sqrt(2E) - sqrt(2E - 3)) > 0.

    Parameters
    ----------
    e
        Pendulum energy E of the hold (nondimensional; per sample).
    x2
        theta' at the start of the hold (its sign is a rotation's direction).

    Returns
    -------
    numpy.ndarray
        The largest bracket (nondimensional); times L~ = 1/R it is the largest hold
        tension, in m_bar Omega^2 L_i.

    Examples
    --------
    >>> float(hold_bracket_max(0.0, 0.0)), float(hold_bracket_max(2.0, -1.0))
    (3.0, 3.0)
    """
    e = np.asarray(e, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    r = np.sqrt(2.0 * e)
    retro = (e >= SEPARATRIX_ENERGY) & (x2 < 0.0)
    return 2.0 * e + 3.0 + np.where(retro, -2.0, 2.0) * r


def _tension_rechecks(tens: np.ndarray, ratio: np.ndarray, t_limit: float,
                      t_max_limit: float) -> np.ndarray:
    """The samples whose tension extremes are redone at a finer step: a least (or largest)
    tension near its limit within its error bound, or an error bound beyond the tolerance
    (tensions relative to 3/R)."""
    scale3 = 3.0 / ratio
    lo, hi = tens[:, T_MIN], tens[:, T_MAX]
    e_lo, e_hi = tens[:, T_MIN_ERR], tens[:, T_MAX_ERR]
    redo = ((np.abs(lo - t_limit) < TENSION_RECHECK * scale3 + ERROR_MARGIN * e_lo)
            | (np.abs(hi - t_max_limit) < TENSION_RECHECK * scale3 + ERROR_MARGIN * e_hi)
            | (e_lo > TENSION_TOL * scale3)
            | (np.isfinite(t_max_limit) & (e_hi > TENSION_TOL * scale3)))
    return np.flatnonzero(redo)


def _refine_tensions(tens: np.ndarray, near: np.ndarray, arrays: list[np.ndarray], code: int,
                     lawp0: np.ndarray, stop_ramp: float, step: float, e_limit: float) -> int:
    """The tension extremes of the samples ``near`` again at step / TENSION_REFINE (the
    parabola's error falls as h^3, ~500 times), in lock-step blocks, written into
    ``tens``; verdicts unchanged. Returns the function evaluations."""
    sub = [a[near] for a in arrays]
    t2 = np.empty((near.size, N_TENSION))
    order = np.argsort(np.log(sub[3]) / sub[2], kind="stable")
    evals = 0
    for k in range(0, near.size, BLOCK_CELLS):
        idx = order[k:k + BLOCK_CELLS]
        res = [np.empty(idx.size) for _ in range(3)] + [
            np.empty((idx.size, N_TENSION))] + [np.zeros(idx.size, np.bool_)
                                                for _ in range(2)]
        evals += lockstep_block(*(a[idx] for a in sub), code, lawp0, stop_ramp,
                                step / TENSION_REFINE, RAMP_STEPS_MIN * TENSION_REFINE,
                                REFINE_SUBSTEPS, RAMP_SUBSTEPS, e_limit, 0.0,
                                MapSpec.ref_rtol, MapSpec.ref_atol, True,
                                DRIFT, KICK, *res)
        t2[idx] = res[3]
    tens[near] = t2
    return int(evals)


def planar_engine(s: Samples, law: str,  # noqa: PLR0913 (the engines' one interface, ENGINES)
                  stop_ramp: float, e_limit: float,
                  t_limit: float, hold: bool, *, step: float = DEFAULT_STEP,
                  threads: int | None = None, tension: bool = True,
                  method: str = "lockstep", t_max_limit: float = np.inf) -> Outcomes:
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
        The length is held after the reel-in (its closed-form tension enters the extremes).
    step
        Largest fast-pass step (nondimensional).
    threads
        Worker threads (default: all cores); results do not depend on it.
    tension
        False skips the tension pass: verdicts only, the tensions NaN.
    method
        "lockstep" (default) advances blocks of ``BLOCK_CELLS`` samples sorted by tau_r in
        lock-step, each cell with its own c~, R and step
        (:func:`tetherdyn.numerics.planar.lockstep_block`); "rows" runs every sample as its
        own one-cell row of :func:`tetherdyn.numerics.planar.fast_row`
        (:func:`tetherdyn.numerics.planar.planar_batch`; with the map's early exit). Both
        use the map's SRKN_6^b and the same reference rechecks.
    t_max_limit
        Largest acceptable tension, nondimensional (inf: none): maxima near it are redone
        at a finer step.

    Returns
    -------
    Outcomes
        E, spin (E >= 3/2), the final amplitude (rad, inf when spinning), the least and
        largest tension, the least over the stop ramp (inf without one) and the error
        bound of the least (nondimensional) per sample, with the recheck counters.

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
    energy, e_end, x2_end = (np.empty(n) for _ in range(3))
    tens = np.empty((n, N_TENSION))
    rechecked, failed = (np.zeros(n, np.bool_) for _ in range(2))
    code = LAW_CODES[law]
    lawp0 = LAWS[law].params(1.0, math.e)  # c~, R set per sample (lawp_of)
    spin_e = spin_exit_energy(True, SPIN_EXIT_MARGIN)
    arrays = [np.ascontiguousarray(a) for a in (s.theta0, s.omega0, s.c_tilde, s.ratio)]
    outs = (energy, e_end, x2_end, tens, rechecked, failed)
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
            ev = planar_batch(*ins, code, lawp0, stop_ramp, step, RAMP_STEPS_MIN * RAMP_SUBSTEPS,
                              spin_e, e_limit,
                              ENERGY_MARGIN, MapSpec.ref_rtol, MapSpec.ref_atol, tension,
                              DRIFT, KICK, *res)
        else:
            ev = lockstep_block(*ins, code, lawp0, stop_ramp, step, RAMP_STEPS_MIN, 1,
                                RAMP_SUBSTEPS, e_limit, ENERGY_MARGIN, MapSpec.ref_rtol,
                                MapSpec.ref_atol, tension, DRIFT, KICK, *res)
        for o, r in zip(outs, res, strict=True):
            o[idx] = r
        return int(ev)

    evals = sum(map_threads(run, blocks, workers))
    near = (_tension_rechecks(tens, s.ratio, t_limit, t_max_limit) if tension
            else np.zeros(0, np.int64))
    if near.size:
        evals += _refine_tensions(tens, near, arrays, code, lawp0, stop_ramp, step, e_limit)
    spin = energy >= SEPARATRIX_ENERGY
    amp = np.where(spin, np.inf, turning_angle(energy))
    t_min = tens[:, T_MIN].copy()
    t_max = tens[:, T_MAX].copy()
    if hold:
        t_min = np.minimum(t_min, hold_bracket_min(e_end, x2_end) / s.ratio)
        t_max = np.maximum(t_max, hold_bracket_max(e_end, x2_end) / s.ratio)
    return Outcomes(energy=energy, spin=spin, amplitude=amp, tension_min=t_min,
                    tension_max=t_max, tension_stop_min=tens[:, T_RAMP].copy(),
                    tension_main_min=tens[:, T_MAIN].copy(),
                    tension_error=tens[:, T_MIN_ERR].copy(),
                    rechecked=int(rechecked.sum()), tension_rechecked=int(near.size),
                    failed=int(failed.sum()), evals=int(evals))
