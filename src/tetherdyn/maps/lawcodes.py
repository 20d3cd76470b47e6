"""The length laws by name, as the Python layer looks them up for the compiled kernels.

A compiled kernel cannot call a Python object per step, so each law is an integer code plus
a parameter array ``lawp`` (:mod:`tetherdyn.numerics.primitives`: the codes ``LAW_*``, the
layout ``P_*`` of ``lawp`` and the one compiled switch on a code); the Python side never
branches on a law's name. It looks the law up in :data:`LAWS` (as scipy's ``solve_ivp``
looks a method up in ``METHODS``) and gets its code and the parameter array of a row. A
user's law needs no new code: registered from its shape
(:func:`tetherdyn.core.laws.register_law`) it is flown as a table,
:data:`~tetherdyn.numerics.primitives.LAW_TABLE`, and :data:`LAWS` and :data:`LAW_CODES`
list it (they are live views of :data:`tetherdyn.core.laws.LAW_NAMES`).
``LAWS["table:FILE.csv"]`` builds its entry from the file (read here, not in the numerics),
``LAWS[name]`` a registered law's from its shape.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from tetherdyn.core.laws import LAW_NAMES, TABLE_PREFIX, law_shape
from tetherdyn.numerics.primitives import (
    LAW_EXPONENTIAL,
    LAW_TABLE,
    LAW_UNIFORM,
    N_LAW_PARAMS,
    P_TAB_KNOTS,
    P_TAB_N,
    fill_law_params,
)


def _row_params(c: float, ratio: float, stop_ramp: float) -> np.ndarray:
    """(c~, uniform slope, ramp start, ramp duration) of a row
    (:func:`~tetherdyn.numerics.primitives.fill_law_params`)."""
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
        Its code in the compiled kernels (``LAW_*`` of :mod:`tetherdyn.numerics.primitives`).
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
        """The ``lawp`` array of the row at c~ (:mod:`tetherdyn.numerics.primitives`).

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
            ``lawp``, float64, length :data:`~tetherdyn.numerics.primitives.N_LAW_PARAMS`.

        Examples
        --------
        >>> LAWS["exponential"].params(0.5, 10.0, 1.0).round(4).tolist()
        [0.5, -0.1954, 4.1052, 1.0]
        """
        return self.row_params(c, ratio, stop_ramp)


def table_kernel_law(name: str) -> KernelLaw:
    """The :class:`KernelLaw` of a shaped law, ``"table:FILE.csv"`` or a registered law:
    its ``lawp`` is a built-in row's then tau_r, ln R, N and the shape's coefficients
    (:mod:`tetherdyn.numerics.primitives`).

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
    """Name -> code; a table's or a registered law's is
    :data:`~tetherdyn.numerics.primitives.LAW_TABLE`."""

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
