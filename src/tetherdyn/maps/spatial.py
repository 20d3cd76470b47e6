"""theta0-c~ retrieval maps at a given out-of-plane start phi0 (the 3-D dumbbell).

Every cell (c~, theta0) starts at (theta0, omega0, phi0, phi_rate0) and is reeled in to R.
States (Dataset ``state``, int8):

- 0 oscillating: E3 < 3/2 at the end of the reel-in (certain);
- 1 / 2 spinning prograde / retrograde (sign of theta' at the end of the reel-in, or at an
  early stop): theta passed +-pi/2 during the reel-in, or, with E3 >= 3/2, during the hold.
  During a retrieval a cell that has passed stops as soon as E3 exceeds
  :func:`tetherdyn.maps.kernels3d_fast.exit_energy` (E3 then cannot fall below 3/2 before the
  reel stops); its ``energy`` is E3 at the stop. (Out of the plane theta' can change sign
  while spinning, so the direction of a cell that stopped early is that at its stop.);
- 3 undetermined: E3 >= 3/2 and no passage within the hold (default :data:`DEFAULT_HOLD`,
  stopped at the first passage).

How a map is computed (``method="fast"``, the default; numerics in
:mod:`tetherdyn.maps.kernels3d_fast`), as the planar map (:mod:`tetherdyn.maps.api`):

1. fast pass: each row in lock-step with the SRKN splitting on the sphere at ``step``
   (default 0.2; at phi = 0 it is the planar fast pass's method);
2. accuracy pass, halving: cells in doubt (not stopped early with E3 within ``margin`` of
   3/2, next along theta0 to a cell of another kind, or decided by the hold) are rerun at
   step/2, then step/4 (``HALVINGS``) while their kind changes or their E3 lies within
   10 Richardson errors (|E_h - E_h/2| / 15) plus 1e-7 of 3/2;
3. accuracy pass, reference: the cells still in doubt are recomputed with the adaptive
   DOP853 of :func:`tetherdyn.maps.kernels3d.cell` at rtol 1e-12; ``uncertain`` marks those
   whose E3 is within 1e-9 of 3/2.

Measured (benchmarks/map3d_speed.py; R = 10, phi0 = 0.1 rad, from rest, the 1000 x 1000
grid c~ in (0, 3/4], theta0 in [-pi/2, pi/2]): see the README. ``method="dop853"`` runs the
adaptive kernel on every cell instead (rtol 1e-10): the path before the fast pass.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core.laws import LAW_NAMES, check_stop_ramp
from tetherdyn.dynamics.spatial import DEFAULT_HOLD_3D

STATE_FLAGS_3D = np.array([0, 1, 2, 3], dtype=np.int8)
STATE_MEANINGS_3D = "oscillating spinning_prograde spinning_retrograde undetermined"
METHODS_3D = ("fast", "dop853")
#: Default hold of a 3-D map cell: that of :func:`tetherdyn.simulate` in 3-D (20 pi, ended
#: at the first passage). Measured on the standard map (README): with it 1.3 % of the
#: cells end undetermined, and the same cells are undetermined after 80 pi.
DEFAULT_HOLD = DEFAULT_HOLD_3D
#: Fast-pass step: the planar map's (the method is the same at phi = 0); measured 3-D
#: energy error at R = 10: median 1.4e-6, 1.4e-4 worst near E3 = 3/2.
DEFAULT_STEP = 0.2
#: Step halvings of the accuracy pass before the reference.
HALVINGS = 2
#: Margin of the fast pass's early exit above the exact rule: 250 times its worst measured
#: E3 error below E3 = 5 (2e-4).
EXIT_MARGIN = 0.05
#: Richardson factor of the fourth-order fast pass.
RICHARDSON = 2.0**4 - 1.0
#: A cell goes to the reference when its finer E3 lies within this many estimated errors
#: (plus ``REF_MARGIN``) of 3/2.
ERRORS_TO_RECHECK = 10.0
REF_MARGIN = 1e-7
#: Tolerances of the reference (as the planar map's) and the band around 3/2 inside which
#: the reference's own class is not resolvable.
REF_RTOL, REF_ATOL, UNCERTAIN_TOL = 1e-12, 1e-14, 1e-9
#: Tolerances of ``method="dop853"`` (the adaptive path).
DOP_RTOL, DOP_ATOL = 1e-10, 1e-12
#: What a state code means for the doubt test: spinning either way is one kind.
_KIND = np.array([0, 1, 1, 3], np.int8)


def law_rows(c: np.ndarray, ratio: float, law: str, stop_ramp: float) -> tuple[int, np.ndarray]:
    """The kernels' law code and one ``lawp`` row per c~
    (:func:`tetherdyn.maps.kernels.law_params`).

    Examples
    --------
    >>> from tetherdyn.maps.spatial import law_rows
    >>> code, lawp = law_rows(np.array([0.3]), 10.0, "exponential", 0.0)
    >>> code, lawp.shape, round(float(lawp[0, 2]), 4)  # ramp start = tau_r = ln 10 / 0.3
    (0, (1, 4), 7.6753)
    """
    from . import kernels

    code = kernels.LAW_CODES[law]
    return code, np.ascontiguousarray(
        np.array([kernels.law_params(code, float(ci), ratio, stop_ramp) for ci in c]))


def _fast(th: np.ndarray, ph: np.ndarray, starts: np.ndarray, lawp: np.ndarray,
          law: int, omega0: float, phi_rate0: float, hold: float, step: float,
          exit_margin: float) -> dict[str, np.ndarray]:
    import numba as nb

    from . import kernels, kernels3d_fast
    from .kernels import P_RAMP, P_RAMP_START

    n, ng = th.size, starts.size - 1
    n_main = np.array([math.ceil(p[P_RAMP_START] / step) if p[P_RAMP_START] > 0 else 0
                       for p in lawp], np.int64)
    n_ramp = np.array([math.ceil(p[P_RAMP] / step) if p[P_RAMP] > 0 else 0 for p in lawp],
                      np.int64)
    out = {"energy": np.empty(n), "state": np.empty(n, np.int8),
           "tumbled": np.empty(n, np.bool_), "phi_end": np.empty(n),
           "stopped": np.empty(n, np.bool_), "held": np.empty(n, np.bool_)}
    evals = np.zeros(ng, np.int64)
    old = nb.set_parallel_chunksize(1)  # rows differ in cost: hand them out one by one
    try:
        kernels3d_fast.fast_groups(
            th, ph, starts, omega0, phi_rate0, law, lawp, n_main, n_ramp, hold,
            math.ceil(hold / step) if hold > 0 else 0, exit_margin, kernels.DRIFT,
            kernels.KICK, out["energy"], out["state"], out["tumbled"], out["phi_end"],
            out["stopped"], out["held"], evals)
    finally:
        nb.set_parallel_chunksize(old)
    out["evals"] = np.array(int(evals.sum()))
    return out


def _subset(flat: np.ndarray, nc: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows present among the sorted flat cell indices, and the group starts."""
    rows = flat // nc
    cut = np.flatnonzero(np.diff(rows)) + 1
    return rows[np.r_[0, cut]] if flat.size else rows, np.r_[0, cut, flat.size].astype(np.int64)


def compute_grid(theta0: np.ndarray, phi0_rows: np.ndarray, lawp: np.ndarray, law: int,
                 omega0: float, phi_rate0: float, *, hold: float, step: float,
                 margin: float, shortening: bool) -> dict[str, Any]:
    """Fast pass and accuracy pass of a grid: row i starts at phi0 ``phi0_rows[i]`` with law
    ``lawp[i]``, column j at theta0 ``theta0[j]``.

    Returns the (rows, theta0) arrays energy, state, tumbled, phi_end, uncertain and the
    counts refined, rechecked, changed, evals (kicks plus reference evaluations).

    Examples
    --------
    >>> import math
    >>> from tetherdyn.maps.spatial import compute_grid, law_rows
    >>> code, lawp = law_rows(np.array([0.3]), 10.0, "exponential", 0.0)
    >>> g = compute_grid(np.array([0.2, 1.2]), np.array([0.05]), lawp, code, 0.0, 0.0,
    ...                  hold=20 * math.pi, step=0.2, margin=1e-2, shortening=True)
    >>> g["state"].tolist()  # near the lower equilibrium (0.206) it librates, far off spins
    [[0, 2]]
    """

    nr, nc = phi0_rows.size, theta0.size
    th = np.ascontiguousarray(np.tile(theta0, nr))
    ph = np.ascontiguousarray(np.repeat(phi0_rows, nc))
    exit_margin = EXIT_MARGIN if shortening else math.inf
    args = (law, omega0, phi_rate0, hold)
    r = _fast(th, ph, np.arange(nr + 1, dtype=np.int64) * nc, lawp, *args, step, exit_margin)
    evals = int(r["evals"])
    e, state, tum, pend = r["energy"], r["state"], r["tumbled"], r["phi_end"]
    stopped = r["stopped"]
    state0 = state.copy()
    kind = _KIND[state].reshape(nr, nc)
    diff = kind[:, 1:] != kind[:, :-1]
    near_other = np.zeros((nr, nc), np.bool_)
    near_other[:, 1:] |= diff
    near_other[:, :-1] |= diff
    doubt = (near_other.ravel() | r["held"]
             | (~stopped & (np.abs(e - 1.5) < margin)))
    flat = np.flatnonzero(doubt)
    refined = flat.size
    for level in range(1, HALVINGS + 1):
        if flat.size == 0:
            break
        rows, starts = _subset(flat, nc)
        s = _fast(th[flat], ph[flat], starts, np.ascontiguousarray(lawp[rows]), *args,
                  step / 2**level, exit_margin)
        evals += int(s["evals"])
        err = np.abs(s["energy"] - e[flat]) / RICHARDSON
        changed = _KIND[s["state"]] != _KIND[state[flat]]
        near = ~s["stopped"] & (np.abs(s["energy"] - 1.5) < ERRORS_TO_RECHECK * err
                                + REF_MARGIN)
        e[flat], state[flat], tum[flat], pend[flat] = (s["energy"], s["state"], s["tumbled"],
                                                       s["phi_end"])
        stopped[flat] = s["stopped"]
        flat = flat[changed | near]
    uncertain = np.zeros(nr * nc, np.bool_)
    if flat.size:
        ref = _reference(th[flat], ph[flat], flat // nc, lawp, *args,
                         REF_RTOL, REF_ATOL, shortening)
        evals += int(ref["nfev"].sum())
        e[flat], state[flat], tum[flat], pend[flat] = (ref["energy"], ref["state"],
                                                       ref["tumbled"], ref["phi_end"])
        uncertain[flat] = (np.abs(ref["energy"] - 1.5) < UNCERTAIN_TOL) | ~ref["ok"]
    _checks.finite_results("the 3-D map", {"energy": e, "phi_end": pend})
    shape = (nr, nc)
    return {"energy": e.reshape(shape), "state": state.reshape(shape),
            "tumbled": tum.reshape(shape), "phi_end": pend.reshape(shape),
            "uncertain": uncertain.reshape(shape), "refined": int(refined),
            "rechecked": int(flat.size), "changed": int(np.sum(state != state0)),
            "evals": evals}


def _reference(th: np.ndarray, ph: np.ndarray, group: np.ndarray, lawp: np.ndarray,
               law: int, omega0: float, phi_rate0: float, hold: float, rtol: float,
               atol: float, shortening: bool) -> dict[str, np.ndarray]:
    from . import kernels3d, kernels3d_fast

    n = th.size
    out = {"energy": np.empty(n), "state": np.empty(n, np.int8),
           "tumbled": np.empty(n, np.bool_), "phi_end": np.empty(n),
           "nfev": np.empty(n, np.int64), "ok": np.empty(n, np.bool_)}
    kernels3d_fast.reference_cells(
        np.ascontiguousarray(th), np.ascontiguousarray(ph), group.astype(np.int64), omega0,
        phi_rate0, law, lawp, hold, rtol, atol,
        kernels3d.SPIN_EXIT_ENERGY_3D if shortening else math.inf, out["energy"],
        out["state"], out["tumbled"], out["phi_end"], out["nfev"], out["ok"])
    return out


def check_common(ratio: float, phi_rate0: float, omega0: float, law: str,
                 hold: float | None, method: str, step: float,
                 margin: float) -> tuple[float, float, float, float, float, float]:
    """Validate the inputs both 3-D maps share; returns (ratio, phi_rate0, omega0, hold,
    step, margin) with the default hold filled in.

    Examples
    --------
    >>> from tetherdyn.maps.spatial import check_common
    >>> check_common(10, 0, 0, "exponential", None, "fast", 0.2, 0.01)[3]  # 20 pi
    62.83185307179586
    """
    ratio = _checks.finite("ratio (R = L_i / L_f)", ratio)
    if ratio == 1.0:
        raise ValueError("a map needs a reel-in: R != 1")
    phi_rate0 = _checks.finite("phi_rate0", phi_rate0)
    omega0 = _checks.finite("omega0", omega0)
    _checks.choice("law", law, LAW_NAMES)
    _checks.choice("method", method, METHODS_3D)
    hold = DEFAULT_HOLD if hold is None else _checks.nonnegative("hold", hold)
    step = _checks.positive("step", step)
    if not 1e-4 <= step <= 0.5:
        raise ValueError(f"step must be in [1e-4, 0.5] (default {DEFAULT_STEP}), got {step!r}")
    margin = _checks.positive("margin", margin)
    return ratio, phi_rate0, omega0, hold, step, margin


def check_phi0(phi0: Any) -> float:
    """A finite phi0 in [-pi/2, pi/2] (rad).

    Examples
    --------
    >>> from tetherdyn.maps.spatial import check_phi0
    >>> check_phi0(0.25)
    0.25
    """
    phi0 = _checks.finite("phi0 (rad)", phi0)
    if abs(phi0) > 0.5 * math.pi:
        raise ValueError(f"phi0 must be in [-pi/2, pi/2], got {phi0!r}")
    return phi0


def spatial_map(theta0: Any, c: Any, ratio: float, phi0: float, phi_rate0: float = 0.0,
                omega0: float = 0.0, *, law: str = "exponential",
                hold: float | None = None, stop_ramp: float = 0.0, method: str = "fast",
                step: float = DEFAULT_STEP, margin: float = 1e-2) -> Any:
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
    hold
        Hold after the reel-in (nondimensional; default :data:`DEFAULT_HOLD`), ended at
        the first passage.
    method, step, margin
        "fast" (module docstring: fast pass at ``step``, accuracy pass around E3 = 3/2
        within ``margin``) or "dop853" (the adaptive kernel on every cell, rtol 1e-10).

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
    th = _checks.finite_array("theta0", theta0)
    cc = _checks.finite_array("c", c)
    ratio, phi_rate0, omega0, hold, step, margin = check_common(
        ratio, phi_rate0, omega0, law, hold, method, step, margin)
    if np.any(cc == 0.0):
        raise ValueError("a map needs a reel-in: every c~ nonzero")
    for value in np.unique(cc):
        _checks.reel_in(float(value), ratio)
    phi0 = check_phi0(phi0)
    stop_ramp = check_stop_ramp(stop_ramp, float(np.min(np.log(ratio) / cc)))
    code, lawp = law_rows(cc, ratio, law, stop_ramp)
    t0 = time.perf_counter()
    if method == "fast":
        g = compute_grid(th, np.full(cc.size, phi0), lawp, code, omega0, phi_rate0,
                         hold=hold, step=step, margin=margin, shortening=ratio > 1.0)
    else:
        g = _adaptive(th, cc, phi0, lawp, code, omega0, phi_rate0, hold, ratio > 1.0)
    wall = time.perf_counter() - t0
    coords = {"c": ("c", cc, {"long_name": "nondimensional reel rate c~ = c / Omega",
                              "units": "1"}),
              "theta0": ("theta0", th, {"long_name": "initial angle from local vertical",
                                        "units": "rad"})}
    attrs = {"ratio": ratio, "phi0": phi0, "phi_rate0": phi_rate0, "omega0": omega0,
             "law": law, "hold": hold, "stop_ramp": stop_ramp, "method": method,
             "step": step if method == "fast" else 0.0, "margin": margin,
             "model": "3-D dumbbell (unit vector)"}
    return grid_dataset(("c", "theta0"), coords, g, attrs, wall)


def _adaptive(th: np.ndarray, cc: np.ndarray, phi0: float, lawp: np.ndarray, code: int,
              omega0: float, phi_rate0: float, hold: float, shortening: bool
              ) -> dict[str, Any]:
    nr, nc = cc.size, th.size
    ref = _reference(np.tile(th, nr), np.full(nr * nc, phi0), np.repeat(np.arange(nr), nc),
                     lawp, code, omega0, phi_rate0, hold, DOP_RTOL, DOP_ATOL, shortening)
    if not np.all(ref["ok"]):
        raise RuntimeError(f"{int(np.sum(~ref['ok']))} cells failed to integrate (step "
                           "size underflow)")
    shape = (nr, nc)
    return {**{k: ref[k].reshape(shape) for k in ("energy", "state", "tumbled", "phi_end")},
            "uncertain": np.zeros(shape, np.bool_), "refined": 0, "rechecked": 0,
            "changed": 0, "evals": int(ref["nfev"].sum())}


def grid_dataset(dims: tuple[str, str], coords: dict[str, Any], g: dict[str, Any],
                 attrs: dict[str, Any], wall: float) -> Any:
    """The Dataset of a 3-D map from :func:`compute_grid`'s result ``g`` (CF attributes).

    Examples
    --------
    >>> from tetherdyn.maps.spatial import grid_dataset
    >>> g = {"energy": np.array([[1.0]]), "state": np.zeros((1, 1), np.int8),
    ...      "tumbled": np.zeros((1, 1), bool), "phi_end": np.zeros((1, 1)),
    ...      "uncertain": np.zeros((1, 1), bool), "refined": 0, "rechecked": 0,
    ...      "changed": 0, "evals": 0}
    >>> ds = grid_dataset(("c", "theta0"), {"c": [0.3], "theta0": [0.1]}, g, {}, 0.0)
    >>> round(float(ds.amplitude[0, 0]), 4), ds.attrs["undetermined_fraction"]
    (0.9553, 0.0)
    """
    import xarray as xr

    e, state = g["energy"], g["state"]
    with np.errstate(invalid="ignore"):
        amp = np.where(state == 0, np.arcsin(np.sqrt(np.clip(2 * e / 3, 0, 1))), np.nan)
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
                                                       "reel-in"}),
         "phi_end": (dims, g["phi_end"], {"long_name": "phi at the end of the reel-in",
                                          "units": "rad"}),
         "uncertain": (dims, g["uncertain"], {"long_name": "reference E3 within 1e-9 of "
                                                           "3/2: class not resolvable"})},
        coords=coords)
    ds.attrs.update({**attrs, "undetermined_fraction": float(np.mean(state == 3)),
                     "refined": g["refined"], "rechecked": g["rechecked"],
                     "changed": g["changed"], "nfev": g["evals"], "wall_time_s": wall})
    return ds


def summary(ds: Any, out: str) -> dict[str, Any]:
    """Cells, counts per state and the run's figures of a 3-D map Dataset, for the CLI.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps.spatial import spatial_map, summary
    >>> s = summary(spatial_map([0.2, 1.2], [0.3], 10.0, 0.05), "m.nc")
    >>> s["cells"], s["oscillating"], s["spinning_retrograde"]
    (2, 1, 1)
    """
    counts = np.bincount(ds["state"].values.ravel().astype(np.int64), minlength=4)
    keep = ("ratio", "phi0", "phi_rate0", "c", "hold", "method", "undetermined_fraction",
            "refined", "rechecked", "changed", "nfev", "wall_time_s")
    return {"out": str(out), "cells": int(ds["state"].size),
            **{name: int(n) for name, n in zip(STATE_MEANINGS_3D.split(), counts,
                                                strict=True)},
            **{k: ds.attrs[k] for k in keep if k in ds.attrs}}


def write_spatial_map(out: str, theta0: Any, c: Any, ratio: float, phi0: float,
                      phi_rate0: float = 0.0, omega0: float = 0.0, *, force: bool = False,
                      **kw: Any) -> dict[str, Any]:
    """Compute :func:`spatial_map` and write it to ``out`` (.nc or .zarr, atomically);
    return :func:`summary`.

    Examples
    --------
    >>> import os, tempfile
    >>> from tetherdyn.maps.spatial import write_spatial_map
    >>> out = os.path.join(tempfile.mkdtemp(), "m.nc")
    >>> write_spatial_map(out, [0.2, 1.2], [0.3], 10.0, 0.05)["cells"]
    2
    """
    from .spatial_phi import check_out, write_dataset

    check_out(out, force)
    ds = spatial_map(theta0, c, ratio, phi0, phi_rate0, omega0, **kw)
    write_dataset(ds, out)
    return summary(ds, out)
