"""The 3-D sweep's Zarr store, written slice by slice and resumable (its output checked
and locked by :func:`tetherdyn.maps.outputs.claim`).

Each finished slice is written into the store (one Zarr chunk per variable), then its
record (done flag, counts and a checksum of its data, one Zarr chunk per slice in the
store's :data:`BOOK` group, so a record is written whole or not at all), so an
interrupted run keeps every finished slice. A slice not yet written reads as the
variables' fill values (state -1: not computed, NaN), which the arrays carry as their Zarr
fill value. A resume (same parameters) checks every slice marked done against its
checksum, as the planar store checks its chunks (:mod:`tetherdyn.maps.store`, with the
same BLAKE2b checksum, :func:`tetherdyn.maps.schema.checksum`): a slice that is missing,
truncated or different is recomputed (a ``note:`` line, ``recomputed_chunks``), then the
slices not yet done are computed.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn.files.jsonable import cf_booleans, json_attrs

from .schema import STORED_DTYPE, checksum
from .spatial_sweep_slices import compute_slice, sweep_attrs, sweep_coords, sweep_dataset
from .spatial_sweep_spec import COUNTS, DTYPE_3D, FILL_3D, VARIABLES_3D, ProgressFn, Sweep3D

#: The group of a 3-D sweep's Zarr store that holds the per-slice records.
BOOK = "tetherdyn"
#: The fields of a slice's record (one row of the ``record`` array of :data:`BOOK`).
FIELDS = ("done", *COUNTS, "checksum")
#: The root attr with the store's layout version (2: fill values that mean "not
#: computed", one record per slice with a checksum; stores without it are refused on
#: resume, with the way out).
LAYOUT_ATTR, LAYOUT = "tetherdyn_sweep3d_layout", 2


def _params_json(sw: Sweep3D) -> str:
    return json.dumps(json_attrs(sw.params()), sort_keys=True)


def slice_checksum(data: Any) -> int:
    """BLAKE2b (8 bytes, as a signed int64) of a slice's variables as stored: the planar
    store's chunk checksum (:func:`tetherdyn.maps.schema.checksum`) of the planar variables,
    then phi_end.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps.schema import empty_arrays
    >>> a = {**empty_arrays((1, 2)), "phi_end": np.zeros((1, 2))}
    >>> slice_checksum(a) == slice_checksum({k: v.copy() for k, v in a.items()})
    True
    >>> slice_checksum(a) == slice_checksum({**a, "phi_end": np.ones((1, 2))})
    False
    """
    h = hashlib.blake2b(digest_size=8)
    h.update(checksum(data).to_bytes(8, "little", signed=True))
    h.update(np.ascontiguousarray(data["phi_end"], dtype=DTYPE_3D["phi_end"]).tobytes())
    return int.from_bytes(h.digest(), "little", signed=True)


def _template(sw: Sweep3D) -> Any:
    """The store's Dataset before any slice, one Zarr chunk per slice (its arrays are
    never computed: only the metadata and coordinates are written)."""
    import dask.array as da

    chunks = (1,) * len(sw.lead_shape) + sw.planar.base.shape
    arrays = {k: da.full(sw.shape, FILL_3D[k], dtype=DTYPE_3D[k], chunks=chunks)
              for k in VARIABLES_3D}
    attrs = sweep_attrs(sw, dict.fromkeys(COUNTS, 0), 0.0, 0.0)
    attrs.update(complete=False, tetherdyn_sweep3d=_params_json(sw))
    attrs[LAYOUT_ATTR] = LAYOUT
    return cf_booleans(sweep_dataset(sw, arrays, json_attrs(attrs)))  # booleans as flags


def _book(n: int) -> Any:
    import xarray as xr

    return xr.Dataset({"record": (("slice", "field"), np.zeros((n, len(FIELDS)), np.int64))},
                      attrs={"field": list(FIELDS)})


def _damaged(p: Path, what: str) -> ValueError:
    return ValueError(f"cannot resume {str(p)!r}: {what} is damaged or missing; use --force "
                      "to start again")


def open_book(p: Path, sw: Sweep3D) -> np.ndarray:
    """The slice records of a store to resume (slices x :data:`FIELDS`), after checking it
    was made with these parameters and has every array (read only:
    :func:`tetherdyn.maps.spatial_sweep.sweep` calls it before taking the lock too, so that
    a mismatch or a damaged store is refused before anything is touched).

    A record that cannot be read counts as not done (its slice is recomputed)."""
    import xarray as xr

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            root = xr.open_zarr(p, consolidated=False, mask_and_scale=False)
    except Exception as exc:
        raise ValueError(f"cannot resume {str(p)!r}: not a readable 3-D sweep store "
                         f"({type(exc).__name__}); use --force to start again") from None
    stored = root.attrs.get("tetherdyn_sweep3d")
    if stored is None:
        raise ValueError(f"cannot resume {str(p)!r}: it is not a 3-D sweep store; use the "
                         "command that wrote it, or --force to start again")
    grids_equal = all(name in root.coords and root[name].shape == values.shape
                      and np.array_equal(root[name].values, values)
                      for name, (_, values, _) in sweep_coords(sw).items())
    if stored != _params_json(sw) or not grids_equal:
        raise ValueError(f"cannot resume {str(p)!r}: it was made with different parameters "
                         "or grids; use the same options, or --force to start again")
    if root.attrs.get(LAYOUT_ATTR) != LAYOUT:
        raise ValueError(f"cannot resume {str(p)!r}: it was made by an older tetherdyn "
                         "(no checksums of its slices); use --force to start again")
    for name in VARIABLES_3D:
        if name not in root.data_vars or root[name].shape != sw.shape:
            raise _damaged(p, f"the array {str(p / name)!r}")
    total = math.prod(sw.lead_shape)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            book = xr.open_zarr(p, group=BOOK, consolidated=False)
        record = book["record"]
        if record.shape != (total, len(FIELDS)):
            raise ValueError(record.shape)
    except Exception:
        raise _damaged(p, f"the slice record array {str(p / BOOK / 'record')!r}") from None
    out = np.zeros((total, len(FIELDS)), np.int64)
    for k in range(total):  # one file per record: a damaged one is a slice not done
        try:
            out[k] = record[k].values
        except Exception:
            out[k] = 0
    return out


def _verify(p: Path, sw: Sweep3D, records: np.ndarray) -> list[int]:
    """Slices marked done whose data is missing, damaged or not what was recorded."""
    import xarray as xr

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        root = xr.open_zarr(p, consolidated=False, mask_and_scale=False)
    failed = []
    for k, (lead, *_) in enumerate(sw.slices()):
        if not records[k, 0]:
            continue
        try:
            data = {v: root[v][lead].values for v in VARIABLES_3D}
            ok = slice_checksum(data) == records[k, -1]
        except Exception:
            ok = False
        if not ok:
            failed.append(k)
    return failed


def write_zarr(sw: Sweep3D, p: Path, *, resume: bool, threads: int | None,
               progress: ProgressFn | None, notify: Any = None) -> None:
    """Compute the slices not yet done into the Zarr store ``p``, each written as it ends.

    A new store (or one replacing ``p``, built beside it and swapped in at the end) starts
    as the template (metadata and coordinates: every slice reads as the fill values);
    ``resume`` continues ``p`` after checking its parameters and every finished slice's
    checksum (those that fail are recomputed, said through ``notify``). ``threads`` and
    ``progress`` are as for :func:`tetherdyn.maps.spatial_sweep.sweep`.
    """
    from tetherdyn.files import atomic as io

    total = math.prod(sw.lead_shape)
    exists = p.exists()
    swap = exists and not resume
    target = io.temp_sibling(p, "build") if swap else p
    failed: list[int] = []
    prior = 0.0  # seconds of computing already in the store (a complete one resumed)
    if resume and exists:
        prior = _prior_seconds(p)
        for q in p.rglob("*.partial"):  # what writes cut short by a kill left inside
            q.unlink(missing_ok=True)
        records = open_book(p, sw)
        failed = _verify(p, sw, records)
        if failed and notify is not None:
            notify(f"{len(failed)} of {int(records[:, 0].astype(bool).sum())} slice(s) marked "
                   f"done in {str(p)!r} failed verification (missing or damaged data) and "
                   "are recomputed")
        records[failed] = 0
    else:
        tmp = target if swap else io.temp_sibling(p, "new")
        try:
            encoding: dict[str, Any] = {name: {"_FillValue": None} for name in sweep_coords(sw)}
            encoding.update({k: {"fill_value": np.dtype(STORED_DTYPE.get(k, DTYPE_3D[k])).type(
                FILL_3D[k])} for k in VARIABLES_3D})
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                _template(sw).to_zarr(tmp, mode="w-", encoding=encoding, compute=False,
                                      consolidated=False)
                _book(total).to_zarr(tmp, group=BOOK, mode="w-", consolidated=False,
                                     encoding={"record": {"chunks": (1, len(FIELDS))}})
            if not swap:
                os.rename(tmp, p)
        except BaseException as exc:
            import shutil

            shutil.rmtree(tmp, ignore_errors=True)
            if isinstance(exc, OSError):
                raise _where(exc, p, swap) from exc
            raise
        records = np.zeros((total, len(FIELDS)), np.int64)
    import xarray as xr

    done = records[:, 0].astype(bool)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        raw = xr.open_zarr(target, consolidated=False, decode_cf=False)
        stored = {v: raw[v].dtype for v in STORED_DTYPE if v in raw}
    computing = prior  # seconds: the slices' computing and writing, this run's and before
    try:
        if progress:
            progress(int(done.sum()), total)
        for k, (lead, r, w, phi) in enumerate(sw.slices()):
            if done[k]:
                continue
            t1 = time.perf_counter()
            s = compute_slice(sw, r, w, phi, threads=threads)
            data = {v: np.asarray(s[v], dtype=DTYPE_3D[v]) for v in VARIABLES_3D}
            region = {d: slice(i, i + 1) for d, i in zip(sw.lead_dims, lead, strict=True)}
            region.update(c=slice(None), theta0=slice(None))
            one = (1,) * len(lead)
            # as stored: booleans int8 0/1 (a store made before issue 29 holds booleans)
            part = xr.Dataset({v: (sw.dims, data[v].reshape(one + data[v].shape).astype(
                stored.get(v, data[v].dtype))) for v in VARIABLES_3D})
            records[k] = [1, *(s[c] for c in COUNTS), slice_checksum(data)]
            rec = xr.Dataset({"record": (("slice", "field"), records[k:k + 1])})
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                part.to_zarr(target, region=region, consolidated=False)
                rec.to_zarr(target, group=BOOK, region={"slice": slice(k, k + 1)},
                            consolidated=False)
            done[k] = True
            computing += time.perf_counter() - t1
            if progress:
                progress(int(done.sum()), total)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            state = xr.open_zarr(target, consolidated=False)["state"]
            undetermined = float((state == 3).mean().compute())
            sums = records[:, 1:1 + len(COUNTS)].sum(axis=0)
            attrs = sweep_attrs(sw, dict(zip(COUNTS, (int(x) for x in sums), strict=True)),
                                computing, undetermined)
            attrs.update(complete=True, resumed=bool(resume and exists),
                         recomputed_chunks=len(failed), tetherdyn_sweep3d=_params_json(sw))
            attrs[LAYOUT_ATTR] = LAYOUT
            xr.Dataset(attrs=json_attrs(attrs)).to_zarr(target, mode="a", consolidated=True)
        if swap:
            io.replace_dir(target, p)
    except BaseException as exc:
        if swap:  # the old store is untouched; the half-made new one is worth nothing
            import shutil

            shutil.rmtree(target, ignore_errors=True)
        if isinstance(exc, OSError):  # Zarr's own errors (a full disk) name no path
            raise _where(exc, p, swap) from exc
        raise


def _where(exc: OSError, p: Path, swap: bool) -> OSError:
    """``exc`` naming the store and what is left of it (the planar store's words)."""
    what = exc.strerror or str(exc)
    if swap:
        return OSError(exc.errno, f"{what} while building the new {str(p)!r}; the old "
                       "store is unchanged")
    if p.exists():
        return OSError(exc.errno, f"{what} while writing {str(p)!r}; the store is kept: fix "
                       "the cause, then rerun with --resume")
    return OSError(exc.errno, f"{what} while creating {str(p)!r}; nothing was written")


def _prior_seconds(p: Path) -> float:
    """The ``seconds`` of computing a complete store already holds (0 for an incomplete
    one: an interrupted run records none), so that ``--resume`` adds its own to them."""
    try:
        attrs = json.loads((p / "zarr.json").read_text())["attributes"]
        seconds = float(attrs.get("seconds", 0.0)) if attrs.get("complete") is True else 0.0
    except (OSError, ValueError, KeyError, TypeError):
        return 0.0
    return seconds if math.isfinite(seconds) and seconds >= 0.0 else 0.0
