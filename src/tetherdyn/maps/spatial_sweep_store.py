"""The 3-D sweep's Zarr store, written slice by slice and resumable (its output checked
and locked by :func:`tetherdyn.maps.outputs.claim`).

Each finished slice is written into the store, then its record (done flag and counts, in
the store's :data:`BOOK` group), so an interrupted run keeps every finished slice and a
resume (same parameters) computes only the slices not yet done.
"""

from __future__ import annotations

import json
import math
import os
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn.files.jsonable import json_attrs

from .spatial_sweep_slices import compute_slice, sweep_attrs, sweep_coords, sweep_dataset
from .spatial_sweep_spec import COUNTS, DTYPE_3D, FILL_3D, VARIABLES_3D, ProgressFn, Sweep3D

#: The group of a 3-D sweep's Zarr store that holds the per-slice records.
BOOK = "tetherdyn"


def _params_json(sw: Sweep3D) -> str:
    return json.dumps(json_attrs(sw.params()), sort_keys=True)


def _template(sw: Sweep3D) -> Any:
    """The store's Dataset before any slice: fill values (written, so that a slice not
    yet computed reads as state -1 and NaN), one Zarr chunk per slice."""
    import dask.array as da

    chunks = (1,) * len(sw.lead_shape) + sw.planar.base.shape
    arrays = {k: da.full(sw.shape, FILL_3D[k], dtype=DTYPE_3D[k], chunks=chunks)
              for k in VARIABLES_3D}
    attrs = sweep_attrs(sw, dict.fromkeys(COUNTS, 0), 0.0, 0.0)
    attrs.update(complete=False, tetherdyn_sweep3d=_params_json(sw))
    return sweep_dataset(sw, arrays, json_attrs(attrs))


def _book(n: int) -> Any:
    import xarray as xr

    return xr.Dataset({"done": ("slice", np.zeros(n, np.int8)),
                       "counts": (("slice", "count"), np.zeros((n, len(COUNTS)), np.int64))},
                      attrs={"count": list(COUNTS)})


def open_book(p: Path, sw: Sweep3D) -> Any:
    """The records of a store to resume, after checking it was made with these parameters
    (read only: :func:`tetherdyn.maps.spatial_sweep.sweep` calls it before taking the lock
    too, so that a mismatch is refused before anything is touched)."""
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
                      for name, (_, values, _) in sweep_coords(sw).items())
    if stored != _params_json(sw) or not grids_equal:
        raise ValueError(f"cannot resume {str(p)!r}: it was made with different parameters "
                         "or grids; use the same options, or --force to start again")
    return book


def write_zarr(sw: Sweep3D, p: Path, *, resume: bool, threads: int | None,
               progress: ProgressFn | None) -> None:
    """Compute the slices not yet done into the Zarr store ``p``, each written as it ends.

    A new store (or one replacing ``p``, built beside it and swapped in at the end) starts
    as the fill-valued template; ``resume`` continues ``p`` after checking its parameters.
    ``threads`` and ``progress`` are as for :func:`tetherdyn.maps.spatial_sweep.sweep`.
    """
    from tetherdyn.files import atomic as io

    total = math.prod(sw.lead_shape)
    exists = p.exists()
    swap = exists and not resume
    target = io.temp_sibling(p, "build") if swap else p
    if resume and exists:
        book = open_book(p, sw)
        done = book["done"].values.astype(bool)
        counts = book["counts"].values.astype(np.int64)
    else:
        tmp = target if swap else io.temp_sibling(p, "new")
        try:
            encoding = {name: {"_FillValue": None} for name in sweep_coords(sw)}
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
            attrs = sweep_attrs(sw, dict(zip(COUNTS, (int(x) for x in counts.sum(axis=0)),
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
