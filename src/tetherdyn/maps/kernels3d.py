"""Compiled 3-D batch kernel: the unit-vector dumbbell of :mod:`~tetherdyn.dynamics.spatial`,
per cell, and over listed cells in parallel (:func:`reference_cells`).

Pure numerics on plain floats and arrays (numba, ``cache=True``). Each cell is integrated by
an adaptive DOP853 (the tableau and step control of :mod:`tetherdyn.maps.kernels`' reference
integrator, with SciPy's error norm over the six components) on y = (e, e'), the tether's
unit vector in the Hill frame and its rate, with the right-hand side of
:func:`tetherdyn.core.spatial.rhs` (Baumgarte term included). The reel-in and the stop ramp are
integrated as separate smooth pieces. A cell that ends the reel-in with E3 >= 3/2 and has
not yet passed theta = +-pi/2 is held for up to ``hold``, stopping at the first passage.

The same step loop (:func:`_dop853`) also serves the 3-D dispersions
(:mod:`tetherdyn.mission.dispersion_spatial_kernels`): there it observes the tension and the
out-of-plane angle at interpolated points of every accepted step and carries the step from
one smooth piece to the next.

Passages of theta through +-pi/2 are sign changes of e_x between accepted steps (a double
crossing inside one step, at most ~0.1 time units, would be missed: with |theta'| < 10
such a step turns the tether by less than 1 rad, so a crossing and re-crossing inside it
needs a turning point right at the horizontal).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tetherdyn.core.spatial import unit_vector_accel

from . import _dop853_tableau as _dop
from .kernels import (
    E3_WEIGHT,
    ERR_EXPONENT,
    FIRST_STEP,
    MAX_FACTOR,
    MIN_FACTOR,
    MIN_STEP_REL,
    P_RAMP,
    P_RAMP_START,
    SAFETY,
    TYPED_FALSE,
    TYPED_HOLD,
    TYPED_ONE,
    TYPED_ZERO,
    _log_rate,
)
from .kernels3d_observe import (  # noqa: F401  (re-exported: the observer slots)
    NOBS,
    OBS_PMIN,
    OBS_TMIN,
    SUBSTEPS,
    _hermite,
    _neg_sin2_phi,
    _observe,
    _start_observing,
    _tension,
)

_A = np.ascontiguousarray(_dop.A)
_B = np.ascontiguousarray(_dop.B)
_C = np.ascontiguousarray(_dop.C)
_E3 = np.ascontiguousarray(_dop.E3)
_E5 = np.ascontiguousarray(_dop.E5)
#: State codes of a 3-D map cell (Dataset ``state``).
OSCILLATING, PROGRADE, RETROGRADE, UNDETERMINED = 0, 1, 2, 3
SEPARATRIX = 1.5
NDIM = 6
#: Early exit of a retrieval cell: while the tether only shortens (L~'/L~ = k <= 0),
#: dE3/dtau = -2 k (|e'|^2 + z.(e x e')) >= -2 k |e'| (|e'| - 1) >= 0 once |e'| >= 1, and
#: |e'|^2 = 2 (E3 - e_z^2/2 - (3/2)(1 - e_x^2)) >= 2 (E3 - 2) >= 1 once E3 >= 5/2: E3 then
#: never falls back below 5/2 > 3/2, and a cell whose passage has been seen is certainly
#: spinning. (The planar rule's 2 becomes 5/2: out-of-plane potential adds up to 1/2.)
SPIN_EXIT_ENERGY_3D = 2.5
#: Where :func:`_dop853` stops early (its ``stop``): never, at the first passage of theta
#: through +-pi/2, or at the first turn (sign change) of theta' (the sign-change criterion).
STOP_NEVER, STOP_PASSAGE, STOP_TURN = 0, 1, 2
#: The same, as numpy scalars (a call from another kernel then passes a plain int64, not a
#: literal that numba would compile the step loop once more for: lawcodes.TYPED_HOLD).
TYPED_STOP_NEVER, TYPED_STOP_PASSAGE, TYPED_STOP_TURN = TYPED_ZERO, TYPED_ONE, np.int64(2)


_unit_vector_accel = nb.njit(cache=True, inline="always")(unit_vector_accel)


@nb.njit(cache=True)
def _rhs(law: int, lawp: np.ndarray, t: float, y: np.ndarray, out: np.ndarray) -> None:
    ax, ay, az, lam = _unit_vector_accel(y[0], y[1], y[2], y[3], y[4], y[5],
                                         _log_rate(law, lawp, t))
    out[0], out[1], out[2] = y[3], y[4], y[5]
    out[3], out[4], out[5] = ax - lam * y[0], ay - lam * y[1], az - lam * y[2]


#: Stages of a DOP853 step (scipy's n_stages), the last one the FSAL evaluation at t + h.
N_STAGES = 12


@nb.njit(cache=True, inline="always")
def _dop853_step(law: int, lawp: np.ndarray, t: float, h: float, y: np.ndarray,
                 f: np.ndarray, K: np.ndarray, yt: np.ndarray, yn: np.ndarray, rtol: float,
                 atol: float) -> float:
    """One DOP853 step of size ``h`` from (t, ``y``) with ``f`` = rhs(t, y): the 8th-order
    state into ``yn``, the stages into ``K`` (``K[N_STAGES]`` = rhs(t + h, yn)); returns
    scipy's error norm (accept the step if < 1). N_STAGES evaluations."""
    ns = N_STAGES
    for i in range(NDIM):
        K[0, i] = f[i]
    for s in range(1, ns):
        for i in range(NDIM):
            acc = 0.0
            for r in range(s):
                acc += _A[s, r] * K[r, i]
            yt[i] = y[i] + h * acc
        _rhs(law, lawp, t + _C[s] * h, yt, K[s])
    for i in range(NDIM):
        acc = 0.0
        for r in range(ns):
            acc += _B[r] * K[r, i]
        yn[i] = y[i] + h * acc
    _rhs(law, lawp, t + h, yn, K[ns])
    e5 = 0.0
    e3 = 0.0
    for i in range(NDIM):
        sc = atol + rtol * max(abs(y[i]), abs(yn[i]))
        a5 = 0.0
        a3 = 0.0
        for r in range(ns + 1):
            a5 += _E5[r] * K[r, i]
            a3 += _E3[r] * K[r, i]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return h * e5 / math.sqrt((e5 + E3_WEIGHT * e3) * NDIM)


@nb.njit(cache=True)
def _dop853(law: int, lawp: np.ndarray, ell_hold: float, t0: float, t1: float,  # noqa: C901, PLR0915 (one compiled step loop)
            y: np.ndarray, rtol: float, atol: float, stop: int,
            exit_energy: float, passed: bool, track_t: bool, track_phi: bool,
            obs: np.ndarray, hs: np.ndarray) -> tuple[bool, int, bool, bool]:
    """Adaptive DOP853 from t0 to t1 on ``y`` (updated in place), optionally observed: the
    one step loop of the 3-D maps' cells (:func:`cell`, no tracking) and of the 3-D
    dispersions' samples (:mod:`tetherdyn.mission.dispersion_spatial_kernels`).

    Returns (passed: e_x changed sign at some accepted step, or ``passed`` on entry; nfev;
    ok; stopped early). With ``stop`` = :data:`STOP_PASSAGE` it returns at the first
    passage; with :data:`STOP_TURN` at the first accepted step in which theta' takes the
    other sign than at its start (theta' ~ z.(e x e'), the Hill-frame rate), checked at
    its end and at :data:`SUBSTEPS` - 1 Hermite points inside it (a turn and a turn back
    within 1/SUBSTEPS of a step is missed); otherwise it returns (stopped) at the first
    step with a passage seen and E3 > ``exit_energy``, where passages' directions are
    recorded (``hs[1]``) only if the last was prograde.

    With ``track_t`` / ``track_phi`` it feeds ``obs`` (:data:`NOBS` slots) with the tension
    (``ell_hold``: L~ of a LAW_HOLD piece) and -sin^2 phi at :data:`SUBSTEPS`
    Hermite-interpolated points of every accepted step (the steps are the same either way).
    ``hs[0]``: the first step (0: ``FIRST_STEP``), set on return to the next step the
    control proposes, so that a sample's next piece need not start again from a small step;
    ``hs[1]``, if there, is set at each passage to its direction (+1: theta increasing
    through +-pi/2, prograde; -1 retrograde).
    """
    ns = N_STAGES
    K = np.empty((ns + 1, NDIM))
    yt = np.empty(NDIM)
    yn = np.empty(NDIM)
    f = np.empty(NDIM)
    ys = np.empty(NDIM)
    nfev = 0
    if t1 <= t0:
        return passed, nfev, True, False
    observed = track_t or track_phi
    if observed:
        _start_observing(obs, law, lawp, ell_hold, t0, y, track_t, track_phi)
    t = t0
    h = min(hs[0] if hs[0] > 0.0 else FIRST_STEP, t1 - t0)
    _rhs(law, lawp, t, y, f)
    nfev += 1
    rejected = False
    while t < t1:
        if h < MIN_STEP_REL * max(1.0, abs(t)):
            return passed, nfev, False, False
        if t + h > t1:
            h = t1 - t
        err = _dop853_step(law, lawp, t, h, y, f, K, yt, yn, rtol, atol)
        nfev += ns
        if not err < 1.0:  # rejected (a NaN error too)
            h *= max(MIN_FACTOR, SAFETY * err ** ERR_EXPONENT)
            rejected = True
            continue
        factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** ERR_EXPONENT)
        if rejected:
            factor = min(1.0, factor)
        turned = False
        if stop == STOP_TURN:  # at the step's end and SUBSTEPS - 1 Hermite points inside
            w0 = y[0] * y[4] - y[1] * y[3]
            turned = w0 * (yn[0] * yn[4] - yn[1] * yn[3]) < 0.0
            for q in range(1, SUBSTEPS):
                if turned:
                    break
                _hermite(y, f, yn, K[ns], h, q / SUBSTEPS, ys)
                turned = w0 * (ys[0] * ys[4] - ys[1] * ys[3]) < 0.0
        if yn[0] * y[0] < 0.0:
            passed = True
            if hs.size > 1:  # theta increasing through +-pi/2: e_x falls at +pi/2 (e_y > 0)
                hs[1] = 1.0 if (yn[0] - y[0]) * (y[1] + yn[1]) < 0.0 else -1.0
        if observed:
            for q in range(1, SUBSTEPS + 1):
                s_ = q / SUBSTEPS
                if q == SUBSTEPS:
                    # element by element: numba 0.68 compiles a slice copy's shape-error
                    # message (string formatting) at ~3 s of CPU per cold process
                    for i in range(NDIM):
                        ys[i] = yn[i]
                else:
                    _hermite(y, f, yn, K[ns], h, s_, ys)
                if track_t:
                    _observe(obs, OBS_TMIN, t + s_ * h,
                             _tension(law, lawp, ell_hold, t + s_ * h, ys[:3], ys[3:]))
                if track_phi:
                    _observe(obs, OBS_PMIN, t + s_ * h, _neg_sin2_phi(ys[:3]))
        t += h
        for i in range(NDIM):
            y[i] = yn[i]
            f[i] = K[ns, i]
        h *= factor
        rejected = False
        hs[0] = h
        if stop == STOP_TURN:
            if turned:
                return passed, nfev, True, True
            continue
        # an early exit only once the last passage went prograde, where it is recorded
        # (a retrograde spin can still reverse out of the plane: kernels3d_fast)
        at_passage = stop == STOP_PASSAGE
        if passed and (at_passage or (_energy3(y) > exit_energy
                                      and (hs.size < 2 or hs[1] > 0.0))):
            return passed, nfev, True, not at_passage
    return passed, nfev, True, False


@nb.njit(cache=True)
def _energy3(y: np.ndarray) -> float:
    n = math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2])
    ex, ez = y[0] / n, y[2] / n
    w2 = y[3] * y[3] + y[4] * y[4] + y[5] * y[5]
    return 0.5 * w2 + 0.5 * ez * ez + 1.5 * (1.0 - ex * ex)


@nb.njit(cache=True)
def cell(theta0: float, omega0: float, phi0: float, dphi0: float, law: int,
         lawp: np.ndarray, hold: float, rtol: float, atol: float, exit_energy: float,
         turns: bool) -> tuple[float, int, bool, float, float, int, bool]:
    """One 3-D cell by adaptive DOP853: reel-in, then (only if E3 >= 3/2 without a passage
    yet) a hold of up to ``hold`` ended at the first passage; with ``turns`` (the
    sign-change criterion) every cell is held for ``hold``, and it oscillates if theta'
    changes sign in it (ended there), else spins the way theta' goes at the reel's end.

    During the reel-in a cell stops early, certainly spinning, at the first step with a
    passage seen, the last one prograde, and E3 > ``exit_energy``
    (:data:`SPIN_EXIT_ENERGY_3D` while the tether only shortens, inf otherwise): a
    retrograde spin can still turn prograde out of the plane, so it flies on. Its energy
    and theta' are then those at the stop, its direction that of the passage that decided
    it (the reel-in's last, else the hold's first). The
    reference of the 3-D maps (:mod:`tetherdyn.maps.spatial_engine`, in parallel through
    :func:`reference_cells`) and of the 3-D dispersions.

    Parameters
    ----------
    theta0, omega0, phi0, dphi0
        Start: in-plane angle (rad) and rate, out-of-plane angle (rad) and rate (rates
        d/dtau, nondimensional).
    law, lawp
        Law code and parameters (:func:`tetherdyn.maps.kernels.law_params`).
    hold
        Longest hold after the reel-in (nondimensional).
    rtol, atol
        DOP853 tolerances.
    exit_energy
        Early-exit energy (see above; inf with ``turns``).
    turns
        Classify by the sign-change criterion (above) instead of E3 and the passage.

    Returns
    -------
    tuple
        (E3 at the end of the reel-in or at the stop, state code, tumbled during the
        reel-in, phi (rad) and theta' there, function evaluations, success).

    Examples
    --------
    >>> import math
    >>> from tetherdyn.maps import kernels
    >>> from tetherdyn.maps.kernels3d import cell
    >>> lawp = kernels.law_params(kernels.LAW_EXPONENTIAL, 0.3, 10.0)
    >>> e, state, *_ = cell(0.2, 0.0, 0.01, 0.0, 0, lawp, 20 * math.pi, 1e-10, 1e-12, 2.5,
    ...                     False)
    >>> state, round(e, 4)  # near the lower equilibrium: oscillating
    (0, 0.0552)
    >>> cell(0.2, 0.0, 0.01, 0.0, 0, lawp, 40.0, 1e-10, 1e-12, math.inf, True)[1]
    0
    """
    y = np.empty(NDIM)
    cp, sp, ct, st = math.cos(phi0), math.sin(phi0), math.cos(theta0), math.sin(theta0)
    y[0], y[1], y[2] = cp * ct, cp * st, sp
    y[3] = -sp * ct * dphi0 - cp * st * omega0
    y[4] = -sp * st * dphi0 + cp * ct * omega0
    y[5] = cp * dphi0
    obs = np.empty(0)  # nothing observed
    hs = np.zeros(2)  # every piece starts from FIRST_STEP; hs[1]: the last passage's way
    t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
    no = TYPED_FALSE
    never = TYPED_STOP_NEVER
    tumbled, nfev, ok, stopped = _dop853(law, lawp, 0.0, 0.0, t1, y, rtol, atol, never,
                                         exit_energy, no, no, no, obs, hs)
    if d > 0.0 and ok and not stopped:
        hs[0] = 0.0
        tumbled, nf2, ok, stopped = _dop853(law, lawp, 0.0, t1, t1 + d, y, rtol, atol, never,
                                            exit_energy, tumbled, no, no, obs, hs)
        nfev += nf2
    e = _energy3(y)
    rho2 = y[0] * y[0] + y[1] * y[1]
    omega_end = (y[0] * y[4] - y[1] * y[3]) / rho2
    phi_end = math.atan2(y[2], math.sqrt(rho2))
    if turns:
        turned = False
        if hold > 0.0 and ok:
            hs[0] = 0.0
            _, nf2, ok, turned = _dop853(TYPED_HOLD, lawp, 0.0, t1 + d, t1 + d + hold, y, rtol,
                                         atol, TYPED_STOP_TURN, math.inf, tumbled, no, no,
                                         obs, hs)
            nfev += nf2
        state = OSCILLATING if turned else (PROGRADE if omega_end > 0.0 else RETROGRADE)
        return e, state, tumbled, phi_end, omega_end, nfev, ok
    if e < SEPARATRIX:
        return e, OSCILLATING, tumbled, phi_end, omega_end, nfev, ok
    passed = tumbled
    if not passed and hold > 0.0 and ok:
        hs[0] = 0.0
        passed, nf2, ok, _ = _dop853(TYPED_HOLD, lawp, 0.0, t1 + d, t1 + d + hold, y, rtol,
                                     atol, TYPED_STOP_PASSAGE, math.inf, no, no, no, obs,
                                     hs)
        nfev += nf2
    if not passed:
        return e, UNDETERMINED, tumbled, phi_end, omega_end, nfev, ok
    # the direction of the passage that decided the spin: the reel-in's last (or the one at
    # the early stop), else the hold's first; out of the plane theta' at the reel's end can
    # have the other sign (the fast pass and simulate record the same passage)
    return e, (PROGRADE if hs[1] > 0.0 else RETROGRADE), tumbled, phi_end, omega_end, \
        nfev, ok


@nb.njit(cache=True, parallel=True)
def reference_cells(theta0: np.ndarray, phi0: np.ndarray, group: np.ndarray, omega0: float,
                    phi_rate0: float, law: int, lawp: np.ndarray, hold: float, rtol: float,
                    atol: float, exit_energy: float, turns: bool, energy: np.ndarray,
                    state: np.ndarray, tumbled: np.ndarray, phi_end: np.ndarray,
                    nfev: np.ndarray, ok: np.ndarray) -> None:
    """The adaptive DOP853 :func:`cell` on each listed cell, in parallel (the reference pass
    of the 3-D maps, :mod:`tetherdyn.maps.spatial_engine`).

    Parameters
    ----------
    theta0, phi0
        Start angles (rad), shape (n,).
    group
        Row of ``lawp`` of each cell, shape (n,).
    omega0, phi_rate0, law, hold, rtol, atol, exit_energy, turns
        As :func:`cell`, shared.
    lawp
        Law parameters, one row per group.
    energy, state, tumbled, phi_end, nfev, ok
        Outputs, shape (n,): E3, state code, passage during the reel-in, phi (rad) at the
        end of the reel-in (or at the stop), evaluations, success.

    Examples
    --------
    >>> import math, numpy as np
    >>> from tetherdyn.maps import kernels
    >>> from tetherdyn.maps.kernels3d import reference_cells
    >>> lawp = np.array([kernels.law_params(0, 0.3, 10.0)])
    >>> out = [np.empty(1), np.empty(1, np.int8), np.empty(1, bool), np.empty(1),
    ...        np.empty(1, np.int64), np.empty(1, bool)]
    >>> reference_cells(np.array([0.2]), np.array([0.01]), np.zeros(1, np.int64), 0.0,
    ...                 0.0, 0, lawp, 20 * math.pi, 1e-10, 1e-12, 2.5, False, *out)
    >>> out[1].tolist(), round(float(out[0][0]), 4)
    ([0], 0.0552)
    """
    for k in nb.prange(theta0.size):
        e, s, tb, pe, _, nf, good = cell(theta0[k], omega0, phi0[k], phi_rate0, law,
                                         lawp[group[k]], hold, rtol, atol, exit_energy,
                                         turns)
        energy[k], state[k], tumbled[k], phi_end[k], nfev[k], ok[k] = e, s, tb, pe, nf, good
