"""Sweeps of the 3-D retrieval map over R, omega0 and the out-of-plane start phi0.

A 3-D sweep is a set of theta0-c~ maps that share the (c~, theta0) grid and every setting,
one per (R, omega0, phi0) triple. As in the planar sweep (:func:`tetherdyn.maps.engines.sweep`)
a scalar R, omega0 or phi0 is an attr and an array is a dimension: the result has dims
("ratio", "omega0", "phi0", "c", "theta0") with the scalar ones left out. ``phi_rate0``
(the start d phi / d tau of every cell) is a scalar.

Each slice is computed by an existing engine, whole, one after the other:

- a slice in the plane (phi0 = 0 with phi_rate0 = 0) by the planar sweep's engine
  (:func:`tetherdyn.maps.engines.sweep` at that R and omega0), so it *equals* the planar
  sweep's slice, value for value (in the plane the 3-D verdict is the planar one: E >= 3/2
  always spins, so such a slice has no state 3);
- every other slice by the 3-D map engine (:func:`tetherdyn.maps.spatial.spatial_map` at
  that R, omega0 and phi0: the fast pass on the sphere, the accuracy pass, state 3 =
  undetermined after the hold), so it equals that map.

Engines: **local only**. The planar slices run on the planar engine's thread pool, the 3-D
slices on numba's parallel threads (both ``threads``, default all cores); the Dask engine
of the planar sweep is not offered (the 3-D engine has no chunked task form yet).

Output: in memory, a NetCDF file (.nc, computed in memory and written atomically at the
end) or a Zarr store (.zarr) written slice by slice: each finished slice is written into
the store, then its record (done flag and counts, in the store's ``tetherdyn`` group) is
written, so an interrupted run keeps every finished slice, and ``resume=True`` (same
parameters) computes only the slices not yet done. ``xarray.open_zarr`` shows the finished
slices of an incomplete store (the others hold the fill values: NaN, state -1);
``attrs["complete"]`` becomes True when the last slice is in.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.files.atomic import json_attrs

from .inputs import make_sweep
from .inputs import work_steps as _planar_work
from .schema import (
    COMMENT_3D,
    CRITERION_3D,
    DTYPE,
    FAST_INTEGRATOR_3D,
    FILL,
    VAR_ATTRS,
    VARIABLES,
    source_3d,
)
from .schema import coords as _planar_coords
from .schema import global_attrs as dataset_attrs
from .spatial import STATE_FLAGS_3D, STATE_MEANINGS_3D, check_common, check_phi0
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
SUFFIXES = (".nc", ".zarr")
#: The group of a 3-D sweep's Zarr store that holds the per-slice records.
BOOK = "tetherdyn"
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
                 step: float = DEFAULT_STEP, margin: float = DEFAULT_MARGIN, stop_ramp: float = 0.0,
                 max_cells: int | None = None,
                 max_steps: float | None = limits.MAP_MAX_STEPS) -> Sweep3D:
    """Validate a 3-D sweep once, before any work.

    Parameters
    ----------
    theta0, c, ratio, omega0, phi0, phi_rate0, law, hold, step, margin, stop_ramp
        As :func:`sweep`.
    max_cells
        Most cells the sweep may have (None: the overall cap only).
    max_steps
        Cap on the estimated work: the planar sweep's reel-in estimate
        (:func:`tetherdyn.maps.engines.work_steps`) times the number of phi0 values, in
        fast-pass cell-steps (None: no cap). The hold of the cells that end with E3 >= 3/2
        and no passage comes on top.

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
    >>> from tetherdyn.maps.spatial_sweep import make_sweep3d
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
    sw = Sweep3D(planar=planar, phis=phis, phi_dim=phi_dim, phi_rate0=phi_rate0, hold=hold_)
    cells = float(np.prod(np.array(sw.shape, dtype=float)))
    if max_cells is not None and cells > max_cells:
        raise ValueError(f"a 3-D sweep of {cells:.3g} cells does not fit in memory here (at "
                         f"most {max_cells:.3g}); write it to a .zarr store, which is "
                         "written slice by slice")
    if cells > limits.MAX_CELLS:
        raise ValueError(f"a 3-D sweep of {cells:.3g} cells is more than "
                         f"{limits.MAX_CELLS:.3g}")
    max_steps = limits.check_cap("max_steps", max_steps)
    limits.refuse(f"this 3-D sweep ({cells:.3g} cells)", _planar_work(planar) * phis.size,
                  max_steps, "fast-pass cell-steps")
    return sw


@contextlib.contextmanager
def _numba_threads(threads: int | None) -> Iterator[None]:
    """numba's parallel threads set to ``threads`` (None: as they are) for the block."""
    if threads is None:
        yield
        return
    import numba

    old = numba.get_num_threads()
    numba.set_num_threads(min(int(threads), numba.config.NUMBA_NUM_THREADS))
    try:
        yield
    finally:
        numba.set_num_threads(old)


def compute_slice(sw: Sweep3D, ratio: float, omega0: float, phi0: float, *,
                  threads: int | None = None) -> dict[str, Any]:
    """One slice of a 3-D sweep: its (c, theta0) arrays of :data:`VARIABLES_3D` and counts.

    Parameters
    ----------
    sw
        The validated sweep (:func:`make_sweep3d`).
    ratio, omega0, phi0
        The slice's R, omega0 and phi0 (rad).
    threads
        Local threads (None: all cores).

    Returns
    -------
    dict
        Arrays energy, state, amplitude, tumbled, uncertain, phi_end and the counts of
        :data:`COUNTS`: by the planar engine in the plane, by the 3-D map engine otherwise
        (module docstring).

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep import compute_slice, make_sweep3d
    >>> sw = make_sweep3d([0.2, 1.2], [0.3], 10.0, phi0=0.05)
    >>> compute_slice(sw, 10.0, 0.0, 0.05)["state"].tolist()
    [[0, 2]]
    """
    b = sw.planar.base
    kw = {"law": b.law, "step": b.step, "margin": b.margin, "stop_ramp": b.stop_ramp}
    if sw.in_plane(phi0):
        from .api import sweep as planar_sweep

        ds = planar_sweep(b.theta0, b.c, ratio, omega0, threads=threads, max_steps=None, **kw)
        out = {k: ds[k].values for k in VARIABLES}
        out["phi_end"] = np.zeros(b.shape)
        out.update({k: int(ds.attrs[k]) for k in COUNTS})
        return out
    from .spatial import spatial_map

    with _numba_threads(threads):
        ds = spatial_map(b.theta0, b.c, ratio, phi0, sw.phi_rate0, omega0, hold=sw.hold, **kw)
    out = {k: ds[k].values for k in VARIABLES_3D}
    out.update({k: int(ds.attrs[k]) for k in COUNTS})
    return out


def _coords(sw: Sweep3D) -> dict[str, Any]:
    """The planar sweep's coordinates with phi0 (rad, and phi0_deg) before the map's."""
    planar = _planar_coords(sw.planar)
    out = {k: v for k, v in planar.items() if k in ("ratio", "omega0")}
    if sw.phi_dim:
        out["phi0"] = ("phi0", sw.phis, PHI0_ATTRS)
        out["phi0_deg"] = ("phi0", np.degrees(sw.phis), PHI0_DEG_ATTRS)
    out.update({k: v for k, v in planar.items() if k not in out})
    return out


def _attrs(sw: Sweep3D, counts: dict[str, int], seconds: float,
           undetermined: float) -> dict[str, Any]:
    """The planar sweep's CF global attributes, for the 3-D model."""
    attrs = dataset_attrs(sw.planar, counts, seconds)
    has_lead = bool(sw.lead_dims)
    attrs.update({
        "title": "tetherdyn theta0-c~ retrieval map" + (" sweep" if has_lead else "")
                 + " (3-D dumbbell)",
        "source": f"{attrs['source'].split(':')[0]}: "
                  + source_3d(sw.planar.base.law, "3-D map engine (slices in the plane by "
                              "the planar engine)"),
        "comment": COMMENT_3D,
        "fast_integrator": FAST_INTEGRATOR_3D,
        "model": "3-D dumbbell (unit vector); slices in the plane by the planar engine",
        "criterion": CRITERION_3D,
        "hold": sw.hold, "phi_rate0": sw.phi_rate0,
        "planar_slices": int(sum(sw.in_plane(float(p)) for p in sw.phis)
                             * math.prod(sw.planar.lead_shape)),
        "undetermined_fraction": undetermined,
    })
    if not sw.phi_dim:
        attrs["phi0"] = float(sw.phis[0])
    return attrs


def _dataset(sw: Sweep3D, arrays: dict[str, Any], attrs: dict[str, Any]) -> Any:
    import xarray as xr

    data = {k: (sw.dims, arrays[k], VAR_ATTRS_3D[k]) for k in VARIABLES_3D}
    return xr.Dataset(data, coords=_coords(sw), attrs=attrs)


def compute_in_memory(sw: Sweep3D, *, threads: int | None = None,
                      progress: ProgressFn | None = None) -> Any:
    """Compute every slice into memory and return the ``xarray.Dataset``.

    Parameters
    ----------
    sw
        The validated sweep.
    threads
        Local threads (None: all cores).
    progress
        Called as ``progress(done, total)`` in slices, before the first and after each.

    Returns
    -------
    xarray.Dataset
        As :func:`sweep`.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep import compute_in_memory, make_sweep3d
    >>> ds = compute_in_memory(make_sweep3d([0.2, 1.2], [0.3], 10.0, phi0=[0.0, 0.05]))
    >>> ds.state.values.tolist()
    [[[0, 2]], [[0, 2]]]
    """
    t0 = time.perf_counter()
    arrays = {k: np.full(sw.shape, FILL_3D[k], DTYPE_3D[k]) for k in VARIABLES_3D}
    counts = dict.fromkeys(COUNTS, 0)
    total = math.prod(sw.lead_shape)
    if progress:
        progress(0, total)
    for done, (lead, r, w, phi) in enumerate(sw.slices(), start=1):
        s = compute_slice(sw, r, w, phi, threads=threads)
        for k in VARIABLES_3D:
            arrays[k][lead] = s[k]
        for k in COUNTS:
            counts[k] += s[k]
        if progress:
            progress(done, total)
    undetermined = float(np.mean(arrays["state"] == 3))
    return _dataset(sw, arrays, _attrs(sw, counts, time.perf_counter() - t0, undetermined))


# --------------------------------------------------------------------------- Zarr, by slice


def _params_json(sw: Sweep3D) -> str:
    return json.dumps(json_attrs(sw.params()), sort_keys=True)


def _template(sw: Sweep3D) -> Any:
    """The store's Dataset before any slice: fill values (written, so that a slice not
    yet computed reads as state -1 and NaN), one Zarr chunk per slice."""
    import dask.array as da

    chunks = (1,) * len(sw.lead_shape) + sw.planar.base.shape
    arrays = {k: da.full(sw.shape, FILL_3D[k], dtype=DTYPE_3D[k], chunks=chunks)
              for k in VARIABLES_3D}
    attrs = _attrs(sw, dict.fromkeys(COUNTS, 0), 0.0, 0.0)
    attrs.update(complete=False, tetherdyn_sweep3d=_params_json(sw))
    return _dataset(sw, arrays, json_attrs(attrs))


def _book(n: int) -> Any:
    import xarray as xr

    return xr.Dataset({"done": ("slice", np.zeros(n, np.int8)),
                       "counts": (("slice", "count"), np.zeros((n, len(COUNTS)), np.int64))},
                      attrs={"count": list(COUNTS)})


def _open_book(p: Path, sw: Sweep3D) -> Any:
    """The records of a store to resume, after checking it was made with these parameters."""
    import xarray as xr

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            root = xr.open_zarr(p, consolidated=False)
            book = xr.open_zarr(p, group=BOOK, consolidated=False).load()
    except Exception as exc:
        raise ValueError(f"cannot resume {str(p)!r}: not a readable 3-D sweep store "
                         f"({type(exc).__name__}); use --force to start again") from None
    stored = root.attrs.get("tetherdyn_sweep3d")
    grids_equal = all(name in root.coords and root[name].shape == values.shape
                      and np.array_equal(root[name].values, values)
                      for name, (_, values, _) in _coords(sw).items())
    if stored != _params_json(sw) or not grids_equal:
        raise ValueError(f"cannot resume {str(p)!r}: it was made with different parameters "
                         "or grids; use the same options, or --force to start again")
    return book


def _write_zarr(sw: Sweep3D, p: Path, *, resume: bool, threads: int | None,
                progress: ProgressFn | None) -> None:
    from tetherdyn.files import atomic as io

    total = math.prod(sw.lead_shape)
    exists = p.exists()
    swap = exists and not resume
    target = io.temp_sibling(p, "build") if swap else p
    if resume and exists:
        book = _open_book(p, sw)
        done = book["done"].values.astype(bool)
        counts = book["counts"].values.astype(np.int64)
    else:
        tmp = target if swap else io.temp_sibling(p, "new")
        try:
            encoding = {name: {"_FillValue": None} for name in _coords(sw)}
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                _template(sw).to_zarr(tmp, mode="w-", encoding=encoding,
                                      consolidated=False)
                _book(total).to_zarr(tmp, group=BOOK, mode="w-", consolidated=False,
                                     encoding={"done": {"chunks": (1,)},
                                               "counts": {"chunks": (1, len(COUNTS))}})
            if not swap:
                os.rename(tmp, p)
        except BaseException:
            import shutil

            shutil.rmtree(tmp, ignore_errors=True)
            raise
        done = np.zeros(total, bool)
        counts = np.zeros((total, len(COUNTS)), np.int64)
    import xarray as xr

    t0 = time.perf_counter()
    try:
        if progress:
            progress(int(done.sum()), total)
        for k, (lead, r, w, phi) in enumerate(sw.slices()):
            if done[k]:
                continue
            s = compute_slice(sw, r, w, phi, threads=threads)
            region = {d: slice(i, i + 1) for d, i in zip(sw.lead_dims, lead, strict=True)}
            region.update(c=slice(None), theta0=slice(None))
            one = (1,) * len(lead)
            part = xr.Dataset({v: (sw.dims, s[v].reshape(one + s[v].shape))
                               for v in VARIABLES_3D})
            counts[k] = [s[c] for c in COUNTS]
            rec = xr.Dataset({"done": ("slice", np.ones(1, np.int8)),
                              "counts": (("slice", "count"), counts[k:k + 1])})
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                part.to_zarr(target, region=region, consolidated=False)
                rec.to_zarr(target, group=BOOK, region={"slice": slice(k, k + 1)},
                            consolidated=False)
            done[k] = True
            if progress:
                progress(int(done.sum()), total)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            state = xr.open_zarr(target, consolidated=False)["state"]
            undetermined = float((state == 3).mean().compute())
            attrs = _attrs(sw, dict(zip(COUNTS, (int(x) for x in counts.sum(axis=0)),
                                        strict=True)), time.perf_counter() - t0, undetermined)
            attrs.update(complete=True, resumed=bool(resume and exists),
                         tetherdyn_sweep3d=_params_json(sw))
            xr.Dataset(attrs=json_attrs(attrs)).to_zarr(target, mode="a", consolidated=True)
        if swap:
            io.replace_dir(target, p)
    except BaseException:
        if swap:  # the old store is untouched; the half-made new one is worth nothing
            import shutil

            shutil.rmtree(target, ignore_errors=True)
        raise


def check_output(out: str | os.PathLike[str], *, resume: bool, force: bool) -> Path:
    """Check a 3-D sweep's output before any work.

    Parameters
    ----------
    out
        A .nc or .zarr path.
    resume, force
        Continue an interrupted .zarr store / replace an existing output.

    Returns
    -------
    pathlib.Path
        The checked path.

    Raises
    ------
    ValueError
        For a wrong suffix, an existing output without ``force`` or ``resume``, a folder
        that is not a Zarr store, or ``resume`` with ``force`` or with a .nc file.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep import check_output
    >>> check_output("s.nc", resume=True, force=False)
    Traceback (most recent call last):
    ...
    ValueError: only .zarr sweeps can be resumed; 's.nc' is not a .zarr store
    """
    from .spatial_phi import check_out

    p = Path(out)
    if resume and force:
        raise ValueError("--resume and --force contradict each other: choose one")
    if resume and p.suffix.lower() != ".zarr":
        raise ValueError(f"only .zarr sweeps can be resumed; {str(p)!r} is not a .zarr store")
    return check_out(str(p), force or resume)


def sweep(theta0: Any, c: Any, ratio: Any, omega0: Any = 0.0, *, phi0: Any = 0.0,
          phi_rate0: float = 0.0, law: str = "exponential", hold: float | None = None,
          step: float = DEFAULT_STEP, margin: float = DEFAULT_MARGIN, stop_ramp: float = 0.0,
          threads: int | None = None, out: str | os.PathLike[str] | None = None,
          resume: bool = False, force: bool = False, progress: ProgressFn | None = None,
          max_steps: float | None = limits.MAP_MAX_STEPS,
          notify: Callable[[str], None] | None = None) -> Any:
    """Sweep theta0 x c~ x R x omega0 x phi0 with the 3-D dumbbell; an ``xarray.Dataset``.

    Engines: local only (threads; module docstring). Slices in the plane (phi0 = 0,
    phi_rate0 = 0) equal the planar sweep's (:func:`tetherdyn.maps.engines.sweep`), the
    others the 3-D map's (:func:`tetherdyn.maps.spatial.spatial_map`) at their phi0.

    Parameters
    ----------
    theta0, c
        Initial in-plane angles (rad) and reel rates c~ (one sign, that of ln R; none 0),
        1-D.
    ratio, omega0, phi0
        R = L_i / L_f (!= 1), the initial rate d theta / d tau and the out-of-plane start
        (rad, in [-pi/2, pi/2]): each a scalar (an attr) or a 1-D array of distinct values
        (a dimension).
    phi_rate0
        Initial d phi / d tau of every cell.
    law, stop_ramp
        Length law ("exponential" or "uniform") and smooth-stop duration (nondimensional).
    hold
        Hold after the reel-in of the 3-D cells (nondimensional; default
        :data:`tetherdyn.maps.spatial.DEFAULT_HOLD`, 20 pi), ended at the first passage.
    step, margin
        Fast-pass step and the band around E3 = 3/2 whose cells are refined.
    threads
        Local threads (None: all cores).
    out
        None (in memory), a .nc file (written at the end) or a .zarr store (written slice
        by slice; ``resume`` continues an interrupted one); checked before any work.
    resume, force
        Continue an interrupted .zarr store / replace an existing output.
    progress
        Called as ``progress(done, total)`` in slices.
    max_steps
        Cap on the estimated work (:func:`make_sweep3d`; None: no cap).
    notify
        Called with one line before the 3-D kernels' first call in a process (a compile
        or cache load of seconds, before the first slice;
        :func:`tetherdyn.maps.spatial_engine.load_kernels`).

    Returns
    -------
    xarray.Dataset
        Dims ("ratio", "omega0", "phi0", "c", "theta0"), the scalar ones left out;
        variables energy (E3), state (int8: 0 oscillating, 1/2 spinning prograde /
        retrograde, 3 undetermined), amplitude (rad), tumbled, uncertain, phi_end (rad);
        coordinates with CF attrs (phi0 in rad and phi0_deg in degrees); the planar
        sweep's CF global attrs, the 3-D parameters and the counts.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps.spatial_sweep import sweep
    >>> ds = sweep([-1.0, 0.2, 1.2], [0.3, 0.5], [5.0, 10.0], phi0=np.radians([0, 40]))
    >>> dict(ds.sizes)
    {'ratio': 2, 'phi0': 2, 'c': 2, 'theta0': 3}
    >>> ds.phi0_deg.values.tolist(), ds.state.sel(ratio=10.0).values.tolist()
    ([0.0, 40.0], [[[1, 0, 2], [1, 1, 2]], [[1, 1, 2], [1, 1, 2]]])
    """
    if threads is not None and (isinstance(threads, bool) or not
                                1 <= int(threads) <= limits.MAX_THREADS):
        raise ValueError(f"threads must be from 1 to {limits.MAX_THREADS}, got {threads!r}")
    is_zarr = out is not None and str(out).lower().endswith(".zarr")
    if out is None and (resume or force):
        raise ValueError("resume and force need an output (out)")
    p = check_output(out, resume=resume, force=force) if out is not None else None
    from .api import memory_cells

    sw = make_sweep3d(theta0, c, ratio, omega0, phi0, phi_rate0=phi_rate0, law=law,
                      hold=hold, step=step, margin=margin, stop_ramp=stop_ramp,
                      max_cells=None if is_zarr else memory_cells(), max_steps=max_steps)
    if not all(sw.in_plane(float(x)) for x in sw.phis):
        from .spatial_engine import load_kernels

        load_kernels(notify)
    if p is None:
        return compute_in_memory(sw, threads=threads, progress=progress)
    import xarray as xr

    from tetherdyn.files import atomic as io
    from tetherdyn.files import locks

    with locks.exclusive(p, lambda m: warnings.warn(m, stacklevel=3)):
        if not is_zarr:
            io.write_netcdf(compute_in_memory(sw, threads=threads, progress=progress), p)
            with xr.open_dataset(p, engine=io.NETCDF_ENGINE) as ds:
                return ds.load()
        _write_zarr(sw, p, resume=resume, threads=threads, progress=progress)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with xr.open_zarr(p, consolidated=True) as ds:
            return ds.load()


def summary(ds: Any, out: str) -> dict[str, Any]:
    """The figures of a 3-D sweep a user wants first, for the CLI.

    Parameters
    ----------
    ds
        A 3-D sweep (:func:`sweep`).
    out
        Where it was written.

    Returns
    -------
    dict
        out, cells, the share of each state, the counts and seconds, shape and dims.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep import summary, sweep
    >>> s = summary(sweep([0.2, 1.2], [0.3], 10.0, phi0=[0.0, 0.05]), "s.nc")
    >>> s["cells"], s["oscillating_fraction"], s["dims"]
    (4, 0.5, ['phi0', 'c', 'theta0'])
    """
    state = ds["state"].values
    cells = int(state.size)
    return {"out": str(out), "cells": cells,
            **{f"{name}_fraction": float(np.sum(state == k)) / cells
               for k, name in enumerate(STATE_MEANINGS_3D.split())},
            "uncertain": int(ds["uncertain"].values.sum()),
            **{k: ds.attrs[k] for k in ("seconds", *COUNTS, "hold", "planar_slices")
               if k in ds.attrs},
            "shape": [int(x) for x in state.shape], "dims": list(ds["state"].dims)}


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
    >>> from tetherdyn.maps.spatial_sweep import parse_angles
    >>> [round(float(x), 6) for x in parse_angles("--phi0", "0:2deg:3")]
    [0.0, 0.017453, 0.034907]
    >>> parse_angles("--phi0", "0.1, 1deg")
    [0.1, 0.017453292519943295]
    """
    text = str(text).strip()
    shown = _checks.shorten(text)

    def angle(x: str) -> float:
        word, scale = x.strip().lower(), 1.0
        for suffix, factor in (("deg", math.pi / 180.0), ("rad", 1.0)):
            if word.endswith(suffix):
                word, scale = word[: -len(suffix)].strip(), factor
                break
        try:
            v = float(word)
        except ValueError:
            v = math.nan
        if not math.isfinite(v):
            raise ValueError(f"{name}: {x.strip()!r} is not an angle (a finite number in rad, "
                             "or e.g. 12deg; use A:B:N, a,b,c or one value)")
        return v * scale

    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValueError(f"{name}: {shown!r} must be A:B:N")
        n_text = parts[2].strip()
        if not re.fullmatch(r"[0-9]{1,9}", n_text) or int(n_text) < 1:
            raise ValueError(f"{name}: N in {shown!r} must be an integer from 1 to "
                             f"{limits.MAX_SWEEP_VALUES:,}")
        return _checks.grid(name, angle(parts[0]), angle(parts[1]), int(n_text),
                            limits.MAX_SWEEP_VALUES)
    if "," in text:
        items = [x for x in text.split(",") if x.strip()]
        if not items:
            raise ValueError(f"{name}: {shown!r} has no values; give A:B:N, a,b,c or one")
        if len(items) > limits.MAX_SWEEP_VALUES:
            raise ValueError(f"{name}: {len(items):,} values, more than "
                             f"{limits.MAX_SWEEP_VALUES:,} (one map each)")
        return [angle(x) for x in items]
    return angle(text)


def run_cli(phi0_text: str, theta0: Any, c: Any, ratio: Any, omega0: Any, *, law: str,
            criterion: str, hold: float | None, stop_ramp: float, max_steps: float | None,
            out: str, resume: bool, force: bool, chunks: Any, threads: int | None,
            scheduler: str | None, workers: int | None, progress: ProgressFn | None,
            notify: Callable[[str], None] | None = None) -> dict[str, Any]:
    """``tetherdyn sweep --phi0 ...``: refuse what the 3-D sweep does not take, run it,
    and return its :func:`summary`.

    Parameters
    ----------
    phi0_text
        The ``--phi0`` values (:func:`parse_angles`).
    theta0, c, ratio, omega0, law, hold, stop_ramp, max_steps, out, resume, force, threads
        As :func:`sweep`.
    criterion, chunks, scheduler, workers
        The planar sweep's options: only their defaults are accepted.
    progress
        Per-slice progress.
    notify
        The line before the 3-D kernels' first call (:func:`sweep`).

    Returns
    -------
    dict
        :func:`summary`.

    Raises
    ------
    ValueError
        For an option the 3-D sweep does not take, or bad input.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_sweep import run_cli
    >>> run_cli("0.1", [0.1], [0.3], 10.0, 0.0, law="exponential", criterion="energy",
    ...         hold=None, stop_ramp=0.0, max_steps=None, out="s.nc", resume=False,
    ...         force=False, chunks=None, threads=None, scheduler="tcp://h:1", workers=None,
    ...         progress=None)
    Traceback (most recent call last):
    ...
    ValueError: a 3-D sweep (--phi0) does not take --scheduler (it runs on local threads only)
    """
    unsupported = [name for name, on in (
        ("--criterion sign-change", criterion != "energy"),
        ("--scheduler", scheduler is not None), ("--workers", workers is not None),
        ("--chunks (one chunk per slice)", chunks is not None)) if on]
    if unsupported:
        raise ValueError(f"a 3-D sweep (--phi0) does not take {', '.join(unsupported)} (it "
                         "runs on local threads only)")
    phi0 = parse_angles("--phi0", phi0_text)
    ds = sweep(theta0, c, ratio, omega0, phi0=phi0, law=law, hold=hold, stop_ramp=stop_ramp,
               threads=threads, out=out, resume=resume, force=force, progress=progress,
               max_steps=max_steps, notify=notify)
    return summary(ds, out)


#: The 3-D sweep under the name the package exports (``tetherdyn.maps.sweep3d``).
sweep3d = sweep
