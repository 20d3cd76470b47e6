"""The inputs of the 3-D maps, checked once before any work or any file.

:func:`check_spatial_map` checks a (theta0, c~) map's inputs into :class:`SpatialInputs`,
:func:`check_phi_map` a (theta0, phi0) map's into :class:`PhiInputs`; the checks they
share (:func:`check_common`, :func:`check_phi0`) serve the 3-D sweep too. The state codes
and the default hold are here, as the inputs and the files both name them.

**The 3-D sweep's inputs, validated once (:func:`make_sweep3d`), and the ``--phi0`` angles
of the command line**.

A 3-D sweep (:mod:`tetherdyn.maps.spatial_sweep`) is a :class:`~tetherdyn.maps.spec.SweepSpec`
of a :class:`~tetherdyn.maps.spec.SpatialSpec`: the planar sweep of its (R, omega0) pairs
and the phi0 values; a scalar is an attr, an array a dimension. Its variables and state
codes are :data:`tetherdyn.maps.schema.SPATIAL_SCHEMA`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from tetherdyn._lazy import moved_names
from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core.checks import parse_angle, sweep_values
from tetherdyn.core.laws import check_law, check_stop_ramp
from tetherdyn.core.spatial import DEFAULT_HOLD_3D

from .inputs import MAX_STEP, MIN_CHUNK_CELLS, MIN_STEP, default_chunks, make_sweep, work_steps
from .spec import DEFAULT_MARGIN, DEFAULT_STEP, SpatialSpec, SweepSpec

#: Names this module used to re-export, each with the module that defines it: they still
#: import from here, with a DeprecationWarning, until 0.2.
MOVED = dict.fromkeys(("STATE_FLAGS_3D", "STATE_MEANINGS_3D"), "tetherdyn.maps.schema")
__getattr__ = moved_names(__name__, MOVED)

METHODS_3D = ("fast", "dop853")
#: Default hold of a 3-D map cell: that of :func:`tetherdyn.simulate` in 3-D (20 pi, ended
#: at the first passage). Measured on the standard map (module docstring): 1.32 % of the
#: cells end undetermined with it, 1.18 % with a hold 8 times longer.
DEFAULT_HOLD = DEFAULT_HOLD_3D


def check_common(ratio: float, phi_rate0: float, omega0: float, law: str,
                 hold: float | None, method: str, step: float,
                 margin: float) -> tuple[float, float, float, float, float, float]:
    """Validate the inputs both 3-D maps share.

    Parameters
    ----------
    ratio, phi_rate0, omega0, law, hold, method, step, margin
        As :func:`spatial_map`.

    Returns
    -------
    tuple
        (ratio, phi_rate0, omega0, hold, step, margin), the default hold filled in.

    Raises
    ------
    ValueError
        Saying which input is wrong and what is allowed.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_inputs import check_common
    >>> check_common(10, 0, 0, "exponential", None, "fast", 0.2, 0.01)[3]  # 20 pi
    62.83185307179586
    """
    ratio = _checks.finite("ratio (R = L_i / L_f)", ratio)
    if ratio == 1.0:
        raise ValueError("a map needs a reel-in: R != 1")
    phi_rate0 = _checks.finite("phi_rate0", phi_rate0)
    omega0 = _checks.rate("omega0", omega0)  # as the planar map (a phi_map's planar rows)
    check_law(law)
    _checks.choice("method", method, METHODS_3D)
    hold = DEFAULT_HOLD if hold is None else _checks.duration("hold", hold)  # as simulate
    step = _checks.positive("step", step)
    if not MIN_STEP <= step <= MAX_STEP:
        raise ValueError(f"step must be in [{MIN_STEP:g}, {MAX_STEP:g}] (default "
                         f"{DEFAULT_STEP}), got {step!r}")
    margin = _checks.positive("margin", margin)
    return ratio, phi_rate0, omega0, hold, step, margin


def check_threads(threads: Any) -> int | None:
    """``threads`` of a 3-D map or sweep: None (all cores) or 1 to
    :data:`tetherdyn.core.limits.MAX_THREADS` (the planar map's bound).

    Examples
    --------
    >>> from tetherdyn.maps.spatial_inputs import check_threads
    >>> check_threads(2), check_threads(None)
    (2, None)
    """
    if threads is not None and (isinstance(threads, bool)
                                or not isinstance(threads, (int, np.integer))
                                or not 1 <= threads <= limits.MAX_THREADS):
        raise ValueError(f"threads must be from 1 to {limits.MAX_THREADS}, got {threads!r}")
    return None if threads is None else int(threads)


def work_3d(planar: Any, copies: int, held_cells: int, hold: float) -> float:
    """Upper estimate of a 3-D map's or sweep's fast-pass work in cell-steps: the planar
    map's estimate of the same grid (:func:`tetherdyn.maps.inputs.work_steps`, the reel-in)
    for each of ``copies`` phi0 values, plus the whole hold (``hold / step`` steps) for
    each of the ``held_cells`` cells out of the plane (those in the plane never hold).

    Parameters
    ----------
    planar
        The planar sweep of the same grid (:func:`tetherdyn.maps.inputs.make_sweep`).
    copies
        How many times the grid is computed (phi0 values).
    held_cells
        Cells out of the plane (each may run the whole hold).
    hold
        The hold (nondimensional).

    Returns
    -------
    float

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> round(work_3d(make_sweep([0.1, 0.2], [0.5], 10.0), 1, 2, 2.0))  # 48 + 2 x 11
    70
    """
    return work_steps(planar) * copies + held_cells * (hold / planar.base.step + 1.0)


def refuse_work(what: str, theta0: Any, c: Any, ratio: float, omega0: float, *,  # noqa: PLR0913 (documented entry point; options keyword-only)
                copies: int, held_cells: int, hold: float, law: str, step: float,
                margin: float, stop_ramp: float, max_steps: Any) -> None:
    """Refuse a 3-D map beyond the planar map's work cap (``max_steps``, default
    :data:`tetherdyn.core.limits.MAP_MAX_STEPS`; None: no cap), estimated by
    :func:`work_3d`, with the estimate in the message (a
    :class:`tetherdyn.core.limits.WorkLimitError`).

    Parameters
    ----------
    what
        The map, as the message names it.
    theta0, c, ratio, omega0, law, step, margin, stop_ramp
        The grid and its settings, as :func:`tetherdyn.maps.inputs.make_sweep`.
    copies, held_cells, hold
        As :func:`work_3d`.
    max_steps
        The cap (None: no cap).

    Raises
    ------
    tetherdyn.core.limits.WorkLimitError
        When the estimate exceeds ``max_steps``.

    Examples
    --------
    >>> refuse_work("a map", [0.1], [0.3], 10.0, 0.0, copies=1, held_cells=1, hold=1.0,
    ...             law="exponential", step=0.2, margin=0.01, stop_ramp=0.0, max_steps=1e3)
    >>> refuse_work("a map", [0.1], [1e-5], 10.0, 0.0, copies=1, held_cells=1, hold=1.0,
    ...             law="exponential", step=0.2, margin=0.01, stop_ramp=0.0,
    ...             max_steps=1e3)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    tetherdyn.core.limits.WorkLimitError: a map needs about 1.15e+06 fast-pass cell-steps...
    """
    max_steps = limits.check_cap("max_steps", max_steps)
    planar = make_sweep(theta0, c, ratio, omega0, law=law, step=step, margin=margin,
                        stop_ramp=stop_ramp, max_steps=None)
    limits.refuse(what, work_3d(planar, copies, held_cells, hold), max_steps,
                  "fast-pass cell-steps")


#: The message of a start on the orbit normal (phi0 = +-pi/2 at rest out of the plane).
NORMAL_EQUILIBRIUM = ("phi0 = +-pi/2 with phi_rate0 = 0 is the equilibrium along the orbit "
                      "normal, where the tether is compressed (tension -L~ - L~'' < 0): no "
                      "retrieval to classify; stop the phi0 range short of it (e.g. 89deg)")


def check_off_normal(phi0: Any, phi_rate0: float) -> None:
    """Refuse starts on the orbit normal: phi0 = +-pi/2 with phi_rate0 = 0 is an equilibrium
    whatever theta0 (e = +-z, e' = 0) with a compressed tether, which both 3-D paths would
    otherwise classify from round-off (as ``simulate`` refuses it).

    Examples
    --------
    >>> import math
    >>> check_off_normal([0.0, 1.0], 0.0)
    >>> check_off_normal([0.0, math.pi / 2], 0.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: phi0 = +-pi/2 with phi_rate0 = 0 is the equilibrium along the orbit normal...
    """
    if phi_rate0 == 0.0 and np.any(np.abs(np.asarray(phi0, dtype=float)) == 0.5 * math.pi):
        raise ValueError(NORMAL_EQUILIBRIUM)


def check_phi0(phi0: Any) -> float:
    """A finite phi0 in [-pi/2, pi/2] (rad).

    Parameters
    ----------
    phi0
        Out-of-plane start angle, rad.

    Returns
    -------
    float
        ``phi0`` as a float.

    Raises
    ------
    ValueError
        If it is not finite or outside [-pi/2, pi/2].

    Examples
    --------
    >>> from tetherdyn.maps.spatial_inputs import check_phi0
    >>> check_phi0(0.25)
    0.25
    """
    phi0 = _checks.finite("phi0 (rad)", phi0)
    if abs(phi0) > 0.5 * math.pi:
        raise ValueError(f"phi0 must be in [-pi/2, pi/2], got {phi0!r}")
    return phi0


@dataclass(frozen=True)
class SpatialInputs:
    """The checked inputs of a 3-D theta0-c~ map (:func:`check_spatial_map`), as
    :func:`spatial_map` takes them (the default hold filled in, the stop ramp checked)."""

    theta0: np.ndarray
    c: np.ndarray
    ratio: float
    phi0: float
    phi_rate0: float
    omega0: float
    law: str
    hold: float
    stop_ramp: float
    method: str
    step: float
    margin: float

    @property
    def shape(self) -> tuple[int, int]:
        """(c, theta0) sizes of the map."""
        return (self.c.size, self.theta0.size)


def check_spatial_map(theta0: Any, c: Any, ratio: float, phi0: float, phi_rate0: float = 0.0,  # noqa: PLR0913 (documented entry point; options keyword-only)
                      omega0: float = 0.0, *, law: str = "exponential",
                      hold: float | None = None, stop_ramp: float = 0.0,
                      method: str = "fast", step: float = DEFAULT_STEP,
                      margin: float = DEFAULT_MARGIN,
                      max_steps: float | None = limits.MAP_MAX_STEPS) -> SpatialInputs:
    """Validate the inputs of :func:`spatial_map` once, before any work (its writer calls
    it before it touches the output).

    Parameters
    ----------
    theta0, c, ratio, phi0, phi_rate0, omega0, law, hold, stop_ramp, method, step, margin
        As :func:`spatial_map`.
    max_steps
        Cap on the estimated work in fast-pass cell-steps (:func:`refuse_work`; None: no
        cap).

    Returns
    -------
    SpatialInputs

    Raises
    ------
    ValueError
        Saying which input is wrong and what is allowed.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_inputs import check_spatial_map
    >>> check_spatial_map([0.1, 0.2], [0.3], 10.0, 0.1).shape
    (1, 2)
    >>> check_spatial_map([0.1], [0.3], 10.0, 2.0)
    Traceback (most recent call last):
    ...
    ValueError: phi0 must be in [-pi/2, pi/2], got 2.0
    """
    th = _checks.finite_array("theta0", theta0)
    for value in (float(th.min()), float(th.max())):
        _checks.angle("theta0", value)  # as the planar and the (theta0, phi0) maps
    cc = _checks.finite_array("c", c)
    ratio, phi_rate0, omega0, hold, step, margin = check_common(
        ratio, phi_rate0, omega0, law, hold, method, step, margin)
    if np.any(cc == 0.0):
        raise ValueError("a map needs a reel-in: every c~ nonzero")
    for value in np.unique(cc):
        _checks.reel_in(float(value), ratio)
    phi0 = check_phi0(phi0)
    check_off_normal(phi0, phi_rate0)
    stop_ramp = check_stop_ramp(stop_ramp, float(np.min(np.log(ratio) / cc)))
    in_plane = phi0 == 0.0 and phi_rate0 == 0.0
    refuse_work(f"this 3-D map ({cc.size * th.size:.3g} cells)", th, cc, ratio, omega0,
                copies=1, held_cells=0 if in_plane else cc.size * th.size, hold=hold,
                law=law, step=step, margin=margin, stop_ramp=stop_ramp, max_steps=max_steps)
    return SpatialInputs(theta0=th, c=cc, ratio=ratio, phi0=phi0, phi_rate0=phi_rate0,
                         omega0=omega0, law=law, hold=hold, stop_ramp=stop_ramp,
                         method=method, step=step, margin=margin)


# ---- the 3-D sweep's inputs and the --phi0 angles ------------------------------------
#: Counts recorded per slice: evaluations are right-hand-side or kick evaluations.
COUNTS = ("refined", "rechecked", "changed", "evaluations")

ProgressFn = Callable[[int, int], None]


def _phi_values(phi0: Any) -> tuple[np.ndarray, bool]:
    if np.ndim(phi0) == 0:
        return np.array([check_phi0(phi0)]), False
    if np.size(phi0) > limits.MAX_SWEEP_VALUES:
        raise ValueError(f"phi0 must have at most {limits.MAX_SWEEP_VALUES:,} values (one map "
                         f"each), got {np.size(phi0):,}")
    arr = _checks.finite_array("phi0", phi0)
    arr = np.array([check_phi0(p) for p in arr])
    if np.unique(arr).size != arr.size:
        raise ValueError(f"phi0 values must be distinct, got {list(arr)}")
    return arr, True


def make_sweep3d(theta0: Any, c: Any, ratio: Any, omega0: Any = 0.0, phi0: Any = 0.0, *,  # noqa: PLR0913 (documented entry point; options keyword-only)
                 phi_rate0: float = 0.0, law: str = "exponential",
                 criterion: str = "energy", hold: float | None = None,
                 step: float = DEFAULT_STEP, margin: float = DEFAULT_MARGIN,
                 stop_ramp: float = 0.0, chunks: tuple[int, int] | None = None,
                 max_cells: int | None = None,
                 max_steps: float | None = limits.MAP_MAX_STEPS) -> SweepSpec:
    """Validate a 3-D map or sweep once, before any work: a :class:`~.spec.SweepSpec`
    whose base is a :class:`~.spec.SpatialSpec`, phi0 its last lead dimension where swept.

    Parameters
    ----------
    theta0, c, ratio, omega0, phi0, phi_rate0, law, hold, step, margin, stop_ramp
        As :func:`tetherdyn.maps.spatial_sweep.sweep`.
    criterion
        "energy" (E3 and the passage in the hold, whose default is
        :data:`tetherdyn.core.spatial.DEFAULT_HOLD_3D`) or "sign-change" (theta' turns in
        the hold: the planar criterion's, with its default hold, in and out of the plane).
    chunks
        Storage chunk (rows, cols), the unit of resume and of a Dask task (default
        :func:`tetherdyn.maps.inputs.default_chunks`, with rows added up to
        :data:`~tetherdyn.maps.inputs.MIN_CHUNK_CELLS` cells: a small slice is one chunk).
    max_cells
        Most cells the sweep may have (None: the overall cap only).
    max_steps
        Cap on the estimated work in fast-pass cell-steps (None: no cap): the planar
        sweep's reel-in estimate (:func:`tetherdyn.maps.inputs.work_steps`) times the
        number of phi0 values, plus the whole hold of every cell of the slices out of the
        plane (:func:`tetherdyn.maps.spatial_inputs.work_3d`).

    Returns
    -------
    SweepSpec
        The validated sweep.

    Raises
    ------
    ValueError
        Saying which input is wrong and what is allowed.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_inputs import make_sweep3d
    >>> sw = make_sweep3d([0.1, 0.2], [0.3], [5.0, 10.0], phi0=[0.0, 0.1])
    >>> sw.dims, sw.shape
    (('ratio', 'phi0', 'c', 'theta0'), (2, 2, 1, 2))
    >>> make_sweep3d([0.1], [0.3], 10.0, phi0=[2.0])
    Traceback (most recent call last):
    ...
    ValueError: phi0 must be in [-pi/2, pi/2], got 2.0
    """
    phis, phi_dim = _phi_values(phi0)
    try:
        zero = bool(np.any(np.asarray(c, dtype=float) == 0.0))
    except (TypeError, ValueError):
        zero = False  # not numbers: make_sweep says what is wrong
    if zero:
        raise ValueError("a map needs a reel-in: every c~ nonzero")
    if chunks is None:  # the planar default, but never chunks of fewer than MIN_CHUNK_CELLS
        n_c, n_th = np.size(c), np.size(theta0)
        rows, cols = default_chunks(n_c, n_th)
        chunks = (max(rows, min(n_c, math.ceil(MIN_CHUNK_CELLS / cols))), cols)
    turns = criterion == "sign-change"
    planar = make_sweep(theta0, c, ratio, omega0, law=law, criterion=criterion,
                        hold=hold if turns else None, step=step, margin=margin,
                        stop_ramp=stop_ramp, chunks=chunks, max_steps=None)
    for r in planar.ratios:
        _, phi_rate0, _, hold_, _, _ = check_common(float(r), phi_rate0, 0.0, law, hold,
                                                    "fast", step, margin)
    if turns:  # one hold in and out of the plane: the planar criterion's (validated there)
        hold_ = planar.base.hold
    check_off_normal(phis, phi_rate0)
    b = planar.base
    base = SpatialSpec(**{f.name: getattr(b, f.name) for f in fields(b)} | {
        "hold": float(hold_), "phi0": float(phis[0]), "phi_rate0": float(phi_rate0)})
    sw = replace(planar, base=base, phis=phis, phi_dim=phi_dim)
    cells = float(np.prod(np.array(sw.shape, dtype=float)))
    if max_cells is not None and cells > max_cells:
        raise ValueError(f"a 3-D sweep of {cells:.3g} cells does not fit in memory here (at "
                         f"most {max_cells:.3g}); write it to a .zarr store, which is "
                         "written chunk by chunk")
    if cells > limits.MAX_CELLS:
        raise ValueError(f"a 3-D sweep of {cells:.3g} cells is more than "
                         f"{limits.MAX_CELLS:.3g}")
    n_slices = float(np.prod(np.array(sw.lead_shape, dtype=float)))
    if n_slices > limits.MAX_CHUNKS:
        raise ValueError(f"a 3-D sweep of {n_slices:.3g} slices is more than "
                         f"{limits.MAX_CHUNKS:,} (each slice is at least one chunk and one "
                         "task): sweep fewer R, omega0 or phi0 values")
    if sw.n_chunks > limits.MAX_CHUNKS:
        raise ValueError(f"a 3-D sweep of {sw.n_chunks:,} chunks is more than "
                         f"{limits.MAX_CHUNKS:,}: use larger --chunks")
    max_steps = limits.check_cap("max_steps", max_steps)
    held = (phis.size if turns else sum(not (float(p) == 0.0 and phi_rate0 == 0.0)
                                         for p in phis)) * math.prod(planar.shape)
    limits.refuse(f"this 3-D sweep ({cells:.3g} cells)",
                  work_3d(planar, phis.size, held, hold_), max_steps, "fast-pass cell-steps")
    return sw


def parse_angles(name: str, text: str) -> Any:
    """Angles from the command line: ``A:B:N`` (N from A to B inclusive), ``a,b,c`` or one.

    Parameters
    ----------
    name
        The option, for messages.
    text
        Each angle in rad, or with a ``deg`` (or ``rad``) suffix, e.g. ``0:10deg:6``.

    Returns
    -------
    float or numpy.ndarray or list
        One angle (rad) or the values (rad).

    Raises
    ------
    ValueError
        For a malformed value or N not an integer from 1 to the sweep cap.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_inputs import parse_angles
    >>> [round(float(x), 6) for x in parse_angles("--phi0", "0:2deg:3")]
    [0.0, 0.017453, 0.034907]
    >>> parse_angles("--phi0", "0.1, 1deg")
    [0.1, 0.017453292519943295]
    """
    return sweep_values(name, text, parse_angle,
                        "an angle (a finite number in rad, or e.g. 12deg)")


# ---- the theta0-phi0 map's inputs -----------------------------------------------------
@dataclass(frozen=True)
class PhiInputs:
    """The checked inputs of a theta0-phi0 map (:func:`check_phi_map`), as
    :func:`tetherdyn.maps.spatial.phi_map` takes them (the default hold filled in, the stop
    ramp checked)."""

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
    """Validate the inputs of :func:`tetherdyn.maps.spatial.phi_map` once, before any work
    (its writer calls it before it touches the output).

    Parameters
    ----------
    theta0, phi0, c, ratio, phi_rate0, omega0, law, hold, stop_ramp, step, margin
        As :func:`tetherdyn.maps.spatial.phi_map`.
    max_steps
        Cap on the estimated work in fast-pass cell-steps
        (:func:`refuse_work`: the planar map's estimate of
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
    >>> from tetherdyn.maps.spatial_inputs import check_phi_map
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
