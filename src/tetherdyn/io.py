"""Files: output-path checks and atomic writes of time series (CSV, NetCDF).

Every file is written to a temporary sibling and moved into place with :func:`os.replace`,
so a reader never sees a half-written file and an interrupted write leaves nothing behind.
"""

from __future__ import annotations

import contextlib
import csv
import os
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import __version__
from .simulation import SimulationResult

NETCDF_ENGINE = "h5netcdf"


def check_output(path: str | os.PathLike[str], suffixes: Sequence[str], *,
                 force: bool = False) -> Path:
    """Check an output path before any work: allowed suffix, writable folder, no clobber."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in suffixes:
        raise ValueError(
            f"output {str(p)!r} must end in one of {', '.join(suffixes)} "
            f"(got {suffix or 'no suffix'!r})"
        )
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ValueError(f"output folder {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"output folder {str(parent)!r} is not writable")
    if p.exists() and not force:
        raise ValueError(f"output {str(p)!r} exists; pass --force (force=True) to overwrite it")
    probe_writable(parent)
    return p


def probe_writable(folder: Path) -> None:
    """Create and remove a file in ``folder``: the only sure test that it is writable
    (``os.access`` says yes to root everywhere, even on read-only or pseudo file systems)."""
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
    """
    dest = Path(path)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    tmp.unlink()
    try:
        yield tmp
        if dest.is_dir() and not dest.is_symlink():
            shutil.rmtree(dest)
        os.replace(tmp, dest)
    except BaseException:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        elif tmp.exists():
            tmp.unlink()
        raise


def _plain(value: Any) -> Any:
    if isinstance(value, bool):
        return int(value)
    if value is None:
        return "none"
    if isinstance(value, list):
        return str(value)
    return value


def series_dataset(result: SimulationResult) -> Any:
    """The time series of a simulation as an ``xarray.Dataset`` (dim ``tau``)."""
    import xarray as xr

    attrs = {k: _plain(v) for k, v in result.summary().items()}
    attrs["tetherdyn_version"] = __version__
    data = {
        "theta": ("tau", result.theta, {"units": "rad", "long_name": "angle from local vertical"}),
        "omega": ("tau", result.omega, {"units": "1", "long_name": "d theta / d tau"}),
        "length": ("tau", result.length, {"units": "1", "long_name": "L / L_i"}),
        "tension": ("tau", result.tension,
                    {"units": "1", "long_name": "T / (m_bar Omega^2 L_i)"}),
        "phase": ("tau", result.phase,
                  {"flag_values": np.array([0, 1], np.int8), "flag_meanings": "reel_in hold"}),
    }
    return xr.Dataset(data, coords={"tau": ("tau", result.tau, {"units": "1",
                                                                 "long_name": "Omega t"})},
                      attrs=attrs)


def write_series(result: SimulationResult, path: str | os.PathLike[str], *,
                 force: bool = False) -> Path:
    """Write a simulation's time series to ``.csv`` or ``.nc`` atomically."""
    p = check_output(path, (".csv", ".nc"), force=force)
    with atomic_path(p) as tmp:
        if p.suffix.lower() == ".nc":
            series_dataset(result).to_netcdf(tmp, engine=NETCDF_ENGINE)
        else:
            with open(tmp, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["tau", "theta", "omega", "length", "tension", "phase"])
                for row in zip(result.tau, result.theta, result.omega, result.length,
                               result.tension, result.phase, strict=True):
                    w.writerow([repr(float(v)) for v in row[:5]] + [int(row[5])])
    return p
