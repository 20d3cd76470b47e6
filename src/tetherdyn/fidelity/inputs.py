"""The inputs and the JSON envelope of ``tetherdyn validate``: physical or nondimensional
rates and durations, resolved with the orbit's mean motion into a :class:`Manoeuvre`."""

from __future__ import annotations

import math
from typing import Any

from tetherdyn._version import __version__
from tetherdyn.core import checks as _checks
from tetherdyn.mission import units

from .manoeuvre import Manoeuvre, mean_motion

#: The default hold of ``validate`` (nondimensional): two orbits.
DEFAULT_HOLD = 4.0 * math.pi

#: Units of the ``validate --json`` object's numeric keys (``*`` any suffix: the model
#: names); rates are d theta / d tau and d phi / d tau, in rad (per unit tau, a pure
#: number), the unit every output gives them.
VALIDATE_UNITS: dict[str, str] = {
    "tau_reel": "1", "hold": "1", "max_theta_difference": "rad", "max_phi_difference": "rad",
    "length_over_radius": "1", "energy_reduced_e3": "1", "phi0": "rad", "phi_rate0": "rad",
    "max_theta_difference_beads": "rad", "tether_mass": "kg", "beads": "1",
    "beads_left": "1", "bead_segment": "m", "reel_offset": "m", "bead_steps": "1",
    **{f"{k}_{m}": u for m in ("reduced", "inertial", "elastic", "beads")
       for k, u in (("theta_end", "rad"), ("omega_end", "rad"), ("tension_max", "N"),
                    ("tension_min", "N"), ("phi_end", "rad"), ("phi_rate_end", "rad"),
                    ("phi_max", "rad"))},
    "slack_intervals": "1",
    **{f"slack_intervals_{m}{s}": u for m in ("reduced", "inertial", "elastic", "beads")
       for s, u in (("", "1"), ("_s", "s"))},
    **{f"slack_{m}.{k}": u for m in ("reduced", "elastic", "beads")
       for k, u in (("count", "1"), ("duration", "s"), ("first", "s"), ("last", "s"),
                    ("snap_load_max", "N"))},
    # derived: the resolved manoeuvre, SI and nondimensional
    "derived.altitude": "m", "derived.mass_a": "kg", "derived.mass_b": "kg",
    "derived.length_initial": "m", "derived.mean_motion": "rad/s", "derived.c_tilde": "1",
    "derived.ratio": "1", "derived.theta0": "rad", "derived.omega0": "rad",
    "derived.hold": "1", "derived.stop_ramp": "1", "derived.eccentricity": "1",
    "derived.phi0": "rad", "derived.phi_rate0": "rad", "derived.elastic": "N",
    "derived.damping": "N*s/m", "derived.max_steps": "1", "derived.beads": "1",
    "derived.tether_density": "kg/m",
    # inputs: as given; the ones with their own unit are text and need none
    "inputs.ratio": "1", "inputs.c": "1", "inputs.theta0": "rad", "inputs.phi0": "rad",
    "inputs.phi_rate0": "rad", "inputs.eccentricity": "1", "inputs.max_steps": "1",
    "inputs.beads": "1",
}


def _one(names: tuple[str, ...], values: tuple[Any, ...]) -> int:
    """Index of the one given value among alternatives (a CLI flag each)."""
    given = [k for k, v in enumerate(values) if v is not None]
    if len(given) != 1:
        flags = ", ".join(names)
        raise ValueError(f"give exactly one of {flags}"
                         + (f" (got {', '.join(names[k] for k in given)})" if given else ""))
    return given[0]


def nondimensional(value: Any, dimension: str, n: float, name: str) -> float:
    """A rate or duration as the reduced model takes it: a bare number (or a number as text) is
    nondimensional already; one with a unit (or a pint quantity) is physical and is scaled by
    the mean motion ``n``: a time t gives tau = n t, a rate w gives w / n.

    Parameters
    ----------
    value : float, str or pint.Quantity
        The value as given.
    dimension : str
        ``"time"`` or ``"rate"`` (:data:`tetherdyn.mission.units.DIMENSIONS`).
    n : float
        Mean motion, rad/s.
    name : str
        The option, for messages.

    Returns
    -------
    float
        The nondimensional value.

    Examples
    --------
    >>> n = 1e-3
    >>> nondimensional("0.5", "rate", n, "--omega0"), nondimensional(0.5, "rate", n, "--omega0")
    (0.5, 0.5)
    >>> round(nondimensional("0.001 rad/s", "rate", n, "--omega0"), 12)
    1.0
    >>> round(nondimensional("100 min", "time", n, "--hold"), 12)
    6.0
    """
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            pass
    si = units.parse(value, dimension, name)
    return si * n if dimension == "time" else si / n


def manoeuvre_from_options(*, altitude: Any, mass_a: Any, mass_b: Any, length_initial: Any,  # noqa: PLR0913 (documented entry point; options keyword-only)
                           theta0: float, ratio: float | None = None,
                           length_final: Any = None, c: float | None = None,
                           rate: Any = None, duration: Any = None, omega0: Any = 0.0,
                           hold: Any = None, stop_ramp: Any = 0.0,
                           eccentricity: float = 0.0, law: str = "exponential",
                           phi0: float = 0.0, phi_rate0: float = 0.0) -> Manoeuvre:
    """The manoeuvre of ``validate``'s options: physical values (with units) or the
    reduced model's nondimensional ones, as the user prefers.

    Parameters
    ----------
    altitude, mass_a, mass_b, length_initial
        Perigee altitude (m), end masses (kg) and initial length (m), with or without units.
    theta0 : float
        Initial angle, rad.
    ratio, length_final
        One of R = L_i / L_f and the final length (m).
    c, rate, duration
        One of c~ (nondimensional), the rate c (1/s) and the reel-in time t_r (s).
    omega0 : float or str
        Initial d theta / d tau (a bare number), or d theta / dt with a unit
        (``"0.01deg/s"``).
    hold, stop_ramp : float or str
        Hold after the reel-in and smooth-stop duration: tau (a bare number; the hold's
        default is two orbits, 4 pi) or a time with a unit (``"90 min"``).
    eccentricity, law, phi0, phi_rate0
        As :class:`Manoeuvre`.

    Returns
    -------
    Manoeuvre
        Checked; the rates and durations nondimensional with the orbit's mean motion
        n = sqrt(mu / a^3).

    Examples
    --------
    >>> m = manoeuvre_from_options(altitude="300 km", mass_a="1e5 kg", mass_b="500 kg",
    ...                            length_initial="20 km", length_final="2 km",
    ...                            duration="3 h", theta0=0.12)
    >>> m.ratio, round(m.c, 6), round(m.t_reel, 6)
    (10.0, 0.184292, 10800.0)
    """
    from tetherdyn.core.laws import check_law  # a built-in law, or table:FILE.csv

    check_law(law)
    alt = units.parse(altitude, "length", "--altitude")
    li = units.parse(length_initial, "length", "--length-initial")
    e = _checks.finite("--eccentricity", eccentricity)
    n = mean_motion(alt, e if 0.0 <= e < 1.0 else 0.0)  # the Manoeuvre refuses a bad e
    if _one(("--ratio", "--length-final"), (ratio, length_final)) == 0:
        r = float(ratio)
    else:
        r = li / units.parse(length_final, "length", "--length-final")
    k = _one(("--c", "--rate", "--duration"), (c, rate, duration))
    if k == 0:
        ct = float(c)
    elif k == 1:
        ct = units.parse(rate, "frequency", "--rate") / n
    else:
        t_r = _checks.positive("--duration (s)", units.parse(duration, "time", "--duration"))
        ct = math.log(r) / (t_r * n) if r > 0 else math.nan
    return Manoeuvre(
        altitude=alt, mass_a=units.parse(mass_a, "mass", "--mass-a"),
        mass_b=units.parse(mass_b, "mass", "--mass-b"), length_initial=li, ratio=r, c=ct,
        theta0=theta0, omega0=nondimensional(omega0, "rate", n, "--omega0"),
        eccentricity=e, law=law,
        hold=DEFAULT_HOLD if hold is None else nondimensional(hold, "time", n, "--hold"),
        stop_ramp=nondimensional(stop_ramp, "time", n, "--stop-ramp"), phi0=phi0,
        phi_rate0=phi_rate0)


#: The keyword arguments of :func:`manoeuvre_from_options` (the ``validate`` options).
OPTIONS = ("altitude", "mass_a", "mass_b", "length_initial", "theta0", "ratio",
           "length_final", "c", "rate", "duration", "omega0", "hold", "stop_ramp",
           "eccentricity", "law", "phi0", "phi_rate0")


def pick(values: dict[str, Any]) -> dict[str, Any]:
    """The entries of ``values`` (the command's parameters) that are :data:`OPTIONS`.

    Parameters
    ----------
    values : dict
        Parameter name -> value.

    Returns
    -------
    dict

    Examples
    --------
    >>> pick({"altitude": "300 km", "as_json": True})
    {'altitude': '300 km'}
    """
    return {k: v for k, v in values.items() if k in OPTIONS}


def envelope(out: dict[str, Any], m: Manoeuvre, *, given: dict[str, Any] | None = None,
             **options: Any) -> dict[str, Any]:
    """Complete the ``validate --json`` object: ``tetherdyn_version``, the ``inputs`` as the
    user gave them (``given``: text with units as typed, e.g. ``"0.002deg/s"``), the
    ``derived`` manoeuvre (SI and nondimensional, with the mean motion) and ``options``,
    and a flat ``units`` map of its numeric keys. Every other key is kept.

    Parameters
    ----------
    out : dict
        The comparison (:func:`tetherdyn.fidelity.compare.compare`).
    m : Manoeuvre
        Its manoeuvre.
    given : dict, optional
        The options as the user gave them (None: not given, left out).
    **options
        Other options to echo (``elastic`` in N, ``damping`` in N s/m, ``j2``, ...).

    Returns
    -------
    dict
        ``out``, completed (the same object).

    Examples
    --------
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> out = envelope({"hold": 0.5, "state_reduced": "oscillating"}, m, j2=False)
    >>> out["units"]["hold"], out["units"]["derived.mean_motion"], out["derived"]["ratio"]
    ('1', 'rad/s', 2.0)
    """
    out["tetherdyn_version"] = __version__
    out["inputs"] = {k: v for k, v in (given or {}).items() if v is not None}
    out["derived"] = {
        "altitude": m.altitude, "mass_a": m.mass_a, "mass_b": m.mass_b,
        "length_initial": m.length_initial, "mean_motion": m.orbit_rate, "c_tilde": m.c,
        "ratio": m.ratio, "theta0": m.theta0, "omega0": m.omega0, "hold": m.hold,
        "stop_ramp": m.stop_ramp, "eccentricity": m.eccentricity, "law": m.law,
        "phi0": m.phi0, "phi_rate0": m.phi_rate0, **options}
    out["units"] = units.unit_map(out, VALIDATE_UNITS)
    return out
