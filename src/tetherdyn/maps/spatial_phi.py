"""theta0-phi0 retrieval maps at a fixed reel rate c~ (the 3-D dumbbell).

Every cell (phi0, theta0) starts at (theta0, omega0, phi0, phi_rate0) and is reeled in at
c~ to R; states, engine and accuracy pass are those of :mod:`tetherdyn.maps.spatial` (0
oscillating, 1/2 spinning prograde/retrograde, 3 undetermined). The rows out of the plane
run through the 3-D fast pass; a row in the plane (phi0 = 0 with phi_rate0 = 0) runs
through the planar map's engine (:func:`tetherdyn.maps.block.compute_block`), so it *equals*
the planar theta0-c~ map's row at this c~, cell for cell and bit for bit (in the plane the
3-D verdict is the planar one: E >= 3/2 always spins; tests/maps/test_map3d_fast.py checks the
equality).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core.laws import check_stop_ramp

from .schema import Capabilities
from .spatial import grid_dataset, write_with
from .spatial_engine import ProgressFn, compute_grid, law_rows, load_kernels
from .spatial_inputs import check_common, check_off_normal, check_phi0, refuse_work
from .spec import DEFAULT_MARGIN, DEFAULT_STEP

#: What the (theta0, phi0) map takes (not yet on the shared map engine: computed and
#: written whole, on numba's threads), declared for the command line to refuse the rest.
CAPABILITIES = Capabilities(criteria=("energy",), chunks=False, resume=False, dask=False,
                            boundaries=False)


def _planar_row(theta0: np.ndarray, c: float, ratio: float, omega0: float, law: str,
                stop_ramp: float, step: float, margin: float) -> dict[str, Any]:
    """The planar map's row at c~ (its engine, its defaults for everything else)."""
    from .block import compute_block
    from .inputs import make_spec

    spec = make_spec(theta0, [c], ratio, omega0, law=law, stop_ramp=stop_ramp, step=step,
                     margin=margin)
    b = compute_block(spec, slice(0, 1), slice(0, theta0.size))
    return {"energy": b.energy[0], "state": b.state[0], "tumbled": b.tumbled[0],
            "phi_end": np.zeros(theta0.size), "uncertain": b.uncertain[0],
            "refined": b.refined, "rechecked": b.rechecked, "changed": b.changed,
            "evals": b.evals}


@dataclass(frozen=True)
class PhiInputs:
    """The checked inputs of a theta0-phi0 map (:func:`check_phi_map`), as :func:`phi_map`
    takes them (the default hold filled in, the stop ramp checked)."""

    theta0: np.ndarray
    phi0: np.ndarray
    c: float
    ratio: float
    phi_rate0: float
    omega0: float
    law: str
    hold: float
    stop_ramp: float
    step: float
    margin: float

    @property
    def shape(self) -> tuple[int, int]:
        """(phi0, theta0) sizes of the map."""
        return (self.phi0.size, self.theta0.size)


def check_phi_map(theta0: Any, phi0: Any, c: float, ratio: float, phi_rate0: float = 0.0,  # noqa: PLR0913 (documented entry point; options keyword-only)
                  omega0: float = 0.0, *, law: str = "exponential", hold: float | None = None,
                  stop_ramp: float = 0.0, step: float = DEFAULT_STEP,
                  margin: float = DEFAULT_MARGIN,
                  max_steps: float | None = limits.MAP_MAX_STEPS) -> PhiInputs:
    """Validate the inputs of :func:`phi_map` once, before any work (its writer calls it
    before it touches the output).

    Parameters
    ----------
    theta0, phi0, c, ratio, phi_rate0, omega0, law, hold, stop_ramp, step, margin
        As :func:`phi_map`.
    max_steps
        Cap on the estimated work in fast-pass cell-steps
        (:func:`tetherdyn.maps.spatial_inputs.refuse_work`: the planar map's estimate of
        the row at ``c`` for every phi0, and the hold of the rows out of the plane; None:
        no cap).

    Returns
    -------
    PhiInputs

    Raises
    ------
    ValueError
        Saying which input is wrong and what is allowed.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_phi import check_phi_map
    >>> check_phi_map([0.1, 0.2], [0.0, 0.1, 0.2], 0.3, 10.0).shape
    (3, 2)
    >>> check_phi_map([0.1], [0.0], -0.3, 10.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: ...
    """
    th = _checks.finite_array("theta0", theta0)
    ph = np.array([check_phi0(p) for p in _checks.finite_array("phi0", phi0)])
    c = _checks.finite("c (nondimensional reel rate)", c)
    ratio, phi_rate0, omega0, hold, step, margin = check_common(
        ratio, phi_rate0, omega0, law, hold, "fast", step, margin)
    check_off_normal(ph, phi_rate0)
    if c == 0.0:
        raise ValueError("a map needs a reel-in: c~ nonzero")
    _checks.reel_in(c, ratio)
    for value in (float(th.min()), float(th.max())):
        _checks.angle("theta0", value)
    stop_ramp = check_stop_ramp(stop_ramp, math.log(ratio) / c)
    held = int(np.sum((ph != 0.0) | (phi_rate0 != 0.0))) * th.size
    refuse_work(f"this theta0-phi0 map ({ph.size * th.size:.3g} cells)", th, [c], ratio,
                omega0, copies=ph.size, held_cells=held, hold=hold, law=law, step=step,
                margin=margin, stop_ramp=stop_ramp, max_steps=max_steps)
    return PhiInputs(theta0=th, phi0=ph, c=c, ratio=ratio, phi_rate0=phi_rate0,
                     omega0=omega0, law=law, hold=hold, stop_ramp=stop_ramp, step=step,
                     margin=margin)


def phi_map(theta0: Any, phi0: Any, c: float, ratio: float, phi_rate0: float = 0.0,  # noqa: PLR0913 (documented entry point; options keyword-only)
            omega0: float = 0.0, *, law: str = "exponential", hold: float | None = None,
            stop_ramp: float = 0.0, step: float = DEFAULT_STEP,
            margin: float = DEFAULT_MARGIN, progress: ProgressFn | None = None,
            notify: Callable[[str], None] | None = None,
            max_steps: float | None = limits.MAP_MAX_STEPS) -> Any:
    """Compute the theta0-phi0 map at reel rate ``c`` and return an ``xarray.Dataset``.

    Parameters
    ----------
    theta0, phi0
        Initial in-plane angles (rad) and out-of-plane angles (rad, in [-pi/2, pi/2]), 1-D.
    c
        Nondimensional reel rate c~ (nonzero, the sign of ln R).
    ratio
        R = L_i / L_f (!= 1).
    phi_rate0, omega0
        Initial d phi / d tau and d theta / d tau of every cell.
    law, stop_ramp, hold, step, margin
        As :func:`tetherdyn.maps.spatial.spatial_map` (``method="fast"``).
    progress, notify
        As :func:`tetherdyn.maps.spatial.spatial_map`: ``progress(rows done, rows)`` over
        the rows out of the plane (rows: phi0 values), and the line before a compile.
    max_steps
        Cap on the estimated work (:func:`check_phi_map`; None: no cap).

    Returns
    -------
    xarray.Dataset
        Dims ("phi0", "theta0") with the variables of
        :func:`tetherdyn.maps.spatial.spatial_map`, coordinates phi0 (rad) and phi0_deg
        (degree), attrs with every parameter and the counts.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps.spatial_phi import phi_map
    >>> ds = phi_map([-1.0, 0.2, 1.2], np.radians([0.0, 2.0, 40.0]), 0.3, 10.0)
    >>> dict(ds.sizes), ds.state.values.tolist()
    ({'phi0': 3, 'theta0': 3}, [[1, 0, 2], [1, 0, 2], [1, 1, 2]])
    """
    inp = check_phi_map(theta0, phi0, c, ratio, phi_rate0, omega0, law=law, hold=hold,
                        stop_ramp=stop_ramp, step=step, margin=margin, max_steps=max_steps)
    return compute_phi_map(inp, progress=progress, notify=notify)


def compute_phi_map(inp: PhiInputs, *, progress: ProgressFn | None = None,
                    notify: Callable[[str], None] | None = None) -> Any:
    """:func:`phi_map` of inputs already checked (:func:`check_phi_map`).

    Parameters
    ----------
    inp
        The checked inputs.
    progress, notify
        As :func:`phi_map`.

    Returns
    -------
    xarray.Dataset
        As :func:`phi_map`.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_phi import check_phi_map, compute_phi_map
    >>> compute_phi_map(check_phi_map([0.2, 1.2], [0.0, 0.05], 0.3, 10.0)).sizes["phi0"]
    2
    """
    th, ph, c, ratio = inp.theta0, inp.phi0, inp.c, inp.ratio
    phi_rate0, omega0, law, hold = inp.phi_rate0, inp.omega0, inp.law, inp.hold
    stop_ramp, step, margin = inp.stop_ramp, inp.step, inp.margin
    code, lawp = law_rows(np.array([c]), ratio, law, stop_ramp)
    planar = (ph == 0.0) & (phi_rate0 == 0.0)
    if np.any(~planar):
        load_kernels(notify)  # its seconds are not the map's
    t0 = time.perf_counter()
    shape = (ph.size, th.size)
    g: dict[str, Any] = {"energy": np.empty(shape), "state": np.empty(shape, np.int8),
                         "tumbled": np.empty(shape, np.bool_), "phi_end": np.empty(shape),
                         "uncertain": np.empty(shape, np.bool_), "refined": 0,
                         "rechecked": 0, "changed": 0, "evals": 0}
    parts = []
    if np.any(~planar):
        rows = np.flatnonzero(~planar)
        parts.append((rows, compute_grid(
            th, ph[rows], np.ascontiguousarray(np.repeat(lawp, rows.size, axis=0)), code,
            omega0, phi_rate0, hold=hold, step=step, margin=margin, shortening=ratio > 1,
            progress=progress)))
    if np.any(planar):
        row = _planar_row(th, c, ratio, omega0, law, stop_ramp, step, margin)
        parts.append((np.flatnonzero(planar), {k: (np.broadcast_to(v, (int(planar.sum()),
                                                                       th.size))
                                                   if isinstance(v, np.ndarray) else v)
                                               for k, v in row.items()}))
    for rows, part in parts:
        for k in ("energy", "state", "tumbled", "phi_end", "uncertain"):
            g[k][rows] = part[k]
        for k in ("refined", "rechecked", "changed", "evals"):
            g[k] += part[k]
    wall = time.perf_counter() - t0
    coords = {"phi0": ("phi0", ph, {"long_name": "initial angle out of the orbital plane "
                                                 "(positive toward the orbit normal)",
                                    "units": "rad"}),
              "phi0_deg": ("phi0", np.degrees(ph), {"long_name": "initial angle out of "
                                                                 "the orbital plane",
                                                    "units": "degree"}),
              "theta0": ("theta0", th, {"long_name": "initial angle from local vertical",
                                        "units": "rad"})}
    attrs = {"c": c, "ratio": ratio, "phi_rate0": phi_rate0, "omega0": omega0, "law": law,
             "hold": hold, "stop_ramp": stop_ramp, "method": "fast", "step": step,
             "margin": margin, "planar_rows": int(planar.sum()),
             "model": "3-D dumbbell (unit vector); rows in the plane by the planar engine"}
    return grid_dataset(("phi0", "theta0"), coords, g, attrs, wall,
                        engine="3-D map engine (rows in the plane by the planar engine)")


def write_phi_map(out: str, theta0: Any, phi0: Any, c: float, ratio: float,  # noqa: PLR0913 (documented entry point; options keyword-only)
                  phi_rate0: float = 0.0, omega0: float = 0.0, *, force: bool = False,
                  notes: Callable[[str], None] | None = None,
                  progress: ProgressFn | None = None,
                  notify: Callable[[str], None] | None = None, threads: int | None = None,
                  **kw: Any) -> dict[str, Any]:
    """Compute :func:`phi_map` and write it to ``out``, as its one writer.

    Parameters
    ----------
    out, force, notes
        As :func:`tetherdyn.maps.spatial.write_spatial_map`: the inputs checked first
        (:func:`check_phi_map`), then ``out``, the memory and the free space, all before
        ``out`` is touched; ``out`` locked while the map is computed and written.
    theta0, phi0, c, ratio, phi_rate0, omega0, progress, notify, **kw
        As :func:`phi_map` (``max_steps`` among ``kw``).
    threads
        numba's threads for the rows out of the plane (None: all cores).

    Returns
    -------
    dict
        :func:`tetherdyn.maps.spatial.summary` of the map.

    Examples
    --------
    >>> import os, tempfile
    >>> from tetherdyn.maps.spatial_phi import write_phi_map
    >>> out = os.path.join(tempfile.mkdtemp(), "m.nc")
    >>> s = write_phi_map(out, [0.2, 1.2], [0.0, 0.05], 0.3, 10.0)
    >>> s["cells"], s["oscillating"]
    (4, 2)
    """
    inp = check_phi_map(theta0, phi0, c, ratio, phi_rate0, omega0, **kw)
    return write_with(compute_phi_map, inp, "theta0-phi0 map", out, force=force, notes=notes,
                      progress=progress, notify=notify, threads=threads)
