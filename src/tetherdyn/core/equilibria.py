"""Equilibria of the reel-in equations (exponential law), their linearisation and true type.

Note sections III-IV, corrected as on the docs' Theory page (``docs/theory.md``, "Equilibria"):

- equilibria have x2 = 0 and sin 2 x1 = 4 c~ / 3, so they exist only for |c~| <= 3/4 (the
  note's eq. 19 prints strict inequalities; at |c~| = 3/4 the two branches merge at
  x1 = +-pi/4 in a saddle-node);
- Jacobian [[0, 1], [-3 cos 2 x1, 2 c~]] (note eq. 22), eigenvalues
  c~ +- sqrt(c~^2 - 3 cos 2 x1) (eq. 23), trace 2 c~, determinant 3 cos 2 x1;
- the note calls the upper equilibrium a "node"; its determinant is negative for every c~,
  so it is a saddle. The note's names survive as labels ("spiral" for the lower, "nodal"
  for the upper) beside the true type, which is computed from trace and determinant;
- the lower equilibrium of a retrieval is an "unstable focus" for c~ < FOCUS_NODE_C, an
  "unstable degenerate node" (repeated eigenvalue c~) at c~ = FOCUS_NODE_C and an
  "unstable node" above; deployment mirrors it ("stable ..." at c~ = -FOCUS_NODE_C). The
  discriminant is compared with zero to a relative tolerance (:data:`DEGENERATE_RTOL`).

The type's classification and the linearisation's fields are shared with the out-of-plane
linearisation at the same equilibria (:mod:`tetherdyn.core.linear`,
:mod:`tetherdyn.core.spatial`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from tetherdyn._lazy import moved_names

from . import checks as _checks
from .linear import Linearisation
from .spatial import OutOfPlane, out_of_plane

__all__ = [
    "EIGENVALUE_ENCODING", "EXISTENCE_LIMIT", "FOCUS_NODE_C", "LABELS", "REPORT_UNITS", "Branches",
    "Equilibria", "Equilibrium", "branches", "discriminant", "equilibria", "jacobian",
    "omega_nullcline", "report", "theta_nullcline"
]

#: Names this module used to re-export, each with the module that defines it: they
#: still import from here, with a DeprecationWarning, until 0.2.
MOVED = dict.fromkeys(("DEGENERATE_RTOL", "TYPES", "classify"), "tetherdyn.core.linear")
__getattr__ = moved_names(__name__, MOVED)

#: |c~| at which the equilibria merge and vanish.
EXISTENCE_LIMIT = 0.75
#: c~ above which the lower equilibrium is a node rather than a focus: the positive root of
#: c~^4 + 16 c~^2 - 9 = 0, i.e. sqrt(sqrt(73) - 8) = 0.73764...
FOCUS_NODE_C = math.sqrt(math.sqrt(73.0) - 8.0)
#: The note's names of the branches (:attr:`Equilibrium.label`).
LABELS = {"lower": "spiral", "upper": "nodal", "merged": "spiral/nodal"}


@dataclass(frozen=True, kw_only=True)
class Equilibrium(Linearisation):
    """One equilibrium (theta, 0) of the reel-in equations and its linear stability: the
    fields of :class:`~tetherdyn.core.linear.Linearisation` (discriminant c~^2 - 3 cos 2 x1;
    type the true one), where it is and the out-of-plane motion there.

    Examples
    --------
    >>> from tetherdyn.core.equilibria import equilibria
    >>> lower = equilibria(0.3)[0]
    >>> lower.branch, lower.type
    ('lower', 'unstable focus')
    """

    branch: str
    """"lower", "upper", or "merged" (at |c~| = 3/4, where the two coincide)."""
    theta: float
    """x1 at the equilibrium, rad, in [-pi/2, pi/2]."""
    c: float
    """Nondimensional reel rate c~."""
    out_of_plane: OutOfPlane | None = None
    """The linearised out-of-plane (phi) motion here (:func:`out_of_plane`)."""

    @property
    def label(self) -> str:
        """The note's name for this branch ("spiral" lower, "nodal" upper).

        Returns
        -------
        str
            "spiral", "nodal" or the merged branch's name.

        Examples
        --------
        >>> from tetherdyn.core.equilibria import equilibria
        >>> [e.label for e in equilibria(0.3)]
        ['spiral', 'nodal']
        """
        return LABELS[self.branch]

    def _shown(self) -> list[tuple[str, str]]:
        from tetherdyn.files.reprs import number as n

        ev = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" for z in np.asarray(self.eigenvalues))
        rows = [("theta", n(float(self.theta), "rad")), ("c~", n(float(self.c))),
                ("eigenvalues", ev), ("discriminant", n(float(self.discriminant)))]
        if self.out_of_plane is not None:
            rows.append(("out_of_plane", str(self.out_of_plane.type)))
        return rows

    def __repr__(self) -> str:
        """The branch and the true type first, as the README writes it; no Jacobian.

        >>> from tetherdyn.core.equilibria import equilibria
        >>> equilibria(0.3)[0]  # doctest: +ELLIPSIS
        Equilibrium(lower, unstable focus, theta=0.2058 rad, c~=0.3, eigenvalues=0.3+1.631j, ...)
        """
        from tetherdyn.files.reprs import plain

        return plain("Equilibrium", f"{self.branch}, {self.type}", self._shown())

    def _repr_html_(self) -> str:
        """A notebook's view: the branch and its true type first, then where it is and its
        eigenvalues (per unit tau)."""
        from tetherdyn.files.reprs import card

        return card(f"Equilibrium ({self.branch}; the note's \u201c{self.label}\u201d)",
                    self.type, None, self._shown())


class Equilibria(list):  # a list, as equilibria() always returned
    """The equilibria at one c~, the lower first: a list of :class:`Equilibrium` (what
    :func:`equilibria` returns) with a notebook view, the types first.

    Examples
    --------
    >>> eq = equilibria(0.3)
    >>> eq.c, [e.branch for e in eq], isinstance(eq, list), equilibria(0.8) == []
    (0.3, ['lower', 'upper'], True, True)
    >>> eq._repr_html_().index("lower: unstable focus") < eq._repr_html_().index("<table")
    True
    """

    def __init__(self, items: Any = (), c: float = math.nan) -> None:
        super().__init__(items)
        self.c = c

    def _repr_html_(self) -> str:
        """A notebook's view: each branch's true type first, then where each one is."""
        from tetherdyn.files.reprs import card
        from tetherdyn.files.reprs import number as n

        decision = "; ".join(f"{e.branch}: {e.type}" for e in self) or \
            "no equilibrium (|c~| > 3/4)"
        rows = [(f"{e.branch} (the note's \u201c{e.label}\u201d)",
                 f"theta = {n(float(e.theta), 'rad')}, discriminant "
                 f"{n(float(e.discriminant))}") for e in self]
        return card(f"Equilibria at c~ = {n(float(self.c))}", decision, None, rows)


def jacobian(theta: float, c: float) -> np.ndarray:
    """Jacobian of (x1', x2') at (theta, 0) for the exponential law (note eq. 22).

    Parameters
    ----------
    theta : float
        Equilibrium angle x1, rad.
    c : float
        Nondimensional reel rate c~.

    Returns
    -------
    numpy.ndarray
        The 2 x 2 Jacobian [[0, 1], [-3 cos 2 x1, 2 c~]] (1/tau).

    Examples
    --------
    >>> from tetherdyn.core.equilibria import jacobian
    >>> jacobian(0.0, 0.3).round(6).tolist()
    [[0.0, 1.0], [-3.0, 0.6]]
    """
    return np.array([[0.0, 1.0], [-3.0 * math.cos(2.0 * theta), 2.0 * c]])


def _describe(branch: str, theta: float, c: float) -> Equilibrium:
    # at the merger cos(2 x1) = cos(pi/2) = 0 exactly; floating point gives ~1e-16
    det = 0.0 if branch == "merged" else 3.0 * math.cos(2.0 * theta)
    return Equilibrium.of(jacobian(theta, c), 2.0 * c, det, branch=branch, theta=theta, c=c,
                          out_of_plane=out_of_plane(theta, c))


def equilibria(c: float) -> Equilibria:
    """All equilibria on x1 in [-pi/2, pi/2] for nondimensional reel rate ``c`` (c~).

    Returns the lower and the upper equilibrium for |c~| < 3/4, one merged saddle-node at
    |c~| = 3/4 and an empty list for |c~| > 3/4 (no equilibria: a valid answer).

    For c~ >= 0 the lower one is x1 = asin(4 c~/3)/2 in [0, pi/4) and the upper one
    pi/2 - x1; for c~ < 0 (deployment) both mirror to negative angles.


    Parameters
    ----------
    c : float
        Nondimensional reel rate c~ (> 0 retrieval, < 0 deployment).

    Returns
    -------
    Equilibria
        A list of zero, one or two :class:`Equilibrium`, the lower first.

    Examples
    --------
    >>> import tetherdyn as td
    >>> [(e.branch, round(e.theta, 6), e.type) for e in td.equilibria(0.3)]
    [('lower', 0.205758, 'unstable focus'), ('upper', 1.365038, 'saddle')]
    >>> td.equilibria(0.8)  # |c~| > 3/4: none
    []
    """
    c = _checks.finite("c (nondimensional reel rate c~)", c)
    s = 4.0 * c / 3.0
    if abs(s) > 1.0:
        return Equilibria([], c)
    lower = 0.5 * math.asin(s)
    if abs(s) == 1.0:
        return Equilibria([_describe("merged", lower, c)], c)
    upper = math.copysign(math.pi / 2.0, c if c != 0.0 else 1.0) - lower
    return Equilibria([_describe("lower", lower, c), _describe("upper", upper, c)], c)


def discriminant(theta: ArrayLike, c: ArrayLike) -> np.ndarray:
    """c~^2 - 3 cos 2 x1 (note eq. 23's radicand), vectorised.

    Parameters
    ----------
    theta, c : array_like
        The equilibrium angle x1 (rad) and the reel rate c~, broadcast together.

    Returns
    -------
    numpy.ndarray
        c~^2 - 3 cos 2 x1 (1/tau^2): < 0 means complex eigenvalues.

    Examples
    --------
    >>> from tetherdyn.core.equilibria import discriminant
    >>> discriminant([0.0], 0.3).round(6).tolist()
    [-2.91]
    """
    return np.asarray(c, dtype=float) ** 2 - 3.0 * np.cos(2.0 * np.asarray(theta, dtype=float))


def theta_nullcline(theta: ArrayLike) -> np.ndarray:
    """The x1' = 0 nullcline: x2 = 0 for every x1.

    Parameters
    ----------
    theta : array_like
        Angles x1, rad.

    Returns
    -------
    numpy.ndarray
        Zeros of the shape of ``theta`` (x2, nondimensional).

    Examples
    --------
    >>> from tetherdyn.core.equilibria import theta_nullcline
    >>> theta_nullcline([0.1, 0.2]).tolist()
    [0.0, 0.0]
    """
    return np.zeros_like(np.asarray(theta, dtype=float))


def omega_nullcline(theta: ArrayLike, c: float) -> np.ndarray:
    """The x2' = 0 nullcline: x2 = (3 / (4 c~)) sin 2 x1 - 1 (exponential law, c~ != 0).

    At c~ = 0 this nullcline degenerates into the vertical lines x1 = k pi / 2, which are
    not a function of x1; a clear ``ValueError`` says so.

    Parameters
    ----------
    theta : array_like
        Angles x1, rad.
    c : float
        Nondimensional reel rate c~ (nonzero).

    Returns
    -------
    numpy.ndarray
        x2 on the nullcline (nondimensional).

    Examples
    --------
    >>> from tetherdyn.core.equilibria import omega_nullcline
    >>> omega_nullcline([0.3], 0.3).round(6).tolist()
    [0.411606]
    """
    c = _checks.finite("c (nondimensional reel rate c~)", c)
    if c == 0.0:
        raise ValueError(
            "at c~ = 0 the x2' = 0 nullcline is the set of vertical lines x1 = k*pi/2, "
            "not a curve x2(x1); use c~ != 0"
        )
    return 0.75 / c * np.sin(2.0 * np.asarray(theta, dtype=float)) - 1.0


@dataclass(frozen=True)
class Branches:
    """Both equilibrium branches sampled over an array of c~ (NaN where none exists).

    Parameters
    ----------
    c : numpy.ndarray
        The c~ samples.
    theta : dict of str to numpy.ndarray
        x1 of each branch, rad.
    type : dict of str to list of str
        The true type of each branch at each c~.
    discriminant : dict of str to numpy.ndarray
        c~^2 - 3 cos 2 x1 on each branch.
    eigenvalues : dict of str to numpy.ndarray
        (n, 2) complex eigenvalues on each branch (1/tau).

    Examples
    --------
    >>> from tetherdyn.core.equilibria import branches
    >>> b = branches([0.1, 0.8])
    >>> b.theta["lower"].round(6).tolist(), b.type["lower"]
    ([0.066866, nan], ['unstable focus', ''])
    """

    c: np.ndarray
    theta: dict[str, np.ndarray]
    """"lower"/"upper" -> x1 at each c~."""
    type: dict[str, list[str]]
    """"lower"/"upper" -> true type at each c~ ("" where none)."""
    discriminant: dict[str, np.ndarray]
    eigenvalues: dict[str, np.ndarray]
    """"lower"/"upper" -> complex array (n, 2)."""

    def __repr__(self) -> str:
        """The c~ span and the types met on each branch; no arrays.

        >>> branches([0.0, 0.3, 0.8])
        Branches(3 values of c~ from 0 to 0.8, lower=center / unstable focus, upper=saddle)
        """
        from tetherdyn.files.reprs import number as n
        from tetherdyn.files.reprs import plain

        c = np.asarray(self.c, float)
        head = (f"{c.size} values of c~ from {n(float(c.min()))} to {n(float(c.max()))}"
                if c.size else "no c~")
        types = [(b, " / ".join(dict.fromkeys(t for t in self.type.get(b, []) if t)) or "none")
                 for b in ("lower", "upper")]
        return plain("Branches", head, types)


def branches(c_values: ArrayLike) -> Branches:
    """Sample both branches of :func:`equilibria` over ``c_values`` (for bifurcation plots).

    Parameters
    ----------
    c_values : array_like
        Nondimensional reel rates c~.

    Returns
    -------
    Branches
        Both branches at every c~ (NaN and "" where a branch does not exist).

    Examples
    --------
    >>> from tetherdyn.core.equilibria import branches
    >>> branches([0.3]).type["upper"]
    ['saddle']
    """
    cs = _checks.finite_array("c", c_values)
    theta = {b: np.full(cs.size, np.nan) for b in ("lower", "upper")}
    disc = {b: np.full(cs.size, np.nan) for b in ("lower", "upper")}
    eig = {b: np.full((cs.size, 2), np.nan, dtype=complex) for b in ("lower", "upper")}
    kind: dict[str, list[str]] = {b: [""] * cs.size for b in ("lower", "upper")}
    for i, c in enumerate(cs):
        for e in equilibria(float(c)):
            for b in (("lower", "upper") if e.branch == "merged" else (e.branch,)):
                theta[b][i], disc[b][i], eig[b][i] = e.theta, e.discriminant, e.eigenvalues
                kind[b][i] = e.type
    return Branches(c=cs, theta=theta, type=kind, discriminant=disc, eigenvalues=eig)


#: Units of the fields of :func:`report` (pint unit strings; dotted keys, list items without
#: an index). Eigenvalues and growth rates are per unit tau = Omega t, so pure numbers.
REPORT_UNITS: dict[str, str] = {
    "c": "1", "c_tilde": "1", "ratio": "1",
    "equilibria.theta": "rad", "equilibria.theta_deg": "deg",
    "equilibria.eigenvalues": "1", "equilibria.discriminant": "1",
    "equilibria.trace": "1", "equilibria.determinant": "1",
    "equilibria.out_of_plane.frequency": "1", "equilibria.out_of_plane.eigenvalues": "1",
    "equilibria.out_of_plane.discriminant": "1", "equilibria.out_of_plane.trace": "1",
    "equilibria.out_of_plane.determinant": "1", "equilibria.out_of_plane.growth_rate": "1",
    "equilibria.out_of_plane.growth": "1",
}
#: How :func:`report` encodes complex numbers.
EIGENVALUE_ENCODING = ("complex numbers as [real, imaginary] pairs, per unit tau = Omega t "
                       "(an eigenvalue z is exp(z tau) growth)")


def report(c: float, ratio: float | None = None) -> dict[str, Any]:
    """The equilibria at reel rate ``c`` as plain values (the ``equilibria`` command).

    Parameters
    ----------
    c
        Nondimensional reel rate c~ = c / Omega.
    ratio
        R = L_i / L_f: if given, each out-of-plane entry also has ``growth`` over the reel-in.

    Returns
    -------
    dict
        ``c`` (and ``c_tilde``, the same), ``exists``, ``ratio`` if given, and
        ``equilibria``: one dict per branch (units: :data:`REPORT_UNITS`; eigenvalues as
        :data:`EIGENVALUE_ENCODING`).
    """
    if ratio is not None:
        _checks.reel_in(c, ratio)
    eqs = equilibria(c)

    def pairs(values: Any) -> list[list[float]]:
        return [[float(z.real), float(z.imag)] for z in values]

    def oop(e: Equilibrium) -> dict[str, Any]:
        o = e.out_of_plane
        d = {"frequency": o.frequency, "eigenvalues": pairs(o.eigenvalues),
             "discriminant": o.discriminant, "trace": o.trace, "determinant": o.determinant,
             "type": o.type, "growth_rate": o.growth_rate}
        if ratio is not None:
            d["growth"] = o.growth(ratio)
        return d

    items = [{"branch": e.branch, "theta": e.theta, "theta_deg": math.degrees(e.theta),
              "eigenvalues": pairs(e.eigenvalues), "discriminant": e.discriminant,
              "trace": e.trace, "determinant": e.determinant, "type": e.type,
              "label": e.label, "out_of_plane": oop(e)} for e in eqs]
    out: dict[str, Any] = {"c": c, "c_tilde": c, "exists": bool(eqs), "equilibria": items}
    if ratio is not None:
        out["ratio"] = ratio
    return out
