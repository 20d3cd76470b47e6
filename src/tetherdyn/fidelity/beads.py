"""A lumped-mass (bead) tether reeled in at the station: the fidelity ladder's flexible rung.

N beads between the station (mass a, the upper end, with the reel) and the subsatellite
(mass b), in an inertial frame in the orbit plane, in inverse-square gravity (optionally
J2, equatorial) and, optionally, the drag of an exponential atmosphere on the beads. The
tether of linear density rho and length L_i is cut into N + 1 segments of rest length
l = L_i / (N + 1); each bead carries rho l, each end body rho l / 2 more. A segment pulls
only, T = max(0, EA (d - r)/r + c (d' - r')) where its length d exceeds its rest length r,
else it is slack; the damping c = D L0 / r makes the chain behave, quasi-statically, as
the two-mass elastic model's tether of damping D (:mod:`.elastic`), capped at a whole
segment's value for the short reel segment.

The reel: the segment next to the station has the rest length s(t) = L0(t) - n l, L0 the
mission's length law and n the beads left; when s reaches :data:`ABSORB_FRACTION` l the
bead next to the reel is absorbed into the station, conserving mass and momentum, so the
bead count falls during a retrieval (the method of the lumped-mass codes GTOSS and its
successors; e.g. Kim & Vadali, J. Guid. Control Dyn. 18 (1995) 1169-1176, and the review of
Kumar, J. Spacecraft Rockets 43 (2006) 705-720). Three details keep the discretisation
from making slack of its own. Below :data:`CAPTURE` l the reel segment is damped toward
critical, along it (:func:`tetherdyn.numerics.beads.capture`) and across the chord to the next bead
(the kink, :func:`tetherdyn.numerics.beads._kink_damping`): as s shrinks the bead's axial jitter
falls only as s^(1/4) while the segment's stretch falls as s, and the kink's angle grows as
s^(-3/4); undamped, the first slackens the ever stiffer segment in a chatter of millisecond
intervals before each absorption (4097 intervals from tau = 4.03 in a TSS-like run, the
same at half the step). And the new reel segment, the chord from the station to the next
bead, keeps the mean strain of the two taut segments it replaces (the chord is shorter
than their kinked path: a rest-length offset of millimetres over a run,
``extra["reel_offset"]``).

The start is quasi-static: the beads on the straight line at theta0, the line turning at
the dumbbell's rate and reeling with the law, each segment stretched by the tension that
holds the bodies outboard of it on that motion (exact gravity), so that a stiff tether
starts without an axial transient. theta is the angle of the line from the subsatellite to
the station from the local vertical of the whole system's centre of mass, as the other
models report it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits, scaling
from tetherdyn.core.slack import Scan
from tetherdyn.numerics import beads as kern

from .elastic import check_tether
from .gravity import frame_angles
from .manoeuvre import Manoeuvre, SILength, initial_orbit
from .runs import Trajectory, planar_trajectory

#: The most beads (a finer tether needs more steps than any run here can afford).
MAX_BEADS = 1000
#: The densest tether, kg/m (a steel cable 0.4 m thick).
MAX_DENSITY = 1000.0
#: A bead is absorbed when the reel segment's rest length falls to this share of l.
ABSORB_FRACTION = 0.02
#: The reel segment is damped toward critical below this share of l
#: (:func:`tetherdyn.numerics.beads.capture`).
CAPTURE = 0.25
#: The Verlet step over the stiffest axial frequency's period / (2 pi) (stable below 2).
STEP_FACTOR = 0.5
#: Nodes of the length law's table over the reel-in (cubic Hermite in L and L').
TABLE_NODES = 8192
#: Slack intervals kept (beyond, the last one is extended).
MAX_SLACK_INTERVALS = 4096
#: Bead-model body-steps (Verlet steps times bodies) one DOP853 step of ``--max-steps``
#: buys: measured, both cost about the same wall time.
BODY_STEPS_PER_STEP = 5000.0
#: Earth's rotation rate (rad/s; the atmosphere turns with it).
EARTH_ROTATION = 7.292115e-5
#: The TSS tether's diameter, m, and a tether's drag coefficient (a cylinder, free
#: molecular flow).
DIAMETER, DRAG_COEFFICIENT = 2.54e-3, 2.2
#: The exponential atmosphere (Vallado, Fundamentals of Astrodynamics, 4th ed., Table
#: 8-4): base altitude (km), density (kg/m^3), scale height (km).
ATMOSPHERE = np.array([
    (0, 1.225, 7.249), (25, 3.899e-2, 6.349), (30, 1.774e-2, 6.682), (40, 3.972e-3, 7.554),
    (50, 1.057e-3, 8.382), (60, 3.206e-4, 7.714), (70, 8.770e-5, 6.549),
    (80, 1.905e-5, 5.799), (90, 3.396e-6, 5.382), (100, 5.297e-7, 5.877),
    (110, 9.661e-8, 7.263), (120, 2.438e-8, 9.473), (130, 8.484e-9, 12.636),
    (140, 3.845e-9, 16.149), (150, 2.070e-9, 22.523), (180, 5.464e-10, 29.740),
    (200, 2.789e-10, 37.105), (250, 7.248e-11, 45.546), (300, 2.418e-11, 53.628),
    (350, 9.518e-12, 53.298), (400, 3.725e-12, 58.515), (450, 1.585e-12, 60.828),
    (500, 6.967e-13, 63.822), (600, 1.454e-13, 71.835), (700, 3.614e-14, 88.667),
    (800, 1.170e-14, 124.64), (900, 5.245e-15, 181.05), (1000, 3.019e-15, 268.00),
]) * np.array([1e3, 1.0, 1e3])


@dataclass(frozen=True)
class BeadTether:
    """The bead model's tether, checked on construction.

    Attributes
    ----------
    beads : int
        N, the beads between the end bodies (1 .. :data:`MAX_BEADS`).
    density : float
        Linear density rho, kg/m (> 0).
    stiffness : float
        Axial stiffness EA, N.
    damping : float
        The whole tether's damping D, N s/m (as the elastic model's).
    drag : bool
        Atmospheric drag on the beads (exponential atmosphere, :data:`ATMOSPHERE`).
    diameter : float
        Tether diameter for the drag, m.

    Examples
    --------
    >>> BeadTether(20, 8e-3, 1e6).beads
    20
    >>> BeadTether(0, 8e-3, 1e6)
    Traceback (most recent call last):
    ...
    ValueError: --beads must be an integer from 1 to 1000 (the beads between the end bodies), got 0
    """

    beads: int
    density: float
    stiffness: float
    damping: float = 0.0
    drag: bool = False
    diameter: float = DIAMETER

    def __post_init__(self) -> None:
        n = self.beads
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_BEADS:
            raise ValueError(f"--beads must be an integer from 1 to {MAX_BEADS} (the beads "
                             f"between the end bodies), got {_checks.shorten(repr(n))}")
        rho = _checks.finite("--tether-density (kg/m)", self.density)
        if not 0.0 < rho <= MAX_DENSITY:
            raise ValueError(f"--tether-density must be > 0 and at most {MAX_DENSITY:g} kg/m "
                             f"(a massless tether is --elastic alone), got {rho:g} kg/m")
        check_tether(self.stiffness, self.damping)
        _checks.bounded("tether diameter", self.diameter, 1e-6, 1.0, "m")

    def mass(self, m: Manoeuvre) -> float:
        """The tether's mass rho L_i, kg."""
        return self.density * m.length_initial


def absorption_times(m: Manoeuvre, ell: float, beads: int) -> np.ndarray:
    """When each bead reaches the reel (s): L0(t) = (n + :data:`ABSORB_FRACTION`) l for
    n = N, N - 1, ... while that length is above L_f.

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> [round(float(t), 1) for t in absorption_times(m, 5e3, 3)]  # L0 = 15100 m, 10100 m
    [485.9, 1181.1]
    """
    from scipy.optimize import brentq

    law, li = m.length_law(), m.length_initial
    tau_r = float(law.duration)
    out = []
    for n in range(beads, 0, -1):
        target = (n + ABSORB_FRACTION) * ell / li
        if target <= 1.0 / m.ratio:
            break
        tau = brentq(lambda x, v=target: float(law.length(x)) - v, 0.0, tau_r, xtol=1e-13,
                     rtol=1e-15)
        out.append(tau / m.orbit_rate)
    return np.array(out)


def _start(m: Manoeuvre, tether: BeadTether, mass: np.ndarray, ell: float, j2: bool
           ) -> tuple[np.ndarray, np.ndarray]:
    """The quasi-static start: positions and velocities (m, m/s) of the bodies."""
    nb = mass.size
    length = SILength(m)
    L0, L0d, L0dd = length(0.0)
    rest = np.full(nb - 1, ell)
    rest[0] = L0 - (nb - 2) * ell
    X, Y, VX, VY = initial_orbit(m, j2)
    w = VY / X + m.omega0 * m.orbit_rate  # the line's turning rate
    e = np.array([math.cos(m.theta0), math.sin(m.theta0)])  # subsatellite -> station
    M = mass.sum()
    k = 1.5 * scaling.J2_EARTH * scaling.R_EARTH**2 if j2 else 0.0
    strain = np.zeros(nb - 1)
    for _ in range(3):
        down = np.concatenate([[0.0], np.cumsum(rest * (1.0 + strain))])  # from the station
        d = down @ mass / M - down  # along e from the centre of mass
        p = np.array([X, Y]) + d[:, None] * e
        r2 = (p * p).sum(axis=1)
        g = -scaling.MU_EARTH / (r2 * np.sqrt(r2)) * (1.0 + k / r2)
        g_along = g * (p @ e)
        a_cm = g_along @ mass / M
        need = mass * (a_cm - w * w * d - L0dd * mass[0] / M - g_along)
        tension = np.maximum(0.0, np.cumsum(need[::-1])[::-1][1:])  # segment j-1 .. j
        strain = tension / tether.stiffness
    perp = np.array([-e[1], e[0]])
    v = w * d[:, None] * perp
    v[1:] -= L0d * (1.0 + strain[0]) * e  # everything but the station comes in with the reel
    v -= mass @ v / M
    return p.copy(), v + np.array([VX, VY])


def _stops(m: Manoeuvre, absorb: np.ndarray, samples_per_unit: float
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's stops (s), their flags and the sample times (s): the samples as the
    other models take them (:func:`~tetherdyn.fidelity.runs.integrate`), the absorptions
    and the end of the reel-in."""
    t_r = m.t_reel
    t_end = t_r + m.hold / m.orbit_rate
    spu = min(samples_per_unit, limits.MAX_SERIES_SAMPLES / max(1.0, t_end * m.orbit_rate))
    pieces = [np.linspace(0.0, t_r, max(2, math.ceil(t_r * m.orbit_rate * spu) + 1))]
    if t_end > t_r:
        n = max(2, math.ceil((t_end - t_r) * m.orbit_rate * spu) + 1)
        pieces.append(np.linspace(t_r, t_end, n)[1:])
    samples = np.concatenate(pieces)
    stops = np.concatenate([samples, absorb])
    kinds = np.concatenate([np.full(samples.size, kern.RECORD, np.int64),
                            np.full(absorb.size, kern.ABSORB, np.int64)])
    kinds[np.argmin(np.abs(samples - t_r))] |= kern.REEL_END
    order = np.argsort(stops, kind="stable")
    return stops[order], kinds[order], samples


def estimate_steps(m: Manoeuvre, tether: BeadTether, *, step_factor: float = STEP_FACTOR
                   ) -> float:
    """Estimated Verlet steps of a bead run (before it starts): the stiffest axial
    frequency of the chain over the whole run, and the reel segment's stiffening before
    each absorption (integral of sqrt(EA / (m s)) over s).

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=10.0, c=0.184292, theta0=0.1)
    >>> round(estimate_steps(m, BeadTether(20, 8e-3, 1e6)), -4)
    1710000.0
    """
    n = tether.beads
    ell = m.length_initial / (n + 1)
    bead = tether.density * ell
    t_total = m.t_reel + m.hold / m.orbit_rate
    w_chain = math.sqrt(8.0 * tether.stiffness / ell / bead)
    rate = 8.0 * tether.damping * m.length_initial / ell / bead
    steps = t_total * max(w_chain, rate) / step_factor
    absorbed = absorption_times(m, ell, n).size
    speed = max(abs(float(m.length_law().rate(0.0))) * m.length_initial * m.orbit_rate, 1e-9)
    # per absorption: int_0^l sqrt(2 EA / (m s)) ds / |L'| (the reel speed at its fastest)
    steps += absorbed * 2.0 * math.sqrt(2.0 * tether.stiffness * ell / bead) / speed / step_factor
    return steps


def simulate_beads(m: Manoeuvre, tether: BeadTether, *, j2: bool = False,
                   step_factor: float = STEP_FACTOR,
                   samples_per_unit: float = limits.SAMPLES_PER_UNIT,
                   max_steps: float | None = None, progress=None) -> Trajectory:
    """Run the bead model on a manoeuvre.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre (planar: phi0 = phi_rate0 = 0).
    tether : BeadTether
        Beads, density, EA, damping, drag.
    j2 : bool
        Earth's J2 (equatorial).
    step_factor : float
        The Verlet step over 1 / (the stiffest axial frequency) (< 2).
    samples_per_unit : float
        Samples per unit tau of the returned series.
    max_steps : float or None
        Cap on the Verlet steps (None: no cap; a :class:`~tetherdyn.core.limits.WorkLimitError`
        past it).
    progress : callable or None
        ``progress(done, total)`` in units of tau.

    Returns
    -------
    Trajectory
        theta of the end-to-end line; ``tension`` the least segment tension at each sample
        (N), ``tension_min``/``tension_max`` over all segments and steps; slack where any
        segment is shorter than its rest length (crossings located linearly between steps).
        ``extra``: ``positions``, ``velocities`` (samples x bodies x 2, m and m/s; absorbed
        beads ride on the station), ``masses`` (samples x bodies, kg; 0 once absorbed),
        ``tension_reel``, ``tension_end`` (N, the segment at the reel and at the
        subsatellite), ``beads_left``, ``absorbed`` (times, s), ``absorb_before`` and
        ``absorb_after`` (each absorption's (positions, velocities, masses)), ``steps``,
        ``segment`` (l, m), ``tether_mass`` (kg).

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> r = simulate_beads(m, BeadTether(3, 1e-3, 1e5))
    >>> r.model, r.state, r.extra["beads_left"][[0, -1]].tolist()
    ('beads, N = 3, 0.001 kg/m, EA = 100000 N', 'oscillating', [3, 1])
    """
    if m.spatial:
        raise ValueError("the bead model is planar: drop --phi0 and --phi-rate0")
    n = tether.beads
    ell = m.length_initial / (n + 1)
    bead = tether.density * ell
    mass = np.full(n + 2, bead)
    mass[0] = m.mass_a + 0.5 * bead
    mass[-1] = m.mass_b + 0.5 * bead
    pos, vel = _start(m, tether, mass, ell, j2)
    absorb = absorption_times(m, ell, n)
    stops, kinds, samples = _stops(m, absorb, samples_per_unit)
    table, par = _kernel_parameters(m, tether, ell, j2, step_factor)
    drag = np.zeros(n + 2)
    drag[1:-1] = 0.5 * DRAG_COEFFICIENT * tether.diameter * ell
    acc = np.zeros_like(pos)
    ist = np.zeros(7, np.int64)
    ist[kern.I_FIRST] = 1
    fst = np.zeros(9)
    tens = np.zeros(n + 2)
    margin = kern.forces(0.0, False, 0.0, pos, vel, mass, 1, table, par, drag, ATMOSPHERE,
                         acc, tens)
    fst[kern.F_TMIN], fst[kern.F_TMAX] = math.inf, -math.inf
    fst[kern.F_MARGIN] = margin
    if margin <= 0.0:
        ist[kern.I_SLACK] = 1
    out = _Records.empty(samples.size, absorb.size, n + 2)
    cap = math.inf if max_steps is None else float(max_steps)
    span = (m.t_reel + m.hold / m.orbit_rate) * m.orbit_rate
    rec, chunk = 0, 64
    for i in range(0, stops.size, chunk):
        rec = kern.run(stops[i:i + chunk], kinds[i:i + chunk], pos, vel, mass, acc, ist, fst,
                       table, par, drag, ATMOSPHERE, cap, rec, out.pos, out.vel, out.mass,
                       out.ten, out.slack, out.a_pos, out.a_vel, out.a_mass)
        if ist[kern.I_CAPPED]:
            raise limits.WorkLimitError(
                f"the bead model stopped after {ist[kern.I_STEPS]:,} steps at tau = "
                f"{fst[kern.F_T] * m.orbit_rate:.4g} of {span:.4g}, the cap of {cap:.3g}; "
                "raise it with --max-steps N (max_steps= in Python) if you mean it")
        if progress is not None:
            progress(int(fst[kern.F_T] * m.orbit_rate), max(1, math.ceil(span)))
    return _bead_trajectory(m, tether, ell, samples, absorb, out, ist, fst)


def _kernel_parameters(m: Manoeuvre, tether: BeadTether, ell: float, j2: bool,
                       step_factor: float) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's length-law table (L, L' at :data:`TABLE_NODES` + 1 nodes over the
    reel-in) and its parameter vector (the ``kern.P_*`` slots)."""
    law = SILength(m)
    t_nodes = np.linspace(0.0, max(m.t_reel, 1e-9), TABLE_NODES + 1)
    L, Ld, _ = law.arrays(t_nodes, True)
    table = np.ascontiguousarray(np.column_stack([L, Ld]))
    par = np.array([tether.stiffness, tether.damping, ell, m.length_initial / m.ratio,
                    scaling.MU_EARTH,
                    1.5 * scaling.J2_EARTH * scaling.R_EARTH**2 if j2 else 0.0, step_factor,
                    1.0 if tether.drag else 0.0, EARTH_ROTATION, scaling.R_EARTH, 0.0,
                    t_nodes[1] - t_nodes[0], m.t_reel, CAPTURE * ell,
                    0.5 * ABSORB_FRACTION * ell])
    return table, par


@dataclass(frozen=True)
class _Records:
    """The kernel's output buffers (filled in place): at each sample the bodies' positions
    and velocities (m, m/s), masses (kg) and the tensions (least, reel, end; N); the slack
    intervals (s); each absorption's bodies before and after it."""

    pos: np.ndarray
    vel: np.ndarray
    mass: np.ndarray
    ten: np.ndarray
    slack: np.ndarray
    a_pos: np.ndarray
    a_vel: np.ndarray
    a_mass: np.ndarray

    @classmethod
    def empty(cls, ns: int, na: int, nb: int) -> _Records:
        """Zeroed buffers of ``ns`` samples and ``na`` absorptions of ``nb`` bodies."""
        return cls(np.zeros((ns, nb, 2)), np.zeros((ns, nb, 2)), np.zeros((ns, nb)),
                   np.zeros((ns, 3)), np.zeros((MAX_SLACK_INTERVALS, 2)),
                   np.zeros((na, 2, nb, 2)), np.zeros((na, 2, nb, 2)), np.zeros((na, 2, nb)))


def _bead_trajectory(m: Manoeuvre, tether: BeadTether, ell: float, samples: np.ndarray,
                     absorb: np.ndarray, out: _Records, ist: np.ndarray,
                     fst: np.ndarray) -> Trajectory:
    """The finished run as a :class:`Trajectory` (:func:`simulate_beads`' Returns): theta
    of the end-to-end line from the vertical of the whole system's centre of mass, the
    slack intervals in tau, the tension extremes and the ``extra`` series."""
    s_pos, s_vel, s_mass, s_ten = out.pos, out.vel, out.mass, out.ten
    intervals = [(float(a), float(b)) for a, b in out.slack[:ist[kern.I_NSLACK]]]
    if ist[kern.I_SLACK]:
        intervals.append((float(fst[kern.F_SLACK_START]), float(fst[kern.F_T])))
    intervals = [(a * m.orbit_rate, b * m.orbit_rate) for a, b in intervals]
    total = s_mass.sum(axis=1)
    cm = np.einsum("sb,sbk->sk", s_mass, s_pos) / total[:, None]
    cv = np.einsum("sb,sbk->sk", s_mass, s_vel) / total[:, None]
    nu, nu_dot = frame_angles(cm[:, 0], cm[:, 1], cv[:, 0], cv[:, 1])
    rho = s_pos[:, 0] - s_pos[:, -1]
    drho = s_vel[:, 0] - s_vel[:, -1]
    phi = np.unwrap(np.arctan2(rho[:, 1], rho[:, 0]))
    dphi = (rho[:, 0] * drho[:, 1] - rho[:, 1] * drho[:, 0]) / (rho * rho).sum(axis=1)
    ext = Scan(float(fst[kern.F_TMIN]), float(fst[kern.F_TMIN_T]) * m.orbit_rate,
               float(fst[kern.F_TMAX]), float(fst[kern.F_TMAX_T]) * m.orbit_rate, intervals)
    extra = {"positions": s_pos, "velocities": s_vel, "masses": s_mass,
             "tension_reel": s_ten[:, 1], "tension_end": s_ten[:, 2],
             "beads_left": (s_mass[:, 1:-1] > 0).sum(axis=1), "absorbed": absorb,
             "absorb_before": (out.a_pos[:, 0], out.a_vel[:, 0], out.a_mass[:, 0]),
             "absorb_after": (out.a_pos[:, 1], out.a_vel[:, 1], out.a_mass[:, 1]),
             "steps": int(ist[kern.I_STEPS]), "segment": ell,
             "reel_offset": float(fst[kern.F_OFFSET]),
             "tether_mass": tether.mass(m)}
    name = f"beads, N = {tether.beads}, {tether.density:g} kg/m, EA = {tether.stiffness:g} N"
    return planar_trajectory(name, m, samples, phi - nu, (dphi - nu_dot) / m.orbit_rate,
                             s_ten[:, 0], ext, intervals, int(ist[kern.I_STEPS]), extra,
                             rigid=False)


def run_chain(pos: np.ndarray, vel: np.ndarray, mass: np.ndarray, ell: float,
              stiffness: float, times: np.ndarray, *, gravity: bool = True,
              step_factor: float = STEP_FACTOR) -> tuple[np.ndarray, np.ndarray]:
    """The bead kernel on a chain of fixed rest length l per segment (no reel, no
    absorption, no damping): bodies 0 .. n-1 in a row, segments between neighbours.

    Parameters
    ----------
    pos, vel : ndarray
        (bodies, 2) positions (m) and velocities (m/s) at t = 0 (not changed).
    mass : ndarray
        (bodies,) masses, kg.
    ell : float
        Rest length of every segment, m.
    stiffness : float
        EA, N.
    times : ndarray
        Increasing output times > 0, s.
    gravity : bool
        Inverse-square gravity of the Earth (False: none, a free chain).
    step_factor : float
        As :func:`simulate_beads`.

    Returns
    -------
    (ndarray, ndarray)
        Positions and velocities at ``times``, (times, bodies, 2).

    Examples
    --------
    >>> p = np.array([[0.0, 0.0], [11.0, 0.0]])  # one segment of 10 m stretched by 1 m
    >>> x, v = run_chain(p, np.zeros((2, 2)), np.ones(2), 10.0, 20.0, np.array([0.5]),
    ...                  gravity=False, step_factor=0.01)
    >>> round(float(v[0, 0, 0]), 3)  # k = 2 N/m, omega = 2 rad/s: 0.5 omega sin(omega t)
    0.841
    """
    pos, vel = np.array(pos, float), np.array(vel, float)
    mass = np.array(mass, float)
    nb = mass.size
    times = np.asarray(times, float)
    table = np.zeros((2, 2))
    par = np.zeros(15)
    par[[kern.P_EA, kern.P_ELL, kern.P_LF, kern.P_FACTOR, kern.P_H, kern.P_CAPTURE]] = (
        stiffness, ell, (nb - 1) * ell, step_factor, 1.0, 0.0)
    par[kern.P_MU] = scaling.MU_EARTH if gravity else 0.0
    acc, tens = np.zeros_like(pos), np.zeros(nb)
    ist = np.zeros(7, np.int64)
    ist[kern.I_FIRST], ist[kern.I_HOLD] = 1, 1
    fst = np.zeros(9)
    fst[kern.F_TMIN], fst[kern.F_TMAX] = math.inf, -math.inf
    none = np.zeros(nb)
    fst[kern.F_MARGIN] = kern.forces(0.0, True, 0.0, pos, vel, mass, 1, table, par, none,
                                     ATMOSPHERE, acc, tens)
    out_p, out_v = np.zeros((times.size, nb, 2)), np.zeros((times.size, nb, 2))
    kern.run(times, np.full(times.size, kern.RECORD, np.int64), pos, vel, mass, acc, ist, fst,
             table, par, none, ATMOSPHERE, math.inf, 0, out_p, out_v, np.zeros((times.size, nb)),
             np.zeros((times.size, 3)), np.zeros((MAX_SLACK_INTERVALS, 2)),
             np.zeros((1, 2, nb, 2)), np.zeros((1, 2, nb, 2)), np.zeros((1, 2, nb)))
    return out_p, out_v
