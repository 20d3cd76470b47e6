"""The result of a 3-D run: the out-of-plane fields (:class:`SpatialResult`) a 3-D run adds
to the planar :class:`~tetherdyn.dynamics.trajectory_result.SimulationResult`, and the two together
(:class:`SpatialSimulationResult`, what :func:`tetherdyn.simulate` returns).

The run that fills it: :func:`tetherdyn.dynamics.spatial.simulate_spatial`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .trajectory_result import SERIES, SPATIAL_SERIES, SimulationResult


@dataclass(kw_only=True)
class SpatialResult:
    """Out-of-plane fields a 3-D run adds to
    :class:`~tetherdyn.dynamics.trajectory_result.SimulationResult`.

    Mixed into :class:`SpatialSimulationResult` (a planar run returns the planar
    :class:`~tetherdyn.dynamics.trajectory_result.SimulationResult`, which has none of them).

    Parameters
    ----------
    phi0, phi_rate0
        The start out of the orbital plane: angle (rad, toward the orbit normal) and
        d phi / d tau (nondimensional).
    phi_end, phi_rate_end
        phi (rad) and phi' at the end of the reel-in.
    phi_max
        max |phi| over the whole run, rad.
    out_of_plane_amplitude
        Amplitude of the out-of-plane libration after the reel-in, rad.
    out_of_plane_method
        How it was found: "hold maximum", "small-phi energy" or "planar".
    passages
        Passages of theta through +-pi/2 during the hold.
    phi, phi_rate
        The time series of phi (rad) and phi' at the result's ``tau``.

    Examples
    --------
    >>> SpatialResult().out_of_plane_method
    'planar'
    """

    phi0: float = 0.0
    """Start angle out of the orbital plane, rad."""
    phi_rate0: float = 0.0
    """Start d phi / d tau (nondimensional)."""
    phi_end: float = 0.0
    """phi at the end of the reel-in, rad."""
    phi_rate_end: float = 0.0
    """phi' at the end of the reel-in (nondimensional)."""
    phi_max: float = 0.0
    """max |phi| over the whole run (reel-in and hold), rad, from the turning points
    phi' = 0 found by root finding on the dense output and the ends of each phase."""
    out_of_plane_amplitude: float = 0.0
    """Amplitude of the out-of-plane libration after the reel-in, rad: max |phi| over the
    hold (turning points and the hold's ends). With no hold, the small-phi estimate
    sqrt(phi^2 + phi'^2 / w^2), w^2 = (theta' + 1)^2 + 3 cos^2 theta, at the reel's end."""
    out_of_plane_method: str = "planar"
    """How ``out_of_plane_amplitude`` was found: "hold maximum", "small-phi energy" or
    "planar" (phi identically 0)."""
    passages: int = 0
    """Passages of theta through +-pi/2 (e_x = 0) during the hold."""
    phi: np.ndarray | None = field(default=None, repr=False)
    phi_rate: np.ndarray | None = field(default=None, repr=False)

    SPATIAL_KEYS = ("phi0", "phi_rate0", "phi_end", "phi_rate_end", "phi_max",
                    "out_of_plane_amplitude", "out_of_plane_method", "passages")


@dataclass(kw_only=True, repr=False)  # SimulationResult's short repr, not the fields'
class SpatialSimulationResult(SimulationResult, SpatialResult):
    """A :class:`~tetherdyn.dynamics.trajectory_result.SimulationResult` with the out-of-plane
    fields of :class:`SpatialResult`; what :func:`tetherdyn.simulate` returns for a start out
    of the orbital plane (phi0 or phi_rate0 nonzero).

    In a 3-D run ``energy`` is E3 and ``state`` may be "undetermined" (E3 >= 3/2 and no
    passage of theta through +-pi/2 within ``hold``).

    Parameters
    ----------
    **fields
        Those of both parents (angles rad, rates and times nondimensional, tension in
        m_bar Omega^2 L_i), by keyword.

    Examples
    --------
    >>> import tetherdyn as td
    >>> r = td.simulate(0.2, 10.0, 0.14, phi0=0.01)
    >>> type(r).__name__, r.state
    ('SpatialSimulationResult', 'oscillating')
    """

    DEPRECATED_KEYS: ClassVar[tuple[str, ...]] = ()  # its out-of-plane keys are its own

    def series_fields(self) -> dict[str, tuple[str, str]]:
        """The planar series and phi, phi_rate (:data:`SPATIAL_SERIES`), in file order."""
        return {**SERIES, **SPATIAL_SERIES}

    def _shown(self) -> list[tuple[str, str]]:
        from tetherdyn.files.reprs import number as n

        rows = SimulationResult._shown(self)
        rows.insert(3, ("out_of_plane_amplitude", n(self.out_of_plane_amplitude, "rad")))
        return rows

    def summary(self) -> dict[str, Any]:
        """The scalar outcome, planar keys and :data:`SpatialResult.SPATIAL_KEYS`.

        Returns
        -------
        dict
            Plain Python values (angles rad), JSON-ready.

        Examples
        --------
        >>> import tetherdyn as td
        >>> s = td.simulate(0.2, 10.0, 0.14, phi0=0.01).summary()
        >>> s["out_of_plane_method"], round(s["phi0"], 3)
        ('hold maximum', 0.01)
        """
        out = SimulationResult.summary(self)
        out.update({k: getattr(self, k) for k in SpatialResult.SPATIAL_KEYS})
        return out
