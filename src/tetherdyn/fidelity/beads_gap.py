"""The fidelity-gap map (``tetherdyn validate --gap-map``): the dumbbell and the bead model
over a coarse theta0-c~ grid of one mission, where their verdicts agree and how far their
libration amplitudes differ. A figure of where the simple model holds.

Each cell runs :func:`~tetherdyn.fidelity.compare.reduced` (the dumbbell) and
:func:`~tetherdyn.fidelity.beads.simulate_beads` on the mission with that c~ and theta0,
cells in a thread pool (the bead kernel releases the GIL). The Dataset is CF-1.10, written
atomically through the map outputs' claim (no clobber without ``force``, one writer).
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from typing import Any

import numpy as np

from tetherdyn.core import limits

from .beads import BODY_STEPS_PER_STEP, BeadTether, estimate_steps, simulate_beads
from .manoeuvre import Manoeuvre
from .runs import Trajectory

#: The most cells of a gap map (each is a bead run of up to seconds).
MAX_GAP_CELLS = 10_000
#: Default points per axis.
GAP_POINTS = 8
#: State codes (the map's: :data:`tetherdyn.maps.schema.STATE_NAMES`).
OSCILLATING, PROGRADE, RETROGRADE = 0, 1, 2
#: The bead model's state in a cell whose run passed its step cap (``state_beads``'s fill).
FAILED = -1


def hold_amplitude(run: Trajectory) -> tuple[int, float]:
    """(state code, amplitude in rad) of a run's hold: the largest |theta - k pi| over the
    hold's samples (k pi the libration centre) while it librates, NaN when it spins
    (prograde: theta' > 0 over most of the hold, retrograde: < 0).

    Examples
    --------
    >>> tau = np.linspace(0.0, 10.0, 1001)
    >>> run = Trajectory("x", tau, 0.3 * np.sin(tau), tau, tau, 5.0, 0.0, 0.0, "oscillating")
    >>> code, amp = hold_amplitude(run)
    >>> code, round(amp, 4)
    (0, 0.3)
    """
    held = run.tau >= run.tau_reel
    theta = run.theta[held] if held.any() else run.theta[-1:]
    if run.state != "oscillating":  # by the rate (a fast spin aliases the sampled angle)
        rate = np.median(run.omega[held] if held.any() else run.omega[-1:])
        return (PROGRADE if rate >= 0 else RETROGRADE), math.nan
    k = round(float(theta[0]) / math.pi)
    return OSCILLATING, float(np.max(np.abs(theta - k * math.pi)))


def _cell(m: Manoeuvre, tether: BeadTether, cap: float | None) -> dict[str, float]:
    from .compare import reduced

    red = reduced(m, max_steps=limits.VALIDATE_MAX_STEPS)
    s_red, a_red = hold_amplitude(red)
    out = {"state_reduced": s_red, "amplitude_reduced": a_red,
           "theta_end_reduced": red.theta_end, "slack_reduced": bool(red.slack)}
    try:
        bd = simulate_beads(m, tether, max_steps=cap)
    except limits.WorkLimitError:  # one cell past its cap: marked, the map goes on
        return {**out, "state_beads": FAILED, "amplitude_beads": math.nan,
                "theta_end_beads": math.nan, "slack_beads": False,
                "tension_min_beads": math.nan}
    s_bd, a_bd = hold_amplitude(bd)
    return {**out, "state_beads": s_bd, "amplitude_beads": a_bd,
            "theta_end_beads": bd.theta_end, "slack_beads": bool(bd.slack),
            "tension_min_beads": bd.tension_min}


#: Each variable's CF attributes.
GAP_ATTRS: dict[str, dict[str, Any]] = {
    "amplitude_reduced": {"long_name": "dumbbell libration amplitude in the hold (NaN when "
                                       "spinning)", "units": "rad"},
    "amplitude_beads": {"long_name": "bead-model libration amplitude in the hold (NaN when "
                                     "spinning)", "units": "rad"},
    "amplitude_difference": {"long_name": "amplitude_beads - amplitude_reduced (NaN unless "
                                          "both librate)", "units": "rad"},
    "theta_end_reduced": {"long_name": "dumbbell angle at the end of the reel-in",
                          "units": "rad"},
    "theta_end_beads": {"long_name": "bead-model angle (station to subsatellite line) at the "
                                     "end of the reel-in", "units": "rad"},
    "tension_min_beads": {"long_name": "least segment tension of the bead model",
                          "units": "N"},
}


def gap_map(m: Manoeuvre, tether: BeadTether, c: np.ndarray, theta0: np.ndarray, *,
            threads: int | None = None, max_steps: float | None = limits.VALIDATE_MAX_STEPS,
            progress=None) -> Any:
    """The fidelity-gap map of mission ``m`` (its c~ and theta0 replaced cell by cell).

    Parameters
    ----------
    m : Manoeuvre
        The mission (altitude, masses, L_i, R, law, hold, stop ramp).
    tether : BeadTether
        The bead tether.
    c, theta0 : ndarray
        The axes: c~ (1) and theta0 (rad).
    threads : int or None
        Cells run at once (None: the cores).
    max_steps : float or None
        Each cell's cap as ``validate --max-steps`` (DOP853 steps; the bead model's in
        body-steps, :data:`~tetherdyn.fidelity.beads.BODY_STEPS_PER_STEP` each).
    progress : callable or None
        ``progress(done, total)`` in cells.

    Returns
    -------
    xarray.Dataset
        On dims (c, theta0): ``state_reduced``, ``state_beads`` (0 oscillating, 1 spinning
        prograde, 2 spinning retrograde), ``agree`` (1 where the libration verdicts,
        oscillating or spinning, are the same, as ``validate``'s ``verdicts_agree``),
        ``amplitude_reduced``, ``amplitude_beads``, ``amplitude_difference`` (rad),
        ``theta_end_*`` (rad), ``slack_reduced``, ``slack_beads`` (1 slack),
        ``tension_min_beads`` (N); CF global attributes and the mission's, ``failed`` the
        cells whose bead run passed its cap (``state_beads`` -1, its values NaN).

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.0, hold=1.0, stop_ramp=0.5)
    >>> ds = gap_map(m, BeadTether(2, 1e-4, 1e6), np.array([0.5]), np.array([0.1]))
    >>> int(ds.agree[0, 0]), ds.amplitude_difference.attrs["units"]
    (1, 'rad')
    """
    import xarray as xr

    from tetherdyn.maps import schema

    n_cells = c.size * theta0.size
    if n_cells > MAX_GAP_CELLS:
        raise ValueError(f"a gap map has at most {MAX_GAP_CELLS:,} cells (each a bead run); "
                         f"got {c.size} x {theta0.size} = {n_cells:,}")
    cells = [replace(m, c=float(ci), theta0=float(tj)) for ci in c for tj in theta0]
    cap = None if max_steps is None else max_steps * BODY_STEPS_PER_STEP
    work = sum(estimate_steps(cm, tether) for cm in cells) * (tether.beads + 2)
    limits.refuse(f"a gap map of {n_cells} cells", work,
                  None if cap is None else cap * n_cells, "body-steps")
    per_cell = None if cap is None else cap / (tether.beads + 2)
    t0 = time.perf_counter()
    workers = max(1, min(threads or os.cpu_count() or 1, n_cells))
    with ThreadPoolExecutor(workers) as pool:
        futures = [pool.submit(_cell, cm, tether, per_cell) for cm in cells]
        results = []
        for k, fut in enumerate(futures):
            results.append(fut.result())
            if progress is not None:
                progress(k + 1, n_cells)
    shape = (c.size, theta0.size)
    grid = {k: np.array([r[k] for r in results]).reshape(shape) for k in results[0]}
    flags = {"flag_values": schema.STATE_FLAGS, "flag_meanings": schema.STATE_MEANINGS}
    yes_no = {"flag_values": np.array([0, 1], np.int8), "flag_meanings": "false true"}
    data = {
        "state_reduced": (grid["state_reduced"].astype(np.int8),
                          {"long_name": "dumbbell state in the hold", **flags}),
        "state_beads": (grid["state_beads"].astype(np.int8),
                        {"long_name": "bead-model state in the hold",
                         "flag_values": np.concatenate([np.array([FAILED], np.int8),
                                                        schema.STATE_FLAGS]),
                         "flag_meanings": f"step_cap_reached {schema.STATE_MEANINGS}"}),
        "agree": (((grid["state_reduced"] == OSCILLATING)
                   == (grid["state_beads"] == OSCILLATING)).astype(np.int8)
                  & (grid["state_beads"] != FAILED),
                  {"long_name": "the two models' libration verdicts (oscillating or "
                                "spinning) agree", **yes_no}),
        "amplitude_difference": (grid["amplitude_beads"] - grid["amplitude_reduced"], {}),
        "slack_reduced": (grid["slack_reduced"].astype(np.int8),
                          {"long_name": "the dumbbell's tension <= 0 somewhere (an abrupt "
                                        "stop's push included)", **yes_no}),
        "slack_beads": (grid["slack_beads"].astype(np.int8),
                        {"long_name": "a bead-model segment went slack", **yes_no}),
    }
    for k in ("amplitude_reduced", "amplitude_beads", "theta_end_reduced", "theta_end_beads",
              "tension_min_beads"):
        data[k] = (grid[k].astype(float), {})
    attrs = schema.cf_attrs(
        "tetherdyn fidelity-gap map: dumbbell against a lumped-mass tether",
        f"planar dumbbell (scipy DOP853) and bead model (N = {tether.beads}, velocity "
        "Verlet, numba) of one retrieval on a theta0-c~ grid",
        "state 0 oscillating, 1 spinning prograde, 2 spinning retrograde in the hold; angles "
        "in rad, c~ and durations nondimensional (tau = Omega t), tensions in N",
        "velocity Verlet (bead model), step 0.5 / stiffest axial frequency",
        time.perf_counter() - t0)
    attrs["reference_integrator"] = "scipy DOP853, rtol 1e-10 (the dumbbell)"
    attrs.update({"altitude_m": m.altitude, "mass_a_kg": m.mass_a, "mass_b_kg": m.mass_b,
                  "length_initial_m": m.length_initial, "ratio": m.ratio, "law": m.law,
                  "hold": m.hold, "stop_ramp": m.stop_ramp, "beads": tether.beads,
                  "tether_density_kg_per_m": tether.density,
                  "tether_mass_kg": tether.mass(m), "elastic_N": tether.stiffness,
                  "damping_N_s_per_m": tether.damping, "drag": int(tether.drag),
                  "agree_share": float(np.mean(data["agree"][0])),
                  "failed": int(np.sum(grid["state_beads"] == FAILED))})
    coords = {"c": ("c", c, schema.VAR_ATTRS["c"]),
              "theta0": ("theta0", theta0, schema.VAR_ATTRS["theta0"])}
    return xr.Dataset({k: (("c", "theta0"), v, {**GAP_ATTRS.get(k, {}), **a})
                       for k, (v, a) in data.items()}, coords=coords, attrs=attrs)


def write_gap_map(ds: Any, path: str | os.PathLike[str], *, force: bool = False) -> None:
    """Write a gap map to a NetCDF file atomically, under the map outputs' lock and output
    policy (:func:`tetherdyn.maps.outputs.claim`).

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`gap_map`.
    path : str or os.PathLike
        FILE.nc.
    force : bool
        Replace an existing file tetherdyn made.
    """
    from tetherdyn.files import atomic
    from tetherdyn.maps.outputs import claim

    check_gap_out(path, force=force)
    with claim(path, force=force) as p:
        atomic.write_netcdf(ds, p)


def check_gap_out(path: str | os.PathLike[str], *, force: bool = False) -> None:
    """Refuse a gap map's output before any work: a .nc file, the map outputs' rules
    (:func:`tetherdyn.maps.outputs.check_out`).

    Examples
    --------
    >>> check_gap_out("gap.zarr")
    Traceback (most recent call last):
    ...
    ValueError: a gap map is one NetCDF file: --out must end in .nc (got 'gap.zarr')
    """
    from pathlib import Path

    from tetherdyn.maps.outputs import check_out

    if Path(path).suffix.lower() != ".nc":
        raise ValueError(f"a gap map is one NetCDF file: --out must end in .nc (got "
                         f"{str(path)!r})")
    check_out(path, force=force)
