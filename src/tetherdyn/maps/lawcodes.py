"""The length laws as the compiled kernels see them: a table of law strategies.

A compiled kernel cannot call a Python object per step, so each built-in law is an integer
code plus a parameter array ``lawp``; the Python side never branches on a law's name. It
looks the law up in :data:`LAWS` (as scipy's ``solve_ivp`` looks a method up in
``METHODS``) and gets its code and the parameter array of a row. A new law is a new
:class:`KernelLaw` in the table and a new branch in the four compiled functions below,
which are the only places that branch on a code.

Layout of ``lawp`` (indices ``P_*``): c~, the uniform law's slope L~', the start tau_1 of the
stop ramp and its duration D (0: abrupt stop). The hold (L~' = 0 after the reel stops) is
the law code :data:`LAW_HOLD`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numba as nb
import numpy as np

from tetherdyn.core.laws import ramp_progress, ramp_scale, ramp_slope, uniform_slope

#: Law codes of the compiled kernels: L~ = exp(-c~ p), L~ = 1 + L~' p, and the hold.
LAW_EXPONENTIAL = 0
LAW_UNIFORM = 1
LAW_HOLD = 2
#: The hold's code, the flags and small counts as numpy scalars, for the constant arguments
#: of one kernel's call to another: numba types a Python int or bool constant as a literal
#: and compiles the callee once more for it (a full DOP853 compile, for some), while a numpy
#: scalar has the plain type (int64, bool) the other calls pass. Same code, same results.
TYPED_HOLD = np.int64(LAW_HOLD)
TYPED_FALSE = np.bool_(False)
TYPED_TRUE = np.bool_(True)
TYPED_ZERO, TYPED_ONE = np.int64(0), np.int64(1)
#: Indices of the law-parameter array ``lawp`` (see the module docstring).
P_C, P_SLOPE, P_RAMP_START, P_RAMP = 0, 1, 2, 3
#: Length of ``lawp``.
N_LAW_PARAMS = 4


def _row_params(c: float, ratio: float, stop_ramp: float) -> np.ndarray:
    """(c~, uniform slope, ramp start, ramp duration) of a row: reel-in time ln(R)/c~."""
    tau_r = math.log(ratio) / c
    return np.array([c, uniform_slope(ratio, tau_r), tau_r - 0.5 * stop_ramp, stop_ramp])


@dataclass(frozen=True)
class KernelLaw:
    """A length law as the kernels take it: its code and how to fill ``lawp``.

    Parameters
    ----------
    name : str
        The law's name, as in :data:`tetherdyn.core.laws.LAW_NAMES`.
    code : int
        Its code in the compiled kernels (``LAW_*``).
    row_params : callable
        ``row_params(c, ratio, stop_ramp) -> lawp`` for the row at reel rate c~ (1), length
        ratio R = L_i / L_f (1) and smooth-stop duration D (nondimensional time).

    Examples
    --------
    >>> law = LAWS["uniform"]
    >>> law.code == LAW_UNIFORM
    True
    >>> law.params(0.5, 10.0).round(4).tolist()  # c~, L~', tau_1, D
    [0.5, -0.1954, 4.6052, 0.0]
    """

    name: str
    code: int
    row_params: Callable[[float, float, float], np.ndarray]

    def params(self, c: float, ratio: float, stop_ramp: float = 0.0) -> np.ndarray:
        """The ``lawp`` array of the row at c~ (see the module docstring).

        Parameters
        ----------
        c : float
            Nondimensional reel rate c~ (1), with the sign of ln R.
        ratio : float
            Length ratio R = L_i / L_f (1).
        stop_ramp : float, optional
            Duration D of the smooth stop (nondimensional time tau = Omega t; 0: abrupt).

        Returns
        -------
        numpy.ndarray
            ``lawp``, float64, length :data:`N_LAW_PARAMS`.

        Examples
        --------
        >>> LAWS["exponential"].params(0.5, 10.0, 1.0).round(4).tolist()
        [0.5, -0.1954, 4.1052, 1.0]
        """
        return self.row_params(c, ratio, stop_ramp)


#: The built-in laws, by name (the strategy table the Python layer looks laws up in).
LAWS: dict[str, KernelLaw] = {
    "exponential": KernelLaw("exponential", LAW_EXPONENTIAL, _row_params),
    "uniform": KernelLaw("uniform", LAW_UNIFORM, _row_params),
}
#: Name -> code, for callers that need only the code.
LAW_CODES = {name: law.code for name, law in LAWS.items()}


def law_params(law: int, c: float, ratio: float, stop_ramp: float = 0.0) -> np.ndarray:
    """The ``lawp`` array of the built-in law with code ``law`` (see :class:`KernelLaw`).

    Parameters
    ----------
    law : int
        A law code, ``LAW_EXPONENTIAL`` or ``LAW_UNIFORM``.
    c, ratio, stop_ramp : float
        c~ (1), R = L_i / L_f (1) and the smooth-stop duration D (nondimensional time).

    Returns
    -------
    numpy.ndarray
        (c~, uniform slope L~', ramp start tau_1, ramp duration D).

    Examples
    --------
    >>> law_params(LAW_EXPONENTIAL, 0.5, 10.0).round(4).tolist()
    [0.5, -0.1954, 4.6052, 0.0]
    """
    for entry in LAWS.values():
        if entry.code == law:
            return entry.params(c, ratio, stop_ramp)
    raise ValueError(f"law code must be one of {sorted(LAW_CODES.values())}, got {law!r}")


_ramp_progress = nb.njit(cache=True, inline="always")(ramp_progress)
_ramp_scale = nb.njit(cache=True, inline="always")(ramp_scale)
_ramp_slope = nb.njit(cache=True, inline="always")(ramp_slope)


@nb.njit(cache=True)
def _progress(lawp: np.ndarray, t: float) -> tuple[float, float]:
    """(p, p') of the law's warped time at tau = t (:mod:`tetherdyn.core.laws`, the ramp)."""
    d, t1 = lawp[P_RAMP], lawp[P_RAMP_START]
    if d == 0.0 or t <= t1:
        return t, 1.0
    sig = min((t - t1) / d, 1.0)
    return t1 + d * _ramp_progress(sig), _ramp_scale(sig)


@nb.njit(cache=True)
def _length(law: int, lawp: np.ndarray, t: float) -> float:
    """L~ at tau = t."""
    p = _progress(lawp, t)[0]
    if law == LAW_EXPONENTIAL:
        return math.exp(-lawp[P_C] * p)
    return 1.0 + lawp[P_SLOPE] * p


@nb.njit(cache=True)
def _log_rate(law: int, lawp: np.ndarray, t: float) -> float:
    """L~'/L~ at tau = t."""
    if law == LAW_HOLD:
        return 0.0
    p, p1 = _progress(lawp, t)
    if law == LAW_EXPONENTIAL:
        return -lawp[P_C] * p1
    slope = lawp[P_SLOPE]
    return slope * p1 / (1.0 + slope * p)


@nb.njit(cache=True)
def _length_accel(law: int, lawp: np.ndarray, t: float) -> tuple[float, float]:
    """(L~, L~'') at tau = t: f(p) and f''(p) p'^2 + f'(p) p'' (:mod:`tetherdyn.core.laws`)."""
    d, t1 = lawp[P_RAMP], lawp[P_RAMP_START]
    p, p1, p2 = t, 1.0, 0.0
    if d > 0.0 and t > t1:
        sig = min((t - t1) / d, 1.0)
        p, p1 = t1 + d * _ramp_progress(sig), _ramp_scale(sig)
        p2 = _ramp_slope(sig) / d
    if law == LAW_EXPONENTIAL:
        c = lawp[P_C]
        ell = math.exp(-c * p)
        return ell, c * c * ell * p1 * p1 - c * ell * p2
    slope = lawp[P_SLOPE]
    return 1.0 + slope * p, slope * p2
