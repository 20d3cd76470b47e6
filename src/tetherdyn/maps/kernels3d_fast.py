"""Compiled fast pass of the 3-D map: a splitting on the sphere, in lock-step over cells.

Pure numerics on plain floats and arrays (numba, ``cache=True``); the Python layer is
:mod:`tetherdyn.maps.spatial`.

Why a splitting, and which
--------------------------
In the inertial (non-rotating) frame of the centre of mass the tether's unit vector e,
with v = de/dtau, obeys (the Hill-frame equation of :mod:`tetherdyn.dynamics.spatial` with the
Coriolis and centrifugal terms moved into the frame)

    e'' = 3 (r.e) r - 2 (L~'/L~) e' - lambda e,    r(tau) = (cos tau, sin tau, 0),

r the local vertical, lambda the constraint multiplier (|e| = 1). It splits into two flows
that are exact and stay on the sphere:

- drift A: e'' = -2 (L~'/L~) e' - lambda e. The angular momentum L~^2 e x e' is constant,
  so e turns on a fixed great circle and |e'| scales as (L0/L1)^2: with the planar
  kernel's factors (g, q) of :func:`tetherdyn.maps.kernels._drift_factors`, the angle turned
  is alpha = |e'| q and e -> e cos alpha + (e'/|e'|) sin alpha,
  e' -> g (-e |e'| sin alpha + e' cos alpha); tau advances by the substep;
- kick B: e' += 3 (r.e) (r - (r.e) e) h at fixed e and tau (the tangential part of the
  gravity gradient).

With tau carried as a coordinate, the kinetic energy is quadratic in the momenta and the
potential depends on (e, tau) only, so [B, [B, [B, A]]] = 0 still holds and Blanes &
Moan's fourth-order Runge-Kutta-Nystrom splitting SRKN_6^b of the planar map
(:func:`tetherdyn.maps.kernels.blanes_moan_srkn6b`: seven kicks, six drifts a step) keeps its
order. It is conformally symplectic, keeps |e| = 1 and e.e' = 0 to rounding (no
constraint drift, no Baumgarte term), and at phi = 0 it *is* the planar method: the
drift turns the inertial angle theta + tau by u q with u = 1 + theta' scaled by g, the
kick changes u by -(3/2) sin 2 theta h. So the planar step 0.2 and its measured errors
carry over (tests/test_map3d_fast.py measures the 3-D ones). A fixed-step Runge-Kutta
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
E3 >= 5/2 (then w >= 1: :data:`tetherdyn.maps.kernels3d.SPIN_EXIT_ENERGY_3D`); E3 thus stays
>= 3/2 to the end. In the hold, a cell stops at its first passage.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from . import kernels3d
from .kernels import (
    _PI_HI,
    _PI_LO,
    LAW_EXPONENTIAL,
    P_RAMP,
    P_RAMP_START,
    TYPED_FALSE,
    TYPED_HOLD,
    _factors,
    _length,
)

HALF_PI = 0.5 * math.pi
#: Below this |e'| the drift's direction e'/|e'| is undefined; the drift is then e += e' q.
TINY_RATE = 1e-150
#: Time between two early-exit checks during the reel-in (as the planar kernel's).
CHECK_INTERVAL = 0.8
OSCILLATING, PROGRADE, RETROGRADE, UNDETERMINED = (kernels3d.OSCILLATING, kernels3d.PROGRADE,
                                                   kernels3d.RETROGRADE, kernels3d.UNDETERMINED)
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


_TWO_OVER_PI = 2.0 / math.pi
# Cody-Waite split of pi/2 (halves of the planar kernel's split of pi, so k * hi is exact)
_PIO2_HI, _PIO2_LO = 0.5 * _PI_HI, 0.5 * _PI_LO


@nb.njit(cache=True, inline="always")
def _sincos(a: float) -> tuple[float, float]:
    """(sin a, cos a) to ~1e-16 for |a| < 1e6: one reduction modulo pi/2 to |r| <= pi/4,
    Taylor series of sin r to r^15 and cos r to r^16 (truncation < 5e-17), the quadrant
    by selects (vectorisable; tests compare with math.sin and math.cos)."""
    k = math.floor(a * _TWO_OVER_PI + 0.5)
    r = (a - k * _PIO2_HI) - k * _PIO2_LO
    r2 = r * r
    sp = -1.0 / 1307674368000.0
    sp = sp * r2 + 1.0 / 6227020800.0
    sp = sp * r2 - 1.0 / 39916800.0
    sp = sp * r2 + 1.0 / 362880.0
    sp = sp * r2 - 1.0 / 5040.0
    sp = sp * r2 + 1.0 / 120.0
    sp = sp * r2 - 1.0 / 6.0
    sr = r + r * r2 * sp
    cp = 1.0 / 20922789888000.0
    cp = cp * r2 - 1.0 / 87178291200.0
    cp = cp * r2 + 1.0 / 479001600.0
    cp = cp * r2 - 1.0 / 3628800.0
    cp = cp * r2 + 1.0 / 40320.0
    cp = cp * r2 - 1.0 / 720.0
    cp = cp * r2 + 1.0 / 24.0
    cp = cp * r2 - 0.5
    cr = 1.0 + r2 * cp
    q = k - 4.0 * math.floor(0.25 * k)   # quadrant 0..3
    odd = q == 1.0 or q == 3.0
    s = cr if odd else sr
    c = sr if odd else cr
    return (s if q < 2.0 else -s), (c if (q == 0.0 or q == 3.0) else -c)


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
    >>> from tetherdyn.maps.kernels3d_fast import exit_energy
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
                sa, ca = _sincos(a)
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
def _observe(e: np.ndarray, v: np.ndarray, j: int, t: float) -> tuple[float, float, float]:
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
    return PROGRADE if direction > 0 else RETROGRADE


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
        Law code and parameters (:func:`tetherdyn.maps.kernels.law_params`).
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
        Splitting coefficients (:func:`tetherdyn.maps.kernels.blanes_moan_srkn6b`).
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
    >>> from tetherdyn.maps import kernels
    >>> from tetherdyn.maps.kernels3d_fast import fast_group
    >>> lawp = kernels.law_params(kernels.LAW_EXPONENTIAL, 0.3, 10.0)
    >>> n_main = int(np.ceil(lawp[kernels.P_RAMP_START] / 0.2))
    >>> out = [np.empty(2), np.empty(2, np.int8)] + [np.empty(2, bool), np.empty(2)] + [
    ...     np.empty(2, bool), np.empty(2, bool)]
    >>> kicks = fast_group(np.array([0.2, 1.2]), np.array([0.01, 0.01]), 0.0, 0.0, 0, lawp,
    ...                    n_main, 0, 0.0, 0, 0.05, False, kernels.DRIFT, kernels.KICK, *out)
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
        _factors(law, lawp, 0.0, h1, TYPED_FALSE, drift, g, q)
    total = n_main + n_ramp
    check_every = max(1, round(CHECK_INTERVAL / max(h1, h2)))
    active, evals = n, 0
    l_final = _length(law, lawp, t1 + d)
    for s in range(total):
        ramp = s >= n_main
        h = h2 if ramp else h1
        t = t1 + (s - n_main) * h2 if ramp else s * h1
        if ramp or law != LAW_EXPONENTIAL:  # only the exponential's factors are constant
            _factors(law, lawp, t, h, ramp, drift, g, q)
        _substeps(e, v, sx, passed, pdir, seen, active, t, h, drift, kick, g, q)
        evals += active * kick.size
        if (s + 1) % check_every == 0 and s + 1 < total:
            k = 0
            e_exit = exit_energy(_length(law, lawp, t + h), l_final, exit_margin)
            for j in range(active):
                e3, w, ph = _observe(e, v, j, t + h)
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
    k = 0
    for j in range(active):
        e3, w, ph = _observe(e, v, j, t_end)
        i = idx[j]
        energy[i], tumbled[i], phi_end[i] = e3, passed[j], ph
        if turns:  # every cell to the hold; seen[]: the sign of theta' (scratch)
            state[i] = PROGRADE if w > 0.0 else RETROGRADE
            held[i] = abs(_turn_ratio(e, v, j)) < bound  # now: in doubt
            _keep(e, v, sx, passed, pdir, idx, j, k)
            seen[k] = 1 if w > 0.0 else -1
            k += 1
            continue
        if e3 < kernels3d.SEPARATRIX:
            state[i] = OSCILLATING
            continue
        if passed[j]:  # the direction of the last passage of the reel-in
            state[i] = _spin_code(pdir[j])
        else:  # to the hold, where the first passage decides (and gives the direction)
            state[i] = (PROGRADE if w > 0.0 else RETROGRADE) + PENDING_MARK
            held[i] = True
            _keep(e, v, sx, passed, pdir, idx, j, k)
            k += 1
    active = k
    if turns:
        return evals + _hold_turns(e, v, sx, passed, pdir, seen, idx, active, t_end, lawp,
                                   hold, n_hold, bound, drift, kick, g, q, state, held)
    if n_hold > 0 and active > 0:
        hh = hold / n_hold
        _factors(TYPED_HOLD, lawp, 0.0, hh, TYPED_FALSE, drift, g, q)
        for s in range(n_hold):
            _substeps(e, v, sx, passed, pdir, seen, active, t_end + s * hh, hh, drift, kick, g,
                      q)
            evals += active * kick.size
            k = 0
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
    _factors(TYPED_HOLD, lawp, 0.0, hh, TYPED_FALSE, drift, g, q)
    for s in range(n_hold):
        t = t_end + s * hh
        _substeps(e, v, sx, passed, pdir, scratch, active, t, hh, drift, kick, g, q)
        evals += active * kick.size
        k = 0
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


@nb.njit(cache=True, parallel=True)
def fast_groups(theta0: np.ndarray, phi0: np.ndarray, starts: np.ndarray, omega0: float,
                phi_rate0: float, law: int, lawp: np.ndarray, n_main: np.ndarray,
                n_ramp: np.ndarray, hold: float, n_hold: int, exit_margin: float,
                turns: bool, drift: np.ndarray, kick: np.ndarray, energy: np.ndarray,
                state: np.ndarray,
                tumbled: np.ndarray, phi_end: np.ndarray, stopped: np.ndarray,
                held: np.ndarray, evals: np.ndarray) -> None:
    """:func:`fast_group` on every group g = cells ``starts[g]:starts[g+1]`` in parallel.

    Parameters
    ----------
    theta0, phi0
        Start angles of all cells (rad), shape (n,), grouped contiguously.
    starts
        Group boundaries, shape (groups + 1,), from 0 to n.
    omega0, phi_rate0, law, hold, n_hold, exit_margin, turns, drift, kick
        As :func:`fast_group`, shared by the groups.
    lawp, n_main, n_ramp
        Per group: law parameters (groups, 4) and step counts (groups,).
    energy, state, tumbled, phi_end, stopped, held
        Outputs, shape (n,), as :func:`fast_group`'s.
    evals
        Output, shape (groups,): the kicks of each group.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps import kernels
    >>> from tetherdyn.maps.kernels3d_fast import fast_groups
    >>> lawp = np.array([kernels.law_params(0, c, 10.0) for c in (0.3, 0.5)])
    >>> n_main = np.ceil(lawp[:, kernels.P_RAMP_START] / 0.2).astype(np.int64)
    >>> out = [np.empty(2), np.empty(2, np.int8)] + [np.empty(2, bool), np.empty(2)] + [
    ...     np.empty(2, bool), np.empty(2, bool)]
    >>> evals = np.zeros(2, np.int64)
    >>> fast_groups(np.array([0.2, 0.37]), np.full(2, 0.01), np.array([0, 1, 2]), 0.0, 0.0,
    ...             0, lawp, n_main, np.zeros(2, np.int64), 0.0, 0, 0.05, False,
    ...             kernels.DRIFT, kernels.KICK, *out, evals)
    >>> out[1].tolist()  # each row's start near its lower equilibrium: both librate
    [0, 0]
    """
    for gi in nb.prange(starts.size - 1):
        a, b = starts[gi], starts[gi + 1]
        evals[gi] = fast_group(theta0[a:b], phi0[a:b], omega0, phi_rate0, law, lawp[gi],
                               n_main[gi], n_ramp[gi], hold, n_hold, exit_margin, turns,
                               drift, kick, energy[a:b], state[a:b], tumbled[a:b], phi_end[a:b],
                               stopped[a:b], held[a:b])
