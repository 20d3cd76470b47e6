"""The manoeuvre of the higher-fidelity models: a reel-in in SI units with the core's
nondimensional law, its length law in SI time, and the initial orbit."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits, scaling
from tetherdyn.core.laws import LengthLaw, make_law


@dataclass(frozen=True)
class Manoeuvre:
    """A reel-in in SI units with the core's nondimensional law (c~, R): the input of every
    higher-fidelity model. Checked on construction (the orbit and the pair by
    :func:`tetherdyn.core.scaling.tethered_pair`, the bound the mission design shares).

    ``altitude`` is that of a circular orbit, or of the perigee when ``eccentricity`` > 0;
    Omega0 (:attr:`orbit_rate`) is the mean motion of that orbit, tau = Omega0 t.

    Attributes
    ----------
    altitude : float
        Circular-orbit (or perigee) altitude, m.
    mass_a, mass_b : float
        End masses, kg. Mass a is the upper end: the tether vector r_a - r_b is at theta
        from the local vertical (up), so at theta = 0 mass a is farther from the Earth.
        The reduced dumbbell is symmetric in the two; exact gravity is not.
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
    >>> round(m.orbit_rate, 10), round(m.t_reel, 3), round(m.m_bar, 3)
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
    stop_ramp: float = 0.0
    phi0: float = 0.0
    phi_rate0: float = 0.0

    def __post_init__(self) -> None:
        _checks.reel_in(self.c, self.ratio)
        if self.c <= 0 or self.ratio <= 1:
            raise ValueError("validate checks retrievals: c~ > 0 and ratio R > 1")
        li = _checks.positive("initial length (m)", self.length_initial)
        # the bounds the mission design checks too (one source: tetherdyn.core.limits)
        scaling.tethered_pair(self.altitude, self.mass_a, self.mass_b, li, li / self.ratio)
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
        """The manoeuvre of a design :class:`~tetherdyn.mission.spec.Mission`, the same object
        the mission design takes, on an orbit whose perigee is at ``mission.altitude``.

        The mission's SI rates and durations are made nondimensional with the orbit's mean
        motion n: c~ = c / n (c = ln R / t_r or ``mission.rate``), theta'(0) = omega0 / n,
        the hold and the stop ramp times n. A mission without ``theta0`` starts at the
        lower equilibrium of c~; without ``hold``, the default (two orbits). A designed
        stop (``stop_ramp="auto"``, the mission default) is the ramp its design flies
        (:func:`tetherdyn.mission.design.design`, run once for it).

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
        >>> from tetherdyn.mission.spec import Mission
        >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
        ...             length_initial="20 km", length_final="2 km", duration="3 h")
        >>> man = Manoeuvre.from_mission(m)
        >>> round(man.c, 6), man.ratio, man.stop_ramp > 0  # the designed (smooth) stop
        (0.184292, 10.0, True)
        """
        from tetherdyn.core.equilibria import equilibria
        from tetherdyn.mission.spec import check_mission, nondimensional

        m = check_mission(mission)
        n = mean_motion(m.altitude, eccentricity)
        _, rate, _, ratio = nondimensional(m)
        ct = rate / n
        theta0 = m.theta0
        if theta0 is None:
            eqs = equilibria(ct)
            theta0 = eqs[0].theta if eqs else 0.0
        extra = {} if m.hold is None else {"hold": m.hold * n}
        from tetherdyn.mission.spec import is_auto

        ramp = m.stop_ramp
        if is_auto(ramp):
            from tetherdyn.mission.design import design

            ramp = design(m).stop_ramp
        return cls(altitude=m.altitude, mass_a=m.mass_a, mass_b=m.mass_b,
                   length_initial=m.length_initial, ratio=ratio, c=ct, theta0=theta0,
                   omega0=m.omega0 / n, eccentricity=eccentricity, law=m.law,
                   stop_ramp=ramp * n, phi0=phi0, phi_rate0=phi_rate0, **extra)

    @property
    def perigee(self) -> float:
        """Perigee radius R_E + altitude, m."""
        return scaling.R_EARTH + self.altitude

    @property
    def semi_major(self) -> float:
        """Semi-major axis r_p / (1 - e), m."""
        return self.perigee / (1.0 - self.eccentricity)

    @property
    def orbit_rate(self) -> float:
        """Mean motion Omega0 = sqrt(mu / a^3), rad/s."""
        return mean_motion(self.altitude, self.eccentricity)

    @property
    def m_bar(self) -> float:
        """Reduced mass m_a m_b / (m_a + m_b), kg."""
        return scaling.reduced_mass(self.mass_a, self.mass_b)

    @property
    def arms(self) -> tuple[float, float]:
        """(m_b / M, m_a / M), M = m_a + m_b: where the ends sit on the tether vector
        rho = r_a - r_b about the centre of mass R, r_a = R + (m_b/M) rho and
        r_b = R - (m_a/M) rho. theta is the angle of rho from the local vertical, so at
        theta = 0 mass a is the upper end (farther from the Earth) in every
        higher-fidelity model (``validate``'s ``upper_mass``: "a")."""
        total = self.mass_a + self.mass_b
        return self.mass_b / total, self.mass_a / total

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
        return self.length_law().duration / self.orbit_rate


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
        self.law, self.li, self.orbit_rate = m.length_law(), m.length_initial, m.orbit_rate
        self.t_r = self.law.duration / self.orbit_rate

    def __call__(self, t: float) -> tuple[float, float, float]:
        if t >= self.t_r:
            return self.li / self.law.ratio, 0.0, 0.0
        tau = t * self.orbit_rate
        return (self.li * float(self.law.length(tau)),
                self.li * self.orbit_rate * float(self.law.rate(tau)),
                self.li * self.orbit_rate**2 * float(self.law.accel(tau)))

    def arrays(self, t: np.ndarray, reel: bool | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(L, L', L'') at an array of times t (s), vectorised; as ``__call__`` by default.

        ``reel`` True takes the law up to and including t_r (its left limit there), False
        the hold, so that each piece of a run sees its own side of the jump at t_r.
        """
        t = np.asarray(t, dtype=float)
        reel = t < self.t_r if reel is None else np.full(t.shape, bool(reel))
        tau = np.where(reel, t, 0.0) * self.orbit_rate
        return (np.where(reel, self.li * self.law.length(tau), self.li / self.law.ratio),
                np.where(reel, self.li * self.orbit_rate * self.law.rate(tau), 0.0),
                np.where(reel, self.li * self.orbit_rate**2 * self.law.accel(tau), 0.0))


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
    >>> round(vy / x, 10) == round(m.orbit_rate, 10)  # circular: v = Omega r
    True
    """
    rp = m.perigee
    if j2 and m.eccentricity == 0.0:
        v = math.sqrt(scaling.MU_EARTH / rp * (1 + 1.5 * scaling.J2_EARTH *
                                                 (scaling.R_EARTH / rp) ** 2))
    else:
        v = math.sqrt(scaling.MU_EARTH * (1.0 + m.eccentricity) / rp)
    return rp, 0.0, 0.0, v
