"""What the higher-fidelity models share: the manoeuvre, its length law in SI time, the
initial orbit, gravity, and the result type."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits, scaling
from tetherdyn.core.laws import LengthLaw, make_law
from tetherdyn.core.slack import Dense, Scan, merge, scan


@dataclass(frozen=True)
class Manoeuvre:
    """A reel-in in SI units with the core's nondimensional law (c~, R): the input of every
    higher-fidelity model. Checked on construction (the orbit and the pair by
    :func:`tetherdyn.core.checks.tethered_pair`, the bound the mission design shares).

    ``altitude`` is that of a circular orbit, or of the perigee when ``eccentricity`` > 0;
    Omega0 (:attr:`omega`) is the mean motion of that orbit, tau = Omega0 t.

    Attributes
    ----------
    altitude : float
        Circular-orbit (or perigee) altitude, m.
    mass_a, mass_b : float
        End masses, kg.
    length_initial : float
        Initial tether length L_i, m.
    ratio : float
        R = L_i / L_f (> 1: a retrieval).
    c : float
        Nondimensional reel rate c~ = c / Omega0 (> 0).
    theta0 : float
        Initial angle from the local vertical, rad.
    omega0 : float
        Initial d theta / d tau (nondimensional).
    eccentricity : float
        Orbit eccentricity; the reel-in starts at perigee.
    law : str
        ``"exponential"`` or ``"uniform"``.
    hold : float
        Nondimensional hold after the reel-in (default two orbits, 4 pi).
    stop_ramp : float
        Nondimensional duration of the smooth stop (0: abrupt), see :mod:`tetherdyn.core.laws`.
    phi0 : float
        Initial angle out of the orbital plane (rad, toward the orbit normal); with
        ``phi_rate0`` nonzero, validate runs the 3-D models.
    phi_rate0 : float
        Initial d phi / d tau (nondimensional).

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> round(m.omega, 10), round(m.t_reel, 3), round(m.m_bar, 3)
    (0.0011568736, 1198.311, 497.512)
    """

    altitude: float
    mass_a: float
    mass_b: float
    length_initial: float
    ratio: float
    c: float
    theta0: float
    omega0: float = 0.0
    eccentricity: float = 0.0
    law: str = "exponential"
    hold: float = 4 * math.pi
    """Nondimensional hold after the reel-in (default two orbits)."""
    stop_ramp: float = 0.0
    """Nondimensional duration of the smooth stop (0: abrupt), see :mod:`tetherdyn.core.laws`."""
    phi0: float = 0.0
    """Initial angle out of the orbital plane (rad, toward the orbit normal); with
    ``phi_rate0`` nonzero, validate runs the 3-D models."""
    phi_rate0: float = 0.0
    """Initial d phi / d tau (nondimensional)."""

    def __post_init__(self) -> None:
        _checks.reel_in(self.c, self.ratio)
        if self.c <= 0 or self.ratio <= 1:
            raise ValueError("validate checks retrievals: c~ > 0 and ratio R > 1")
        li = _checks.positive("initial length (m)", self.length_initial)
        # the bounds the mission design checks too (one source: tetherdyn.core.limits)
        _checks.tethered_pair(self.altitude, self.mass_a, self.mass_b, li, li / self.ratio)
        _checks.angle("theta0", self.theta0)
        _checks.rate("omega0", self.omega0)
        e = _checks.finite("eccentricity", self.eccentricity)
        if not 0.0 <= e <= limits.MAX_ECCENTRICITY:
            raise ValueError(f"eccentricity must be in [0, {limits.MAX_ECCENTRICITY:g}] (above, "
                             f"the perigee pass is too brief to integrate), got {e!r}")
        _checks.duration("hold", self.hold)
        if abs(_checks.finite("phi0", self.phi0)) > 0.5 * math.pi:
            raise ValueError(f"phi0 must be in [-pi/2, pi/2], got {self.phi0!r}")
        _checks.rate("phi_rate0", self.phi_rate0)
        self.length_law()  # checks the stop ramp against the reel-in duration

    @classmethod
    def from_mission(cls, mission: Any, *, eccentricity: float = 0.0, phi0: float = 0.0,
                     phi_rate0: float = 0.0) -> Manoeuvre:
        """The manoeuvre of a design :class:`~tetherdyn.mission.design.Mission`, the same object
        the mission design takes, on an orbit whose perigee is at ``mission.altitude``.

        The mission's SI rates and durations are made nondimensional with the orbit's mean
        motion n: c~ = c / n (c = ln R / t_r or ``mission.rate``), theta'(0) = omega0 / n,
        the hold and the stop ramp times n. A mission without ``theta0`` starts at the
        lower equilibrium of c~ (the recommended start); without ``hold``, the default
        (two orbits).

        Parameters
        ----------
        mission : Mission
            The retrieval (circular-orbit fields; the altitude becomes the perigee's).
        eccentricity : float
            Orbit eccentricity, 0 to :data:`~tetherdyn.core.limits.MAX_ECCENTRICITY`.
        phi0 : float
            Initial out-of-plane angle, rad.
        phi_rate0 : float
            Initial d phi / d tau (nondimensional).

        Returns
        -------
        Manoeuvre

        Examples
        --------
        >>> from tetherdyn.mission.design import Mission
        >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
        ...             length_initial="20 km", length_final="2 km", duration="3 h")
        >>> man = Manoeuvre.from_mission(m)
        >>> round(man.c, 6), man.ratio, round(man.t_reel, 6)
        (0.184292, 10.0, 10800.0)
        """
        from tetherdyn.core.equilibria import equilibria
        from tetherdyn.mission.design import check_mission, nondimensional

        m = check_mission(mission)
        n = mean_motion(m.altitude, eccentricity)
        _, rate, _, ratio = nondimensional(m)
        ct = rate / n
        theta0 = m.theta0
        if theta0 is None:
            eqs = equilibria(ct)
            theta0 = eqs[0].theta if eqs else 0.0
        extra = {} if m.hold is None else {"hold": m.hold * n}
        return cls(altitude=m.altitude, mass_a=m.mass_a, mass_b=m.mass_b,
                   length_initial=m.length_initial, ratio=ratio, c=ct, theta0=theta0,
                   omega0=m.omega0 / n, eccentricity=eccentricity, law=m.law,
                   stop_ramp=m.stop_ramp * n, phi0=phi0, phi_rate0=phi_rate0, **extra)

    @property
    def perigee(self) -> float:
        """Perigee radius R_E + altitude, m."""
        return scaling.R_EARTH + self.altitude

    @property
    def semi_major(self) -> float:
        """Semi-major axis r_p / (1 - e), m."""
        return self.perigee / (1.0 - self.eccentricity)

    @property
    def omega(self) -> float:
        """Mean motion Omega0 = sqrt(mu / a^3), rad/s."""
        return mean_motion(self.altitude, self.eccentricity)

    @property
    def m_bar(self) -> float:
        """Reduced mass m_a m_b / (m_a + m_b), kg."""
        return scaling.reduced_mass(self.mass_a, self.mass_b)

    @property
    def spatial(self) -> bool:
        """True when the start leaves the orbital plane (the 3-D models run)."""
        return self.phi0 != 0.0 or self.phi_rate0 != 0.0

    def length_law(self) -> LengthLaw:
        """The nondimensional length law (:func:`tetherdyn.core.laws.make_law`)."""
        return make_law(self.law, self.c, self.ratio, self.stop_ramp)

    @property
    def t_reel(self) -> float:
        """Reel-in time t_r (the law's duration over Omega0), s."""
        return self.length_law().duration / self.omega


def mean_motion(altitude: float, eccentricity: float = 0.0) -> float:
    """Mean motion n = sqrt(mu / a^3) of the orbit with perigee ``altitude``, a = r_p / (1 - e).

    Parameters
    ----------
    altitude : float
        Perigee altitude, m.
    eccentricity : float
        Eccentricity, 0 <= e < 1.

    Returns
    -------
    float
        n, rad/s.

    Examples
    --------
    >>> round(mean_motion(300e3), 10)  # the circular orbit's Omega
    0.0011568736
    """
    a = (scaling.R_EARTH + altitude) / (1.0 - eccentricity)
    return math.sqrt(scaling.MU_EARTH / a**3)


class SILength:
    """L(t), L'(t), L''(t) in SI from a nondimensional law, held at L_f after t_r.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre whose law, L_i and Omega0 are used.

    Attributes
    ----------
    t_r : float
        Reel-in time, s.

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> length = SILength(m)
    >>> [round(x, 6) for x in length(0.0)]  # L (m), L' (m/s), L'' (m/s^2) at the start
    [20000.0, -11.568736, 0.006692]
    >>> length(1e4)[0]  # held at L_f
    10000.0
    """

    def __init__(self, m: Manoeuvre) -> None:
        self.law, self.li, self.om = m.length_law(), m.length_initial, m.omega
        self.t_r = self.law.duration / self.om

    def __call__(self, t: float) -> tuple[float, float, float]:
        if t >= self.t_r:
            return self.li / self.law.ratio, 0.0, 0.0
        tau = t * self.om
        return (self.li * float(self.law.length(tau)),
                self.li * self.om * float(self.law.rate(tau)),
                self.li * self.om**2 * float(self.law.accel(tau)))

    def arrays(self, t: np.ndarray, reel: bool | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(L, L', L'') at an array of times t (s), vectorised; as ``__call__`` by default.

        ``reel`` True takes the law up to and including t_r (its left limit there), False
        the hold, so that each piece of a run sees its own side of the jump at t_r.
        """
        t = np.asarray(t, dtype=float)
        reel = t < self.t_r if reel is None else np.full(t.shape, bool(reel))
        tau = np.where(reel, t, 0.0) * self.om
        return (np.where(reel, self.li * self.law.length(tau), self.li / self.law.ratio),
                np.where(reel, self.li * self.om * self.law.rate(tau), 0.0),
                np.where(reel, self.li * self.om**2 * self.law.accel(tau), 0.0))


def gravity(x: float, y: float, j2: bool) -> tuple[float, float]:
    """Acceleration of inverse-square gravity (plus J2 in the equatorial plane).

    In the equatorial plane (z = 0) the J2 term is radial: the factor
    1 + (3/2) J2 (R_E / r)^2 multiplies the point-mass term.

    Parameters
    ----------
    x, y : float or ndarray
        Position in the orbit (equatorial) plane, m.
    j2 : bool
        Add Earth's J2.

    Returns
    -------
    (float, float)
        The acceleration (x, y), m/s^2.

    Examples
    --------
    >>> gx, gy = gravity(6678137.0, 0.0, False)  # -mu / r^2 at 300 km
    >>> round(gx, 6), gy
    (-8.937728, -0.0)
    """
    r2 = x * x + y * y
    # math.sqrt for the integrator's scalars (fast), np.sqrt for arrays (vectorised tension)
    r = math.sqrt(r2) if isinstance(r2, float) else np.sqrt(r2)
    k = -scaling.MU_EARTH / (r2 * r)
    if j2:
        k *= 1.0 + 1.5 * scaling.J2_EARTH * scaling.R_EARTH**2 / r2
    return k * x, k * y


def pair_gravity(X: float, Y: float, rx: float, ry: float, m: Manoeuvre, j2: bool
                 ) -> tuple[float, float, float, float]:
    """Gravity on the pair with CM (X, Y) and tether vector rho = r_a - r_b = (rx, ry).

    Returns the CM's acceleration (m_a g_a + m_b g_b) / M and the differential gravity
    dg = g_a - g_b, with r_a = R + (m_b/M) rho and r_b = R - (m_a/M) rho.

    Parameters
    ----------
    X, Y : float
        Centre of mass, m.
    rx, ry : float
        Tether vector, m.
    m : Manoeuvre
        For the masses.
    j2 : bool
        Add Earth's J2.

    Returns
    -------
    (float, float, float, float)
        CM acceleration (x, y) and differential gravity (x, y), m/s^2.

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> ax, ay, dgx, dgy = pair_gravity(6678137.0, 0.0, 20e3, 0.0, m, False)
    >>> round(dgx / (2 * m.omega**2 * 20e3), 2)  # radial gravity gradient 2 mu L / r^3
    1.0
    """
    M = m.mass_a + m.mass_b
    fa, fb = m.mass_b / M, m.mass_a / M
    gax, gay = gravity(X + fa * rx, Y + fa * ry, j2)
    gbx, gby = gravity(X - fb * rx, Y - fb * ry, j2)
    return ((m.mass_a * gax + m.mass_b * gbx) / M, (m.mass_a * gay + m.mass_b * gby) / M,
            gax - gbx, gay - gby)


def wrap(theta: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to [-pi/2, pi/2): theta and theta + pi are one dumbbell orientation.

    Parameters
    ----------
    theta : float or ndarray
        Angles, rad.

    Returns
    -------
    ndarray
        The wrapped angles, rad.

    Examples
    --------
    >>> [round(float(x), 6) for x in wrap([0.1, 3.0, -2.0])]
    [0.1, -0.141593, 1.141593]
    """
    return np.mod(np.asarray(theta) + math.pi / 2, math.pi) - math.pi / 2


@dataclass
class Trajectory:
    """A model's run in the reduced model's terms (tau = Omega0 t, theta rad).

    Attributes
    ----------
    model : str
        The model's name.
    tau : ndarray
        Sample times, nondimensional.
    theta : ndarray
        Continuous (unwrapped) angle of the tether from the local vertical of the CM, rad.
    omega : ndarray
        d theta / d tau.
    tension : ndarray
        Tension, N.
    tau_reel : float
        End of the reel-in, nondimensional.
    theta_end, omega_end : float
        Angle (rad) and rate at the end of the reel-in.
    state : str
        "spinning" if |theta| reached pi/2 during the hold, else "oscillating".
    slack_intervals : list of (float, float)
        Intervals (tau) where the tether was slack (exact, :mod:`tetherdyn.core.slack`).
    tension_max, tension_min : float
        Exact extremes of the tension, N (a minimum <= 0 for a rigid model means slack).
    tension_min_tau, tension_max_tau : float
        Where they occur, tau.
    nfev : int
        Right-hand-side evaluations.
    extra : dict
        Model-specific series.

    Examples
    --------
    >>> import numpy as np
    >>> t = Trajectory("x", np.zeros(2), np.zeros(2), np.zeros(2), np.ones(2), 1.0, 0.0,
    ...                0.0, "oscillating")
    >>> t.state, t.slack_intervals
    ('oscillating', [])
    """

    model: str
    tau: np.ndarray
    theta: np.ndarray
    """Continuous (unwrapped) angle of the tether from the local vertical of the CM."""
    omega: np.ndarray
    """d theta / d tau."""
    tension: np.ndarray
    """Tension, N."""
    tau_reel: float
    theta_end: float
    omega_end: float
    state: str
    """"spinning" if |theta| reached pi/2 during the hold, else "oscillating"."""
    slack_intervals: list[tuple[float, float]] = field(default_factory=list)
    """Intervals (tau) where the tether was slack (exact, :mod:`tetherdyn.core.slack`)."""
    tension_max: float = math.nan
    """Exact maximum of the tension, N."""
    tension_min: float = math.nan
    """Exact minimum of the tension, N (<= 0 for a rigid model means slack)."""
    tension_min_tau: float = math.nan
    nfev: int = 0
    tension_max_tau: float = math.nan
    """tau of the exact tension maximum."""
    extra: dict[str, np.ndarray] = field(default_factory=dict, repr=False)


def hold_state(tau: np.ndarray, theta: np.ndarray, tau_reel: float) -> str:
    """The one verdict all models share: did |theta| reach pi/2 during the hold?

    For the circular dumbbell this is the energy test (E > 3/2 passes the top, E < 3/2
    librates with amplitude < pi/2), given a hold long enough to reach the top.

    Parameters
    ----------
    tau : ndarray
        Sample times, nondimensional.
    theta : ndarray
        Unwrapped angles, rad.
    tau_reel : float
        End of the reel-in.

    Returns
    -------
    str
        "spinning" or "oscillating".

    Examples
    --------
    >>> import numpy as np
    >>> tau = np.linspace(0, 2, 5)
    >>> hold_state(tau, np.array([0.1, 0.2, 0.3, 0.2, 0.1]), 1.0)
    'oscillating'
    >>> hold_state(tau, np.array([0.1, 0.2, 0.3, 1.0, 2.0]), 1.0)
    'spinning'
    """
    held = tau > tau_reel
    if not held.any():
        return "oscillating" if abs(float(wrap(theta[-1]))) < math.pi / 2 else "spinning"
    start = theta[np.argmax(held) - 1] if np.argmax(held) > 0 else theta[0]
    k = round(float(start) / math.pi)  # the libration centre: 0 or a multiple of pi
    excursion = np.max(np.abs(theta[held] - k * math.pi))
    return "spinning" if excursion >= math.pi / 2 else "oscillating"


def scan_pieces(pieces: list, fun, m: Manoeuvre, *, deriv=None) -> Scan:
    """Exact extremes and ``f <= 0`` intervals of ``fun`` over the pieces that
    :func:`integrate` recorded.

    Parameters
    ----------
    pieces : list
        (solution, t0, t1) of each piece.
    fun : callable
        ``fun(t, state, reel)``, vectorised: t in s, state (n, t.size), ``reel`` True on the
        reel-in piece.
    m : Manoeuvre
        For Omega0.
    deriv : callable or None
        d fun / dt with the same signature, if known.

    Returns
    -------
    tetherdyn.core.slack.Scan
        minimum, maximum (in fun's units), their times and the intervals, in tau = Omega0 t.

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> pieces = []
    >>> f = lambda t, y: [0.0]
    >>> _ = integrate(f, [1.0], m, rtol=1e-10, atol=1e-12, pieces=pieces)
    >>> s = scan_pieces(pieces, lambda t, y, reel: y[0] - 0.5, m)
    >>> round(s.minimum, 12), s.intervals
    (0.5, [])
    """
    parts = []
    for sol, a, _ in pieces:
        dense, reel = Dense(sol.sol), a == 0.0
        parts.append(scan(lambda t, d=dense, r=reel: fun(t, d(t), r), sol.t,
                          deriv=None if deriv is None else
                          (lambda t, d=dense, r=reel: deriv(t, d(t), r))))
    out = merge(parts)
    out.intervals = [(a * m.omega, b * m.omega) for a, b in out.intervals]
    out.minimum_t *= m.omega
    out.maximum_t *= m.omega
    return out



def initial_orbit(m: Manoeuvre, j2: bool) -> tuple[float, float, float, float]:
    """CM at perigee on the x axis: (x, y, vx, vy). A circular orbit with J2 gets the
    circular speed sqrt(mu/r (1 + 3/2 J2 (R_E/r)^2)) so that it stays circular.

    Parameters
    ----------
    m : Manoeuvre
        Its perigee and eccentricity.
    j2 : bool
        With Earth's J2.

    Returns
    -------
    (float, float, float, float)
        Position (m) and velocity (m/s).

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> x, y, vx, vy = initial_orbit(m, False)
    >>> round(vy / x, 10) == round(m.omega, 10)  # circular: v = Omega r
    True
    """
    rp = m.perigee
    if j2 and m.eccentricity == 0.0:
        v = math.sqrt(scaling.MU_EARTH / rp * (1 + 1.5 * scaling.J2_EARTH *
                                                 (scaling.R_EARTH / rp) ** 2))
    else:
        v = math.sqrt(scaling.MU_EARTH * (1.0 + m.eccentricity) / rp)
    return rp, 0.0, 0.0, v


def estimate_steps(m: Manoeuvre, *, stiffness: float | None = None,
                   damping: float = 0.0) -> float:
    """Estimated DOP853 steps of a higher-fidelity run of ``m`` (before running it).

    The orbit: :data:`~tetherdyn.core.limits.VALIDATE_STEPS_PER_ORBIT` per orbit, times
    (1 - e)^-3 on an elliptic one; the radians the tether turns, as estimated for the
    reduced model (:func:`tetherdyn.dynamics.trajectory.estimate_steps`); an elastic tether's
    axial oscillation (frequency sqrt(EA / (m_bar L_f))) and damping (rate D / m_bar) resolved
    in every orbit.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre.
    stiffness : float or None
        Elastic tether's EA, N (None: rigid).
    damping : float
        Elastic tether's damping D, N s/m.

    Returns
    -------
    float
        Estimated steps.

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> round(estimate_steps(m)), round(estimate_steps(m, stiffness=1e7))
    (30, 1502)
    """
    from tetherdyn.dynamics.trajectory import estimate_steps as rotation

    orbits = (m.length_law().duration + m.hold) / (2.0 * math.pi)
    steps = limits.VALIDATE_STEPS_PER_ORBIT * orbits / (1.0 - m.eccentricity) ** 3
    turned = rotation(m.c, m.ratio, m.omega0, m.hold) - rotation(m.c, m.ratio, 0.0, m.hold)
    steps += limits.VALIDATE_STEPS_PER_RADIAN / limits.STEPS_PER_RADIAN * turned
    if stiffness is not None:
        axial = math.sqrt(stiffness / (m.m_bar * m.length_initial / m.ratio)) / m.omega
        steps += orbits * limits.ELASTIC_STEPS_PER_AXIAL_CYCLE * axial
        period = 2.0 * math.pi / m.omega
        steps += orbits * limits.ELASTIC_STEPS_PER_DAMPING_TIME * period * damping / m.m_bar
    return steps


def integrate(fun, y0: list[float], m: Manoeuvre, *, rtol: float, atol, events=None,
              samples_per_unit: float = 20.0, pieces: list | None = None,
              budget: limits.Budget | None = None):
    """Integrate the reel-in (0 .. t_r) and the hold in two pieces (the law's L'' jumps at
    t_r) with scipy's DOP853.

    Parameters
    ----------
    fun : callable
        Right-hand side ``fun(t, y)``, t in s.
    y0 : list of float
        Initial state.
    m : Manoeuvre
        Its t_r and hold.
    rtol, atol : float or array
        Tolerances.
    events : list or None
        solve_ivp events.
    samples_per_unit : float
        Samples per unit tau of the returned series.
    pieces : list or None
        Receives (solution, t0, t1) of each piece, for :func:`scan_pieces`.
    budget : tetherdyn.core.limits.Budget or None
        Counts the evaluations and stops a run past its cap.

    Returns
    -------
    (ndarray, ndarray, int, list)
        Sample times (s), states, evaluations, event times per event.

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> t, y, nfev, _ = integrate(lambda t, y: [1.0], [0.0], m, rtol=1e-10, atol=1e-12)
    >>> round(float(y[0, -1] - t[-1]), 9)  # y' = 1 from 0
    0.0
    """
    from scipy.integrate import solve_ivp

    t_r = m.t_reel
    t_end = t_r + m.hold / m.omega
    if budget is not None:
        fun = budget.wrap(fun)
    samples_per_unit = min(samples_per_unit,
                           limits.MAX_SERIES_SAMPLES / max(1.0, (t_end * m.omega)))
    ts, ys, nfev = [], [], 0
    ev_times: list[list[float]] = [[] for _ in (events or [])]
    y = list(y0)
    for k, (a, b) in enumerate(((0.0, t_r), (t_r, t_end))):
        if b <= a:
            continue
        sol = solve_ivp(fun, (a, b), y, method="DOP853", rtol=rtol, atol=atol,
                        dense_output=True, events=events)
        if sol.status != 0:
            raise RuntimeError(f"integration failed: {sol.message}")
        nfev += sol.nfev
        if pieces is not None:
            pieces.append((sol, a, b))
        for i, te in enumerate(sol.t_events or []):
            ev_times[i].extend(float(x) for x in te)
        n = max(2, math.ceil((b - a) * m.omega * samples_per_unit) + 1)
        t = np.linspace(a, b, n)
        if k == 1:
            t = t[1:]
        ts.append(t)
        ys.append(sol.sol(t))
        y = list(sol.y[:, -1])
    return np.concatenate(ts), np.concatenate(ys, axis=1), nfev, ev_times


def run_model(what: str, f, s0: list[float], m: Manoeuvre, *, rtol: float, atol,
              samples_per_unit: float, max_steps: float | None, progress=None
              ) -> tuple[np.ndarray, np.ndarray, int, list]:
    """Integrate a two-mass model over the reel-in and the hold within a step budget.

    Parameters
    ----------
    what : str
        The model, for the budget's messages ("the elastic model").
    f : callable
        Right-hand side ``f(t, state)``, SI.
    s0 : list of float
        Initial state.
    m : Manoeuvre
        The manoeuvre.
    rtol, atol : float or array
        DOP853 tolerances.
    samples_per_unit : float
        Samples per unit tau of the returned series.
    max_steps : float or None
        Cap on the DOP853 steps (None: no cap); a run past it is a
        :class:`~tetherdyn.core.limits.WorkLimitError` (a ValueError).
    progress : callable or None
        ``progress(done, total)`` in units of tau.

    Returns
    -------
    t : ndarray
        Sample times, s.
    s : ndarray
        States at ``t``.
    nfev : int
        Right-hand-side evaluations.
    pieces : list
        (solution, t0, t1) of the reel-in and the hold, for :func:`scan_pieces`.

    Examples
    --------
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> t, s, nfev, pieces = run_model("a test", lambda t, y: [-1e-3 * y[0]], [1.0], m, rtol=1e-10,
    ...                                atol=1e-12, samples_per_unit=20.0, max_steps=1e4)
    >>> import math; round(float(s[0, -1]) / math.exp(-1e-3 * t[-1]), 8), len(pieces)
    (1.0, 2)
    """
    max_steps = limits.check_cap("max_steps", max_steps)
    span = m.length_law().duration + m.hold
    budget = limits.Budget(what, max_steps, "DOP853", span, progress, scale=m.omega)
    pieces: list = []
    t, s, nfev, _ = integrate(f, s0, m, rtol=rtol, atol=atol,
                              samples_per_unit=samples_per_unit, pieces=pieces,
                              budget=budget)
    return t, s, nfev, pieces


def planar_trajectory(model: str, m: Manoeuvre, t: np.ndarray, theta: np.ndarray,
                      omega: np.ndarray, tension: np.ndarray, ext: Scan,
                      slack_intervals: list[tuple[float, float]], nfev: int,
                      extra: dict[str, np.ndarray]) -> Trajectory:
    """The :class:`Trajectory` of a planar two-mass run: t (s) made tau = Omega0 t, the end
    of the reel-in sampled nearest tau_r, the hold's verdict (:func:`hold_state`), and the
    exact tension extremes of ``ext``.

    Parameters
    ----------
    model : str
        The model's name.
    m : Manoeuvre
        The manoeuvre.
    t : ndarray
        Sample times, s.
    theta, omega : ndarray
        Angle (rad) and d theta / d tau at ``t``.
    tension : ndarray
        Tension at ``t``, N.
    ext : tetherdyn.core.slack.Scan
        Exact tension extremes (N; tau from :func:`scan_pieces`).
    slack_intervals : list of (float, float)
        Slack intervals, tau.
    nfev : int
        Right-hand-side evaluations.
    extra : dict
        Model-specific series.

    Returns
    -------
    Trajectory

    Examples
    --------
    >>> from tetherdyn.fidelity.inertial import simulate_inertial
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> simulate_inertial(m).state  # built by planar_trajectory
    'oscillating'
    """
    tau = t * m.omega
    tau_r = m.t_reel * m.omega
    i = int(np.argmin(np.abs(tau - tau_r)))
    return Trajectory(model=model, tau=tau, theta=theta, omega=omega, tension=tension,
                      tau_reel=tau_r, theta_end=float(theta[i]), omega_end=float(omega[i]),
                      state=hold_state(tau, theta, tau_r), slack_intervals=slack_intervals,
                      tension_max=ext.maximum, tension_min=ext.minimum,
                      tension_min_tau=ext.minimum_t, tension_max_tau=ext.maximum_t,
                      nfev=nfev, extra=extra)


def frame_angles(x: np.ndarray, y: np.ndarray, vx: np.ndarray, vy: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(nu, nu_dot): the CM's polar angle (unwrapped) and its rate.

    Parameters
    ----------
    x, y : ndarray
        CM position, m.
    vx, vy : ndarray
        CM velocity, m/s.

    Returns
    -------
    (ndarray, ndarray)
        nu (rad) and d nu / dt (rad/s).

    Examples
    --------
    >>> import numpy as np
    >>> nu, nu_dot = frame_angles(np.array([1.0, 0.0]), np.array([0.0, 1.0]),
    ...                           np.array([0.0, -2.0]), np.array([2.0, 0.0]))
    >>> [round(float(v), 6) for v in nu], [float(v) for v in nu_dot]
    ([0.0, 1.570796], [2.0, 2.0])
    """
    nu = np.unwrap(np.arctan2(y, x))
    return nu, (x * vy - y * vx) / (x * x + y * y)
