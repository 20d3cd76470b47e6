"""Map and sweep inputs, validated once at the boundary: :func:`make_spec`,
:func:`make_sweep` and the caps of :mod:`tetherdyn.core.limits`.

Everything below the boundary (kernels, engines, sinks) trusts a :class:`~.spec.MapSpec` or
:class:`~.spec.SweepSpec` built here. Bad input is one :class:`ValueError` that says what was
wrong and what is allowed, raised before anything is computed or written.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core.equilibria import EXISTENCE_LIMIT
from tetherdyn.core.laws import check_law, check_stop_ramp
from tetherdyn.core.model import HALF_PERIOD_MIN

from .criteria import CRITERIA, Criterion
from .spec import DEFAULT_MARGIN, DEFAULT_STEP, MapSpec, SweepSpec

#: Bytes a cell takes in memory across the output variables and working arrays.
BYTES_PER_CELL = 64
#: Smallest fast-pass step: 1/2000 of the default, far finer than its accuracy needs.
MIN_STEP = 1e-4
#: Largest fast-pass step: a seventh of the shortest libration period (~3.6).
MAX_STEP = 0.5
#: Default hold of the sign-change criterion: about 11 small-amplitude libration periods.
DEFAULT_SIGN_CHANGE_HOLD = 40.0
#: Cells of one storage chunk by default: 2^16, 1.2 MB over the five variables (two float64,
#: three one-byte), so a 10^6-cell map is 16 chunks and a 10^8-cell one 1,600.
CHUNK_CELLS = 2**16
#: Widest default chunk along theta0.
CHUNK_COLS = 2048
#: Fewest storage chunks along c~ a map is cut into by default: chunks are the unit of a
#: Dask task, and a map needs several per worker to balance (small c~ rows cost most).
MIN_CHUNK_ROWS = 16
#: Fewest cells of a storage chunk (those of the grid it holds, or the whole map if that is
#: smaller) when a map or sweep has more than :data:`MAX_SMALL_CHUNKS` chunks. Each chunk
#: costs a task, an index entry and five files (issue 30 measured ~10 ms and ~20 kB each:
#: 100,000 chunks of 10 cells took 18 minutes and 2 GB for a 1-second map). The default
#: chunks of a map always hold at least this many (:data:`CHUNK_COLS`).
MIN_CHUNK_CELLS = CHUNK_COLS
#: Chunks of one map or sweep that may be of any size (some 10 s of bookkeeping in all).
MAX_SMALL_CHUNKS = 1024
#: Share of the available memory an in-memory map may take.
MEMORY_SHARE = 0.5
#: Largest |c~| of the command line's default grid: the note's Fig. 6 range, which is the
#: equilibria's existence limit 3/4.
DEFAULT_C_MAX = EXISTENCE_LIMIT
#: theta0 range of the reports' square maps: every start from -pi/2 to pi/2 (rad).
FULL_THETA0_RANGE = (-math.pi / 2, math.pi / 2)


def default_chunks(n_c: int, n_theta0: int) -> tuple[int, int]:
    """Storage chunk (rows, cols) for a grid of this shape.

    At most :data:`CHUNK_CELLS` cells, at most :data:`CHUNK_COLS` columns, and at least
    :data:`MIN_CHUNK_ROWS` chunks along c~ where the grid has the rows.

    Parameters
    ----------
    n_c, n_theta0 : int
        Grid points along c~ and theta0.

    Returns
    -------
    tuple of int

    Examples
    --------
    >>> default_chunks(1000, 1000)
    (63, 1000)
    """
    cols = min(n_theta0, CHUNK_COLS)
    rows = min(CHUNK_CELLS // cols, math.ceil(n_c / MIN_CHUNK_ROWS))
    return (max(1, min(n_c, rows)), cols)


def _check_hold(rule: Criterion, hold: float | None) -> float:
    if not rule.needs_hold:
        hold = 0.0 if hold is None else _checks.nonnegative("hold", hold)
        return _checks.duration("hold", hold)
    hold = DEFAULT_SIGN_CHANGE_HOLD if hold is None else _checks.positive("hold", hold)
    if hold < HALF_PERIOD_MIN:
        raise ValueError(
            f"hold {hold:g} is shorter than half the shortest libration period "
            f"(pi/sqrt(3) = {HALF_PERIOD_MIN:.4f}): no libration can change the sign of "
            f"theta' within it, so the sign-change criterion would call every cell "
            f"spinning; give a hold of at least {HALF_PERIOD_MIN:.4f} (default "
            f"{DEFAULT_SIGN_CHANGE_HOLD:g}) or use the exact energy criterion")
    return _checks.duration("hold", hold)


def _check_chunks(chunks: Any) -> tuple[int, int]:
    if (len(chunks) != 2 or any(isinstance(x, bool) or not isinstance(x, (int, np.integer))
                                or x < 1 for x in chunks)):
        raise ValueError(f"chunks must be two integers >= 1, got {_checks.shorten(repr(chunks))}")
    rows, cols = int(chunks[0]), int(chunks[1])
    if rows * cols > limits.MAX_CHUNK_CELLS:
        raise ValueError(f"a chunk of {_checks.integer_text(rows)} x "
                         f"{_checks.integer_text(cols)} cells is more than "
                         f"{limits.MAX_CHUNK_CELLS:,} cells (each chunk is computed in memory)")
    return rows, cols


def check_chunk_count(chunks: tuple[int, int], n_c: int, n_theta0: int, maps: int = 1) -> None:
    """Refuse chunks too small for their number: ``maps`` maps of ``n_c`` x ``n_theta0``
    cut into more than :data:`MAX_SMALL_CHUNKS` chunks need :data:`MIN_CHUNK_CELLS` cells a
    chunk (or the whole map, if it is smaller).

    Parameters
    ----------
    chunks : tuple of int
        The storage chunk (rows, cols), checked by ``_check_chunks``.
    n_c, n_theta0 : int
        Grid points along c~ and theta0.
    maps : int, optional
        Maps of the sweep (one chunk spans one map).

    Examples
    --------
    >>> check_chunk_count((4, 8), 16, 32)  # 16 chunks: any size
    >>> check_chunk_count((1, 10), 1000, 1000)
    Traceback (most recent call last):
    ...
    ValueError: chunks of 1 x 10 cells cut the 1000 x 1000 map into 100,000 chunks; more \
than 1,024 chunks need at least 2,048 cells each (or the whole map): use larger --chunks
    """
    rows, cols = chunks
    n_chunks = maps * math.ceil(n_c / rows) * math.ceil(n_theta0 / cols)
    held = min(rows, n_c) * min(cols, n_theta0)
    if n_chunks > MAX_SMALL_CHUNKS and held < min(MIN_CHUNK_CELLS, n_c * n_theta0):
        what = f"the {n_c} x {n_theta0} map" if maps == 1 else \
            f"{maps:,} maps of {n_c} x {n_theta0}"
        raise ValueError(f"chunks of {rows} x {cols} cells cut {what} into {n_chunks:,} "
                         f"chunks; more than {MAX_SMALL_CHUNKS:,} chunks need at least "
                         f"{MIN_CHUNK_CELLS:,} cells each (or the whole map): use larger "
                         "--chunks")


def make_spec(theta0: Any, c: Any, ratio: float, omega0: float = 0.0, *,  # noqa: PLR0913 (documented entry point; options keyword-only)
              law: str = "exponential", criterion: str = "energy", hold: float | None = None,
              step: float = DEFAULT_STEP, margin: float = DEFAULT_MARGIN,
              chunks: tuple[int, int] | None = None, max_cells: int | None = None,
              stop_ramp: float = 0.0) -> MapSpec:
    """Validate map inputs once and return a :class:`MapSpec`.

    Parameters
    ----------
    theta0 : array_like
        Initial angles (rad), 1-D, finite.
    c : array_like
        Reel rates c~ (1), 1-D, all with the sign of ln R, none zero.
    ratio : float
        R = L_i / L_f (1), not 1.
    omega0 : float, optional
        Initial rate d theta / d tau (1).
    law, criterion : str, optional
        A name of :data:`~tetherdyn.maps.lawcodes.LAWS` and of
        :data:`~tetherdyn.maps.criteria.CRITERIA`.
    hold : float, optional
        Hold of the sign-change criterion (nondimensional time; default
        :data:`DEFAULT_SIGN_CHANGE_HOLD`; at least pi/sqrt(3)); unused by the energy one.
    step, margin : float, optional
        Fast-pass step (nondimensional time, :data:`MIN_STEP` to :data:`MAX_STEP`) and the
        energy margin around 3/2 inside which cells are refined (1).
    chunks : tuple of int, optional
        Storage chunk (rows, cols); default :func:`default_chunks`.
    max_cells : int, optional
        Reject grids of more cells (those that would not fit in memory).
    stop_ramp : float, optional
        Duration D of the smooth stop (nondimensional time; 0: abrupt), at most 2 tau_r of
        the fastest row (:mod:`tetherdyn.core.laws`).

    Returns
    -------
    MapSpec

    Raises
    ------
    ValueError
        For any input out of range, saying what is allowed.

    Examples
    --------
    >>> make_spec([0.1], [0.3], 10.0, criterion="sign-change").hold
    40.0
    >>> make_spec([0.1], [-0.3], 10.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: the sign of c~ (-0.3) must match ln R (R = 10.0): ...
    """
    th = _checks.finite_array("theta0", theta0)
    cc = _checks.finite_array("c", c)
    for value in (float(th.min()), float(th.max())):
        _checks.angle("theta0", value)
    ratio = _checks.finite("ratio (R = L_i / L_f)", ratio)
    for value in (float(cc.min()), float(cc.max())):
        _checks.reel_in(value, ratio)
    if ratio == 1.0:
        raise ValueError("ratio R = 1 is no reel-in: a map needs R > 1 (or 0 < R < 1)")
    if np.any(cc == 0.0) or (np.any(cc > 0) and np.any(cc < 0)):
        raise ValueError("c must not contain 0 and must have one sign (that of ln R)")
    omega0 = _checks.rate("omega0", omega0)
    check_law(law)  # a built-in name (LAWS) or "table:FILE.csv"
    _checks.choice("criterion", criterion, tuple(CRITERIA))
    hold = _check_hold(CRITERIA[criterion], hold)
    step = _checks.positive("step", step)
    if step > MAX_STEP:
        raise ValueError(f"step must be <= {MAX_STEP:g} (the libration period is ~3.6), "
                         f"got {step!r}")
    if step < MIN_STEP:
        raise ValueError(f"step must be >= {MIN_STEP:g} (the default {DEFAULT_STEP:g} already "
                         f"resolves the energy to ~3e-4), got {step!r}")
    margin = _checks.positive("margin", margin)
    tau_min = math.log(ratio) / float(cc[np.argmax(np.abs(cc))])
    stop_ramp = check_stop_ramp(stop_ramp, tau_min)
    chunks = _check_chunks(default_chunks(cc.size, th.size) if chunks is None else chunks)
    check_chunk_count(chunks, cc.size, th.size)
    cells = th.size * cc.size  # the cap on all cells is checked by make_sweep
    if max_cells is not None and cells > max_cells:
        raise ValueError(
            f"a {cc.size} x {th.size} grid ({cells:.3g} cells, "
            f"~{cells * BYTES_PER_CELL / 2**30:.1f} GiB) does not fit in memory here (at most "
            f"{max_cells:.3g} cells); write it to a .zarr store, which streams chunk by chunk"
        )
    return MapSpec(theta0=th, c=cc, ratio=ratio, omega0=omega0, law=law, criterion=criterion,
                   hold=float(hold), step=step, margin=margin, stop_ramp=stop_ramp,
                   chunks=chunks)


def memory_cells(bytes_per_cell: int = BYTES_PER_CELL) -> int:
    """How many cells fit in :data:`MEMORY_SHARE` of the memory available now.

    Parameters
    ----------
    bytes_per_cell : int, optional
        Memory of one cell, bytes (default :data:`BYTES_PER_CELL`, the planar map's).

    Returns
    -------
    int

    Examples
    --------
    >>> memory_cells() > 1000
    True
    """
    import psutil

    return int(psutil.virtual_memory().available * MEMORY_SHARE // bytes_per_cell)


def build_grid(ratio: float, c_range: tuple[float, float] | None, c_points: int,
               theta0_range: tuple[float, float], theta0_points: int
               ) -> tuple[np.ndarray, np.ndarray]:
    """The theta0 and c~ axes of a map from the command line's grid options.

    Parameters
    ----------
    ratio : float
        R = L_i / L_f (1): the default c~ axis is (0, 0.75] without 0, or [-0.75, 0) for
        R < 1.
    c_range : tuple of float or None
        (first, last) c~ (1), or None for the default.
    c_points, theta0_points : int
        Points along c~ and theta0.
    theta0_range : tuple of float
        (first, last) theta0 (rad).

    Returns
    -------
    tuple of numpy.ndarray
        (theta0, c).

    Examples
    --------
    >>> th, c = build_grid(10.0, None, 3, (-1.0, 1.0), 3)
    >>> th.tolist(), c.tolist()
    ([-1.0, 0.0, 1.0], [0.25, 0.5, 0.75])
    """
    if c_range is None:
        top = DEFAULT_C_MAX if ratio >= 1.0 else -DEFAULT_C_MAX
        # c_points after 0, which is dropped: the cap is on the points asked for
        n = _checks.points("c", c_points) + 1
        c = _checks.grid("c", min(0.0, top), max(0.0, top), n, cap=limits.MAX_AXIS_POINTS + 1)
        c = c[1:] if top > 0 else c[:-1]
    else:
        c = _checks.grid("c", c_range[0], c_range[1], c_points)
    th = _checks.grid("theta0", theta0_range[0], theta0_range[1], theta0_points)
    return th, c


def square_grid(points: int, ratio: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """The reports' square map grid: :func:`build_grid` with the default c~ axis and
    :data:`FULL_THETA0_RANGE`, ``points`` along each.

    Parameters
    ----------
    points : int
        Points along theta0 and along c~.
    ratio : float
        R = L_i / L_f; only its side of 1 matters (the sign of the c~ axis).

    Returns
    -------
    tuple of numpy.ndarray
        (theta0 (rad), c~ (1)).

    Examples
    --------
    >>> th, c = square_grid(4)
    >>> [round(float(v), 4) for v in th], c.tolist()
    ([-1.5708, -0.5236, 0.5236, 1.5708], [0.1875, 0.375, 0.5625, 0.75])
    """
    return build_grid(ratio, None, points, FULL_THETA0_RANGE, points)


def _values(name: str, value: Any) -> tuple[np.ndarray, bool]:
    if np.ndim(value) == 0:
        return np.array([_checks.finite(name, value)]), False
    if np.size(value) > limits.MAX_SWEEP_VALUES:
        raise ValueError(f"{name} must have at most {limits.MAX_SWEEP_VALUES:,} values (one "
                         f"map each), got {np.size(value):,}")
    arr = _checks.finite_array(name, value)
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} values must be distinct, got {list(arr)}")
    return arr, True


def make_sweep(theta0: Any, c: Any, ratio: Any, omega0: Any = 0.0, *,  # noqa: PLR0913 (documented entry point; options keyword-only)
               law: str = "exponential", criterion: str = "energy",
               hold: float | None = None, step: float = DEFAULT_STEP,
               margin: float = DEFAULT_MARGIN, chunks: tuple[int, int] | None = None,
               max_cells: int | None = None, stop_ramp: float = 0.0,
               max_steps: float | None = limits.MAP_MAX_STEPS) -> SweepSpec:
    """Validate a sweep once and return a :class:`~.spec.SweepSpec`.

    Every (R, omega0) pair must make a valid map (:func:`make_spec`), and the whole sweep
    must fit the size caps and the work cap of :mod:`tetherdyn.core.limits`.

    Parameters
    ----------
    theta0, c
        The grid, as for :func:`make_spec`: angles (rad) and reel rates c~ (1).
    ratio, omega0 : float or array_like
        R = L_i / L_f (1) and the initial rate d theta / d tau (1): a scalar (an attr) or
        distinct values (a dimension), at most :data:`~tetherdyn.core.limits.MAX_SWEEP_VALUES`.
    law, criterion, hold, step, margin, chunks, stop_ramp
        As for :func:`make_spec`.
    max_cells : int, optional
        Reject sweeps of more cells (those that would not fit in memory).
    max_steps : float or None, optional
        Cap on the estimated fast-pass work in cell-steps (:func:`work_steps`; None: no
        cap).

    Returns
    -------
    SweepSpec

    Examples
    --------
    >>> sw = make_sweep([0.1, 0.2], [0.3, 0.5], 10.0, [0.0, 0.1])
    >>> sw.dims, sw.shape
    (('omega0', 'c', 'theta0'), (2, 2, 2))
    """
    max_steps = limits.check_cap("max_steps", max_steps)
    ratios, ratio_dim = _values("ratio", ratio)
    omega0s, omega0_dim = _values("omega0", omega0)
    for w in omega0s:
        _checks.rate("omega0", w)
    base = None
    for r in ratios:
        spec = make_spec(theta0, c, float(r), float(omega0s[0]), law=law, criterion=criterion,
                         hold=hold, step=step, margin=margin, chunks=chunks,
                         stop_ramp=stop_ramp)
        base = base or spec
    assert base is not None  # ratios is non-empty (checked above)
    sw = SweepSpec(base=base, ratios=ratios, omega0s=omega0s, ratio_dim=ratio_dim,
                   omega0_dim=omega0_dim)
    cells = float(np.prod(np.array(sw.shape, dtype=float)))
    if max_cells is not None and cells > max_cells:
        raise ValueError(
            f"a sweep of {cells:.3g} cells does not fit in memory here (at most "
            f"{max_cells:.3g}); write it to a .zarr store, which streams chunk by chunk")
    if cells > limits.MAX_CELLS:
        raise ValueError(f"a {'sweep' if sw.lead_dims else 'map'} of {cells:.3g} cells is more "
                         f"than {limits.MAX_CELLS:.3g}")
    if chunks is not None:  # the user's chunks, across every map of the sweep
        check_chunk_count(base.chunks, base.c.size, base.theta0.size,
                          int(np.prod(sw.lead_shape, dtype=np.int64)))
    n_chunks = math.prod(sw.chunk_grid)  # Python ints: exact at any size
    if n_chunks > limits.MAX_CHUNKS:
        raise ValueError(f"a {'sweep' if sw.lead_dims else 'map'} of {n_chunks:,} chunks is "
                         f"more than {limits.MAX_CHUNKS:,}: use larger --chunks")
    limits.refuse(f"this {'sweep' if sw.lead_dims else 'map'} ({cells:.3g} cells)",
                  work_steps(sw), max_steps, "fast-pass cell-steps")
    return sw


def work_steps(sw: SweepSpec) -> float:
    """Upper estimate of the fast pass's work in cell-steps, before computing anything.

    The sum over cells of ceil(tau_r / step) steps of the reel-in, tau_r = |ln R / c~|,
    plus hold / step where the criterion needs a hold. Cells that are certainly spinning
    stop early, so the real work is often less; the accuracy pass adds a few percent.

    Parameters
    ----------
    sw : SweepSpec

    Returns
    -------
    float
        Cell-steps.

    Examples
    --------
    >>> round(work_steps(make_sweep([0.1, 0.2], [0.5], 10.0)))  # 2 x (ln 10 / 0.5 / 0.2 + 1)
    48
    """
    b = sw.base
    inv_c = float(np.sum(1.0 / np.abs(b.c)))
    logs = float(np.sum(np.abs(np.log(sw.ratios))))
    reel = logs * inv_c / b.step + sw.ratios.size * b.c.size  # + one per cell for ceil
    hold = b.kernel_hold / b.step
    per_theta = reel + hold * sw.ratios.size * b.c.size
    return per_theta * b.theta0.size * sw.omega0s.size


