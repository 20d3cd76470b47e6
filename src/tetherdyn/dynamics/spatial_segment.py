"""One segment of a 3-D run (reel-in or hold): the planar segment's length law with the 3-D
right-hand side and tension of the unit vector (:mod:`tetherdyn.core.spatial`), its exact
tension scan, and the events the run watches (:func:`segment_events`).

A *segment* is one smooth piece of the length law integrated on its own (the reel-in, or
the hold at 1/R); "phase" is kept for the phase portrait and for the results' public
``phase`` flag (0 reel-in, 1 hold).

Nondimensional (tau = Omega t; tension in m_bar Omega^2 L_i); used by
:func:`tetherdyn.dynamics.spatial.simulate_spatial`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from tetherdyn.core import slack as _slack
from tetherdyn.core.spatial import rhs, tension3, unit_vector_accel

from .segments import _Segment as _PlanarSegment


class SpatialSegment(_PlanarSegment):
    """The planar segment's length (the law, or the hold at 1/R) with the 3-D right-hand
    side and tension."""

    def fun(self, t: float, y: np.ndarray) -> list[float]:
        return rhs(y, self.log_rate(t))

    def tension(self, t: float, y: np.ndarray) -> float:
        return tension3(y, *self.values(t))

    def tensions(self, t: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The tension at times ``t`` (1-D) of states ``y`` (shape (6, t.size)), vectorised:
        :func:`tension3` term by term (:func:`unit_vector_accel` is plain arithmetic)."""
        ell, acc = self.arrays(t)
        if self.law is None:
            k = np.zeros_like(t)
        else:
            k = np.asarray(self.law.rate(t), float) / ell
        lam = unit_vector_accel(*y, k)[3]
        return ell * lam - acc

    def tension_scan(self, sol: Any) -> _slack.Scan:
        """Exact tension extremes and slack intervals of this segment on ``sol``'s dense
        output (:func:`tetherdyn.core.slack.scan`, turning points by bounded minimisation)."""
        dense = _slack.Dense(sol.sol)
        return _slack.scan(lambda t: self.tensions(t, dense(t)), sol.t)


def segment_events(segment: SpatialSegment, stop_at_passage: bool = False) -> list[Any]:
    """e_x = 0 (theta through +-pi/2; terminal if ``stop_at_passage``), phi' = 0
    (e_z' = 0), theta' = 0."""
    def horizontal(t: float, y: np.ndarray) -> float:
        return float(y[0])

    def phi_turn(t: float, y: np.ndarray) -> float:
        return float(y[5])

    def theta_turn(t: float, y: np.ndarray) -> float:
        return float(y[0] * y[4] - y[1] * y[3])

    horizontal.terminal = stop_at_passage  # type: ignore[attr-defined]
    return [horizontal, phi_turn, theta_turn]


def abs_phi(y: np.ndarray) -> np.ndarray:
    """|phi| (rad) of one state (shape (6,): e, e') or of states in rows (shape (k, 6)),
    as an array of 1 or k values."""
    y = np.atleast_2d(np.asarray(y, float))
    return np.abs(np.arctan2(y[..., 2], np.hypot(y[..., 0], y[..., 1])))
