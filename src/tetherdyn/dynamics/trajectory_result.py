"""The result of a planar run (:class:`SimulationResult`, what
:func:`tetherdyn.dynamics.trajectory.simulate` returns) and the tables that describe it: the
units and meanings of its summary, its time series and their order in files.

Nondimensional throughout (tau = Omega t; tension in m_bar Omega^2 L_i); the 3-D run's result
extends it (:class:`.spatial.SpatialSimulationResult`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from tetherdyn.core.model import SEPARATRIX_ENERGY

#: The unit of d theta / d tau and d phi / d tau: rad per unit tau (tau is a pure number).
RATE_UNITS = "rad"
#: Units of the fields of :meth:`SimulationResult.summary`, as pint unit strings. "1" is a
#: pure number: times are in tau = Omega t (2 pi is one orbit), the tension in
#: m_bar Omega^2 L_i and the impulses in m_bar Omega L_i. Rates d theta / d tau and
#: d phi / d tau are "rad" (radians per unit tau, tau being a pure number): the one unit
#: string :data:`RATE_UNITS` used for them in JSON, CSV and NetCDF alike.
#: Text fields (law, state, message, method) and flags (slack, tumbled, ...) have no unit
#: and are not listed.
SUMMARY_UNITS: dict[str, str] = {
    "c": "1", "c_tilde": "1", "ratio": "1", "theta0": "rad", "omega0": RATE_UNITS,
    "hold": "1", "tau_reel": "1", "theta_end": "rad", "omega_end": RATE_UNITS,
    "energy": "1", "margin": "1",
    "direction": "1", "amplitude": "rad", "tension_min": "1", "tension_min_tau": "1",
    "tension_max": "1", "slack_intervals": "1", "stop_ramp": "1", "start_impulse": "1",
    "stop_impulse": "1", "nfev": "1", "status": "1", "rtol": "1", "atol": "1",
    "sign_changes": "1",
    # the 3-D fields (tetherdyn.dynamics.spatial.SpatialResult.SPATIAL_KEYS)
    "phi0": "rad", "phi_rate0": RATE_UNITS, "phi_end": "rad", "phi_rate_end": RATE_UNITS,
    "phi_max": "rad", "out_of_plane_amplitude": "rad", "passages": "1",
}
#: The time series of a result written by ``simulate --out``, in file order: attribute ->
#: (units, long_name). ``phase`` is the flag of :data:`PHASES` (no unit).
SERIES: dict[str, tuple[str, str]] = {
    "theta": ("rad", "angle from the local vertical"),
    "omega": (RATE_UNITS, "d theta / d tau (per unit tau = Omega t)"),
    "length": ("1", "L / L_i"),
    "tension": ("1", "T / (m_bar Omega^2 L_i)"),
    "phase": ("", "phase of the manoeuvre"),
}
#: The series a 3-D run adds after :data:`SERIES` (a planar run's files stay as they were).
SPATIAL_SERIES: dict[str, tuple[str, str]] = {
    "phi": ("rad", "angle out of the orbital plane, toward the orbit normal"),
    "phi_rate": (RATE_UNITS, "d phi / d tau (per unit tau = Omega t)"),
}
#: The meaning of each scalar result of :meth:`SimulationResult.summary` (the ``long_name``
#: of its 0-d variable in ``simulate --out FILE.nc``); units in :data:`SUMMARY_UNITS`.
SUMMARY_LONG_NAMES: dict[str, str] = {
    "c": "nondimensional reel rate c~ = c / Omega", "c_tilde": "nondimensional reel rate c~",
    "ratio": "length ratio R = L_i / L_f", "theta0": "initial angle from the local vertical",
    "omega0": "initial d theta / d tau (per unit tau = Omega t)",
    "hold": "hold after the reel-in (tau)", "tau_reel": "duration of the reel-in (tau)",
    "theta_end": "theta at the end of the reel-in",
    "omega_end": "d theta / d tau at the end of the reel-in (per unit tau = Omega t)",
    "energy": "pendulum energy E at the end of the reel-in",
    "margin": "E - 3/2, distance from the separatrix", "direction":
    "0 oscillating, +1 spinning prograde, -1 spinning retrograde",
    "amplitude": "libration amplitude after the reel-in",
    "tension_min": "minimum tension T / (m_bar Omega^2 L_i)",
    "tension_min_tau": "tau of the minimum tension",
    "tension_max": "maximum tension T / (m_bar Omega^2 L_i)",
    "slack": "1 if the tension was <= 0 anywhere, the impulses of the start and the stop "
             "included", "tension_slack": "1 if the continuous tension was <= 0 somewhere",
    "tumbled":
    "1 if |theta| passed pi/2 during the reel-in",
    "stop_ramp": "duration of the smooth stop (tau)",
    "start_impulse": "impulse of the tension at the start, in m_bar Omega L_i",
    "stop_impulse": "impulse of the tension at the stop, in m_bar Omega L_i",
    "slack_source": "what makes the run slack: none, tension, start, stop (joined by +)",
    "stop_slack": "1 if the stop needs a push", "start_slack": "1 if the start needs a push",
    "nfev": "right-hand-side evaluations", "status": "integrator status (0: success)",
    "rtol": "integrator relative tolerance", "atol": "integrator absolute tolerance",
    "sign_changes": "sign changes of d theta / d tau during the hold",
    "slack_intervals": "closed tau intervals where the continuous tension is <= 0 "
                       "(start, end)",
    "phi0": "initial angle out of the orbital plane",
    "phi_rate0": "initial d phi / d tau (per unit tau = Omega t)",
    "phi_end": "phi at the end of the reel-in",
    "phi_rate_end": "d phi / d tau at the end of the reel-in (per unit tau = Omega t)",
    "phi_max": "maximum |phi| over the run",
    "out_of_plane_amplitude": "out-of-plane libration amplitude after the reel-in",
    "passages": "passages of theta through +-pi/2 during the hold",
}
#: The out-of-plane fields a planar run's result had up to tetherdyn 0.1.0 (it was the
#: 3-D result filled with zeros; now a :class:`SimulationResult`, which has none): name -> its
#: value in a planar run (a callable of the result for a series). Reading one warns
#: (DeprecationWarning) for one release; :meth:`SimulationResult.summary` still lists the
#: scalars (the JSON of ``tetherdyn simulate`` and its NetCDF file keep their keys).
PLANAR_OUT_OF_PLANE: dict[str, Any] = {
    "phi0": 0.0, "phi_rate0": 0.0, "phi_end": 0.0, "phi_rate_end": 0.0, "phi_max": 0.0,
    "out_of_plane_amplitude": 0.0, "out_of_plane_method": "planar", "passages": 0,
    "phi": lambda r: np.zeros_like(r.theta), "phi_rate": lambda r: np.zeros_like(r.theta),
}
#: The flags of :meth:`SimulationResult.summary` that are codes, not counts: name -> code
#: -> meaning (the CF ``flag_values`` and ``flag_meanings`` of their variables in a file).
SUMMARY_FLAGS: dict[str, dict[int, str]] = {
    "direction": {-1: "spinning_retrograde", 0: "oscillating", 1: "spinning_prograde"},
    "status": {-1: "integration_failed", 0: "completed"},
}
#: The time coordinate of the series: (name, units, long_name).
SERIES_TIME = ("tau", "1", "Omega t, nondimensional time (2 pi is one orbit)")
#: The phase flag of the series: code -> name.
PHASES = {0: "reel_in", 1: "hold"}


@dataclass
class SimulationResult:
    """What one reel-in (and hold) did, with its time series and cost.

    All angles in rad, rates and times nondimensional (tau = Omega t), tension in units of
    m_bar Omega^2 L_i (:data:`SUMMARY_UNITS`; the series: :data:`SERIES`).

    Parameters
    ----------
    c, ratio, theta0, omega0, law, hold, tau_reel
        The run's inputs (see :func:`simulate`) and its reel-in duration tau_r.
    theta_end, omega_end, energy, state, direction, amplitude
        The state at the end of the reel-in and the verdict (documented below).
    state_sign_change, sign_changes
        The note's test during the hold.
    tension_min, tension_min_tau, tension_max, slack, tension_slack, slack_intervals
        The exact tension extremes and slack (m_bar Omega^2 L_i; tau).
    tumbled, stop_ramp, start_impulse, stop_impulse, stop_slack, start_slack
        Flags and impulses (m_bar Omega L_i).
    nfev, status, message, rtol, atol, method
        The integration's cost and settings.
    tau, theta, omega, length, tension, phase
        The sampled time series.

    Examples
    --------
    >>> import tetherdyn as td
    >>> r = td.simulate(0.3, 10.0, 0.2, hold=20.0)
    >>> r.success, round(r.margin, 4), sorted(r.summary())[:3]
    (True, -1.4673, ['amplitude', 'atol', 'c'])
    """

    UNITS: ClassVar[dict[str, str]] = SUMMARY_UNITS
    LONG_NAMES: ClassVar[dict[str, str]] = SUMMARY_LONG_NAMES
    FLAGS: ClassVar[dict[str, dict[int, str]]] = SUMMARY_FLAGS
    #: Keys of :meth:`summary` kept for one release only (a planar run's out-of-plane zeros).
    DEPRECATED_KEYS: ClassVar[tuple[str, ...]] = tuple(
        k for k, v in PLANAR_OUT_OF_PLANE.items() if not callable(v))
    SERIES_TIME: ClassVar[tuple[str, str, str]] = SERIES_TIME
    PHASES: ClassVar[dict[int, str]] = PHASES

    c: float
    ratio: float
    theta0: float
    omega0: float
    law: str
    hold: float
    tau_reel: float
    theta_end: float
    """theta at the end of the reel-in."""
    omega_end: float
    """theta' at the end of the reel-in."""
    energy: float
    """Pendulum energy E at the end of the reel-in."""
    state: str
    """"oscillating" (E < 3/2) or "spinning" (E >= 3/2): the exact energy test."""
    direction: int
    """0 oscillating, +1 spinning prograde (theta' > 0), -1 spinning retrograde. In a 3-D
    run: the direction of the passage of theta through +-pi/2 that decided the spin (the
    last of the reel-in, else the hold's first), as the 3-D map records it; theta' can
    change sign out of the plane, so ``omega_end`` may have the other sign."""
    amplitude: float | None
    """Libration amplitude asin(sqrt(2E/3)) after the reel-in, or None when spinning."""
    state_sign_change: str | None
    """The note's test: "oscillating" if theta' changes sign during the hold, else
    "spinning"; None when no hold was simulated. Needs a hold longer than half a libration
    period, which diverges at the separatrix."""
    sign_changes: int
    tension_min: float
    """The exact minimum of the tension over the run (not of the samples)."""
    tension_min_tau: float
    tension_max: float
    """The exact maximum of the tension over the run."""
    slack: bool
    """The one slack verdict of the run: True if the tension was <= 0 anywhere, the stop
    and the start included (the rigid model does not hold there). That is
    ``tension_slack or stop_slack or start_slack``: an abrupt stop that needs a push
    (``stop_impulse`` < 0, every abrupt retrieval) is slack from the stop instant
    ``tau_reel`` on, even when the continuous tension stays positive. (Before issue 22.4
    this was ``tension_slack`` alone.)"""
    tension_slack: bool
    """True if the continuous tension (the impulses left out) was <= 0 somewhere: exactly
    when ``tension_min <= 0``, and then ``slack_intervals`` is not empty."""
    slack_intervals: list[tuple[float, float]]
    """Closed tau intervals where the continuous tension is <= 0; a tangency at 0 is a
    zero-length one. An abrupt stop's push is not an interval here: it is ``stop_slack``,
    and its slack starts at the stop instant ``tau_reel`` (:attr:`slack_source`)."""
    tumbled: bool
    """True if |theta| passed pi/2 during the reel-in."""
    stop_ramp: float
    """Duration of the smooth stop (0: the reel stops abruptly), nondimensional."""
    start_impulse: float
    """Impulse of the tension as the reel starts, -L~'(0+), in m_bar Omega L_i (> 0: a pull)."""
    stop_impulse: float
    """Impulse of the tension as the reel stops, L~'(stop-), in m_bar Omega L_i: -c~/R for
    the abrupt exponential law, -(1 - 1/R)/tau_r for the abrupt uniform law, 0 with a
    smooth stop. Negative is a push, which a tether cannot give (model notes section 8)."""
    stop_slack: bool
    """True if the stop needs a push (``stop_impulse`` < 0): the end mass coasts inward and
    the tether goes slack right after the stop. Part of ``slack``; the continuous tension
    criterion alone is ``tension_slack``."""
    start_slack: bool
    """True if the start needs a push (``start_impulse`` < 0: an abrupt deployment)."""
    nfev: int
    status: int
    message: str
    rtol: float
    atol: float
    method: str
    tau: np.ndarray = field(repr=False)
    theta: np.ndarray = field(repr=False)
    omega: np.ndarray = field(repr=False)
    length: np.ndarray = field(repr=False)
    tension: np.ndarray = field(repr=False)
    phase: np.ndarray = field(repr=False)
    """0 during the reel-in, 1 during the hold."""

    def __getattr__(self, name: str) -> Any:
        """The out-of-plane fields a planar result had (:data:`PLANAR_OUT_OF_PLANE`, all
        zero), for one release, with a DeprecationWarning."""
        if name not in PLANAR_OUT_OF_PLANE:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        import warnings

        warnings.warn(f"a planar run's result has no out-of-plane field {name!r} (it was 0 "
                      "in the old 3-D result type); it goes in the next release: start out "
                      "of the plane (simulate(..., phi0=...)) for a SpatialSimulationResult, "
                      "or read summary()[name]", DeprecationWarning, stacklevel=2)
        value = PLANAR_OUT_OF_PLANE[name]
        return value(self) if callable(value) else value

    @property
    def success(self) -> bool:
        """The run completed.

        Returns
        -------
        bool
            True if both phases integrated (``status == 0``).

        Examples
        --------
        >>> import tetherdyn as td
        >>> td.simulate(0.3, 10.0, 0.2).success
        True
        """
        return self.status == 0

    @property
    def slack_source(self) -> str:
        """What makes the run slack: "none", or "tension", "stop", "start" joined by "+".

        Returns
        -------
        str

        Examples
        --------
        >>> import tetherdyn as td
        >>> td.simulate(0.3, 10.0, 0.2).slack_source  # the abrupt stop pushes
        'stop'
        >>> td.simulate(0.3, 10.0, 0.2, stop_ramp=1.0).slack_source
        'none'
        """
        parts = [name for name, flag in (("tension", self.tension_slack),
                                         ("start", self.start_slack),
                                         ("stop", self.stop_slack)) if flag]
        return "+".join(parts) or "none"

    @property
    def margin(self) -> float:
        """E - 3/2 at the end of the reel-in: distance of the verdict from the separatrix.

        Returns
        -------
        float
            E - 3/2 (nondimensional; < 0 oscillating).

        Examples
        --------
        >>> import tetherdyn as td
        >>> td.simulate(0.3, 10.0, 0.2).margin < 0
        True
        """
        return self.energy - SEPARATRIX_ENERGY

    def series_fields(self) -> dict[str, tuple[str, str]]:
        """The time series this result has, in file order: name -> (units, long_name);
        :data:`SERIES` (a 3-D run's result adds :data:`SPATIAL_SERIES`)."""
        return dict(SERIES)

    def plot(self, fig: Any = None) -> Any:
        """Phase plane, theta(tau) and tension of this run; returns the matplotlib Figure
        (:func:`tetherdyn.plots.plot_simulation`)."""
        # The pandas pattern: plotting is a backend module loaded at call time, so this
        # layer (dynamics, below plots in the import-linter layers) never imports it.
        import importlib

        return importlib.import_module("tetherdyn.plots").plot_simulation(self, fig=fig)

    def _shown(self) -> list[tuple[str, str]]:
        """The quantities a repr shows, (name, value with its unit), the verdict's first."""
        from tetherdyn.files.reprs import number as n

        return [("amplitude", "spins" if self.amplitude is None else n(self.amplitude, "rad")),
                ("tension_min", n(self.tension_min)), ("slack", n(bool(self.slack))),
                ("c~", n(self.c)), ("R", n(self.ratio)), ("law", self.law),
                ("theta0", n(self.theta0, "rad")), ("omega0", n(self.omega0)),
                ("tau_r", n(self.tau_reel)), ("hold", n(self.hold)),
                ("tension_max", n(self.tension_max)), ("samples", n(len(self.tau))),
                ("nfev", n(int(self.nfev)))]

    def __repr__(self) -> str:
        """At most 400 characters, the end state first.

        >>> import tetherdyn as td
        >>> r = repr(td.simulate(0.3, 10.0, 0.2))
        >>> r.split("(")[1].split(",")[0], len(r) <= 400
        ('oscillating', True)
        """
        from tetherdyn.files.reprs import plain

        return plain(type(self).__name__, self.state, self._shown())

    def _repr_html_(self) -> str:
        """A notebook's view: the end state first (green when it librates taut), then the
        quantities with their units (tension in m_bar Omega^2 L_i, times in tau)."""
        from tetherdyn.files.reprs import card

        good = self.state == "oscillating" and not self.slack
        verdict = self.state + ("" if not self.slack else ", the tether goes slack")
        return card(f"{type(self).__name__} (nondimensional: tau = Omega t)", verdict, good,
                    self._shown(), self.message)

    def to_quantities(self) -> dict[str, Any]:
        """:meth:`summary` with every number of :attr:`UNITS` a pint quantity of its unit;
        counts (``nfev``, ``status``, ``sign_changes``) stay ints.

        Nondimensional results (c~, times in tau, tension in m_bar Omega^2 L_i) are pint
        dimensionless: their SI value needs the orbit rate, which a nondimensional run does
        not know. Rates per unit tau are in rad (tau is a pure number); text and flags stay
        as they are. The quantities share the package's one registry
        (:func:`tetherdyn.mission.units.registry`).

        Returns
        -------
        dict

        Examples
        --------
        >>> import tetherdyn as td
        >>> q = td.simulate(0.3, 10.0, 0.2).to_quantities()
        >>> q["theta_end"].units, q["tau_reel"].dimensionless, q["state"]
        (<Unit('radian')>, True, 'oscillating')
        >>> type(q["nfev"]), type(q["status"])
        (<class 'int'>, <class 'int'>)
        """
        # Loaded at call time, like plot(): pint lives in the mission layer above this one.
        import importlib

        from tetherdyn.files.reprs import counts_kept

        tables = importlib.import_module("tetherdyn.mission.units")
        summary = self.summary()
        return counts_kept(tables.to_quantities(summary, self.UNITS), summary)

    def summary(self) -> dict[str, Any]:
        """The scalar outcome as plain Python values (angles rad, JSON-ready).

        Returns
        -------
        dict
            The scalar fields, ``slack_intervals`` as lists, ``margin``, and with a hold the
            sign-change test's ``state_sign_change`` and ``sign_changes``: the JSON of
            ``tetherdyn simulate``.

        Examples
        --------
        >>> import tetherdyn as td
        >>> s = td.simulate(0.3, 10.0, 0.2, hold=5.0).summary()
        >>> s["state"], "state_sign_change" in s
        ('oscillating', True)
        """
        out: dict[str, Any] = {
            k: getattr(self, k)
            for k in (
                "c", "ratio", "theta0", "omega0", "law", "hold", "tau_reel", "theta_end",
                "omega_end", "energy", "state", "direction", "amplitude", "tension_min",
                "tension_min_tau", "tension_max", "slack", "tumbled", "stop_ramp",
                "start_impulse", "stop_impulse", "stop_slack", "start_slack", "nfev",
                "status", "message", "rtol", "atol", "method",
            )
        }
        out["slack_intervals"] = [list(iv) for iv in self.slack_intervals]
        out["tension_slack"] = self.tension_slack
        out["slack_source"] = self.slack_source
        out["margin"] = self.margin
        out["c_tilde"] = self.c  # the same c~, by the name the design output uses
        if self.state_sign_change is not None:
            out["state_sign_change"] = self.state_sign_change
            out["sign_changes"] = self.sign_changes
        # deprecated: the out-of-plane keys (0) of the old 3-D result type, for one release
        out.update({k: v for k, v in PLANAR_OUT_OF_PLANE.items() if not callable(v)})
        return out
