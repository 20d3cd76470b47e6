"""Out-of-plane motion at an in-plane equilibrium, linearised (model notes section 9).

At an in-plane equilibrium (theta' = 0, theta = x1*; :mod:`tetherdyn.core.equilibria`) the
phi equation linearised in phi (sin phi cos phi ~ phi; the in-plane equation's phi terms are
of second order, so theta stays at x1*) is

    phi'' + 2 (L~'/L~) phi' + (1 + 3 cos^2 x1*) phi = 0,

for the exponential law (L~'/L~ = -c~) Jacobian [[0, 1], [-w^2, 2 c~]] with
w^2 = 1 + 3 cos^2 x1* (between 2.5 and 4 on the lower branch, 1 and 2.5 on the upper),
eigenvalues c~ +- sqrt(c~^2 - w^2). Since c~^2 <= 9/16 < 1 <= w^2 it is a focus on both
branches: unstable (anti-damped) for retrieval, stable for deployment, a center at c~ = 0.
Over the reel-in tau_r = ln(R)/c~ the envelope grows by exp(c~ tau_r) = R, whatever c~ is
(:meth:`OutOfPlane.growth`); for any law the damping factor is exp(-int L~'/L~) = R too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import checks as _checks
from .linear import Linearisation


@dataclass(frozen=True, kw_only=True)
class OutOfPlane(Linearisation):
    """Linearised out-of-plane motion at an in-plane equilibrium (module docstring): the
    fields of :class:`~tetherdyn.core.linear.Linearisation` (discriminant c~^2 - w^2, < 0
    for every c~ with equilibria: a focus) and the frequency w.

    Examples
    --------
    >>> from tetherdyn.core.out_of_plane import out_of_plane
    >>> o = out_of_plane(0.205758, 0.3)
    >>> o.type, round(o.growth(10.0), 6)
    ('unstable focus', 10.0)
    """

    frequency: float
    """w = sqrt(1 + 3 cos^2 x1*), the natural frequency of small phi (per unit tau)."""

    @property
    def growth_rate(self) -> float:
        """Largest real part of the eigenvalues: the envelope's exponential rate (c~), per
        unit tau.

        >>> from tetherdyn.core.equilibria import equilibria
        >>> round(equilibria(0.3)[0].out_of_plane.growth_rate, 12)
        0.3
        """
        return float(self.eigenvalues[0].real)

    def growth(self, ratio: float) -> float:
        """Growth factor of small phi over the reel-in to R = ``ratio`` (L_i / L_f):
        exp(Re lambda_max tau_r), tau_r = ln(R)/c~; for the focus exactly R (1/R, a damping,
        for a deployment).

        >>> from tetherdyn.core.equilibria import equilibria
        >>> round(equilibria(0.3)[0].out_of_plane.growth(10.0), 9)
        10.0
        """
        c = 0.5 * self.trace
        _, r, tau_r = _checks.reel_in(c, ratio)
        if tau_r == 0.0:
            return 1.0
        if self.discriminant < 0.0:  # a focus: Re lambda = c~, exp(c~ ln(R)/c~) = R
            return r
        return math.exp(self.growth_rate * tau_r)


def out_of_plane(theta: float, c: float) -> OutOfPlane:
    """Linearised phi motion at the in-plane equilibrium angle ``theta`` (rad), rate c~.

    Parameters
    ----------
    theta : float
        The in-plane equilibrium angle x1*, rad.
    c : float
        Nondimensional reel rate c~.

    Returns
    -------
    OutOfPlane
        The linearisation, its eigenvalues and type.

    Examples
    --------
    >>> from tetherdyn.core.out_of_plane import out_of_plane
    >>> round(out_of_plane(0.205758, 0.3).frequency, 6)
    1.968444
    """
    theta = _checks.finite("theta (rad)", theta)
    c = _checks.finite("c (nondimensional reel rate c~)", c)
    w2 = 1.0 + 3.0 * math.cos(theta) ** 2
    return OutOfPlane.of(np.array([[0.0, 1.0], [-w2, 2.0 * c]]), 2.0 * c, w2,
                         frequency=math.sqrt(w2))
