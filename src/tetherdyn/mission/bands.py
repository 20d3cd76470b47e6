"""The fastest search's constants and results: the feasible bands of reel rates c~
(:class:`Band`) and the fastest safe reel-in (:class:`Fastest`), and the closed-form hold
tension they are checked with (:func:`hold_tension_factor`)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, ClassVar

import numpy as np

#: c~ where the band scan starts: below it t_r = ln R / (c~ Omega) exceeds a day (27.6 h
#: for TSS-1R), never the fastest answer; the lowest band is then reported ``open_low``.
SCAN_C_START = 0.02
#: Largest spacing of the band scan in c~.
SCAN_C_STEP = 1e-3
#: Scan rows per finger: the end state turns about the equilibrium by the phase
#: phi = w tau_r = w ln R / c~ (w <= sqrt 3, the libration frequency), and the worst energy
#: of a +-window repeats when phi changes by pi, i.e. every pi c~^2 / (w ln R) in c~; eight
#: rows per such period resolve it (a peak between rows exceeds the higher row by at most
#: ~1/4 of the difference between neighbouring rows, for a sinusoid).
ROWS_PER_FINGER = 8
#: Absolute tolerance in c~ to which every band edge is bisected.
EDGE_TOL = 1e-6
#: Spacing of the start angles of the window's map slice, rad (that of
#: :func:`~tetherdyn.mission.start_stop.start_window`: 1201 starts over +-0.6 rad).
WINDOW_SPACING = 1e-3
#: Spacing (tau) of the full-rate tension samples of the band scan's screening, ten times
#: the checks' (:data:`~tetherdyn.mission.start_stop.TENSION_SAMPLE`): the scan only
#: screens; every band edge is decided by the checks' samples.
SCAN_TENSION_SAMPLE = 0.5

#: A local extremum of the worst energy over the scan rows is searched between its
#: neighbours only if it lies within this many neighbour differences of the limit (four
#: times the ~1/4 a resolved peak can hide, see ``ROWS_PER_FINGER``).
EXTREMUM_REACH = 1.0
#: Largest number of local minima (maxima) of the worst energy between infeasible
#: (feasible) scan rows searched for a narrow band (a narrow infeasible finger).
MAX_SLIVER_SEARCHES = 40


#: 2E below which the retrograde bracket's least is at the bottom of the swing (s = 0):
#: the turning point sqrt(2E - 3 s) = 1/2 of f(s) leaves the range s >= 0 there.
BOTTOM_LEAST_2E = 0.25


def hold_tension_factor(e: Any) -> Any:
    """Minimum of x2^2 + 2 x2 + 3 cos^2 x1 over a libration of energy ``e`` at fixed length.

    The hold tension is T / (m_bar Omega^2 L_i) = (1/R) (x2^2 + 2 x2 + 3 cos^2 x1). With
    x2^2 = 2E - 3 s, s = sin^2 x1 in [0, 2E/3], the bracket on the retrograde half
    (x2 < 0) is f(s) = 2E + 3 - 6 s - 2 sqrt(2E - 3 s), with f'(s) = -6 + 3 / sqrt(2E - 3 s).
    If 2E >= 1/4, f is least where sqrt(2E - 3 s) = 1/2: f = 5/2 - 2E; otherwise f' > 0
    throughout and the least is at s = 0 (the bottom of the swing): 2E + 3 - 2 sqrt(2E).
    So the hold stays taut exactly while E < 5/4 (amplitude < 65.9 deg).

    Parameters
    ----------
    e : float or array_like
        Libration energy (nondimensional).

    Returns
    -------
    float or numpy.ndarray
        The least bracket (nondimensional), a float for a scalar ``e``.

    Examples
    --------
    >>> hold_tension_factor(0.0), hold_tension_factor(1.25)
    (3.0, 0.0)
    """
    two_e = 2.0 * np.asarray(e, dtype=float)
    out = np.where(two_e >= BOTTOM_LEAST_2E, 2.5 - two_e,
                   two_e + 3.0 - 2.0 * np.sqrt(np.maximum(two_e, 0.0)))
    return float(out) if out.ndim == 0 else out


@dataclass
class Band:
    """A contiguous run of reel rates c~ for which the whole start window is acceptable.

    Attributes
    ----------
    c_tilde_low, c_tilde_high : float
        The band's edges in c~ (nondimensional).
    t_reel_low : float
        Shortest reel-in time of the band (at ``c_tilde_high``), s.
    t_reel_high : float
        Longest reel-in time of the band (at ``c_tilde_low``), s.
    worst_amplitude : float
        Largest final libration amplitude over the band's checked rates and starts, rad (at
        an edge set by the amplitude it is the limit).
    mid_amplitude : float
        Worst final amplitude over the start window at the band's middle c~, rad.
    tension_min : float
        Smallest tension over the band's checked rates and starts, reel-in and hold, N.
    relative_width : float
        Robustness to a rate error: every c within +-relative_width of the band's middle
        (c_low + c_high)/2 is feasible, i.e. (c_high - c_low) / (c_high + c_low).
    open_low : bool
        True when the band reaches down to the scan's start ``SCAN_C_START`` (not an edge).

    Examples
    --------
    >>> b = Band(c_tilde_low=0.2, c_tilde_high=0.22, t_reel_low=9045.0, t_reel_high=9950.0,
    ...          worst_amplitude=0.17, mid_amplitude=0.12, tension_min=1.5,
    ...          relative_width=0.0476, open_low=False)
    >>> b.UNITS["t_reel_low"], b.UNITS["c_tilde_low"]
    ('s', '1')
    """

    c_tilde_low: float
    c_tilde_high: float
    t_reel_low: float
    t_reel_high: float
    worst_amplitude: float
    mid_amplitude: float
    tension_min: float
    relative_width: float
    open_low: bool

    #: Unit of each numeric field.
    UNITS: ClassVar[dict[str, str]] = {
        "c_tilde_low": "1", "c_tilde_high": "1", "t_reel_low": "s", "t_reel_high": "s",
        "worst_amplitude": "rad", "mid_amplitude": "rad", "tension_min": "N",
        "relative_width": "1"}

    def __repr__(self) -> str:
        """The band's span of c~ first, then its numbers with their units."""
        from tetherdyn.files.reprs import dataclass_repr

        return dataclass_repr(self, f"c~ from {self.c_tilde_low:.4g} to "
                                    f"{self.c_tilde_high:.4g}", self.UNITS)


@dataclass
class Fastest:
    """The shortest reel-in that tolerates a start error, its margins, and every band.

    Attributes
    ----------
    c_tilde : float
        The answer's c~ (top edge of the highest band).
    rate : float
        Its dimensional reel rate c = c~ Omega, 1/s.
    t_reel : float
        Its reel-in time ln R / c, s.
    angle_error : float
        Start-angle error tolerated, rad.
    worst_amplitude : float
        Worst final amplitude over the error window, rad.
    amplitude_margin : float
        amplitude_limit - worst amplitude over the error window, rad.
    next_c_tilde : float
        The infeasible c~ within ``EDGE_TOL`` above the answer that bounds its bisection
        (3/4 if the top band reaches it).
    tension_min : float
        Smallest tension of the answer (by :func:`simulate`), N.
    evaluations : int
        Trajectories integrated (map-engine cells, reference cells and simulations).
    bands : list of Band
        Every feasible band of c~, slowest first; the answer is the top edge of the last.
    starts : int
        Starts of the window's map slice within +-angle_error of the start at each c~.
    stop_ramp : float
        The answer's stop ramp, s (designed, or the mission's).
    theta0 : float
        The answer's start, rad (the centre of its window, or the mission's).

    Examples
    --------
    >>> f = Fastest(c_tilde=0.22, rate=2.545e-4, t_reel=9045.0, angle_error=0.01745,
    ...             worst_amplitude=0.17, amplitude_margin=0.0045, next_c_tilde=0.220001,
    ...             tension_min=1.5, evaluations=1000)
    >>> f.c == f.rate, f.to_quantities()["t_reel"].to("h")
    (True, <Quantity(2.5125, 'hour')>)
    """

    c_tilde: float
    rate: float
    t_reel: float
    angle_error: float
    worst_amplitude: float
    amplitude_margin: float
    next_c_tilde: float
    tension_min: float
    evaluations: int
    bands: list[Band] = field(default_factory=list)
    starts: int = 0
    stop_ramp: float = math.nan
    theta0: float = math.nan

    #: Unit of each numeric key of :meth:`summary`.
    UNITS: ClassVar[dict[str, str]] = {
        "c_tilde": "1", "rate": "1/s", "c": "1/s", "t_reel": "s", "angle_error": "rad",
        "worst_amplitude": "rad", "amplitude_margin": "rad", "next_c_tilde": "1",
        "tension_min": "N", "evaluations": "1", "starts": "1", "stop_ramp": "s",
        "theta0": "rad",
        **{f"bands.{k}": u for k, u in Band.UNITS.items()}}

    @property
    def c(self) -> float:
        """The old name of :attr:`rate` (dimensional c, 1/s)."""
        return self.rate

    def __repr__(self) -> str:
        """At most 400 characters, the answer first (the fastest safe reel-in); no lists.

        >>> from tetherdyn.files.reprs import MAX_REPR
        >>> f = Fastest(0.5, 5e-4, 4600.0, 0.0175, 0.1, 0.07, 0.52, 10.0, 1234)
        >>> repr(f)[:42], len(repr(f)) <= MAX_REPR
        ('Fastest(fastest safe: t_r=4600 s at c~=0.5', True)
        """
        from tetherdyn.files.reprs import dataclass_repr

        head = f"fastest safe: t_r={self.t_reel:.4g} s at c~={self.c_tilde:.4g}"
        return dataclass_repr(self, head, self.UNITS, first=(
            "angle_error", "worst_amplitude", "amplitude_margin", "tension_min", "theta0",
            "stop_ramp"))

    def summary(self) -> dict[str, Any]:
        """The JSON ``fastest`` object: the fields (bands as dicts) and ``c`` (= ``rate``)."""
        out = asdict(self)
        out["c"] = self.rate
        return out

    def to_quantities(self) -> dict[str, Any]:
        """:meth:`summary` with every number a pint quantity of its unit (see
        :meth:`Design.to_quantities`)."""
        from . import units

        return units.to_quantities(self.summary(), self.UNITS)
