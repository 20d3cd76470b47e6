"""theta0-c~ retrieval maps at a given out-of-plane start phi0 (the 3-D dumbbell).

Every cell (c~, theta0) starts at (theta0, omega0, phi0, phi_rate0) and is integrated with
the compiled unit-vector kernel of :mod:`tetherdyn.maps.kernels3d` (adaptive DOP853, rtol 1e-10
by default, the same equations as :func:`tetherdyn.dynamics.spatial.simulate_spatial`). States:

- 0 oscillating: E3 < 3/2 at the end of the reel-in (certain);
- 1 / 2 spinning prograde / retrograde (sign of theta' at the end of the reel-in, or at the
  early stop): theta passed +-pi/2 during the reel-in, or, with E3 >= 3/2, during the hold.
  During a retrieval a cell stops as soon as its passage has been seen and E3 > 5/2, after
  which E3 cannot return below 5/2 (:data:`tetherdyn.maps.kernels3d.SPIN_EXIT_ENERGY_3D`); its
  ``energy`` is then E3 at the stop, a lower bound;
- 3 undetermined: E3 >= 3/2 and no passage within the hold (default
  :data:`tetherdyn.dynamics.spatial.DEFAULT_HOLD_3D`, stopped at the first passage).

Only the cells with E3 >= 3/2 and no passage yet are held, so the hold costs little. There
is no fast pass or accuracy pass here: each cell is the adaptive integration itself.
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


def spatial_map(theta0: Any, c: Any, ratio: float, phi0: float, phi_rate0: float = 0.0,
                omega0: float = 0.0, *, law: str = "exponential",
                hold: float | None = None, stop_ramp: float = 0.0, rtol: float = 1e-10,
                atol: float = 1e-12) -> Any:
    """Compute the 3-D theta0-c~ map at ``phi0`` (rad) and return an ``xarray.Dataset``.

    Dims ("c", "theta0"); variables energy (E3 at the end of the reel-in), state (int8,
    module docstring), amplitude (asin sqrt(2 E3 / 3) where oscillating, else NaN), tumbled,
    phi_end (rad); attrs with every parameter, the hold used, the share of undetermined
    cells, the function evaluations and the wall time.
    """
    import xarray as xr

    from . import kernels, kernels3d

    th = _checks.finite_array("theta0", theta0)
    cc = _checks.finite_array("c", c)
    ratio = _checks.finite("ratio (R = L_i / L_f)", ratio)
    if ratio == 1.0 or np.any(cc == 0.0):
        raise ValueError("a map needs a reel-in: R != 1 and every c~ nonzero")
    for value in np.unique(cc):
        _checks.reel_in(float(value), ratio)
    phi0 = _checks.finite("phi0 (rad)", phi0)
    if abs(phi0) > 0.5 * math.pi:
        raise ValueError(f"phi0 must be in [-pi/2, pi/2], got {phi0!r}")
    phi_rate0 = _checks.finite("phi_rate0", phi_rate0)
    omega0 = _checks.finite("omega0", omega0)
    _checks.choice("law", law, LAW_NAMES)
    hold = DEFAULT_HOLD_3D if hold is None else _checks.nonnegative("hold", hold)
    rtol = _checks.positive("rtol", rtol)
    atol = _checks.positive("atol", atol)
    tau_min = float(np.min(np.log(ratio) / cc))
    stop_ramp = check_stop_ramp(stop_ramp, tau_min)
    code = kernels.LAW_CODES[law]
    lawp = np.ascontiguousarray(
        np.array([kernels.law_params(code, float(ci), ratio, stop_ramp) for ci in cc]))
    shape = (cc.size, th.size)
    energy = np.empty(shape)
    state = np.empty(shape, np.int8)
    tumbled = np.empty(shape, np.bool_)
    phi_end = np.empty(shape)
    nfev = np.empty(shape, np.int64)
    ok = np.empty(shape, np.bool_)
    t0 = time.perf_counter()
    exit_energy = kernels3d.SPIN_EXIT_ENERGY_3D if ratio > 1.0 else math.inf
    kernels3d.map_kernel(np.ascontiguousarray(th), lawp, omega0, phi0, phi_rate0, code, hold,
                         rtol, atol, exit_energy, energy, state, tumbled, phi_end, nfev, ok)
    wall = time.perf_counter() - t0
    if not np.all(ok):
        raise RuntimeError(f"{int(np.sum(~ok))} cells failed to integrate (step size "
                           "underflow)")
    with np.errstate(invalid="ignore"):
        amp = np.where(state == 0, np.arcsin(np.sqrt(np.clip(2 * energy / 3, 0, 1))), np.nan)
    dims = ("c", "theta0")
    ds = xr.Dataset(
        {"energy": (dims, energy, {"long_name": "Jacobi integral E3 at the end of the "
                                                "reel-in", "units": "1"}),
         "state": (dims, state, {"long_name": "state after the reel-in (3-D)",
                                 "flag_values": STATE_FLAGS_3D,
                                 "flag_meanings": STATE_MEANINGS_3D}),
         "amplitude": (dims, amp, {"long_name": "bound on the angle from the local "
                                                "vertical after the reel-in (NaN unless "
                                                "oscillating)", "units": "rad"}),
         "tumbled": (dims, tumbled, {"long_name": "theta passed +-pi/2 during the reel-in"}),
         "phi_end": (dims, phi_end, {"long_name": "phi at the end of the reel-in",
                                     "units": "rad"})},
        coords={"c": ("c", cc, {"long_name": "nondimensional reel rate c~", "units": "1"}),
                "theta0": ("theta0", th, {"long_name": "initial angle from local vertical",
                                          "units": "rad"})},
        attrs={"ratio": ratio, "phi0": phi0, "phi_rate0": phi_rate0, "omega0": omega0,
               "law": law, "hold": hold, "stop_ramp": stop_ramp, "rtol": rtol, "atol": atol,
               "model": "3-D dumbbell (unit vector), compiled DOP853",
               "undetermined_fraction": float(np.mean(state == 3)),
               "nfev": int(np.sum(nfev)), "wall_time_s": wall})
    return ds


def write_spatial_map(out: str, theta0: Any, c: Any, ratio: float, phi0: float,
                      phi_rate0: float = 0.0, omega0: float = 0.0, *, force: bool = False,
                      **kw: Any) -> dict[str, Any]:
    """Compute :func:`spatial_map` and write it to ``out`` (.nc, atomically); return a
    summary (cells, counts per state, undetermined share, hold, nfev, wall time)."""
    from tetherdyn.files import atomic as io

    io.check_output(out, (".nc",), force=force)
    ds = spatial_map(theta0, c, ratio, phi0, phi_rate0, omega0, **kw)
    with io.atomic_path(out) as tmp:
        ds.to_netcdf(tmp, engine=io.NETCDF_ENGINE)
    counts = np.bincount(ds["state"].values.ravel().astype(np.int64), minlength=4)
    return {"out": str(out), "cells": int(ds["state"].size),
            **{name: int(n) for name, n in zip(STATE_MEANINGS_3D.split(), counts,
                                                strict=True)},
            "undetermined_fraction": ds.attrs["undetermined_fraction"],
            "ratio": ratio, "phi0": ds.attrs["phi0"], "phi_rate0": ds.attrs["phi_rate0"],
            "hold": ds.attrs["hold"], "nfev": ds.attrs["nfev"],
            "wall_time_s": ds.attrs["wall_time_s"]}
