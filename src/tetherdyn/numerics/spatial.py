"""The compiled 3-D kernels (numba, ``cache=True``): the unit-vector dumbbell of
:mod:`~tetherdyn.dynamics.spatial` by adaptive DOP853, per cell (the 3-D maps' reference)
and per dispersion sample (observed), and the 3-D maps' fast pass, a splitting on the
sphere in lock-step over cells.

Pure numerics on plain floats and arrays. The Python layers are
:mod:`tetherdyn.maps.spatial_engine` (the maps) and :mod:`tetherdyn.mission.dispersion_spatial`
(the dispersions); the law codes, the DOP853 tableau and the fast sine are
:mod:`tetherdyn.numerics.primitives`'.

The reference cell
------------------
Each cell (:func:`cell`, over listed cells :func:`reference_cells`) is integrated
by an adaptive DOP853 (the tableau and step control of the planar reference, with SciPy's
error norm over the six components) on y = (e, e'), the tether's unit vector in the Hill
frame and its rate, with the right-hand side of :func:`tetherdyn.core.spatial.rhs`
(Baumgarte term included). The reel-in and the stop ramp are integrated as separate smooth
pieces. A cell that ends the reel-in with E3 >= 3/2 and has
not yet passed theta = +-pi/2 is held for up to ``hold``, stopping at the first passage.

The same step loop (:func:`_dop853`) also serves the 3-D dispersions (:func:`spatial_batch`):
there it observes the tension and the out-of-plane angle at interpolated points of every
accepted step and carries the step from one smooth piece to the next.

Passages of theta through +-pi/2 are sign changes of e_x between accepted steps (a double
crossing inside one step, at most ~0.1 time units, would be missed: with |theta'| < 10
such a step turns the tether by less than 1 rad, so a crossing and re-crossing inside it
needs a turning point right at the horizontal).

The fast pass: why a splitting, and which
-----------------------------------------
In the inertial (non-rotating) frame of the centre of mass the tether's unit vector e,
with v = de/dtau, obeys (the Hill-frame equation of :mod:`tetherdyn.dynamics.spatial` with the
Coriolis and centrifugal terms moved into the frame)

    e'' = 3 (r.e) r - 2 (L~'/L~) e' - lambda e,    r(tau) = (cos tau, sin tau, 0),

r the local vertical, lambda the constraint multiplier (|e| = 1). It splits into two flows
that are exact and stay on the sphere:

- drift A: e'' = -2 (L~'/L~) e' - lambda e. The angular momentum L~^2 e x e' is constant,
  so e turns on a fixed great circle and |e'| scales as (L0/L1)^2: with the planar
  kernel's factors (g, q) of :func:`tetherdyn.numerics.primitives.drift_factors`, the angle
  turned is alpha = |e'| q and e -> e cos alpha + (e'/|e'|) sin alpha,
  e' -> g (-e |e'| sin alpha + e' cos alpha); tau advances by the substep;
- kick B: e' += 3 (r.e) (r - (r.e) e) h at fixed e and tau (the tangential part of the
  gravity gradient).

With tau carried as a coordinate, the kinetic energy is quadratic in the momenta and the
potential depends on (e, tau) only, so [B, [B, [B, A]]] = 0 still holds and Blanes &
Moan's fourth-order Runge-Kutta-Nystrom splitting SRKN_6^b of the planar map
(:func:`tetherdyn.numerics.planar.blanes_moan_srkn6b`: seven kicks, six drifts a step) keeps
its order. It is conformally symplectic, keeps |e| = 1 and e.e' = 0 to rounding (no
constraint drift, no Baumgarte term), and at phi = 0 it *is* the planar method: the
drift turns the inertial angle theta + tau by u q with u = 1 + theta' scaled by g, the
kick changes u by -(3/2) sin 2 theta h. So the planar step 0.2 and its measured errors
carry over (tests/maps/test_map3d_fast.py measures the 3-D ones). A fixed-step Runge-Kutta
method would need its own constraint stabilisation and drifts in energy secularly over a
hold.

Passages of theta through +-pi/2 are sign changes of e_x = r.e, which every kick
computes: about every 0.05 in tau. A spinning cell's direction (prograde or retrograde)
is that of the passage that decided it: the last one before an early exit or the end of
the reel-in, or the hold's first one (+1 where theta passes +-pi/2 increasing). Out of the
plane theta' itself can change sign between passages (the tether swinging over the orbit
normal), so its sign at the stop is not the spin's direction, and a first passage can go
the other way from the spin that follows (measured: one retrograde passage, then 41
prograde): an early exit waits for two passages in a row the same way (in two steps),
and only a prograde spin exits early. A retrograde one loses energy while the tether
shortens, and out of the plane it can then turn prograde with E3 well above the exit
energy (measured at phi0 = 0.05 on 40 x 30 maps: two or three retrograde passages, then
3 to 60 prograde ones, E3 up to 92 at the end; 8 of 1025 spins at R = 5 and 11 of 1137
at R = 10 were labelled retrograde so), so it flies to the end of the reel-in
(retrograde spins are a few per cent of a map: 6-7 % more kicks). Early exits are only
the exact ones. During a reel-in that only shortens (L~'/L~ = k <= 0), a prograde cell
whose passages have been seen stops, certainly spinning, once
E3 > :func:`exit_energy`: with w = |e'|,
dE3/dtau = -2 k (w^2 + z.(e x e')) >= 2 |k| (w^2 - w) >= -|k| / 2, so over the rest of the
reel-in E3 falls by at most (1/2) int |k| dtau = (1/2) ln(L~ / L~_f), and not at all once
E3 >= 5/2 (then w >= 1: :data:`SPIN_EXIT_ENERGY_3D`); E3 thus stays
>= 3/2 to the end. In the hold, a cell stops at its first passage.

The 3-D dispersions
-------------------
The kernel of the 3-D dispersion engine (:mod:`tetherdyn.mission.dispersion_spatial`),
:func:`spatial_batch`: a batch of samples through the unit-vector dumbbell, the least tension
and max |phi| observed. Each sample is integrated by the adaptive DOP853 loop of the 3-D maps
(:func:`_dop853`, observing) through its reel-in (the stop ramp as a second smooth piece),
then held, the step carried from piece to piece. Within every accepted step the state is
interpolated by the quintic Hermite polynomial of the tether's unit vector e through e, e',
e'' at both ends (error O(h^6)) and sampled at :data:`SUBSTEPS` points; there the tension
T / (m_bar Omega^2 L_i) = L~ lambda - L~'' (:func:`tetherdyn.core.spatial.tension3`, model
notes section 9) and -sin^2 phi = -e_z^2 are taken, each local minimum refined by the
parabola through it and its two neighbours (error O((h / SUBSTEPS)^3)).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tetherdyn.core.model import (
    OSCILLATING,
    SEPARATRIX_ENERGY,
    SPINNING_PROGRADE,
    SPINNING_RETROGRADE,
)
from tetherdyn.core.spatial import unit_vector_accel

from .planar import CHECK_INTERVAL, step_factors
from .primitives import (
    FIRST_STEP,
    LAW_EXPONENTIAL,
    LAW_HOLD,
    MIN_STEP_REL,
    N_STAGES,
    P_RAMP,
    P_RAMP_START,
    TABLEAU,
    TYPED_FALSE,
    TYPED_HOLD,
    TYPED_ONE,
    TYPED_ZERO,
    check_law_code,
    dop853_error,
    dop853_growth,
    dop853_shrink,
    dop853_solution,
    dop853_stage,
    fast_sincos,
    known_length_accel,
    known_log_rate,
    lawp_of,
    length,
    parabola_min,
)

_unit_vector_accel = nb.njit(cache=True, inline="always")(unit_vector_accel)


# ---- what the DOP853 loop observes for the dispersions ------------------------------

#: Interpolated samples per accepted step (the step's end included) of the observed
#: quantities of :func:`_dop853` (the 3-D dispersions' tension and out-of-plane angle): the
#: Hermite polynomial's error is O(h^6), the parabola's O((h/8)^3); at 4 the tension's worst
#: error was 8 times larger (6e-4 of 3/R), at 8 it is below 1e-4 (measured, the 3-D
#: dispersion engine's RTOL_FAST).
SUBSTEPS = 8
#: Slots of the observer array ``obs`` of :func:`_dop853`: least tension so far and the
#: last two tension samples (t, value), then the same for -sin^2 phi.
OBS_TMIN, _TPT, _TPV, _TQT, _TQV, OBS_PMIN, _PPT, _PPV, _PQT, _PQV = range(10)
NOBS = 10


@nb.njit(cache=True, inline="always")
def _tension(law: int, lawp: np.ndarray, ell_hold: float, t: float, e: np.ndarray,
             w: np.ndarray) -> float:
    """T / (m_bar Omega^2 L_i) = L~ lambda - L~'' at tau = t for e, e'
    (:func:`tetherdyn.core.spatial.tension3`; ``law`` LAW_HOLD: L~ = ell_hold)."""
    if law == LAW_HOLD:
        ell, acc, k = ell_hold, 0.0, 0.0
    else:
        ell, acc = known_length_accel(law, lawp, t)
        k = known_log_rate(law, lawp, t)
    lam = _unit_vector_accel(e[0], e[1], e[2], w[0], w[1], w[2], k)[3]
    return ell * lam - acc


@nb.njit(cache=True, inline="always")
def _observe(obs: np.ndarray, slot: int, t: float, v: float) -> None:
    """A new sample (t, v) of an observed quantity: keep its least value, refined by the
    parabola through the last three samples."""
    lo = min(obs[slot], v)
    if math.isfinite(obs[slot + 2]):
        lo = min(lo, parabola_min(obs[slot + 1], obs[slot + 2], obs[slot + 3],
                                  obs[slot + 4], t, v))
    obs[slot] = lo
    obs[slot + 1], obs[slot + 2] = obs[slot + 3], obs[slot + 4]
    obs[slot + 3], obs[slot + 4] = t, v


@nb.njit(cache=True, inline="always")
def _neg_sin2_phi(e: np.ndarray) -> float:
    """-sin^2 phi = -e_z^2 / |e|^2: its least value gives max |phi| (|phi| <= pi/2), and
    unlike |phi| it has no kink at phi = 0 (and needs no atan2)."""
    return -e[2] * e[2] / (e[0] * e[0] + e[1] * e[1] + e[2] * e[2])


@nb.njit(cache=True)
def _start_observing(obs: np.ndarray, law: int, lawp: np.ndarray, ell_hold: float,
                     t: float, y: np.ndarray, track_t: bool, track_phi: bool) -> None:
    """Begin a smooth piece: its first sample, no left neighbour (the tension jumps
    between pieces, so no parabola spans two)."""
    if track_t:
        v = _tension(law, lawp, ell_hold, t, y[:3], y[3:])
        obs[OBS_TMIN] = min(obs[OBS_TMIN], v)
        obs[_TPT], obs[_TPV], obs[_TQT], obs[_TQV] = -math.inf, math.inf, t, v
    if track_phi:
        v = _neg_sin2_phi(y[:3])
        obs[OBS_PMIN] = min(obs[OBS_PMIN], v)
        obs[_PPT], obs[_PPV], obs[_PQT], obs[_PQV] = -math.inf, math.inf, t, v


@nb.njit(cache=True, inline="always")
def _hermite(y0: np.ndarray, f0: np.ndarray, y1: np.ndarray, f1: np.ndarray, h: float,
             s: float, out: np.ndarray) -> None:
    """(e, e') at t0 + s h from the quintic Hermite polynomial of e through (e, e', e'')
    at both ends of a step (y = (e, e'), f = y')."""
    s2, s3 = s * s, s * s * s
    s4, s5 = s3 * s, s3 * s2
    h0, h1 = 1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5, s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5
    h2 = 0.5 * (s2 - 3.0 * s3 + 3.0 * s4 - s5)
    h3, h4 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5, -4.0 * s3 + 7.0 * s4 - 3.0 * s5
    h5 = 0.5 * (s3 - 2.0 * s4 + s5)
    d0, d1 = -30.0 * s2 + 60.0 * s3 - 30.0 * s4, 1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4
    d2 = 0.5 * (2.0 * s - 9.0 * s2 + 12.0 * s3 - 5.0 * s4)
    d3, d4 = 30.0 * s2 - 60.0 * s3 + 30.0 * s4, -12.0 * s2 + 28.0 * s3 - 15.0 * s4
    d5 = 0.5 * (3.0 * s2 - 8.0 * s3 + 5.0 * s4)
    for i in range(3):
        p0, v0, a0 = y0[i], y0[3 + i], f0[3 + i]
        p1, v1, a1 = y1[i], y1[3 + i], f1[3 + i]
        out[i] = h0 * p0 + h1 * h * v0 + h2 * h * h * a0 + h3 * p1 + h4 * h * v1 \
            + h5 * h * h * a1
        out[3 + i] = (d0 * p0 + d3 * p1) / h + d1 * v0 + d4 * v1 + (d2 * a0 + d5 * a1) * h


# ---- the 3-D cell: adaptive DOP853 on the unit vector --------------------------------

#: The DOP853 nodes (the tableau and its step rules: :mod:`.primitives`).
_C = TABLEAU[2]
#: The state code of a 3-D map cell that no verdict reached (Dataset ``state``; the others
#: are the planar ones, :data:`tetherdyn.core.model.OSCILLATING` and the spins).
UNDETERMINED = 3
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
#: literal that numba would compile the step loop once more for: primitives.TYPED_HOLD).
TYPED_STOP_NEVER, TYPED_STOP_PASSAGE, TYPED_STOP_TURN = TYPED_ZERO, TYPED_ONE, np.int64(2)


_unit_vector_accel = nb.njit(cache=True, inline="always")(unit_vector_accel)


@nb.njit(cache=True)
def _rhs(law: int, lawp: np.ndarray, t: float, y: np.ndarray, out: np.ndarray) -> None:
    ax, ay, az, lam = _unit_vector_accel(y[0], y[1], y[2], y[3], y[4], y[5],
                                         known_log_rate(law, lawp, t))
    out[0], out[1], out[2] = y[3], y[4], y[5]
    out[3], out[4], out[5] = ax - lam * y[0], ay - lam * y[1], az - lam * y[2]


@nb.njit(cache=True, inline="always")
def _dop853_step(law: int, lawp: np.ndarray, t: float, h: float, y: np.ndarray,
                 f: np.ndarray, K: np.ndarray, yt: np.ndarray, yn: np.ndarray, rtol: float,
                 atol: float) -> float:
    """One DOP853 step of size ``h`` from (t, ``y``) with ``f`` = rhs(t, y): the 8th-order
    state into ``yn``, the stages into ``K`` (``K[N_STAGES]`` = rhs(t + h, yn)); returns
    scipy's error norm (accept the step if < 1). N_STAGES evaluations."""
    for i in range(NDIM):
        K[0, i] = f[i]
    for s in range(1, N_STAGES):
        dop853_stage(s, h, y, K, yt)
        _rhs(law, lawp, t + _C[s] * h, yt, K[s])
    dop853_solution(h, y, K, yn)
    _rhs(law, lawp, t + h, yn, K[N_STAGES])
    return dop853_error(K, h, y, yn, rtol, atol)


@nb.njit(cache=True)
def _dop853(law: int, lawp: np.ndarray, ell_hold: float, t0: float, t1: float,  # noqa: C901, PLR0915 (one compiled step loop)
            y: np.ndarray, rtol: float, atol: float, stop: int,
            exit_energy: float, passed: bool, track_t: bool, track_phi: bool,
            obs: np.ndarray, hs: np.ndarray) -> tuple[bool, int, bool, bool]:
    """Adaptive DOP853 from t0 to t1 on ``y`` (updated in place), optionally observed: the
    one step loop of the 3-D maps' cells (:func:`cell`, no tracking) and of the 3-D
    dispersions' samples (:func:`spatial_batch`).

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
    control proposes (after a last step cut short to land on t1, the step it was cut
    from), so that a sample's next piece need not start again from a small step;
    ``hs[1]``, if there, is set at each passage to its direction (+1: theta increasing
    through +-pi/2, prograde; -1 retrograde).
    """
    check_law_code(law)  # the loops below evaluate the law unchecked
    ns = N_STAGES
    K = np.empty((ns + 1, NDIM))
    yt = np.empty(NDIM)
    yn = np.empty(NDIM)
    f = np.empty(NDIM)
    ys = np.empty(NDIM)
    nfev = 0
    if t1 - t0 < MIN_STEP_REL * max(1.0, abs(t0)):  # empty, or a sliver below any step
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
        h_full = h
        if t + h > t1:
            h = t1 - t  # the last step: accepted, it ends the piece
        err = _dop853_step(law, lawp, t, h, y, f, K, yt, yn, rtol, atol)
        nfev += ns
        if not err < 1.0:  # rejected (a NaN error too)
            h *= dop853_shrink(err)
            rejected = True
            continue
        factor = dop853_growth(err, rejected)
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
        # after a last step cut short to land on t1, the proposal is the step it was cut
        # from: a sliver's growth would be the next piece's first step (below the least)
        h = max(h * factor, h_full) if t >= t1 else h * factor
        rejected = False
        hs[0] = h
        if stop == STOP_TURN:
            if turned:
                return passed, nfev, True, True
            continue
        # an early exit only once the last passage went prograde, where it is recorded
        # (a retrograde spin can still reverse out of the plane: the fast pass below)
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
    reference of the 3-D maps (:mod:`tetherdyn.maps.spatial_engine`, through
    :func:`reference_cells` on a pool of threads) and of the 3-D dispersions.

    Parameters
    ----------
    theta0, omega0, phi0, dphi0
        Start: in-plane angle (rad) and rate, out-of-plane angle (rad) and rate (rates
        d/dtau, nondimensional).
    law, lawp
        Law code and parameters (:func:`tetherdyn.maps.primitives.law_params`).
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
    >>> from tetherdyn.numerics import planar, primitives
    >>> lawp = primitives.law_params(primitives.LAW_EXPONENTIAL, 0.3, 10.0)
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
        spin = SPINNING_PROGRADE if omega_end > 0.0 else SPINNING_RETROGRADE
        state = OSCILLATING if turned else spin
        return e, state, tumbled, phi_end, omega_end, nfev, ok
    if e < SEPARATRIX_ENERGY:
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
    spin = SPINNING_PROGRADE if hs[1] > 0.0 else SPINNING_RETROGRADE
    return e, spin, tumbled, phi_end, omega_end, nfev, ok


@nb.njit(cache=True, nogil=True)
def reference_cells(theta0: np.ndarray, phi0: np.ndarray, group: np.ndarray, omega0: float,
                    phi_rate0: float, law: int, lawp: np.ndarray, hold: float, rtol: float,
                    atol: float, exit_energy: float, turns: bool, energy: np.ndarray,
                    state: np.ndarray, tumbled: np.ndarray, phi_end: np.ndarray,
                    nfev: np.ndarray, ok: np.ndarray) -> None:
    """The adaptive DOP853 :func:`cell` on each listed cell (the reference pass of the 3-D
    maps, :mod:`tetherdyn.maps.spatial_engine`, which runs shares of the cells on a pool of
    threads: this kernel releases the GIL).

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
    >>> from tetherdyn.numerics import planar, primitives
    >>> lawp = np.array([primitives.law_params(0, 0.3, 10.0)])
    >>> out = [np.empty(1), np.empty(1, np.int8), np.empty(1, bool), np.empty(1),
    ...        np.empty(1, np.int64), np.empty(1, bool)]
    >>> reference_cells(np.array([0.2]), np.array([0.01]), np.zeros(1, np.int64), 0.0,
    ...                 0.0, 0, lawp, 20 * math.pi, 1e-10, 1e-12, 2.5, False, *out)
    >>> out[1].tolist(), round(float(out[0][0]), 4)
    ([0], 0.0552)
    """
    for k in range(theta0.size):
        e, s, tb, pe, _, nf, good = cell(theta0[k], omega0, phi0[k], phi_rate0, law,
                                         lawp[group[k]], hold, rtol, atol, exit_energy,
                                         turns)
        energy[k], state[k], tumbled[k], phi_end[k], nfev[k], ok[k] = e, s, tb, pe, nf, good


# ---- the fast pass: SRKN splitting on the sphere, in lock-step ----------------------

#: Below this |e'| the drift's direction e'/|e'| is undefined; the drift is then e += e' q.
TINY_RATE = 1e-150
#: Added to a spinning cell's state while the hold waits for a passage (a mark, larger than
#: every state code); taken off again when one is seen.
PENDING_MARK = 16
#: The sign-change criterion's doubt, on q = rho^2 theta' / (rho |e'|) in [-1, 1] (the sine
#: of the angle between the in-plane projection of e and that of its Hill-frame rate, by
#: the whole rate: +-1 for a spin in the plane, 0 at a turn): a cell whose q (signed by
#: the reel's end) fell below this at a hold step's end without a turn may have turned
#: between two ends. Out of the plane theta' dips below 0 for ~0.04 time units while the
#: tether swings through the plane (R = 3, phi0 = 30 deg: |q| ~ 0.02 at the step ends
#: around it), or turns twice within ~0.07 as it passes within 0.15 of the orbit normal
#: (phi0 = 60 deg: theta' -0.9, +205, -0.9; |q| <= 0.12 there). Those cells are rechecked
#: (halvings, then the reference). The bound is for hold steps of :data:`TURN_DOUBT_STEP`
#: and scales with the step (q near a dip grows about linearly with the distance to it),
#: so that a finer pass can clear a doubt.
TURN_DOUBT = 0.25
TURN_DOUBT_STEP = 0.2
#: A turn seen with |q| below this just after it may be the fast pass's error on a dip
#: that stays above 0: rechecked too.
TURN_MARGIN = 0.01


@nb.njit(cache=True)
def exit_energy(length: float, length_final: float, margin: float) -> float:
    """E3 above which a cell that has passed theta = +-pi/2 at tether length ``length`` (of a
    reel-in that only shortens to ``length_final``) is certainly spinning at the end:
    3/2 + min(1, ln(length / length_final) / 2) + ``margin`` (module docstring).

    Parameters
    ----------
    length, length_final
        Tether length now and at the end of the reel-in (L~, > 0).
    margin
        Covers the fast pass's error of E3 (inf: no early exit).

    Returns
    -------
    float
        The exit energy.

    Examples
    --------
    >>> exit_energy(1.0, 0.1, 0.0), round(exit_energy(0.2, 0.1, 0.0), 6)
    (2.5, 1.846574)
    """
    return 1.5 + min(1.0, 0.5 * math.log(length / length_final)) + margin


@nb.njit(cache=True, fastmath=True)
def _substeps(e: np.ndarray, v: np.ndarray, sx: np.ndarray, passed: np.ndarray,
              pdir: np.ndarray, seen: np.ndarray, n: int, t: float, h: float,
              drift: np.ndarray, kick: np.ndarray, g: np.ndarray, q: np.ndarray) -> None:
    """One SRKN step of length h from tau = t for the first n cells (columns of e, v).

    ``sx`` holds e_x at the last kick; ``passed`` is set where it changes sign, and
    ``pdir`` to the direction of that passage of theta through +-pi/2 (+1 prograde: theta
    increasing through it, -1 retrograde): the sign of theta' at the kick that sees it.
    Not where e lies then: a fast spin (theta' ~ 40 at E3 ~ 700) turns by more than pi/2
    between kicks, and the rule "prograde when the new e_x and e_y have opposite signs"
    read such passages backwards. The sign of theta' is that of z.(e x e') - rho^2 (e'
    the inertial rate; e' - z x e the Hill frame's); within a drift z.(e x e') is
    constant up to the factor g > 0, so
    the sign at the kick is the one at the crossing unless theta' passed zero in
    between (a turning point within one drift of the horizontal). The splitting's
    backward drifts need no special case: e' is the forward motion's rate there too. A
    step counts once (``seen``, scratch: the last direction seen in it): ``pdir`` is +-2
    when this step's passage and the previous one's went the same way (the direction
    confirmed), +-1 after a first passage or a reversal.
    """
    m = kick.size
    tk = t
    for j in range(n):
        seen[j] = 0
    for i in range(m + 1):
        if i > 0:  # drift i (drift[0] = 0: the step starts with a kick)
            gi, qi = g[i], q[i]
            for j in range(n):
                ex, ey, ez = e[0, j], e[1, j], e[2, j]
                vx, vy, vz = v[0, j], v[1, j], v[2, j]
                w = math.sqrt(vx * vx + vy * vy + vz * vz)
                a = w * qi
                sa, ca = fast_sincos(a)
                f = sa / w if w > TINY_RATE else qi
                e[0, j], e[1, j], e[2, j] = ex * ca + vx * f, ey * ca + vy * f, ez * ca + vz * f
                ws = w * sa
                v[0, j] = gi * (vx * ca - ex * ws)
                v[1, j] = gi * (vy * ca - ey * ws)
                v[2, j] = gi * (vz * ca - ez * ws)
            tk += drift[i] * h
        if i < m:  # kick i at tau = tk
            rx, ry = math.cos(tk), math.sin(tk)
            kk = 3.0 * kick[i] * h
            for j in range(n):
                s = rx * e[0, j] + ry * e[1, j]
                if s * sx[j] < 0.0:
                    passed[j] = True
                    # the sign of theta' = (z.(e x e') - rho^2) / rho^2 here (not where e
                    # lies: a fast spin turns by more than pi/2 between kicks)
                    ex, ey = e[0, j], e[1, j]
                    seen[j] = 1 if ex * v[1, j] - ey * v[0, j] > ex * ex + ey * ey else -1
                sx[j] = s
                ks = kk * s
                v[0, j] += ks * (rx - s * e[0, j])
                v[1, j] += ks * (ry - s * e[1, j])
                v[2, j] -= ks * s * e[2, j]
    for j in range(n):
        d = seen[j]
        if d != 0:
            pdir[j] = 2 * d if pdir[j] * d > 0 else d


@nb.njit(cache=True)
def _hill_state(e: np.ndarray, v: np.ndarray, j: int, t: float) -> tuple[float, float, float]:
    """(E3, theta', phi) of column j at tau = t, in the Hill frame."""
    ex, ey, ez = e[0, j], e[1, j], e[2, j]
    ux, uy, uz = v[0, j] + ey, v[1, j] - ex, v[2, j]   # e' relative to the Hill frame
    s = math.cos(t) * ex + math.sin(t) * ey
    e3 = 0.5 * (ux * ux + uy * uy + uz * uz) + 0.5 * ez * ez + 1.5 * (1.0 - s * s)
    rho2 = ex * ex + ey * ey
    return e3, (ex * uy - ey * ux) / rho2, math.atan2(ez, math.sqrt(rho2))


@nb.njit(cache=True)
def _turn_doubt(hold: float, n_hold: int) -> float:
    """The doubt bound on |q| for hold steps of hold / n_hold (:data:`TURN_DOUBT`)."""
    return TURN_DOUBT * (hold / max(n_hold, 1)) / TURN_DOUBT_STEP


@nb.njit(cache=True)
def _turn_ratio(e: np.ndarray, v: np.ndarray, j: int) -> float:
    """q of column j (:data:`TURN_DOUBT`): z.(e x u) / (rho |u|), u = e' in the Hill frame,
    rho the in-plane projection's length (0 where either vanishes); theta' has its sign."""
    ex, ey = e[0, j], e[1, j]
    ux, uy, uz = v[0, j] + ey, v[1, j] - ex, v[2, j]
    den = math.sqrt((ex * ex + ey * ey) * (ux * ux + uy * uy + uz * uz))
    return (ex * uy - ey * ux) / den if den > 0.0 else 0.0


@nb.njit(cache=True)
def _keep(e: np.ndarray, v: np.ndarray, sx: np.ndarray, passed: np.ndarray,
          pdir: np.ndarray, idx: np.ndarray, j: int, k: int) -> None:
    """Move column j to column k (compaction of the active cells)."""
    for r in range(3):
        e[r, k], v[r, k] = e[r, j], v[r, j]
    sx[k], passed[k], pdir[k], idx[k] = sx[j], passed[j], pdir[j], idx[j]


@nb.njit(cache=True, inline="always")
def _spin_code(direction: int) -> int:
    """The state code of a spin whose deciding passage had ``direction`` (+1 or -1)."""
    return SPINNING_PROGRADE if direction > 0 else SPINNING_RETROGRADE


@nb.njit(cache=True, nogil=True)
def fast_group(theta0: np.ndarray, phi0: np.ndarray, omega0: float, phi_rate0: float,  # noqa: C901, PLR0915 (one compiled step loop)
               law: int, lawp: np.ndarray, n_main: int, n_ramp: int, hold: float,
               n_hold: int, exit_margin: float, turns: bool, drift: np.ndarray,
               kick: np.ndarray, energy: np.ndarray, state: np.ndarray,
               tumbled: np.ndarray, phi_end: np.ndarray, stopped: np.ndarray,
               held: np.ndarray) -> int:
    """Advance one group of cells sharing a law (one map row) in lock-step.

    Reel-in in ``n_main`` equal steps to the ramp start, ``n_ramp`` steps over the stop
    ramp, then, for cells with E3 >= 3/2 and no passage yet, a hold of ``hold`` in
    ``n_hold`` steps ended at each cell's first passage. With ``turns`` (the sign-change
    criterion) every cell is held, and one whose theta' changes sign between two steps'
    ends oscillates (it leaves the hold there); the others spin the way theta' went at
    the reel's end (the same way all through the hold).

    Parameters
    ----------
    theta0, phi0
        Start angles of the cells (rad), shape (n,).
    omega0, phi_rate0
        Start rates d theta / d tau and d phi / d tau, shared.
    law, lawp
        Law code and parameters (:func:`tetherdyn.maps.primitives.law_params`).
    n_main, n_ramp
        Steps at the full rate and over the stop ramp (the step is their span over this).
    hold, n_hold
        Hold duration (nondimensional) and its steps (0: no hold).
    exit_margin
        The margin of :func:`exit_energy` (inf where the tether may lengthen, and with
        ``turns``: no early exit).
    turns
        Classify by the sign-change criterion (above).
    drift, kick
        Splitting coefficients (:func:`tetherdyn.numerics.planar.blanes_moan_srkn6b`).
    energy, state, tumbled, phi_end, stopped, held
        Outputs, shape (n,): E3 at the end of the reel-in (or at an early stop), the state
        code (module constants), passage during the reel-in, phi there (rad), early exit,
        and whether the cell was held (with ``turns``: whether it spins with theta' below
        :data:`TURN_DOUBT` at some step's end of the hold, a verdict in doubt).

    Returns
    -------
    int
        Kicks done (right-hand-side evaluations).

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.numerics import planar, primitives
    >>> lawp = primitives.law_params(primitives.LAW_EXPONENTIAL, 0.3, 10.0)
    >>> n_main = int(np.ceil(lawp[P_RAMP_START] / 0.2))
    >>> out = [np.empty(2), np.empty(2, np.int8)] + [np.empty(2, bool), np.empty(2)] + [
    ...     np.empty(2, bool), np.empty(2, bool)]
    >>> kicks = fast_group(np.array([0.2, 1.2]), np.array([0.01, 0.01]), 0.0, 0.0, 0, lawp,
    ...                    n_main, 0, 0.0, 0, 0.05, False, planar.DRIFT, planar.KICK, *out)
    >>> out[1].tolist(), round(float(out[0][0]), 4)  # librates, spins retrograde
    ([0, 2], 0.0552)
    """
    n = theta0.size
    e, v = np.empty((3, n)), np.empty((3, n))
    sx, passed, idx = np.empty(n), np.zeros(n, np.bool_), np.arange(n)
    pdir, seen = np.zeros(n, np.int8), np.zeros(n, np.int8)
    for j in range(n):
        cp, sp = math.cos(phi0[j]), math.sin(phi0[j])
        ct, st = math.cos(theta0[j]), math.sin(theta0[j])
        e[0, j], e[1, j], e[2, j] = cp * ct, cp * st, sp
        ux = -sp * ct * phi_rate0 - cp * st * omega0
        uy = -sp * st * phi_rate0 + cp * ct * omega0
        v[0, j], v[1, j], v[2, j] = ux - cp * st, uy + cp * ct, cp * phi_rate0  # + z x e
        sx[j] = e[0, j]
        held[j], stopped[j] = False, False
    g, q = np.empty(drift.size), np.empty(drift.size)
    t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
    h1 = t1 / n_main if n_main > 0 else 0.0
    h2 = d / n_ramp if n_ramp > 0 else 0.0
    if n_main > 0:
        step_factors(law, lawp, 0.0, h1, TYPED_FALSE, drift, g, q)
    total = n_main + n_ramp
    check_every = max(1, round(CHECK_INTERVAL / max(h1, h2)))
    active, evals = n, 0
    l_final = length(law, lawp, t1 + d)
    for s in range(total):
        ramp = s >= n_main
        h = h2 if ramp else h1
        t = t1 + (s - n_main) * h2 if ramp else s * h1
        if ramp or law != LAW_EXPONENTIAL:  # only the exponential's factors are constant
            step_factors(law, lawp, t, h, ramp, drift, g, q)
        _substeps(e, v, sx, passed, pdir, seen, active, t, h, drift, kick, g, q)
        evals += active * kick.size
        if (s + 1) % check_every == 0 and s + 1 < total:
            k = np.int64(0)
            e_exit = exit_energy(length(law, lawp, t + h), l_final, exit_margin)
            for j in range(active):
                e3, w, ph = _hill_state(e, v, j, t + h)
                # the spin is certain; its direction once two passages agree on it, and
                # only if prograde (a retrograde spin can still reverse: module docstring)
                if passed[j] and pdir[j] == 2 and e3 > e_exit:
                    i = idx[j]
                    energy[i], tumbled[i], phi_end[i], stopped[i] = e3, True, ph, True
                    state[i] = _spin_code(pdir[j])  # the passage that retired it
                else:
                    _keep(e, v, sx, passed, pdir, idx, j, k)
                    k += 1
            active = k
            if active == 0:
                break
    t_end = t1 + d
    bound = _turn_doubt(hold, n_hold)  # with turns: the doubt on q (_hold_turns)
    # each k = np.int64(0), not 0: numba typed a literal 0 here, compiling _keep, _substeps
    # and _hold_turns a second time for it (~3 s of a cold compile)
    k = np.int64(0)
    for j in range(active):
        e3, w, ph = _hill_state(e, v, j, t_end)
        i = idx[j]
        energy[i], tumbled[i], phi_end[i] = e3, passed[j], ph
        if turns:  # every cell to the hold; seen[]: the sign of theta' (scratch)
            state[i] = SPINNING_PROGRADE if w > 0.0 else SPINNING_RETROGRADE
            held[i] = abs(_turn_ratio(e, v, j)) < bound  # now: in doubt
            _keep(e, v, sx, passed, pdir, idx, j, k)
            seen[k] = 1 if w > 0.0 else -1
            k += 1
            continue
        if e3 < SEPARATRIX_ENERGY:
            state[i] = OSCILLATING
            continue
        if passed[j]:  # the direction of the last passage of the reel-in
            state[i] = _spin_code(pdir[j])
        else:  # to the hold, where the first passage decides (and gives the direction)
            state[i] = (SPINNING_PROGRADE if w > 0.0 else SPINNING_RETROGRADE) + PENDING_MARK
            held[i] = True
            _keep(e, v, sx, passed, pdir, idx, j, k)
            k += 1
    active = k
    if turns:
        return evals + _hold_turns(e, v, sx, passed, pdir, seen, idx, active, t_end, lawp,
                                   hold, n_hold, bound, drift, kick, g, q, state, held)
    if n_hold > 0 and active > 0:
        hh = hold / n_hold
        step_factors(TYPED_HOLD, lawp, 0.0, hh, TYPED_FALSE, drift, g, q)
        for s in range(n_hold):
            _substeps(e, v, sx, passed, pdir, seen, active, t_end + s * hh, hh, drift, kick, g,
                      q)
            evals += active * kick.size
            k = np.int64(0)
            for j in range(active):
                if passed[j]:
                    state[idx[j]] = _spin_code(pdir[j])
                else:
                    _keep(e, v, sx, passed, pdir, idx, j, k)
                    k += 1
            active = k
            if active == 0:
                break
    for j in range(active):
        state[idx[j]] = UNDETERMINED
    return evals


@nb.njit(cache=True)
def _hold_turns(e: np.ndarray, v: np.ndarray, sx: np.ndarray, passed: np.ndarray,
                pdir: np.ndarray, sign: np.ndarray, idx: np.ndarray, active: int,
                t_end: float, lawp: np.ndarray, hold: float, n_hold: int, bound: float,
                drift: np.ndarray, kick: np.ndarray, g: np.ndarray, q: np.ndarray,
                state: np.ndarray, doubt: np.ndarray) -> int:
    """The sign-change criterion's hold of the first ``active`` cells from tau = t_end:
    ``n_hold`` steps; a cell whose theta' has changed sign from ``sign`` (+-1, updated) at
    a step's end oscillates and leaves; ``doubt`` (by cell) is set where, without a turn,
    |q| (:func:`_turn_ratio`) fell below ``bound`` (:func:`_turn_doubt`) at a step's end, or where a
    turn was seen with |q| below :data:`TURN_MARGIN` after it. Returns the kicks done."""
    evals = 0
    if n_hold <= 0 or active == 0:
        return evals
    scratch = np.zeros(active, np.int8)
    hh = hold / n_hold
    step_factors(TYPED_HOLD, lawp, 0.0, hh, TYPED_FALSE, drift, g, q)
    for s in range(n_hold):
        t = t_end + s * hh
        _substeps(e, v, sx, passed, pdir, scratch, active, t, hh, drift, kick, g, q)
        evals += active * kick.size
        k = np.int64(0)
        for j in range(active):
            r = _turn_ratio(e, v, j) * sign[j]
            if r < 0.0:
                state[idx[j]] = OSCILLATING
                doubt[idx[j]] = r > -TURN_MARGIN  # a turn seen, by a hair?
            else:
                if r < bound:
                    doubt[idx[j]] = True
                _keep(e, v, sx, passed, pdir, idx, j, k)
                sign[k] = sign[j]
                k += 1
        active = k
        if active == 0:
            break
    return evals


def fast_groups(theta0: np.ndarray, phi0: np.ndarray, starts: np.ndarray, omega0: float,
                phi_rate0: float, law: int, lawp: np.ndarray, n_main: np.ndarray,
                n_ramp: np.ndarray, hold: float, n_hold: int, exit_margin: float,
                turns: bool, drift: np.ndarray, kick: np.ndarray, *out: np.ndarray) -> None:
    """Deprecated (removed in tetherdyn 0.2): :func:`fast_group` on every group
    g = cells ``starts[g]:starts[g+1]``, one after another; ``out`` is (energy, state,
    tumbled, phi_end, stopped, held, evals). The 3-D maps hand the groups to a pool of
    threads (:func:`tetherdyn.maps.spatial_engine.pass_threads`) instead."""
    import warnings

    warnings.warn("tetherdyn.numerics.spatial.fast_groups is deprecated and will be removed "
                  "in tetherdyn 0.2; call fast_group per group", DeprecationWarning,
                  stacklevel=2)
    *cells, evals = out
    for g in range(starts.size - 1):
        a, b = starts[g], starts[g + 1]
        evals[g] = fast_group(theta0[a:b], phi0[a:b], omega0, phi_rate0, law, lawp[g],
                              np.int64(n_main[g]), np.int64(n_ramp[g]), hold,
                              np.int64(n_hold), exit_margin, turns, drift, kick,
                              *(x[a:b] for x in cells))


# ---- the 3-D dispersions' batch --------------------------------------------------------

#: Hold over which a 3-D sample's out-of-plane amplitude (max |phi|) is measured: 2 pi,
#: at least one out-of-plane period 2 pi / sqrt(1 + 3 cos^2 theta) (pi to 1.3 pi).
PHI_AMPLITUDE_HOLD = 2.0 * math.pi


@nb.njit(cache=True, nogil=True)
def spatial_batch(theta0: np.ndarray, omega0: np.ndarray, phi0: np.ndarray,  # noqa: PLR0915 (one compiled step loop)
                   dphi0: np.ndarray, c: np.ndarray, ratio: np.ndarray, law: int,
                   lawp0: np.ndarray, stop_ramp: float, verdict_hold: float, tension_hold: float,
                   with_tension: bool, rtol: float, atol: float, exit_energy: float,
                   energy: np.ndarray, state: np.ndarray, phi_amp: np.ndarray,
                   t_min: np.ndarray, failed: np.ndarray) -> int:
    """Every sample: the reel-in, then the hold split at its windows (:mod:`.dispersion_spatial`).
    Returns the function evaluations."""
    n = theta0.size
    lawp = lawp0.copy()  # the law's entries that do not depend on c~ and R (a table's shape)
    y = np.empty(6)
    obs = np.empty(NOBS)
    cuts = np.empty(3)
    hs = np.zeros(1)
    evals = 0
    for i in range(n):
        lawp_of(c[i], ratio[i], stop_ramp, lawp)
        cp, sp = math.cos(phi0[i]), math.sin(phi0[i])
        ct, st = math.cos(theta0[i]), math.sin(theta0[i])
        y[0], y[1], y[2] = cp * ct, cp * st, sp
        y[3] = -sp * ct * dphi0[i] - cp * st * omega0[i]
        y[4] = -sp * st * dphi0[i] + cp * ct * omega0[i]
        y[5] = cp * dphi0[i]
        obs[OBS_TMIN], obs[OBS_PMIN] = math.inf, math.inf
        hs[0] = 0.0
        t1, d = lawp[P_RAMP_START], lawp[P_RAMP]
        ex = math.inf if with_tension else exit_energy
        never = TYPED_STOP_NEVER
        tum, nf, ok, stopped = _dop853(law, lawp, 0.0, 0.0, t1, y, rtol, atol,
                                                never, ex, TYPED_FALSE, with_tension,
                                                TYPED_FALSE, obs, hs)
        evals += nf
        if d > 0.0 and ok and not stopped:
            tum, nf, ok, stopped = _dop853(law, lawp, 0.0, t1, t1 + d, y, rtol,
                                                    atol, never, ex, tum, with_tension,
                                                    TYPED_FALSE, obs, hs)
            evals += nf
        e = _energy3(y)
        energy[i] = e
        omega_end = y[0] * y[4] - y[1] * y[3]
        osc = e < SEPARATRIX_ENERGY
        # the hold's windows: phi amplitude, tension, verdict (0: not needed)
        w_phi = PHI_AMPLITUDE_HOLD if osc else 0.0
        w_t = tension_hold if with_tension else 0.0
        w_v = verdict_hold if (not osc and not tum) else 0.0
        cuts[0], cuts[1], cuts[2] = w_phi, w_t, w_v
        cuts.sort()
        ell_hold = 1.0 / ratio[i]
        t_hold, start, passed = t1 + d, 0.0, tum
        for k in range(3):
            end = cuts[k]
            if end <= start or not ok:
                continue
            in_v = end <= w_v  # passages count within the verdict's hold only
            more = end <= w_t or end <= w_phi
            if passed and not more:
                break  # the verdict is known and nothing else is observed
            p_seg, nf, ok, _ = _dop853(
                TYPED_HOLD, lawp, ell_hold, t_hold + start, t_hold + end, y, rtol,
                atol, TYPED_STOP_PASSAGE if in_v and not more else never, math.inf,
                TYPED_FALSE, end <= w_t, end <= w_phi, obs, hs)
            evals += nf
            passed = passed or (in_v and p_seg)
            start = end
        phi_amp[i] = math.asin(math.sqrt(min(1.0, -obs[OBS_PMIN]))) if osc else math.inf
        t_min[i] = obs[OBS_TMIN] if with_tension else math.nan
        if osc:
            state[i] = OSCILLATING
        elif not passed:
            state[i] = UNDETERMINED
        else:
            state[i] = SPINNING_PROGRADE if omega_end > 0.0 else SPINNING_RETROGRADE
        failed[i] = not ok
    return evals
