"""Phase portraits and reel-in-then-hold runs (the note's Figs. 4 and 5).

Phase-plane analysis of the reel-in equations and reel-in-then-hold runs: computed here,
drawn by :mod:`tetherdyn.plots`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core.equilibria import Equilibrium, equilibria, omega_nullcline
from tetherdyn.core.limits import SIMULATE_MAX_STEPS
from tetherdyn.core.model import rhs

from .trajectory import simulate
from .trajectory_result import SimulationResult


@dataclass(frozen=True)
class PhasePortrait:
    """Vector field, nullclines, equilibria and sample trajectories for one c~.

    Parameters
    ----------
    c : float
        Nondimensional reel rate c~.
    x1, x2 : numpy.ndarray
        The mesh axes: theta (rad) and theta' (nondimensional).
    u, v : numpy.ndarray
        x1' and x2' on the mesh.
    nullcline_x1, nullcline_x2 : numpy.ndarray
        The x2' = 0 nullcline.
    equilibria : list of Equilibrium
        The equilibria at c~.
    trajectories : list of (numpy.ndarray, numpy.ndarray)
        (x1, x2) samples of each sample trajectory.
    duration : float
        Their duration in tau (nondimensional).

    Examples
    --------
    >>> from tetherdyn.dynamics.portrait import phase_portrait
    >>> pp = phase_portrait(0.3, n=11)
    >>> pp.x1.shape, [e.type for e in pp.equilibria]
    ((11,), ['unstable focus', 'saddle'])
    """

    c: float
    x1: np.ndarray
    x2: np.ndarray
    u: np.ndarray
    """x1' on the (x2, x1) mesh."""
    v: np.ndarray
    """x2' on the (x2, x1) mesh."""
    nullcline_x1: np.ndarray
    nullcline_x2: np.ndarray
    """The x2' = 0 nullcline x2(x1) (the x1' = 0 nullcline is x2 = 0); NaN at c~ = 0."""
    equilibria: list[Equilibrium]
    trajectories: list[tuple[np.ndarray, np.ndarray]]
    duration: float

    def __repr__(self) -> str:
        """c~, the mesh and the equilibria's types; no arrays.

        >>> phase_portrait(0.3, n=5)  # doctest: +ELLIPSIS
        PhasePortrait(c~=0.3, equilibria=unstable focus, saddle, mesh=5 x 5, ...)
        """
        from tetherdyn.files.reprs import number as n
        from tetherdyn.files.reprs import plain

        kinds = ", ".join(e.type for e in self.equilibria) or "none"
        return plain("PhasePortrait", f"c~={n(float(self.c))}", [
            ("equilibria", kinds), ("mesh", " x ".join(str(k) for k in np.shape(self.u))),
            ("trajectories", str(len(self.trajectories))), ("duration", n(self.duration))])


def phase_portrait(c: float, *, x2_range: tuple[float, float] = (-2.0, 2.0),
                   n: int = 41, starts: list[tuple[float, float]] | None = None,
                   duration: float = 6.0) -> PhasePortrait:
    """Compute what a phase portrait of the reel-in equations at rate c~ shows.

    Trajectories are integrated forward for ``duration`` (nondimensional) from ``starts``
    (default: a spread of angles at rest plus the neighbourhoods of the equilibria).

    Parameters
    ----------
    c : float
        Nondimensional reel rate c~.
    x2_range : (float, float)
        The range of theta' shown (nondimensional).
    n : int
        Mesh points along each axis.
    starts : list of (float, float), optional
        (theta rad, theta') starts of the sample trajectories.
    duration : float
        Their duration in tau (nondimensional).

    Returns
    -------
    PhasePortrait
        The field, nullclines, equilibria and trajectories.

    Examples
    --------
    >>> from tetherdyn.dynamics.portrait import phase_portrait
    >>> pp = phase_portrait(0.3, n=11, starts=[(0.1, 0.0)], duration=2.0)
    >>> len(pp.trajectories)
    1
    """
    c = _checks.finite("c (nondimensional reel rate c~)", c)
    duration = _checks.positive("duration", duration)
    x1 = np.linspace(-math.pi / 2, math.pi / 2, n)
    x2 = np.linspace(x2_range[0], x2_range[1], n)
    X1, X2 = np.meshgrid(x1, x2)
    u, v = rhs(X1, X2, -c)
    xn = np.linspace(-math.pi / 2, math.pi / 2, 400)
    yn = omega_nullcline(xn, c) if c != 0 else np.full_like(xn, np.nan)
    eqs = equilibria(c)
    if starts is None:
        starts = [(th, 0.0) for th in np.linspace(-1.4, 1.4, 8)]
        for e in eqs:
            starts += [(e.theta + d, 0.0) for d in (-0.05, 0.05)]
    trajs = [_trajectory(c, th, om, duration, 2.0 * max(abs(x2[0]), abs(x2[-1])))
             for th, om in starts]
    return PhasePortrait(c=c, x1=x1, x2=x2, u=u, v=v, nullcline_x1=xn, nullcline_x2=yn,
                         equilibria=eqs, trajectories=trajs, duration=duration)


def _trajectory(c: float, theta0: float, omega0: float, duration: float,
                rate_limit: float) -> tuple[np.ndarray, np.ndarray]:
    """A reel-in trajectory (exponential law, autonomous in the phase plane) until
    ``duration`` or until it leaves the drawn window (|x2| > rate_limit, |x1| > 2.5)."""

    def f(t: float, y: np.ndarray) -> list[float]:
        d1, d2 = rhs(y[0], y[1], -c)
        return [float(d1), float(d2)]

    def leave(t: float, y: np.ndarray) -> float:
        return min(rate_limit - abs(y[1]), 2.5 - abs(y[0]))

    leave.terminal = True  # type: ignore[attr-defined]
    from scipy.integrate import solve_ivp  # lazily: scipy is most of the import time

    sol = solve_ivp(f, (0.0, duration), [theta0, omega0], method="DOP853", rtol=1e-10,
                    atol=1e-12, dense_output=True, events=[leave])
    t = np.linspace(0.0, sol.t[-1], max(2, math.ceil(sol.t[-1] * 40)))
    y = sol.sol(t)
    return y[0], y[1]


#: Hold of the Fig. 5 runs: three small-amplitude libration periods (2 pi / sqrt 3 each).
FIG5_HOLD = 3 * 2 * math.pi / math.sqrt(3.0)


def reel_in_runs(c: float, ratio: float, *, offsets: tuple[float, ...] = (-0.06, -0.03,
                 0.03, 0.06), hold: float | None = None,
                 max_steps: float | None = SIMULATE_MAX_STEPS) -> list[SimulationResult]:
    """Fig. 5: starts near the lower equilibrium (x1* + offset, at rest), reel in, hold.

    Without equilibria (|c~| > 3/4) the starts are offsets around x1 = pi/4, where the two
    branches merged. The hold lasts three small-amplitude libration periods by default.
    ``max_steps`` caps each run's integrator steps (see :func:`~tetherdyn.simulate`).

    Parameters
    ----------
    c, ratio : float
        The reel rate c~ and R = L_i / L_f, as :func:`~tetherdyn.simulate` takes them.
    offsets : tuple of float
        Start angles relative to the lower equilibrium, rad.
    hold : float, optional
        Duration of the hold in tau (nondimensional).
    max_steps : float, optional
        Cap on each run's integrator steps.

    Returns
    -------
    list of SimulationResult
        One run per offset.

    Examples
    --------
    >>> from tetherdyn.dynamics.portrait import reel_in_runs
    >>> [r.state for r in reel_in_runs(0.3, 10.0, offsets=(0.03,), hold=2.0)]
    ['oscillating']
    """
    c, ratio, _ = _checks.reel_in(c, ratio)
    eqs = equilibria(c)
    centre = eqs[0].theta if eqs else math.copysign(math.pi / 4, c)
    hold = FIG5_HOLD if hold is None else hold
    return [simulate(c, ratio, centre + d, 0.0, hold=hold, max_steps=max_steps)
            for d in offsets]
