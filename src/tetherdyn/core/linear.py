"""Linear stability of a 2 x 2 system: its type from trace and determinant.

Both linearisations of the model have the Jacobian [[0, 1], [-det, tr]] of
x'' - tr x' + det x = 0: in the plane at an equilibrium (tr = 2 c~, det = 3 cos 2 x1*;
:mod:`tetherdyn.core.equilibria`) and out of it (tr = 2 c~, det = w^2;
:mod:`tetherdyn.core.spatial`). Their eigenvalues are tr/2 +- sqrt(tr^2/4 - det), and
their type (:func:`classify`) one of :data:`TYPES`, decided from tr, det and the
discriminant tr^2 - 4 det.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import checks as _checks

#: Relative tolerance of the focus/node decision: the discriminant tr^2 - 4 det counts as
#: zero (a repeated eigenvalue, a degenerate node) when |tr^2 - 4 det| <= this times
#: tr^2 + 4 |det|. Rounding at c~ = FOCUS_NODE_C leaves ~1e-14 relative (asin near 1 is
#: ill-conditioned), so 1e-12 absorbs it with margin, while one part in 1e9 of c~ away from
#: the root the discriminant is already ~1e-8 relative.
DEGENERATE_RTOL = 1e-12

#: The types :func:`classify` names.
TYPES = (
    "stable focus",
    "unstable focus",
    "stable node",
    "unstable node",
    "stable degenerate node",
    "unstable degenerate node",
    "saddle",
    "saddle-node",
    "center",
)


def classify(trace: float, determinant: float, *, tol: float = 0.0,
             rtol: float = DEGENERATE_RTOL) -> str:
    """Type of a planar linear equilibrium from its trace and determinant.

    With det > 0 and tr != 0 the discriminant tr^2 - 4 det decides: < 0 a focus (complex
    eigenvalues), > 0 a node (two distinct real ones), = 0 a *degenerate node* (one repeated
    real eigenvalue tr/2): "unstable degenerate node" for tr > 0, "stable degenerate node"
    for tr < 0. The lower equilibrium is one at c~ = +-FOCUS_NODE_C, the root of
    c~^4 + 16 c~^2 - 9 = 0 (unstable for retrieval, stable for deployment).

    Parameters
    ----------
    trace, determinant
        Of the Jacobian (nondimensional, 1/tau and 1/tau^2).
    tol
        Absolute tolerance under which trace, determinant or discriminant count as zero;
        exact (0) by default, since a reel rate of 1e-40 is still a reel-in.
    rtol
        Relative tolerance under which the discriminant counts as zero, against
        tr^2 + 4 |det| (:data:`DEGENERATE_RTOL`), so that rounding at the repeated root does
        not decide between focus and node.

    Returns
    -------
    str
        One of :data:`TYPES`.

    Examples
    --------
    >>> from tetherdyn.core.linear import classify
    >>> classify(0.6, 3.0), classify(0.0, -1.0)
    ('unstable focus', 'saddle')
    """
    tr = _checks.finite("trace", trace)
    det = _checks.finite("determinant", determinant)
    if abs(det) <= tol:
        return "saddle-node"
    if det < 0.0:
        return "saddle"
    if abs(tr) <= tol:
        return "center"
    disc = tr * tr - 4.0 * det
    if abs(disc) <= max(tol, rtol * (tr * tr + 4.0 * abs(det))):
        kind = "degenerate node"
    else:
        kind = "focus" if disc < 0.0 else "node"
    return ("stable " if tr < 0.0 else "unstable ") + kind


@dataclass(frozen=True, kw_only=True)
class Linearisation:
    """The Jacobian [[0, 1], [-det, tr]] of a linearisation, its eigenvalues and type.

    Parameters
    ----------
    jacobian : numpy.ndarray
        The 2 x 2 Jacobian (1/tau).
    eigenvalues : numpy.ndarray
        Its two eigenvalues (complex, 1/tau), the larger real part first.
    discriminant : float
        tr^2/4 - det (1/tau^2): < 0 means complex eigenvalues.
    trace, determinant : float
        Of the Jacobian (1/tau, 1/tau^2).
    type : str
        From trace and determinant with :func:`classify` (one of :data:`TYPES`).

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.core.linear import Linearisation
    >>> lin = Linearisation.of(np.array([[0.0, 1.0], [-3.0, 0.6]]), 0.6, 3.0)
    >>> lin.type, lin.eigenvalues.round(6).tolist()
    ('unstable focus', [(0.3+1.705872j), (0.3-1.705872j)])
    """

    jacobian: np.ndarray
    eigenvalues: np.ndarray
    discriminant: float
    trace: float
    determinant: float
    type: str

    @classmethod
    def of(cls, jacobian: np.ndarray, trace: float, determinant: float,
           **fields: Any) -> Any:
        """The linearisation (of this class, with its own ``fields``) with this Jacobian,
        trace and determinant: eigenvalues tr/2 +- sqrt(tr^2/4 - det), type :func:`classify`.

        The trace and determinant are given rather than read from ``jacobian`` so that an
        exact value (0 at the saddle-node) replaces a rounded one.
        """
        half = 0.5 * trace
        disc = half * half - determinant
        root = np.sqrt(complex(disc))
        return cls(jacobian=jacobian, eigenvalues=np.array([half + root, half - root]),
                   discriminant=disc, trace=trace, determinant=determinant,
                   type=classify(trace, determinant), **fields)
