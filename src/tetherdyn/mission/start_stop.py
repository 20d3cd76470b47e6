"""What a nominal design tolerates around its start and at its stop, and the start and stop
it therefore flies: the window of start angles that end within the amplitude limit
(:func:`start_window`, a map slice with edges bisected by the DOP853 reference), the
shortest smooth stop that keeps the tension above its limit for every start of the error
window (:func:`shortest_stop_ramp`), and the plan of both (:func:`plan`, :class:`Plan`): the
robust start (the window's centre) and the designed stop (``stop_ramp="auto"``: the
shortest safe ramp times :data:`~tetherdyn.mission.spec.AUTO_RAMP_MARGIN`). The nominal
design (:func:`tetherdyn.mission.design.design`) and the fastest search
(:class:`.search.Feasibility`) both call :func:`plan`, so a duration the search calls
feasible is one the design calls GO.

Nondimensional plain floats (tau = Omega t, angles rad, tension in m_bar Omega^2 L_i); the
design (:func:`tetherdyn.mission.design.design`) converts to and from SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn.core.equilibria import equilibria
from tetherdyn.core.laws import ends_at_rest, law_shape
from tetherdyn.core.laws import reel_extremes as table_extremes
from tetherdyn.core.model import SEPARATRIX_ENERGY
from tetherdyn.core.search import bisect_edge

from .bands import hold_tension_factor
from .spec import AUTO, AUTO_RAMP_MARGIN, acceptable, energy_limit


def run_around(ok: np.ndarray, j: int) -> tuple[int, int]:
    """First and last index of the run of True in ``ok`` that holds index ``j`` (True).

    >>> import numpy as np
    >>> run_around(np.array([True, False, True, True, True, False]), 3)
    (2, 4)
    """
    a = b = j
    while a > 0 and ok[a - 1]:
        a -= 1
    while b < ok.size - 1 and ok[b + 1]:
        b += 1
    return a, b


def start_window(c_tilde: float, ratio: float,  # noqa: PLR0913 (documented; keyword-only options)
                 omega0: float, centre: float,
                 amplitude_limit: float, law: str, *, half_width: float = 0.6,
                 points: int = 1201, tol: float = 1e-9, stop_ramp: float = 0.0,
                 refine: bool = True, nearest: bool = False
                 ) -> tuple[tuple[float, float] | None, np.ndarray, np.ndarray]:
    """Start angles around ``centre`` that end oscillating within ``amplitude_limit``.

    A 1-D slice of the map engine locates the contiguous run of acceptable cells that holds
    ``centre``; its two edges are refined by bisection with the DOP853 reference to ``tol``.

    Parameters
    ----------
    c_tilde : float
        Reel rate c~ (nondimensional).
    ratio : float
        R = L_i / L_f.
    omega0 : float
        Start rate d theta / d tau (nondimensional).
    centre : float
        The start the window is sought around, rad.
    amplitude_limit : float
        Largest final amplitude, rad.
    law : str
        Length law.
    half_width : float
        Half-width of the slice, rad.
    points : int
        Cells of the slice.
    tol : float
        Edge tolerance, rad.
    stop_ramp : float
        Smooth-stop duration (nondimensional).
    refine : bool
        False: the edges are the last acceptable cells of the slice, not bisected.
    nearest : bool
        True: when ``centre`` itself fails, the run of acceptable cells nearest to it.

    Returns
    -------
    (tuple or None, ndarray, ndarray)
        The window (low, high) in rad, or None when ``centre`` itself fails; the slice's
        start angles (rad) and end energies.

    Examples
    --------
    >>> import math
    >>> w, th, e = start_window(0.18429, 10.0, 0.0, 0.1241, math.radians(10), "exponential")
    >>> [round(x, 4) for x in w]
    [0.1183, 0.1464]
    """
    from tetherdyn.maps.block import compute_block, reference
    from tetherdyn.maps.inputs import make_spec

    lo_th, hi_th = max(-math.pi / 2, centre - half_width), min(math.pi / 2, centre + half_width)
    th = np.linspace(lo_th, hi_th, points)
    # One row of the batch map engine (fast pass and accuracy pass, no Dataset); no cap of
    # its own: 1201 cells of one reel-in, bounded by the trajectory's cap.
    spec = make_spec(th, [c_tilde], ratio, omega0, law=law, stop_ramp=stop_ramp)
    block = compute_block(spec, slice(0, 1), slice(0, th.size))
    e = block.energy[0]
    e_limit = energy_limit(amplitude_limit)
    ok = (block.state[0] == 0) & (e <= e_limit)
    j = int(np.argmin(np.abs(th - centre)))
    if not ok[j] and nearest and ok.any():
        j = int(np.flatnonzero(ok)[np.argmin(np.abs(th[ok] - centre))])
    if not ok[j]:
        return None, th, e

    def good(x: float) -> bool:
        return acceptable(reference(spec, c_tilde, x)[0], e_limit)

    def edge(inside: float, outside: float) -> float:
        return bisect_edge(good, inside, outside, tol)[0]

    a, b = run_around(ok, j)
    if not refine:
        return (float(th[a]), float(th[b])), th, e
    low = edge(th[a], th[a - 1]) if a > 0 else th[0]
    high = edge(th[b], th[b + 1]) if b < th.size - 1 else th[-1]
    return (float(low), float(high)), th, e


#: Candidate stop ramps, as fractions of 2 tau_r (the longest ramp), scanned geometrically,
#: 10 % apart: the least tension is not monotonic in the ramp when a long ramp moves the
#: state at the stop (a tension limit near the hanging tension can be met by a band of long
#: ramps only), so the candidates are dense; between the last failing and the first passing
#: one the ramp is bisected.
RAMP_FRACTIONS = np.geomspace(1e-4, 1.0, 98)
#: Relative tolerance of the shortest stop ramp's bisection.
RAMP_REL_TOL = 1e-3
#: Largest spacing (tau) of the tension samples over the full-rate reel-in (that of
#: :func:`~tetherdyn.dynamics.trajectory.simulate`'s samples); across the ramp the samples
#: are :data:`~tetherdyn.numerics.planar.RAMP_TENSION_SAMPLES` whatever its length.
TENSION_SAMPLE = 0.05
#: DOP853 tolerances of the tension checks (the map reference's).
TENSION_RTOL, TENSION_ATOL = 1e-10, 1e-12


def reel_tension(c_tilde: float, ratio: float, theta0: float, omega0: float, law: str,
                 stop_ramp: float, *, sample: float = TENSION_SAMPLE) -> float:
    """Least tension over the reel-in and its stop, nondimensional (m_bar Omega^2 L_i).

    The compiled DOP853 (:func:`tetherdyn.numerics.planar.reference_reel_tension`): samples
    every ``TENSION_SAMPLE`` at full rate and 16 across the ramp, each local minimum refined
    by a parabola (measured against :func:`~tetherdyn.dynamics.trajectory.simulate`'s exact
    minimum in the tests: within 1e-7). An abrupt stop (``stop_ramp`` 0) needs a push, a
    negative impulse, so its least tension is -inf.

    Examples
    --------
    >>> round(reel_tension(0.18429, 10.0, 0.1241, 0.0, "exponential", 0.0985), 6)
    6.3e-05
    >>> reel_tension(0.18429, 10.0, 0.1241, 0.0, "exponential", 0.0)
    -inf
    """
    from tetherdyn.maps.lawcodes import LAW_CODES, LAWS
    from tetherdyn.numerics.planar import RAMP_TENSION_SAMPLES, reference_reel_tension

    if stop_ramp <= 0.0 and not ends_at_rest(law):
        return -math.inf
    code = LAW_CODES[law]
    lawp = LAWS[law].params(c_tilde, ratio, stop_ramp)
    t, _, _, _, ok = reference_reel_tension(
        float(theta0), float(omega0), code, lawp, sample,
        RAMP_TENSION_SAMPLES, TENSION_RTOL, TENSION_ATOL)
    return float(t) if ok else -math.inf


def _taut(t_min: float, limit: float) -> bool:
    """Above the limit (strictly above 0 when the limit is a taut tether)."""
    return t_min > limit if limit <= 0.0 else t_min >= limit


def shortest_stop_ramp(c_tilde: float, ratio: float, theta0: float | np.ndarray,
                       omega0: float, law: str, limit: float, *,
                       sample: float = TENSION_SAMPLE) -> float | None:
    """Shortest smooth stop D with which the tension stays above ``limit`` through the whole
    reel-in and its stop, from every start in ``theta0`` (:func:`reel_tension`).

    The ramp's deceleration costs tension ~ c~ (pi/2) / D L~_f, so short ramps fail and long
    ones pass: a geometric scan over (0, 2 tau_r], then bisection between the last failing
    and first passing ramp to ``RAMP_REL_TOL``, compiled
    (:func:`tetherdyn.numerics.planar.reference_shortest_ramp`: the full-rate part before the
    earliest ramp is integrated once; the tension sampled as :func:`reel_tension` does).

    Parameters
    ----------
    c_tilde : float
        Reel rate c~ (nondimensional).
    ratio : float
        R = L_i / L_f.
    theta0 : float or array_like
        Start angle(s), rad: the ramp must keep every one of them taut.
    omega0 : float
        Start rate d theta / d tau.
    law : str
        Length law.
    limit : float
        Tension limit, nondimensional (in units of m_bar Omega^2 L_i); 0 asks for a taut
        tether (> 0).
    sample : float
        Largest spacing of the tension samples at full rate (tau).

    Returns
    -------
    float or None
        D, nondimensional (tau = Omega t); None if even the longest ramp fails (the tension
        is already too low before the stop, say).

    Examples
    --------
    >>> d = shortest_stop_ramp(0.18429, 10.0, 0.1241, 0.0, "exponential", 0.0)
    >>> round(d / 1.1568736e-3)  # in seconds at 300 km (Omega = 1.1568736e-3 rad/s)
    85
    """
    from tetherdyn.maps.lawcodes import LAW_CODES, LAWS
    from tetherdyn.numerics.planar import RAMP_TENSION_SAMPLES, reference_shortest_ramp

    tau_r = math.log(ratio) / c_tilde
    starts = np.atleast_1d(np.asarray(theta0, dtype=float))
    if starts.size == 0:
        raise ValueError("shortest_stop_ramp needs at least one start angle theta0 (rad); "
                         "got none")
    code = LAW_CODES[law]
    d, _ = reference_shortest_ramp(
        starts, float(omega0), code, LAWS[law].params(c_tilde, ratio, 0.0),
        float(limit), 2.0 * tau_r * RAMP_FRACTIONS, RAMP_REL_TOL, sample,
        RAMP_TENSION_SAMPLES, TENSION_RTOL, TENSION_ATOL)
    return None if math.isnan(d) else float(d)


def designed_stop_ramp(c_tilde: float, ratio: float, theta0: float | np.ndarray,
                       omega0: float, law: str, limit: float, *,
                       sample: float = TENSION_SAMPLE) -> tuple[float | None, float | None]:
    """The stop a design flies with ``stop_ramp="auto"``: (designed ramp, shortest safe).

    The designed ramp is :data:`~tetherdyn.mission.spec.AUTO_RAMP_MARGIN` (10 %) longer than
    the shortest safe one (:func:`shortest_stop_ramp` over ``theta0``), at most the longest
    ramp 2 tau_r; both None when no ramp keeps the tension above the limit.

    Examples
    --------
    >>> d, shortest = designed_stop_ramp(0.18429, 10.0, 0.1241, 0.0, "exponential", 0.0)
    >>> round(d / shortest, 6)
    1.1
    """
    shortest = shortest_stop_ramp(c_tilde, ratio, theta0, omega0, law, limit, sample=sample)
    if shortest is None:
        return None, None
    return min(AUTO_RAMP_MARGIN * shortest, 2.0 * math.log(ratio) / c_tilde), shortest


@dataclass(frozen=True)
class Plan:
    """The start and the stop a design flies at one reel rate (nondimensional, angles rad).

    Attributes
    ----------
    theta0 : float or None
        The start: the user's, or the window's robust start (:func:`robust_start`; None:
        no start, the reel-in is too fast for an equilibrium).
    window : (float, float) or None
        Start angles that end oscillating within the amplitude limit (bisected edges).
    stop_ramp : float or None
        The stop ramp flown, tau (None: ``auto`` found no safe ramp).
    shortest_ramp : float or None
        The shortest safe ramp for the error window's starts (tau; None if none).
    angle_error : float
        The start error the plan tolerates, rad (0: the nominal start alone).
    covers : bool
        Whether the window holds theta0 +- angle_error.
    tension_min : float
        Least tension over the reel-in and stop from theta0 - err, theta0 and theta0 + err
        (:func:`reel_tension`), and over the hold after them (closed form); -inf for an
        abrupt stop, nan without a start.
    window_theta, window_energy : ndarray
        The window's map slice: start angles (rad) and end energies.
    end_energy : tuple of float
        End-of-reel energies by the DOP853 reference from theta0 - err, theta0 and
        theta0 + err (theta0 alone without an error; empty without a plan).
    """

    theta0: float | None
    window: tuple[float, float] | None
    stop_ramp: float | None
    shortest_ramp: float | None
    angle_error: float
    covers: bool
    tension_min: float
    window_theta: np.ndarray
    window_energy: np.ndarray
    end_energy: tuple[float, ...] = ()

    @property
    def centre_margins(self) -> tuple[float, float] | None:
        """theta0's distances to the window's low and high edges, rad (None without one)."""
        if self.window is None or self.theta0 is None:
            return None
        return self.theta0 - self.window[0], self.window[1] - self.theta0


#: The robust start stays within this fraction of the window's width from its centre, so
#: that both its margins to the edges are at least 1/2 - CENTRAL_FRACTION of the width.
CENTRAL_FRACTION = 0.1


def robust_start(window: tuple[float, float], theta: np.ndarray, energy: np.ndarray,
                 err: float) -> float:
    """The start to fly in a window: of the starts within ``CENTRAL_FRACTION`` of the
    width from the centre that keep start +- ``err`` inside the window, the one whose worst
    end energy over start +- err (the window's map slice) is least; the centre when the
    slice has none there or the energies tie.

    So the margins to both edges stay at least 40 % of the width, and within that the final
    libration is as small as the start error allows (for a wide window, near the lower
    equilibrium; at the edge of feasibility, where the width is 2 err, the centre).

    Examples
    --------
    >>> import numpy as np
    >>> th = np.linspace(-1.0, 1.0, 2001)
    >>> round(robust_start((-1.0, 1.0), th, (th - 0.05) ** 2, 0.1), 6)  # least at 0.05
    0.05
    >>> round(robust_start((-1.0, 1.0), th, (th - 0.5) ** 2, 0.1), 2)  # at most 0.2 off
    0.2
    """
    lo, hi = window
    centre = 0.5 * (lo + hi)
    reach = min(CENTRAL_FRACTION * (hi - lo), 0.5 * (hi - lo) - err)
    if reach <= 0.0 or theta.size == 0:
        return centre
    cand = theta[np.abs(theta - centre) <= reach]
    if cand.size == 0:
        return centre
    e = np.where(np.isfinite(energy), energy, np.inf)
    worst = np.array([np.max(e[np.abs(theta - x) <= err]) if err > 0.0
                      else e[np.argmin(np.abs(theta - x))] for x in cand])
    best = np.flatnonzero(worst == worst.min())
    k = best[np.argmin(np.abs(cand[best] - centre))]
    return float(cand[k])


def _starts(theta0: float, err: float) -> np.ndarray:
    return np.array([theta0 - err, theta0, theta0 + err]) if err > 0.0 else np.array([theta0])


def plan(c_tilde: float, ratio: float,  # noqa: PLR0913 (documented; keyword-only options)
         omega0: float, law: str, amplitude_limit: float,
         tension_limit: float, *, angle_error: float = 0.0, theta0: float | None = None,
         stop_ramp: float | str = AUTO, refine: bool = True, hold: bool = True) -> Plan:
    """The start and stop to fly at one reel rate: the robust start and the designed stop.

    1. The start the window is sought around: ``theta0`` if given, else the lower
       equilibrium of c~ (none above c~ = 3/4: no plan).
    2. The stop: ``stop_ramp`` (tau) if a number; with ``"auto"``, the designed ramp
       (:func:`designed_stop_ramp`) for that start +- ``angle_error``.
    3. The window (:func:`start_window`) with that stop: the run of acceptable starts that
       holds the start of 1; the start flown (unless ``theta0`` is given) is the robust
       start (:func:`robust_start`): near the centre, both margins to the edges at least
       40 % of the width, and of those the start whose worst final amplitude over
       +- ``angle_error`` is least.
    4. With ``"auto"``, the ramp is designed again for the start flown +- ``angle_error``
       and the window found again with it, as in 3 (its robust start is then the start). Flown
       with that ramp given (``stop_ramp`` a number), 3 finds the same window, so the same
       start.
    5. The least tension over the reel-in and stop from the start flown +- the error, and
       (``hold``) over the hold after it, in closed form from each one's end energy
       (:func:`~tetherdyn.mission.bands.hold_tension_factor`: the least over a whole
       libration, so a hold shorter than one is judged conservatively).

    Parameters
    ----------
    c_tilde, ratio, omega0 : float
        c~, R and the start rate d theta / d tau.
    law : str
        Length law.
    amplitude_limit : float
        Largest final amplitude, rad.
    tension_limit : float
        Smallest tension, nondimensional (m_bar Omega^2 L_i).
    angle_error : float
        Start error to tolerate, rad (0: none).
    theta0 : float or None
        A start to fly (None: the window's centre).
    stop_ramp : float or "auto"
        The stop ramp (tau), or ``"auto"``.
    refine : bool
        False: the window's edges at the slice's resolution (1e-3 rad), not bisected.
    hold : bool
        Whether the length is held after the reel-in (its tension then counts).

    Returns
    -------
    Plan

    Examples
    --------
    >>> import math
    >>> p = plan(0.18429, 10.0, 0.0, "exponential", math.radians(25), 0.0,
    ...          angle_error=math.radians(1))
    >>> round(math.degrees(p.theta0), 3), p.covers, round(p.stop_ramp / 1.1568736e-3, 1)
    (7.571, True, 114.1)
    >>> lo, hi = p.centre_margins  # both at least 40 % of the width
    >>> round(lo / (lo + hi), 3)
    0.506
    """
    err = float(angle_error)
    empty = np.empty(0)
    if theta0 is None:
        eqs = equilibria(c_tilde)
        if not eqs:
            return Plan(None, None, None, None, err, False, math.nan, empty, empty)
        around = eqs[0].theta
    else:
        around = float(theta0)
    auto = isinstance(stop_ramp, str)
    if auto:
        ramp, shortest = designed_stop_ramp(c_tilde, ratio, _starts(around, err), omega0,
                                            law, tension_limit)
        if ramp is None:
            return Plan(theta0, None, None, None, err, False, -math.inf, empty, empty)
    else:
        ramp, shortest = float(stop_ramp), None
    near = False  # the run holding the equilibrium (or the mission's own start)
    window, wth, we = start_window(c_tilde, ratio, omega0, around, amplitude_limit, law,
                                   stop_ramp=ramp, refine=refine, nearest=near)
    start = (around if theta0 is not None or window is None
             else robust_start(window, wth, we, err))
    if auto and window is not None:
        again, shortest = designed_stop_ramp(c_tilde, ratio, _starts(start, err), omega0,
                                             law, tension_limit)
        if again is None:
            return Plan(theta0, window, None, None, err, False, -math.inf, wth, we)
        ramp = again
        found = start_window(c_tilde, ratio, omega0, around, amplitude_limit, law,
                             stop_ramp=ramp, refine=refine, nearest=near)
        window, wth, we = found
        if theta0 is None and window is not None:
            start = robust_start(window, wth, we, err)
    if not auto and shortest is None:
        shortest = shortest_stop_ramp(c_tilde, ratio, _starts(start, err), omega0, law,
                                      tension_limit)
    covers = window is not None and window[0] <= start - err and window[1] >= start + err
    t_min = min(reel_tension(c_tilde, ratio, x, omega0, law, ramp)
                for x in _starts(start, err))
    from tetherdyn.maps.block import reference
    from tetherdyn.maps.inputs import make_spec

    spec = make_spec([start], [c_tilde], ratio, omega0, law=law, stop_ramp=ramp)
    ends = tuple(float(reference(spec, c_tilde, float(x))[0]) for x in _starts(start, err))
    if hold and math.isfinite(t_min):  # the hold after it, in closed form, from each start
        for e in ends:
            t_min = min(t_min, hold_tension_factor(e) / ratio if e < SEPARATRIX_ENERGY
                        else -math.inf)
    return Plan(start, window, ramp, shortest, err, bool(covers), t_min, wth, we, ends)


def reel_extremes(law: str, c_tilde: Any, ratio: Any, stop_ramp: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Largest reel speed abs(L~') and acceleration abs(L~'') of each reel-in (closed form),
    for the design's checks, the fastest search's and every dispersion sample's.

    Nondimensional: times Omega L_i for m/s, Omega^2 L_i for m/s^2. With the warped time
    p (:mod:`tetherdyn.core.laws`; s = p' <= 1, p'' = -(pi / 2D) sin(pi sigma)):

    - exponential, L~ = exp(-c~ p): abs(L~') = c~ L~ p' is largest at the start, c~ (L~ = 1,
      p' = 1); L~'' = c~ L~ (c~ p'^2 - p''), c~^2 L~ at full rate (largest at the start,
      c~^2) and c~ L~ (c~ s^2 + (pi / 2D) sin(pi sigma)) on the ramp, maximised over sigma
      (:func:`tetherdyn.numerics.planar.ramp_accel_max`: a 17-point grid, then
      golden sections to 1e-5 in sigma);
    - uniform, L~ = 1 + k p, k = -(1 - 1/R) / tau_r: abs(L~') = abs(k) (the full rate) and
      abs(L~'') = abs(k) abs(p''), largest mid-ramp: abs(k) pi / (2D).

    An abrupt stop (D = 0) stops the reel in no time: infinite acceleration. The start's
    jump of the rate (its pull, :func:`tetherdyn.core.laws.start_impulse`) is left out:
    the model starts the reel at full rate.

    Parameters
    ----------
    law
        "exponential", "uniform", or a shaped law (``"table:FILE.csv"``, a registered
        law: :func:`tetherdyn.core.laws.reel_extremes`); any other name is a ValueError.
    c_tilde, ratio
        Per sample c~ and R (nondimensional).
    stop_ramp
        D (nondimensional; 0: abrupt).

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Largest abs(L~') and abs(L~'') per sample (nondimensional).

    Examples
    --------
    >>> v, a = reel_extremes("exponential", [0.2], [10.0], 0.0)
    >>> float(v[0]), float(a[0])
    (0.2, inf)
    >>> v, a = reel_extremes("uniform", [0.2], [10.0], 1.0)
    >>> round(float(a[0]) / float(v[0]), 6) == round(math.pi / 2, 6)
    True
    """
    ct = np.asarray(c_tilde, dtype=float)
    r = np.asarray(ratio, dtype=float)
    tau_r = np.log(r) / ct
    d = float(stop_ramp)
    shape = law_shape(law)  # raises on an unknown name: no default law below
    if shape is not None:  # sampled densely (a shaped law's rate may peak anywhere)
        return table_extremes(shape, ct, r, d)
    if law == "uniform":
        k = (1.0 - 1.0 / r) / tau_r
        return k, (np.full_like(k, np.inf) if d == 0.0 else k * math.pi / (2.0 * d))
    if law != "exponential":
        raise ValueError(f"no reel extremes for law {law!r}")  # a new built-in law's
    speed = ct.copy()
    if d == 0.0:
        return speed, np.full_like(ct, np.inf)
    from tetherdyn.numerics.planar import ramp_accel_max

    ramp_max = np.empty(ct.size)
    ramp_accel_max(np.ascontiguousarray(ct), np.ascontiguousarray(r), d, ramp_max)
    return speed, np.maximum(ct * ct, ramp_max)
