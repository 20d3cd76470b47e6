"""The compiled (numba) integrator of the lumped-mass tether (:mod:`tetherdyn.fidelity.beads`).

Bodies are indexed 0 (the station, with the reel), 1 .. N (the beads, 1 next to the reel)
and N + 1 (the subsatellite); bodies 1 .. ``first`` - 1 have been absorbed into the station
(mass 0, riding with it). The active segments join 0 to ``first`` (the reel segment, rest
length s(t) = L0(t) - n l, n = N + 1 - ``first`` beads left) and j to j + 1 for
``first`` <= j <= N (rest length l each). A segment pulls only:
T = max(0, EA (d - r) / r + c (d' - r')) where d > r, else 0.

The integrator is velocity Verlet (kick-drift-kick: symplectic and, for central gravity and
forces along the segments, angular momentum conserving to round-off), the step bounded by
``step_factor`` over the stiffest axial frequency (a Gershgorin bound of the chain, which
grows like 1/sqrt(s) as the reel segment shortens) and by the damping rate, landing exactly
on every stop: an output sample, an absorption, the end of the reel-in. The velocity in the
damping and drag forces is the one predicted at the end of the step (first order).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Flags of a stop (combined by addition): record a sample, absorb the bead next to the
#: reel, the reel-in ends (the rest length is held at L_f from here).
RECORD, ABSORB, REEL_END = 1, 2, 4
#: The largest share of a taut pair's path the chord may lack for the strain to be kept
#: (a larger kink is a whipping tether, not a discretisation error: no correction).
KINK_MAX = 1e-4
#: Slots of the integer state: first active body, steps, slack intervals recorded,
#: currently slack, the step cap reached, absorptions done, in the hold.
I_FIRST, I_STEPS, I_NSLACK, I_SLACK, I_CAPPED, I_NABS, I_HOLD = range(7)
#: Slots of the float state: time, least tension and its time, greatest and its time,
#: the last step's least margin and its time, the start of the open slack interval, the
#: reel segment's rest-length offset (m, :func:`run`).
F_T, F_TMIN, F_TMIN_T, F_TMAX, F_TMAX_T, F_MARGIN, F_MARGIN_T, F_SLACK_START, F_OFFSET = range(9)
#: Slots of the parameters: EA (N), whole-tether damping D (N s/m), l (m), L_f (m), mu
#: (m^3/s^2), 1.5 J2 R_E^2 (m^2), step factor, drag on (1/0), Earth's rotation (rad/s),
#: Earth's radius (m), table start, table step (s), t_r (s), the capture length (m, below
#: which the reel segment is damped toward critical, :func:`capture`), the reel segment's
#: least rest length (m).
(P_EA, P_D, P_ELL, P_LF, P_MU, P_J2, P_FACTOR, P_DRAG, P_WE, P_RE, P_T0, P_H,
 P_TR, P_CAPTURE, P_SMIN) = range(15)


@njit(cache=True, nogil=True)
def rest_length(t: float, hold: bool, table: np.ndarray, par: np.ndarray
                ) -> tuple[float, float]:
    """L0(t) (m) and L0'(t) (m/s): cubic Hermite on the law's table (L, L' at nodes), L_f
    in the hold."""
    if hold:
        return par[P_LF], 0.0
    h = par[P_H]
    x = (t - par[P_T0]) / h
    n = table.shape[0] - 1
    i = min(max(math.floor(x), 0), n - 1)
    u = x - i
    y0, y1 = table[i, 0], table[i + 1, 0]
    d0, d1 = table[i, 1] * h, table[i + 1, 1] * h
    u2, u3 = u * u, u * u * u
    val = ((2 * u3 - 3 * u2 + 1) * y0 + (u3 - 2 * u2 + u) * d0 + (-2 * u3 + 3 * u2) * y1
           + (u3 - u2) * d1)
    der = ((6 * u2 - 6 * u) * y0 + (3 * u2 - 4 * u + 1) * d0 + (-6 * u2 + 6 * u) * y1
           + (3 * u2 - 2 * u) * d1) / h
    return val, der


@njit(cache=True, nogil=True)
def density(h: float, atmos: np.ndarray) -> float:
    """Air density (kg/m^3) of the exponential atmosphere ``atmos`` (rows: base altitude
    m, density kg/m^3, scale height m) at altitude h (m)."""
    k = 0
    for i in range(atmos.shape[0]):
        if h >= atmos[i, 0]:
            k = i
    return atmos[k, 1] * math.exp(-(h - atmos[k, 0]) / atmos[k, 2])


@njit(cache=True, nogil=True)
def forces(t: float, hold: bool, off: float, pos: np.ndarray, vel: np.ndarray,
           mass: np.ndarray, first: int, table: np.ndarray, par: np.ndarray,
           drag: np.ndarray, atmos: np.ndarray, acc: np.ndarray, tens: np.ndarray) -> float:
    """Accelerations (m/s^2) into ``acc`` and segment tensions (N) into ``tens`` (0: the
    reel segment, rest length L0 - n l + ``off``); returns the least margin d - r over the
    segments (m, <= 0: slack)."""
    nb = pos.shape[0]
    mu, j2k = par[P_MU], par[P_J2]
    for j in range(nb):
        if (0 < j < first) or mu == 0.0:  # absorbed, or no gravity (a free chain)
            acc[j, 0] = 0.0
            acc[j, 1] = 0.0
            continue
        x, y = pos[j, 0], pos[j, 1]
        r2 = x * x + y * y
        k = -mu / (r2 * math.sqrt(r2)) * (1.0 + j2k / r2)
        acc[j, 0] = k * x
        acc[j, 1] = k * y
    if par[P_DRAG] > 0.0:
        we, re = par[P_WE], par[P_RE]
        for j in range(first, nb - 1):
            x, y = pos[j, 0], pos[j, 1]
            ux, uy = vel[j, 0] + we * y, vel[j, 1] - we * x  # relative to the air
            rho = density(math.sqrt(x * x + y * y) - re, atmos)
            k = -drag[j] * rho * math.sqrt(ux * ux + uy * uy) / mass[j]
            acc[j, 0] += k * ux
            acc[j, 1] += k * uy
    ell = par[P_ELL]
    L0, L0d = rest_length(t, hold, table, par)
    n = nb - 1 - first
    s = max(L0 - n * ell + off, par[P_SMIN])
    floor = min(ell, L0)  # the reel segment's damping is capped at a whole segment's
    margin = math.inf
    prev = 0
    for j in range(first, nb):
        rest, rate = (s, L0d) if j == first else (ell, 0.0)
        dx, dy = pos[j, 0] - pos[prev, 0], pos[j, 1] - pos[prev, 1]
        d = math.sqrt(dx * dx + dy * dy)
        T = 0.0
        if d > rest:
            ddot = (dx * (vel[j, 0] - vel[prev, 0]) + dy * (vel[j, 1] - vel[prev, 1])) / d
            c = par[P_D] * L0 / max(rest, floor)
            if j == first and j < nb - 1:
                c += capture(rest, mass[j], par)
            T = max(0.0, par[P_EA] * (d - rest) / rest + c * (ddot - rate))
        margin = min(margin, d - rest)
        tens[j - first] = T
        fx, fy = T * dx / d, T * dy / d
        acc[prev, 0] += fx / mass[prev]
        acc[prev, 1] += fy / mass[prev]
        acc[j, 0] -= fx / mass[j]
        acc[j, 1] -= fy / mass[j]
        prev = j
    if first < nb - 1 and s < par[P_CAPTURE]:
        _kink_damping(pos, vel, mass, first, s, ell, tens[0], par, acc)
    return margin


@njit(cache=True, nogil=True)
def _kink_damping(pos: np.ndarray, vel: np.ndarray, mass: np.ndarray, j: int, s: float,
                  ell: float, tension: float, par: np.ndarray, acc: np.ndarray) -> None:
    """Critical damping of the reel bead j's lateral kink: its velocity across the chord
    from the station to bead j + 1, relative to the chord's point at its place (the lever
    rule), on the kink's stiffness T / s, faded in as :func:`capture`; the reactions go to
    the station and bead j + 1 by the same lever, so momentum is conserved. A smooth tether
    (waves long against a segment) has no kink velocity and feels nothing; without it the
    kink's angle grows like s^(-3/4) as the bead nears the reel."""
    share = ell / (s + ell)  # the station's weight at the bead's place
    cx, cy = pos[j + 1, 0] - pos[0, 0], pos[j + 1, 1] - pos[0, 1]
    norm = math.sqrt(cx * cx + cy * cy)
    nx, ny = -cy / norm, cx / norm
    u = ((vel[j, 0] - share * vel[0, 0] - (1.0 - share) * vel[j + 1, 0]) * nx
         + (vel[j, 1] - share * vel[0, 1] - (1.0 - share) * vel[j + 1, 1]) * ny)
    c = 2.0 * math.sqrt(max(tension, 0.0) / s * mass[j]) * (1.0 - s / par[P_CAPTURE])
    f = c * u
    acc[j, 0] -= f * nx / mass[j]
    acc[j, 1] -= f * ny / mass[j]
    acc[0, 0] += share * f * nx / mass[0]
    acc[0, 1] += share * f * ny / mass[0]
    acc[j + 1, 0] += (1.0 - share) * f * nx / mass[j + 1]
    acc[j + 1, 1] += (1.0 - share) * f * ny / mass[j + 1]


@njit(cache=True, nogil=True)
def capture(s: float, m: float, par: np.ndarray) -> float:
    """The reel segment's capture damping (N s/m): critical damping of the bead next to the
    reel on the segment's stiffness EA / s, faded in linearly as s falls below the capture
    length (0 above it). Without it the bead's axial jitter, whose amplitude falls only as
    s^(1/4) while the segment's stretch falls as s, slackens the segment in a chatter of
    millisecond intervals before each absorption."""
    if s >= par[P_CAPTURE]:
        return 0.0
    return 2.0 * math.sqrt(par[P_EA] / s * m) * (1.0 - s / par[P_CAPTURE])


@njit(cache=True, nogil=True)
def step_bound(t: float, hold: bool, off: float, mass: np.ndarray, first: int,
               table: np.ndarray, par: np.ndarray) -> float:
    """The largest stable step (s): ``step_factor`` over the Gershgorin bound of the
    chain's axial frequency and its damping rate."""
    nb = mass.shape[0]
    ea, ell = par[P_EA], par[P_ELL]
    L0, _ = rest_length(t, hold, table, par)
    s = max(L0 - (nb - 1 - first) * ell + off, par[P_SMIN])
    floor = min(ell, L0)
    w2 = 0.0
    rate = 0.0
    for j in range(nb):
        if 0 < j < first:
            continue
        k = 0.0
        c = 0.0
        if j == 0 or j == first:  # the reel segment
            k += ea / s
            c += par[P_D] * L0 / max(s, floor)
            if first < nb - 1:
                c += capture(s, mass[first], par)
        if j >= first and j < nb - 1:  # the segment to j + 1
            k += ea / ell
            c += par[P_D] * L0 / ell
        if j > first:  # the segment to j - 1
            k += ea / ell
            c += par[P_D] * L0 / ell
        w2 = max(w2, 2.0 * k / mass[j])
        rate = max(rate, 2.0 * c / mass[j])
    # explicit damping is stable for dt c / m < 2: the Gershgorin rate over 2
    return par[P_FACTOR] / max(math.sqrt(w2), 0.5 * rate, 1e-300)


@njit(cache=True, nogil=True)
def absorb(pos: np.ndarray, vel: np.ndarray, mass: np.ndarray, j: int) -> None:
    """Merge body j into the station (0), conserving mass and momentum; the station stays
    where it is (the centre of mass moves by m_j (r_j - r_0) / M, m_j times the reel
    segment's length over the whole mass: micrometres here). j then rides with the station
    with mass 0."""
    m0, mj = mass[0], mass[j]
    M = m0 + mj
    for a in range(2):
        vel[0, a] = (m0 * vel[0, a] + mj * vel[j, a]) / M
    mass[0] = M
    mass[j] = 0.0


@njit(cache=True, nogil=True)
def _dist(pos: np.ndarray, i: int, j: int) -> float:
    return math.hypot(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1])


@njit(cache=True, nogil=True)
def _ride(pos: np.ndarray, vel: np.ndarray, first: int) -> None:
    """The absorbed bodies sit on the station (their samples show where they went)."""
    for j in range(1, first):
        for a in range(2):
            pos[j, a] = pos[0, a]
            vel[j, a] = vel[0, a]


@njit(cache=True, inline="always")
def _copy(pos_to: np.ndarray, vel_to: np.ndarray, mass_to: np.ndarray, pos: np.ndarray,
          vel: np.ndarray, mass: np.ndarray) -> None:
    """A snapshot of the chain, element by element (numba 0.68 compiles a slice copy's
    shape-error message at ~3 s of CPU per cold process)."""
    for b in range(mass.size):
        mass_to[b] = mass[b]
        for a in range(pos.shape[1]):
            pos_to[b, a] = pos[b, a]
            vel_to[b, a] = vel[b, a]


@njit(cache=True, nogil=True)
def run(stops: np.ndarray, kinds: np.ndarray, pos: np.ndarray, vel: np.ndarray,  # noqa: C901, PLR0915 (one compiled step loop)
        mass: np.ndarray, acc: np.ndarray, ist: np.ndarray, fst: np.ndarray,
        table: np.ndarray, par: np.ndarray, drag: np.ndarray, atmos: np.ndarray,
        max_steps: float, rec: int, s_pos: np.ndarray, s_vel: np.ndarray,
        s_mass: np.ndarray, s_ten: np.ndarray, slack: np.ndarray, a_pos: np.ndarray,
        a_vel: np.ndarray, a_mass: np.ndarray) -> int:
    """Advance the state through ``stops`` (s, increasing), acting on each per ``kinds``.

    The state (``pos``, ``vel``, ``mass``, ``acc`` and the slots of ``ist``/``fst``) is
    updated in place, so a run can go on in several calls. Samples go to ``s_*`` from row
    ``rec`` (positions, velocities, masses; tensions: least, at the reel, at the
    subsatellite), slack intervals to ``slack`` (its last row extended once full), each
    absorption's state before and after to ``a_*``. Returns the next sample row.
    """
    nb = pos.shape[0]
    tens = np.zeros(nb)
    vp = np.empty_like(vel)
    cap = slack.shape[0]
    for k in range(stops.shape[0]):
        t_stop = stops[k]
        while fst[F_T] < t_stop:
            if ist[I_STEPS] >= max_steps:
                ist[I_CAPPED] = 1
                return rec
            t = fst[F_T]
            hold = ist[I_HOLD] == 1
            first = ist[I_FIRST]
            off = fst[F_OFFSET]
            dt_max = step_bound(t, hold, off, mass, first, table, par)
            remaining = t_stop - t
            dt = remaining / math.ceil(remaining / dt_max)
            for j in range(nb):
                for a in range(2):
                    vel[j, a] += 0.5 * dt * acc[j, a]
                    pos[j, a] += dt * vel[j, a]
                    vp[j, a] = vel[j, a] + 0.5 * dt * acc[j, a]
            t_new = t_stop if dt >= remaining else t + dt
            margin = forces(t_new, hold, off, pos, vp, mass, first, table, par, drag, atmos,
                            acc, tens)
            for j in range(nb):
                for a in range(2):
                    vel[j, a] += 0.5 * dt * acc[j, a]
            fst[F_T] = t_new
            ist[I_STEPS] += 1
            nseg = nb - first
            tmin, tmax = tens[0], tens[0]
            for i in range(1, nseg):
                tmin = min(tmin, tens[i])
                tmax = max(tmax, tens[i])
            if tmin < fst[F_TMIN]:
                fst[F_TMIN] = tmin
                fst[F_TMIN_T] = t_new
            if tmax > fst[F_TMAX]:
                fst[F_TMAX] = tmax
                fst[F_TMAX_T] = t_new
            # slack: the least margin's zero crossings, linear between steps
            m_old, t_old = fst[F_MARGIN], fst[F_MARGIN_T]
            cross = t_new
            if m_old != margin and (m_old > 0.0) != (margin > 0.0):
                cross = t_old + (t_new - t_old) * m_old / (m_old - margin)
            if margin <= 0.0 and ist[I_SLACK] == 0:
                ist[I_SLACK] = 1
                fst[F_SLACK_START] = cross
            elif margin > 0.0 and ist[I_SLACK] == 1:
                ist[I_SLACK] = 0
                i = min(ist[I_NSLACK], cap - 1)
                if ist[I_NSLACK] < cap:
                    slack[i, 0] = fst[F_SLACK_START]
                    ist[I_NSLACK] += 1
                slack[i, 1] = cross
            fst[F_MARGIN] = margin
            fst[F_MARGIN_T] = t_new
        flag = kinds[k]
        first = ist[I_FIRST]
        if flag & ABSORB:
            i = ist[I_NABS]
            _copy(a_pos[i, 0], a_vel[i, 0], a_mass[i, 0], pos, vel, mass)
            # the chord that replaces the two segments is shorter than their kinked path
            # (a discretisation error): the new reel segment keeps their mean strain, when
            # both are taut and the kink is small (KINK_MAX)
            L0, _ = rest_length(fst[F_T], ist[I_HOLD] == 1, table, par)
            ell = par[P_ELL]
            s0 = L0 - (nb - 1 - first) * ell + fst[F_OFFSET]
            d0, d1 = _dist(pos, 0, first), _dist(pos, first, first + 1)
            absorb(pos, vel, mass, first)
            chord = _dist(pos, 0, first + 1)
            if d0 > s0 and d1 > ell and chord > (1.0 - KINK_MAX) * (d0 + d1):
                fst[F_OFFSET] += (s0 + ell) * (chord / (d0 + d1) - 1.0)
            ist[I_FIRST] = first = first + 1
            _ride(pos, vel, first)
            _copy(a_pos[i, 1], a_vel[i, 1], a_mass[i, 1], pos, vel, mass)
            ist[I_NABS] += 1
        if flag & REEL_END:
            ist[I_HOLD] = 1
        if flag & (ABSORB | REEL_END):
            fst[F_MARGIN] = forces(fst[F_T], ist[I_HOLD] == 1, fst[F_OFFSET], pos, vel, mass,
                                   first, table, par, drag, atmos, acc, tens)
        if flag & RECORD:
            _ride(pos, vel, first)
            _copy(s_pos[rec], s_vel[rec], s_mass[rec], pos, vel, mass)
            nseg = nb - first
            forces(fst[F_T], ist[I_HOLD] == 1, fst[F_OFFSET], pos, vel, mass, first, table,
                   par, drag, atmos, vp, tens)
            least = tens[0]
            for i in range(1, nseg):
                least = min(least, tens[i])
            s_ten[rec, 0] = least
            s_ten[rec, 1] = tens[0]
            s_ten[rec, 2] = tens[nseg - 1]
            rec += 1
    return rec
