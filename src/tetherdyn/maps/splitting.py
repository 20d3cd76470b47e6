"""The fast pass's splitting methods: drift and kick coefficients of fourth-order
compositions for the reel-in equations split into an exact drift (reel-in) and an exact kick
(gravity gradient), see :mod:`tetherdyn.maps.kernels`.

The production method is Blanes & Moan's SRKN_6^b (:data:`DRIFT`, :data:`KICK`); Suzuki's
five-stage composition is kept as a reference method.
"""

from __future__ import annotations

import numpy as np


def suzuki4() -> tuple[np.ndarray, np.ndarray]:
    """Drift and kick coefficients of the merged ABA Suzuki composition (order 4).

    Kept as a reference method (tests compare the production method with it).

    Returns
    -------
    tuple of numpy.ndarray
        ``(drift, kick)`` with ``len(drift) == len(kick) + 1``, both summing to 1.

    Examples
    --------
    >>> drift, kick = suzuki4()
    >>> len(drift), round(float(drift.sum()), 12), round(float(kick.sum()), 12)
    (6, 1.0, 1.0)
    """
    w = 1.0 / (4.0 - 4.0 ** (1.0 / 3.0))
    strang = np.array([w, w, 1.0 - 4.0 * w, w, w])
    drift = np.empty(strang.size + 1)
    drift[0] = 0.5 * strang[0]
    drift[1:-1] = 0.5 * (strang[:-1] + strang[1:])
    drift[-1] = 0.5 * strang[-1]
    return drift, strang.copy()


def blanes_moan_srkn6b() -> tuple[np.ndarray, np.ndarray]:
    """Drift and kick coefficients of Blanes & Moan's SRKN_6^b (order 4, 6 stages).

    S. Blanes, P.C. Moan, J. Comput. Appl. Math. 142 (2002) 313-330, table 3: the
    symmetric BAB composition kick b1, drift a1, kick b2, ..., drift a1, kick b1 with

        a = (0.245298957184271, 0.604872665711080, 1/2 - a1 - a2)
        b = (0.0829844064174052, 0.396309801498368, -0.0390563049223486,
             1 - 2 (b1 + b2 + b3))

    It is a Runge-Kutta-Nystrom method: it assumes [B, [B, [B, A]]] = 0, which holds here
    because the drift is affine in (x1, u) and the kick depends on x1 only. Its error
    constant is far smaller than Suzuki's: measured on the R = 10 map, step 0.2 gives the
    energy error of Suzuki's at step 0.05 with 35 instead of 100 kicks per unit tau.

    Returns
    -------
    tuple of numpy.ndarray
        ``(drift, kick)`` for :func:`tetherdyn.maps.kernels.fast_row`: the drift gets a
        zero first and last entry, so the drift has 8 entries and the kick 7; each sums
        to 1.

    Examples
    --------
    >>> drift, kick = blanes_moan_srkn6b()
    >>> len(drift), len(kick), round(float(drift.sum()), 12), round(float(kick.sum()), 12)
    (8, 7, 1.0, 1.0)
    """
    a1, a2 = 0.245298957184271, 0.604872665711080
    a3 = 0.5 - a1 - a2
    b1, b2, b3 = 0.0829844064174052, 0.396309801498368, -0.0390563049223486
    b4 = 1.0 - 2.0 * (b1 + b2 + b3)
    drift = np.array([0.0, a1, a2, a3, a3, a2, a1, 0.0])
    kick = np.array([b1, b2, b3, b4, b3, b2, b1])
    return drift, kick


DRIFT, KICK = blanes_moan_srkn6b()
