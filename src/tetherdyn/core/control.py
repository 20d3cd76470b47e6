"""Closed-loop retrieval: feedback laws as data, their equations and their linearisation.

The note reels the tether in open loop (the length is prescribed). A controller closes the
loop instead. All values are nondimensional (model notes): tau = Omega t, L~ = L / L_i,
T~ = T / (m_bar Omega^2 L_i); L~c(tau) is the *commanded* length, the mission's length law
(exponential by default, to 1/R with its stop ramp, then held).

Tension laws (the length becomes a state, L~' = V):

    T~  = min(T~max, max(T~min, a (L~ - L~c) + b V + 3 L~c + g theta'))
    V'  = L~ [(theta' + 1)^2 - 1 + 3 cos^2 theta] - T~
    theta'' = -2 (V / L~) (1 + theta') - (3/2) sin 2 theta

- ``rupp`` (Rupp, NASA TM X-64963, 1971): T~max = inf. Linearised about station-keeping at
  the vertical its characteristic polynomial is s^4 + b s^3 + (a+4) s^2 + 3b s + 3(a-3),
  asymptotically stable exactly when a > 3 and b > 0 (Routh-Hurwitz: the Hurwitz
  determinants are b, b(a+1), 12 b^2 and 3(a-3) times that);
- ``saturated``: the same law bounded above as well (a winch's tension limit), the
  saturated tension law of the literature (Wen et al.). At station-keeping, unsaturated, it
  is Rupp's law;
- ``kissel``: Rupp's law with libration-rate feedback g theta' (T~max = inf). The source we
  hold for Kissel's work is the abstract of Rupp and Kissel's "Tetherline system for
  orbiting satellites" (NTRS, 1978), which names feedback of the length and its rate only;
  the published form of Kissel's law is not in it, so this is the form implemented, chosen
  because the libration rate is the one in-plane state Rupp's law leaves out. Linearised at
  station-keeping (L~ = 1 + x): x'' + b x' + (a - 3) x - (2 - g) theta' = 0 and
  theta'' + 2 x' + 3 theta = 0, so the polynomial is
  s^4 + b s^3 + (a + 4 - 2 g) s^2 + 3 b s + 3 (a - 3): the Hurwitz determinants are b,
  b (a + 1 - 2 g), 3 b^2 (4 - 2 g) and 3 (a - 3) times that, stable exactly when a > 3,
  b > 0 and g < 2 (g = 2 cancels the Coriolis coupling 2 theta' through which the reel
  damps the libration). g = 0 is Rupp's law.

Both start with L~ = 1 and V = L~c'(0). The tether cannot push: T~min >= 0.

A rate law (the length is a state through its logarithm, lambda = ln L~):

- ``rate-damping``: L~'/L~ = s(tau) (-c~ + k theta'), where s is 1 until the length reaches
  the start of the stop ramp, then the ramp's rate fraction over D
  (:func:`~tetherdyn.core.laws.ramp_scale`). The ramp starts when ln L~ = -ln R + c~ D/2,
  the open-loop law's shortening over its ramp, so the final length is 1/R up to the
  feedback's share during the ramp (reported as ``length_end``). Without a ramp the reel
  stops when L~ = 1/R. The angle obeys the note's eq. (1) with this rate; linearised
  about the retrieval equilibrium (sin 2 theta* = 4 c~ / 3) it is
  s^2 + 2 (k - c~) s + 3 cos 2 theta*, damped exactly when k > c~. The reel-in time is
  state dependent (``tau_reel``). It feeds back on the exponential law's rate, so that is
  the one law it flies (any other is refused, at the boundary and at the kernels' entry).

The scalar functions here use :mod:`math` on floats, so the compiled map kernels compile
these same definitions (:mod:`tetherdyn.numerics.control`): one implementation of each law.
Gains travel as a 5-array ``gp``: (a, b, T~min, T~max, g) for a tension law (g = 0 but for
Kissel's), (k, 0, 0, 0, 0) for a rate law.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import checks as _checks

__all__ = ["CONTROLLERS", "CONTROL_NAMES", "Controller", "Gain", "Linearisation",
           "commanded_tension", "get_controller", "linearise", "rate_log", "tension_rhs"]

#: Controller kinds: a tension law (length a state) or a reel-rate law.
TENSION, RATE = "tension", "rate"
#: The one length law a rate law flies (it feeds back on that law's rate).
RATE_LAW = "exponential"
#: Controller codes of the compiled kernels.
CONTROL_RUPP, CONTROL_SATURATED, CONTROL_RATE_DAMPING, CONTROL_KISSEL = 0, 1, 2, 3
#: Length of the gain array ``gp``.
N_GAINS = 5
#: Relative step of the central differences of :func:`linearise`: the Jacobian's error is
#: O(h^2) ~ 1e-12 of its entries, far below any eigenvalue a designer reads.
JACOBIAN_STEP = 1e-6
#: Real parts within this of zero are marginal, not stable: the differenced Jacobian's
#: eigenvalues carry errors of ~1e-10 (k = c~ of rate damping gives -3e-11).
MARGINAL = 1e-8


@dataclass(frozen=True)
class Gain:
    """One gain of a controller: name, default, the least value allowed and its meaning."""

    name: str
    default: float
    least: float
    doc: str


@dataclass(frozen=True)
class Controller:
    """A feedback law as data: its name, code, kind (tension or rate) and gains.

    Examples
    --------
    >>> from tetherdyn.core.control import get_controller
    >>> rupp = get_controller("rupp")
    >>> rupp.kind, [g.name for g in rupp.gains]
    ('tension', ['a', 'b', 't_min'])
    >>> rupp.check({"a": 5})
    {'a': 5.0, 'b': 1.0, 't_min': 0.0}
    """

    name: str
    code: int
    kind: str
    gains: tuple[Gain, ...]
    doc: str

    def check(self, gains: Mapping[str, Any] | None = None) -> dict[str, float]:
        """The controller's gains, defaults filled in, each finite and above its least value.

        Raises ValueError naming the gain for an unknown name or a value out of range.
        """
        given = dict(gains or {})
        names = [g.name for g in self.gains]
        for key in given:
            if key not in names:
                raise ValueError(f"the {self.name} law has no gain {key!r}; its gains are "
                                 f"{', '.join(names)}")
        out = {}
        for g in self.gains:
            value = _checks.finite(g.name, given.get(g.name, g.default))
            if value < g.least:
                raise ValueError(f"gain {g.name} of the {self.name} law must be >= "
                                 f"{g.least:g}, got {value:g}")
            out[g.name] = value
        if "t_max" in out and out["t_max"] <= out["t_min"]:
            raise ValueError(f"gain t_max must be > t_min ({out['t_min']:g}), "
                             f"got {out['t_max']:g}")
        return out

    def check_law(self, law: str) -> None:
        """Raise ValueError unless this controller can fly the length law named ``law``: a
        tension law commands any length law; a rate law feeds back on the exponential
        law's rate (L~'/L~ = s (-c~ + k theta')) and flies that law only.

        >>> from tetherdyn.core.control import get_controller
        >>> get_controller("rupp").check_law("uniform")
        >>> get_controller("rate-damping").check_law("uniform")  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        ValueError: the rate-damping law ... law must be 'exponential', got 'uniform'
        """
        if self.kind == RATE and law != RATE_LAW:
            raise ValueError(f"the {self.name} law feeds back on the exponential law's rate "
                             f"(L~'/L~ = -c~ + k theta'): law must be {RATE_LAW!r}, "
                             f"got {law!r}")

    def params(self, gains: Mapping[str, Any] | None = None) -> np.ndarray:
        """The gain array ``gp`` the compiled kernels take (see the module docstring)."""
        g = self.check(gains)
        if self.kind == RATE:
            return np.array([g["k"], 0.0, 0.0, 0.0, 0.0])
        return np.array([g["a"], g["b"], g["t_min"], g.get("t_max", math.inf), g.get("g", 0.0)])


_A = Gain("a", 4.0, -math.inf, "length-error gain (stable above 3)")
_B = Gain("b", 1.0, -math.inf, "length-rate gain (stable above 0)")
_TMIN = Gain("t_min", 0.0, 0.0, "least commanded tension T~min (the tether cannot push)")

#: The controllers, by name (the strategy table the Python layer looks laws up in).
CONTROLLERS: dict[str, Controller] = {
    "rupp": Controller("rupp", CONTROL_RUPP, TENSION, (_A, _B, _TMIN),
                       "Rupp's tension law: a (L-Lc) + b L' + 3 Lc, at least T~min"),
    "saturated": Controller("saturated", CONTROL_SATURATED, TENSION,
                            (_A, _B, _TMIN, Gain("t_max", 6.0, 0.0, "greatest tension")),
                            "Rupp's law bounded to [T~min, T~max]"),
    "rate-damping": Controller("rate-damping", CONTROL_RATE_DAMPING, RATE,
                               (Gain("k", 0.6, -math.inf, "libration-rate gain "
                                     "(damped above c~)"),),
                               "reel rate L'/L = -c~ + k theta'"),
    "kissel": Controller("kissel", CONTROL_KISSEL, TENSION,
                         (_A, _B, Gain("g", -1.0, -math.inf, "libration-rate gain "
                                       "(stable below 2)"), _TMIN),
                         "Rupp's law with libration-rate feedback: + g theta'"),
}
#: The controllers' names.
CONTROL_NAMES = tuple(CONTROLLERS)


def get_controller(name: Any) -> Controller:
    """The controller called ``name`` (ValueError listing the names otherwise).

    >>> get_controller("rate-damping").kind
    'rate'
    """
    if not isinstance(name, str) or name not in CONTROLLERS:
        raise ValueError(f"control must be one of {', '.join(CONTROL_NAMES)}, got {name!r}")
    return CONTROLLERS[name]


# ---------------------------------------------------------------- the laws, on floats


def commanded_tension(a: float, b: float,  # noqa: PLR0913 (compiled into the control kernels: scalars)
                      t_min: float, t_max: float, g: float,
                      length: float, rate: float, omega: float, length_cmd: float) -> float:
    """T~ of a tension law: a (L~ - L~c) + b L~' + 3 L~c + g theta', clipped to
    [T~min, T~max].

    >>> commanded_tension(4.0, 1.0, 0.0, math.inf, 0.0, 1.0, 0.0, 0.0, 1.0)  # 3 L~ at rest
    3.0
    """
    return min(t_max, max(t_min, a * (length - length_cmd) + b * rate + 3.0 * length_cmd
                          + g * omega))


def tension_rhs(theta: float, omega: float, length: float, rate: float,
                tension: float) -> tuple[float, float, float, float]:
    """(theta', theta'', L~', L~'') of a tension law, given the tension T~.

    >>> tension_rhs(0.0, 0.0, 1.0, 0.0, 3.0)  # hanging at rest, T~ = 3: an equilibrium
    (0.0, -0.0, 0.0, 0.0)
    """
    accel = length * ((omega + 1.0) ** 2 - 1.0 + 3.0 * math.cos(theta) ** 2) - tension
    omega_dot = -2.0 * (rate / length) * (1.0 + omega) - 1.5 * math.sin(2.0 * theta)
    return omega, omega_dot, rate, accel


def rate_log(k: float, c: float, omega: float, scale: float) -> float:
    """L~'/L~ of the rate-damping law: s (-c~ + k theta'), s the ramp's rate fraction.

    >>> rate_log(0.6, 0.3, 0.0, 1.0)
    -0.3
    """
    return scale * (-c + k * omega)


# ---------------------------------------------------------------- linearisation


@dataclass(frozen=True)
class Linearisation:
    """A controller linearised about an equilibrium (:func:`linearise`).

    Attributes
    ----------
    about : str
        Which equilibrium: "station-keeping" (tension laws, or c~ = 0) or "retrieval".
    jacobian : numpy.ndarray
        The state matrix (per unit tau), from central differences of the law's equations.
    eigenvalues : numpy.ndarray
        Its eigenvalues (complex, per unit tau), largest real part first.
    polynomial : numpy.ndarray
        The characteristic polynomial's coefficients, highest power first.
    stable : bool
        Every eigenvalue has a real part below -:data:`MARGINAL` (asymptotic stability).
    damping_ratio : float
        The least damping ratio -Re / |s| over the eigenvalues (1).
    saturated : bool
        The tension is at a limit at the equilibrium (the loop is open there).
    """

    about: str
    jacobian: np.ndarray
    eigenvalues: np.ndarray
    polynomial: np.ndarray
    stable: bool
    damping_ratio: float
    saturated: bool

    def __repr__(self) -> str:
        eig = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in self.eigenvalues)
        return (f"Linearisation({self.about}, {'stable' if self.stable else 'unstable'}, "
                f"zeta={self.damping_ratio:.3g}, eigenvalues=[{eig}])")


def _jacobian(f: Any, y: np.ndarray) -> np.ndarray:
    n = y.size
    jac = np.empty((n, n))
    for j in range(n):
        h = JACOBIAN_STEP * max(1.0, abs(y[j]))
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        jac[:, j] = (np.asarray(f(yp)) - np.asarray(f(ym))) / (2.0 * h)
    return jac


def linearise(control: str, gains: Mapping[str, Any] | None = None, c: float = 0.0,
              length: float = 1.0) -> Linearisation:
    """Linearise a controller about station-keeping at the vertical or about the retrieval.

    A tension law is linearised about station-keeping at length ``length`` (L~ = L~c,
    L~' = 0, theta = theta' = 0); ``c`` is not used. The rate-damping law is linearised
    about the retrieval equilibrium at c~ = ``c`` (sin 2 theta* = 4 c~ / 3; c~ = 0 is
    station-keeping). The Jacobian is differenced from the same equations the integrators
    fly, so it checks them against the closed-form polynomials of the module docstring.

    Parameters
    ----------
    control : str
        A name of :data:`CONTROLLERS`.
    gains : mapping, optional
        Gains by name (defaults for the others).
    c : float
        c~ of the retrieval, for a rate law; |c~| <= 3/4.
    length : float
        L~c of the station-keeping, for a tension law (> 0).

    Returns
    -------
    Linearisation

    Examples
    --------
    >>> from tetherdyn.core.control import linearise
    >>> lin = linearise("rupp", {"a": 4, "b": 1})
    >>> lin.polynomial.round(6).tolist()  # s^4 + b s^3 + (a+4) s^2 + 3b s + 3(a-3)
    [1.0, 1.0, 8.0, 3.0, 3.0]
    >>> lin.stable, linearise("rupp", {"a": 2.5, "b": 1}).stable
    (True, False)
    >>> linearise("rate-damping", {"k": 0.2}, c=0.3).stable  # k < c~: anti-damped
    False
    """
    ctl = get_controller(control)
    gp = ctl.params(gains)
    c = _checks.finite("c", c)
    length = _checks.positive("length", length)
    if ctl.kind == TENSION:
        cmd = commanded_tension(gp[0], gp[1], gp[2], gp[3], gp[4], length, 0.0, 0.0, length)
        saturated = cmd != 3.0 * length

        def f(y: np.ndarray) -> tuple[float, ...]:
            t = commanded_tension(gp[0], gp[1], gp[2], gp[3], gp[4], y[2], y[3], y[1], length)
            return tension_rhs(y[0], y[1], y[2], y[3], t)

        y0, about = np.array([0.0, 0.0, length, 0.0]), "station-keeping"
    else:
        if abs(c) > 0.75:
            raise ValueError(f"the retrieval has an equilibrium only for |c~| <= 3/4, got {c:g}")
        theta_eq = 0.5 * math.asin(4.0 * c / 3.0)
        saturated = False

        def f(y: np.ndarray) -> tuple[float, ...]:
            r = rate_log(gp[0], c, y[1], 1.0)
            return y[1], -2.0 * r * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])

        y0 = np.array([theta_eq, 0.0])
        about = "station-keeping" if c == 0.0 else "retrieval"
    jac = _jacobian(f, y0)
    eig = np.linalg.eigvals(jac)
    eig = eig[np.lexsort((-eig.imag, -eig.real))]
    mod = np.abs(eig)
    zeta = float(np.min(np.where(mod > 0, -eig.real / np.where(mod > 0, mod, 1.0), 0.0)))
    return Linearisation(about, jac, eig, np.real(np.poly(jac)),
                         bool(np.all(eig.real < -MARGINAL)), zeta, bool(saturated))
