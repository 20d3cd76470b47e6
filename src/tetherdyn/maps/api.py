"""theta0-c~ retrieval maps (the note's Fig. 6): which initial states end oscillating.

For every cell (c~, theta0) of a grid, with initial rate omega0 and length ratio R, the cell
is reeled in for tau_r = ln(R)/c~ and classified by the pendulum energy E at the end
(model notes section 4): 0 oscillating (E < 3/2), 1 spinning prograde, 2 spinning retrograde.
The note's own test (sign changes of theta' during a hold) is available as
``criterion="sign-change"``.

How a map is computed (all numerics in :mod:`tetherdyn.maps.kernels`):

1. fast pass: each c~ row advances in lock-step with the conformally symplectic splitting
   integrator at step ``step`` (default ``DEFAULT_STEP`` = 0.2). During a retrieval (R > 1:
   the tether only shortens, smooth stop included) a cell stops as soon as it is certainly spinning:
   E > 2 + ``SPIN_EXIT_MARGIN`` (the true E is then > 2, after which E never returns below
   3/2: :func:`tetherdyn.core.model.spin_exit_energy`; the margin covers the fast pass's worst
   measured error, ~1e-3). During a deployment (R < 1) no such rule holds and every cell is
   integrated to the end;
2. accuracy pass, halving: cells in doubt, i.e. E within ``margin`` (1e-2) of 3/2 or next
   (along theta0) to a cell of another class, are rerun at step/2. The difference of the two
   estimates the error of the finer one (Richardson, order 4: err(h/2) ~ |E_h - E_h/2| / 15).
   Cells whose class changed between the two steps, or whose finer E lies within
   ``10 err + ref_margin`` of 3/2, are rerun at step/4 the same way (``HALVINGS`` = 2);
3. accuracy pass, reference: cells still in doubt after the last halving are recomputed
   with the compiled DOP853 reference (rtol 1e-12, atol 1e-14). A cell whose reference E is within
   ``uncertain_tol`` (1e-9) of 3/2 is flagged ``uncertain``: its class is beyond what any
   double-precision integration over this reel-in can promise.

The counts of cells refined, rechecked (reference) and changed go into the attrs.
Storage chunks of rows x columns (``default_chunks``: about ``CHUNK_CELLS`` cells, 1.2 MB
over the five variables) are cut into compute blocks of a few rows, run on threads (the
kernels release the GIL),
largest estimated cost (cells x ln R / c~) first.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core.laws import LAW_NAMES, check_stop_ramp
from tetherdyn.core.model import HALF_PERIOD_MIN, SEPARATRIX_ENERGY, spin_exit_energy

from . import kernels

CRITERIA = ("energy", "sign-change")
STATE_FLAGS = np.array([0, 1, 2], dtype=np.int8)
STATE_MEANINGS = "oscillating spinning_prograde spinning_retrograde"
VARIABLES = ("energy", "state", "amplitude", "tumbled", "uncertain")
#: Bytes a cell takes in memory across the output variables and working arrays.
BYTES_PER_CELL = 64
#: Smallest fast-pass step: 1/2000 of the default, far finer than its accuracy needs.
MIN_STEP = 1e-4
#: Margin above E = 2 before the fast pass retires a cell as certainly spinning: 50 times
#: the fast pass's worst measured energy error (~1e-3 at the default step).
SPIN_EXIT_MARGIN = 0.05
#: Fast-pass step: SRKN_6^b at 0.2 has a worst energy error of ~3e-4 on the R = 10 map
#: (median 5e-7), well inside ``margin``.
DEFAULT_STEP = 0.2
#: Step halvings of the accuracy pass before the reference integrator.
HALVINGS = 2
#: Default hold of the sign-change criterion: about 11 small-amplitude libration periods.
DEFAULT_SIGN_CHANGE_HOLD = 40.0
#: Richardson factor of the fourth-order fast pass: err(h/2) ~ |E_h - E_{h/2}| / (2^4 - 1).
RICHARDSON = 2.0**4 - 1.0
#: A cell is recomputed with the reference when its finer E lies within this many
#: estimated errors (plus ``ref_margin``) of 3/2.
ERRORS_TO_RECHECK = 10.0


@dataclass(frozen=True)
class MapSpec:
    """Everything that determines a map; validated by :func:`make_spec`."""

    theta0: np.ndarray = field(repr=False)
    c: np.ndarray = field(repr=False)
    ratio: float
    omega0: float = 0.0
    law: str = "exponential"
    criterion: str = "energy"
    hold: float = 0.0
    step: float = DEFAULT_STEP
    margin: float = 1e-2
    stop_ramp: float = 0.0
    ref_rtol: float = 1e-12
    ref_atol: float = 1e-14
    ref_margin: float = 1e-7
    uncertain_tol: float = 1e-9
    chunks: tuple[int, int] = (8, 512)

    @property
    def shape(self) -> tuple[int, int]:
        return (self.c.size, self.theta0.size)

    @property
    def spin_energy(self) -> float:
        """Early-exit energy of the fast pass; inf (no early exit) unless the tether only
        shortens (R > 1), see :func:`tetherdyn.core.model.spin_exit_energy`."""
        return spin_exit_energy(self.ratio > 1.0, SPIN_EXIT_MARGIN)

    def params(self) -> dict[str, Any]:
        """Scalar parameters as plain values (for attrs and resume checks)."""
        out = {k: v for k, v in asdict(self).items() if k not in ("theta0", "c", "chunks")}
        out["chunks"] = list(self.chunks)
        return out

    def chunk_slices(self) -> Iterator[tuple[int, int, slice, slice]]:
        """(chunk row index, chunk col index, rows, cols) over the whole grid."""
        rc, cc = self.chunks
        nr, nc = self.shape
        for i in range(math.ceil(nr / rc)):
            for j in range(math.ceil(nc / cc)):
                rows = slice(i * rc, min(nr, (i + 1) * rc))
                yield i, j, rows, slice(j * cc, min(nc, (j + 1) * cc))

    def chunk_grid(self) -> tuple[int, int]:
        (nr, nc), (rc, cc) = self.shape, self.chunks
        return (math.ceil(nr / rc), math.ceil(nc / cc))

    def cost(self, rows: slice, cols: slice) -> float:
        """Estimated work of a chunk: cells x reel-in duration ln(R)/c~."""
        n = len(range(*cols.indices(self.theta0.size)))
        return float(n * np.sum(abs(math.log(self.ratio)) / np.abs(self.c[rows])))


#: Cells of one storage chunk by default: 2^16, 1.2 MB over the five variables (two float64,
#: three one-byte), so a 10^6-cell map is 16 chunks and a 10^8-cell one 1,600.
CHUNK_CELLS = 2**16
#: Widest default chunk along theta0.
CHUNK_COLS = 2048


#: Fewest storage chunks along c~ a map is cut into by default: chunks are the unit of a
#: Dask task, and a map needs several per worker to balance (small c~ rows cost most).
MIN_CHUNK_ROWS = 16


def default_chunks(n_c: int, n_theta0: int) -> tuple[int, int]:
    """Storage chunk (rows, cols) of at most ``CHUNK_CELLS`` cells for a grid of this shape,
    with at least ``MIN_CHUNK_ROWS`` chunks along c~ where the grid has the rows."""
    cols = min(n_theta0, CHUNK_COLS)
    rows = min(CHUNK_CELLS // cols, math.ceil(n_c / MIN_CHUNK_ROWS))
    return (max(1, min(n_c, rows)), cols)


def make_spec(theta0: Any, c: Any, ratio: float, omega0: float = 0.0, *,
              law: str = "exponential", criterion: str = "energy", hold: float | None = None,
              step: float = DEFAULT_STEP, margin: float = 1e-2,
              chunks: tuple[int, int] | None = None, max_cells: int | None = None,
              stop_ramp: float = 0.0) -> MapSpec:
    """Validate map inputs once and return a :class:`MapSpec`.

    ``theta0`` and ``c`` are 1-D arrays of finite values (c~ with the sign of ln R, none
    zero). ``hold`` is the hold duration of the sign-change criterion (default 40, about 11
    small-amplitude libration periods; it must be > 0 for that criterion and is not used by
    the energy criterion). ``stop_ramp`` is the duration D of the smooth stop
    (:mod:`tetherdyn.core.laws`; 0 for the abrupt stop), at most 2 tau_r of the fastest row.
    ``max_cells`` rejects grids too big to hold in memory.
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
    _checks.choice("law", law, LAW_NAMES)
    _checks.choice("criterion", criterion, CRITERIA)
    if criterion == "sign-change":
        hold = (DEFAULT_SIGN_CHANGE_HOLD if hold is None
                else _checks.positive("hold", hold))
        if hold < HALF_PERIOD_MIN:
            raise ValueError(
                f"hold {hold:g} is shorter than half the shortest libration period "
                f"(pi/sqrt(3) = {HALF_PERIOD_MIN:.4f}): no libration can change the sign of "
                f"theta' within it, so the sign-change criterion would call every cell "
                f"spinning; give a hold of at least {HALF_PERIOD_MIN:.4f} (default "
                f"{DEFAULT_SIGN_CHANGE_HOLD:g}) or use the exact energy criterion")
    else:
        hold = 0.0 if hold is None else _checks.nonnegative("hold", hold)
    _checks.duration("hold", hold)
    step = _checks.positive("step", step)
    if step > 0.5:
        raise ValueError(f"step must be <= 0.5 (the libration period is ~3.6), got {step!r}")
    if step < MIN_STEP:
        raise ValueError(f"step must be >= {MIN_STEP:g} (the default {DEFAULT_STEP:g} already "
                         f"resolves the energy to ~3e-4), got {step!r}")
    margin = _checks.positive("margin", margin)
    tau_min = math.log(ratio) / float(cc[np.argmax(np.abs(cc))])
    stop_ramp = check_stop_ramp(stop_ramp, tau_min)
    if chunks is None:
        chunks = default_chunks(cc.size, th.size)
    if (len(chunks) != 2 or any(isinstance(x, bool) or not isinstance(x, (int, np.integer))
                                or x < 1 for x in chunks)):
        raise ValueError(f"chunks must be two integers >= 1, got {chunks!r}")
    if chunks[0] * chunks[1] > limits.MAX_CHUNK_CELLS:
        raise ValueError(f"a chunk of {chunks[0]} x {chunks[1]} cells is more than "
                         f"{limits.MAX_CHUNK_CELLS:,} cells (each chunk is computed in memory)")
    cells = th.size * cc.size  # the cap on all cells is checked by make_sweep
    if max_cells is not None and cells > max_cells:
        raise ValueError(
            f"a {cc.size} x {th.size} grid ({cells:.3g} cells, "
            f"~{cells * BYTES_PER_CELL / 2**30:.1f} GiB) does not fit in memory here (at most "
            f"{max_cells:.3g} cells); write it to a .zarr store, which streams chunk by chunk"
        )
    return MapSpec(theta0=th, c=cc, ratio=ratio, omega0=omega0, law=law, criterion=criterion,
                   hold=float(hold), step=step, margin=margin, stop_ramp=stop_ramp,
                   chunks=(int(chunks[0]), int(chunks[1])))


def memory_cells() -> int:
    """How many cells fit in half of the memory available now."""
    import psutil

    return int(psutil.virtual_memory().available * 0.5 // BYTES_PER_CELL)


# --------------------------------------------------------------------------- one chunk


@dataclass
class Block:
    """Results of one chunk (rows x cols)."""

    energy: np.ndarray
    state: np.ndarray
    amplitude: np.ndarray
    tumbled: np.ndarray
    uncertain: np.ndarray
    refined: int = 0
    rechecked: int = 0
    changed: int = 0
    evals: int = 0

    @classmethod
    def stack(cls, blocks: list[Block], axis: int = 0) -> Block:
        """One block of consecutive blocks, counts added: along c~ rows (``axis`` 0, same
        columns) or along theta0 (``axis`` 1, same rows)."""
        if len(blocks) == 1:
            return blocks[0]
        return cls(**{k: np.concatenate([getattr(b, k) for b in blocks], axis=axis)
                      for k in VARIABLES},
                   **{k: sum(getattr(b, k) for b in blocks)
                      for k in ("refined", "rechecked", "changed", "evals")})


def _row_law(spec: MapSpec, c: float) -> tuple[int, np.ndarray]:
    """The kernels' law code and parameter array for the row at c~."""
    law = kernels.LAW_CODES[spec.law]
    return law, kernels.law_params(law, c, spec.ratio, spec.stop_ramp)


def reference(spec: MapSpec, c: float, theta0: float
              ) -> tuple[float, float, float, bool, int, int, bool]:
    """One cell with the compiled DOP853 reference, with the map's law, R, omega0, stop,
    hold and tolerances: (E, x1, x2 at the end of the reel-in, tumbled, sign changes, nfev,
    ok)."""
    law, lawp = _row_law(spec, c)
    hold = spec.hold if spec.criterion == "sign-change" else 0.0
    return kernels.reference_cell(theta0, spec.omega0, law, lawp, hold, spec.ref_rtol,
                                  spec.ref_atol)


def _fast(spec: MapSpec, c: float, th: np.ndarray, step: float) -> tuple[np.ndarray, ...]:
    law, lawp = _row_law(spec, c)
    n = th.size
    e, x1, x2 = np.empty(n), np.empty(n), np.empty(n)
    tum, stop = np.zeros(n, np.bool_), np.zeros(n, np.bool_)
    signs = np.zeros(n, np.int64)
    n_hold = math.ceil(spec.hold / step) if spec.criterion == "sign-change" else 0
    t1, ramp = lawp[kernels.P_RAMP_START], lawp[kernels.P_RAMP]
    n_main = math.ceil(t1 / step) if t1 > 0.0 else 0
    n_ramp = math.ceil(ramp / step) if ramp > 0.0 else 0
    evals = kernels.fast_row(np.ascontiguousarray(th), spec.omega0, law, lawp, n_main,
                             n_ramp, spec.hold, n_hold, spec.spin_energy, kernels.DRIFT,
                             kernels.KICK, e, x1, x2, tum, stop, signs)
    return e, x2, tum, stop, signs, evals


def classify_states(spec: MapSpec, e: Any, x2: Any, signs: Any) -> np.ndarray:
    """State flags (0 oscillating, 1/2 spinning pro/retrograde) by the map's criterion."""
    if spec.criterion == "energy":
        osc = e < SEPARATRIX_ENERGY
    else:
        osc = signs > 0
    return np.where(osc, 0, np.where(x2 > 0, 1, 2)).astype(np.int8)


def _neighbours_differ(state: np.ndarray) -> np.ndarray:
    diff = state[:, 1:] != state[:, :-1]
    out = np.zeros(state.shape, np.bool_)
    out[:, 1:] |= diff
    out[:, :-1] |= diff
    return out


def compute_block(spec: MapSpec, rows: slice, cols: slice) -> Block:
    """Fast pass, then the two-step accuracy pass, for one chunk of the grid.

    The fast pass also runs one halo column on each side of the chunk, so that "next to a
    cell of another class" is judged the same way whatever the chunking: results do not
    depend on how the grid is split.
    """
    start, stop, _ = cols.indices(spec.theta0.size)
    lo, hi = max(0, start - 1), min(spec.theta0.size, stop + 1)
    inner = slice(start - lo, stop - lo)
    th_ext = spec.theta0[lo:hi]
    th = spec.theta0[cols]
    cs = spec.c[rows]
    shape = (cs.size, th.size)
    ext = (cs.size, th_ext.size)
    e, x2 = np.empty(ext), np.empty(ext)
    tum, stop_ = np.empty(ext, np.bool_), np.empty(ext, np.bool_)
    signs = np.empty(ext, np.int64)
    evals = 0
    for i, c in enumerate(cs):
        e[i], x2[i], tum[i], stop_[i], signs[i], ev = _fast(spec, float(c), th_ext, spec.step)
        evals += ev
    doubt = _neighbours_differ(classify_states(spec, e, x2, signs))[:, inner]
    e, x2, tum, stop_, signs = (a[:, inner].copy() for a in (e, x2, tum, stop_, signs))
    state0 = classify_states(spec, e, x2, signs)
    doubt |= ~stop_ & (np.abs(e - SEPARATRIX_ENERGY) < spec.margin)
    if spec.criterion == "sign-change":
        doubt |= (signs > 0) != (e < SEPARATRIX_ENERGY)
    uncertain = np.zeros(shape, np.bool_)
    refined = rechecked = 0
    for i in np.nonzero(doubt.any(axis=1))[0]:
        c = float(cs[i])
        j = np.nonzero(doubt[i])[0]
        refined += j.size
        for level in range(1, HALVINGS + 1):
            e2, x22, tum2, _, signs2, ev = _fast(spec, c, th[j], spec.step / 2**level)
            evals += ev
            err = np.abs(e2 - e[i, j]) / RICHARDSON
            s_old = classify_states(spec, e[i, j], x2[i, j], signs[i, j])
            s_new = classify_states(spec, e2, x22, signs2)
            near = np.abs(e2 - SEPARATRIX_ENERGY) < ERRORS_TO_RECHECK * err + spec.ref_margin
            e[i, j], x2[i, j], tum[i, j], signs[i, j] = e2, x22, tum2, signs2
            j = j[(s_old != s_new) | near]
            if j.size == 0:
                break
        for jj in j:
            er, _, xr2, tr, sr, nf, ok = reference(spec, c, float(th[jj]))
            evals += nf
            rechecked += 1
            e[i, jj], x2[i, jj], tum[i, jj], signs[i, jj] = er, xr2, tr, sr
            uncertain[i, jj] = abs(er - SEPARATRIX_ENERGY) < spec.uncertain_tol or not ok
    _checks.finite_results(f"the map at c~ = {float(cs[0]):.4g}..{float(cs[-1]):.4g}",
                           {"energy": e, "x2": x2})
    state = classify_states(spec, e, x2, signs)
    with np.errstate(invalid="ignore"):
        amp = np.where(state == 0, np.arcsin(np.sqrt(np.clip(2.0 * e / 3.0, 0.0, 1.0))), np.nan)
    return Block(energy=e, state=state, amplitude=amp, tumbled=tum, uncertain=uncertain,
                 refined=refined, rechecked=rechecked, changed=int(np.sum(state != state0)),
                 evals=evals)


# --------------------------------------------------------------------------- the 2-D map

VAR_ATTRS: dict[str, dict[str, Any]] = {
    "energy": {"long_name": "pendulum energy E at the end of the reel-in (for cells that "
                            "stopped early as certainly spinning: E at the stop, a lower "
                            "bound)", "units": "1"},
    "state": {"long_name": "state after the reel-in", "flag_values": STATE_FLAGS,
              "flag_meanings": STATE_MEANINGS},
    "amplitude": {"long_name": "libration amplitude after the reel-in (NaN when spinning)",
                  "units": "rad"},
    "tumbled": {"long_name": "|theta| passed pi/2 during the reel-in"},
    "uncertain": {"long_name": "reference E within uncertain_tol of 3/2: class not "
                               "resolvable"},
    "c": {"long_name": "nondimensional reel rate c~ = c / Omega", "units": "1"},
    "theta0": {"long_name": "initial angle from local vertical", "units": "rad"},
}


def retrieval_map(theta0: Any, c: Any, ratio: float, omega0: float = 0.0, *,
                  law: str = "exponential", criterion: str = "energy",
                  hold: float | None = None, step: float = DEFAULT_STEP, margin: float = 1e-2,
                  chunks: tuple[int, int] | None = None, workers: int | None = None,
                  progress: Callable[[int, int], None] | None = None,
                  stop_ramp: float = 0.0,
                  max_steps: float | None = limits.MAP_MAX_STEPS) -> Any:
    """Compute the theta0-c~ map in memory and return an ``xarray.Dataset``.

    The two-dimensional special case of :func:`tetherdyn.maps.engines.sweep` (scalar ``ratio`` and
    ``omega0``, local engine): the same code computes both.

    Parameters
    ----------
    theta0
        Initial angles (rad), 1-D.
    c
        Nondimensional reel rates c~ (all with the sign of ln R, none 0), 1-D.
    ratio
        R = L_i / L_f, recorded in the attrs (the map changes strongly with it).
    omega0
        Initial rate d theta / d tau for every cell.
    law
        "exponential" (the note's) or "uniform".
    criterion
        "energy" (exact, default) or "sign-change" (the note's: theta' changes sign during a
        hold of ``hold``, default 40).
    step, margin
        Fast-pass step and the margin around E = 3/2 inside which cells are refined.
    chunks, workers
        Work decomposition (rows, cols) and number of threads (default: all cores).
    stop_ramp
        Duration D (nondimensional) of the smooth stop of the reel (0: abrupt, the
        note's); see :mod:`tetherdyn.core.laws`.
    max_steps
        Cap on the estimated fast-pass work in cell-steps (default
        :data:`~tetherdyn.core.limits.MAP_MAX_STEPS`; None: no cap), checked before computing.

    Returns
    -------
    xarray.Dataset
        Dims ("c", "theta0"); variables energy, state (int8 flags), amplitude (rad),
        tumbled, uncertain; attrs with every parameter and the accuracy-pass counts.


    Examples
    --------
    A coarse map at R = 10: 15 rates x 41 start angles, from rest.

    >>> import numpy as np, tetherdyn as td
    >>> theta0 = np.linspace(-np.pi / 2, np.pi / 2, 41)
    >>> ds = td.retrieval_map(theta0, np.linspace(0.05, 0.75, 15), 10.0)
    >>> dict(ds.sizes), ds.attrs["ratio"]
    ({'c': 15, 'theta0': 41}, 10.0)
    >>> int((ds.state == 0).sum())  # cells that end oscillating
    35
    """
    from .engines import sweep

    return sweep(theta0, c, ratio, omega0, law=law, criterion=criterion, hold=hold,
                 step=step, margin=margin, chunks=chunks, threads=workers,
                 progress=progress, stop_ramp=stop_ramp, max_steps=max_steps)


def load_kernels(spec: MapSpec) -> None:
    """Load (or compile) the kernels ``spec`` uses, on a two-cell map of its law and
    criterion: numba loads a cached kernel on its first call, a fixed start-up cost that
    timings of the map itself should not include."""
    tiny = make_spec(spec.theta0[:2], spec.c[:1], spec.ratio, spec.omega0, law=spec.law,
                     criterion=spec.criterion, hold=spec.hold if spec.hold else None,
                     stop_ramp=min(spec.stop_ramp, 0.5 * math.log(spec.ratio) / spec.c[0]))
    compute_block(tiny, slice(0, 1), slice(0, tiny.theta0.size))
    reference(tiny, float(tiny.c[0]), float(tiny.theta0[0]))


def warm_up() -> float:
    """Compile (or load from cache) every kernel on a tiny map; returns seconds taken."""
    t0 = time.perf_counter()
    for law in LAW_NAMES:
        for criterion in CRITERIA:
            for ramp in (0.0, 0.5):
                spec = make_spec([0.1, 1.4], [0.3], 5.0, law=law, criterion=criterion,
                                 hold=2.0, stop_ramp=ramp)
                compute_block(spec, slice(0, 1), slice(0, 2))
                reference(spec, 0.3, 0.1)
    return time.perf_counter() - t0


def build_grid(ratio: float, c_range: tuple[float, float] | None, c_points: int,
               theta0_range: tuple[float, float], theta0_points: int) -> tuple[Any, Any]:
    """The theta0 and c~ axes of a map from the command-line grid options (c~ in (0, 0.75]
    without 0, or [-0.75, 0) for R < 1, unless ``c_range`` is given)."""
    if c_range is None:
        top = 0.75 if ratio >= 1.0 else -0.75
        c = _checks.grid("c", min(0.0, top), max(0.0, top), _checks.points("c", c_points) + 1)
        c = c[1:] if top > 0 else c[:-1]
    else:
        c = _checks.grid("c", c_range[0], c_range[1], c_points)
    th = _checks.grid("theta0", theta0_range[0], theta0_range[1], theta0_points)
    return th, c
