"""The Zarr store's layout and the checks made on a folder before writing into it: what a
folder is (:func:`store_kind`), whether tetherdyn may write there at all
(:func:`check_replaceable`), whether a store can be resumed with a sweep
(:func:`check_existing`), and what killed runs left beside an output (:func:`clean_stale`).
The first and the last serve every map writer, planar and 3-D (through
:func:`tetherdyn.maps.outputs.claim`).

Layout (version :data:`LAYOUT`): one Zarr array per variable and coordinate
(:mod:`tetherdyn.maps.schema`), and the bookkeeping group :data:`BOOK` with one
``chunk_stats`` record per storage chunk (:data:`STATS`: done flag, then the fields of
:class:`~.block.ChunkCounts`) and the parameters a resume must match.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn.files import atomic as io
from tetherdyn.files.jsonable import json_attrs

from .block import ChunkCounts
from .schema import VARIABLES, coords
from .spec import SweepSpec

#: A chunk record: done flag, then the chunk's counts and checksum.
STATS = ("done", *ChunkCounts.names())
#: the root attr that marks a folder as a tetherdyn store, and the store layout's version
#: (2: one chunk_stats record per Zarr chunk, with a checksum; 3: the bookkeeping in its own
#: group, consolidated metadata once complete)
MARKER, LAYOUT = "tetherdyn_store", 3
#: the group that holds a store's bookkeeping (chunk records, the parameters to resume
#: with), out of the Dataset that ``xarray.open_zarr`` shows
BOOK = "tetherdyn"
STATS_ARRAY = f"{BOOK}/chunk_stats"
#: names a store's folder may hold (its arrays and metadata; the 3-D maps' and sweeps'
#: phi_end and phi0 coordinates among them)
MEMBERS = frozenset({"zarr.json", *VARIABLES, "c", "theta0", "ratio", "omega0", BOOK,
                     "phi_end", "phi0", "phi0_deg"})
#: how the ``model`` attr of every 3-D map and sweep tetherdyn writes begins (with
#: ``tetherdyn_version``, what marks their stores as tetherdyn's; they carry no MARKER)
MODEL_3D = "3-D dumbbell"

Notify = Callable[[str], None]


def store_kind(p: Path) -> str:
    """What is at ``p``.

    Parameters
    ----------
    p : pathlib.Path

    Returns
    -------
    str
        "absent", "empty" (folder), "tetherdyn" (a store tetherdyn made: a planar map or
        sweep, or a 3-D map or sweep), "damaged" (a folder of nothing but store members
        whose root metadata is unreadable), "file" or "foreign" (a folder tetherdyn did not
        make).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> store_kind(pathlib.Path(tempfile.mkdtemp())), store_kind(pathlib.Path("/nonexistent"))
    ('empty', 'absent')
    """
    if not p.exists():
        return "absent"
    if not p.is_dir():
        return "file"
    entries = {e.name for e in p.iterdir() if not e.name.endswith(".partial")}
    if not entries:
        return "empty"
    try:
        attrs = json.loads((p / "zarr.json").read_text()).get("attributes", {})
        if attrs.get(MARKER) or ("tetherdyn_version" in attrs and (
                "sweep_params" in attrs or str(attrs.get("model", "")).startswith(MODEL_3D))):
            return "tetherdyn"
    except (OSError, ValueError, AttributeError):
        pass
    if entries <= MEMBERS and any((p / e / "zarr.json").exists() for e in entries):
        return "damaged"
    return "foreign"


def check_replaceable(p: Path) -> None:
    """Refuse a .zarr target that tetherdyn may never write into or replace, even with
    ``--force``: a file, or a folder tetherdyn did not make.

    Parameters
    ----------
    p : pathlib.Path
        The target.

    Raises
    ------
    ValueError
        Naming what is there and what to do.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> check_replaceable(pathlib.Path(tempfile.mkdtemp()))  # an empty folder may be filled
    """
    kind = store_kind(p)
    if kind == "file":
        raise ValueError(f"{str(p)!r} is a file, not a Zarr store (a folder); tetherdyn "
                         "never replaces it: remove or rename it yourself")
    if kind == "foreign":
        raise ValueError(
            f"{str(p)!r} is a folder that tetherdyn did not make (no tetherdyn metadata in "
            "its zarr.json); tetherdyn never deletes or writes into it: remove or rename it "
            "yourself, or choose another --out")


def check_existing(p: Path, sw: SweepSpec, *, resume: bool) -> None:
    """Refuse an existing .zarr target that tetherdyn may not resume or replace.

    Parameters
    ----------
    p : pathlib.Path
        The target.
    sw : SweepSpec
        The sweep to write: a resume must match its parameters and grid.
    resume : bool
        Whether the store is to be resumed.

    Raises
    ------
    ValueError
        A file, a folder tetherdyn did not make, or (``resume``) a store made with other
        parameters or damaged.

    Examples
    --------
    >>> import pathlib
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> check_existing(pathlib.Path("/nonexistent.zarr"), make_sweep([0.1], [0.3], 10.0),
    ...                resume=False)
    """
    check_replaceable(p)
    if resume and store_kind(p) in ("tetherdyn", "damaged"):
        _check_resumable(p, sw)


def _damaged(p: Path, what: str, exc: BaseException | None = None) -> ValueError:
    why = f" ({type(exc).__name__}: {exc})" if exc is not None else ""
    return ValueError(f"cannot resume {str(p)!r}: {what} is damaged or missing{why}; use "
                      "--force to start again")


def _check_resumable(p: Path, sw: SweepSpec) -> None:
    import zarr

    root = p / "zarr.json"
    try:
        attrs = json.loads(root.read_text())["attributes"]
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise _damaged(p, str(root), exc) from None
    if attrs.get(MARKER) is None and str(attrs.get("model", "")).startswith(MODEL_3D):
        raise ValueError(f"cannot resume {str(p)!r}: it holds a 3-D map or sweep written "
                         "by an older tetherdyn (before the 3-D maps' chunk records); use "
                         "--force to start again")
    stored_3d = str(attrs.get("model", "")).startswith(MODEL_3D)
    if stored_3d != (sw.base.model != "planar"):
        have, want = ("a 3-D", "a planar") if stored_3d else ("a planar", "a 3-D")
        raise ValueError(f"cannot resume {str(p)!r}: it holds {have} map or sweep, not "
                         f"{want} one; use the options that wrote it, or --force to start "
                         "again")
    if attrs.get(MARKER) != LAYOUT:
        raise ValueError(f"cannot resume {str(p)!r}: it was made by an older tetherdyn "
                         f"(store layout {attrs.get(MARKER)}, this one writes {LAYOUT}); use "
                         "--force to start again")
    group = zarr.open_group(str(p), mode="r", use_consolidated=False)
    wanted = json_attrs(sw.params())
    try:
        stored_params = dict(group[BOOK].attrs).get("sweep_params", {})
    except Exception as exc:
        raise _damaged(p, str(p / BOOK / "zarr.json"), exc) from None
    diff = [k for k, v in wanted.items() if stored_params.get(k) != v]
    diff += [k for k in stored_params if k not in wanted]
    if diff:  # before the arrays: other chunks or a grid give other shapes, not damage
        raise ValueError(
            f"cannot resume {str(p)!r}: it was made with different {', '.join(diff)}; "
            "use the same options, or --force to start again")
    stored = {}
    variables = sw.base.schema.variables
    for name in coords(sw):  # the grid first: another grid is not damage
        try:
            stored[name] = group[name][:]
        except Exception as exc:
            raise _damaged(p, f"the coordinate array {str(p / name)!r}", exc) from None
    diff = []
    for k, v in (("c", sw.base.c), ("theta0", sw.base.theta0)):
        if stored[k].shape != v.shape or not np.array_equal(stored[k], v):
            diff.append(f"{k} grid")
    if diff:
        raise ValueError(
            f"cannot resume {str(p)!r}: it was made with different {', '.join(diff)}; "
            "use the same options, or --force to start again")
    for name in (*variables, STATS_ARRAY):
        try:
            arr = group[name]
        except Exception as exc:
            raise _damaged(p, str(p / name / "zarr.json"), exc) from None
        want_shape = {**{k: sw.shape for k in variables},
                      STATS_ARRAY: (*sw.chunk_grid, len(STATS))}[name]
        if tuple(arr.shape) != tuple(want_shape):
            raise _damaged(p, str(p / name / "zarr.json"),
                           ValueError(f"shape {arr.shape}, expected {want_shape}"))


def clean_stale(p: Path, notify: Notify) -> None:
    """Remove (or, for a swap cut short, put back) what killed runs left beside ``p``.

    Only called with ``p``'s lock held: every run that makes such a sibling holds it, so
    each one found is from a run that is gone.

    Parameters
    ----------
    p : pathlib.Path
        The output.
    notify : callable
        Receives a one-line note for each sibling removed or put back.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> notes = []
    >>> clean_stale(pathlib.Path(tempfile.mkdtemp()) / "m.zarr", notes.append)
    >>> notes
    []
    """
    for tag, q in io.stale_siblings(p):
        if tag == "old" and not p.exists() and store_kind(q) in ("tetherdyn", "damaged"):
            os.rename(q, p)
            notify(f"put back {str(p)!r}, which a run killed during its swap had moved "
                   f"aside to {q.name!r}")
        elif q.is_dir() and not q.is_symlink():
            if store_kind(q) in ("tetherdyn", "damaged", "empty"):
                shutil.rmtree(q, ignore_errors=True)
                notify(f"removed {q.name!r}, left beside {str(p)!r} by a killed run")
        else:
            q.unlink(missing_ok=True)


def read_stats(stats: Any, grid: tuple[int, ...]) -> np.ndarray:
    """All chunk records; a record that cannot be read counts as not done (all zeros).

    Parameters
    ----------
    stats : zarr.Array or numpy.ndarray
        The ``chunk_stats`` array (chunk grid x :data:`STATS`).
    grid : tuple of int
        The chunk grid.

    Returns
    -------
    numpy.ndarray of int64

    Examples
    --------
    >>> import numpy as np
    >>> read_stats(np.ones((2, 1, len(STATS)), np.int64), (2, 1))[:, 0, 0].tolist()
    [1, 1]
    """
    try:
        return np.asarray(stats[...])
    except Exception:
        out = np.zeros(stats.shape, np.int64)
        for idx in np.ndindex(*grid):
            with contextlib.suppress(Exception):
                out[idx] = stats[idx]
        return out
