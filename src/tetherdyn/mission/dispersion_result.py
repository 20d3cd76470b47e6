"""The results of the Monte Carlo dispersions: one dispersion of a design
(:class:`Dispersion`, the JSON ``dispersion`` object) and the fastest reel rate for a required
P(fail) (:class:`FastestPFail`, the JSON ``fastest`` of ``--p-fail-max``) or, deprecated,
P(spin) (:class:`FastestPSpin`, ``--p-spin-max``).

SI units (rad, rad/s, N, s); probabilities with their 95 % Wilson intervals. The runs that
make them: :func:`tetherdyn.mission.dispersion.dispersion`,
:func:`tetherdyn.mission.dispersion.fastest_p_fail` and
:func:`tetherdyn.mission.dispersion.fastest_p_spin`.

**What the dispersion engines return per sample** (:class:`Outcomes`) and the statistics
reported from it: Wilson score intervals of the probabilities and order-statistic
percentiles.

The inputs side (the error model, the draws and the perturbed samples) is
:mod:`.dispersion_sampling`; the engines are :mod:`.dispersion_planar` and
:mod:`.dispersion_spatial`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .dispersion_sampling import Samples


def _encode(x: Any) -> Any:
    """A percentile as the JSON holds it: "inf" / "-inf" for an infinite one (JSON has no
    infinity), None (null) for one not computed, else the float.

    >>> _encode(float("inf")), _encode(None), _encode(1.5)
    ('inf', None, 1.5)
    """
    if x is None or x != x:
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


@dataclass
class Dispersion:
    """Monte Carlo dispersion of a design (SI: rad, N; probabilities with Wilson 95 %).

    Parameters
    ----------
    samples, seed, sigmas
        N, the seed of the draws and the sigmas (:meth:`Sigmas.as_dict`: rad, rad/s,
        relative).
    theta0, omega0
        The nominal start: angle (rad) and rate (rad/s).
    engine
        "planar" or "spatial".
    p_spin, p_spin_ci, p_exceed, p_exceed_ci, p_slack, p_slack_ci, p_undetermined,
    p_undetermined_ci
        Probabilities and their 95 % Wilson intervals (see the fields).
    percentiles
        By quantity ("amplitude" rad, "amplitude_deg", "out_of_plane_amplitude" rad,
        "tension_min" N): {"5", "50", "95", "99"} -> value.
    rechecked, tension_rechecked, failed, evaluations, seconds
        Counters and the wall time (s).
    tension_scale
        N per unit of the nondimensional tension.
    interval, data, outcomes
        The interval's name, the per-sample inputs and outcomes (not in the JSON).

    Examples
    --------
    >>> import math
    >>> from tetherdyn.mission.spec import Mission
    >>> from tetherdyn.mission.dispersion import Sigmas, dispersion
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
    ...             length_final=2.07e3, duration=3 * 3600.0, stop_ramp=300.0)
    >>> d = dispersion(m, 200, Sigmas(theta=math.radians(2.0)), seed=0)
    >>> d.engine, d.p_spin, d.p_slack, d.p_success
    ('planar', 0.0, 0.0, 1.0)
    >>> d.summary()["percentiles"]["amplitude"]["50"] < 0.5, d.summary()["encoding"][:12]
    (True, 'percentiles:')
    >>> sorted(d.summary())[:4]
    ['encoding', 'engine', 'evaluations', 'failed']
    """

    samples: int
    """Number of samples N."""
    seed: int | None
    """Seed of the draws (None: fresh entropy)."""
    sigmas: dict[str, float]
    """The sigmas by name (rad, rad/s, relative)."""
    theta0: float
    """Nominal start angle, rad."""
    omega0: float
    """Nominal start rate, rad/s."""
    engine: str
    """"planar" or "spatial"."""
    p_spin: float
    """P(ends spinning)."""
    p_spin_ci: tuple[float, float]
    p_exceed: float
    """P(amplitude > limit), spinning samples included."""
    p_exceed_ci: tuple[float, float]
    p_slack: float | None
    """P(least tension <= the tension limit over the reel-in and hold) (in 3-D over the
    mission's hold as simulated, one orbit by default); None if the engine computed no
    tension."""
    p_slack_ci: tuple[float, float] | None
    p_undetermined: float
    """3-D: P(E3 >= 3/2 without a passage within the hold); 0 in the plane."""
    p_undetermined_ci: tuple[float, float]
    percentiles: dict[str, dict[str, float | None]]
    rechecked: int
    """Samples whose verdict was recomputed with the DOP853 reference."""
    tension_rechecked: int
    failed: int
    """Reference integrations that failed (step too small); their samples keep the fast
    values."""
    evaluations: int
    seconds: float
    tension_scale: float = 1.0
    """N per unit of the nondimensional tension, m_bar Omega^2 L_i."""
    interval: str = "wilson"
    data: Samples | None = field(default=None, repr=False)
    outcomes: Outcomes | None = field(default=None, repr=False)
    p_success: float | None = None
    """P(the sample passes every check): no spin (nor undetermined, in 3-D), amplitude
    within the limit, tension above the limit throughout (the stop included) and, where
    the mission sets them, the largest tension, reel speed and reel acceleration within
    theirs; None without the tension."""
    p_success_ci: tuple[float, float] | None = None
    p_fail: float | None = None
    """1 - ``p_success``: P(the sample fails some check)."""
    p_fail_ci: tuple[float, float] | None = None
    p_tension_max: float | None = None
    """P(largest tension > ``Mission.tension_max``) (None: no such limit, or 3-D)."""
    p_tension_max_ci: tuple[float, float] | None = None
    p_reel_speed: float | None = None
    """P(largest reel speed |dL/dt| > ``Mission.reel_speed_max``) (None: no limit)."""
    p_reel_speed_ci: tuple[float, float] | None = None
    p_reel_accel: float | None = None
    """P(largest reel acceleration |d2L/dt2| > ``Mission.reel_accel_max``) (None: no
    limit)."""
    p_reel_accel_ci: tuple[float, float] | None = None
    stop_ramp: float | None = None
    """The stop ramp flown, s (the mission's, or its ``"auto"`` resolved)."""
    stop_push: bool = False
    """The stop is abrupt: it needs a push from every sample's tether (all slack)."""
    success: Any = field(default=None, repr=False)
    """Per sample: passes every check (not in the JSON)."""

    #: The JSON keys of :meth:`summary`, in order.
    KEYS = ("samples", "seed", "sigmas", "theta0", "omega0", "engine", "stop_ramp",
            "stop_push", "p_spin", "p_spin_ci", "p_exceed", "p_exceed_ci", "p_slack",
            "p_slack_ci", "p_undetermined", "p_undetermined_ci", "p_success",
            "p_success_ci", "p_fail", "p_fail_ci", "p_tension_max", "p_tension_max_ci",
            "p_reel_speed", "p_reel_speed_ci", "p_reel_accel", "p_reel_accel_ci",
            "percentiles", "interval", "rechecked", "tension_rechecked", "failed",
            "evaluations", "seconds")
    #: The ``encoding`` note of the JSON object.
    ENCODING = ("percentiles: an infinite value is the string \"inf\" (\"-inf\" below): a "
                "spinning sample's amplitude, an abrupt stop's acceleration; null is a "
                "value not computed")

    def __repr__(self) -> str:
        """At most 400 characters, P(fail) (else P(spin)) first; no per-sample arrays."""
        from tetherdyn.files.reprs import dataclass_repr, number

        head = (f"P(fail)={number(self.p_fail)}" if self.p_fail is not None else
                f"P(spin)={number(self.p_spin)}") + f" of {self.samples} samples"
        return dataclass_repr(self, head, {"theta0": "rad", "omega0": "rad/s",
                                           "seconds": "s", "tension_scale": "N"},
                              first=("p_fail_ci", "p_spin", "p_spin_ci", "p_exceed",
                                     "p_slack", "engine", "seed"))

    def summary(self) -> dict[str, Any]:
        """The JSON ``dispersion`` object (no per-sample arrays).

        Returns
        -------
        dict
            ``samples``, ``seed``, ``sigmas``, the start, ``engine``, the probabilities and
            their intervals, ``percentiles`` (SI) and the counters.

        Examples
        --------
        See the class's: ``d.summary()`` of the dispersion it runs.
        """
        out = {k: getattr(self, k) for k in self.KEYS}
        out["percentiles"] = {q: None if v is None else {k: _encode(x) for k, x in v.items()}
                              for q, v in self.percentiles.items()}
        out["encoding"] = self.ENCODING
        return out


@dataclass
class FastestPSpin:
    """The shortest reel-in whose P(spin) (upper end of its 95 % Wilson interval, over the
    given dispersions) is at most a target.

    Parameters
    ----------
    c_tilde, c, t_reel
        The answer: c~ (nondimensional), c (1/s) and the reel-in time (s).
    p_spin_max, samples, p_spin, p_spin_ci
        The target, the samples per tested rate and the answer's P(spin) with its
        interval.
    next_c_tilde, rows, dispersion
        The nearest faster infeasible rate, the rates tested, the full dispersion there.

    Examples
    --------
    See :func:`tetherdyn.mission.dispersion.fastest_p_spin`.
    """

    c_tilde: float
    """Reel rate c~ = c / Omega."""
    c: float
    """Reel rate, 1/s."""
    t_reel: float
    """Reel-in time, s."""
    p_spin_max: float
    samples: int
    """Samples per scan row and edge test (the same draws at every rate)."""
    p_spin: float
    p_spin_ci: tuple[float, float]
    next_c_tilde: float
    """The nearest faster rate found infeasible (within ``EDGE_TOL``), or 3/4."""
    rows: int
    """Reel rates tested (scan rows and bisection)."""
    dispersion: dict[str, Any] = field(default_factory=dict)
    """The full dispersion (tension included) at the answer."""

    def __repr__(self) -> str:
        """At most 400 characters, the answer first; the dispersion's size, not its keys."""
        from tetherdyn.files.reprs import dataclass_repr

        head = f"fastest: t_r={self.t_reel:.4g} s at c~={self.c_tilde:.4g}"
        return dataclass_repr(self, head, {"t_reel": "s", "c": "1/s", "stop_ramp": "s"},
                              first=("p_fail", "p_fail_max", "p_spin", "p_spin_max"))


@dataclass(repr=False)  # FastestPSpin's short repr, not the fields'
class FastestPFail(FastestPSpin):
    """The shortest reel-in whose P(fail) (upper end of its 95 % Wilson interval: a sample
    fails any check, :attr:`Dispersion.p_fail`) is at most a target: the JSON ``fastest``
    of ``--p-fail-max``. It keeps :class:`FastestPSpin`'s keys (``p_spin_max`` holds the
    same target: P(spin) <= P(fail)) and adds the P(fail) ones and the ramp flown.

    Parameters
    ----------
    p_fail_max, p_fail, p_fail_ci
        The target and the answer's P(fail) with its interval.
    stop_ramp
        The stop ramp flown at the answer, s (with ``stop_ramp == "auto"``: sized for the
        dispersion, :func:`tetherdyn.mission.dispersion.sized_stop_ramp`).

    Examples
    --------
    See :func:`tetherdyn.mission.dispersion.fastest_p_fail`.
    """

    p_fail_max: float = 0.0
    """The target P(fail) (upper 95 % bound)."""
    p_fail: float | None = None
    p_fail_ci: tuple[float, float] | None = None
    stop_ramp: float = 0.0
    """The stop ramp flown at the answer, s."""
    criterion: str = "p_fail"


# ---- what the engines return per sample, and its statistics --------------------------
#: Percentiles reported (order statistics, ``method="inverted_cdf"``: no interpolation, so a
#: spinning sample's infinite amplitude stays infinite).
PERCENTILES = (5, 50, 95, 99)
#: Two-sided 95 % normal quantile of the Wilson intervals.
Z95 = 1.959963984540054


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (no continuity correction).

    Parameters
    ----------
    k
        Successes.
    n
        Trials (>= 1).
    z
        Normal quantile (default: two-sided 95 %).

    Returns
    -------
    tuple of float
        (low, high), within [0, 1].

    Examples
    --------
    >>> wilson(0, 1000)[0], round(wilson(0, 1000)[1], 4)
    (0.0, 0.0038)
    """
    if n <= 0:
        raise ValueError(f"n must be >= 1, got {n!r}")
    p = k / n
    den = 1.0 + z * z / n
    mid = (p + z * z / (2.0 * n)) / den
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n)) / den
    # k = 0 and k = n are exact bounds (mid - half rounds to ~1e-19 otherwise)
    low = 0.0 if k == 0 else max(0.0, mid - half)
    high = 1.0 if k == n else min(1.0, mid + half)
    return low, high


def percentiles(x: np.ndarray) -> dict[str, float | None]:
    """The reported percentiles (:data:`PERCENTILES`) of per-sample values.

    Order statistics (``method="inverted_cdf"``, no interpolation: a spinning sample's
    infinite amplitude stays infinite).

    Parameters
    ----------
    x
        Per-sample values (any unit; the result has the same).

    Returns
    -------
    dict
        {"5": ..., "50": ..., "95": ..., "99": ...}.

    Examples
    --------
    >>> percentiles([1.0, 2.0, 3.0, float("inf")])
    {'5': 1.0, '50': 2.0, '95': inf, '99': inf}
    """
    vals = np.percentile(x, PERCENTILES, method="inverted_cdf")
    return {str(p): float(v) for p, v in zip(PERCENTILES, vals, strict=True)}


@dataclass
class Outcomes:
    """What an engine returns per sample (nondimensional; angles rad).

    Parameters
    ----------
    energy, spin, amplitude, tension_min
        Per sample: end-of-reel-in E (E3 in 3-D), the spin verdict, the final in-plane
        amplitude (rad, inf when spinning) and the least tension T / (m_bar Omega^2 L_i).
    tension_max, tension_stop_min, tension_main_min, tension_error
        Planar only (None in 3-D): the largest tension, the least over the stop ramp and
        before it, and the error bound of the least (nondimensional).
    out_of_plane_amplitude, undetermined
        3-D only (None in the plane): max |phi| after the reel-in (rad) and the
        undetermined verdicts.
    rechecked, tension_rechecked, failed, evals
        Counters: samples redone at the reference tolerances (verdict, tension), failed
        reference integrations, right-hand-side evaluations.

    Examples
    --------
    >>> import numpy as np
    >>> o = Outcomes(np.zeros(1), np.zeros(1, bool), np.zeros(1), np.full(1, 3.0))
    >>> o.undetermined is None, o.evals
    (True, 0)
    """

    def __repr__(self) -> str:
        """The samples and how many spin; sizes, not the per-sample arrays."""
        from tetherdyn.files.reprs import dataclass_repr

        spin = np.asarray(self.spin, bool)
        return dataclass_repr(self, f"{int(spin.sum())} of {spin.size} samples spin")

    energy: np.ndarray
    """End-of-reel-in energy (E, or E3 in 3-D); a lower bound where the fast pass retired
    the sample as certainly spinning."""
    spin: np.ndarray
    """Ends spinning (planar: E >= 3/2)."""
    amplitude: np.ndarray
    """Final in-plane libration amplitude, rad (inf when spinning)."""
    tension_min: np.ndarray
    """Least rigid tension over the reel-in and hold, T / (m_bar Omega^2 L_i)."""
    tension_max: np.ndarray | None = None
    """Largest rigid tension over the reel-in and hold, T / (m_bar Omega^2 L_i) (planar;
    None in 3-D). The start's pull (an impulse, ``start_impulse``) is not in it."""
    tension_stop_min: np.ndarray | None = None
    """Least tension over the stop ramp alone (planar; inf for an abrupt stop)."""
    tension_main_min: np.ndarray | None = None
    """Least tension over the reel-in before the stop ramp (planar)."""
    tension_error: np.ndarray | None = None
    """Error bound of the reel-in's least tension (planar: the third-difference bound of
    the step-point parabola where the minimum was found)."""
    out_of_plane_amplitude: np.ndarray | None = None
    """Max |phi| over a hold after the reel-in, rad (3-D; inf unless oscillating)."""
    undetermined: np.ndarray | None = None
    """3-D: E3 >= 3/2 and no passage of pi/2 within the hold (neither verdict certain)."""
    rechecked: int = 0
    tension_rechecked: int = 0
    failed: int = 0
    evals: int = 0
