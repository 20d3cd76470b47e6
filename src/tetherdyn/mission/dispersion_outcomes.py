"""What the dispersion engines return per sample (:class:`Outcomes`) and the statistics
reported from it: Wilson score intervals of the probabilities and order-statistic
percentiles.

The inputs side (the error model, the draws and the perturbed samples) is
:mod:`.dispersion_sampling`; the engines are :mod:`.dispersion_planar` and
:mod:`.dispersion_spatial`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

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
