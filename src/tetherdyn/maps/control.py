"""Controlled maps: the closed-loop laws of :mod:`tetherdyn.core.control` on a grid, a run,
a design's start window and a dispersion's samples (the compiled numerics:
:mod:`tetherdyn.numerics.control`).

A cell's verdict is the pendulum energy E = theta'^2/2 + (3/2) sin^2 theta at the end:

- a rate law holds the length exactly once the reel stops, so E is the hold's first
  integral and the verdict at the stop is the verdict for ever (as the open-loop energy
  criterion);
- a tension law keeps regulating the length in the hold, so its verdict is E at the end of
  the hold (default one orbit, 2 pi), after the loop has acted.

E < 3/2 is oscillating, else spinning in the sense of theta' (the map schema's codes).
Accuracy: a map's cells are flown in lock-step, many at once (a block of c~ rows, each cell
with its own adaptive DOP853 step, :func:`~tetherdyn.numerics.control.control_rows`), at
``rtol`` :data:`~tetherdyn.numerics.control.FAST_RTOL`; the cells whose end energy is
within :data:`~tetherdyn.numerics.control.DOUBT` of 3/2 (within
:data:`~tetherdyn.numerics.control.KINKED_DOUBT` where a tension met a limit) or whose
reel grazed its stop are flown again in lock-step at
:data:`~tetherdyn.numerics.control.MEDIUM_RTOL`, and those still in doubt one by one at
:data:`~tetherdyn.numerics.control.REFERENCE_RTOL`, so a verdict is that of the tight
integration wherever E is not within ~1e-9 of the separatrix. A map's other figures are its
passes': energies within ~1e-4 (1e-5 near 3/2), least tensions over the steps' ends and
stages (high by up to ~1e-2). A rate-law cell that is certainly spinning
(E > 2 + 0.05 with k theta' <= 0) is retired at once, as the open-loop map does: its
``energy_end`` is E at the exit (a lower bound) and its ``tau_reel`` and ``length_end`` are
NaN. Runs, windows and samples fly at :data:`RUN_RTOL`, every figure exact.
"""

from __future__ import annotations

import math
import os
import time
from typing import Any

import numpy as np
import xarray as xr

from tetherdyn.core import checks as _checks
from tetherdyn.core import control as _control
from tetherdyn.core.laws import make_law
from tetherdyn.core.parallel import map_threads
from tetherdyn.numerics.control import (
    CELL_FIELDS,
    DOUBT,
    F_FINISHED,
    F_SERIES,
    F_STATE,
    FAST_RTOL,
    KINKED_DOUBT,
    MEDIUM_RTOL,
    N_FIELDS,
    REFERENCE_RTOL,
    control_cell,
    control_rows,
    sample_cells,
)

from .lawcodes import LAWS
from .schema import STATE_FLAGS, STATE_MEANINGS, cf_attrs

__all__ = ["SERIES", "control_cells", "control_map", "control_samples", "fly_controlled"]

#: Columns of a run's series (:func:`fly_controlled`), all nondimensional.
SERIES = ("tau", "theta", "omega", "length", "rate", "tension")
#: Rows a run may record (accepted DOP853 steps; a retrieval takes a few hundred).
MAX_SERIES = 200_000
#: The tight tolerance of a single run (rtol).
RUN_RTOL = 1e-11
#: Rows of a c~-axis map flown in one lock-step sweep (they share its fixed cost per step;
#: a tension law's sweep then holds ~1600 cells of a 200-start map, its stages ~670 kB,
#: within a core's second-level cache; 8 rows ran 1.2 to 1.4 times faster than 4, as fast
#: as 16).
ROW_BLOCK = 8


def _setup(control: str, gains: dict[str, Any] | None, c: float, ratio: float, law: str,
           stop_ramp: float) -> tuple[Any, dict[str, float], Any, np.ndarray]:
    """Checked controller, its gains, the commanded law's table entry and its lawp."""
    ctl = _control.get_controller(control)
    fixed = ctl.check(gains)
    ratio = _checks.positive("ratio", ratio)
    if ratio <= 1.0:
        raise ValueError(f"a controlled retrieval needs R > 1, got {ratio:g}")
    c = _checks.finite("c", c)
    if c <= 0.0:
        raise ValueError(f"a controlled retrieval needs c~ > 0, got {c:g}")
    entry = LAWS[_checks.choice("law", law, tuple(LAWS))]
    ctl.check_law(law)
    make_law(law, c, ratio, stop_ramp)  # the law's own checks (ramp <= 2 tau_r, ...)
    return ctl, fixed, entry, entry.params(c, ratio, stop_ramp)


def fly_controlled(c: float, ratio: float, theta0: float, control: str,  # noqa: PLR0913 (documented entry point; options keyword-only)
                   gains: dict[str, Any] | None = None, *, omega0: float = 0.0,
                   law: str = "exponential", stop_ramp: float = 0.0,
                   hold: float = 2.0 * math.pi) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """One controlled retrieval at the tight tolerance: its summary and its series.

    Parameters are those of :func:`control_map` for one cell.

    Returns
    -------
    summary : dict
        ``control``, ``gains`` and the run's figures (nondimensional; angles in rad):
        ``tau_reel``, ``length_end`` (at the reel's stop, or the command's end for a
        tension law), ``length_final`` (at the end of the run), ``theta_end``,
        ``omega_end``, ``energy``, ``state``,
        ``tension_min``/``tension_max``, ``tension_saturated`` (time at a limit, sampled
        at the accepted steps), ``reel_speed_min``/``_max`` and ``reel_accel_min``/``_max``
        (L~' and L~''), ``stop_impulse`` (the abrupt stop's push, 0 with a ramp or a
        tension law), ``slack``, ``tumbled``, ``finished`` and ``nfev``.
    series : dict of numpy.ndarray
        :data:`SERIES` at the accepted steps.

    Examples
    --------
    >>> from tetherdyn.maps.control import fly_controlled
    >>> s, ser = fly_controlled(0.3, 10.0, 0.2, "rupp", {"a": 4, "b": 1})
    >>> s["state"], round(s["length_end"], 3), ser["tension"].size > 50
    ('oscillating', 0.11, True)
    """
    ctl, fixed, entry, lawp = _setup(control, gains, c, ratio, law, stop_ramp)
    theta0 = _checks.finite("theta0", theta0)
    omega0 = _checks.finite("omega0", omega0)
    hold = _checks.nonnegative("hold", hold)
    res = np.zeros(N_FIELDS)
    ser = np.empty((MAX_SERIES, len(SERIES)))
    control_cell(theta0, omega0, ctl.code, ctl.params(fixed), entry.code, lawp, ratio, hold,
                 RUN_RTOL, res, ser)
    n = int(res[F_SERIES])
    series = {name: ser[:n, i].copy() for i, name in enumerate(SERIES)}
    r = dict(zip(CELL_FIELDS, res.tolist(), strict=True))
    push = 0.0
    if ctl.kind == _control.RATE and stop_ramp == 0.0 and r["finished"]:
        push = min(0.0, float(series["rate"][-1]))  # the rate jumps to 0 at the stop
    from .schema import state_name

    summary = {
        "control": control, "gains": fixed, "c": c, "ratio": ratio, "law": law,
        "stop_ramp": float(stop_ramp), "hold": hold,
        "theta0": theta0, "omega0": omega0, "theta_end": r["theta_end"],
        "omega_end": r["omega_end"], "energy": r["energy_end"],
        "state": state_name(int(r["state"])), "tau_reel": r["tau_reel"],
        "length_end": r["length_end"], "length_final": r["length_final"],
        "tension_min": r["tension_min"],
        "tension_max": r["tension_max"], "tension_saturated": r["tension_saturated"],
        "reel_speed_min": r["speed_min"], "reel_speed_max": r["speed_max"],
        "reel_accel_min": r["accel_min"], "reel_accel_max": r["accel_max"],
        "stop_impulse": push, "slack": bool(r["tension_min"] <= 0.0 or push < 0.0),
        "tumbled": bool(r["tumbled"]), "finished": bool(r["finished"]),
        "nfev": int(r["nfev"]),
    }
    return summary, series


def control_cells(theta0: Any, c: float, ratio: float, control: str,  # noqa: PLR0913 (documented entry point; options keyword-only)
                  gains: dict[str, Any] | None = None, *, omega0: float = 0.0,
                  law: str = "exponential", stop_ramp: float = 0.0,
                  hold: float = 2.0 * math.pi, rtol: float = RUN_RTOL) -> dict[str, np.ndarray]:
    """Every figure of :data:`CELL_FIELDS` for a few starts at one c~, at tolerance ``rtol``
    (a design's start window: :mod:`tetherdyn.mission.control_design`).

    Parameters
    ----------
    theta0 : array_like
        Start angles (rad).
    c, ratio, control, gains, omega0, law, stop_ramp, hold
        As :func:`control_map`, for one c~.
    rtol : float
        Relative tolerance of each run.

    Returns
    -------
    dict of numpy.ndarray
        Each figure of :data:`CELL_FIELDS` per start.

    Examples
    --------
    >>> from tetherdyn.maps.control import control_cells
    >>> r = control_cells([-0.1, 0.1], 0.3, 10.0, "rate-damping", {"k": 0.6})
    >>> r["state"].tolist(), r["length_end"].round(12).tolist()
    ([0.0, 0.0], [0.1, 0.1])
    """
    ctl, fixed, entry, lawp = _setup(control, gains, c, ratio, law, stop_ramp)
    th = _checks.finite_array("theta0", np.atleast_1d(np.asarray(theta0, dtype=float)))
    omega0 = _checks.finite("omega0", omega0)
    hold = _checks.nonnegative("hold", hold)
    _checks.positive("rtol", rtol)
    out = np.zeros((th.size, N_FIELDS))
    gp, none = ctl.params(fixed), np.empty((0, len(SERIES)))
    for j, t0 in enumerate(th):
        control_cell(float(t0), omega0, ctl.code, gp, entry.code, lawp, float(ratio), hold,
                     rtol, out[j], none)
    return {name: out[:, i] for i, name in enumerate(CELL_FIELDS)}


def control_samples(theta0: Any, omega0: Any, c: Any, ratio: Any, control: str,  # noqa: PLR0913 (documented entry point; options keyword-only)
                    gains: list[dict[str, float]], *, law: str = "exponential",
                    stop_ramp: float = 0.0, hold: float = 2.0 * math.pi,
                    rtol: float = RUN_RTOL, threads: int | None = None
                    ) -> dict[str, np.ndarray]:
    """:data:`CELL_FIELDS` of samples with their own start, c~, R and gains (one each).

    Parameters
    ----------
    theta0, omega0, c, ratio : array_like
        Each sample's start angle (rad) and rate, commanded c~ and R.
    control : str
        A controller of :data:`tetherdyn.core.control.CONTROLLERS`.
    gains : list of dict
        Each sample's gains (defaults for the others).
    law, stop_ramp, hold
        As :func:`control_map`, shared by the samples.
    rtol : float
        Relative tolerance of each run.
    threads : int, optional
        Worker threads (default: all cores).

    Returns
    -------
    dict of numpy.ndarray
        Each figure of :data:`CELL_FIELDS` per sample.

    Examples
    --------
    >>> from tetherdyn.maps.control import control_samples
    >>> r = control_samples([0.1, 0.2], [0.0, 0.0], [0.3, 0.31], [10.0, 9.9],
    ...                     "rate-damping", [{"k": 0.6}, {"k": 0.5}])
    >>> r["state"].tolist(), r["length_end"].round(6).tolist()
    ([0.0, 0.0], [0.1, 0.10101])
    """
    ctl = _control.get_controller(control)
    th = _checks.finite_array("theta0", np.atleast_1d(np.asarray(theta0, dtype=float)))
    om = _checks.finite_array("omega0", np.atleast_1d(np.asarray(omega0, dtype=float)))
    cs = _checks.finite_array("c", np.atleast_1d(np.asarray(c, dtype=float)))
    rs = _checks.finite_array("ratio", np.atleast_1d(np.asarray(ratio, dtype=float)))
    if not th.size == om.size == cs.size == rs.size == len(gains):
        raise ValueError("control_samples needs one theta0, omega0, c, ratio and gains each")
    hold = _checks.nonnegative("hold", hold)
    gps = np.empty((th.size, _control.N_GAINS))
    entry = LAWS[_checks.choice("law", law, tuple(LAWS))]
    rows = []
    for j in range(th.size):
        _, _, entry, lawp = _setup(control, gains[j], cs[j], rs[j], law, stop_ramp)
        rows.append(lawp)  # a shaped law's parameters are longer than a built-in's
        gps[j] = ctl.params(gains[j])
    lawps = np.array(rows) if rows else np.empty((0, 4))
    out = np.zeros((th.size, N_FIELDS))
    n = threads or os.cpu_count() or 1
    cuts = np.linspace(0, th.size, n + 1).astype(int)

    def run(k: int) -> None:
        a, b = cuts[k], cuts[k + 1]
        sample_cells(th[a:b], om[a:b], ctl.code, gps[a:b], entry.code, lawps[a:b], rs[a:b], hold,
                 rtol, out[a:b])

    map_threads(run, range(n), n)
    return {name: out[:, i] for i, name in enumerate(CELL_FIELDS)}


#: Units and long names of the map's variables (CF attributes).
VARIABLES = {
    "energy_end": ("1", "pendulum energy at the end of the run"),
    "tau_reel": ("1", "nondimensional reel-in time"),
    "length_end": ("1", "L / L_i at the end of the reel-in"),
    "tension_min": ("1", "least nondimensional tension T / (m_bar Omega^2 L_i)"),
    "tension_saturated": ("1", "nondimensional time with the tension at a limit"),
}


def control_map(theta0: Any, c: Any, ratio: float, control: str,  # noqa: PLR0913 (documented entry point; options keyword-only)
                gains: dict[str, Any] | None = None, *, gain_axis: str | None = None,
                gain_values: Any = None, omega0: float = 0.0, law: str = "exponential",
                stop_ramp: float = 0.0, hold: float = 2.0 * math.pi,
                threads: int | None = None) -> xr.Dataset:
    """The theta0-c~ (or theta0-gain) map of a controlled retrieval.

    Parameters
    ----------
    theta0 : array_like
        Start angles (rad).
    c : array_like or float
        Commanded c~ values (one value with ``gain_axis``).
    ratio : float
        R = L_i / L_f.
    control : str
        A controller of :data:`tetherdyn.core.control.CONTROLLERS`.
    gains : dict, optional
        Its fixed gains (defaults for the others).
    gain_axis, gain_values : str, array_like, optional
        A gain to vary along the map's second axis, and its values.
    omega0, law, stop_ramp, hold
        The start rate, the commanded law, its stop ramp D and, for a tension law, the time
        flown after the commanded reel-in (nondimensional).
    threads : int, optional
        Worker threads (default: all cores).

    Returns
    -------
    xarray.Dataset
        ``state`` (CF flags) and the variables of :data:`VARIABLES` over (c or the gain,
        theta0), with the controller, gains, R and law as attributes.

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.maps.control import control_map
    >>> ds = control_map(np.linspace(-1.2, 1.2, 5), 0.3, 10.0, "rate-damping",
    ...                  gain_axis="k", gain_values=[0.0, 0.6])
    >>> ds["state"].dims, (ds["state"] == 0).sum("theta0").values.tolist()
    (('k', 'theta0'), [0, 4])
    """
    ctl = _control.get_controller(control)
    fixed = ctl.check(gains)
    th = _checks.finite_array("theta0", theta0)
    hold = _checks.nonnegative("hold", hold)
    omega0 = _checks.finite("omega0", omega0)
    if gain_axis is None:
        cs = _checks.finite_array("c", np.atleast_1d(np.asarray(c, dtype=float)))
        rows = [(float(cv), fixed) for cv in cs]
        dim, coord = "c", cs
    else:
        if gain_axis not in fixed:
            raise ValueError(f"the {control} law has no gain {gain_axis!r}; its gains are "
                             f"{', '.join(fixed)}")
        values = _checks.finite_array(gain_axis, gain_values)
        c0 = float(np.asarray(c, dtype=float).reshape(-1)[0])
        rows = [(c0, ctl.check({**fixed, gain_axis: float(v)})) for v in values]
        dim, coord = gain_axis, values
    lawps, gps = [], []
    for cv, g in rows:
        _, _, entry, lawp = _setup(control, g, cv, ratio, law, stop_ramp)
        lawps.append(lawp)
        gps.append(ctl.params(g))
    ratio = float(ratio)
    out = np.empty((len(rows), th.size, N_FIELDS))
    # blocks of rows that share their gains (a gain axis: one row each)
    size = 1 if gain_axis is not None else ROW_BLOCK
    blocks = [(a, min(a + size, len(rows))) for a in range(0, len(rows), size)]
    table = np.ascontiguousarray(lawps)

    # a rate law's hold conserves E, its verdict: the map does not fly it
    row_hold = hold if ctl.kind == _control.TENSION else 0.0

    def run(k: int) -> None:
        a, b = blocks[k]
        control_rows(th, omega0, ctl.code, gps[a], entry.code, table[a:b], ratio, row_hold,
                     out[a:b])

    t0 = time.perf_counter()
    map_threads(run, range(len(blocks)), threads or os.cpu_count() or 1)
    seconds = time.perf_counter() - t0
    dims = (dim, "theta0")
    data: dict[str, Any] = {
        "state": (dims, out[..., F_STATE].astype(np.int8),
                  {"long_name": "state after the retrieval", "flag_values": STATE_FLAGS,
                   "flag_meanings": STATE_MEANINGS}),
    }
    for name, (unit, long_name) in VARIABLES.items():
        data[name] = (dims, out[..., CELL_FIELDS.index(name)],
                      {"units": unit, "long_name": long_name})
    data["finished"] = (dims, out[..., F_FINISHED].astype(np.int8),
                        {"long_name": "the reel stopped at the final length",
                         "flag_values": np.array([0, 1], dtype=np.int8),
                         "flag_meanings": "unfinished finished"})
    coords = {"theta0": ("theta0", th, {"units": "rad", "long_name": "start angle"}),
              dim: (dim, np.asarray(coord, dtype=float),
                    {"units": "1", "long_name": "commanded c~" if dim == "c"
                     else f"gain {dim} of the {control} law"})}
    attrs = {**cf_attrs(
        f"tetherdyn closed-loop theta0-{dim} retrieval map ({control} law)",
        f"the {control} law flown from every start (model notes section 2 with the law's "
        "feedback; tetherdyn.core.control)",
        "state: the verdict after the retrieval and its hold (flag_meanings); finished: "
        "whether the reel reached its final length; nondimensional time tau = Omega t, "
        "lengths over L_i, tensions over m_bar Omega^2 L_i",
        f"DOP853 in lock-step over many cells, each with its own adaptive step, at rtol "
        f"{FAST_RTOL:g}; cells within "
        f"{DOUBT:g} of E = 3/2 ({KINKED_DOUBT:g} where a tension met a limit, or whose reel "
        f"grazed its stop) "
        f"again in lock-step at rtol {MEDIUM_RTOL:g}, those still in doubt one by one at "
        f"rtol {REFERENCE_RTOL:g}", seconds),
        "reference_integrator": f"DOP853 (compiled), rtol {REFERENCE_RTOL:g}",
        "control": control, "ratio": ratio, "law": law,
             "stop_ramp": float(stop_ramp), "hold": hold, "omega0": omega0,
             **{f"gain_{k}": v for k, v in fixed.items() if k != gain_axis}}
    if gain_axis is not None:
        attrs["c"] = rows[0][0]
    return xr.Dataset(data, coords=coords, attrs=attrs)
