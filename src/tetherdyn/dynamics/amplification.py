"""The out-of-plane amplification of a retrieval: a small start out of the orbital plane,
on the lower equilibrium, measured after the reel-in over a (c~, R) grid (figures; the
linearisation predicts an envelope growth exp(c~ tau_r) = R, model notes section 9).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks

from .spatial import simulate_spatial

#: Start of the amplification study: 1 deg out of plane (small: the linear regime).
AMPLIFICATION_PHI0 = math.radians(1.0)
#: Hold over which the amplitude is measured: pi, about one out-of-plane period
#: 2 pi / sqrt(1 + 3 cos^2 theta) (between pi and 1.3 pi during the in-plane libration).
AMPLIFICATION_HOLD = math.pi


@dataclass
class Amplification:
    """Out-of-plane amplification over a (c~, R) grid: starts at rest on the lower
    equilibrium (theta0 = x1*(c~)) with phi0 out of plane, phi'0 = 0.

    Parameters
    ----------
    c, ratio
        The grid's reel rates c~ and length ratios R (nondimensional).
    phi0
        The start out of plane, rad.
    hold
        The hold over which the amplitude is measured (nondimensional).
    factor, state, linear
        See the fields.

    Examples
    --------
    >>> a = amplification([0.2], [5.0])
    >>> a.factor.shape, str(a.state[0, 0]), round(float(a.factor[0, 0]), 1)
    ((1, 1), 'oscillating', 5.0)
    """

    c: np.ndarray
    """Reel rates c~ (nondimensional)."""
    ratio: np.ndarray
    """Length ratios R = L_i / L_f."""
    phi0: float
    """Start out of plane, rad."""
    hold: float
    """Hold after the reel-in over which max |phi| is taken (nondimensional)."""
    factor: np.ndarray
    """out_of_plane_amplitude / phi0, shape (c, ratio); NaN where the run spins."""
    state: np.ndarray
    """The 3-D verdict of each run (str array)."""
    linear: np.ndarray
    """The linearisation's envelope growth exp(c~ tau_r) = R, shape (c, ratio)."""

    def __repr__(self) -> str:
        """The largest growth found and the grid; no arrays."""
        from tetherdyn.files.reprs import dataclass_repr

        finite = np.asarray(self.factor, float)[np.isfinite(self.factor)]
        head = (f"growth up to {float(finite.max()):.4g}x" if finite.size
                else "every run spins")
        return dataclass_repr(self, head, {"phi0": "rad"}, first=("phi0", "hold"))


def amplification(c_values: Any, ratios: Any, *, phi0: float = AMPLIFICATION_PHI0,
                  hold: float = AMPLIFICATION_HOLD, law: str = "exponential") -> Amplification:
    """Measure the amplification of a small out-of-plane start over the reel-in.

    Each run starts at rest on the lower equilibrium x1* = asin(4 c~/3)/2 of its c~
    (0 < c~ < 3/4), phi0 out of plane, and reels in to R (> 1); the factor is the
    out-of-plane amplitude over the following ``hold`` (max |phi|) divided by phi0.

    Parameters
    ----------
    c_values
        Reel rates c~ in (0, 3/4) (nondimensional).
    ratios
        Length ratios R > 1.
    phi0
        Start out of plane, rad (small: the linear regime; default 1 deg).
    hold
        Hold after the reel-in, nondimensional (default pi, about one out-of-plane period).
    law
        "exponential" or "uniform".

    Returns
    -------
    Amplification
        Factors of shape (c, ratio), NaN where the run spins, beside the linear envelope R.

    Examples
    --------
    A 10:1 retrieval amplifies 1 deg out of plane about tenfold, as the envelope R says:

    >>> a = amplification([0.2], [10.0])
    >>> round(float(a.factor[0, 0]), 1), float(a.linear[0, 0])
    (9.9, 10.0)
    """
    cs = _checks.finite_array("c", c_values)
    rs = _checks.finite_array("ratios", ratios)
    if np.any(cs <= 0.0) or np.any(cs >= 0.75):
        raise ValueError("c must be in (0, 3/4): the lower equilibrium exists there")
    if np.any(rs <= 1.0):
        raise ValueError("ratios must be > 1 (retrievals)")
    phi0 = _checks.positive("phi0 (rad)", phi0)
    factor = np.full((cs.size, rs.size), np.nan)
    state = np.empty((cs.size, rs.size), dtype=object)
    for i, c in enumerate(cs):
        x1 = 0.5 * math.asin(4.0 * float(c) / 3.0)
        for j, r in enumerate(rs):
            res = simulate_spatial(float(c), float(r), x1, 0.0, phi0, 0.0, hold=hold,
                                   law=law, samples_per_unit=2.0)
            state[i, j] = res.state
            if res.state != "spinning":
                factor[i, j] = res.out_of_plane_amplitude / phi0
    return Amplification(c=cs, ratio=rs, phi0=phi0, hold=hold, factor=factor,
                         state=state.astype(str), linear=np.broadcast_to(rs, factor.shape))
