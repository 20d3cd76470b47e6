"""Length laws: the prescribed tether length L~(tau) during a reel-in, held afterwards.

A law is a small object with the contract of :class:`LengthLaw`:

- ``duration``: the nondimensional reel-in time (the reel stops there) > 0;
- ``length(tau)``, ``rate(tau)``, ``accel(tau)``: L~, L~' and L~'' for 0 <= tau <= duration
  (vectorised over ``tau``), with L~(0) = 1 and L~(duration) = 1 / R;
- ``name``: a short identifier recorded in results;
- optionally ``jerk(tau)``: L~''', used to locate the tension's exact minimum from the roots
  of dT/dtau. Without it the minimum comes from a bounded minimisation of T itself
  (:mod:`tetherdyn.core.slack`); both are exact, the first is cheaper. The built-in laws have it.

After ``duration`` the integrator holds the length at 1/R with zero rate and acceleration;
laws never have to handle tau > duration. A user adds a law by subclassing
:class:`LengthLaw` and overriding ``length``, ``rate`` and ``accel`` (or by writing any object
with the same attributes); the integrator needs nothing else.

Built in:

- :class:`ExponentialLaw`, the note's eq. (3): L~ = exp(-c~ tau), tau_r = ln(R) / c~;
- :class:`UniformLaw`: constant L~' between the same end lengths in the same duration, so
  that the two can be compared manoeuvre for manoeuvre.

The stop of the reel
--------------------
A law whose rate jumps to zero at the stop needs an impulsive constraint force there (model
notes section 8): the tension formula's -L~'' term holds a delta of weight L~'(stop-), in
units of m_bar Omega L_i (:func:`stop_impulse`); negative, a push, for a retrieval. The
start is the opposite, a delta of weight -L~'(0+) (:func:`start_impulse`).

Both built-in laws take a smooth stop, ``stop_ramp = D`` (nondimensional): the law is run in
a warped time, its *progress* p(tau), with

    p = tau                                   for tau <= tau_1 = tau_r - D/2,
    p = tau_1 + D S(sigma),  sigma = (tau - tau_1) / D,   for tau_1 <= tau <= tau_r + D/2,

    s(sigma) = p' = (1 + cos(pi sigma)) / 2,    S(sigma) = sigma/2 + sin(pi sigma) / (2 pi),

so the rate is brought from its full value to zero over D with zero slope at both ends
(L~'' is continuous: the tension has no jump and no impulse at the stop). Because
S(1) = 1/2, the progress at the end is tau_r: the final length is exactly 1/R, reached D/2
after the abrupt law would have stopped. With f the unramped law, L~ = f(p),
L~' = f'(p) p', L~'' = f''(p) p'^2 + f'(p) p''. The ramp needs 0 <= D <= 2 tau_r.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import checks as _checks

LAW_NAMES = ("exponential", "uniform")


def ramp_scale(sigma: float) -> float:
    """s(sigma) = (1 + cos(pi sigma)) / 2: the rate's fraction left, sigma in [0, 1].

    Parameters
    ----------
    sigma : float
        Progress through the smooth stop, 0 to 1 (nondimensional).

    Returns
    -------
    float
        s(sigma), 1 at the start of the ramp, 0 at its end.

    Examples
    --------
    >>> from tetherdyn.core.laws import ramp_scale
    >>> ramp_scale(0.0), ramp_scale(1.0)
    (1.0, 0.0)
    """
    return 0.5 * (1.0 + math.cos(math.pi * sigma))


def ramp_progress(sigma: float) -> float:
    """S(sigma) = int_0^sigma s = sigma/2 + sin(pi sigma)/(2 pi); S(1) = 1/2.

    Parameters
    ----------
    sigma : float
        Progress through the smooth stop, 0 to 1.

    Returns
    -------
    float
        S(sigma), the ramp's equivalent time in units of D.

    Examples
    --------
    >>> from tetherdyn.core.laws import ramp_progress
    >>> ramp_progress(1.0)
    0.5
    """
    return 0.5 * sigma + math.sin(math.pi * sigma) / (2.0 * math.pi)


def ramp_slope(sigma: float) -> float:
    """ds/dsigma = -(pi/2) sin(pi sigma).

    Parameters
    ----------
    sigma : float
        Progress through the smooth stop, 0 to 1.

    Returns
    -------
    float
        ds/dsigma.

    Examples
    --------
    >>> from tetherdyn.core.laws import ramp_slope
    >>> ramp_slope(0.0)
    -0.0
    """
    return -0.5 * math.pi * math.sin(math.pi * sigma)


def check_stop_ramp(stop_ramp: Any, tau_r: float) -> float:
    """A stop-ramp duration D: finite, 0 <= D <= 2 tau_r (the ramp starts at tau_r - D/2).

    Parameters
    ----------
    stop_ramp : object
        D, nondimensional duration of the smooth stop.
    tau_r : float
        The abrupt law's reel-in duration, nondimensional.

    Returns
    -------
    float
        D.

    Examples
    --------
    >>> from tetherdyn.core.laws import check_stop_ramp
    >>> check_stop_ramp(1.0, 7.0)
    1.0
    """
    d = _checks.nonnegative("stop ramp (nondimensional duration)", stop_ramp)
    if d > 2.0 * tau_r:
        raise ValueError(
            f"stop ramp ({d:g}) must be at most twice the reel-in duration "
            f"(2 tau_r = {2.0 * tau_r:g}): the ramp is centred on the abrupt stop at tau_r")
    return d


class LengthLaw:
    """Base class of a length law; see the module docstring for the contract.

    A built-in law implements :meth:`profile` (the unramped law f(p) and its two
    derivatives) and gets the smooth stop for free; a user law may instead override
    ``length``, ``rate`` and ``accel`` directly.

    Parameters
    ----------
    c : float
        Nondimensional reel rate c~.
    ratio : float
        R = L_i / L_f.
    stop_ramp : float
        D, the smooth stop's duration in tau (0: abrupt).

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.core.laws import LengthLaw
    >>> class Half(LengthLaw):  # the exponential law's profile, written out
    ...     name = "half"
    ...     def profile(self, p):
    ...         f = np.exp(-self.c * p)
    ...         return f, -self.c * f, self.c ** 2 * f
    >>> law = Half(0.3, 10.0)
    >>> round(float(law.length(law.duration)), 12)
    0.1
    """

    name = "custom"

    def __init__(self, c: float, ratio: float, stop_ramp: float = 0.0) -> None:
        self.c, self.ratio, self.tau_nominal = _checks.reel_in(c, ratio)
        self.stop_ramp = check_stop_ramp(stop_ramp, self.tau_nominal)
        self.ramp_start = self.tau_nominal - 0.5 * self.stop_ramp
        self.duration = self.tau_nominal + 0.5 * self.stop_ramp

    def profile(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f, f', f'') of the unramped law at progress ``p``.

        Parameters
        ----------
        p : numpy.ndarray
            Progress (warped time) in tau, nondimensional.

        Returns
        -------
        f, f', f'' : numpy.ndarray
            L~ and its first two derivatives in p.

        Examples
        --------
        >>> import numpy as np
        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> f, f1, f2 = ExponentialLaw(0.3, 10.0).profile(np.array([0.0]))
        >>> f.tolist(), f1.round(12).tolist(), f2.round(12).tolist()
        ([1.0], [-0.3], [0.09])
        """
        raise NotImplementedError  # pragma: no cover - interface

    def progress(self, tau: ArrayLike) -> tuple[Any, Any, Any]:
        """(p, p', p'') of the warped time (module docstring); p = tau without a ramp.

        Floats for a float ``tau`` (the integrator's right-hand side calls this once per
        evaluation), arrays otherwise.

        Parameters
        ----------
        tau : array_like
            Time, nondimensional.

        Returns
        -------
        p, p', p'' : array_like
            The warped time and its first two derivatives in tau.

        Examples
        --------
        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> ExponentialLaw(0.3, 10.0).progress(1.0)  # no ramp: p = tau
        (1.0, 1.0, 0.0)
        """
        if isinstance(tau, float):
            d, t1 = self.stop_ramp, self.ramp_start
            if d == 0.0 or tau <= t1:
                return tau, 1.0, 0.0
            sig = min((tau - t1) / d, 1.0)
            return t1 + d * ramp_progress(sig), ramp_scale(sig), ramp_slope(sig) / d
        t = np.asarray(tau, dtype=float)
        if self.stop_ramp == 0.0:
            return t, np.ones_like(t), np.zeros_like(t)
        d, t1 = self.stop_ramp, self.ramp_start
        sig = np.clip((t - t1) / d, 0.0, 1.0)
        ramp = t > t1
        p = np.where(ramp, t1 + d * (0.5 * sig + np.sin(np.pi * sig) / (2.0 * np.pi)), t)
        p1 = np.where(ramp, 0.5 * (1.0 + np.cos(np.pi * sig)), 1.0)
        p2 = np.where(ramp, -0.5 * np.pi * np.sin(np.pi * sig) / d, 0.0)
        return p, p1, p2

    def length(self, tau: ArrayLike) -> np.ndarray:
        """L~(tau) = L / L_i during the reel, 0 <= tau <= :attr:`duration`.

        Parameters
        ----------
        tau : array_like
            Time, nondimensional.

        Returns
        -------
        numpy.ndarray
            L~, nondimensional.

        Examples
        --------
        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> law = ExponentialLaw(0.3, 10.0)
        >>> float(law.length(0.0)), round(float(law.length(law.duration)), 12)
        (1.0, 0.1)
        """
        return self.profile(self.progress(tau)[0])[0]

    def rate(self, tau: ArrayLike) -> np.ndarray:
        """L~'(tau) = d L~ / d tau during the reel.

        Parameters
        ----------
        tau : array_like
            Time, nondimensional.

        Returns
        -------
        numpy.ndarray
            L~', 1 / unit tau.

        Examples
        --------
        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> float(ExponentialLaw(0.3, 10.0).rate(0.0))
        -0.3
        """
        p, p1, _ = self.progress(tau)
        return self.profile(p)[1] * p1

    def accel(self, tau: ArrayLike) -> np.ndarray:
        """L~''(tau) = d^2 L~ / d tau^2 during the reel.

        Parameters
        ----------
        tau : array_like
            Time, nondimensional.

        Returns
        -------
        numpy.ndarray
            L~'', 1 / unit tau^2.

        Examples
        --------
        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> round(float(ExponentialLaw(0.3, 10.0).accel(0.0)), 12)
        0.09
        """
        p, p1, p2 = self.progress(tau)
        _, f1, f2 = self.profile(p)
        return f2 * p1 * p1 + f1 * p2

    def log_rate(self, tau: ArrayLike) -> np.ndarray:
        """L~'/L~, the coefficient that enters the angular equation.

        Parameters
        ----------
        tau : array_like
            Time, nondimensional.

        Returns
        -------
        numpy.ndarray
            L~'/L~, 1 / unit tau.

        Examples
        --------
        >>> from tetherdyn.core.laws import UniformLaw
        >>> round(float(UniformLaw(0.3, 10.0).log_rate(0.0)), 6)
        -0.11726
        """
        return self.rate(tau) / self.length(tau)

    def warped_jerk(self, tau: ArrayLike, f3: Any) -> np.ndarray:
        """L~''' = f''' p'^3 + 3 f'' p' p'' + f' p''' of the warped law, with f''' = f3(p).

        In the ramp p''' = -(pi^2 / 2) cos(pi sigma) / D^2 (0 outside): it jumps at the ramp's
        start and end, so dT/dtau does too (the tension has a kink there, no jump). A
        built-in law's ``jerk`` calls this with its own f'''; a user law that overrides
        ``length``/``rate``/``accel`` has no ``jerk`` unless it defines one.

        Parameters
        ----------
        tau : array_like
            Time, nondimensional.
        f3 : callable
            f'''(p) of the unramped law.

        Returns
        -------
        numpy.ndarray
            L~''', 1 / unit tau^3.

        Examples
        --------
        >>> import numpy as np
        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> law = ExponentialLaw(0.3, 10.0)
        >>> float(law.warped_jerk(0.0, lambda p: -0.027 * np.exp(-0.3 * p)))
        -0.027
        """
        t = np.asarray(tau, dtype=float)
        p, p1, p2 = self.progress(t)
        _, f1, f2 = self.profile(p)
        p3 = np.zeros_like(p)
        if self.stop_ramp:
            d, t1 = self.stop_ramp, self.ramp_start
            sig = np.clip((t - t1) / d, 0.0, 1.0)
            p3 = np.where(t > t1, -0.5 * np.pi**2 * np.cos(np.pi * sig) / d**2, 0.0)
        return np.asarray(f3(p)) * p1**3 + 3.0 * f2 * p1 * p2 + f1 * p3


    def __repr__(self) -> str:
        ramp = f", stop_ramp={self.stop_ramp!r}" if getattr(self, "stop_ramp", 0.0) else ""
        return f"{type(self).__name__}(c={self.c!r}, ratio={self.ratio!r}{ramp})"


class ExponentialLaw(LengthLaw):
    """f(p) = exp(-c~ p) (note eq. 3 nondimensionalised); f' = -c~ f, f'' = c~^2 f.

    Parameters
    ----------
    c : float
        Nondimensional reel rate c~.
    ratio : float
        R = L_i / L_f.
    stop_ramp : float
        D, the smooth stop's duration in tau (0: abrupt).

    Examples
    --------
    >>> from tetherdyn.core.laws import ExponentialLaw
    >>> law = ExponentialLaw(0.3, 10.0)
    >>> round(law.duration, 6), float(law.log_rate(1.0))
    (7.675284, -0.3)
    """

    name = "exponential"

    def profile(self, p: Any) -> tuple[Any, Any, Any]:
        """(f, f', f'') = (exp(-c~ p), -c~ f, c~^2 f).

        Parameters
        ----------
        p : array_like
            Progress (warped time), nondimensional.

        Returns
        -------
        f, f', f'' : array_like
            L~ of the unramped law and its derivatives in p.

        Examples
        --------
        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> [round(float(x), 12) for x in ExponentialLaw(0.3, 10.0).profile(0.0)]
        [1.0, -0.3, 0.09]
        """
        f = math.exp(-self.c * p) if isinstance(p, float) else np.exp(-self.c * p)
        return f, -self.c * f, self.c * self.c * f

    def jerk(self, tau: ArrayLike) -> np.ndarray:
        """L~''' (f''' = -c~^3 f; see :meth:`LengthLaw.warped_jerk`).

        Parameters
        ----------
        tau : array_like
            Time, nondimensional.

        Returns
        -------
        numpy.ndarray
            L~''', 1 / unit tau^3.

        Examples
        --------
        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> round(float(ExponentialLaw(0.3, 10.0).jerk(0.0)), 12)
        -0.027
        """
        return self.warped_jerk(tau, lambda p: -self.c**3 * np.exp(-self.c * p))

    def log_rate(self, tau: ArrayLike) -> np.ndarray:
        """L~'/L~: exactly -c~ during the reel without a ramp, 0 after it.

        Parameters
        ----------
        tau : array_like
            Time, nondimensional.

        Returns
        -------
        numpy.ndarray
            L~'/L~, 1 / unit tau.

        Examples
        --------
        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> float(ExponentialLaw(0.3, 10.0).log_rate(1.0))
        -0.3
        """
        return -self.c * self.progress(tau)[1]


class UniformLaw(LengthLaw):
    """f(p) = 1 - (1 - 1/R) p / tau_r: the same end lengths and duration at a constant rate.

    Parameters
    ----------
    c : float
        Nondimensional reel rate c~ of the exponential law with the same duration.
    ratio : float
        R = L_i / L_f.
    stop_ramp : float
        D, the smooth stop's duration in tau (0: abrupt).

    Examples
    --------
    >>> from tetherdyn.core.laws import UniformLaw
    >>> round(float(UniformLaw(0.3, 10.0).rate(1.0)), 6)
    -0.11726
    """

    name = "uniform"

    def __init__(self, c: float, ratio: float, stop_ramp: float = 0.0) -> None:
        super().__init__(c, ratio, stop_ramp)
        self.slope = uniform_slope(self.ratio, self.tau_nominal)

    def profile(self, p: Any) -> tuple[Any, Any, Any]:
        """(f, f', f'') = (1 - (1 - 1/R) p / tau_r, -(1 - 1/R) / tau_r, 0).

        Parameters
        ----------
        p : array_like
            Progress (warped time), nondimensional.

        Returns
        -------
        f, f', f'' : array_like
            L~ of the unramped law and its derivatives in p.

        Examples
        --------
        >>> from tetherdyn.core.laws import UniformLaw
        >>> [round(float(x), 6) for x in UniformLaw(0.3, 10.0).profile(0.0)]
        [1.0, -0.11726, 0.0]
        """
        if isinstance(p, float):
            return 1.0 + self.slope * p, self.slope, 0.0
        return 1.0 + self.slope * p, np.full(np.shape(p), self.slope), np.zeros(np.shape(p))

    def jerk(self, tau: ArrayLike) -> np.ndarray:
        """L~''' (f''' = 0: nonzero only in a stop ramp; see :meth:`LengthLaw.warped_jerk`).

        Parameters
        ----------
        tau : array_like
            Time, nondimensional.

        Returns
        -------
        numpy.ndarray
            L~''', 1 / unit tau^3.

        Examples
        --------
        >>> from tetherdyn.core.laws import UniformLaw
        >>> float(UniformLaw(0.3, 10.0).jerk(1.0))
        0.0
        """
        return self.warped_jerk(tau, lambda p: np.zeros(np.shape(p)))


def uniform_slope(ratio: float, tau_r: float) -> float:
    """L~' of the uniform law: from 1 to 1/R in tau_r, -(1 - 1/R) / tau_r (0 if tau_r = 0).

    Parameters
    ----------
    ratio : float
        R = L_i / L_f.
    tau_r : float
        Reel-in duration, nondimensional.

    Returns
    -------
    float
        L~' (1 / unit tau).

    Examples
    --------
    >>> from tetherdyn.core.laws import uniform_slope
    >>> round(uniform_slope(10.0, 30.0), 12)
    -0.03
    """
    return -(1.0 - 1.0 / ratio) / tau_r if tau_r else 0.0


def start_impulse(law: Any) -> float:
    """Impulse of the tension at the start of the reel, in units of m_bar Omega L_i.

    -L~'(0+): the rate jumps from 0 to L~'(0+). Positive (a pull) for a retrieval.

    Parameters
    ----------
    law : LengthLaw
        The law.

    Returns
    -------
    float
        The impulse, m_bar Omega L_i (> 0: a pull).

    Examples
    --------
    >>> from tetherdyn.core.laws import ExponentialLaw, start_impulse
    >>> start_impulse(ExponentialLaw(0.3, 10.0))
    0.3
    """
    return -float(law.rate(0.0)) if law.duration > 0.0 else 0.0


def stop_impulse(law: Any) -> float:
    """Impulse of the tension at the stop of the reel, in units of m_bar Omega L_i.

    L~'(stop-) (model notes section 8): -c~/R for the abrupt exponential law,
    -(1 - 1/R)/tau_r for the abrupt uniform law, 0 with a smooth stop. Negative (a push,
    which a tether cannot give) for an abrupt retrieval.

    Parameters
    ----------
    law : LengthLaw
        The law.

    Returns
    -------
    float
        The impulse, m_bar Omega L_i (< 0: a push, the tether goes slack).

    Examples
    --------
    >>> from tetherdyn.core.laws import ExponentialLaw, stop_impulse
    >>> round(stop_impulse(ExponentialLaw(0.3, 10.0)), 12)
    -0.03
    >>> stop_impulse(ExponentialLaw(0.3, 10.0, stop_ramp=1.0))
    0.0
    """
    return float(law.rate(law.duration)) + 0.0 if law.duration > 0.0 else 0.0


_LAWS: dict[str, type[LengthLaw]] = {"exponential": ExponentialLaw, "uniform": UniformLaw}


def make_law(law: Any, c: float, ratio: float, stop_ramp: float = 0.0) -> LengthLaw:
    """Build a law from its name, or check and return a :class:`LengthLaw` instance.

    ``c``, ``ratio`` and ``stop_ramp`` are ignored when ``law`` is already an instance.


    Parameters
    ----------
    law : str or LengthLaw
        "exponential", "uniform" (:data:`LAW_NAMES`), or a law object.
    c : float
        Nondimensional reel rate c~.
    ratio : float
        R = L_i / L_f.
    stop_ramp : float
        D, the smooth stop's duration in tau (0: abrupt).

    Returns
    -------
    LengthLaw
        The law.

    Examples
    --------
    >>> from tetherdyn import make_law
    >>> law = make_law("exponential", 0.3, 10.0)
    >>> law.name, round(law.duration, 6)  # tau_r = ln(R) / c~
    ('exponential', 7.675284)
    >>> round(float(law.length(law.duration)), 12), float(law.rate(0.0))
    (0.1, -0.3)

    A smooth stop ends at the same length, D/2 later, with zero rate:

    >>> ramped = make_law("uniform", 0.3, 10.0, stop_ramp=1.0)
    >>> round(ramped.duration, 6), round(float(ramped.length(ramped.duration)), 12)
    (8.175284, 0.1)
    >>> abs(float(ramped.rate(ramped.duration)))
    0.0
    """
    if isinstance(law, str):
        _checks.choice("law", law, LAW_NAMES)
        return _LAWS[law](c, ratio, stop_ramp)
    for attr in ("duration", "length", "rate", "accel", "name"):
        if not hasattr(law, attr):
            raise TypeError(
                f"law must be one of {', '.join(LAW_NAMES)} or an object with the LengthLaw "
                f"contract (missing {attr!r}); got {law!r}"
            )
    if not (math.isfinite(law.duration) and law.duration >= 0.0):
        raise ValueError(f"law.duration must be finite and >= 0, got {law.duration!r}")
    return law
