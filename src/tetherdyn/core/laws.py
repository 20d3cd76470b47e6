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
  that the two can be compared manoeuvre for manoeuvre;
- :class:`TableLaw` (``"table:FILE.csv"``): a tabulated profile's shape
  (:mod:`tetherdyn.core.table`), ln L~ = -ln(R) h(tau / tau_r), flown at c~ and R.

A law flown everywhere (``simulate``, maps, ``design``, dispersions, the CLI's ``--law``) is
a *named* law: a built-in, a table, or a law registered by :func:`register_law` from its
shape h(s) (:class:`ShapeLaw`; the compiled kernels fly it as they fly a table).
:data:`LAW_NAMES` always lists the built-in and the registered names; :func:`check_law` and
:func:`make_law` refuse any other name (there is no default law).

Every method takes ``tau``, the nondimensional time, as a float or an array (the result
has its shape), and gives L~ and its derivatives per unit tau.

**The start and stop of the reel**: their impulses, and the smooth stop ramp (warped time).

A law whose rate jumps to zero at the stop needs an impulsive constraint force there (model
notes section 8): the tension formula's -L~'' term holds a delta of weight L~'(stop-), in
units of m_bar Omega L_i (:func:`stop_impulse`); negative, a push, for a retrieval. The
start is the opposite, a delta of weight -L~'(0+) (:func:`start_impulse`).

Both built-in laws take a smooth stop, ``stop_ramp = D``
(nondimensional): the law is run in a warped time, its *progress* p(tau), with

    p = tau                                   for tau <= tau_1 = tau_r - D/2,
    p = tau_1 + D S(sigma),  sigma = (tau - tau_1) / D,   for tau_1 <= tau <= tau_r + D/2,

    s(sigma) = p' = (1 + cos(pi sigma)) / 2,    S(sigma) = sigma/2 + sin(pi sigma) / (2 pi),

so the rate is brought from its full value to zero over D with zero slope at both ends
(L~'' is continuous: the tension has no jump and no impulse at the stop). Because
S(1) = 1/2, the progress at the end is tau_r: the final length is exactly 1/R, reached D/2
after the abrupt law would have stopped. With f the unramped law
(:meth:`LengthLaw.profile`), L~ = f(p), L~' = f'(p) p', L~'' = f''(p) p'^2 + f'(p) p''. The
ramp needs 0 <= D <= 2 tau_r, and D >= :data:`MIN_STOP_RAMP` tau_r unless D = 0 (a shorter
ramp is an abrupt stop that no integrator step resolves).

The scalar functions s, S and ds/dsigma are also compiled by the map kernels
(:mod:`tetherdyn.numerics.primitives`), so they use :mod:`math` and take one float.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from tetherdyn.files.length_table import LengthTable, read_table

from . import checks as _checks
from . import table as _table

__all__ = [
    "BUILTIN_LAW_NAMES",
    "LAW_NAMES",
    "LAW_NAME_PATTERN",
    "TABLE_PREFIX",
    "ExponentialLaw",
    "LengthLaw",
    "RegisteredLaw",
    "ShapeLaw",
    "TableLaw",
    "UniformLaw",
    "check_law",
    "ends_at_rest",
    "law_shape",
    "load_table",
    "make_law",
    "reel_extremes",
    "register_law",
    "registered_laws",
    "table_path",
    "uniform_slope",
    "unregister_law",
]

#: The built-in laws' names (:func:`make_law`).
BUILTIN_LAW_NAMES = ("exponential", "uniform")
#: How a tabulated law's name begins: ``table:`` then the CSV file's path.
TABLE_PREFIX = "table:"
#: A registered law's name: a letter, then letters, digits and ``_ . + -``.
LAW_NAME_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_.+-]*")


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
        D, the smooth stop's duration in tau (0: abrupt; :mod:`tetherdyn.core.laws`).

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

    def profile(self, p: Any) -> tuple[Any, Any, Any]:
        """(f, f', f'') of the unramped law at progress ``p``.

        Parameters
        ----------
        p : array_like
            Progress (warped time) in tau, nondimensional (a float gives floats).

        Returns
        -------
        f, f', f'' : array_like
            L~ of the unramped law and its first two derivatives in p.

        Examples
        --------
        >>> from tetherdyn.core.laws import ExponentialLaw, UniformLaw
        >>> [round(float(x), 12) for x in ExponentialLaw(0.3, 10.0).profile(0.0)]
        [1.0, -0.3, 0.09]
        >>> [round(float(x), 6) for x in UniformLaw(0.3, 10.0).profile(0.0)]
        [1.0, -0.11726, 0.0]
        """
        raise NotImplementedError  # pragma: no cover - interface

    def progress(self, tau: ArrayLike) -> tuple[Any, Any, Any]:
        """(p, p', p'') of this law's warped time (:func:`tetherdyn.core.laws.warp`).

        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> ExponentialLaw(0.3, 10.0).progress(1.0)  # no ramp: p = tau
        (1.0, 1.0, 0.0)
        """
        return warp(tau, self.stop_ramp, self.ramp_start)

    def length(self, tau: ArrayLike) -> np.ndarray:
        """L~(tau) = L / L_i during the reel, 0 <= tau <= :attr:`duration`.

        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> law = ExponentialLaw(0.3, 10.0)
        >>> float(law.length(0.0)), round(float(law.length(law.duration)), 12)
        (1.0, 0.1)
        """
        return self.profile(self.progress(tau)[0])[0]

    def rate(self, tau: ArrayLike) -> np.ndarray:
        """L~'(tau) = d L~ / d tau during the reel (1 / unit tau).

        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> float(ExponentialLaw(0.3, 10.0).rate(0.0))
        -0.3
        """
        p, p1, _ = self.progress(tau)
        return self.profile(p)[1] * p1

    def accel(self, tau: ArrayLike) -> np.ndarray:
        """L~''(tau) = d^2 L~ / d tau^2 during the reel (1 / unit tau^2).

        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> round(float(ExponentialLaw(0.3, 10.0).accel(0.0)), 12)
        0.09
        """
        p, p1, p2 = self.progress(tau)
        _, f1, f2 = self.profile(p)
        return f2 * p1 * p1 + f1 * p2

    def log_rate(self, tau: ArrayLike) -> np.ndarray:
        """L~'/L~ (1 / unit tau), the coefficient that enters the angular equation.

        >>> from tetherdyn.core.laws import UniformLaw
        >>> round(float(UniformLaw(0.3, 10.0).log_rate(0.0)), 6)
        -0.11726
        """
        return self.rate(tau) / self.length(tau)

    def warped_jerk(self, tau: ArrayLike, f3: Any) -> np.ndarray:
        """L~''' = f''' p'^3 + 3 f'' p' p'' + f' p''' of the warped law (1 / unit tau^3),
        with f''' = f3(p) and p''' from :func:`tetherdyn.core.laws.warp_jerk`.

        A built-in law's ``jerk`` calls this with its own f'''; a user law that overrides
        ``length``/``rate``/``accel`` has no ``jerk`` unless it defines one.

        >>> import numpy as np
        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> law = ExponentialLaw(0.3, 10.0)
        >>> float(law.warped_jerk(0.0, lambda p: -0.027 * np.exp(-0.3 * p)))
        -0.027
        """
        t = np.asarray(tau, dtype=float)
        p, p1, p2 = self.progress(t)
        _, f1, f2 = self.profile(p)
        p3 = warp_jerk(t, self.stop_ramp, self.ramp_start)
        return np.asarray(f3(p)) * p1**3 + 3.0 * f2 * p1 * p2 + f1 * p3

    def __repr__(self) -> str:
        ramp = f", stop_ramp={self.stop_ramp!r}" if getattr(self, "stop_ramp", 0.0) else ""
        return f"{type(self).__name__}(c={self.c!r}, ratio={self.ratio!r}{ramp})"


class ExponentialLaw(LengthLaw):
    """f(p) = exp(-c~ p) (note eq. 3 nondimensionalised); f' = -c~ f, f'' = c~^2 f.

    Parameters as :class:`LengthLaw`.

    Examples
    --------
    >>> from tetherdyn.core.laws import ExponentialLaw
    >>> law = ExponentialLaw(0.3, 10.0)
    >>> round(law.duration, 6), float(law.log_rate(1.0))
    (7.675284, -0.3)
    """

    name = "exponential"

    # profile: LengthLaw's docstring (inherited by inspect.getdoc and autodoc)
    def profile(self, p: Any) -> tuple[Any, Any, Any]:
        f = math.exp(-self.c * p) if isinstance(p, float) else np.exp(-self.c * p)
        return f, -self.c * f, self.c * self.c * f

    def jerk(self, tau: ArrayLike) -> np.ndarray:
        """L~''' (1 / unit tau^3), with f''' = -c~^3 f (:meth:`LengthLaw.warped_jerk`).

        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> round(float(ExponentialLaw(0.3, 10.0).jerk(0.0)), 12)
        -0.027
        """
        return self.warped_jerk(tau, lambda p: -self.c**3 * np.exp(-self.c * p))

    def log_rate(self, tau: ArrayLike) -> np.ndarray:
        """L~'/L~: exactly -c~ during the reel without a ramp, -c~ p' with one.

        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> float(ExponentialLaw(0.3, 10.0).log_rate(1.0))
        -0.3
        """
        return -self.c * self.progress(tau)[1]


class UniformLaw(LengthLaw):
    """f(p) = 1 - (1 - 1/R) p / tau_r: the same end lengths and duration at a constant rate.

    Parameters as :class:`LengthLaw`; ``c`` is the c~ of the exponential law with the same
    duration tau_r = ln(R) / c~.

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

    # profile: LengthLaw's docstring (inherited by inspect.getdoc and autodoc)
    def profile(self, p: Any) -> tuple[Any, Any, Any]:
        if isinstance(p, float):
            return 1.0 + self.slope * p, self.slope, 0.0
        return 1.0 + self.slope * p, np.full(np.shape(p), self.slope), np.zeros(np.shape(p))

    def jerk(self, tau: ArrayLike) -> np.ndarray:
        """L~''' (1 / unit tau^3): f''' = 0, so nonzero only in a stop ramp.

        >>> from tetherdyn.core.laws import UniformLaw
        >>> [round(float(UniformLaw(0.3, 10.0, 2.0).jerk(t)), 6) for t in (1.0, 7.0)]
        [0.0, 0.126249]
        """
        return self.warped_jerk(tau, lambda p: np.zeros(np.shape(p)))


class ShapeLaw(LengthLaw):
    """A shape h(s) flown at c~ and R: f(p) = exp(-ln(R) h(p / tau_r)).

    Its quintic pieces (:mod:`tetherdyn.core.table`) are those the compiled kernels
    evaluate (law code ``LAW_TABLE``), so Python and the kernels fly the same law.

    Parameters
    ----------
    c, ratio, stop_ramp : float
        As :class:`LengthLaw` (tau_r = ln(R) / c~).
    shape : (numpy.ndarray, numpy.ndarray)
        The knots and coefficients of h (:func:`tetherdyn.core.table.shape_coefficients`).
    name : str
        The law's name, recorded in results.

    Examples
    --------
    >>> from tetherdyn.core import table
    >>> law = ShapeLaw(0.3, 10.0, shape=table.LINE, name="line")  # h = s: exponential
    >>> round(float(law.rate(1.0)), 10), round(float(law.jerk(0.0)), 12)
    (-0.2222454662, -0.027)
    """

    name = "shape"

    def __init__(self, c: float, ratio: float, stop_ramp: float = 0.0, *,
                 shape: _table.Shape, name: str) -> None:
        super().__init__(c, ratio, stop_ramp)
        self.name = name
        self.shape = shape
        self.log_ratio = math.log(self.ratio)

    def _logs(self, p: Any) -> tuple[Any, Any, Any, Any]:
        """(y, y1, y2, y3): y = ln f at progress p and its derivatives in p."""
        tau = self.tau_nominal
        h = _table.evaluate(self.shape, np.asarray(p, float) / tau)
        k = -self.log_ratio
        return k * h[0], k * h[1] / tau, k * h[2] / tau**2, k * h[3] / tau**3

    # profile: LengthLaw's docstring (inherited by inspect.getdoc and autodoc)
    def profile(self, p: Any) -> tuple[Any, Any, Any]:
        y, y1, y2, _ = self._logs(p)
        f = np.exp(y)
        out = (f, f * y1, f * (y2 + y1 * y1))
        return tuple(float(x) for x in out) if isinstance(p, float) else out

    def jerk(self, tau: ArrayLike) -> np.ndarray:
        """The third derivative of L~ (1 / unit tau^3), f''' = f (y3 + 3 y1 y2 + y1^3) with
        y = ln f (:meth:`LengthLaw.warped_jerk`).

        >>> from tetherdyn.core import table
        >>> round(float(ShapeLaw(0.3, 10.0, shape=table.LINE, name="line").jerk(1.0)), 9)
        -0.020002092
        """
        def f3(p: Any) -> Any:
            y, y1, y2, y3 = self._logs(p)
            return np.exp(y) * (y3 + 3.0 * y1 * y2 + y1**3)

        return self.warped_jerk(tau, f3)

    def __repr__(self) -> str:
        return f"ShapeLaw(c={self.c!r}, ratio={self.ratio!r}, name={self.name!r})"


class TableLaw(ShapeLaw):
    """A tabulated profile's shape h(s) flown at c~ and R: f(p) = exp(-ln(R) h(p / tau_r)).

    Parameters
    ----------
    c, ratio, stop_ramp : float
        As :class:`LengthLaw` (tau_r = ln(R) / c~).
    path : str
        The CSV file (:mod:`tetherdyn.files.length_table`); its shape is
        :func:`load_table`'s (:mod:`tetherdyn.core.table`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "exp.csv"
    >>> _ = p.write_text("time_s,length_m\\n0,1000\\n600,100\\n")  # two rows: exponential
    >>> law = make_law(f"table:{p}", 0.3, 10.0)
    >>> law.name.startswith("table:"), round(float(law.rate(1.0)), 10)
    (True, -0.2222454662)
    >>> round(float(ExponentialLaw(0.3, 10.0).rate(1.0)), 10)
    -0.2222454662
    >>> round(float(law.jerk(0.0)), 12)
    -0.027
    """

    name = "table"

    def __init__(self, c: float, ratio: float, stop_ramp: float = 0.0, *,
                 path: str) -> None:
        super().__init__(c, ratio, stop_ramp, shape=load_table(path)[1],
                         name=TABLE_PREFIX + path)
        self.path = path

    def __repr__(self) -> str:
        return f"TableLaw(c={self.c!r}, ratio={self.ratio!r}, path={self.path!r})"


_TABLES: dict[tuple[str, int, int], tuple[LengthTable, _table.Shape]] = {}


def table_path(law: Any) -> str | None:
    """The CSV path of a ``"table:FILE"`` law name, else None.

    >>> table_path("table:/tmp/p.csv"), table_path("uniform")
    ('/tmp/p.csv', None)
    """
    if isinstance(law, str) and law.startswith(TABLE_PREFIX):
        path = law[len(TABLE_PREFIX):]
        if not path:
            raise ValueError("law 'table:' needs a file: table:FILE.csv")
        return path
    return None


def load_table(path: str) -> tuple[LengthTable, _table.Shape]:
    """The checked table at ``path`` and its shape, (knots, coefficients)
    (:func:`tetherdyn.core.table.shape_coefficients`), cached while the file is unchanged.

    Raises ValueError (one line) for a bad file, or when the interpolant through it would
    both shorten and lengthen the tether.
    """
    try:
        st = os.stat(path)
    except OSError as exc:
        raise ValueError(f"length table {path}: cannot be read ({exc.strerror or exc})"
                         ) from None
    key = (os.path.abspath(path), st.st_mtime_ns, st.st_size)
    if key not in _TABLES:
        tab = read_table(path)
        shape = _table.shape_coefficients(tab.time, tab.length, tab.speed, tab.accel)
        if _table.flatness(shape) < -1e-9:
            raise ValueError(f"length table {path}: the spline through the lengths both "
                             "shortens and lengthens the tether; give speed_m_s,accel_m_s2 "
                             "columns or more rows where it turns")
        if len(_TABLES) > 16:
            _TABLES.clear()
        _TABLES[key] = (tab, shape)
    return _TABLES[key]


@dataclass(frozen=True, eq=False)
class RegisteredLaw:
    """A length law registered by :func:`register_law`: a name for its shape h(s).

    Flown as L~ = exp(-ln(R) h(p / tau_r)) at every c~ and R (tau_r = ln(R) / c~), by
    Python (:class:`ShapeLaw`) and by the compiled kernels (as a table, ``LAW_TABLE``)
    alike. Used as a context manager it unregisters itself on exit.

    Parameters
    ----------
    name : str
        The law's name (:data:`LAW_NAME_PATTERN`), now in :data:`LAW_NAMES`.
    function : callable
        The shape as given: ``function(s) -> (h, h', h'')``.
    shape : (numpy.ndarray, numpy.ndarray)
        The knots and quintic coefficients flown (:func:`tetherdyn.core.table.sampled_shape`).
    error : float
        The largest abs(H - h) measured at the check points of every piece (1); L~'s
        relative error there is abs(ln R) times it, to first order.
    description : str
        Free text, for people.
    """

    name: str
    function: Callable[[np.ndarray], Any] = field(repr=False)
    shape: _table.Shape = field(repr=False)
    error: float
    description: str = ""

    @property
    def pieces(self) -> int:
        """The number of quintic pieces of the shape flown."""
        return int(self.shape[1].shape[0])

    def __enter__(self) -> RegisteredLaw:
        return self

    def __exit__(self, *exc: object) -> None:
        if _REGISTERED.get(self.name) is self:
            unregister_law(self.name)


_REGISTERED: dict[str, RegisteredLaw] = {}


class _LawNames(Sequence[str]):
    """The live, read-only sequence of the named laws: the built-ins, then the registered
    ones in the order of their registration."""

    def _names(self) -> tuple[str, ...]:
        return (*BUILTIN_LAW_NAMES, *_REGISTERED)

    def __getitem__(self, i: Any) -> Any:
        return self._names()[i]

    def __len__(self) -> int:
        return len(BUILTIN_LAW_NAMES) + len(_REGISTERED)

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and (name in BUILTIN_LAW_NAMES or name in _REGISTERED)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Sequence) and tuple(other) == self._names()

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return repr(self._names())


#: The named laws: the built-in ones (:data:`BUILTIN_LAW_NAMES`) and those registered now
#: (:func:`register_law`), a live sequence; ``"table:FILE.csv"`` names a tabulated law.
LAW_NAMES: Sequence[str] = _LawNames()


def register_law(name: str, shape: Callable[[np.ndarray], Any], *,
                 tol: float = _table.SHAPE_TOL, description: str = "") -> RegisteredLaw:
    """Define a length law once, by its shape, and fly it by name everywhere.

    The law is L~(tau) = exp(-ln(R) h(p / tau_r)), p the progress (tau without a smooth
    stop, :mod:`tetherdyn.core.laws`), tau_r = ln(R) / c~: h(s) on s in [0, 1] runs from
    h(0) = 0 (L_i) to h(1) = 1 (L_f = L_i / R) and never decreases; h = s is the
    exponential law. The name is then accepted by :func:`tetherdyn.simulate`, the maps
    (``tetherdyn.retrieval_map``, ``tetherdyn map --law NAME`` in this process), a
    :class:`~tetherdyn.mission.spec.Mission`'s ``law`` (``design``, dispersions) and the
    explorer's choices. The compiled kernels fly it as a tabulated law: uniform quintic
    Hermite pieces matching h, h' and h'' at the knots, doubled until the interpolation
    error measured at each piece's check points is at most ``tol`` in h and
    :data:`tetherdyn.core.table.SHAPE_ACCEL_TOL` in h'' (which the tension carries)
    (:func:`tetherdyn.core.table.sampled_shape`; the errors are O(ds^6) and O(ds^4) for a
    smooth h).

    Parameters
    ----------
    name : str
        The law's name: :data:`LAW_NAME_PATTERN`, not a built-in's nor a registered one's
        (:func:`unregister_law` first to redefine it).
    shape : callable
        ``shape(s) -> (h, h', h'')`` for a float array ``s`` in [0, 1], derivatives per
        unit s (each an array of the shape of ``s``, or a float).
    tol : float
        The largest interpolation error allowed, abs(H - h) (1, > 0).
    description : str
        Free text, for people.

    Returns
    -------
    RegisteredLaw
        The law (a context manager that unregisters it on exit).

    Raises
    ------
    ValueError
        A bad or taken name (a built-in's in any case), or a shape that raises, is not
        real and finite, does not run from 0 to 1, ever decreases, gives an h'' that is not
        the derivative of its h', or is not smooth enough for ``tol``.

    Examples
    --------
    >>> import numpy as np
    >>> import tetherdyn as td
    >>> def fast_start(s):  # h = (1 - e^(-k s)) / (1 - e^(-k)): fast, then slower
    ...     k = 2.0
    ...     e = np.exp(-k * s) / -np.expm1(-k)
    ...     return 1.0 / -np.expm1(-k) - e, k * e, -k * k * e
    >>> with td.register_law("fast-start", fast_start) as law:
    ...     r = td.simulate(0.1, 10.0, 0.2, law="fast-start")
    ...     law.pieces, law.error < 1e-11, r.law, r.state, round(r.amplitude, 4)
    (64, True, 'fast-start', 'oscillating', 0.469)
    >>> "fast-start" in td.core.laws.LAW_NAMES
    False
    """
    if not isinstance(name, str) or not LAW_NAME_PATTERN.fullmatch(name):
        raise ValueError(f"a law's name must be a letter then letters, digits or _ . + - "
                         f"(no ':', which is table:FILE's); got {name!r}")
    if name.lower() in {b.lower() for b in BUILTIN_LAW_NAMES}:
        raise ValueError(f"law {name!r} is built in (names are told apart regardless of "
                         "case); register the new law under another name")
    if name in _REGISTERED:
        raise ValueError(f"law {name!r} is already registered; unregister_law({name!r}) "
                         "first to redefine it")
    if not callable(shape):
        raise TypeError(f"law {name!r}: shape must be a function s -> (h, h', h''), got "
                        f"{shape!r}")
    tol = _checks.positive("tol (interpolation error of h)", tol)
    try:
        pieces, error = _table.sampled_shape(shape, tol)
    except ValueError as exc:
        raise ValueError(f"law {name!r}: {exc}") from None
    law = RegisteredLaw(name, shape, pieces, error, str(description))
    _REGISTERED[name] = law
    return law


def unregister_law(name: str) -> None:
    """Forget a law registered by :func:`register_law`.

    >>> unregister_law("exponential")
    Traceback (most recent call last):
    ...
    ValueError: law 'exponential' is not a registered law (registered: none)
    """
    if name not in _REGISTERED:
        raise ValueError(f"law {name!r} is not a registered law (registered: "
                         f"{', '.join(_REGISTERED) or 'none'})")
    del _REGISTERED[name]


def registered_laws() -> dict[str, RegisteredLaw]:
    """The laws registered now, by name (a copy).

    >>> registered_laws()
    {}
    """
    return dict(_REGISTERED)


def law_shape(law: Any) -> _table.Shape | None:
    """The shape h(s) flown for a named law: a table's or a registered law's; None for a
    built-in law. This and :func:`make_law` are the only places that tell the laws apart
    by name.

    Raises ValueError (naming the allowed laws) for any other name.

    >>> law_shape("exponential") is None
    True
    """
    path = table_path(law)
    if path is not None:
        return load_table(path)[1]
    if isinstance(law, str) and law in _REGISTERED:
        return _REGISTERED[law].shape
    check_law(law)
    return None


def ends_at_rest(law: Any) -> bool:
    """Whether ``law`` is a shaped law (a table, a registered law) that ends at rest
    (L~' = 0 at its end, to :data:`tetherdyn.core.table.REST_RATE`): its abrupt stop needs
    no impulse.

    >>> ends_at_rest("exponential")
    False
    """
    shape = law_shape(law)
    if shape is None:
        return False
    return bool(abs(_table.evaluate(shape, 1.0)[1]) <= _table.REST_RATE)


def check_law(law: Any) -> str:
    """A law's name checked: a name of :data:`LAW_NAMES` (built-in or registered), or
    ``"table:FILE"`` with a good table.

    >>> check_law("uniform")
    'uniform'
    >>> check_law("parabolic")
    Traceback (most recent call last):
    ...
    ValueError: law must be one of exponential, uniform or table:FILE.csv; got 'parabolic'
    """
    path = table_path(law)
    if path is not None:
        load_table(path)
        return str(law)
    if not isinstance(law, str) or law not in LAW_NAMES:
        raise ValueError(f"law must be one of {', '.join(LAW_NAMES)} or table:FILE.csv; got "
                         f"{law!r}")
    return law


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


#: The built-in laws' classes, by name.
_BUILTIN: dict[str, type[LengthLaw]] = {"exponential": ExponentialLaw, "uniform": UniformLaw}


def make_law(law: Any, c: float, ratio: float, stop_ramp: float = 0.0) -> LengthLaw:
    """Build a law from its name, or check and return a :class:`LengthLaw` instance.

    Parameters
    ----------
    law : str or LengthLaw
        A name of :data:`LAW_NAMES` (built in, or registered by :func:`register_law`:
        a :class:`ShapeLaw`), ``"table:FILE.csv"`` (:class:`TableLaw`), or a law object.
    c, ratio, stop_ramp : float
        c~, R and D as :class:`LengthLaw` takes them; ignored when ``law`` is an instance.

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
        path = table_path(law)
        if path is not None:
            return TableLaw(c, ratio, stop_ramp, path=path)
        if law in _REGISTERED:
            return ShapeLaw(c, ratio, stop_ramp, shape=_REGISTERED[law].shape, name=law)
        return _BUILTIN[check_law(law)](c, ratio, stop_ramp)
    for attr in ("duration", "length", "rate", "accel", "name"):
        if not hasattr(law, attr):
            raise TypeError(
                f"law must be one of {', '.join(LAW_NAMES)}, table:FILE.csv or an object with "
                f"the LengthLaw "
                f"contract (missing {attr!r}); got {law!r}"
            )
    if not (math.isfinite(law.duration) and law.duration >= 0.0):
        raise ValueError(f"law.duration must be finite and >= 0, got {law.duration!r}")
    return law


def reel_extremes(shape: _table.Shape, c_tilde: ArrayLike, ratio: ArrayLike, stop_ramp: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """A table law's largest abs(L~') and abs(L~'') at each (c~, R), sampled densely
    (:data:`~tetherdyn.core.table.EXTREME_SAMPLES` across the reel,
    :data:`~tetherdyn.core.table.RAMP_EXTREME_SAMPLES` across the ramp); an abrupt stop from a
    nonzero rate has an infinite acceleration.

    >>> from tetherdyn.core.table import LINE
    >>> v, a = reel_extremes(LINE, [0.2], [10.0], 0.0)  # h = s: the exponential law
    >>> round(float(v[0]), 12), float(a[0])
    (0.2, inf)
    """
    ct = np.atleast_1d(np.asarray(c_tilde, float))
    r = np.broadcast_to(np.asarray(ratio, float), ct.shape)
    d = float(stop_ramp)
    speed, accel = np.empty(ct.size), np.empty(ct.size)
    grid = np.linspace(0.0, 1.0, _table.EXTREME_SAMPLES)
    ramp_grid = np.linspace(0.0, 1.0, _table.RAMP_EXTREME_SAMPLES)
    end_rate = bool(np.abs(_table.evaluate(shape, 1.0)[1]) > _table.REST_RATE)
    for lo in range(0, ct.size, 256):
        c, lr = ct[lo:lo + 256, None], np.log(r[lo:lo + 256, None])
        tau_r = lr / c
        t1 = tau_r - 0.5 * d
        tau = np.concatenate([grid * (tau_r + 0.5 * d), t1 + d * ramp_grid], axis=1)
        p, p1, p2 = warp(tau, d, t1)
        h = _table.evaluate(shape, p / tau_r)
        y1, y2 = -lr * h[1] / tau_r, -lr * h[2] / tau_r**2
        f = np.exp(-lr * h[0])
        speed[lo:lo + 256] = np.max(np.abs(f * y1 * p1), axis=1)
        acc = np.max(np.abs(f * (y2 + y1 * y1) * p1 * p1 + f * y1 * p2), axis=1)
        accel[lo:lo + 256] = np.inf if d == 0.0 and end_rate else acc
    return speed, accel


# ---- the start and stop of the reel: impulses and the smooth stop (warped time) ------


def ramp_scale(sigma: float) -> float:
    """s(sigma) = (1 + cos(pi sigma)) / 2: the rate's fraction left, 1 at the ramp's start
    and 0 at its end (sigma in [0, 1], nondimensional).

    >>> ramp_scale(0.0), ramp_scale(1.0)
    (1.0, 0.0)
    """
    return 0.5 * (1.0 + math.cos(math.pi * sigma))


def ramp_progress(sigma: float) -> float:
    """S(sigma) = int_0^sigma s = sigma/2 + sin(pi sigma)/(2 pi): the ramp's equivalent
    time in units of D; S(1) = 1/2.

    >>> ramp_progress(1.0)
    0.5
    """
    return 0.5 * sigma + math.sin(math.pi * sigma) / (2.0 * math.pi)


def ramp_slope(sigma: float) -> float:
    """ds/dsigma = -(pi/2) sin(pi sigma).

    >>> ramp_slope(0.0)
    -0.0
    """
    return -0.5 * math.pi * math.sin(math.pi * sigma)


#: The shortest stop ramp, relative to the reel-in duration tau_r: a shorter one's push
#: (tension ~ c~ / D) is an impulse, the abrupt stop's, that no step can resolve (the
#: integrators' least step is 1e-14 of tau).
MIN_STOP_RAMP = 1e-9


def check_stop_ramp(stop_ramp: Any, tau_r: float) -> float:
    """A stop-ramp duration D: finite, 0 (abrupt) or MIN_STOP_RAMP tau_r <= D <= 2 tau_r (the
    ramp starts at tau_r - D/2).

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
    >>> check_stop_ramp(1.0, 7.0)
    1.0
    >>> check_stop_ramp(1e-12, 7.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: stop ramp (1e-12) must be 0 (the abrupt stop, ...
    >>> check_stop_ramp(15.0, 7.0)
    Traceback (most recent call last):
    ...
    ValueError: stop ramp (15) must be at most twice the reel-in duration (2 tau_r = 14): \
the ramp is centred on the abrupt stop at tau_r
    """
    d = _checks.nonnegative("stop ramp (nondimensional duration)", stop_ramp)
    if 0.0 < d < MIN_STOP_RAMP * tau_r:
        raise ValueError(
            f"stop ramp ({d:g}) must be 0 (the abrupt stop, its push reported as an impulse) "
            f"or at least {MIN_STOP_RAMP:g} of the reel-in duration (tau_r = {tau_r:g}): a "
            "shorter ramp is an abrupt stop the integrators cannot resolve")
    if d > 2.0 * tau_r:
        raise ValueError(
            f"stop ramp ({d:g}) must be at most twice the reel-in duration "
            f"(2 tau_r = {2.0 * tau_r:g}): the ramp is centred on the abrupt stop at tau_r")
    return d


def warp(tau: Any, stop_ramp: float, ramp_start: float) -> tuple[Any, Any, Any]:
    """(p, p', p'') of the warped time at ``tau`` for a ramp of duration ``stop_ramp``
    starting at ``ramp_start`` (module docstring); p = tau without a ramp.

    Floats for a float ``tau`` (the integrator's right-hand side calls this once per
    evaluation), arrays otherwise. Times nondimensional.

    >>> warp(1.0, 0.0, 7.0)  # no ramp: p = tau
    (1.0, 1.0, 0.0)
    >>> [round(float(v), 6) for v in warp(8.0, 2.0, 7.0)]  # half-way: sigma = 1/2
    [7.81831, 0.5, -0.785398]
    """
    d, t1 = stop_ramp, ramp_start
    if isinstance(tau, float):
        if d == 0.0 or tau <= t1:
            return tau, 1.0, 0.0
        sig = min((tau - t1) / d, 1.0)
        return t1 + d * ramp_progress(sig), ramp_scale(sig), ramp_slope(sig) / d
    t = np.asarray(tau, dtype=float)
    if d == 0.0:
        return t, np.ones_like(t), np.zeros_like(t)
    sig = np.clip((t - t1) / d, 0.0, 1.0)
    ramp = t > t1
    p = np.where(ramp, t1 + d * (0.5 * sig + np.sin(np.pi * sig) / (2.0 * np.pi)), t)
    p1 = np.where(ramp, 0.5 * (1.0 + np.cos(np.pi * sig)), 1.0)
    p2 = np.where(ramp, -0.5 * np.pi * np.sin(np.pi * sig) / d, 0.0)
    return p, p1, p2


def warp_jerk(tau: np.ndarray, stop_ramp: float, ramp_start: float) -> np.ndarray:
    """p''' of the warped time: -(pi^2 / 2) cos(pi sigma) / D^2 in the ramp, 0 outside.

    It jumps at the ramp's start and end, so dT/dtau does too (the tension has a kink
    there, no jump).

    >>> warp_jerk(np.array([1.0, 9.0]), 2.0, 7.0).round(6).tolist()  # before; at the end
    [0.0, 1.233701]
    """
    t = np.asarray(tau, dtype=float)
    if not stop_ramp:
        return np.zeros_like(t)
    d, t1 = stop_ramp, ramp_start
    sig = np.clip((t - t1) / d, 0.0, 1.0)
    return np.where(t > t1, -0.5 * np.pi**2 * np.cos(np.pi * sig) / d**2, 0.0)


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
    >>> from tetherdyn.core.laws import ExponentialLaw
    >>> start_impulse(ExponentialLaw(0.3, 10.0))
    0.3
    """
    return -float(law.rate(0.0)) if law.duration > 0.0 else 0.0


def stop_impulse(law: Any) -> float:
    """Impulse of the tension at the stop of the reel, L~'(stop-), in m_bar Omega L_i.

    -c~/R for the abrupt exponential law, -(1 - 1/R)/tau_r for the abrupt uniform law, 0
    with a smooth stop (model notes section 8). Negative (a push, which a tether cannot
    give: it goes slack) for an abrupt retrieval.

    >>> from tetherdyn.core.laws import ExponentialLaw
    >>> round(stop_impulse(ExponentialLaw(0.3, 10.0)), 12)
    -0.03
    >>> stop_impulse(ExponentialLaw(0.3, 10.0, stop_ramp=1.0))
    0.0
    """
    return float(law.rate(law.duration)) + 0.0 if law.duration > 0.0 else 0.0
