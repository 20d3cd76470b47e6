"""The compiled kernels of the planar dumbbell (numba, ``cache=True``, ``nogil=True``): the
maps' fast splitting pass over a row of cells in lock-step, the adaptive DOP853 reference
on one cell, with the least tension of a reel-in and the shortest stop ramp that keeps it
above a limit, and the dispersions' batches of samples, each with its own c~ and R.

Pure numerics on plain floats and arrays: no units, files, plots or options parsing. The
Python layer (:mod:`tetherdyn.maps.block`) validates, preallocates and calls these
functions, which fill the output arrays. The law codes, the DOP853 tableau and the fast sine
are :mod:`tetherdyn.numerics.primitives`'.

Fast integrator: conformally symplectic splitting
-------------------------------------------------
With u = 1 + x2 = 1 + theta', the reel-in equations are

    x1' = u - 1,        u' = -2 (L~'/L~) u - (3/2) sin 2 x1,

a Hamiltonian system (H = u^2/2 - u + (3/2) sin^2 x1) with linear (anti-)damping. It splits
into two exactly solvable parts:

- drift A: x1' = u - 1, u' = -2 (L~'/L~) u. The angular momentum u L~^2 is constant, so
  u(tau + d) = u (L0 / L1)^2 and x1(tau + d) = x1 + u L0^2 int ds / L~(s)^2 - d
  (:func:`tetherdyn.numerics.primitives.drift_factors`);
- kick B: u' = -(3/2) sin 2 x1 at fixed x1.

The two flows are composed by Blanes & Moan's fourth-order Runge-Kutta-Nystrom splitting
SRKN_6^b (:func:`blanes_moan_srkn6b`; seven kicks and six drifts a step), which is
conformally symplectic: during a hold it conserves a modified energy within O(h^4) for all
time, and during the reel-in the energy error does not drift secularly as a Runge-Kutta
method's does. Its error constant is small enough for a step of 0.2 (Suzuki's five-stage
composition, :func:`suzuki4`, kept as a reference method, needed 0.05 for the same energy
error: 2.9 times the kicks). The passage of pi/2 (``tumbled``) is checked after every drift,
about every 0.04 in tau. Cells of one c~ row share every step size and drift factor, so a
row is advanced in lock-step, the innermost loop running over cells (SIMD), with the
polynomial sine that the compiler vectorises.

Reference integrator
--------------------
Hairer's 8(5,3) pair with the step control of SciPy's ``rk.py``, on the planar reel-in
equations

    x1' = x2,      x2' = -2 (L~'/L~) (1 + x2) - (3/2) sin 2 x1,

whose right-hand side is one compiled function, :func:`rhs`. One step is :func:`_rk_step`
and its error norm :func:`_error_norm`, as in SciPy's ``rk_step`` and
``_estimate_error_norm``; :func:`_dop853` is the loop that calls them. Used to recompute
the cells whose verdict the fast pass leaves in doubt (:func:`reference_cell`) and for the
least tension of a reel-in, its stop ramp resolved (:func:`reference_reel_tension`), and
the shortest stop ramp that keeps it above a limit (:func:`reference_shortest_ramp`).

Dispersion batches
------------------
The planar dispersion engine (:mod:`tetherdyn.mission.dispersion_planar`) runs the same
SRKN_6^b steps per sample, with the rigid tension sampled at every step point and refined
by a parabola:

- :func:`planar_batch`: every sample as its own one-cell row of :func:`fast_row`
  (``method="rows"``), then its tension pass;
- :func:`lockstep_block`: a block of samples in lock-step, each cell with its own c~, R and
  step (``method="lockstep"``); the states at the step ends are kept, and the tension is
  then sampled cell by cell over them (:func:`_tension_pass`);
- the law's parameters per sample, :data:`tetherdyn.numerics.primitives.lawp_of` (the
  compiled :func:`~tetherdyn.numerics.primitives.fill_law_params` of every law's row, shared
  with the 3-D engine, :func:`tetherdyn.numerics.spatial.spatial_batch`); the parabola
  through three tension samples, :func:`tetherdyn.numerics.primitives.parabola_min`, the
  tension :func:`tension_sample` and the right-hand side :func:`rhs` are the reference's.

The reel-in is two smooth pieces, stepped separately with steps aligned to both edges:
the full rate [0, tau_1] and the stop ramp [tau_1, tau_1 + D] in at least ``ramp_min``
steps whatever D is (the ramp's tension dip, -L~'' ~ -c~ L~ (pi / 2D) sin(pi sigma), is as
narrow as the ramp). No parabola spans the two pieces (the tension has a kink at tau_1).
Per sample the kernels return, in ``tens`` (columns ``T_*``), the least and the largest
tension, the least over the ramp alone, and an error bound of each extreme from the third
difference of the samples around it (:func:`_third_difference_error`). All take and return
nondimensional plain floats and arrays (tau = Omega t, tension in m_bar Omega^2 L_i); the
doubtful verdicts are recomputed with the reference (:func:`reference_cell`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tetherdyn.core.model import SEPARATRIX_ENERGY

from .primitives import (
    E3_WEIGHT,
    ERR_EXPONENT,
    FIRST_STEP,
    LAW_EXPONENTIAL,
    MAX_FACTOR,
    MIN_FACTOR,
    MIN_STEP_REL,
    N_STAGES,
    P_RAMP,
    P_RAMP_START,
    SAFETY,
    TABLEAU,
    TYPED_FALSE,
    TYPED_HOLD,
    TYPED_ONE,
    TYPED_TRUE,
    TYPED_ZERO,
    check_law_code,
    check_length_law,
    drift_factors,
    fast_sin,
    known_drift_factors,
    known_length_accel,
    known_log_rate,
    lawp_of,
    parabola_min,
)

# ---- the fast pass: the splitting methods and the lock-step row ---------------------

def suzuki4() -> tuple[np.ndarray, np.ndarray]:
    """Drift and kick coefficients of the merged ABA Suzuki composition (order 4).

    Kept as a reference method (tests compare the production method with it).

    Returns
    -------
    tuple of numpy.ndarray
        ``(drift, kick)`` with ``len(drift) == len(kick) + 1``, both summing to 1.

    Examples
    --------
    >>> drift, kick = suzuki4()
    >>> len(drift), round(float(drift.sum()), 12), round(float(kick.sum()), 12)
    (6, 1.0, 1.0)
    """
    w = 1.0 / (4.0 - 4.0 ** (1.0 / 3.0))
    strang = np.array([w, w, 1.0 - 4.0 * w, w, w])
    drift = np.empty(strang.size + 1)
    drift[0] = 0.5 * strang[0]
    drift[1:-1] = 0.5 * (strang[:-1] + strang[1:])
    drift[-1] = 0.5 * strang[-1]
    return drift, strang.copy()


def blanes_moan_srkn6b() -> tuple[np.ndarray, np.ndarray]:
    """Drift and kick coefficients of Blanes & Moan's SRKN_6^b (order 4, 6 stages).

    S. Blanes, P.C. Moan, J. Comput. Appl. Math. 142 (2002) 313-330, table 3: the
    symmetric BAB composition kick b1, drift a1, kick b2, ..., drift a1, kick b1 with

        a = (0.245298957184271, 0.604872665711080, 1/2 - a1 - a2)
        b = (0.0829844064174052, 0.396309801498368, -0.0390563049223486,
             1 - 2 (b1 + b2 + b3))

    It is a Runge-Kutta-Nystrom method: it assumes [B, [B, [B, A]]] = 0, which holds here
    because the drift is affine in (x1, u) and the kick depends on x1 only. Its error
    constant is far smaller than Suzuki's: measured on the R = 10 map, step 0.2 gives the
    energy error of Suzuki's at step 0.05 with 35 instead of 100 kicks per unit tau.

    Returns
    -------
    tuple of numpy.ndarray
        ``(drift, kick)`` for :func:`fast_row`: the drift gets a
        zero first and last entry, so the drift has 8 entries and the kick 7; each sums
        to 1.

    Examples
    --------
    >>> drift, kick = blanes_moan_srkn6b()
    >>> len(drift), len(kick), round(float(drift.sum()), 12), round(float(kick.sum()), 12)
    (8, 7, 1.0, 1.0)
    """
    a1, a2 = 0.245298957184271, 0.604872665711080
    a3 = 0.5 - a1 - a2
    b1, b2, b3 = 0.0829844064174052, 0.396309801498368, -0.0390563049223486
    b4 = 1.0 - 2.0 * (b1 + b2 + b3)
    drift = np.array([0.0, a1, a2, a3, a3, a2, a1, 0.0])
    kick = np.array([b1, b2, b3, b4, b3, b2, b1])
    return drift, kick


DRIFT, KICK = blanes_moan_srkn6b()


#: Nondimensional time between two checks of the fast pass's early exit (a check costs a
#: sine per active cell; at step 0.2 it is every 4 steps).
CHECK_INTERVAL = 0.8
#: The pendulum's kick coefficient: u' = -(3/2) sin 2 x1.
KICK_GAIN = 1.5

HALF_PI = 0.5 * math.pi
@nb.njit(cache=True)
def step_factors(law: int, lawp: np.ndarray, tau: float, h: float, ramp: bool,
             drift: np.ndarray, g: np.ndarray, q: np.ndarray) -> None:
    t = tau
    for i in range(drift.size):
        g[i], q[i] = drift_factors(law, lawp, t, drift[i] * h, ramp)
        t += drift[i] * h


@nb.njit(cache=True, fastmath=True)
def advance(x: np.ndarray, u: np.ndarray, tumbled: np.ndarray, n: int, h: float,
             drift: np.ndarray, kick: np.ndarray, g: np.ndarray, q: np.ndarray) -> None:
    """One composed step of length h for the first n cells (innermost loops over cells)."""
    m = kick.size
    for i in range(m):
        gi, qi, di, ki = g[i], q[i], drift[i] * h, KICK_GAIN * kick[i] * h
        for j in range(n):
            xj = x[j] + u[j] * qi - di
            x[j] = xj
            u[j] = u[j] * gi - ki * fast_sin(2.0 * xj)
            tumbled[j] = tumbled[j] | (abs(xj) > HALF_PI)
    gi, qi, di = g[m], q[m], drift[m] * h
    for j in range(n):
        xj = x[j] + u[j] * qi - di
        x[j] = xj
        u[j] *= gi
        tumbled[j] = tumbled[j] | (abs(xj) > HALF_PI)



@nb.njit(cache=True, inline="always")
def _energy(x1: float, x2: float) -> float:
    """The pendulum energy E = x2^2 / 2 + (3/2) sin^2 x1 (model notes, section 4)."""
    sn = math.sin(x1)
    return 0.5 * x2 * x2 + KICK_GAIN * sn * sn


def row_schedule(lawp: np.ndarray, step: float, hold: float = 0.0
                 ) -> tuple[int, int, int, float]:
    """The ``schedule`` of :func:`fast_row` for a row at fast-pass step ``step``.

    Parameters
    ----------
    lawp : numpy.ndarray
        The row's law parameters (:mod:`tetherdyn.numerics.primitives`).
    step : float
        Largest step (nondimensional time); each piece gets the fewest equal steps no
        longer than it.
    hold : float, optional
        Hold after the reel-in (nondimensional time; 0: none).

    Returns
    -------
    tuple
        (n_main, n_ramp, n_hold, hold): the steps of the full-rate reel-in, of the stop
        ramp and of the hold, and the hold's duration.

    Examples
    --------
    >>> from tetherdyn.numerics.primitives import law_params
    >>> lawp = law_params(LAW_EXPONENTIAL, 0.5, 10.0, stop_ramp=1.0)
    >>> row_schedule(lawp, 0.2, hold=3.0)
    (21, 5, 15, 3.0)
    """
    t1, ramp = float(lawp[P_RAMP_START]), float(lawp[P_RAMP])
    n_main = math.ceil(t1 / step) if t1 > 0.0 else 0
    n_ramp = math.ceil(ramp / step) if ramp > 0.0 else 0
    n_hold = math.ceil(hold / step) if hold > 0.0 else 0
    return n_main, n_ramp, n_hold, float(hold)


#: The fast pass's method: Blanes & Moan's SRKN_6^b as (drift, kick) for :func:`fast_row`.
METHOD = (DRIFT, KICK)


def row_outputs(n: int) -> tuple[np.ndarray, ...]:
    """Preallocated ``out`` of :func:`fast_row` for ``n`` cells.

    Parameters
    ----------
    n : int
        Cells of the row.

    Returns
    -------
    tuple of numpy.ndarray
        (energy, x1, x2, tumbled, stopped, sign_changes): float64 x 3, bool x 2, int64.

    Examples
    --------
    >>> [a.dtype.name for a in row_outputs(3)]
    ['float64', 'float64', 'float64', 'bool', 'bool', 'int64']
    """
    return (np.empty(n), np.empty(n), np.empty(n), np.zeros(n, np.bool_),
            np.zeros(n, np.bool_), np.zeros(n, np.int64))


@nb.njit(cache=True, nogil=True)
def fast_row(theta0: np.ndarray, omega0: float, law: int, lawp: np.ndarray,  # noqa: PLR0915 (one compiled step loop)
             schedule: tuple[int, int, int, float], spin_energy: float,
             method: tuple[np.ndarray, np.ndarray], out: tuple[np.ndarray, ...]) -> int:
    """Advance one c~ row of cells through the reel-in (and optional hold) in lock-step.

    Parameters
    ----------
    theta0 : numpy.ndarray
        Initial angles of the row's cells (rad), contiguous float64.
    omega0 : float
        Initial rate d theta / d tau of every cell (1).
    law : int
        Law code (:mod:`tetherdyn.numerics.primitives`).
    lawp : numpy.ndarray
        The row's law parameters (``P_*``; D = 0 for an abrupt stop).
    schedule : tuple
        (n_main, n_ramp, n_hold, hold), see :func:`row_schedule`: the reel-in is
        [0, tau_1] in n_main equal steps at the full rate, then the stop ramp
        [tau_1, tau_1 + D] in n_ramp steps, then a hold of ``hold`` (nondimensional time)
        in n_hold steps.
    spin_energy : float
        A cell stops early as certainly spinning once E > ``spin_energy`` with the passage
        of pi/2 already seen or more than pi of time left (|x2| >= 1 once E >= 2); pass
        ``inf`` where that rule does not hold (see :mod:`tetherdyn.maps.block`).
    method : tuple
        (drift, kick) coefficients of the splitting (:data:`METHOD`).
    out : tuple
        (energy, x1, x2, tumbled, stopped, sign_changes), filled per cell
        (:func:`row_outputs`): E at the end of the reel-in or at the stop (1), the state
        there (rad, 1), the passage of pi/2, the early stop, and the sign changes of x2 at
        the hold's step points.

    Returns
    -------
    int
        Right-hand-side (sine) evaluations.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.numerics.primitives import law_params
    >>> lawp = law_params(LAW_EXPONENTIAL, 0.6, 2.0)
    >>> out = row_outputs(2)
    >>> evals = fast_row(np.array([0.5, 1.4]), 0.0, LAW_EXPONENTIAL, lawp,
    ...                  row_schedule(lawp, 0.2), np.inf, METHOD, out)
    >>> out[0].round(5).tolist()  # E at the end (reference: 0.2813697, 4.911583)
    [0.28137, 4.91159]
    """
    n_main, n_ramp, n_hold, hold = schedule
    drift, kick = method
    energy, x1, x2, tumbled, stopped, sign_changes = out
    n = theta0.size
    idx = np.arange(n)
    x = theta0.copy()
    u = np.full(n, 1.0 + omega0)
    tum = np.zeros(n, dtype=np.bool_)
    g = np.empty(drift.size)
    q = np.empty(drift.size)
    t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
    t_end = t1 + d
    h1 = t1 / n_main if n_main > 0 else 0.0
    h2 = d / n_ramp if n_ramp > 0 else 0.0
    if n_main > 0:
        step_factors(law, lawp, 0.0, h1, TYPED_FALSE, drift, g, q)
    total = n_main + n_ramp
    check_every = max(1, round(CHECK_INTERVAL / max(h1, h2)))
    active = n
    evals = 0
    for s in range(total):
        ramp = s >= n_main
        h = h2 if ramp else h1
        t = t1 + (s - n_main) * h2 if ramp else s * h1
        if ramp or law != LAW_EXPONENTIAL:  # only the exponential's factors are constant
            step_factors(law, lawp, t, h, ramp, drift, g, q)
        advance(x, u, tum, active, h, drift, kick, g, q)
        evals += active * kick.size
        if (s + 1) % check_every == 0 and s + 1 < total:
            left = t_end - (t + h)
            k = 0
            for j in range(active):
                v = u[j] - 1.0
                e = _energy(x[j], v)
                if e > spin_energy and (tum[j] or left > math.pi):
                    i = idx[j]
                    energy[i], x1[i], x2[i] = e, x[j], v
                    tumbled[i] = tum[j] or left > math.pi
                    stopped[i] = True
                    sign_changes[i] = 0
                else:
                    idx[k], x[k], u[k], tum[k] = idx[j], x[j], u[j], tum[j]
                    k += 1
            active = k
            if active == 0:
                break
    for j in range(active):
        i = idx[j]
        v = u[j] - 1.0
        energy[i] = _energy(x[j], v)
        x1[i], x2[i], tumbled[i], stopped[i] = x[j], v, tum[j], False
        sign_changes[i] = 0
    if n_hold > 0 and active > 0:
        hh = hold / n_hold
        step_factors(TYPED_HOLD, lawp, 0.0, hh, TYPED_FALSE, drift, g, q)
        prev = u[:active] - 1.0
        dummy = np.zeros(active, dtype=np.bool_)
        for _ in range(n_hold):
            advance(x, u, dummy, active, hh, drift, kick, g, q)
            evals += active * kick.size
            for j in range(active):
                v = u[j] - 1.0
                if v * prev[j] < 0.0:
                    sign_changes[idx[j]] += 1
                prev[j] = v
    return evals


# ---- the reference: adaptive DOP853 on one cell -------------------------------------

_A, _B, _C, _E3, _E5 = TABLEAU


@nb.njit(cache=True, inline="always")
def known_rhs(law: int, lawp: np.ndarray, t: float, a: float, b: float
              ) -> tuple[float, float]:
    """(x1', x2') at tau = t, (x1, x2) = (a, b): the reference's one right-hand side, for a
    code the kernel has checked (:func:`~tetherdyn.numerics.primitives.check_law_code`;
    NaN otherwise)."""
    return b, -2.0 * known_log_rate(law, lawp, t) * (1.0 + b) - 1.5 * math.sin(2.0 * a)


@nb.njit(cache=True)
def rhs(law: int, lawp: np.ndarray, t: float, a: float, b: float) -> tuple[float, float]:
    """(x1', x2') at tau = t, (x1, x2) = (a, b) (:func:`known_rhs`; an unknown code
    raises)."""
    check_law_code(law)
    return known_rhs(law, lawp, t, a, b)


@nb.njit(cache=True, inline="always")
def _rk_step(law: int, lawp: np.ndarray, t: float, a: float, b: float, h: float,
             K0: np.ndarray, K1: np.ndarray) -> tuple[float, float]:
    """One DOP853 step of size h from (a, b) at t, K0[0], K1[0] holding f there.

    Fills the stages K0, K1 (x1' and x2'; the last, index ``N_STAGES``, at the new point) and
    returns the new (x1, x2).
    """
    for s in range(1, N_STAGES):
        da = 0.0
        db = 0.0
        for r in range(s):
            da += _A[s, r] * K0[r]
            db += _A[s, r] * K1[r]
        K0[s], K1[s] = known_rhs(law, lawp, t + _C[s] * h, a + h * da, b + h * db)
    da = 0.0
    db = 0.0
    for r in range(N_STAGES):
        da += _B[r] * K0[r]
        db += _B[r] * K1[r]
    na, nb_ = a + h * da, b + h * db
    K0[N_STAGES], K1[N_STAGES] = known_rhs(law, lawp, t + h, na, nb_)
    return na, nb_


@nb.njit(cache=True, inline="always")
def _error_norm(K0: np.ndarray, K1: np.ndarray, h: float, sa: float, sb: float) -> float:
    """Hairer's combined 5th/3rd-order error norm of a step (1 = at tolerance), with the
    tolerance scales sa, sb of x1 and x2."""
    e5a = e5b = e3a = e3b = 0.0
    for r in range(N_STAGES + 1):
        e5a += _E5[r] * K0[r]
        e5b += _E5[r] * K1[r]
        e3a += _E3[r] * K0[r]
        e3b += _E3[r] * K1[r]
    e5 = (e5a / sa) ** 2 + (e5b / sb) ** 2
    e3 = (e3a / sa) ** 2 + (e3b / sb) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return h * e5 / math.sqrt((e5 + E3_WEIGHT * e3) * 2.0)


@nb.njit(cache=True)
def _dop853(law: int, lawp: np.ndarray, t0: float, t1: float, y0: float, y1: float,
            rtol: float, atol: float, count_signs: bool, h0: float
            ) -> tuple[float, float, bool, int, int, bool, float]:
    """Adaptive DOP853 from t0 to t1, the first step ``h0`` (<= 0: ``FIRST_STEP``).
    Returns (x1, x2, tumbled, sign_changes, nfev, ok, the next step the control proposes:
    the ``h0`` of a run that goes on from t1; after a last step cut short to land on t1, the
    step it was cut from, so that a sliver of a last step never shrinks the next run's
    first); an unknown law code raises."""
    check_law_code(law)
    K0 = np.empty(N_STAGES + 1)
    K1 = np.empty(N_STAGES + 1)
    t, a, b = t0, y0, y1
    tumbled = False
    signs = 0
    nfev = 0
    if t1 - t0 < MIN_STEP_REL * max(1.0, abs(t0)):  # empty, or a sliver below any step
        return a, b, tumbled, signs, nfev, True, h0
    h = min(h0 if h0 > 0.0 else FIRST_STEP, t1 - t0)
    f0, f1 = known_rhs(law, lawp, t, a, b)
    nfev += 1
    rejected = False
    while t < t1:
        if h < MIN_STEP_REL * max(1.0, abs(t)):
            return a, b, tumbled, signs, nfev, False, h
        h_full = h
        if t + h > t1:
            h = t1 - t  # the last step: accepted, it ends the run
        K0[0], K1[0] = f0, f1
        na, nb_ = _rk_step(law, lawp, t, a, b, h, K0, K1)
        nfev += N_STAGES
        err = _error_norm(K0, K1, h, atol + rtol * max(abs(a), abs(na)),
                          atol + rtol * max(abs(b), abs(nb_)))
        if err < 1.0:
            factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** ERR_EXPONENT)
            if rejected:
                factor = min(1.0, factor)
            if count_signs and nb_ * b < 0.0:
                signs += 1
            if abs(na) > 0.5 * math.pi:
                tumbled = True
            t += h
            a, b = na, nb_
            f0, f1 = K0[N_STAGES], K1[N_STAGES]
            h = max(h * factor, h_full) if t >= t1 else h * factor
            rejected = False
        else:
            h *= max(MIN_FACTOR, SAFETY * err ** ERR_EXPONENT)
            rejected = True
    return a, b, tumbled, signs, nfev, True, h


@nb.njit(cache=True, nogil=True)
def reference_cell(theta0: float, omega0: float, law: int, lawp: np.ndarray, hold: float,
                   rtol: float, atol: float
                   ) -> tuple[float, float, float, bool, int, int, bool]:
    """One cell with adaptive DOP853: the reel-in, then (if ``hold`` > 0) a hold.

    The reel-in's full-rate part and its stop ramp are each integrated as one smooth piece.

    Parameters
    ----------
    theta0, omega0 : float
        Initial angle (rad) and rate d theta / d tau (1).
    law : int
        Law code (:mod:`tetherdyn.numerics.primitives`).
    lawp : numpy.ndarray
        The law's parameters (:meth:`~tetherdyn.maps.lawcodes.KernelLaw.params`).
    hold : float
        Hold after the reel-in during which sign changes of theta' are counted
        (nondimensional time; 0: none).
    rtol, atol : float
        DOP853 tolerances.

    Returns
    -------
    tuple
        (E at the end of the reel-in (1), x1 (rad) and x2 (1) there, tumbled, sign changes
        of x2 during the hold, function evaluations, success).

    Examples
    --------
    >>> from tetherdyn.numerics.primitives import law_params
    >>> lawp = law_params(LAW_EXPONENTIAL, 0.6, 2.0)
    >>> e, *_, ok = reference_cell(0.5, 0.0, LAW_EXPONENTIAL, lawp, 0.0, 1e-12, 1e-14)
    >>> round(e, 6), ok  # E < 3/2: oscillating after the reel-in
    (0.28137, True)
    """
    t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
    a, b, tumbled, _, nfev, ok, _ = _dop853(law, lawp, 0.0, t1, theta0, omega0, rtol, atol,
                                            TYPED_FALSE, 0.0)
    if d > 0.0 and ok:
        a, b, tum2, _, nf2, ok, _ = _dop853(law, lawp, t1, t1 + d, a, b, rtol, atol,
                                            TYPED_FALSE, 0.0)
        tumbled = tumbled or tum2
        nfev += nf2
    sn = math.sin(a)
    e = 0.5 * b * b + 1.5 * sn * sn
    signs = 0
    if hold > 0.0 and ok:
        _, _, _, signs, nf2, ok, _ = _dop853(TYPED_HOLD, lawp, t1 + d, t1 + d + hold, a, b,
                                             rtol, atol, TYPED_TRUE, 0.0)
        nfev += nf2
    return e, a, b, tumbled, signs, nfev, ok


#: Sampling intervals across a stop ramp in :func:`reference_reel_tension` by default: the
#: parabola through them misses the ramp's dip by about (pi / 16)^3 / 72 = 1.1e-4 of its
#: depth, and the refinement of each minimum (:data:`TENSION_REFINE_SUB`) divides that by
#: 4096, to ~3e-8 of the depth whatever the ramp's length.
RAMP_TENSION_SAMPLES = 16


@nb.njit(cache=True)
def known_tension_sample(law: int, lawp: np.ndarray, t: float, a: float, b: float) -> float:
    """The rigid tension L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~'' at tau = t, (x1, x2) = (a, b),
    for a length law's code the kernel has checked
    (:func:`~tetherdyn.numerics.primitives.check_length_law`; NaN otherwise)."""
    ell, acc = known_length_accel(law, lawp, t)
    cs = math.cos(a)
    return ell * (b * b + 2.0 * b + 3.0 * cs * cs) - acc


@nb.njit(cache=True)
def tension_sample(law: int, lawp: np.ndarray, t: float, a: float, b: float) -> float:
    """The rigid tension at tau = t, (x1, x2) = (a, b) (:func:`known_tension_sample`; a code
    that is not a length law's raises)."""
    check_length_law(law)
    return known_tension_sample(law, lawp, t, a, b)


#: Sub-intervals over which a sampled local minimum of the tension is sampled again (and
#: its parabola refined) when it lies below the kernels' ``refine_below``: the parabola's
#: error, ~h^3 max|d3T/dtau3| / 72, falls 16^3 = 4096 times (2.4e-8 of the tension's scale at
#: samples 0.05 apart, measured in tests/dynamics/test_tension_min.py).
TENSION_REFINE_SUB = 16
#: A sampled local minimum of the tension within this (m_bar Omega^2 L_i) above the limit is
#: refined by :func:`reference_shortest_ramp` (farther above, the parabola's error, under
#: 1e-4, cannot carry it below the limit).
REFINE_MARGIN = 0.01
#: ``refine_below`` that refines every local minimum (finite: the kernels may be compiled
#: fastmath through a caller, where an infinity is not to be compared with).
REFINE_EVERY = 1e300
#: Carried between the samples of :func:`_sampled_tension`: (t_a, y_a, t_b, y_b, least,
#: x1_a, x2_a, x1_b, x2_b, h), the last two samples, their states and the step the
#: integrator proposes from the last (0: its first step): each interval goes on from the
#: last one's step instead of starting again from ``FIRST_STEP``.
CARRY_SIZE = 10


@nb.njit(cache=True, nogil=True)
def _refine_minimum(law: int, lawp: np.ndarray, t0: float, a: float, b: float, t2: float,
                    rtol: float, atol: float) -> tuple[float, int]:
    """Least tension over [t0, t2] from the state (a, b) at t0: ``TENSION_REFINE_SUB``
    samples, each local minimum refined by a parabola. Returns (least, nfev)."""
    nfev = 0
    y0 = known_tension_sample(law, lawp, t0, a, b)
    best = y0
    ta, ya, tb, yb = t0, y0, t0, y0  # ta == tb: no left neighbour yet
    h = 0.0  # the first interval starts from FIRST_STEP, the others from the last's step
    for k in range(1, TENSION_REFINE_SUB + 1):
        t = t0 + (t2 - t0) * k / TENSION_REFINE_SUB
        a, b, _, _, nf, ok, h = _dop853(law, lawp, tb, t, a, b, rtol, atol, TYPED_FALSE, h)
        nfev += nf
        if not ok:
            return best, nfev
        y = known_tension_sample(law, lawp, t, a, b)
        best = min(best, y, parabola_min(ta, ya, tb, yb, t, y))
        ta, ya, tb, yb = tb, yb, t, y
    return best, nfev


@nb.njit(cache=True, nogil=True)
def _sampled_tension(law: int, lawp: np.ndarray, t_end: float, n: int, a: float, b: float,
                     carry: np.ndarray, rtol: float, atol: float, refine_below: float
                     ) -> tuple[float, float, int, bool]:
    """Integrate from the last sample ``carry[2]`` to ``t_end`` in ``n`` equal intervals,
    sampling the tension at each end and refining each local minimum of the samples by a
    parabola; a local minimum below ``refine_below`` is sampled again over its two
    intervals (:func:`_refine_minimum`). ``carry`` (:data:`CARRY_SIZE`) is updated in place
    (t_a == t_b: one sample so far). Returns (x1, x2 at t_end, nfev, ok)."""
    nfev = 0
    t0 = carry[2]
    if t_end <= t0:
        return a, b, nfev, True
    for k in range(1, n + 1):
        t = t0 + (t_end - t0) * k / n
        a, b, _, _, nf, ok, carry[9] = _dop853(law, lawp, carry[2], t, a, b, rtol, atol,
                                               TYPED_FALSE, carry[9])
        nfev += nf
        if not ok:
            return a, b, nfev, False
        y = known_tension_sample(law, lawp, t, a, b)
        p = parabola_min(carry[0], carry[1], carry[2], carry[3], t, y)
        if p < carry[3] and p < refine_below and carry[0] < carry[2]:
            p, nf = _refine_minimum(law, lawp, carry[0], carry[5], carry[6], t, rtol, atol)
            nfev += nf
        carry[4] = min(carry[4], y, p)
        carry[0], carry[1], carry[2], carry[3] = carry[2], carry[3], t, y
        carry[5], carry[6], carry[7], carry[8] = carry[7], carry[8], a, b
    return a, b, nfev, True


@nb.njit(cache=True)
def _new_carry(law: int, lawp: np.ndarray, a: float, b: float) -> np.ndarray:
    """The carry of :func:`_sampled_tension` at tau = 0, state (a, b)."""
    y0 = known_tension_sample(law, lawp, 0.0, a, b)
    return np.array([0.0, y0, 0.0, y0, y0, a, b, a, b, 0.0])  # t_a == t_b: one sample so far


@nb.njit(cache=True, nogil=True)
def reference_reel_tension(theta0: float, omega0: float, law: int, lawp: np.ndarray,
                           h_main: float, n_ramp: int, rtol: float, atol: float
                           ) -> tuple[float, float, float, int, bool]:
    """Least rigid tension over a reel-in, its stop ramp resolved, by DOP853.

    The tension T / (m_bar Omega^2 L_i) = L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~'' is sampled
    every ``h_main`` (at most) over the full-rate part [0, tau_1], then at ``n_ramp`` + 1
    points across the ramp [tau_1, tau_1 + D] (the samples align with the ramp's edges,
    so a ramp of any length is sampled inside it), the state integrated from sample to
    sample; each local minimum of the samples is refined by the parabola through it and
    its two neighbours (:func:`parabola_min`). The parabola misses a minimum by at most
    about h^3 max|d3T/dtau3| / 72: on the ramp, where -L~'' ~ -c~ L~ (pi / 2D) sin(pi sigma)
    dominates, h = D / n_ramp misses (pi / n_ramp)^3 / 72 of the dip's depth, whatever D.
    Every local minimum is then sampled again over its two intervals at
    ``TENSION_REFINE_SUB`` points (:func:`_refine_minimum`), which divides that error by
    4096: within 1e-7 of the exact minimum (core.slack's turning points) in the tests.

    Parameters
    ----------
    theta0, omega0 : float
        Initial angle (rad) and rate d theta / d tau (1).
    law, lawp
        Law code and parameters (:mod:`tetherdyn.numerics.primitives`).
    h_main : float
        Largest sample spacing over the full-rate part (tau).
    n_ramp : int
        Sampling intervals across the ramp, at least (and at most ``h_main`` apart: a
        long ramp is sampled as the full-rate part is; ignored without a ramp).
    rtol, atol : float
        DOP853 tolerances.

    Returns
    -------
    tuple
        (least tension in units of m_bar Omega^2 L_i, x1 and x2 at the end of the reel-in,
        function evaluations, success).

    Examples
    --------
    A 0.05 ramp ending a fast exponential reel-in: the stop's deceleration costs tension
    c~ (pi / 2D) / R = 0.94, far more than the hanging 3/R = 0.3, so the tether goes slack:

    >>> from tetherdyn.numerics.primitives import law_params
    >>> lawp = law_params(LAW_EXPONENTIAL, 0.3, 10.0, 0.05)
    >>> t, a, b, nfev, ok = reference_reel_tension(0.1, 0.0, LAW_EXPONENTIAL, lawp, 0.05, 64,
    ...                                            1e-10, 1e-12)
    >>> ok, t < -0.5
    (True, True)
    """
    check_length_law(law)
    t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
    carry = _new_carry(law, lawp, theta0, omega0)
    a, b, nfev, ok = _sampled_tension(law, lawp, t1, max(1, math.ceil(t1 / h_main)), theta0,
                                      omega0, carry, rtol, atol, REFINE_EVERY)
    if ok and d > 0.0:
        a, b, nf, ok = _sampled_tension(law, lawp, t1 + d,
                                        max(1, n_ramp, math.ceil(d / h_main)), a, b, carry,
                                        rtol, atol, REFINE_EVERY)
        nfev += nf
    return carry[4], a, b, nfev, ok


@nb.njit(cache=True, nogil=True)
def _ramp_start_states(theta0: np.ndarray, omega0: float, law: int, lawp: np.ndarray,
                       tau_r: float, ramps: np.ndarray, h_main: float,
                       tolerances: tuple[float, float, float]
                       ) -> tuple[np.ndarray, int, bool]:
    """The full-rate states of :func:`reference_shortest_ramp` at every candidate's ramp
    start tau_r - D_k / 2, one pass a start (the full-rate part is the same for every D).

    Returns ``(pre, nfev, ok)``: ``pre[j, k]`` the carry of start j at candidate k's ramp
    start, then its angle and rate; ok False if a pass stopped (slack or its step cap).
    ``tolerances`` is ``(rtol, atol, refine)``.
    """
    rtol, atol, refine = tolerances
    base = lawp.copy()
    base[P_RAMP_START], base[P_RAMP] = tau_r, 0.0
    n, m = theta0.size, ramps.size
    pre = np.empty((n, m, CARRY_SIZE + 2))
    nfev = 0
    for j in range(n):
        carry = _new_carry(law, base, theta0[j], omega0)
        a, b = theta0[j], omega0
        for k in range(m - 1, -1, -1):
            t_k = tau_r - 0.5 * ramps[k]
            a, b, nf, ok = _sampled_tension(law, base, t_k,
                                            max(1, math.ceil((t_k - carry[2]) / h_main)),
                                            a, b, carry, rtol, atol, refine)
            nfev += nf
            if not ok:
                return pre, nfev, False
            for q in range(CARRY_SIZE):  # not a slice copy: see numerics.spatial._dop853
                pre[j, k, q] = carry[q]
            pre[j, k, CARRY_SIZE], pre[j, k, CARRY_SIZE + 1] = a, b
    return pre, nfev, True


@nb.njit(cache=True, nogil=True)
def reference_shortest_ramp(theta0: np.ndarray, omega0: float, law: int, lawp: np.ndarray,
                            limit: float, ramps: np.ndarray, rel_tol: float, h_main: float,
                            n_ramp: int, rtol: float, atol: float) -> tuple[float, int]:
    """Shortest stop ramp D that keeps the tension above ``limit`` (> 0 when it is 0)
    from every start, with the sampling of :func:`reference_reel_tension`.

    The full-rate part is the same for every candidate D up to its ramp start
    tau_r - D/2: it is integrated once per start, its state kept at each candidate's ramp
    start; each candidate then integrates only through its own stop. The candidates
    ``ramps`` (increasing) are tried in turn; between the last that fails and the first
    that passes D is bisected to ``rel_tol`` (relative to the failing one).

    Parameters
    ----------
    theta0 : ndarray
        The starts, rad.
    omega0 : float
        Start rate d theta / d tau.
    law, lawp
        Law code and parameters (any ramp: it is replaced by each candidate's).
    limit : float
        Tension limit (m_bar Omega^2 L_i).
    ramps : ndarray
        Candidate ramps, increasing, at most 2 tau_r.
    rel_tol : float
        Relative tolerance of the bisection.
    h_main, n_ramp, rtol, atol
        As :func:`reference_reel_tension`.

    Returns
    -------
    (float, int)
        (D, nan if no candidate passes; function evaluations).

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.numerics.primitives import law_params
    >>> d, nfev = reference_shortest_ramp(np.array([0.1241]), 0.0, LAW_EXPONENTIAL,
    ...                                   law_params(LAW_EXPONENTIAL, 0.18429, 10.0), 0.0,
    ...                                   np.geomspace(1e-3, 1.0, 25), 1e-3, 0.05, 64,
    ...                                   1e-10, 1e-12)
    >>> round(d / 1.1568736e-3)  # s at 300 km
    85
    """
    check_length_law(law)
    if theta0.size == 0 or ramps.size == 0:
        raise ValueError("the shortest ramp needs at least one start and one candidate ramp")
    tau_r = lawp[P_RAMP_START] + 0.5 * lawp[P_RAMP]
    n, m = theta0.size, ramps.size
    refine = limit + REFINE_MARGIN
    pre, nfev, ok = _ramp_start_states(theta0, omega0, law, lawp, tau_r, ramps, h_main,
                                       (rtol, atol, refine))
    if not ok:
        return math.nan, nfev
    lp = lawp.copy()
    carry = np.empty(CARRY_SIZE)

    def passes(d: float, k: int) -> tuple[bool, int]:
        """Whether ramp d passes, from the stored state of candidate k (ramps[k] >= d)."""
        t1 = tau_r - 0.5 * d
        lp[P_RAMP_START], lp[P_RAMP] = t1, d
        nf_all = 0
        for j in range(n):
            for q in range(CARRY_SIZE):
                carry[q] = pre[j, k, q]
            a, b = pre[j, k, CARRY_SIZE], pre[j, k, CARRY_SIZE + 1]
            if t1 > carry[2]:
                a, b, nf, ok = _sampled_tension(law, lp, t1,
                                                max(1, math.ceil((t1 - carry[2]) / h_main)),
                                                a, b, carry, rtol, atol, refine)
                nf_all += nf
                if not ok:
                    return False, nf_all
            # the ramp's dip: every local minimum refined, whatever its depth
            a, b, nf, ok = _sampled_tension(law, lp, t1 + d,
                                            max(1, n_ramp, math.ceil(d / h_main)), a, b, carry,
                                            rtol, atol, REFINE_EVERY)
            nf_all += nf
            y = carry[4]
            if not ok or not (y > limit if limit <= 0.0 else y >= limit):
                return False, nf_all
        return True, nf_all

    first = -1
    for k in range(m):
        ok, nf = passes(ramps[k], k)
        nfev += nf
        if ok:
            first = k
            break
    if first < 0:
        return math.nan, nfev
    if first == 0:
        return ramps[0], nfev
    lo, hi = ramps[first - 1], ramps[first]
    tol = rel_tol * lo
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        ok, nf = passes(mid, first)
        nfev += nf
        if ok:
            hi = mid
        else:
            lo = mid
    return hi, nfev


# ---- the dispersions' batches: rows, lock-step blocks, their tension -----------------
#: Columns of the per-sample tension outputs ``tens`` (nondimensional, m_bar Omega^2 L_i):
#: least tension over the reel-in (stop ramp included), least over the stop ramp alone,
#: largest over the reel-in, the error bounds of the least and of the largest, and the
#: least over the full-rate piece alone (before the ramp).
T_MIN, T_RAMP, T_MAX, T_MIN_ERR, T_MAX_ERR, T_MAIN = range(6)
#: Columns of ``tens``.
N_TENSION = 6
#: Safety factor of the third-difference error bound (f''' varies along the span).
ERROR_SAFETY = 2.0
#: Columns of the per-cell sample history ``hist``: the two last samples (t, value) and
#: the value before them.
H_TP, H_YP, H_TQ, H_YQ, H_YR = range(5)


@nb.njit(cache=True, inline="always")
def _third_difference_error(four: bool, yr: float, yp: float, yq: float, yc: float
                            ) -> float:
    """Bound on the step-point parabola's error from four equally spaced samples: the
    quadratic through three nodes h apart is within max|f'''| h^3 / (9 sqrt 3) of f on
    their span, and the third difference is f''' h^3 (to O(h^4)); ``ERROR_SAFETY`` times
    it. Without a fourth sample (``four`` false: a piece's first steps) the second
    difference (the parabola's whole correction) stands in."""
    if four:
        return ERROR_SAFETY * abs(yc - 3.0 * yq + 3.0 * yp - yr) / (9.0 * math.sqrt(3.0))
    return abs(yc - 2.0 * yq + yp)


@nb.njit(cache=True, inline="always")
def _local_extremes(k: int, tp: float, yp: float, tq: float, yq: float, yr: float,
                    tc: float, yc: float) -> tuple[float, float, float, float]:
    """The rule of a new tension sample (tc, yc) after the samples (tp, yp), (tq, yq) (and
    yr before them; ``k`` samples in the piece so far): (least, its error bound, largest,
    its error bound) it shows, a local extreme at the middle sample refined by the parabola
    through the three (:func:`_third_difference_error`; a sample itself is exact to the
    integrator's error). Free of infinities (the caller may be compiled fastmath)."""
    lo, hi = yc, yc
    err_lo, err_hi = 0.0, 0.0
    if k >= 2:
        if yq <= yp and yq <= yc:
            lo = min(yc, parabola_min(tp, yp, tq, yq, tc, yc))
            err_lo = _third_difference_error(k >= 3, yr, yp, yq, yc)
        if yq >= yp and yq >= yc:
            hi = max(yc, -parabola_min(tp, -yp, tq, -yq, tc, -yc))
            err_hi = _third_difference_error(k >= 3, yr, yp, yq, yc)
    return lo, err_lo, hi, err_hi


@nb.njit(cache=True, inline="always")
def _observe(j: int, tc: float, yc: float, hist: np.ndarray, npts: np.ndarray,
             tens: np.ndarray, in_ramp: bool) -> None:
    """A new tension sample (tc, yc) of cell j (:func:`_local_extremes`) into its least and
    largest value so far; ``hist[j]`` the last samples (``H_*``), ``npts[j]`` how many the
    piece has."""
    k = npts[j]
    tp, yp, tq, yq, yr = (hist[H_TP, j], hist[H_YP, j], hist[H_TQ, j], hist[H_YQ, j],
                          hist[H_YR, j])
    lo, err_lo, hi, err_hi = _local_extremes(k, tp, yp, tq, yq, yr, tc, yc)
    if lo < tens[j, T_MIN]:
        tens[j, T_MIN], tens[j, T_MIN_ERR] = lo, err_lo
    if hi > tens[j, T_MAX]:
        tens[j, T_MAX], tens[j, T_MAX_ERR] = hi, err_hi
    if in_ramp:
        tens[j, T_RAMP] = min(tens[j, T_RAMP], lo)
    else:
        tens[j, T_MAIN] = min(tens[j, T_MAIN], lo)
    hist[H_YR, j] = yp
    hist[H_TP, j], hist[H_YP, j], hist[H_TQ, j], hist[H_YQ, j] = tq, yq, tc, yc
    npts[j] = k + 1


@nb.njit(cache=True, inline="always")
def _start_piece(j: int, t: float, y: float, hist: np.ndarray, npts: np.ndarray,
                 tens: np.ndarray, in_ramp: bool) -> None:
    """Begin a smooth piece at (t, y): no earlier samples (no parabola spans two pieces)."""
    tens[j, T_MIN] = min(tens[j, T_MIN], y)
    tens[j, T_MAX] = max(tens[j, T_MAX], y)
    if in_ramp:
        tens[j, T_RAMP] = min(tens[j, T_RAMP], y)
    else:
        tens[j, T_MAIN] = min(tens[j, T_MAIN], y)
    hist[H_TQ, j], hist[H_YQ, j] = t, y
    npts[j] = 1


@nb.njit(cache=True)
def _init_tension(tens: np.ndarray) -> None:
    for j in range(tens.shape[0]):
        tens[j, T_MIN], tens[j, T_RAMP], tens[j, T_MAX] = math.inf, math.inf, -math.inf
        tens[j, T_MAIN] = math.inf
        tens[j, T_MIN_ERR], tens[j, T_MAX_ERR] = 0.0, 0.0


def ramp_steps(stop_ramp: float, step: float, ramp_min: int) -> int:
    """Steps of the stop ramp: ceil(D / step), at least ``ramp_min`` (0 without a ramp).

    Parameters
    ----------
    stop_ramp
        D (nondimensional).
    step
        Largest step (nondimensional).
    ramp_min
        Fewest steps of a ramp.

    Returns
    -------
    int
        The count.

    Examples
    --------
    >>> ramp_steps(0.1, 0.2, 16), ramp_steps(10.0, 0.2, 16), ramp_steps(0.0, 0.2, 16)
    (16, 50, 0)
    """
    return max(math.ceil(stop_ramp / step), ramp_min) if stop_ramp > 0.0 else 0


_ramp_steps = nb.njit(cache=True)(ramp_steps)


@nb.njit(cache=True)
def _reel_tension(theta0: float, omega0: float, law: int, lawp: np.ndarray, n_main: int,
                  n_ramp: int, drift: np.ndarray, kick: np.ndarray, tens: np.ndarray
                  ) -> tuple[float, float, float]:
    """The reel-in with the fast pass's steps (as :func:`fast_row`, no early exit),
    the tension observed into ``tens[0]``: (E, x1, x2 at the end of the reel-in)."""
    x = np.array([theta0])
    u = np.array([1.0 + omega0])
    tum = np.zeros(1, dtype=np.bool_)
    g = np.empty(drift.size)
    q = np.empty(drift.size)
    hist = np.zeros((5, 1))
    npts = np.zeros(1, np.int64)
    t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
    h1 = t1 / n_main if n_main > 0 else 0.0
    h2 = d / n_ramp if n_ramp > 0 else 0.0
    if n_main > 0:
        step_factors(law, lawp, 0.0, h1, TYPED_FALSE, drift, g, q)
    _start_piece(0, 0.0, known_tension_sample(law, lawp, 0.0, theta0, omega0), hist, npts, tens,
                 n_main == 0)
    for s in range(n_main + n_ramp):
        ramp = s >= n_main
        h = h2 if ramp else h1
        t = t1 + (s - n_main) * h2 if ramp else s * h1
        if ramp and s == n_main and n_main > 0:
            _start_piece(0, t1, hist[H_YQ, 0], hist, npts, tens, True)
        if ramp or law != LAW_EXPONENTIAL:  # only its drift factors are constant
            step_factors(law, lawp, t, h, ramp, drift, g, q)
        advance(x, u, tum, TYPED_ONE, h, drift, kick, g, q)
        tc = t1 + (s + 1 - n_main) * h2 if ramp else (s + 1) * h1
        _observe(0, tc, known_tension_sample(law, lawp, tc, x[0], u[0] - 1.0), hist, npts,
                 tens, ramp)
    v = u[0] - 1.0
    sn = math.sin(x[0])
    return 0.5 * v * v + 1.5 * sn * sn, x[0], v


@nb.njit(cache=True, nogil=True)
def planar_batch(theta0: np.ndarray, omega0: np.ndarray, c: np.ndarray, ratio: np.ndarray,
                  law: int, lawp0: np.ndarray, stop_ramp: float, step: float, ramp_min: int,
                  spin_energy: float, e_limit: float, margin: float, rtol: float,
                  atol: float, with_tension: bool, drift: np.ndarray, kick: np.ndarray,
                  energy: np.ndarray, e_end: np.ndarray, x2_end: np.ndarray,
                  tens: np.ndarray, rechecked: np.ndarray, failed: np.ndarray) -> int:
    """Every sample as its own one-cell row of :func:`fast_row`, the doubtful ones
    rechecked with the reference, plus (``with_tension``) the tension pass into ``tens``
    (columns ``T_*``); without it ``tens`` is NaN and ``e_end``/``x2_end`` come from the
    verdict. ``lawp0``: the law's parameters at any c~ and R (a shaped law's shape; the
    entries that depend on them are filled per sample by
    :data:`~tetherdyn.numerics.primitives.lawp_of`). Returns the function evaluations."""
    check_length_law(law)
    n = theta0.size
    evals = 0
    lawp = lawp0.copy()
    th = np.empty(1)
    e1, a1, b1 = np.empty(1), np.empty(1), np.empty(1)
    tum1, stop1 = np.zeros(1, np.bool_), np.zeros(1, np.bool_)
    sg1 = np.zeros(1, np.int64)
    one = np.empty((1, N_TENSION))
    for i in range(n):
        lawp_of(c[i], ratio[i], stop_ramp, lawp)
        t1 = lawp[P_RAMP_START]
        n_main = math.ceil(t1 / step) if t1 > 0.0 else 0
        n_ramp = _ramp_steps(stop_ramp, step, ramp_min)
        th[0] = theta0[i]
        evals += fast_row(th, omega0[i], law, lawp,
                                  (n_main, n_ramp, TYPED_ZERO, 0.0),
                                  spin_energy, (drift, kick), (e1, a1, b1, tum1, stop1, sg1))
        e = e1[0]
        if not stop1[0] and (abs(e - SEPARATRIX_ENERGY) < margin
                             or abs(e - e_limit) < margin):
            er, _, _, _, _, nf, ok = reference_cell(theta0[i], omega0[i], law, lawp,
                                                            0.0, rtol, atol)
            evals += nf
            e = er
            rechecked[i] = True
            failed[i] = failed[i] or not ok
        energy[i] = e
        if not with_tension:
            tens[i, :] = math.nan
            e_end[i], x2_end[i] = e, b1[0]
            continue
        _init_tension(one)
        ee, _, vv = _reel_tension(theta0[i], omega0[i], law, lawp, n_main, n_ramp, drift,
                                  kick, one)
        evals += (n_main + n_ramp) * kick.size
        for q in range(tens.shape[1]):  # not a slice copy: see numerics.spatial._dop853
            tens[i, q] = one[0, q]
        e_end[i] = e if rechecked[i] else ee
        x2_end[i] = vv
    return evals


#: Steps of :func:`_lockstep_steps` whose end states are kept before the tension pass runs
#: over them cell by cell (two (STEP_CHUNK + 1, cells) arrays, ~260 kB at 256 cells).
STEP_CHUNK = 64


@nb.njit(cache=True, nogil=True, fastmath=True)
def _lockstep_steps(x: np.ndarray, u: np.ndarray, law: int, lawp: np.ndarray,  # noqa: C901 (one compiled step loop)
                    n_steps: int, h: np.ndarray, t0: np.ndarray, ramp: bool, fixed: bool,
                    with_tension: bool, sub: int, drift: np.ndarray, kick: np.ndarray,
                    hist: np.ndarray, npts: np.ndarray, tens: np.ndarray) -> None:
    """``n_steps`` SRKN_6^b steps of every cell j at its own step h[j] from tau = t0[j],
    its own law parameters lawp[j]; ``fixed``: the drift factors do not depend on tau
    (exponential law at full rate), so they are computed once.

    With ``with_tension``, the states at the ends of ``STEP_CHUNK`` steps are kept, then
    :func:`_tension_pass` samples each cell's tension over them (``sub`` points a step)
    into ``tens``, ``hist`` and ``npts``: cell by cell, so that the law's parameters and the
    samples' history stay in registers."""
    n = x.size
    m = kick.size
    g = np.empty((m + 1, n))
    q = np.empty((m + 1, n))
    dd = np.empty((m + 1, n))
    kk = np.empty((m, n))
    rows = min(n_steps, STEP_CHUNK) + 1 if with_tension else 0
    xs, vs = np.empty((rows, n)), np.empty((rows, n))
    for j in range(n):
        for i in range(m + 1):
            dd[i, j] = drift[i] * h[j]
        for i in range(m):
            kk[i, j] = 1.5 * kick[i] * h[j]
    for s0 in range(0, n_steps, STEP_CHUNK):
        s1 = min(s0 + STEP_CHUNK, n_steps)
        if with_tension:
            for j in range(n):
                xs[0, j], vs[0, j] = x[j], u[j] - 1.0
        for s in range(s0, s1):
            if s == 0 or not fixed:
                for j in range(n):
                    t = t0[j] + s * h[j]
                    for i in range(m + 1):
                        g[i, j], q[i, j] = known_drift_factors(law, lawp[j], t, dd[i, j], ramp)
                        t += dd[i, j]
            for i in range(m):
                for j in range(n):
                    xj = x[j] + u[j] * q[i, j] - dd[i, j]
                    x[j] = xj
                    u[j] = u[j] * g[i, j] - kk[i, j] * fast_sin(2.0 * xj)
            for j in range(n):
                x[j] = x[j] + u[j] * q[m, j] - dd[m, j]
                u[j] *= g[m, j]
            if with_tension:
                for j in range(n):
                    xs[s - s0 + 1, j], vs[s - s0 + 1, j] = x[j], u[j] - 1.0
        if with_tension:
            for j in range(n):
                _tension_pass(j, law, lawp[j], s0, s1, sub, t0[j], h[j], xs, vs, hist, npts,
                              tens, T_RAMP if ramp else T_MAIN)


@nb.njit(cache=True, inline="always")
def _tension_pass(j: int, law: int, lp: np.ndarray, s0: int, s1: int, sub: int, t0: float,
                  hj: float, xs: np.ndarray, vs: np.ndarray, hist: np.ndarray,
                  npts: np.ndarray, tens: np.ndarray, piece: int) -> None:
    """Cell j's tension over steps s0 ... s1 - 1 (their start and end states in rows
    0 ... s1 - s0 of ``xs``, ``vs``): ``sub`` samples a step, its end included (``sub`` > 1:
    the states between by the cubic Hermite polynomials of x1 through (x1, x2) and of x2
    through (x2, x2') at both ends, error O(h^4)), each through :func:`_observe`'s rule
    into ``tens[j]`` (``piece``: the column of the least over this piece), the last samples
    in ``hist[:, j]``, their count in ``npts[j]`` (:func:`_observe`'s rule on registers)."""
    t_lo, t_lo_err = tens[j, T_MIN], tens[j, T_MIN_ERR]
    t_hi, t_hi_err = tens[j, T_MAX], tens[j, T_MAX_ERR]
    t_piece = tens[j, piece]
    tp, yp, tq, yq = hist[H_TP, j], hist[H_YP, j], hist[H_TQ, j], hist[H_YQ, j]
    yr = hist[H_YR, j]
    k = npts[j]
    xb, vb = xs[0, j], vs[0, j]
    fb = known_rhs(law, lp, t0 + s0 * hj, xb, vb)[1] if sub > 1 else 0.0
    for s in range(s0, s1):
        xa, va, fa = xb, vb, fb
        ta, tb = t0 + s * hj, t0 + (s + 1) * hj
        xb, vb = xs[s - s0 + 1, j], vs[s - s0 + 1, j]
        if sub > 1:
            fb = known_rhs(law, lp, tb, xb, vb)[1]
        for i in range(1, sub + 1):
            if i == sub:
                tc, xc, vc = tb, xb, vb
            else:
                w = i / sub
                w2, w3 = w * w, w * w * w
                h00, h10 = 2.0 * w3 - 3.0 * w2 + 1.0, w3 - 2.0 * w2 + w
                h01, h11 = -2.0 * w3 + 3.0 * w2, w3 - w2
                xc = h00 * xa + h10 * hj * va + h01 * xb + h11 * hj * vb
                vc = h00 * va + h10 * hj * fa + h01 * vb + h11 * hj * fb
                tc = ta + w * hj
            yc = known_tension_sample(law, lp, tc, xc, vc)
            lo, e_lo, hi, e_hi = _local_extremes(k, tp, yp, tq, yq, yr, tc, yc)
            if lo < t_lo:
                t_lo, t_lo_err = lo, e_lo
            if hi > t_hi:
                t_hi, t_hi_err = hi, e_hi
            t_piece = min(t_piece, lo)
            yr = yp
            tp, yp, tq, yq = tq, yq, tc, yc
            k += 1
    tens[j, T_MIN], tens[j, T_MIN_ERR] = t_lo, t_lo_err
    tens[j, T_MAX], tens[j, T_MAX_ERR] = t_hi, t_hi_err
    tens[j, piece] = t_piece
    hist[H_TP, j], hist[H_YP, j], hist[H_TQ, j], hist[H_YQ, j] = tp, yp, tq, yq
    hist[H_YR, j] = yr
    npts[j] = k


@nb.njit(cache=True, nogil=True)
def lockstep_block(theta0: np.ndarray, omega0: np.ndarray, c: np.ndarray,
                    ratio: np.ndarray, law: int, lawp0: np.ndarray, stop_ramp: float,
                    step: float, ramp_min: int, sub_main: int, sub_ramp: int, e_limit: float,
                    margin: float, rtol: float, atol: float, with_tension: bool,
                    drift: np.ndarray, kick: np.ndarray, energy: np.ndarray,
                    e_end: np.ndarray, x2_end: np.ndarray, tens: np.ndarray,
                    rechecked: np.ndarray, failed: np.ndarray) -> int:
    """A block of samples in lock-step (one fast_row-like row whose cells each carry their
    own c~, R and step), then the reference rechecks of :func:`planar_batch`. All cells
    take the same number of steps, ceil(max tau_1 / step) at full rate (each its own
    h = tau_1 / steps <= step) and :func:`ramp_steps` on the stop ramp (at least
    ``ramp_min``); sort a block by tau_1 so that few cells step finer than they need.
    The tension is sampled ``sub_main`` times a step at full rate and ``sub_ramp`` times
    on the ramp (:func:`_lockstep_steps`); ``tens`` (n, ``N_TENSION``) gets its extremes
    (NaN without ``with_tension``)."""
    check_length_law(law)  # the step loop evaluates the law unchecked
    n = theta0.size
    lawp = np.empty((n, lawp0.size))
    t1 = np.empty(n)
    for j in range(n):
        for k in range(lawp0.size):  # a loop: a row assignment compiles numba's shape
            lawp[j, k] = lawp0[k]    # check and its message (~1.6 s of a cold compile)
        lawp_of(c[j], ratio[j], stop_ramp, lawp[j])
        t1[j] = lawp[j, P_RAMP_START]
    t1_max = t1.max()
    n_main = math.ceil(t1_max / step) if t1_max > 0.0 else 0
    n_ramp = _ramp_steps(stop_ramp, step, ramp_min)
    x = theta0.copy()
    u = 1.0 + omega0
    hist = np.zeros((5, n))
    npts = np.zeros(n, np.int64)
    _init_tension(tens)
    for j in range(n):
        _start_piece(j, 0.0, known_tension_sample(law, lawp[j], 0.0, theta0[j], omega0[j]), hist,
                     npts, tens, n_main == 0)
    h = t1 / n_main if n_main > 0 else np.zeros(n)
    evals = 0
    if n_main > 0:
        _lockstep_steps(x, u, law, lawp, n_main, h, np.zeros(n), TYPED_FALSE,
                        law == LAW_EXPONENTIAL, with_tension, sub_main, drift, kick,
                        hist, npts, tens)
        evals += n * n_main * kick.size
    if n_ramp > 0:
        if with_tension and n_main > 0:
            for j in range(n):  # the kink at tau_1: the ramp is a piece of its own
                _start_piece(j, t1[j], hist[H_YQ, j], hist, npts, tens, True)
        h2 = np.full(n, stop_ramp / n_ramp)
        _lockstep_steps(x, u, law, lawp, n_ramp, h2, t1, TYPED_TRUE,
                        TYPED_FALSE, with_tension, sub_ramp, drift, kick, hist, npts,
                        tens)
        evals += n * n_ramp * kick.size
    for j in range(n):
        v = u[j] - 1.0
        sn = math.sin(x[j])
        e = 0.5 * v * v + 1.5 * sn * sn
        e_end[j], x2_end[j] = e, v
        if abs(e - SEPARATRIX_ENERGY) < margin or abs(e - e_limit) < margin:
            er, _, xr2, _, _, nf, ok = reference_cell(theta0[j], omega0[j], law,
                                                              lawp[j], 0.0, rtol, atol)
            evals += nf
            e, e_end[j], x2_end[j] = er, er, xr2
            rechecked[j] = True
            failed[j] = failed[j] or not ok
        energy[j] = e
        if not with_tension:
            tens[j, :] = math.nan
    return evals


@nb.njit(cache=True)
def _ramp_accel(ct: float, ell1: float, d: float, sig: float) -> float:
    """L~'' = c~ L~ (c~ s^2 + (pi / 2D) sin(pi sigma)) on an exponential law's stop ramp."""
    s = 0.5 * (1.0 + math.cos(math.pi * sig))
    big_s = 0.5 * sig + math.sin(math.pi * sig) / (2.0 * math.pi)
    return ell1 * math.exp(-ct * d * big_s) * ct * (
        ct * s * s + math.pi / (2.0 * d) * math.sin(math.pi * sig))


@nb.njit(cache=True, nogil=True)
def ramp_accel_max(c: np.ndarray, ratio: np.ndarray, stop_ramp: float, out: np.ndarray
                   ) -> None:
    """Largest L~'' over each sample's exponential stop ramp (D = ``stop_ramp`` > 0) into
    ``out``: the largest of 17 equally spaced sigma, then golden sections to 1e-5 in sigma
    around it (nondimensional; at a smooth maximum the value's error is of the order of
    (1e-5)^2 relative).

    Parameters
    ----------
    c, ratio
        Per sample c~ and R.
    stop_ramp
        D (nondimensional, > 0).
    out
        The maxima (nondimensional), filled.

    Returns
    -------
    None

    Examples
    --------
    >>> import numpy as np
    >>> out = np.empty(1)
    >>> ramp_accel_max(np.array([0.2]), np.array([10.0]), 1.0, out)
    >>> bool(0.1 * 0.2 * np.pi / 2 < out[0] < 0.2 * 0.2 * np.pi / 2)  # c~ L~ pi / 2D
    True
    """
    inv = (math.sqrt(5.0) - 1.0) / 2.0
    d = stop_ramp
    for i in range(c.size):
        ct = c[i]
        ell1 = math.exp(-ct * (math.log(ratio[i]) / ct - 0.5 * d))
        best, kb = -1.0, 0
        for k in range(17):
            v = _ramp_accel(ct, ell1, d, k / 16.0)
            if v > best:
                best, kb = v, k
        lo, hi = max(kb - 1, 0) / 16.0, min(kb + 1, 16) / 16.0
        a, b = hi - inv * (hi - lo), lo + inv * (hi - lo)
        fa, fb = _ramp_accel(ct, ell1, d, a), _ramp_accel(ct, ell1, d, b)
        while hi - lo > 1e-5:
            if fa > fb:
                hi, b, fb = b, a, fa
                a = hi - inv * (hi - lo)
                fa = _ramp_accel(ct, ell1, d, a)
            else:
                lo, a, fa = a, b, fb
                b = lo + inv * (hi - lo)
                fb = _ramp_accel(ct, ell1, d, b)
        out[i] = max(best, fa, fb)
