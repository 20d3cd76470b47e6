"""What the higher-fidelity models share: the manoeuvre, its length law in SI time, the
initial orbit, gravity, and the result type."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits, scaling
from tetherdyn.core.laws import LengthLaw, make_law
from tetherdyn.core.slack import Dense, Scan, merge, scan


@dataclass(frozen=True)
class Manoeuvre:
    """A reel-in in SI units with the core's nondimensional law (c~, R).

    ``altitude`` is that of a circular orbit, or of the perigee when ``eccentricity`` > 0;
    Omega0 is the mean motion of that orbit.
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
        alt = _checks.finite("altitude (m)", self.altitude)
        if alt < limits.MIN_ALTITUDE:
            raise ValueError(f"altitude must be >= 100 km, got {alt / 1e3:g} km")
        if alt > limits.MAX_ALTITUDE:
            raise ValueError(f"altitude must be at most {limits.MAX_ALTITUDE / 1e3:g} km (the "
                             "Moon's distance; the models have Earth's gravity only), got "
                             f"{alt:g} m")
        _checks.bounded("mass_a (kg)", self.mass_a, limits.MIN_MASS, limits.MAX_MASS, "kg")
        _checks.bounded("mass_b (kg)", self.mass_b, limits.MIN_MASS, limits.MAX_MASS, "kg")
        li = _checks.positive("initial length (m)", self.length_initial)
        _checks.reel_in(self.c, self.ratio)
        if self.c <= 0 or self.ratio <= 1:
            raise ValueError("validate checks retrievals: c~ > 0 and ratio R > 1")
        if li / self.ratio < limits.MIN_LENGTH:
            raise ValueError(f"final length L_i / R = {li / self.ratio:g} m must be at least "
                             f"{limits.MIN_LENGTH:g} m (shorter is not a tether)")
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
        rp = scaling.R_EARTH + alt
        if li >= 0.1 * rp:
            raise ValueError(
                f"a {li / 1e3:g} km tether is too long for the orbit radius "
                f"({rp / 1e3:g} km): these models need L < 10 % of it")
        below = li * self.mass_a / (self.mass_a + self.mass_b)
        if alt - below < 0.0:
            raise ValueError("the lower end mass would start under the ground")

    @property
    def perigee(self) -> float:
        return scaling.R_EARTH + self.altitude

    @property
    def semi_major(self) -> float:
        return self.perigee / (1.0 - self.eccentricity)

    @property
    def omega(self) -> float:
        """Mean motion Omega0 = sqrt(mu / a^3), rad/s."""
        return math.sqrt(scaling.MU_EARTH / self.semi_major**3)

    @property
    def m_bar(self) -> float:
        return scaling.reduced_mass(self.mass_a, self.mass_b)

    @property
    def spatial(self) -> bool:
        """True when the start leaves the orbital plane (the 3-D models run)."""
        return self.phi0 != 0.0 or self.phi_rate0 != 0.0

    def length_law(self) -> LengthLaw:
        return make_law(self.law, self.c, self.ratio, self.stop_ramp)

    @property
    def t_reel(self) -> float:
        return self.length_law().duration / self.omega


class SILength:
    """L(t), L'(t), L''(t) in SI from a nondimensional law, held at L_f after t_r."""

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
    """Acceleration of inverse-square gravity (plus J2 in the equatorial plane), m/s^2.

    In the equatorial plane (z = 0) the J2 term is radial: the factor
    1 + (3/2) J2 (R_E / r)^2 multiplies the point-mass term.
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
    """
    M = m.mass_a + m.mass_b
    fa, fb = m.mass_b / M, m.mass_a / M
    gax, gay = gravity(X + fa * rx, Y + fa * ry, j2)
    gbx, gby = gravity(X - fb * rx, Y - fb * ry, j2)
    return ((m.mass_a * gax + m.mass_b * gbx) / M, (m.mass_a * gay + m.mass_b * gby) / M,
            gax - gbx, gay - gby)


def wrap(theta: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to [-pi/2, pi/2): theta and theta + pi are one dumbbell orientation."""
    return np.mod(np.asarray(theta) + math.pi / 2, math.pi) - math.pi / 2


@dataclass
class Trajectory:
    """A model's run in the reduced model's terms (tau = Omega0 t, theta rad)."""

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
    extra: dict[str, np.ndarray] = field(default_factory=dict, repr=False)


def hold_state(tau: np.ndarray, theta: np.ndarray, tau_reel: float) -> str:
    """The one verdict all models share: did |theta| reach pi/2 during the hold?

    For the circular dumbbell this is the energy test (E > 3/2 passes the top, E < 3/2
    librates with amplitude < pi/2), given a hold long enough to reach the top.
    """
    held = tau > tau_reel
    if not held.any():
        return "oscillating" if abs(float(wrap(theta[-1]))) < math.pi / 2 else "spinning"
    start = theta[np.argmax(held) - 1] if np.argmax(held) > 0 else theta[0]
    k = round(float(start) / math.pi)  # the libration centre: 0 or a multiple of pi
    excursion = np.max(np.abs(theta[held] - k * math.pi))
    return "spinning" if excursion >= math.pi / 2 else "oscillating"


def scan_pieces(pieces: list, fun, m: Manoeuvre, *, deriv=None) -> Scan:
    """Exact extremes and ``f <= 0`` intervals of ``fun(t, state, reel)`` (vectorised; t in
    s, state (n, t.size), ``reel`` True on the reel-in piece) over the pieces that
    :func:`integrate` recorded; minimum_t, maximum_t and the intervals are returned in
    tau = Omega0 t. ``deriv`` is d fun / dt with the same signature, if known."""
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
    circular speed sqrt(mu/r (1 + 3/2 J2 (R_E/r)^2)) so that it stays circular."""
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
    reduced model (:func:`tetherdyn.dynamics.trajectory.estimate_steps`); an elastic tether's axial
    oscillation (frequency sqrt(EA / (m_bar L_f))) and damping (rate D / m_bar) resolved in
    every orbit.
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
    t_r); return (t samples, y samples, nfev, event times per event). A list passed as
    ``pieces`` receives (solution, t0, t1) of each piece, for :func:`scan_pieces`.
    ``budget`` counts the evaluations and stops a run past its cap."""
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


def frame_angles(x: np.ndarray, y: np.ndarray, vx: np.ndarray, vy: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(nu, nu_dot): the CM's polar angle (unwrapped) and its rate."""
    nu = np.unwrap(np.arctan2(y, x))
    return nu, (x * vy - y * vx) / (x * x + y * y)
