"""How a map classifies a cell: the criteria, as strategy objects in a table.

A criterion turns the fast pass's or the reference's end state of a cell into a state code
(:mod:`tetherdyn.maps.schema`), says whether it needs a hold after the reel-in, and which
cells its accuracy pass must recheck. The map code looks the criterion up in
:data:`CRITERIA` by name and never branches on the name.

- ``energy`` (exact, the default): oscillating when E < 3/2 at the end of the reel-in (model
  notes section 4), else spinning prograde or retrograde by the sign of theta'. Its classes
  are the sign of a smooth function of theta0, so their boundaries can be root-found.
- ``sign-change`` (the note's own test): oscillating when theta' changes sign during a hold
  after the reel-in (default 40, about 11 small-amplitude libration periods).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn.core.model import (
    OSCILLATING,
    SEPARATRIX_ENERGY,
    SPINNING_PROGRADE,
    SPINNING_RETROGRADE,
)


def _spin_direction(x2: Any) -> np.ndarray:
    return np.where(np.asarray(x2) > 0, SPINNING_PROGRADE, SPINNING_RETROGRADE)


def disagrees_with_energy(oscillating: Any, e: Any) -> np.ndarray:
    """Cells whose verdict (``oscillating``) is not the exact energy criterion's (E < 3/2):
    the doubt a criterion other than the energy one leaves to the accuracy pass, the one
    rule of the planar maps (:meth:`Criterion.disagrees`) and the 3-D ones (on their state
    codes).

    Parameters
    ----------
    oscillating : array_like of bool
        The cells' verdict: oscillating or not.
    e : array_like
        End energy E (1).

    Returns
    -------
    numpy.ndarray of bool

    Examples
    --------
    >>> disagrees_with_energy([True, True, False], [1.7, 1.2, 1.7]).tolist()
    [True, False, False]
    """
    return np.asarray(oscillating) != (np.asarray(e) < SEPARATRIX_ENERGY)


@dataclass(frozen=True)
class Criterion:
    """The energy criterion (the base class: a new criterion overrides :meth:`oscillating`).

    Parameters
    ----------
    name : str
        Its name in :data:`CRITERIA` and in the maps' attrs.
    needs_hold : bool
        Whether the kernels integrate a hold after the reel-in for it.
    smooth : bool
        Whether its classes are the signs of smooth functions of theta0 (E - 3/2 and
        theta'), so that :func:`tetherdyn.maps.boundary.boundaries` can root-find them;
        otherwise they are bisected with the reference integrator.

    Examples
    --------
    >>> import numpy as np
    >>> CRITERIA["energy"].classify(np.array([1.2, 2.0, 2.0]), np.array([0.1, 0.5, -0.5]),
    ...                             np.zeros(3, int)).tolist()
    [0, 1, 2]
    """

    name: str = "energy"
    needs_hold: bool = False
    smooth: bool = True

    def oscillating(self, e: Any, signs: Any) -> np.ndarray:
        """Which cells oscillate, from their end energy E (1) and the sign changes of
        theta' during the hold.

        Parameters
        ----------
        e, signs : array_like
            Pendulum energy at the end of the reel-in (1) and sign changes (count).

        Returns
        -------
        numpy.ndarray of bool

        Examples
        --------
        >>> CRITERIA["energy"].oscillating([1.4, 1.6], [0, 0]).tolist()
        [True, False]
        """
        return np.asarray(e) < SEPARATRIX_ENERGY

    def classify(self, e: Any, x2: Any, signs: Any) -> np.ndarray:
        """State codes (0 oscillating, 1/2 spinning pro/retrograde), int8.

        Parameters
        ----------
        e, x2, signs : array_like
            End energy E (1), end rate theta' (1) and sign changes of theta' (count).

        Returns
        -------
        numpy.ndarray of int8

        Examples
        --------
        >>> CRITERIA["sign-change"].classify([1.7], [0.4], [3]).tolist()
        [0]
        """
        return np.where(self.oscillating(e, signs), OSCILLATING,
                        _spin_direction(x2)).astype(np.int8)

    def disagrees(self, e: Any, signs: Any) -> np.ndarray:
        """Cells where this criterion and the exact energy one disagree (rechecked by the
        accuracy pass); none for the energy criterion itself.

        Parameters
        ----------
        e, signs : array_like
            End energy E (1) and sign changes of theta' (count).

        Returns
        -------
        numpy.ndarray of bool

        Examples
        --------
        >>> CRITERIA["sign-change"].disagrees([1.7, 1.2], [2, 2]).tolist()
        [True, False]
        """
        return disagrees_with_energy(self.oscillating(e, signs), e)


@dataclass(frozen=True)
class SignChange(Criterion):
    """The note's criterion: oscillating when theta' changes sign during the hold.

    Parameters
    ----------
    name, needs_hold, smooth
        As for :class:`Criterion`: "sign-change", True (it needs a hold), False (its classes
        are bisected with the reference).

    Examples
    --------
    >>> SignChange().oscillating([1.7, 1.2], [1, 0]).tolist()
    [True, False]
    """

    name: str = "sign-change"
    needs_hold: bool = True
    smooth: bool = False

    def oscillating(self, e: Any, signs: Any) -> np.ndarray:
        """Cells whose theta' changed sign at least once during the hold (see
        :meth:`Criterion.oscillating`)."""
        return np.asarray(signs) > 0


#: The criteria, by name.
CRITERIA: dict[str, Criterion] = {c.name: c for c in (Criterion(), SignChange())}
