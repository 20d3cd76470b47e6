"""The planar-dumbbell model in nondimensional form.

Source: the engineering note "Analysis and Design for No-Spin Tethered Satellite Retrieval"
eqs. (1)-(15), as corrected on the docs' Theory page (``docs/theory.md``, "Corrections").

Nondimensional variables: tau = Omega t, L~ = L / L_i, c~ = c / Omega, x1 = theta (angle
from the local vertical, positive toward the orbital motion), x2 = theta' = d theta / d tau.

Angular equation for a general length law L~(tau):

    x2' = -2 (L~'/L~) (1 + x2) - (3/2) sin 2 x1

which for the exponential law (L~'/L~ = -c~) is the note's eq. (15),
``x2' = 2 c~ (1 + x2) - (3/2) sin 2 x1``, and with the length held (L~' = 0) the pendulum
``x2' = -(3/2) sin 2 x1``.

Tension (note eq. 11, corrected: the note prints ``theta^2`` where ``theta'^2`` belongs)::

    T / (m_bar Omega^2 L_i) = L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~''

A tether cannot push: where this is <= 0 the tether is slack and the rigid model does not
hold; callers report that, never hide it.

Everything here takes and returns plain floats or numpy arrays; no units, I/O or plotting.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

#: Pendulum energy of the separatrix: E < 3/2 librates, E > 3/2 spins (notes section 4).
SEPARATRIX_ENERGY = 1.5
#: The verdict codes of a run or a map cell (a map's ``state``): librating, or spinning
#: prograde (theta' > 0) or retrograde; the one definition the kernels and the schema take.
OSCILLATING, SPINNING_PROGRADE, SPINNING_RETROGRADE = 0, 1, 2
#: Once E exceeds this while the tether can only shorten (L~' <= 0 for the rest of the
#: reel) the trajectory can never return below the separatrix: E >= 2 gives |x2| >= 1, so
#: dE/dtau = -2 (L~'/L~) x2 (1 + x2) >= 0 (notes section 4; see :func:`spin_exit_energy`).
SPIN_CERTAIN_ENERGY = 2.0


def energy_rate(x2: ArrayLike, log_rate: ArrayLike) -> np.ndarray:
    """dE/dtau = -2 (L~'/L~) x2 (1 + x2) along a trajectory (from the equations of motion).

    Differentiating E = x2^2/2 + (3/2) sin^2 x1 and substituting x2' cancels the gravity
    gradient, leaving only the work of the reel.

    Parameters
    ----------
    x2 : array_like
        Nondimensional rate theta' = d theta / d tau.
    log_rate : array_like
        L~'/L~ (1 / unit tau).

    Returns
    -------
    numpy.ndarray
        dE/dtau (nondimensional).

    Examples
    --------
    Reeling in (L~'/L~ = -0.3) adds energy to a forward rotation and none at x2 = -1 (at rest in
    the inertial frame):

    >>> from tetherdyn.core.model import energy_rate
    >>> energy_rate([0.5, -1.0], -0.3).round(12).tolist()
    [0.45, -0.0]
    """
    x2 = np.asarray(x2, dtype=float)
    return -2.0 * np.asarray(log_rate) * x2 * (1.0 + x2)


def spin_exit_energy(shortening: bool, margin: float = 0.0) -> float:
    """The exact early-exit rule: the energy above which spin is certain, or inf.

    ``shortening``: the tether only shortens for the rest of the reel (L~' <= 0 from now to
    the stop: every built-in law when R > 1, smooth stop included). Then once E >= 2,
    |x2| >= 1, so x2 (1 + x2) >= 0 and dE/dtau >= 0 (:func:`energy_rate`): E never drops
    below 2 again, and the cell is certainly spinning. When the tether lengthens
    (deployment, R < 1) the sign flips and E can fall back through 3/2 (issue 10: 1,913 of
    3,600 cells at R = 0.2, omega0 = -2.5 were wrong under the old rule), and a user law may
    change the sign of L~': no rule holds, and this returns inf (integrate to the end).
    ``margin`` covers the error of an approximate E (the fast pass's).

    Parameters
    ----------
    shortening : bool
        The tether only shortens for the rest of the reel.
    margin : float
        Added to the threshold for the error of an approximate energy (nondimensional, >= 0).

    Returns
    -------
    float
        The exit energy (nondimensional), or inf when no early exit is safe.

    Examples
    --------
    >>> from tetherdyn.core.model import spin_exit_energy
    >>> spin_exit_energy(True, 0.05), spin_exit_energy(False)
    (2.05, inf)
    """
    return SPIN_CERTAIN_ENERGY + margin if shortening else math.inf


def _angular_accel(x1: Any, x2: Any, log_rate: Any, sin: Callable[[Any], Any]) -> Any:
    """x2' = -2 (L~'/L~) (1 + x2) - (3/2) sin 2 x1: the one definition of the angular
    equation, for :func:`rhs` (numpy's sine) and :func:`rhs_scalar` (math's)."""
    return -2.0 * log_rate * (1.0 + x2) - 1.5 * sin(2.0 * x1)


def rhs(x1: ArrayLike, x2: ArrayLike, log_rate: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Right-hand side of the nondimensional equations of motion, on arrays.

    Parameters
    ----------
    x1, x2
        Angle theta (rad) and nondimensional rate theta' = d theta / d tau.
    log_rate
        L~'/L~ (1 / unit tau), the logarithmic rate of change of the length (``-c~`` for the
        exponential law during the reel-in, 0 during a hold).

    Returns
    -------
    x1', x2' : numpy.ndarray
        theta' and theta'' = d^2 theta / d tau^2, broadcast over the inputs.

    See Also
    --------
    rhs_scalar : the same equations on plain floats, as the ODE solver calls them.

    Examples
    --------
    At rest at 0.3 rad during a hold only the gravity gradient acts, -(3/2) sin 0.6:

    >>> from tetherdyn.core.model import rhs
    >>> d1, d2 = rhs([0.0, 0.3], [0.0, 0.0], 0.0)
    >>> d1.tolist(), d2.round(6).tolist()
    ([0.0, 0.0], [-0.0, -0.846964])
    """
    x1 = np.asarray(x1, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    return x2, _angular_accel(x1, x2, np.asarray(log_rate), np.sin)


def rhs_scalar(x1: float, x2: float, log_rate: float) -> tuple[float, float]:
    """:func:`rhs` on plain floats: the form :func:`scipy.integrate.solve_ivp` calls.

    ``math.sin`` of a float is ~10x cheaper than ``numpy.sin`` of a 0-d array, and the solver
    calls this once per stage (12 times per DOP853 step).

    Parameters
    ----------
    x1, x2
        Angle theta (rad) and nondimensional rate theta'.
    log_rate
        L~'/L~ (1 / unit tau).

    Returns
    -------
    x1', x2' : float
        theta' and theta''.

    Examples
    --------
    The exponential reel-in (L~'/L~ = -c~ = -0.3) from rest at the vertical pulls the rate
    forward, x2' = 2 c~:

    >>> from tetherdyn.core.model import rhs_scalar
    >>> rhs_scalar(0.0, 0.0, -0.3)
    (0.0, 0.6)
    """
    return x2, _angular_accel(x1, x2, log_rate, math.sin)


def tension(x1: ArrayLike, x2: ArrayLike, length: ArrayLike, length_dd: ArrayLike) -> np.ndarray:
    """Nondimensional tether tension T / (m_bar Omega^2 L_i).

    Parameters
    ----------
    x1, x2
        Angle (rad) and nondimensional rate.
    length, length_dd
        L~ and L~'' = d^2 L~ / d tau^2 at the same instant.

    Returns
    -------
    numpy.ndarray
        T / (m_bar Omega^2 L_i) (nondimensional; <= 0 is slack).

    Examples
    --------
    Hanging at rest along the local vertical at full length the tension is 3 (the gravity
    gradient, 3 Omega^2 L per unit reduced mass):

    >>> from tetherdyn.core.model import tension
    >>> float(tension(0.0, 0.0, 1.0, 0.0))
    3.0
    """
    x1 = np.asarray(x1, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    return np.asarray(length) * (x2 * x2 + 2.0 * x2 + 3.0 * np.cos(x1) ** 2) - np.asarray(
        length_dd
    )


def tension_rate(x1: ArrayLike, x2: ArrayLike, length: ArrayLike, rate: ArrayLike,
                 accel: ArrayLike, jerk: ArrayLike) -> np.ndarray:
    """d/dtau of :func:`tension` along a trajectory, in units of m_bar Omega^3 L_i.

    With P = x2^2 + 2 x2 + 3 cos^2 x1 and x2' from :func:`rhs` (log rate L~'/L~)::

        T' = L~' P + L~ (2 (1 + x2) x2' - 3 x2 sin 2 x1) - L~'''

    (``accel`` = L~'' does not enter; it is accepted so that the four length derivatives are
    passed together.)

    Parameters
    ----------
    x1, x2
        Angle (rad) and nondimensional rate.
    length, rate, accel, jerk
        L~ and its first three derivatives in tau at the same instant.

    Returns
    -------
    numpy.ndarray
        dT/dtau in units of m_bar Omega^3 L_i.

    Examples
    --------
    At rest on the vertical with the length held nothing changes:

    >>> from tetherdyn.core.model import tension_rate
    >>> float(tension_rate(0.0, 0.0, 1.0, 0.0, 0.0, 0.0))
    0.0
    """
    x1 = np.asarray(x1, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    ell = np.asarray(length, dtype=float)
    rate = np.asarray(rate, dtype=float)
    _, x2d = rhs(x1, x2, rate / ell)
    p = x2 * x2 + 2.0 * x2 + 3.0 * np.cos(x1) ** 2
    return (rate * p + ell * (2.0 * (1.0 + x2) * x2d - 3.0 * x2 * np.sin(2.0 * x1))
            - np.asarray(jerk, dtype=float))


def energy(x1: ArrayLike, x2: ArrayLike) -> np.ndarray:
    """Pendulum first integral of the hold phase, E = x2^2 / 2 + (3/2) sin^2 x1.

    Parameters
    ----------
    x1, x2 : array_like
        Angle theta (rad) and nondimensional rate theta'.

    Returns
    -------
    numpy.ndarray
        E (nondimensional): < 3/2 librates, > 3/2 spins.

    Examples
    --------
    >>> import math
    >>> from tetherdyn.core.model import energy
    >>> float(energy(math.pi / 2, 0.0))
    1.5
    """
    x1 = np.asarray(x1, dtype=float)
    x2 = np.asarray(x2, dtype=float)
    return 0.5 * x2 * x2 + 1.5 * np.sin(x1) ** 2


def turning_angle(e: ArrayLike) -> np.ndarray:
    """asin(sqrt(2E/3)) (rad) for energy ``e``, 2E/3 clipped to [0, 1]; no spin mask.

    The one place of the amplitude formula: :func:`amplitude` masks the spins with NaN,
    the map and dispersion outcomes with their own state test and fill (the 3-D Jacobi
    integral E3 bounds the angle from the vertical the same way). NaN stays NaN.

    Parameters
    ----------
    e : array_like
        Pendulum energy E (nondimensional).

    Returns
    -------
    numpy.ndarray
        The turning angle, rad (pi/2 for E >= 3/2).

    Examples
    --------
    >>> from tetherdyn.core.model import turning_angle
    >>> turning_angle([0.0, 0.75, 2.0]).round(6).tolist()
    [0.0, 0.785398, 1.570796]
    """
    e = np.asarray(e, dtype=float)
    with np.errstate(invalid="ignore"):
        return np.arcsin(np.sqrt(np.clip(2.0 * e / 3.0, 0.0, 1.0)))


def amplitude(e: ArrayLike) -> np.ndarray:
    """Libration amplitude (rad) for pendulum energy ``e``; NaN where ``e >= 3/2`` (spin).

    From E = (3/2) sin^2 x1_max at the turning point: x1_max = asin(sqrt(2E/3)), the
    :func:`turning_angle` of E (an array of E gives an array of amplitudes).

    >>> from tetherdyn.core.model import amplitude
    >>> amplitude([0.0, 0.375, 2.0]).round(6).tolist()
    [0.0, 0.523599, nan]
    """
    e = np.asarray(e, dtype=float)
    return np.where(e < SEPARATRIX_ENERGY, turning_angle(e), np.nan)


#: Half the small-amplitude libration period, pi / sqrt(3): the pendulum theta'' =
#: -(3/2) sin 2 theta has frequency sqrt(3) at small amplitude, and its period only grows
#: with the amplitude, so no libration changes the sign of theta' more often than this.
HALF_PERIOD_MIN = math.pi / math.sqrt(3.0)


def libration_period(amp: ArrayLike) -> np.ndarray:
    """Period (in tau) of a libration of amplitude ``amp`` (rad, |amp| < pi/2).

    With phi = 2 theta the hold is phi'' = -3 sin phi, a pendulum of frequency sqrt(3) and
    amplitude 2 amp, so T = 4 K(m) / sqrt(3) with m = sin^2(amp) (complete elliptic integral
    of the first kind, parameter m); T -> 2 pi / sqrt(3) at small amplitude, inf at pi/2.

    Parameters
    ----------
    amp : array_like
        Libration amplitude, rad (|amp| < pi/2).

    Returns
    -------
    numpy.ndarray
        The period in tau (nondimensional).

    Examples
    --------
    >>> import math
    >>> from tetherdyn.core.model import libration_period
    >>> round(float(libration_period(0.0)), 6) == round(2 * math.pi / math.sqrt(3), 6)
    True
    """
    from scipy.special import ellipk

    return 4.0 * ellipk(np.sin(np.asarray(amp, dtype=float)) ** 2) / math.sqrt(3.0)


#: Relative distance below pi/2 of the largest amplitude :func:`sign_change_reach` brackets
#: (the period is infinite at pi/2 itself) and its root's tolerance, rad.
REACH_TOP_GAP = 1e-15
REACH_XTOL = 1e-12


def sign_change_reach(hold: float) -> float:
    """Largest libration amplitude (rad) whose half period fits in ``hold``: the note's
    sign-change test can only see librations up to it (0 if hold < :data:`HALF_PERIOD_MIN`).

    Parameters
    ----------
    hold : float
        Duration of the hold in tau (nondimensional).

    Returns
    -------
    float
        The amplitude, rad (0 to pi/2).

    Examples
    --------
    >>> from tetherdyn.core.model import sign_change_reach
    >>> sign_change_reach(1.0), round(sign_change_reach(40.0), 4)
    (0.0, 1.5708)
    """
    from scipy.optimize import brentq

    if hold <= HALF_PERIOD_MIN:
        return 0.0
    top = 0.5 * math.pi * (1.0 - REACH_TOP_GAP)
    if 0.5 * float(libration_period(top)) <= hold:
        return 0.5 * math.pi
    return float(brentq(lambda a: 0.5 * float(libration_period(a)) - hold, 0.0, top,
                        xtol=REACH_XTOL))
