"""The 3-D sweep's inputs and schema: the validated sweep (:class:`Sweep3D`), its variables,
CF attributes, fills and counts, and the ``--phi0`` angles of the command line.

A 3-D sweep (:mod:`tetherdyn.maps.spatial_sweep`) is the planar sweep of its (R, omega0)
pairs and the phi0 values; a scalar is an attr, an array a dimension.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core.angles import parse_angle
from tetherdyn.core.sweep_text import sweep_values

from .inputs import make_sweep
from .schema import DTYPE, FILL, VAR_ATTRS, VARIABLES
from .spatial_inputs import (
    STATE_FLAGS_3D,
    STATE_MEANINGS_3D,
    check_common,
    check_off_normal,
    check_phi0,
    work_3d,
)
from .spec import DEFAULT_MARGIN, DEFAULT_STEP

#: The variables of a 3-D sweep: the planar sweep's, and phi at the end of the reel-in.
VARIABLES_3D = (*VARIABLES, "phi_end")
#: Their CF attributes: the planar sweep's, with E3 for the energy, the four 3-D state
#: codes, and phi_end.
VAR_ATTRS_3D: dict[str, dict[str, Any]] = {
    **VAR_ATTRS,
    "energy": {"long_name": "Jacobi integral E3 at the end of the reel-in (for cells that "
                            "stopped early as certainly spinning: E3 at the stop)",
               "units": "1"},
    "state": {"long_name": "state after the reel-in (3-D)", "flag_values": STATE_FLAGS_3D,
              "flag_meanings": STATE_MEANINGS_3D},
    "phi_end": {"long_name": "phi at the end of the reel-in", "units": "rad"},
}
#: CF attributes of the phi0 coordinate and of its companion in degrees (as the
#: theta0-phi0 map's, :func:`tetherdyn.maps.spatial_phi.phi_map`).
PHI0_ATTRS = {"long_name": "initial angle out of the orbital plane (positive toward the "
                           "orbit normal)", "units": "rad"}
PHI0_DEG_ATTRS = {"long_name": "initial angle out of the orbital plane", "units": "degree"}
DTYPE_3D = {**DTYPE, "phi_end": np.float64}
FILL_3D = {**FILL, "phi_end": np.nan}
#: Counts recorded per slice: evaluations are right-hand-side or kick evaluations.
COUNTS = ("refined", "rechecked", "changed", "evaluations")

ProgressFn = Callable[[int, int], None]


@dataclass(frozen=True)
class Sweep3D:
    """A validated 3-D sweep: the planar sweep of its (R, omega0) pairs and the phi0 values."""

    planar: Any  # tetherdyn.maps.engines.SweepSpec
    phis: np.ndarray
    phi_dim: bool
    phi_rate0: float
    hold: float

    @property
    def lead_dims(self) -> tuple[str, ...]:
        return (*self.planar.lead_dims, *(("phi0",) * self.phi_dim))

    @property
    def lead_shape(self) -> tuple[int, ...]:
        return (*self.planar.lead_shape, *((self.phis.size,) * self.phi_dim))

    @property
    def dims(self) -> tuple[str, ...]:
        return (*self.lead_dims, "c", "theta0")

    @property
    def shape(self) -> tuple[int, ...]:
        return (*self.lead_shape, *self.planar.base.shape)

    def slices(self) -> Iterator[tuple[tuple[int, ...], float, float, float]]:
        """(lead index, R, omega0, phi0) of every slice, in C order of the lead dims."""
        n_planar = len(self.planar.lead_shape)
        for lead in np.ndindex(*self.lead_shape):
            spec = self.planar.spec(lead[:n_planar])
            phi = float(self.phis[lead[-1]] if self.phi_dim else self.phis[0])
            yield tuple(int(i) for i in lead), spec.ratio, spec.omega0, phi

    def in_plane(self, phi0: float) -> bool:
        return phi0 == 0.0 and self.phi_rate0 == 0.0

    def params(self) -> dict[str, Any]:
        """Parameters for attrs and resume checks (swept values as lists)."""
        out = self.planar.params()
        out.update(phi0=[float(x) for x in self.phis] if self.phi_dim else float(self.phis[0]),
                   phi_rate0=self.phi_rate0, hold=self.hold)
        return out


def _phi_values(phi0: Any) -> tuple[np.ndarray, bool]:
    if np.ndim(phi0) == 0:
        return np.array([check_phi0(phi0)]), False
    if np.size(phi0) > limits.MAX_SWEEP_VALUES:
        raise ValueError(f"phi0 must have at most {limits.MAX_SWEEP_VALUES:,} values (one map "
                         f"each), got {np.size(phi0):,}")
    arr = _checks.finite_array("phi0", phi0)
    arr = np.array([check_phi0(p) for p in arr])
    if np.unique(arr).size != arr.size:
        raise ValueError(f"phi0 values must be distinct, got {list(arr)}")
    return arr, True


def make_sweep3d(theta0: Any, c: Any, ratio: Any, omega0: Any = 0.0, phi0: Any = 0.0, *,
                 phi_rate0: float = 0.0, law: str = "exponential", hold: float | None = None,
                 step: float = DEFAULT_STEP, margin: float = DEFAULT_MARGIN,
                 stop_ramp: float = 0.0, max_cells: int | None = None,
                 max_steps: float | None = limits.MAP_MAX_STEPS) -> Sweep3D:
    """Validate a 3-D sweep once, before any work.

    Parameters
    ----------
    theta0, c, ratio, omega0, phi0, phi_rate0, law, hold, step, margin, stop_ramp
        As :func:`sweep`.
    max_cells
        Most cells the sweep may have (None: the overall cap only).
    max_steps
        Cap on the estimated work in fast-pass cell-steps (None: no cap): the planar
        sweep's reel-in estimate (:func:`tetherdyn.maps.inputs.work_steps`) times the
        number of phi0 values, plus the whole hold of every cell of the slices out of the
        plane (:func:`tetherdyn.maps.spatial_inputs.work_3d`). The slices (one Zarr chunk,
        one task each) are capped as the planar sweep's chunks
        (:data:`tetherdyn.core.limits.MAX_CHUNKS`).

    Returns
    -------
    Sweep3D
        The validated sweep.

    Raises
    ------
    ValueError
        Saying which input is wrong and what is allowed.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep_spec import make_sweep3d
    >>> sw = make_sweep3d([0.1, 0.2], [0.3], [5.0, 10.0], phi0=[0.0, 0.1])
    >>> sw.dims, sw.shape
    (('ratio', 'phi0', 'c', 'theta0'), (2, 2, 1, 2))
    >>> make_sweep3d([0.1], [0.3], 10.0, phi0=[2.0])
    Traceback (most recent call last):
    ...
    ValueError: phi0 must be in [-pi/2, pi/2], got 2.0
    """
    phis, phi_dim = _phi_values(phi0)
    planar = make_sweep(theta0, c, ratio, omega0, law=law, criterion="energy", step=step,
                        margin=margin, stop_ramp=stop_ramp, max_steps=None)
    for r in planar.ratios:
        _, phi_rate0, _, hold_, _, _ = check_common(float(r), phi_rate0, 0.0, law, hold,
                                                    "fast", step, margin)
    check_off_normal(phis, phi_rate0)
    sw = Sweep3D(planar=planar, phis=phis, phi_dim=phi_dim, phi_rate0=phi_rate0, hold=hold_)
    cells = float(np.prod(np.array(sw.shape, dtype=float)))
    if max_cells is not None and cells > max_cells:
        raise ValueError(f"a 3-D sweep of {cells:.3g} cells does not fit in memory here (at "
                         f"most {max_cells:.3g}); write it to a .zarr store, which is "
                         "written slice by slice")
    if cells > limits.MAX_CELLS:
        raise ValueError(f"a 3-D sweep of {cells:.3g} cells is more than "
                         f"{limits.MAX_CELLS:.3g}")
    n_slices = float(np.prod(np.array(sw.lead_shape, dtype=float)))
    if n_slices > limits.MAX_CHUNKS:
        raise ValueError(f"a 3-D sweep of {n_slices:.3g} slices is more than "
                         f"{limits.MAX_CHUNKS:,} (each slice is one chunk and one task): "
                         "sweep fewer R, omega0 or phi0 values")
    max_steps = limits.check_cap("max_steps", max_steps)
    held = sum(not sw.in_plane(float(p)) for p in phis) * math.prod(planar.shape)
    limits.refuse(f"this 3-D sweep ({cells:.3g} cells)",
                  work_3d(planar, phis.size, held, hold_), max_steps, "fast-pass cell-steps")
    return sw



def parse_angles(name: str, text: str) -> Any:
    """Angles from the command line: ``A:B:N`` (N from A to B inclusive), ``a,b,c`` or one.

    Parameters
    ----------
    name
        The option, for messages.
    text
        Each angle in rad, or with a ``deg`` (or ``rad``) suffix, e.g. ``0:10deg:6``.

    Returns
    -------
    float or numpy.ndarray or list
        One angle (rad) or the values (rad).

    Raises
    ------
    ValueError
        For a malformed value or N not an integer from 1 to the sweep cap.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep_spec import parse_angles
    >>> [round(float(x), 6) for x in parse_angles("--phi0", "0:2deg:3")]
    [0.0, 0.017453, 0.034907]
    >>> parse_angles("--phi0", "0.1, 1deg")
    [0.1, 0.017453292519943295]
    """
    return sweep_values(name, text, parse_angle,
                        "an angle (a finite number in rad, or e.g. 12deg)")
