"""The 3-D sweep's inputs, validated once (:func:`make_sweep3d`), and the ``--phi0`` angles
of the command line.

A 3-D sweep (:mod:`tetherdyn.maps.spatial_sweep`) is a :class:`~tetherdyn.maps.spec.SweepSpec`
of a :class:`~tetherdyn.maps.spec.SpatialSpec`: the planar sweep of its (R, omega0) pairs
and the phi0 values; a scalar is an attr, an array a dimension. Its variables and state
codes are :data:`tetherdyn.maps.schema.SPATIAL_SCHEMA`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import fields, replace
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core.angles import parse_angle
from tetherdyn.core.sweep_text import sweep_values

from .inputs import MIN_CHUNK_CELLS, default_chunks, make_sweep
from .spatial_inputs import (
    check_common,
    check_off_normal,
    check_phi0,
    work_3d,
)
from .spec import DEFAULT_MARGIN, DEFAULT_STEP, SpatialSpec, SweepSpec

#: Counts recorded per slice: evaluations are right-hand-side or kick evaluations.
COUNTS = ("refined", "rechecked", "changed", "evaluations")

ProgressFn = Callable[[int, int], None]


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


def make_sweep3d(theta0: Any, c: Any, ratio: Any, omega0: Any = 0.0, phi0: Any = 0.0, *,  # noqa: PLR0913 (documented entry point; options keyword-only)
                 phi_rate0: float = 0.0, law: str = "exponential",
                 criterion: str = "energy", hold: float | None = None,
                 step: float = DEFAULT_STEP, margin: float = DEFAULT_MARGIN,
                 stop_ramp: float = 0.0, chunks: tuple[int, int] | None = None,
                 max_cells: int | None = None,
                 max_steps: float | None = limits.MAP_MAX_STEPS) -> SweepSpec:
    """Validate a 3-D map or sweep once, before any work: a :class:`~.spec.SweepSpec`
    whose base is a :class:`~.spec.SpatialSpec`, phi0 its last lead dimension where swept.

    Parameters
    ----------
    theta0, c, ratio, omega0, phi0, phi_rate0, law, hold, step, margin, stop_ramp
        As :func:`tetherdyn.maps.spatial_sweep.sweep`.
    criterion
        "energy" (E3 and the passage in the hold, whose default is
        :data:`tetherdyn.core.spatial.DEFAULT_HOLD_3D`) or "sign-change" (theta' turns in
        the hold: the planar criterion's, with its default hold, in and out of the plane).
    chunks
        Storage chunk (rows, cols), the unit of resume and of a Dask task (default
        :func:`tetherdyn.maps.inputs.default_chunks`, with rows added up to
        :data:`~tetherdyn.maps.inputs.MIN_CHUNK_CELLS` cells: a small slice is one chunk).
    max_cells
        Most cells the sweep may have (None: the overall cap only).
    max_steps
        Cap on the estimated work in fast-pass cell-steps (None: no cap): the planar
        sweep's reel-in estimate (:func:`tetherdyn.maps.inputs.work_steps`) times the
        number of phi0 values, plus the whole hold of every cell of the slices out of the
        plane (:func:`tetherdyn.maps.spatial_inputs.work_3d`).

    Returns
    -------
    SweepSpec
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
    try:
        zero = bool(np.any(np.asarray(c, dtype=float) == 0.0))
    except (TypeError, ValueError):
        zero = False  # not numbers: make_sweep says what is wrong
    if zero:
        raise ValueError("a map needs a reel-in: every c~ nonzero")
    if chunks is None:  # the planar default, but never chunks of fewer than MIN_CHUNK_CELLS
        n_c, n_th = np.size(c), np.size(theta0)
        rows, cols = default_chunks(n_c, n_th)
        chunks = (max(rows, min(n_c, math.ceil(MIN_CHUNK_CELLS / cols))), cols)
    turns = criterion == "sign-change"
    planar = make_sweep(theta0, c, ratio, omega0, law=law, criterion=criterion,
                        hold=hold if turns else None, step=step, margin=margin,
                        stop_ramp=stop_ramp, chunks=chunks, max_steps=None)
    for r in planar.ratios:
        _, phi_rate0, _, hold_, _, _ = check_common(float(r), phi_rate0, 0.0, law, hold,
                                                    "fast", step, margin)
    if turns:  # one hold in and out of the plane: the planar criterion's (validated there)
        hold_ = planar.base.hold
    check_off_normal(phis, phi_rate0)
    b = planar.base
    base = SpatialSpec(**{f.name: getattr(b, f.name) for f in fields(b)} | {
        "hold": float(hold_), "phi0": float(phis[0]), "phi_rate0": float(phi_rate0)})
    sw = replace(planar, base=base, phis=phis, phi_dim=phi_dim)
    cells = float(np.prod(np.array(sw.shape, dtype=float)))
    if max_cells is not None and cells > max_cells:
        raise ValueError(f"a 3-D sweep of {cells:.3g} cells does not fit in memory here (at "
                         f"most {max_cells:.3g}); write it to a .zarr store, which is "
                         "written chunk by chunk")
    if cells > limits.MAX_CELLS:
        raise ValueError(f"a 3-D sweep of {cells:.3g} cells is more than "
                         f"{limits.MAX_CELLS:.3g}")
    n_slices = float(np.prod(np.array(sw.lead_shape, dtype=float)))
    if n_slices > limits.MAX_CHUNKS:
        raise ValueError(f"a 3-D sweep of {n_slices:.3g} slices is more than "
                         f"{limits.MAX_CHUNKS:,} (each slice is at least one chunk and one "
                         "task): sweep fewer R, omega0 or phi0 values")
    if sw.n_chunks > limits.MAX_CHUNKS:
        raise ValueError(f"a 3-D sweep of {sw.n_chunks:,} chunks is more than "
                         f"{limits.MAX_CHUNKS:,}: use larger --chunks")
    max_steps = limits.check_cap("max_steps", max_steps)
    held = (phis.size if turns else sum(not (float(p) == 0.0 and phi_rate0 == 0.0)
                                         for p in phis)) * math.prod(planar.shape)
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
