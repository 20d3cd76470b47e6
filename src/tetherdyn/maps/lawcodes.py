"""The length laws as the compiled kernels see them: a table of law strategies.

A compiled kernel cannot call a Python object per step, so each law is an integer code plus
a parameter array ``lawp``; the Python side never branches on a law's name. It looks the
law up in :data:`LAWS` (as scipy's ``solve_ivp`` looks a method up in ``METHODS``) and gets
its code and the parameter array of a row. A user's law needs no new code: registered
from its shape (:func:`tetherdyn.core.laws.register_law`) it is flown as a table,
:data:`LAW_TABLE`, and :data:`LAWS` and :data:`LAW_CODES` list it (they are live views of
:data:`tetherdyn.core.laws.LAW_NAMES`). The compiled functions below and
:func:`tetherdyn.maps.kernels._drift_factors` are the places that branch on a code (every
other kernel asks only whether the law is the exponential one, whose drift factors are
constant). An unknown code raises in each of them: there is no default branch.

Layout of ``lawp`` (indices ``P_*``): c~, the uniform law's slope L~', the start tau_1 of the
stop ramp and its duration D (0: abrupt stop). The hold (L~' = 0 after the reel stops) is
the law code :data:`LAW_HOLD`. A tabulated law (:data:`LAW_TABLE`, ``"table:FILE.csv"``,
:class:`tetherdyn.core.laws.TableLaw`) appends tau_r, ln R, the number N of its pieces,
their N + 1 knots in s and the N x 6 quintic coefficients of its shape h(s)
(:mod:`tetherdyn.core.table`): L~ = exp(-ln(R) h(p / tau_r)). ``LAWS["table:FILE.csv"]``
builds its entry from the file, ``LAWS[name]`` a registered law's from its shape.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass

import numba as nb
import numpy as np
from numba.extending import register_jitable

from tetherdyn.core.laws import (
    LAW_NAMES,
    TABLE_PREFIX,
    law_shape,
    ramp_progress,
    ramp_scale,
    ramp_slope,
    uniform_slope,
)

#: Law codes of the compiled kernels: L~ = exp(-c~ p), L~ = 1 + L~' p, the hold, and a
#: tabulated shape L~ = exp(-ln(R) h(p / tau_r)).
LAW_EXPONENTIAL = 0
LAW_UNIFORM = 1
LAW_HOLD = 2
LAW_TABLE = 3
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
#: Length of ``lawp`` (of a built-in law; a table's is longer).
N_LAW_PARAMS = 4
#: A table's entries after those: tau_r, ln R, the pieces N, then N + 1 knots and N x 6
#: coefficients.
P_TAB_TAU, P_TAB_LOGR, P_TAB_N, P_TAB_KNOTS = 4, 5, 6, 7


# uniform_slope compiled into the kernels that call it (lawp_of): the one formula
register_jitable(uniform_slope)


def fill_law_params(c: float, ratio: float, stop_ramp: float, out: np.ndarray) -> None:
    """The entries of ``lawp`` that depend on the row, into ``out``: the one implementation,
    run as Python by :meth:`KernelLaw.params` and compiled (:data:`lawp_of`) per sample by
    the dispersion kernels (:mod:`tetherdyn.mission.dispersion_kernels`).

    Parameters
    ----------
    c
        Reel rate c~ (nondimensional, > 0).
    ratio
        R = L_i / L_f (> 1).
    stop_ramp
        Duration of the smooth stop (nondimensional).
    out
        The array to fill: c~, the uniform law's slope, the ramp's start, its duration;
        a shaped law's (``LAW_TABLE``: a table or a registered law, longer than
        :data:`N_LAW_PARAMS`) also its tau_r and ln R; its shape (a shape h(s) does not
        depend on c~ or R) is left as it is.

    Returns
    -------
    None

    Examples
    --------
    >>> import numpy as np
    >>> p, q = np.empty(4), np.empty(4)
    >>> fill_law_params(0.5, float(np.exp(1.0)), 0.0, p)
    >>> [round(float(v), 6) for v in p]
    [0.5, -0.31606, 2.0, 0.0]
    >>> lawp_of(0.5, float(np.exp(1.0)), 0.0, q)  # compiled: the same numbers
    >>> bool((p == q).all())
    True
    """
    tau_r = math.log(ratio) / c
    out[P_C] = c
    out[P_SLOPE] = uniform_slope(ratio, tau_r)
    out[P_RAMP_START] = tau_r - 0.5 * stop_ramp
    out[P_RAMP] = stop_ramp
    if out.size > P_TAB_LOGR:  # a shaped law: its shape's time and length scales
        out[P_TAB_TAU] = tau_r
        out[P_TAB_LOGR] = math.log(ratio)


#: :func:`fill_law_params` compiled, for the kernels.
lawp_of = nb.njit(cache=True)(fill_law_params)


def _row_params(c: float, ratio: float, stop_ramp: float) -> np.ndarray:
    """(c~, uniform slope, ramp start, ramp duration) of a row (:func:`fill_law_params`)."""
    out = np.empty(N_LAW_PARAMS)
    fill_law_params(c, ratio, stop_ramp, out)
    return out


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


def table_kernel_law(name: str) -> KernelLaw:
    """The :class:`KernelLaw` of a shaped law, ``"table:FILE.csv"`` or a registered law:
    its ``lawp`` is a built-in row's then tau_r, ln R, N and the shape's coefficients (see
    the module docstring).

    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "exp.csv"
    >>> _ = p.write_text("time_s,length_m\\n0,1000\\n600,100\\n")
    >>> law = LAWS[f"table:{p}"]
    >>> law.code == LAW_TABLE, law.params(0.5, 10.0)[:7].round(4).tolist()
    (True, [0.5, -0.1954, 4.6052, 0.0, 4.6052, 2.3026, 1.0])
    """
    shape = law_shape(name)
    if shape is None:
        raise KeyError(name)
    knots, coef = shape

    n = coef.shape[0]
    fixed = np.empty(P_TAB_KNOTS + n + 1 + coef.size)  # the shape's entries, the same per row
    fixed[P_TAB_N] = n
    fixed[P_TAB_KNOTS:P_TAB_KNOTS + n + 1] = knots
    fixed[P_TAB_KNOTS + n + 1:] = coef.ravel()

    def row(c: float, ratio: float, stop_ramp: float) -> np.ndarray:
        out = fixed.copy()
        fill_law_params(c, ratio, stop_ramp, out)
        return out

    return KernelLaw(name, LAW_TABLE, row)


_BUILTIN: dict[str, KernelLaw] = {
    "exponential": KernelLaw("exponential", LAW_EXPONENTIAL, _row_params),
    "uniform": KernelLaw("uniform", LAW_UNIFORM, _row_params),
}


def _known(name: object) -> bool:
    """Whether ``name`` is a named law (built in or registered) or a table's name."""
    return isinstance(name, str) and (name in LAW_NAMES or name.startswith(TABLE_PREFIX))


class _LawTable(Mapping[str, KernelLaw]):
    """Name -> :class:`KernelLaw` of every law of :data:`~tetherdyn.core.laws.LAW_NAMES`
    (iteration lists those); a table's or a registered law's entry is built on lookup."""

    def __getitem__(self, name: str) -> KernelLaw:
        if name in _BUILTIN:
            return _BUILTIN[name]
        if not _known(name):
            raise KeyError(name)
        return table_kernel_law(name)

    def __contains__(self, name: object) -> bool:
        return name in LAW_NAMES

    def __iter__(self) -> Iterator[str]:
        return iter(LAW_NAMES)

    def __len__(self) -> int:
        return len(LAW_NAMES)


class _CodeTable(Mapping[str, int]):
    """Name -> code; a table's or a registered law's is :data:`LAW_TABLE`."""

    def __getitem__(self, name: str) -> int:
        if name in _BUILTIN:
            return _BUILTIN[name].code
        if not _known(name):
            raise KeyError(name)
        return LAW_TABLE

    def __contains__(self, name: object) -> bool:
        return name in LAW_NAMES

    def __iter__(self) -> Iterator[str]:
        return iter(LAW_NAMES)

    def __len__(self) -> int:
        return len(LAW_NAMES)


#: The laws, by name (the strategy table the Python layer looks laws up in): the built-in
#: and registered ones (a live view); ``LAWS["table:FILE.csv"]`` is a tabulated law's entry.
LAWS: Mapping[str, KernelLaw] = _LawTable()
#: Name -> code, for callers that need only the code.
LAW_CODES: Mapping[str, int] = _CodeTable()


def law_params(law: int, c: float, ratio: float, stop_ramp: float = 0.0) -> np.ndarray:
    """The ``lawp`` array of the built-in law with code ``law`` (see :class:`KernelLaw`).

    Parameters
    ----------
    law : int
        A built-in law's code, ``LAW_EXPONENTIAL`` or ``LAW_UNIFORM``.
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
    for entry in _BUILTIN.values():
        if entry.code == law:
            return entry.params(c, ratio, stop_ramp)
    raise ValueError(f"law code must be one of {sorted(e.code for e in _BUILTIN.values())} "
                     f"(a shaped law's parameters come from LAWS[name]), got {law!r}")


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
def _table_log(lawp: np.ndarray, p: float) -> tuple[float, float, float]:
    """(y, y', y'') of y = ln L~ = -ln(R) h(p / tau_r) of a table law, derivatives in p."""
    tau, k, n = lawp[P_TAB_TAU], -lawp[P_TAB_LOGR], int(lawp[P_TAB_N])
    s = min(max(p / tau, 0.0), 1.0)
    lo, hi = 0, n  # bisection: knots[lo] <= s < knots[hi] (the last piece holds s = 1)
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if lawp[P_TAB_KNOTS + mid] <= s:
            lo = mid
        else:
            hi = mid
    s0 = lawp[P_TAB_KNOTS + lo]
    width = lawp[P_TAB_KNOTS + lo + 1] - s0
    x = (s - s0) / width
    b = P_TAB_KNOTS + n + 1 + 6 * lo
    h = h1 = h2 = 0.0
    for m in range(5, -1, -1):
        h2 = h2 * x + 2.0 * h1
        h1 = h1 * x + h
        h = h * x + lawp[b + m]
    scale = 1.0 / (width * tau)
    return k * h, k * h1 * scale, k * h2 * scale * scale


@nb.njit(cache=True)
def _length(law: int, lawp: np.ndarray, t: float) -> float:
    """L~ at tau = t."""
    p = _progress(lawp, t)[0]
    if law == LAW_EXPONENTIAL:
        return math.exp(-lawp[P_C] * p)
    if law == LAW_UNIFORM:
        return 1.0 + lawp[P_SLOPE] * p
    if law == LAW_TABLE:
        return math.exp(_table_log(lawp, p)[0])
    raise ValueError("unknown length-law code")


@nb.njit(cache=True)
def _log_rate(law: int, lawp: np.ndarray, t: float) -> float:
    """L~'/L~ at tau = t."""
    if law == LAW_HOLD:
        return 0.0
    p, p1 = _progress(lawp, t)
    if law == LAW_EXPONENTIAL:
        return -lawp[P_C] * p1
    if law == LAW_UNIFORM:
        slope = lawp[P_SLOPE]
        return slope * p1 / (1.0 + slope * p)
    if law == LAW_TABLE:
        return _table_log(lawp, p)[1] * p1
    raise ValueError("unknown length-law code")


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
    if law == LAW_UNIFORM:
        slope = lawp[P_SLOPE]
        return 1.0 + slope * p, slope * p2
    if law == LAW_TABLE:
        y, y1, y2 = _table_log(lawp, p)
        ell = math.exp(y)
        return ell, ell * (y2 + y1 * y1) * p1 * p1 + ell * y1 * p2
    raise ValueError("unknown length-law code")
