"""The results of the Monte Carlo dispersions: one dispersion of a design
(:class:`Dispersion`, the JSON ``dispersion`` object) and the fastest reel rate for a required
P(spin) (:class:`FastestPSpin`, the JSON ``fastest`` of ``--p-spin-max``).

SI units (rad, rad/s, N, s); probabilities with their 95 % Wilson intervals. The runs that
make them: :func:`tetherdyn.mission.dispersion.dispersion` and
:func:`tetherdyn.mission.dispersion.fastest_p_spin`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .dispersion_outcomes import Outcomes
from .dispersion_sampling import Samples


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
    >>> from tetherdyn.mission.design import Mission
    >>> from tetherdyn.mission.dispersion import Sigmas, dispersion
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
    ...             length_final=2.07e3, duration=3 * 3600.0)
    >>> d = dispersion(m, 200, Sigmas(theta=math.radians(2.0)), seed=0)
    >>> d.engine, d.p_spin, d.p_slack
    ('planar', 0.0, 0.0)
    >>> sorted(d.summary())[:4]
    ['engine', 'evaluations', 'failed', 'interval']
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
        return {k: getattr(self, k) for k in (
            "samples", "seed", "sigmas", "theta0", "omega0", "engine", "p_spin",
            "p_spin_ci", "p_exceed", "p_exceed_ci", "p_slack", "p_slack_ci",
            "p_undetermined", "p_undetermined_ci", "percentiles",
            "interval", "rechecked", "tension_rechecked", "failed", "evaluations",
            "seconds")}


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
