"""Files: output-path checks and atomic writes (time series, NetCDF, output folders).

Every file is written to a temporary sibling and moved into place with :func:`os.replace`,
so a reader never sees a half-written file and an interrupted write leaves nothing behind.
A folder of outputs (figures, a report) is built in a temporary sibling folder and moved into
place at the end (:func:`staging_dir`); a Zarr store is swapped in whole
(:func:`replace_dir`). Temporary siblings are named ``.<name>.tetherdyn-...`` so that a
later run holding the output's lock can tell its own leftovers from a user's files. A folder
is never deleted to make room for a file.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import json
import math
import os
import re
import shutil
import sys
import tempfile
import uuid
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tetherdyn._version import __version__

if TYPE_CHECKING:  # a type only: files sit below dynamics and never import it
    from tetherdyn.dynamics.trajectory import SimulationResult

NETCDF_ENGINE = "h5netcdf"
#: the token in every temporary sibling's name (``.<name>.tetherdyn-<tag>-<pid>-<hex>``)
TEMP_TOKEN = "tetherdyn-"
#: free space kept in reserve beyond an output's estimated size (file-system metadata and
#: whatever else writes there meanwhile), bytes
SPACE_RESERVE = 1 << 20


def temp_sibling(dest: Path, tag: str) -> Path:
    """A fresh temporary name beside ``dest`` that :func:`stale_siblings` recognises.

    Parameters
    ----------
    dest : pathlib.Path
        The output the temporary stands in for.
    tag : str
        What kind of temporary (``"tmp"``, ``"old"``, ...).

    Returns
    -------
    pathlib.Path
        A hidden name in ``dest``'s folder (not created).

    Examples
    --------
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import temp_sibling
    >>> temp_sibling(Path("out/map.nc"), "tmp").name.startswith(".map.nc.tetherdyn-tmp-")
    True
    """
    return dest.with_name(f".{dest.name}.{TEMP_TOKEN}{tag}-{os.getpid()}-"
                          f"{uuid.uuid4().hex[:8]}")


def stale_siblings(dest: Path) -> list[tuple[str, Path]]:
    """(tag, path) of every temporary sibling of ``dest`` that tetherdyn named.

    Only a caller that holds ``dest``'s lock may treat them as stale: every run that
    creates one holds that lock while it exists.

    Parameters
    ----------
    dest : pathlib.Path
        The output.

    Returns
    -------
    list of (str, pathlib.Path)
        The tag and path of each temporary sibling found.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import stale_siblings, temp_sibling
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     temp_sibling(Path(tmp) / "map.nc", "tmp").touch()
    ...     [tag for tag, _ in stale_siblings(Path(tmp) / "map.nc")]
    ['tmp']
    """
    pattern = re.compile(rf"\.{re.escape(dest.name)}\.{TEMP_TOKEN}([a-z]+)-\d+-[0-9a-z_]+"
                         r"(\.tmp)?")
    parent = dest.parent if str(dest.parent) else Path(".")
    found = []
    with contextlib.suppress(OSError):
        for q in parent.iterdir():
            m = pattern.fullmatch(q.name)
            if m:
                found.append((m.group(1), q))
    return sorted(found)


def _first_existing(p: Path) -> Path:
    q = p
    while not q.exists() and q != q.parent:
        q = q.parent
    return q


def check_output(path: str | os.PathLike[str], suffixes: Sequence[str], *,
                 force: bool = False, dir_ok: bool = False) -> Path:
    """Check an output path before any work: allowed suffix, writable folder, no clobber.

    An existing folder is never replaced by a file (``dir_ok`` for outputs that are
    folders, such as Zarr stores, whose replacement their writer checks).

    Parameters
    ----------
    path : str or os.PathLike
        The output path.
    suffixes : sequence of str
        The allowed suffixes (``".csv"``, ``".nc"``, ...).
    force : bool
        Allow replacing an existing output.
    dir_ok : bool
        The output is a folder (a Zarr store), which may exist.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        A wrong suffix, an existing output without ``force``, or a folder that cannot be
        written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import check_output
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     check_output(Path(tmp) / "run.csv", (".csv", ".nc")).name
    'run.csv'
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in suffixes:
        raise ValueError(
            f"output {str(p)!r} must end in one of {', '.join(suffixes)} "
            f"(got {suffix or 'no suffix'!r})"
        )
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        blocker = _first_existing(parent)
        if blocker.exists() and not blocker.is_dir():
            raise ValueError(f"cannot write {str(p)!r}: {str(blocker)!r} is a file, not a "
                             "folder")
        raise ValueError(f"output folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"output folder {str(parent)!r} is not writable")
    if p.is_dir() and not p.is_symlink() and not dir_ok:
        raise ValueError(f"output {str(p)!r} is a folder; tetherdyn never replaces a folder "
                         "with a file: remove or rename it yourself")
    if p.exists() and not force:
        raise ValueError(f"output {str(p)!r} exists; pass --force to overwrite it")
    probe_writable(parent)
    return p


def check_space(folder: Path, needed: int, what: str) -> None:
    """Refuse now if ``folder``'s file system has less than ``needed`` bytes (+ reserve).

    Parameters
    ----------
    folder : pathlib.Path
        Where the output goes.
    needed : int
        Bytes it needs.
    what : str
        The output, for the message.

    Returns
    -------
    None

    Raises
    ------
    OSError
        Not enough free space.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import check_space
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     check_space(Path(tmp), 1000, "a small map")
    """
    free = shutil.disk_usage(folder).free
    if needed + SPACE_RESERVE > free:
        raise ValueError(
            f"{what} needs about {needed / 1e6:.3g} MB but only {free / 1e6:.3g} MB are free "
            f"in {str(folder)!r}; free some space or write elsewhere")


def probe_writable(folder: Path) -> None:
    """Create and remove a file in ``folder``: the only sure test that it is writable
    (``os.access`` says yes to root everywhere, even on read-only or pseudo file systems).

    Parameters
    ----------
    folder : pathlib.Path
        The folder to test.

    Returns
    -------
    None

    Raises
    ------
    ValueError
        ``folder`` cannot be written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import probe_writable
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     probe_writable(Path(tmp))
    """
    try:
        fd, probe = tempfile.mkstemp(prefix=".tetherdyn-", suffix=".probe", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ValueError(f"cannot write in {str(folder)!r}: {exc.strerror}") from None


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it onto ``path`` only on success.

    Works for files and for folders (Zarr stores). On any exception the temporary is removed
    and the destination is left as it was.

    Parameters
    ----------
    path : str or os.PathLike
        The destination.

    Yields
    ------
    pathlib.Path
        The temporary to write.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import atomic_path
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     with atomic_path(Path(tmp) / "a.txt") as part:
    ...         _ = part.write_text("done")
    ...     sorted(p.name for p in Path(tmp).iterdir())
    ['a.txt']
    """
    dest = Path(path)
    if dest.is_dir() and not dest.is_symlink():
        raise ValueError(f"{str(dest)!r} is a folder; tetherdyn never replaces a folder "
                         "with a file: remove or rename it yourself")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{dest.name}.{TEMP_TOKEN}file-{os.getpid()}-",
                                    suffix=".tmp", dir=dest.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    tmp.unlink()
    try:
        yield tmp
        os.replace(tmp, dest)
    except BaseException:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        elif tmp.exists():
            tmp.unlink()
        raise


def write_netcdf(ds: Any, path: str | os.PathLike[str]) -> None:
    """Write ``ds`` to ``path`` atomically, checking the free space first.

    The file is made in memory and written with plain file I/O, so a full disk is one
    :class:`OSError` (the temporary removed, ``path`` untouched), never an error inside
    HDF5 (whose tracebacks and crash at exit a full disk otherwise causes).

    Parameters
    ----------
    ds : xarray.Dataset
        The data.
    path : str or os.PathLike
        The ``.nc`` file.

    Returns
    -------
    None

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import xarray as xr
    >>> from tetherdyn.files.atomic import NETCDF_ENGINE, write_netcdf
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     write_netcdf(xr.Dataset({"x": ("i", [1.0, 2.0])}), Path(tmp) / "x.nc")
    ...     with xr.open_dataset(Path(tmp) / "x.nc", engine=NETCDF_ENGINE) as ds:
    ...         ds["x"].values.tolist()
    [1.0, 2.0]
    """
    dest = Path(path)
    # CF: coordinates have no missing values, so no _FillValue on them
    encoding = {name: {"_FillValue": None} for name in ds.coords}
    data = ds.to_netcdf(engine=NETCDF_ENGINE, encoding=encoding)
    check_space(dest.parent if str(dest.parent) else Path("."), len(data),
                f"the NetCDF file {str(dest)!r}")
    try:
        with atomic_path(dest) as tmp, open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except OSError as exc:
        raise OSError(exc.errno, f"cannot write {str(dest)!r} ({exc.strerror}); nothing was "
                      "written") from None


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2(RENAME_EXCHANGE)``); False if the OS
    or the file system cannot."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def replace_dir(new: Path, dest: Path) -> None:
    """Put folder ``new`` in the place of ``dest`` (which the caller may replace) and
    delete the old ``dest``.

    Atomic where the OS can exchange two paths; else ``dest`` is renamed aside, ``new``
    in, and the old one deleted (a run killed between the two renames leaves the old one
    as ``.<name>.tetherdyn-old-...``, which the next run under the lock puts back).

    Parameters
    ----------
    new : pathlib.Path
        The finished folder.
    dest : pathlib.Path
        The folder it replaces (existing).

    Returns
    -------
    None

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import replace_dir
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     new, dest = Path(tmp) / "new", Path(tmp) / "dest"
    ...     new.mkdir(); dest.mkdir(); _ = (new / "f").write_text("1")
    ...     replace_dir(new, dest)
    ...     [p.name for p in dest.iterdir()], new.exists()
    (['f'], False)
    """
    if not dest.exists():
        os.rename(new, dest)
    elif _exchange(new, dest):
        shutil.rmtree(new)
    else:
        old = temp_sibling(dest, "old")
        os.rename(dest, old)
        try:
            os.rename(new, dest)
        except BaseException:
            os.rename(old, dest)
            raise
        shutil.rmtree(old)


@contextlib.contextmanager
def staging_dir(dest: str | os.PathLike[str], *, first: str = "index.html") -> Iterator[Path]:
    """Yield an empty temporary folder beside ``dest``; on success move it into place.

    An absent or empty ``dest`` is replaced by the folder in one rename. Into a non-empty
    ``dest`` (the caller checked ``--force``) the new files move one by one, replacing
    those of the same name and leaving others: ``first`` (the index) is deleted before and
    moved in last, so an index never captions figures of another run. On any exception
    the temporary folder (and any folder made for it) is removed, ``dest`` untouched.

    Parameters
    ----------
    dest : str or os.PathLike
        The output folder.
    first : str
        The file moved in last (the index).

    Yields
    ------
    pathlib.Path
        The empty temporary folder to fill.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> from tetherdyn.files.atomic import staging_dir
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     with staging_dir(Path(tmp) / "site") as stage:
    ...         _ = (stage / "index.html").write_text("<p>hi</p>")
    ...     [p.name for p in (Path(tmp) / "site").iterdir()]
    ['index.html']
    """
    out = Path(dest)
    if out.is_symlink():  # fill the folder it points to; the link stays
        out = Path(os.path.realpath(out))
    made = []
    parent = out.parent if str(out.parent) else Path(".")
    for q in reversed([parent, *parent.parents]):
        if not q.exists():
            q.mkdir()
            made.append(q)
    tmp = temp_sibling(out, "dir")
    try:
        tmp.mkdir()
        yield tmp
        if out.is_dir() and not any(out.iterdir()):
            out.rmdir()
        if not out.exists():
            os.rename(tmp, out)
            return
        names = sorted(x.name for x in tmp.iterdir())
        (out / first).unlink(missing_ok=True)
        for name in sorted(names, key=lambda n: n == first):
            os.replace(tmp / name, out / name)
        tmp.rmdir()
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        for q in reversed(made):
            with contextlib.suppress(OSError):
                q.rmdir()
        raise


#: The CF version the series files follow (as the map files do).
CF_CONVENTIONS = "CF-1.10"


def series_dataset(result: SimulationResult) -> Any:
    """The time series of a simulation as a CF-style ``xarray.Dataset`` (dim ``tau``).

    Each series of ``result.series_fields()`` (name -> units, long_name) is a variable with
    ``units`` and ``long_name``; ``phase`` is a CF flag variable. Each numeric result of
    ``result.summary()`` is a 0-d variable with its own ``units`` and ``long_name``
    (``result.UNITS``, ``result.LONG_NAMES``); a flag is an int8 0/1 flag variable, the
    slack intervals a (slack_interval, bound) variable, and a result that does not exist
    (the amplitude of a spinning run) is NaN with a ``comment``. Text results (law, state,
    method, message) are global attributes.

    Parameters
    ----------
    result : SimulationResult
        A run of :func:`tetherdyn.simulate`.

    Returns
    -------
    xarray.Dataset
        The series (theta rad, omega nondimensional, length L / L_i, tension in
        m_bar Omega^2 L_i, the phase flag; phi and phi_rate for a 3-D run) against tau, the
        summary as attributes.

    Examples
    --------
    >>> import tetherdyn as td
    >>> from tetherdyn.files.atomic import series_dataset
    >>> ds = series_dataset(td.simulate(0.3, 10.0, 0.2, hold=2.0))
    >>> list(ds.data_vars)[:5], ds["tension_min"].attrs["units"]
    (['theta', 'omega', 'length', 'tension', 'phase'], '1')
    """
    import xarray as xr

    summary = result.summary()
    model = "planar" if summary.get("out_of_plane_method", "planar") == "planar" else "3-D"
    units: dict[str, str] = getattr(result, "UNITS", {})
    time_name, time_units, time_long = result.SERIES_TIME
    data: dict[str, Any] = {}
    for name, (unit, long_name) in result.series_fields().items():
        if name == "phase":
            codes = sorted(result.PHASES)
            data[name] = (time_name, np.asarray(result.phase, np.int8),
                          {"long_name": long_name, "flag_values": np.array(codes, np.int8),
                           "flag_meanings": " ".join(result.PHASES[k] for k in codes)})
        else:
            data[name] = (time_name, np.asarray(getattr(result, name), float),
                          {"units": unit, "long_name": long_name})
    attrs: dict[str, Any] = {
        "Conventions": CF_CONVENTIONS,
        "title": f"tetherdyn simulate: reel-in of R = {result.ratio:g} at c~ = {result.c:g} "
                 f"({result.law} law) from theta0 = {result.theta0:g} rad",
        "source": f"tetherdyn {__version__} ({model} dumbbell, scipy solve_ivp "
                  f"{summary.get('method', '')}, rtol {summary.get('rtol', 0):g})",
        "history": "written by tetherdyn simulate (tetherdyn.files.atomic.write_series)",
        "tetherdyn_version": __version__,
    }
    long_names: dict[str, str] = getattr(result, "LONG_NAMES", {})
    for key, value in summary.items():
        var_attrs = {"long_name": long_names.get(key, key.replace("_", " "))}
        if key in units:
            var_attrs["units"] = units[key]
        if key == "slack_intervals":
            data[key] = (("slack_interval", "bound"),
                         np.asarray(value, float).reshape(-1, 2), var_attrs)
        elif value is None:
            data[key] = ((), np.nan, var_attrs | {
                "comment": "does not exist for this run (e.g. the amplitude of a spinning "
                           "run)"})
        elif isinstance(value, (bool, np.bool_)):
            data[key] = ((), np.int8(bool(value)),
                         var_attrs | {"flag_values": np.array([0, 1], np.int8),
                                      "flag_meanings": "false true"})
        elif isinstance(value, (int, float, np.integer, np.floating)):
            data[key] = ((), value, var_attrs)
        elif isinstance(value, str):
            attrs[key] = value
    coords = {time_name: (time_name, np.asarray(result.tau, float),
                          {"units": time_units, "long_name": time_long})}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_series(result: SimulationResult, path: str | os.PathLike[str], *,
                 force: bool = False) -> Path:
    """Write a simulation's time series to ``.csv`` or ``.nc`` atomically.

    The CSV file starts with ``#`` comment lines (the run, then each column's unit and
    meaning), then a header row of column names; the phase column holds names (reel_in,
    hold). Read it with ``pandas.read_csv(path, comment="#")``.

    Parameters
    ----------
    result : SimulationResult
        A run of :func:`tetherdyn.simulate`.
    path : str or os.PathLike
        A ``.csv`` or ``.nc`` file.
    force : bool
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        The file written.

    Examples
    --------
    >>> import tempfile
    >>> from pathlib import Path
    >>> import tetherdyn as td
    >>> from tetherdyn.files.atomic import write_series
    >>> r = td.simulate(0.3, 10.0, 0.2, hold=2.0)
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     text = write_series(r, Path(tmp) / "run.csv").read_text()
    >>> [line for line in text.splitlines() if not line.startswith("#")][0]
    'tau,theta,omega,length,tension,phase'
    """
    p = check_output(path, (".csv", ".nc"), force=force)
    if p.suffix.lower() == ".nc":
        write_netcdf(series_dataset(result), p)
        return p
    fields = result.series_fields()
    time_name, time_units, time_long = result.SERIES_TIME
    phases = result.PHASES
    with atomic_path(p) as tmp, open(tmp, "w", newline="") as fh:
        fh.write(f"# tetherdyn {__version__} simulate: R = {result.ratio:g}, "
                 f"c~ = {result.c:g} ({result.law} law), theta0 = {result.theta0!r} rad, "
                 f"omega0 = {result.omega0!r}, hold = {result.hold!r}\n")
        fh.write(f"# {time_name} [{time_units}]: {time_long}\n")
        for name, (unit, long_name) in fields.items():
            if name == "phase":
                fh.write(f"# phase: {long_name}, {' or '.join(phases.values())}\n")
            else:
                fh.write(f"# {name} [{unit}]: {long_name}\n")
        w = csv.writer(fh)
        w.writerow([time_name, *fields])
        columns = [result.tau, *(getattr(result, n) for n in fields)]
        names = list(fields)
        for row in zip(*columns, strict=True):
            w.writerow([repr(float(row[0]))] + [
                phases.get(int(v), int(v)) if n == "phase" else repr(float(v))
                for n, v in zip(names, row[1:], strict=True)])
    return p


def json_attrs(attrs: dict[str, Any]) -> dict[str, Any]:
    """``attrs`` as plain JSON values (arrays as lists), as Zarr stores them.

    Unlike :func:`json_ready` (the command line's and the explorer's JSON: NaN becomes null)
    the values are kept as they are, NaN included, which Zarr's attributes hold.

    Parameters
    ----------
    attrs : dict

    Returns
    -------
    dict

    Examples
    --------
    >>> import numpy as np
    >>> json_attrs({"flag_values": np.array([0, 1], np.int8)})
    {'flag_values': [0, 1]}
    """
    return json.loads(json.dumps(attrs, default=lambda o: o.tolist()))


def json_ready(value: Any) -> Any:
    """Plain JSON values: finite floats, None for NaN, lists for tuples and arrays.

    Parameters
    ----------
    value : object
        Nested dicts, lists, tuples, numpy arrays and scalars.

    Returns
    -------
    object
        The same structure in plain JSON types.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.files.atomic import json_ready
    >>> json_ready({"a": (1.0, float("nan")), "b": np.arange(2)})
    {'a': [1.0, None], 'b': [0, 1]}
    """
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [json_ready(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value
