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

The start and stop of the reel: their impulses and the smooth stop that removes the stop's
(``stop_ramp = D``: the law run in a warped time p(tau)) are in :mod:`tetherdyn.core.stop`;
with f the unramped law (:meth:`LengthLaw.profile`), L~ = f(p), L~' = f'(p) p',
L~'' = f''(p) p'^2 + f'(p) p''.

Every method takes ``tau``, the nondimensional time, as a float or an array (the result
has its shape), and gives L~ and its derivatives per unit tau.
"""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from tetherdyn.files.length_table import LengthTable, read_table

from . import checks as _checks
from . import stop as _stop
from . import table as _table

# The smooth stop and the impulses moved to .stop; re-exported here, where they were.
from .stop import (
    check_stop_ramp,
    ramp_progress,
    ramp_scale,
    ramp_slope,
    start_impulse,
    stop_impulse,
)

__all__ = [
    "LAW_NAMES", "TABLE_PREFIX", "ExponentialLaw", "LengthLaw", "TableLaw", "UniformLaw",
    "check_law", "check_stop_ramp", "ends_at_rest", "load_table", "make_law", "ramp_progress",
    "ramp_scale", "ramp_slope", "start_impulse", "stop_impulse", "table_path", "uniform_slope",
]

#: The built-in laws' names (:func:`make_law`); ``"table:FILE.csv"`` names a tabulated law.
LAW_NAMES = ("exponential", "uniform")
#: How a tabulated law's name begins: ``table:`` then the CSV file's path.
TABLE_PREFIX = "table:"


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
        D, the smooth stop's duration in tau (0: abrupt; :mod:`tetherdyn.core.stop`).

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
        """(p, p', p'') of this law's warped time (:func:`tetherdyn.core.stop.warp`).

        >>> from tetherdyn.core.laws import ExponentialLaw
        >>> ExponentialLaw(0.3, 10.0).progress(1.0)  # no ramp: p = tau
        (1.0, 1.0, 0.0)
        """
        return _stop.warp(tau, self.stop_ramp, self.ramp_start)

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
        with f''' = f3(p) and p''' from :func:`tetherdyn.core.stop.warp_jerk`.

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
        p3 = _stop.warp_jerk(t, self.stop_ramp, self.ramp_start)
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


class TableLaw(LengthLaw):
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
    """

    name = "table"

    def __init__(self, c: float, ratio: float, stop_ramp: float = 0.0, *,
                 path: str) -> None:
        super().__init__(c, ratio, stop_ramp)
        self.path = path
        self.name = TABLE_PREFIX + path
        self.shape = load_table(path)[1]
        self.log_ratio = math.log(self.ratio)

    def _logs(self, p: Any) -> tuple[Any, Any, Any, Any]:
        """(y, y', y'', y''') of y = ln f at progress p."""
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
        """L~''' (1 / unit tau^3), with f''' = f (y''' + 3 y' y'' + y'^3), y = ln f.

        >>> import tempfile, pathlib
        >>> p = pathlib.Path(tempfile.mkdtemp()) / "exp.csv"
        >>> _ = p.write_text("time_s,length_m\\n0,1000\\n600,100\\n")
        >>> round(float(make_law(f"table:{p}", 0.3, 10.0).jerk(0.0)), 12)
        -0.027
        """
        def f3(p: Any) -> Any:
            y, y1, y2, y3 = self._logs(p)
            return np.exp(y) * (y3 + 3.0 * y1 * y2 + y1**3)

        return self.warped_jerk(tau, f3)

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


def ends_at_rest(law: Any) -> bool:
    """Whether ``law`` is a table that ends at rest (L~' = 0 at its end, to
    :data:`tetherdyn.core.table.REST_RATE`): its abrupt stop needs no impulse.

    >>> ends_at_rest("exponential")
    False
    """
    path = table_path(law)
    if path is None:
        return False
    return bool(abs(_table.evaluate(load_table(path)[1], 1.0)[1]) <= _table.REST_RATE)


def check_law(law: Any) -> str:
    """A law's name checked: a built-in name, or ``"table:FILE"`` with a good table.

    >>> check_law("uniform")
    'uniform'
    """
    path = table_path(law)
    if path is not None:
        load_table(path)
        return str(law)
    return _checks.choice("law", law, LAW_NAMES)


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


_LAWS: dict[str, type[LengthLaw]] = {"exponential": ExponentialLaw, "uniform": UniformLaw}


def make_law(law: Any, c: float, ratio: float, stop_ramp: float = 0.0) -> LengthLaw:
    """Build a law from its name, or check and return a :class:`LengthLaw` instance.

    Parameters
    ----------
    law : str or LengthLaw
        "exponential", "uniform" (:data:`LAW_NAMES`), ``"table:FILE.csv"``
        (:class:`TableLaw`), or a law object.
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
