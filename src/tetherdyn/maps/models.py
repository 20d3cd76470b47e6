"""The models a map engine runs: each a short contract, everything else shared.

A model (planar, spatial) provides four things, and the engine does the rest:

1. **its variables and state codes**: a :class:`~tetherdyn.maps.schema.Schema` (what the
   Dataset holds, in checksum order, with dtypes, fills, CF attributes and state names),
   the :attr:`~tetherdyn.maps.spec.MapSpec.schema` of its spec;
2. **its block**: ``compute_block(spec, rows, cols) -> Block``, the fast kernel and its
   accuracy pass on a few c~ rows with one halo column each side (so the result does not
   depend on the chunking);
3. **its reference**: ``classify_cell(spec, c, theta0) -> int``, one cell's state by the
   adaptive DOP853 reference (the boundaries bisect with it);
4. **its capabilities**: a :class:`~tetherdyn.maps.schema.Capabilities`, the options it
   takes.

Shared by every model: the specs and their validation, the chunking, the local and Dask
engines (:mod:`tetherdyn.maps.engines`), the sinks and the checksummed, resumable Zarr
store (:mod:`tetherdyn.maps.sinks`, :mod:`tetherdyn.maps.store`), the output checks and
locks (:mod:`tetherdyn.maps.outputs`) and the boundaries (:mod:`tetherdyn.maps.boundary`).
A 3-D spec in the plane (phi0 = 0, phi_rate0 = 0) is computed by the planar model, so its
slice *is* the planar map, bit for bit (phi_end = 0 there).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .block import Block, classify_states, reference
from .block import compute_block as planar_block
from .block import load_kernels as planar_kernels
from .schema import Capabilities
from .spec import MapSpec


@dataclass(frozen=True)
class Model:
    """One model's half of the contract (module docstring).

    Parameters
    ----------
    name : str
        Its name, that of its specs' ``model``.
    compute_block : callable
        ``compute_block(spec, rows, cols) -> Block``.
    classify_cell : callable
        ``classify_cell(spec, c, theta0) -> int`` by the reference integrator.
    load_kernels : callable
        ``load_kernels(spec, notify)``: compile or load its kernels (start-up, not part of
        a map's seconds); ``notify`` receives one line before a compile.
    capabilities : Capabilities

    Examples
    --------
    >>> sorted(MODELS), MODELS["planar"].capabilities.resume
    (['planar', 'spatial'], True)
    """

    name: str
    compute_block: Callable[[Any, slice, slice], Block]
    classify_cell: Callable[[Any, float, float], int]
    load_kernels: Callable[[Any, Any], None]
    capabilities: Capabilities


def _planar_block(spec: MapSpec, rows: slice, cols: slice) -> Block:
    """The planar block, with the spec's further variables at their in-plane value (a 3-D
    spec in the plane: phi stays 0, so phi_end = 0)."""
    block = planar_block(spec, rows, cols)
    extra = spec.schema.variables[len(block.data()):]
    if extra:
        block.extra = {k: np.zeros(block.state.shape, spec.schema.dtype[k]) for k in extra}
    return block


def _planar_cell(spec: MapSpec, c: float, theta0: float) -> int:
    e, _, x2, _, signs, _, _ = reference(spec, c, theta0)
    return int(classify_states(spec, e, x2, signs))


def _planar_kernels(spec: MapSpec, notify: Any = None) -> None:
    planar_kernels(spec)


def _spatial_block(spec: Any, rows: slice, cols: slice) -> Block:
    from .spatial_engine import compute_block, numba_threads

    # the engine's threads (or Dask's workers) are the parallelism: one numba thread each
    with numba_threads(1):
        return compute_block(spec, rows, cols)


def _spatial_cell(spec: Any, c: float, theta0: float) -> int:
    from .spatial_engine import classify_cell

    return classify_cell(spec, c, theta0)


def _spatial_kernels(spec: Any, notify: Any = None) -> None:
    from .spatial_engine import load_kernels

    load_kernels(notify)


#: The models, by name.
MODELS: dict[str, Model] = {
    "planar": Model("planar", _planar_block, _planar_cell, _planar_kernels, Capabilities()),
    "spatial": Model("spatial", _spatial_block, _spatial_cell, _spatial_kernels,
                     Capabilities()),
}


def model_of(spec: MapSpec) -> Model:
    """The model that computes ``spec``: its own, or the planar one for a spec in the
    plane (the 3-D verdict there is the planar one).

    Parameters
    ----------
    spec : MapSpec

    Returns
    -------
    Model

    Examples
    --------
    >>> from tetherdyn.maps.spatial_inputs import make_sweep3d
    >>> model_of(make_sweep3d([0.1], [0.3], 10.0, phi0=0.0).base).name
    'planar'
    """
    return MODELS["planar" if spec.in_plane else spec.model]


def compute(spec: MapSpec, rows: slice, cols: slice) -> Block:
    """One block of ``spec`` by its model (what the engines call).

    Parameters
    ----------
    spec : MapSpec
    rows, cols : slice

    Returns
    -------
    Block

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_spec
    >>> compute(make_spec([0.1, 1.4], [0.3], 10.0), slice(0, 1), slice(0, 2)).state.tolist()
    [[0, 1]]
    """
    return model_of(spec).compute_block(spec, rows, cols)


def load_kernels(sw: Any, notify: Any = None) -> None:
    """Load (or compile) the kernels of every model a sweep's slices use.

    Parameters
    ----------
    sw : tetherdyn.maps.spec.SweepSpec
    notify : callable, optional
        Receives one line before a 3-D compile.

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> load_kernels(make_sweep([0.1, 0.2], [0.3], 10.0))
    """
    planar_kernels(sw.base)
    if any(not sw.spec(lead).in_plane for lead in np.ndindex(*sw.lead_shape)):
        MODELS[sw.base.model].load_kernels(sw.base, notify)
