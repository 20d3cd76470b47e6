"""A simulation's time series as a file: CF-style NetCDF (0-d result variables with units)
or CSV with a commented header of units and state names."""

from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tetherdyn._version import __version__

if TYPE_CHECKING:  # a type only: files sit below dynamics and never import it
    from tetherdyn.dynamics.trajectory_result import SimulationResult


from .atomic import atomic_path, write_netcdf
from .checks import check_output
from .jsonable import BOOLEAN_MEANINGS, flag_attrs

#: The CF version the series files follow (as the map files do).
CF_CONVENTIONS = "CF-1.10"


def series_dataset(result: SimulationResult) -> Any:
    """The time series of a simulation as a CF-style ``xarray.Dataset`` (dim ``tau``).

    Each series of ``result.series_fields()`` (name -> units, long_name) is a variable with
    ``units`` and ``long_name``; ``phase`` is a CF flag variable. Each numeric result of
    ``result.summary()`` is a 0-d variable with its own ``units`` and ``long_name``
    (``result.UNITS``, ``result.LONG_NAMES``); a boolean is an int8 0/1 flag variable, a
    code of ``result.FLAGS`` (``direction``, ``status``) an int8 flag variable, with no
    units (:func:`~tetherdyn.files.jsonable.flag_attrs`), the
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
    >>> from tetherdyn.files.series import series_dataset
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
            data[name] = (time_name, np.asarray(result.phase, np.int8),
                          {"long_name": long_name, **flag_attrs(result.PHASES)})
        else:
            data[name] = (time_name, np.asarray(getattr(result, name), float),
                          {"units": unit, "long_name": long_name})
    attrs: dict[str, Any] = {
        "Conventions": CF_CONVENTIONS,
        "title": f"tetherdyn simulate: reel-in of R = {result.ratio:g} at c~ = {result.c:g} "
                 f"({result.law} law) from theta0 = {result.theta0:g} rad",
        "source": f"tetherdyn {__version__} ({model} dumbbell, scipy solve_ivp "
                  f"{summary.get('method', '')}, rtol {summary.get('rtol', 0):g})",
        "history": "written by tetherdyn simulate (tetherdyn.files.series.write_series)",
        "tetherdyn_version": __version__,
    }
    long_names: dict[str, str] = getattr(result, "LONG_NAMES", {})
    flags: dict[str, dict[int, str]] = getattr(result, "FLAGS", {})
    deprecated = set(getattr(result, "DEPRECATED_KEYS", ()))
    for key, value in summary.items():
        var_attrs = {"long_name": long_names.get(key, key.replace("_", " "))}
        if key in deprecated:
            var_attrs["comment"] = ("deprecated in a planar run's file (always 0; a 3-D run's "
                                    "file keeps it): goes in the next release")
        if key in units and key not in flags:  # CF: a flag has no units
            var_attrs["units"] = units[key]
        if key == "slack_intervals":
            data[key] = (("slack_interval", "bound"),
                         np.asarray(value, float).reshape(-1, 2), var_attrs)
        elif value is None:
            data[key] = ((), np.nan, var_attrs | {
                "comment": "does not exist for this run (e.g. the amplitude of a spinning "
                           "run)"})
        elif isinstance(value, (bool, np.bool_)):
            data[key] = ((), np.int8(bool(value)), var_attrs | flag_attrs(BOOLEAN_MEANINGS))
        elif key in flags:
            data[key] = ((), np.int8(value), var_attrs | flag_attrs(flags[key]))
        elif isinstance(value, (int, float, np.integer, np.floating)):
            data[key] = ((), value, var_attrs)
        elif isinstance(value, str):
            attrs[key] = value
    tau = np.asarray(result.tau, float)
    time_attrs = {"units": time_units, "long_name": time_long}
    strict = strictly_increasing(tau)
    if not np.array_equal(strict, tau):
        time_attrs["comment"] = (
            "strictly increasing, as a CF coordinate must be: where the run changes phase "
            "(the stop) its last sample and the next phase's first are both kept, the "
            "second one representable number later (the left and right limits)")
    coords = {time_name: (time_name, strict, time_attrs)}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def strictly_increasing(t: np.ndarray) -> np.ndarray:
    """``t`` with each repeated time moved to the next representable number after the one
    before it: a run samples the end of a phase and the start of the next at the same
    tau (the left and right limits at the stop), and a CF coordinate must be strictly
    monotonic. A time that goes back is an error.

    >>> strictly_increasing(np.array([0.0, 1.0, 1.0, 2.0]))[2] == np.nextafter(1.0, 2.0)
    np.True_
    """
    out = np.array(t, float)
    for i in range(1, out.size):
        if out[i] < t[i - 1]:
            raise ValueError(f"the series' time goes back at sample {i}: {t[i - 1]!r} -> "
                             f"{t[i]!r}")
        if out[i] <= out[i - 1]:
            out[i] = np.nextafter(out[i - 1], np.inf)
    return out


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
    >>> from tetherdyn.files.series import write_series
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
