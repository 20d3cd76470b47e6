"""theta0-c~ retrieval maps at a given out-of-plane start phi0 (the 3-D dumbbell).

Every cell (c~, theta0) starts at (theta0, omega0, phi0, phi_rate0) and is reeled in to R.
States (Dataset ``state``, int8):

- 0 oscillating: E3 < 3/2 at the end of the reel-in (certain);
- 1 / 2 spinning prograde / retrograde (sign of theta' at the end of the reel-in, or at an
  early stop): theta passed +-pi/2 during the reel-in, or, with E3 >= 3/2, during the hold.
  During a retrieval a cell that has passed stops as soon as E3 exceeds
  :func:`tetherdyn.numerics.spatial.exit_energy` (E3 then cannot fall below 3/2 before the
  reel stops); its ``energy`` is E3 at the stop. (Out of the plane theta' can change sign
  while spinning, so the direction of a cell that stopped early is that at its stop.);
- 3 undetermined: E3 >= 3/2 and no passage within the hold (default :data:`DEFAULT_HOLD`,
  stopped at the first passage).

How a map is computed (``method="fast"``, the default): on the shared map engine
(:mod:`tetherdyn.maps.models`, through :func:`tetherdyn.maps.spatial_sweep.sweep`: chunks,
local threads or Dask, the checksummed resumable store), each block by a fast pass with the
SRKN splitting on the sphere (:mod:`tetherdyn.numerics.spatial`), then an accuracy pass
by step halving and the adaptive DOP853 reference, as the planar map's
(:mod:`tetherdyn.maps.spatial_engine`). :func:`compute_spatial_map` is the whole-grid
driver it replaced (one parallel numba call over every row; the same numbers), kept for the
adaptive path and as the benchmark's baseline. ``method="dop853"`` runs the adaptive kernel on
every cell instead (rtol 1e-10): the path before the fast pass.

Measured (benchmarks/map3d_speed.py, 2 shared cores at load average ~7; R = 10,
phi0 = 0.1 rad, from rest, c~ = linspace(0.00075, 0.75, 1000), theta0 =
linspace(-pi/2, pi/2, 1000)): the 10^6 cells in 4.1-8.1 s by load (124,000-242,000
cells/s), 25-34 times the adaptive path's cells/s on a random sample of the same grid
(runs interleaved), every one of 10^4 sampled verdicts the same. Undetermined: 1.32 % of
the cells with the default hold (20 pi); 1.25 % at 40 pi, 1.18 % at 160 pi (they librate
with E3 >= 3/2, the excess in out-of-plane motion: a longer hold barely helps); 0.10 % at
phi0 = 1 deg.

**theta0-phi0 retrieval maps at a fixed reel rate c~ (the 3-D dumbbell)**.

Every cell (phi0, theta0) starts at (theta0, omega0, phi0, phi_rate0) and is reeled in at
c~ to R; states, engine and accuracy pass are those of :mod:`tetherdyn.maps.spatial` (0
oscillating, 1/2 spinning prograde/retrograde, 3 undetermined). The rows out of the plane
run through the 3-D fast pass; a row in the plane (phi0 = 0 with phi_rate0 = 0) runs
through the planar map's engine (:func:`tetherdyn.maps.block.compute_block`), so it *equals*
the planar theta0-c~ map's row at this c~, cell for cell and bit for bit (in the plane the
3-D verdict is the planar one: E >= 3/2 always spins; tests/maps/test_map3d_fast.py checks the
equality).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from tetherdyn._lazy import moved_names
from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core.model import OSCILLATING, turning_angle

from . import spatial_inputs
from .schema import (
    BOOLEAN_FLAG,
    SPATIAL_SCHEMA,
    STATE_FLAGS_3D,
    STATE_MEANINGS_3D,
    STORED_BYTES_PER_CELL,
    Capabilities,
    criterion_3d,
    map3d_attrs,
)
from .spatial_engine import (
    ProgressFn,
    RunSettings,
    _adaptive,
    compute_grid,
    law_rows,
    load_kernels,
    numba_threads,
)
from .spatial_inputs import (
    METHODS_3D,
    SpatialInputs,
    check_phi0,
    check_spatial_map,
    check_threads,
)
from .spec import DEFAULT_MARGIN, DEFAULT_STEP

#: Names this module used to re-export, each with the module that defines it: they still
#: import from here, with a DeprecationWarning, until 0.2.
MOVED = dict.fromkeys(("DEFAULT_HOLD", "PhiInputs", "check_phi_map"),
                      "tetherdyn.maps.spatial_inputs")
__getattr__ = moved_names(__name__, MOVED)


def spatial_map(theta0: Any, c: Any, ratio: float, phi0: float, phi_rate0: float = 0.0,  # noqa: PLR0913 (documented entry point; options keyword-only)
                omega0: float = 0.0, *, law: str = "exponential", criterion: str = "energy",
                hold: float | None = None, stop_ramp: float = 0.0, method: str = "fast",
                step: float = DEFAULT_STEP, margin: float = DEFAULT_MARGIN,
                progress: ProgressFn | None = None,
                notify: Callable[[str], None] | None = None,
                max_steps: float | None = limits.MAP_MAX_STEPS,
                chunks: tuple[int, int] | None = None, threads: int | None = None) -> Any:
    """Compute the 3-D theta0-c~ map at ``phi0`` and return an ``xarray.Dataset``.

    Parameters
    ----------
    theta0, c
        Initial angles (rad) and reel rates c~ (none 0), 1-D.
    ratio
        R = L_i / L_f (!= 1).
    phi0, phi_rate0, omega0
        Out-of-plane start (rad, in [-pi/2, pi/2]), its rate d phi / d tau and the in-plane
        rate d theta / d tau of every cell.
    law, stop_ramp
        Length law ("exponential" or "uniform") and smooth-stop duration (nondimensional).
    criterion
        "energy" (E3, and the passage in the hold) or "sign-change" (oscillating when theta'
        changes sign in the hold, every cell held; ``method="fast"`` only).
    hold
        Hold after the reel-in (nondimensional; default :data:`DEFAULT_HOLD`, the planar
        sign-change default with that criterion), ended at the first passage (or turn).
    method, step, margin
        "fast" (module docstring: fast pass at ``step``, accuracy pass around E3 = 3/2
        within ``margin``) or "dop853" (the adaptive kernel on every cell, rtol 1e-10).
    progress, notify
        ``progress(done, total)`` (chunks; rows with ``method="dop853"``), and the line
        said before the kernels' first call.
    chunks, threads
        Compute chunk (rows, cols) and local threads of the map engine
        (:func:`tetherdyn.maps.spatial_sweep.sweep`; ``method="fast"``).
    max_steps
        Cap on the estimated work in fast-pass cell-steps: the planar map's estimate of
        the grid plus the hold of every cell
        (:func:`tetherdyn.maps.spatial_inputs.refuse_work`; None: no cap).

    Returns
    -------
    xarray.Dataset
        Dims ("c", "theta0"); energy (E3 at the end of the reel-in), state (int8, module
        docstring), amplitude (asin sqrt(2 E3 / 3), rad, where oscillating, else NaN),
        tumbled, phi_end (rad), uncertain; attrs with every parameter, the hold, the
        undetermined share, the accuracy-pass counts, the evaluations and the wall time.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps.spatial import spatial_map
    >>> ds = spatial_map([-1.0, 0.2, 1.2], [0.3, 0.5], 10.0, np.radians(1.0))  # x1*(0.5) = 0.37
    >>> dict(ds.sizes), ds.state.values.tolist()
    ({'c': 2, 'theta0': 3}, [[1, 0, 2], [1, 1, 2]])
    """
    _checks.choice("method", method, METHODS_3D)
    if method == "fast":  # the 3-D model on the shared map engine
        from .spatial_sweep import sweep

        return sweep(theta0, c, ratio, omega0, phi0=check_phi0(phi0), phi_rate0=phi_rate0,
                     law=law, criterion=criterion, hold=hold, step=step, margin=margin,
                     stop_ramp=stop_ramp, chunks=chunks, threads=threads,
                     progress=progress, max_steps=max_steps, notify=notify)
    if criterion != "energy":
        raise ValueError(f"method 'dop853' classifies by the energy criterion only, got "
                         f"criterion {criterion!r} (use method 'fast')")
    inp = check_spatial_map(theta0, c, ratio, phi0, phi_rate0, omega0, law=law, hold=hold,
                            stop_ramp=stop_ramp, method=method, step=step, margin=margin,
                            max_steps=max_steps)
    return compute_spatial_map(inp, progress=progress, notify=notify)


def compute_spatial_map(inp: SpatialInputs, *, progress: ProgressFn | None = None,
                        notify: Callable[[str], None] | None = None) -> Any:
    """:func:`spatial_map` of inputs already checked (:func:`check_spatial_map`).

    Parameters
    ----------
    inp
        The checked inputs.
    progress, notify
        As :func:`spatial_map`.

    Returns
    -------
    xarray.Dataset
        As :func:`spatial_map`.

    Examples
    --------
    >>> from tetherdyn.maps.spatial import check_spatial_map, compute_spatial_map
    >>> inp = check_spatial_map([0.2, 1.2], [0.3], 10.0, 0.05)
    >>> compute_spatial_map(inp).state.values.tolist()
    [[0, 2]]
    """
    th, cc, ratio, phi0 = inp.theta0, inp.c, inp.ratio, inp.phi0
    code, lawp = law_rows(cc, ratio, inp.law, inp.stop_ramp)
    load_kernels(notify)  # its seconds are not the map's
    t0 = time.perf_counter()
    if inp.method == "fast":
        g = compute_grid(th, np.full(cc.size, phi0), lawp, code, inp.omega0, inp.phi_rate0,
                         hold=inp.hold, step=inp.step, margin=inp.margin,
                         shortening=ratio > 1.0, progress=progress)
    else:
        g = _adaptive(th, cc, phi0, lawp, RunSettings(code, inp.omega0, inp.phi_rate0,
                                                      inp.hold, shortening=ratio > 1.0))
    wall = time.perf_counter() - t0
    coords = {"c": ("c", cc, {"long_name": "nondimensional reel rate c~ = c / Omega",
                              "units": "1"}),
              "theta0": ("theta0", th, {"long_name": "initial angle from local vertical",
                                        "units": "rad"})}
    attrs = {"ratio": ratio, "phi0": phi0, "phi_rate0": inp.phi_rate0, "omega0": inp.omega0,
             "law": inp.law, "hold": inp.hold, "stop_ramp": inp.stop_ramp,
             "method": inp.method, "step": inp.step if inp.method == "fast" else 0.0,
             "margin": inp.margin, "model": "3-D dumbbell (unit vector)"}
    return grid_dataset(("c", "theta0"), coords, g, attrs, wall)


def grid_dataset(dims: tuple[str, str], coords: dict[str, Any], g: dict[str, Any],
                 attrs: dict[str, Any], wall: float, *,
                 engine: str = "3-D map engine") -> Any:
    """The Dataset of a 3-D map from a grid result (CF attributes on every variable).

    Parameters
    ----------
    dims
        The two dimension names, rows first.
    coords
        Coordinates (as for ``xarray.Dataset``).
    g
        The result of :func:`tetherdyn.maps.spatial_engine.compute_grid` (or of the
        adaptive path): arrays energy, state, tumbled, phi_end, uncertain and the counts.
    attrs
        Parameters to record (``law`` among them); the CF global attributes
        (:func:`tetherdyn.maps.schema.map3d_attrs`), the undetermined share, the counts
        (refined, rechecked, changed, evaluations) and ``seconds`` are added.
    wall
        Wall time of the computation, s.
    engine
        Which engine computed it (the ``source`` attr).

    Returns
    -------
    xarray.Dataset
        Variables energy, state, amplitude (rad), tumbled, phi_end (rad), uncertain.

    Examples
    --------
    >>> from tetherdyn.maps.spatial import grid_dataset
    >>> g = {"energy": np.array([[1.0]]), "state": np.zeros((1, 1), np.int8),
    ...      "tumbled": np.zeros((1, 1), bool), "phi_end": np.zeros((1, 1)),
    ...      "uncertain": np.zeros((1, 1), bool), "refined": 0, "rechecked": 0,
    ...      "changed": 0, "evals": 0}
    >>> ds = grid_dataset(("c", "theta0"), {"c": [0.3], "theta0": [0.1]}, g,
    ...                   {"law": "exponential"}, 0.0)
    >>> round(float(ds.amplitude[0, 0]), 4), ds.attrs["undetermined_fraction"]
    (0.9553, 0.0)
    >>> ds.attrs["Conventions"], ds.attrs["title"]
    ('CF-1.10', 'tetherdyn theta0-c~ retrieval map (3-D dumbbell)')
    """
    import xarray as xr

    from . import accessor  # noqa: F401  (registers ds.tetherdyn)

    e, state = g["energy"], g["state"]
    amp = np.where(state == OSCILLATING, turning_angle(e), np.nan)
    ds = xr.Dataset(
        {"energy": (dims, e, {"long_name": "Jacobi integral E3 at the end of the reel-in "
                                           "(at the stop for cells stopped early as "
                                           "certainly spinning)", "units": "1"}),
         "state": (dims, state, {"long_name": "state after the reel-in (3-D)",
                                 "flag_values": STATE_FLAGS_3D,
                                 "flag_meanings": STATE_MEANINGS_3D}),
         "amplitude": (dims, amp, {"long_name": "bound on the angle from the local "
                                                "vertical after the reel-in (NaN unless "
                                                "oscillating)", "units": "rad"}),
         "tumbled": (dims, g["tumbled"], {"long_name": "theta passed +-pi/2 during the "
                                                       "reel-in", **BOOLEAN_FLAG}),
         "phi_end": (dims, g["phi_end"], {"long_name": "phi at the end of the reel-in",
                                          "units": "rad"}),
         "uncertain": (dims, g["uncertain"], {"long_name": "reference E3 within 1e-9 of "
                                                           "3/2: class not resolvable",
                                              **BOOLEAN_FLAG})},
        coords=coords)
    axes = "theta0-c~" if dims[0] == "c" else f"theta0-{dims[0]}"
    counters = {"undetermined_fraction": float(np.mean(state == 3)),
                "refined": g["refined"], "rechecked": g["rechecked"],
                "changed": g["changed"], "evaluations": g["evals"]}
    ds.attrs.update(map3d_attrs(axes, engine, attrs, counters, wall))
    return ds


def summary(ds: Any, out: str) -> dict[str, Any]:
    """Cells, counts per state and the run's figures of a 3-D map Dataset, for the CLI.

    Parameters
    ----------
    ds
        A 3-D map (:func:`spatial_map` or :func:`tetherdyn.maps.spatial.phi_map`).
    out
        Where it was written.

    Returns
    -------
    dict
        out, cells, the count and the share (``NAME_fraction``) of each state, uncertain,
        seconds (s), the counts refined, rechecked, changed, evaluations (as the planar
        map's summary), the parameters (the criterion by name), shape and dims.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps.spatial import spatial_map, summary
    >>> s = summary(spatial_map([0.2, 1.2], [0.3], 10.0, 0.05), "m.nc")
    >>> s["cells"], s["oscillating"], s["spinning_retrograde"]
    (2, 1, 1)
    """
    state = ds["state"].values
    cells = int(state.size)
    counts = np.bincount(state.ravel().astype(np.int64), minlength=4)
    names = STATE_MEANINGS_3D.split()
    keep = ("seconds", "refined", "rechecked", "changed", "evaluations", "ratio", "phi0",
            "phi_rate0", "c", "hold", "method")
    return {"out": str(out), "cells": cells,
            **{name: int(n) for name, n in zip(names, counts, strict=True)},
            **{f"{name}_fraction": int(n) / cells for name, n in zip(names, counts,
                                                                       strict=True)},
            "uncertain": int(ds["uncertain"].values.sum()),
            **{k: ds.attrs[k] for k in keep if k in ds.attrs},
            "criterion": criterion_3d(str(ds.attrs.get("criterion", ""))),
            "shape": [int(x) for x in state.shape], "dims": list(ds["state"].dims)}


def write_spatial_map(out: str, theta0: Any, c: Any, ratio: float, phi0: float,  # noqa: PLR0913 (documented entry point; options keyword-only)
                      phi_rate0: float = 0.0, omega0: float = 0.0, *, force: bool = False,
                      resume: bool = False, notes: Callable[[str], None] | None = None,
                      progress: ProgressFn | None = None,
                      notify: Callable[[str], None] | None = None,
                      threads: int | None = None, scheduler: str | None = None,
                      workers: int | None = None, chunks: tuple[int, int] | None = None,
                      **kw: Any) -> dict[str, Any]:
    """Compute :func:`spatial_map` into ``out`` through the shared map engine
    (:func:`tetherdyn.maps.spatial_sweep.sweep`): a .nc file written whole and atomically,
    or a .zarr store streamed chunk by chunk with a checksummed record per chunk
    (``resume`` continues an interrupted one).

    The inputs are checked first, then the output, the memory the map needs and the free
    space for its file: a bad input or a map that cannot fit never touches ``out`` (no
    lock, no clean-up, no temporary).

    Parameters
    ----------
    out
        A .nc (NetCDF) or .zarr path, checked before any work and locked while the map is
        computed and written (:func:`tetherdyn.maps.outputs.claim`).
    theta0, c, ratio, phi0, phi_rate0, omega0, **kw
        As :func:`spatial_map` (``law``, ``hold``, ``stop_ramp``, ``step``, ``margin``,
        ``max_steps``).
    force, resume
        Replace an existing output (a .zarr one only if tetherdyn wrote it); continue an
        interrupted .zarr store.
    threads, scheduler, workers, chunks
        As :func:`tetherdyn.maps.spatial_sweep.sweep`.
    notes
        Receives the output's one-line notes (a stale lock taken over, a killed run's
        leftovers removed, chunks recomputed); default ``notify`` if given, else
        :func:`warnings.warn`.
    progress, notify
        As :func:`spatial_map`.

    Returns
    -------
    dict
        :func:`summary` of the map (with ``recomputed_chunks`` for a .zarr store).

    Raises
    ------
    ValueError
        Bad input, an output that may not be written, or a map too large for the memory
        or for the free space; :class:`tetherdyn.files.locks.StoreInUse` while another run
        writes ``out``.

    Examples
    --------
    >>> import os, tempfile
    >>> from tetherdyn.maps.spatial import write_spatial_map
    >>> out = os.path.join(tempfile.mkdtemp(), "m.nc")
    >>> write_spatial_map(out, [0.2, 1.2], [0.3], 10.0, 0.05)["cells"]
    2
    """
    from .spatial_sweep import sweep, with_recomputed

    if kw.get("method", "fast") != "fast":  # the adaptive path: in memory, written whole
        inp = check_spatial_map(theta0, c, ratio, phi0, phi_rate0, omega0, **kw)
        return write_with(compute_spatial_map, inp, "3-D map", out, force=force,
                          notes=notes, progress=progress, notify=notify, threads=threads)
    kw.pop("method", None)
    ds = sweep(theta0, c, ratio, omega0, phi0=check_phi0(phi0), phi_rate0=phi_rate0,
               chunks=chunks, threads=threads, scheduler=scheduler, workers=workers, out=out,
               resume=resume, force=force, progress=progress, notify=notify, notes=notes,
               **kw)
    return with_recomputed(summary(ds, out), ds)


#: Memory of one cell of a 3-D map held whole (results, the Dataset, the NetCDF file's
#: bytes, the working arrays of a block of rows), bytes: 128, with headroom over the peak
#: measured with tracemalloc on 2e5-cell maps (60 B (.nc) and 43 B (.zarr) for
#: :func:`spatial_map`, 109 B and 57 B for :func:`tetherdyn.maps.spatial.phi_map`).
BYTES_PER_CELL_3D = SPATIAL_SCHEMA.bytes_per_cell
#: Bytes of one stored cell of a 3-D map: the planar map's variables and phi_end (float64).
STORED_BYTES_PER_CELL_3D = STORED_BYTES_PER_CELL + np.dtype(np.float64).itemsize


def write_with(compute: Callable[..., Any], inp: Any, what: str, out: str, *,  # noqa: PLR0913 (documented entry point; options keyword-only)
               force: bool, notes: Callable[[str], None] | None,
               progress: ProgressFn | None = None,
               notify: Callable[[str], None] | None = None,
               threads: int | None = None) -> dict[str, Any]:
    """Write the 3-D map ``compute(inp)`` of checked inputs to ``out``; its :func:`summary`.

    Before any work, and before anything is done at ``out``: the output's checks
    (:func:`tetherdyn.maps.outputs.check_out`), then the room the map needs
    (:func:`tetherdyn.maps.outputs.check_room`: it is computed and written whole, in either
    format, :data:`BYTES_PER_CELL_3D` of memory a cell, and its file's estimated size in
    free space). Then :func:`tetherdyn.maps.outputs.claim` (lock, clean-up, the checks
    again), the computation and the atomic write.

    Parameters
    ----------
    compute
        :func:`compute_spatial_map` or :func:`tetherdyn.maps.spatial.compute_phi_map`.
    inp
        Its checked inputs (with a ``shape``).
    what
        The map, for the messages (``"3-D map"``).
    out, force, notes, progress, notify, threads
        As :func:`write_spatial_map`.

    Returns
    -------
    dict
        :func:`summary` of the map.

    Examples
    --------
    >>> import os, tempfile
    >>> out = os.path.join(tempfile.mkdtemp(), "m.zarr")
    >>> inp = check_spatial_map([0.2], [0.3], 10.0, 0.05)
    >>> write_with(compute_spatial_map, inp, "3-D map", out, force=False,
    ...            notes=None)["oscillating"]
    1
    """
    from tetherdyn.files import atomic as io

    from .outputs import check_out, check_room, claim, grid_bytes

    threads = check_threads(threads)
    p = check_out(out, force=force)
    check_room(p, math.prod(inp.shape), grid_bytes(inp.shape, STORED_BYTES_PER_CELL_3D),
               what=what, bytes_per_cell=BYTES_PER_CELL_3D,
               remedy="use a smaller grid (a 3-D map is computed and written whole, in "
                      "either format)")
    with claim(out, force=force, notify=notes or notify) as p:
        with numba_threads(threads):
            ds = compute(inp, progress=progress, notify=notify)
        io.write_dataset(ds, p)
    return summary(ds, out)


# ---- theta0-phi0 maps at a fixed reel rate -------------------------------------------
#: What the (theta0, phi0) map takes (not yet on the shared map engine: computed and
#: written whole, on numba's threads), declared for the command line to refuse the rest.
CAPABILITIES = Capabilities(criteria=("energy",), chunks=False, resume=False, dask=False,
                            boundaries=False)


def _planar_row(theta0: np.ndarray, c: float, ratio: float, omega0: float, law: str,
                stop_ramp: float, step: float, margin: float) -> dict[str, Any]:
    """The planar map's row at c~ (its engine, its defaults for everything else)."""
    from .block import compute_block
    from .inputs import make_spec

    spec = make_spec(theta0, [c], ratio, omega0, law=law, stop_ramp=stop_ramp, step=step,
                     margin=margin)
    b = compute_block(spec, slice(0, 1), slice(0, theta0.size))
    return {"energy": b.energy[0], "state": b.state[0], "tumbled": b.tumbled[0],
            "phi_end": np.zeros(theta0.size), "uncertain": b.uncertain[0],
            "refined": b.refined, "rechecked": b.rechecked, "changed": b.changed,
            "evals": b.evals}


def phi_map(theta0: Any, phi0: Any, c: float, ratio: float, phi_rate0: float = 0.0,  # noqa: PLR0913 (documented entry point; options keyword-only)
            omega0: float = 0.0, *, law: str = "exponential", hold: float | None = None,
            stop_ramp: float = 0.0, step: float = DEFAULT_STEP,
            margin: float = DEFAULT_MARGIN, progress: ProgressFn | None = None,
            notify: Callable[[str], None] | None = None,
            max_steps: float | None = limits.MAP_MAX_STEPS) -> Any:
    """Compute the theta0-phi0 map at reel rate ``c`` and return an ``xarray.Dataset``.

    Parameters
    ----------
    theta0, phi0
        Initial in-plane angles (rad) and out-of-plane angles (rad, in [-pi/2, pi/2]), 1-D.
    c
        Nondimensional reel rate c~ (nonzero, the sign of ln R).
    ratio
        R = L_i / L_f (!= 1).
    phi_rate0, omega0
        Initial d phi / d tau and d theta / d tau of every cell.
    law, stop_ramp, hold, step, margin
        As :func:`tetherdyn.maps.spatial.spatial_map` (``method="fast"``).
    progress, notify
        As :func:`tetherdyn.maps.spatial.spatial_map`: ``progress(rows done, rows)`` over
        the rows out of the plane (rows: phi0 values), and the line before a compile.
    max_steps
        Cap on the estimated work
        (:func:`~tetherdyn.maps.spatial_inputs.check_phi_map`; None: no cap).

    Returns
    -------
    xarray.Dataset
        Dims ("phi0", "theta0") with the variables of
        :func:`tetherdyn.maps.spatial.spatial_map`, coordinates phi0 (rad) and phi0_deg
        (degree), attrs with every parameter and the counts.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps.spatial import phi_map
    >>> ds = phi_map([-1.0, 0.2, 1.2], np.radians([0.0, 2.0, 40.0]), 0.3, 10.0)
    >>> dict(ds.sizes), ds.state.values.tolist()
    ({'phi0': 3, 'theta0': 3}, [[1, 0, 2], [1, 0, 2], [1, 1, 2]])
    """
    inp = spatial_inputs.check_phi_map(theta0, phi0, c, ratio, phi_rate0, omega0, law=law,
                                       hold=hold, stop_ramp=stop_ramp, step=step,
                                       margin=margin, max_steps=max_steps)
    return compute_phi_map(inp, progress=progress, notify=notify)


def compute_phi_map(inp: spatial_inputs.PhiInputs, *, progress: ProgressFn | None = None,
                    notify: Callable[[str], None] | None = None) -> Any:
    """:func:`phi_map` of inputs already checked
    (:func:`~tetherdyn.maps.spatial_inputs.check_phi_map`).

    Parameters
    ----------
    inp
        The checked inputs.
    progress, notify
        As :func:`phi_map`.

    Returns
    -------
    xarray.Dataset
        As :func:`phi_map`.

    Examples
    --------
    >>> from tetherdyn.maps.spatial import compute_phi_map
    >>> from tetherdyn.maps.spatial_inputs import check_phi_map
    >>> compute_phi_map(check_phi_map([0.2, 1.2], [0.0, 0.05], 0.3, 10.0)).sizes["phi0"]
    2
    """
    th, ph, c, ratio = inp.theta0, inp.phi0, inp.c, inp.ratio
    phi_rate0, omega0, law, hold = inp.phi_rate0, inp.omega0, inp.law, inp.hold
    stop_ramp, step, margin = inp.stop_ramp, inp.step, inp.margin
    code, lawp = law_rows(np.array([c]), ratio, law, stop_ramp)
    planar = (ph == 0.0) & (phi_rate0 == 0.0)
    if np.any(~planar):
        load_kernels(notify)  # its seconds are not the map's
    t0 = time.perf_counter()
    shape = (ph.size, th.size)
    g: dict[str, Any] = {"energy": np.empty(shape), "state": np.empty(shape, np.int8),
                         "tumbled": np.empty(shape, np.bool_), "phi_end": np.empty(shape),
                         "uncertain": np.empty(shape, np.bool_), "refined": 0,
                         "rechecked": 0, "changed": 0, "evals": 0}
    parts = []
    if np.any(~planar):
        rows = np.flatnonzero(~planar)
        parts.append((rows, compute_grid(
            th, ph[rows], np.ascontiguousarray(np.repeat(lawp, rows.size, axis=0)), code,
            omega0, phi_rate0, hold=hold, step=step, margin=margin, shortening=ratio > 1,
            progress=progress)))
    if np.any(planar):
        row = _planar_row(th, c, ratio, omega0, law, stop_ramp, step, margin)
        parts.append((np.flatnonzero(planar), {k: (np.broadcast_to(v, (int(planar.sum()),
                                                                       th.size))
                                                   if isinstance(v, np.ndarray) else v)
                                               for k, v in row.items()}))
    for rows, part in parts:
        for k in ("energy", "state", "tumbled", "phi_end", "uncertain"):
            g[k][rows] = part[k]
        for k in ("refined", "rechecked", "changed", "evals"):
            g[k] += part[k]
    wall = time.perf_counter() - t0
    coords = {"phi0": ("phi0", ph, {"long_name": "initial angle out of the orbital plane "
                                                 "(positive toward the orbit normal)",
                                    "units": "rad"}),
              "phi0_deg": ("phi0", np.degrees(ph), {"long_name": "initial angle out of "
                                                                 "the orbital plane",
                                                    "units": "degree"}),
              "theta0": ("theta0", th, {"long_name": "initial angle from local vertical",
                                        "units": "rad"})}
    attrs = {"c": c, "ratio": ratio, "phi_rate0": phi_rate0, "omega0": omega0, "law": law,
             "hold": hold, "stop_ramp": stop_ramp, "method": "fast", "step": step,
             "margin": margin, "planar_rows": int(planar.sum()),
             "model": "3-D dumbbell (unit vector); rows in the plane by the planar engine"}
    return grid_dataset(("phi0", "theta0"), coords, g, attrs, wall,
                        engine="3-D map engine (rows in the plane by the planar engine)")


def write_phi_map(out: str, theta0: Any, phi0: Any, c: float, ratio: float,  # noqa: PLR0913 (documented entry point; options keyword-only)
                  phi_rate0: float = 0.0, omega0: float = 0.0, *, force: bool = False,
                  notes: Callable[[str], None] | None = None,
                  progress: ProgressFn | None = None,
                  notify: Callable[[str], None] | None = None, threads: int | None = None,
                  **kw: Any) -> dict[str, Any]:
    """Compute :func:`phi_map` and write it to ``out``, as its one writer.

    Parameters
    ----------
    out, force, notes
        As :func:`tetherdyn.maps.spatial.write_spatial_map`: the inputs checked first
        (:func:`~tetherdyn.maps.spatial_inputs.check_phi_map`), then ``out``, the memory
        and the free space, all before ``out`` is touched; ``out`` locked while the map is
        computed and written.
    theta0, phi0, c, ratio, phi_rate0, omega0, progress, notify, **kw
        As :func:`phi_map` (``max_steps`` among ``kw``).
    threads
        numba's threads for the rows out of the plane (None: all cores).

    Returns
    -------
    dict
        :func:`tetherdyn.maps.spatial.summary` of the map.

    Examples
    --------
    >>> import os, tempfile
    >>> from tetherdyn.maps.spatial import write_phi_map
    >>> out = os.path.join(tempfile.mkdtemp(), "m.nc")
    >>> s = write_phi_map(out, [0.2, 1.2], [0.0, 0.05], 0.3, 10.0)
    >>> s["cells"], s["oscillating"]
    (4, 2)
    """
    inp = spatial_inputs.check_phi_map(theta0, phi0, c, ratio, phi_rate0, omega0, **kw)
    return write_with(compute_phi_map, inp, "theta0-phi0 map", out, force=force, notes=notes,
                      progress=progress, notify=notify, threads=threads)
