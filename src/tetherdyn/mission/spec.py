"""The mission: a retrieval in physical units (:class:`Mission`), its input checks
(:func:`check_mission`), its nondimensional form and what counts as an acceptable end.

A :class:`Mission` takes SI floats, strings with units or pint quantities and keeps SI
floats; the design (:mod:`.design`), the fastest search (:mod:`.search`), the dispersion
and the higher-fidelity models (:meth:`tetherdyn.fidelity.Manoeuvre.from_mission`) are all
built from the same object.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any, ClassVar

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits, scaling
from tetherdyn.core.laws import check_law, ends_at_rest, load_table, table_path
from tetherdyn.core.model import SEPARATRIX_ENERGY

#: Mission inputs with a unit: field -> dimension of :func:`tetherdyn.mission.units.parse`.
MISSION_DIMENSIONS: dict[str, str] = {
    "altitude": "length", "mass_a": "mass", "mass_b": "mass", "length_initial": "length",
    "length_final": "length", "duration": "time", "rate": "frequency", "theta0": "angle",
    "omega0": "rate", "hold": "time", "amplitude_limit": "angle", "tension_limit": "force",
    "stop_ramp": "time", "tension_max": "force", "reel_speed_max": "speed",
    "reel_accel_max": "acceleration",
}
#: SI unit (a pint unit string) of each dimension, for results and JSON ``units`` maps.
SI_UNITS: dict[str, str] = {"length": "m", "mass": "kg", "time": "s", "frequency": "1/s",
                            "angle": "rad", "rate": "rad/s", "force": "N", "speed": "m/s",
                            "acceleration": "m/s**2"}
#: ``stop_ramp`` value that asks the design for the stop: the shortest smooth stop that keeps
#: the tension above the limit through the stop, times :data:`AUTO_RAMP_MARGIN`.
AUTO = "auto"
#: The margin of the designed stop ramp over the shortest safe one (10 %).
AUTO_RAMP_MARGIN = 1.10


@dataclass(frozen=True)
class Mission:
    """A retrieval manoeuvre on a circular orbit. Give exactly one of ``duration`` and
    ``rate``.

    Every dimensional field takes an SI number, a string with a unit (``"300 km"``,
    ``"12deg"``) or a pint quantity, and is stored as an SI float (m, kg, s, 1/s, rad,
    rad/s, N), parsed once here by :func:`tetherdyn.mission.units.parse`; :func:`check_mission`
    checks the ranges. The higher-fidelity models are built from the same object
    (:meth:`tetherdyn.fidelity.Manoeuvre.from_mission`).

    Attributes
    ----------
    altitude : float
        Circular-orbit altitude above the equatorial radius, m.
    mass_a, mass_b : float
        End masses, kg.
    length_initial, length_final : float
        Tether length at the start and at the end of the reel-in, m.
    duration : float or None
        Reel-in time t_r, s.
    rate : float or None
        Exponential-law rate c = ln(L_i / L_f) / t_r, 1/s (dimensional; c~ = c / Omega).
    theta0 : float or None
        Initial angle from the local vertical, rad; None for the recommended start (the
        lower equilibrium).
    omega0 : float
        Initial angular rate d theta / dt, rad/s.
    hold : float or None
        Simulated hold after the reel-in, s (None: one orbital period).
    amplitude_limit : float
        Largest acceptable final libration amplitude, rad.
    tension_limit : float
        Smallest acceptable tension, N (0: the tether must stay taut).
    law : str
        Length law: a name of :data:`tetherdyn.core.laws.LAW_NAMES` (``"exponential"``,
        ``"uniform"``, or a law registered by :func:`tetherdyn.core.laws.register_law`), or
        ``"table:FILE.csv"``.
    name : str
        A name for reports.
    stop_ramp : float or "auto"
        Duration of the smooth stop of the reel, s (0: abrupt, which needs a push), or
        ``"auto"`` (the default): the design chooses it, the shortest smooth stop that keeps
        the tension above the limit through the stop for every start of the error window,
        plus :data:`AUTO_RAMP_MARGIN`.
    tension_max : float or None
        Largest acceptable tension, N (the reel's or the tether's rating; None: no limit).
    reel_speed_max : float or None
        Largest acceptable reel speed abs(dL/dt), m/s (None: no limit).
    reel_accel_max : float or None
        Largest acceptable reel acceleration abs(d2L/dt2), m/s^2 (None: no limit).

    Examples
    --------
    >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b=500.0, length_initial="20 km",
    ...             length_final="2km", duration="3 h", theta0="12deg")
    >>> m.altitude, m.duration, round(m.theta0, 6)
    (300000.0, 10800.0, 0.20944)
    >>> m.to_quantities()["length_initial"]
    <Quantity(20000.0, 'meter')>
    """

    altitude: float
    mass_a: float
    mass_b: float
    length_initial: float
    length_final: float
    duration: float | None = None
    rate: float | None = None
    theta0: float | None = None
    omega0: float = 0.0
    hold: float | None = None
    amplitude_limit: float = math.pi / 2
    tension_limit: float = 0.0
    law: str = "exponential"
    name: str = ""
    stop_ramp: float | str = AUTO
    tension_max: float | None = None
    reel_speed_max: float | None = None
    reel_accel_max: float | None = None

    #: Unit of each numeric field (pint unit strings), for ``units`` maps.
    UNITS: ClassVar[dict[str, str]] = {k: SI_UNITS[d] for k, d in MISSION_DIMENSIONS.items()}

    def __post_init__(self) -> None:
        from . import units

        for key, dim in MISSION_DIMENSIONS.items():
            value = getattr(self, key)
            if key == "stop_ramp" and is_auto(value):
                object.__setattr__(self, key, AUTO)
                continue
            if value is not None and not isinstance(value, float):
                object.__setattr__(self, key, units.parse(value, dim, key))

    def to_quantities(self) -> dict[str, Any]:
        """The fields as pint quantities (names and None as they are).

        Returns
        -------
        dict
            Field name -> :class:`pint.Quantity` in SI units, or the plain value.
        """
        from . import units

        return units.to_quantities(asdict(self), self.UNITS)


def check_mission(m: Mission) -> Mission:
    """Check a mission's inputs once; return it with the defaults resolved.

    The orbit and the pair are checked by :func:`tetherdyn.core.scaling.tethered_pair`, the
    bound the higher-fidelity models share (:data:`tetherdyn.core.limits.MAX_LENGTH_OVER_RADIUS`).

    Parameters
    ----------
    m : Mission
        The mission, SI.

    Returns
    -------
    Mission
        The same mission with ``hold`` as a float (s) or None; with a tabulated law
        (``law="table:FILE.csv"``) its initial and final lengths and its duration are the
        table's (first length, last length, last time minus first), whatever they were; a
        shaped law (a table, a registered law) that ends at rest has no stop to design: its
        ``"auto"`` stop ramp is 0.

    Raises
    ------
    ValueError
        An input outside its range (the message names it and gives the range).

    Examples
    --------
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...             length_final=2e3, duration=3 * 3600.0)
    >>> check_mission(m) == m
    True
    >>> check_mission(replace(m, length_final=30e3))
    Traceback (most recent call last):
    ...
    ValueError: final length (30000 m) must be shorter than the initial length (20000 m) \
for a retrieval
    """
    path = table_path(m.law)
    if path is not None:  # a tabulated law is the mission's own profile: its lengths and time
        tab = load_table(path)[0]
        m = replace(m, length_initial=float(tab.length[0]), length_final=float(tab.length[-1]),
                    duration=tab.duration, rate=None)
    if is_auto(m.stop_ramp) and ends_at_rest(check_law(m.law)):  # no stop to design
        m = replace(m, stop_ramp=0.0)
    alt, *_ = scaling.tethered_pair(m.altitude, m.mass_a, m.mass_b, m.length_initial,
                                     m.length_final)
    if (m.duration is None) == (m.rate is None):
        raise ValueError("give exactly one of the reel-in duration and the rate c "
                         f"(got duration={m.duration!r}, rate={m.rate!r})")
    if m.duration is not None:
        _checks.positive("duration (s)", m.duration)
    if m.rate is not None:
        _checks.positive("rate c (1/s)", m.rate)
    if m.theta0 is not None:
        _checks.angle("theta0", m.theta0)
    orbit_rate = scaling.orbital_rate_at_altitude(alt)
    w0 = _checks.finite("omega0 (rad/s)", m.omega0)
    if abs(w0 / orbit_rate) > limits.MAX_OMEGA0:
        raise ValueError(f"|omega0| must be at most {limits.MAX_OMEGA0:g} orbital rates "
                         f"({limits.MAX_OMEGA0 * orbit_rate:.3g} rad/s at this altitude), got "
                         f"{w0:g} rad/s")
    hold = None if m.hold is None else _checks.nonnegative("hold (s)", m.hold)
    if hold is not None and hold * orbit_rate > limits.MAX_TAU:
        raise ValueError(f"hold must be at most {limits.MAX_TAU / orbit_rate:.3g} s (about "
                         f"{limits.MAX_TAU / (2 * math.pi):.2g} orbits), got {hold:g} s")
    lim = _checks.positive("amplitude limit (rad)", m.amplitude_limit)
    if lim > math.pi / 2:
        raise ValueError(f"amplitude limit must be <= 90 deg, got {math.degrees(lim):g} deg")
    _checks.finite("tension limit (N)", m.tension_limit)
    check_law(m.law)
    if m.stop_ramp != AUTO:
        _checks.nonnegative("stop ramp (s)", m.stop_ramp)
    for key, what in (("tension_max", "largest tension (N)"),
                      ("reel_speed_max", "largest reel speed (m/s)"),
                      ("reel_accel_max", "largest reel acceleration (m/s^2)")):
        if getattr(m, key) is not None:
            _checks.positive(what, getattr(m, key))
    if m.tension_max is not None and m.tension_max <= m.tension_limit:
        raise ValueError(f"the largest tension ({m.tension_max:g} N) must exceed the "
                         f"smallest ({m.tension_limit:g} N)")
    return replace(m, hold=hold)


def is_auto(value: Any) -> bool:
    """Whether a ``stop_ramp`` value asks for the designed stop (``"auto"``, any case).

    Examples
    --------
    >>> is_auto("auto"), is_auto(" AUTO "), is_auto("2 min"), is_auto(0.0)
    (True, True, False, False)
    """
    return isinstance(value, str) and value.strip().lower() == AUTO




def nondimensional(m: Mission) -> tuple[float, float, float, float]:
    """The nondimensional form of a checked mission.

    Parameters
    ----------
    m : Mission
        A mission checked by :func:`check_mission`.

    Returns
    -------
    (float, float, float, float)
        Omega (rad/s), the reel rate c (1/s), c~ = c / Omega and R = L_i / L_f.

    Examples
    --------
    >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...             length_initial="20 km", length_final="2 km", duration="3 h")
    >>> [round(x, 8) for x in nondimensional(m)]
    [0.00115687, 0.0002132, 0.18429181, 10.0]
    """
    orbit_rate = scaling.orbital_rate_at_altitude(m.altitude)
    ratio = m.length_initial / m.length_final
    c = m.rate if m.rate is not None else math.log(ratio) / float(m.duration)
    return orbit_rate, c, c / orbit_rate, ratio


def energy_limit(amplitude_limit: float) -> float:
    """Largest end-of-reel-in energy whose libration stays within ``amplitude_limit``:
    E = (3/2) sin^2 of the amplitude (model notes section 4), capped at the separatrix.

    Parameters
    ----------
    amplitude_limit : float
        Largest final libration amplitude, rad.

    Returns
    -------
    float
        The energy limit (nondimensional), at most 3/2.

    Examples
    --------
    >>> import math
    >>> round(energy_limit(math.radians(30)), 12), energy_limit(math.pi / 2)
    (0.375, 1.5)
    """
    return min(SEPARATRIX_ENERGY, 1.5 * math.sin(amplitude_limit) ** 2)


def acceptable(e: float, e_limit: float) -> bool:
    """A start is acceptable if it ends librating (E < 3/2) within the energy limit.

    Parameters
    ----------
    e : float
        End-of-reel-in energy (nondimensional).
    e_limit : float
        The limit, :func:`energy_limit`.

    Returns
    -------
    bool

    Examples
    --------
    >>> acceptable(0.3, 0.375), acceptable(0.4, 0.375), acceptable(1.5, 1.5)
    (True, False, False)
    """
    return e < SEPARATRIX_ENERGY and e <= e_limit
