"""The engine of the 3-D maps: fast pass and accuracy pass over a grid of cells.

Rows of a grid share a law (one c~) and an out-of-plane start; columns are theta0. Used by
:func:`tetherdyn.maps.spatial.spatial_map` (rows over c~) and
:func:`tetherdyn.maps.spatial.phi_map` (rows over phi0). The numerics (the fast pass and
the adaptive DOP853 reference) are in :mod:`tetherdyn.numerics.spatial`, run on a pool of
threads; this layer selects the cells in doubt and reruns them:

1. fast pass: each row in lock-step with the SRKN splitting on the sphere at ``step``
   (default 0.2; at phi = 0 it is the planar fast pass's method);
2. accuracy pass, halving: cells in doubt (not stopped early with E3 within ``margin`` of
   3/2, next along theta0 to a cell of another kind, or decided by the hold) are rerun at
   step/2, then step/4 (``HALVINGS``) while their kind (oscillating, spinning,
   undetermined) changes or their E3 lies within 10 Richardson errors (|E_h - E_h/2| / 15)
   plus 1e-7 of 3/2;
3. accuracy pass, reference: the cells still in doubt are recomputed with the adaptive
   DOP853 of :func:`tetherdyn.numerics.spatial.cell` at rtol 1e-12; ``uncertain`` marks
   those whose E3 is within 1e-9 of 3/2.
"""

from __future__ import annotations

import contextlib
import math
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core.model import OSCILLATING, SEPARATRIX_ENERGY
from tetherdyn.core.parallel import map_threads

from .block import ERRORS_TO_RECHECK, HALVINGS, RICHARDSON
from .criteria import disagrees_with_energy
from .spec import DEFAULT_STEP, MapSpec

ProgressFn = Callable[[int, int], None]

# The fast-pass step is the planar map's DEFAULT_STEP (the method is the same at phi = 0);
# measured 3-D energy error at R = 10: median 1.4e-6, 1.4e-4 worst near E3 = 3/2.
#: Margin of the fast pass's early exit above the exact rule: 250 times its worst measured
#: E3 error below E3 = 5 (2e-4).
EXIT_MARGIN = 0.05
#: The accuracy pass's settings are the planar map's, defined once (its halvings, the
#: Richardson factor of the order-4 fast pass, the errors to recheck within; the reference's
#: tolerances and margins, the band around 3/2 where its own class is not resolvable).
REF_MARGIN, REF_RTOL, REF_ATOL, UNCERTAIN_TOL = (
    MapSpec.ref_margin, MapSpec.ref_rtol, MapSpec.ref_atol, MapSpec.uncertain_tol)
#: Tolerances of ``method="dop853"`` (the adaptive path).
DOP_RTOL, DOP_ATOL = 1e-10, 1e-12
#: Most cells of one share of the reference pass (fewer when there are few cells: at least
#: four shares a thread, so that one slow cell does not hold a thread's whole share).
REFERENCE_SHARE = 16
#: Cells of one block of rows of a grid, the unit of progress (the planar map's chunk);
#: rows are independent, so the blocks change nothing but when progress is reported.
BLOCK_CELLS = 65_536
#: Estimated fast-pass cell-steps of one block of rows (reel-in and hold, as the work cap
#: counts them), well under a second of work here: a block is where Ctrl-C is heard (the
#: kernels hold the interpreter), so long rows (small c~, long holds) make smaller blocks.
BLOCK_STEPS = 1 << 25
#: What a state code means for the doubt test: spinning either way is one kind.
_KIND = np.array([0, 1, 1, 3], np.int8)


def law_rows(c: np.ndarray, ratio: float, law: str, stop_ramp: float) -> tuple[int, np.ndarray]:
    """The kernels' law code and one ``lawp`` row per c~
    (:func:`tetherdyn.numerics.primitives.law_params`).

    Parameters
    ----------
    c
        Reel rates c~, 1-D.
    ratio
        R = L_i / L_f.
    law
        "exponential" or "uniform".
    stop_ramp
        Smooth-stop duration (nondimensional; 0: abrupt).

    Returns
    -------
    tuple
        (law code, ``lawp`` of shape (c.size, 4)).

    Examples
    --------
    >>> from tetherdyn.maps.spatial_engine import law_rows
    >>> code, lawp = law_rows(np.array([0.3]), 10.0, "exponential", 0.0)
    >>> code, lawp.shape, round(float(lawp[0, 2]), 4)  # ramp start = tau_r = ln 10 / 0.3
    (0, (1, 4), 7.6753)
    """
    from .lawcodes import LAW_CODES, LAWS

    code = LAW_CODES[law]
    return code, np.ascontiguousarray(
        np.array([LAWS[law].params(float(ci), ratio, stop_ramp) for ci in c]))


@dataclass(frozen=True)
class RunSettings:
    """What every cell of a pass shares: the kernels' law code, the start rates, the hold
    and how a cell is classified and may stop early.

    Attributes
    ----------
    law
        Law code (:func:`law_rows`).
    omega0, phi_rate0
        Start rates d theta / d tau and d phi / d tau.
    hold
        Hold after the reel-in (nondimensional).
    turns
        The sign-change criterion (a turn of theta' in the hold; no early exit).
    shortening
        True when the tether only shortens (R > 1): the exact early exits apply.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_engine import RunSettings
    >>> RunSettings(0, 0.0, 0.0, 1.0).exit_margin, RunSettings(0, 0.0, 0.0, 1.0, True).exit_margin
    (0.05, inf)
    """

    law: int
    omega0: float
    phi_rate0: float
    hold: float
    turns: bool = False
    shortening: bool = True

    @classmethod
    def of_spec(cls, spec: Any, law: int) -> RunSettings:
        """The settings of the cells of map ``spec`` (a
        :class:`tetherdyn.maps.spec.SpatialSpec`) with law code ``law``."""
        return cls(law, spec.omega0, spec.phi_rate0, spec.hold, _turns(spec),
                   spec.ratio > 1.0)

    @property
    def early_exits(self) -> bool:
        """Whether certain spins may stop early: only while the tether only shortens, and
        not under the sign-change criterion (a spin's theta' can still turn)."""
        return self.shortening and not self.turns

    @property
    def exit_margin(self) -> float:
        """Margin of the fast pass's early exit (:data:`EXIT_MARGIN`; inf: none)."""
        return EXIT_MARGIN if self.early_exits else math.inf

    @property
    def spin_exit(self) -> float:
        """Energy of the reference's spinning exit (inf: none)."""
        from tetherdyn.numerics.spatial import SPIN_EXIT_ENERGY_3D

        return SPIN_EXIT_ENERGY_3D if self.early_exits else math.inf


def _fast(th: np.ndarray, ph: np.ndarray, starts: np.ndarray, lawp: np.ndarray,
          run: RunSettings, step: float) -> dict[str, np.ndarray]:
    """The fast pass (:func:`tetherdyn.numerics.spatial.fast_group`) of the cells
    (th, ph), group g (the cells ``starts[g]:starts[g + 1]``) with law ``lawp[g]``, the
    groups handed out one by one (rows differ in cost) to :func:`pass_threads` threads."""
    from tetherdyn.numerics.planar import DRIFT, KICK
    from tetherdyn.numerics.primitives import P_RAMP, P_RAMP_START
    from tetherdyn.numerics.spatial import fast_group

    n, ng = th.size, starts.size - 1
    n_main = [math.ceil(p[P_RAMP_START] / step) if p[P_RAMP_START] > 0 else 0 for p in lawp]
    n_ramp = [math.ceil(p[P_RAMP] / step) if p[P_RAMP] > 0 else 0 for p in lawp]
    out = {"energy": np.empty(n), "state": np.empty(n, np.int8),
           "tumbled": np.empty(n, np.bool_), "phi_end": np.empty(n),
           "stopped": np.empty(n, np.bool_), "held": np.empty(n, np.bool_)}
    n_hold = math.ceil(run.hold / step) if run.hold > 0 else 0
    keys = ("energy", "state", "tumbled", "phi_end", "stopped", "held")

    def group(g: int) -> int:
        a, b = starts[g], starts[g + 1]
        return fast_group(th[a:b], ph[a:b], run.omega0, run.phi_rate0, run.law, lawp[g],
                          np.int64(n_main[g]), np.int64(n_ramp[g]), run.hold, np.int64(n_hold),
                          run.exit_margin, run.turns, DRIFT, KICK,
                          *(out[k][a:b] for k in keys))

    evals = map_threads(group, range(ng), pass_threads())
    out["evals"] = np.array(int(sum(evals)))
    return out


#: The threads of the 3-D passes, per calling thread (an engine's threads set theirs to 1).
_PASS_THREADS = threading.local()


def pass_threads() -> int:
    """The threads the 3-D passes run their compiled kernels on (which release the GIL), as
    :func:`numba_threads` set them for the calling thread; by default numba's own count
    (``NUMBA_NUM_THREADS``, the machine's cores).

    Examples
    --------
    >>> import numba
    >>> from tetherdyn.maps.spatial_engine import pass_threads
    >>> pass_threads() == numba.config.NUMBA_NUM_THREADS
    True
    """
    threads = getattr(_PASS_THREADS, "threads", None)
    if threads is None:
        import numba

        return int(numba.config.NUMBA_NUM_THREADS)
    return threads


@contextlib.contextmanager
def numba_threads(threads: int | None) -> Iterator[None]:
    """The 3-D passes' threads (:func:`pass_threads`) set to ``threads`` for the block, in
    the calling thread (None: as they are; at most the threads numba started with).

    Examples
    --------
    >>> from tetherdyn.maps.spatial_engine import numba_threads, pass_threads
    >>> with numba_threads(1):
    ...     pass_threads()
    1
    """
    if threads is None:
        yield
        return
    import numba

    old = getattr(_PASS_THREADS, "threads", None)
    _PASS_THREADS.threads = min(int(threads), int(numba.config.NUMBA_NUM_THREADS))
    try:
        yield
    finally:
        _PASS_THREADS.threads = old


#: What the 3-D maps say on stderr before their kernels' first call in a process.
COMPILING = ("compiling kernels… (first 3-D map in this process: numba compiles the 3-D "
             "kernels or loads them from its cache)")


def kernels_loaded() -> bool:
    """Whether the 3-D map kernels are compiled (or loaded from numba's cache) in this
    process: a first call costs seconds, before any cell is done.

    Returns
    -------
    bool

    Examples
    --------
    >>> from tetherdyn.maps.spatial_engine import kernels_loaded, load_kernels
    >>> load_kernels() >= 0.0 and kernels_loaded()
    True
    """
    from tetherdyn.numerics.spatial import fast_group, reference_cells

    return all(bool(f.signatures) for f in (fast_group, reference_cells))


def load_kernels(notify: Callable[[str], None] | None = None) -> float:
    """Compile (or load from cache) the 3-D map kernels on two cells, saying so first
    (:data:`COMPILING`) through ``notify``; nothing when they are loaded.

    Parameters
    ----------
    notify
        Called with one line before a compile (None: silent).

    Returns
    -------
    float
        Seconds taken (0 when the kernels were loaded).

    Examples
    --------
    >>> from tetherdyn.maps.spatial_engine import load_kernels
    >>> load_kernels() >= 0.0
    True
    """
    import time

    if kernels_loaded():
        return 0.0
    if notify is not None:
        notify(COMPILING)
    t0 = time.perf_counter()
    code, lawp = law_rows(np.array([0.3]), 10.0, "exponential", 0.0)
    th, ph = np.array([0.2, 1.2]), np.array([0.05, 0.05])
    run = RunSettings(code, 0.0, 0.0, 1.0)
    _fast(th, ph, np.array([0, 2], np.int64), lawp, run, DEFAULT_STEP)
    _reference(th[:1], ph[:1], np.zeros(1, np.int64), lawp, run, REF_RTOL, REF_ATOL)
    return time.perf_counter() - t0


def _subset(flat: np.ndarray, nc: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows present among the sorted flat cell indices, and the group starts."""
    rows = flat // nc
    cut = np.flatnonzero(np.diff(rows)) + 1
    return rows[np.r_[0, cut]] if flat.size else rows, np.r_[0, cut, flat.size].astype(np.int64)


def compute_grid(theta0: np.ndarray, phi0_rows: np.ndarray, lawp: np.ndarray, law: int,  # noqa: PLR0913 (documented entry point; options keyword-only)
                 omega0: float, phi_rate0: float, *, hold: float, step: float,
                 margin: float, shortening: bool, turns: bool = False,
                 progress: ProgressFn | None = None) -> dict[str, Any]:
    """Fast pass and accuracy pass of a grid (module docstring): row i starts at phi0
    ``phi0_rows[i]`` with law ``lawp[i]``, column j at theta0 ``theta0[j]``.

    Parameters
    ----------
    theta0
        Start in-plane angles (rad), 1-D (the columns).
    phi0_rows
        Start out-of-plane angle (rad) of each row, 1-D.
    lawp, law
        Law parameters (rows, 4) and law code (:func:`law_rows`).
    omega0, phi_rate0
        Start rates d theta / d tau and d phi / d tau of every cell.
    hold
        Hold after the reel-in (nondimensional), ended at the first passage (with
        ``turns``, at the first turn of theta').
    step, margin
        Fast-pass step and the band around E3 = 3/2 whose cells are refined.
    shortening
        True when the tether only shortens (R > 1): the exact early exits apply.
    turns
        Classify by the sign-change criterion: a cell oscillates if theta' changes sign
        during the hold (every cell held, no early exit).
    progress
        Called as ``progress(rows done, rows)`` before the first block of rows and after
        each (blocks of about :data:`BLOCK_CELLS` cells; rows are independent, so the
        result is that of one pass over the whole grid).

    Returns
    -------
    dict
        The (rows, theta0) arrays energy (E3), state (int8 codes), tumbled, phi_end (rad),
        uncertain, and the counts refined, rechecked (reference), changed (state changed
        by the accuracy pass) and evals (kicks plus reference evaluations).

    Examples
    --------
    >>> import math
    >>> from tetherdyn.maps.spatial_engine import compute_grid, law_rows
    >>> code, lawp = law_rows(np.array([0.3]), 10.0, "exponential", 0.0)
    >>> g = compute_grid(np.array([0.2, 1.2]), np.array([0.05]), lawp, code, 0.0, 0.0,
    ...                  hold=20 * math.pi, step=0.2, margin=1e-2, shortening=True)
    >>> g["state"].tolist()  # near the lower equilibrium (0.206) it librates, far off spins
    [[0, 2]]
    """

    nr, nc = phi0_rows.size, theta0.size
    run = RunSettings(law, omega0, phi_rate0, hold, turns, shortening)
    if progress:
        progress(0, nr)
    parts = []
    for lo, hi in _blocks(lawp, nc, hold, step):
        parts.append(_compute_rows(theta0, phi0_rows[lo:hi],
                                   np.ascontiguousarray(lawp[lo:hi]), run, step=step,
                                   margin=margin))
        if progress:
            progress(hi, nr)
    if len(parts) == 1:
        return parts[0]
    out: dict[str, Any] = {k: np.concatenate([p[k] for p in parts])
                           for k in ("energy", "state", "tumbled", "phi_end", "uncertain")}
    out.update({k: sum(p[k] for p in parts) for k in ("refined", "rechecked", "changed",
                                                      "evals")})
    return out


def _blocks(lawp: np.ndarray, nc: int, hold: float, step: float) -> list[tuple[int, int]]:
    """Consecutive (first, end) rows of at most :data:`BLOCK_CELLS` cells and about
    :data:`BLOCK_STEPS` estimated cell-steps each (at least one row).

    Examples
    --------
    >>> from tetherdyn.maps.spatial_engine import _blocks, law_rows
    >>> _, lawp = law_rows(np.array([0.3, 0.3, 1e-4]), 10.0, "exponential", 0.0)
    >>> _blocks(lawp, 1000, 0.0, 0.2)  # the row at c~ = 1e-4: 1.2e5 steps a cell
    [(0, 2), (2, 3)]
    """
    from tetherdyn.numerics.primitives import P_RAMP, P_RAMP_START

    per_cell = (np.ceil(np.maximum(lawp[:, P_RAMP_START], 0.0) / step)
                + np.ceil(np.maximum(lawp[:, P_RAMP], 0.0) / step) + math.ceil(hold / step))
    rows_cells = max(1, BLOCK_CELLS // max(nc, 1))
    out, lo, steps = [], 0, 0.0
    for i, cost in enumerate(per_cell * nc):
        if i > lo and (i - lo >= rows_cells or steps + cost > BLOCK_STEPS):
            out.append((lo, i))
            lo, steps = i, 0.0
        steps += float(cost)
    if lawp.shape[0] > lo:
        out.append((lo, lawp.shape[0]))
    return out


def _compute_rows(theta0: np.ndarray, phi0_rows: np.ndarray, lawp: np.ndarray,
                  run: RunSettings, *, step: float, margin: float,
                  inner: slice | None = None) -> dict[str, Any]:
    """:func:`compute_grid` on one block of rows, in one pass; with ``inner``, the columns
    ``theta0[inner]`` only, the others a halo (fast pass only) that decides, as in the
    whole grid, which inner cells lie next to a cell of another kind."""
    nr, n_ext = phi0_rows.size, theta0.size
    inner = slice(0, n_ext) if inner is None else inner
    th = np.ascontiguousarray(np.tile(theta0, nr))
    ph = np.ascontiguousarray(np.repeat(phi0_rows, n_ext))
    r = _fast(th, ph, np.arange(nr + 1, dtype=np.int64) * n_ext, lawp, run, step)
    evals = int(r["evals"])
    kind = _KIND[r["state"]].reshape(nr, n_ext)
    diff = kind[:, 1:] != kind[:, :-1]
    near_other = np.zeros((nr, n_ext), np.bool_)
    near_other[:, 1:] |= diff
    near_other[:, :-1] |= diff

    def cut(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a.reshape(nr, n_ext)[:, inner]).ravel()

    th, ph, near_other = cut(th), cut(ph), cut(near_other)
    e, state, tum, pend, stopped, held = (cut(r[k]) for k in (
        "energy", "state", "tumbled", "phi_end", "stopped", "held"))
    nc = len(range(*inner.indices(n_ext)))
    state0 = state.copy()
    # every cell is held under the sign-change criterion: there the doubt is a verdict
    # other than the energy's (the planar map's rule, criteria.disagrees_with_energy), or a
    # theta' that came close to a turn (``held``: numerics.spatial.TURN_DOUBT)
    waited = (disagrees_with_energy(state == OSCILLATING, e) | held if run.turns else held)
    doubt = (near_other | waited | (~stopped & (np.abs(e - SEPARATRIX_ENERGY) < margin)))
    flat = np.flatnonzero(doubt)
    refined = flat.size
    for level in range(1, HALVINGS + 1):
        if flat.size == 0:
            break
        rows, starts = _subset(flat, nc)
        s = _fast(th[flat], ph[flat], starts, np.ascontiguousarray(lawp[rows]), run,
                  step / 2**level)
        evals += int(s["evals"])
        err = np.abs(s["energy"] - e[flat]) / RICHARDSON
        changed = _KIND[s["state"]] != _KIND[state[flat]]
        near = ~s["stopped"] & (np.abs(s["energy"] - SEPARATRIX_ENERGY) < ERRORS_TO_RECHECK * err
                                + REF_MARGIN)
        if run.turns:  # a turn between step ends stays in doubt to the reference
            near |= s["held"]
        e[flat], state[flat], tum[flat], pend[flat] = (s["energy"], s["state"], s["tumbled"],
                                                       s["phi_end"])
        stopped[flat] = s["stopped"]
        flat = flat[changed | near]
    uncertain = np.zeros(nr * nc, np.bool_)
    if flat.size:
        ref = _reference(th[flat], ph[flat], flat // nc, lawp, run, REF_RTOL, REF_ATOL)
        evals += int(ref["nfev"].sum())
        e[flat], state[flat], tum[flat], pend[flat] = (ref["energy"], ref["state"],
                                                       ref["tumbled"], ref["phi_end"])
        uncertain[flat] = (np.abs(ref["energy"] - SEPARATRIX_ENERGY) < UNCERTAIN_TOL) | ~ref["ok"]
    _checks.finite_results("the 3-D map", {"energy": e, "phi_end": pend})
    shape = (nr, nc)
    return {"energy": e.reshape(shape), "state": state.reshape(shape),
            "tumbled": tum.reshape(shape), "phi_end": pend.reshape(shape),
            "uncertain": uncertain.reshape(shape), "refined": int(refined),
            "rechecked": int(flat.size), "changed": int(np.sum(state != state0)),
            "evals": evals}


def _reference(th: np.ndarray, ph: np.ndarray, group: np.ndarray, lawp: np.ndarray,
               run: RunSettings, rtol: float, atol: float) -> dict[str, np.ndarray]:
    """The adaptive DOP853 reference (:func:`tetherdyn.numerics.spatial.reference_cells`) of
    the cells (th, ph), cell k with law ``lawp[group[k]]``, at ``rtol``, ``atol``: shares of
    at most :data:`REFERENCE_SHARE` cells handed out one by one to :func:`pass_threads`
    threads (cells differ in cost by orders of magnitude)."""
    from tetherdyn.numerics.spatial import reference_cells

    n = th.size
    th, ph, group = (np.ascontiguousarray(th), np.ascontiguousarray(ph),
                     group.astype(np.int64))
    out = {"energy": np.empty(n), "state": np.empty(n, np.int8),
           "tumbled": np.empty(n, np.bool_), "phi_end": np.empty(n),
           "nfev": np.empty(n, np.int64), "ok": np.empty(n, np.bool_)}
    keys = ("energy", "state", "tumbled", "phi_end", "nfev", "ok")
    threads = pass_threads()
    size = max(1, min(REFERENCE_SHARE, n // (4 * threads)))

    def share(a: int) -> None:
        b = min(n, a + size)
        reference_cells(th[a:b], ph[a:b], group[a:b], run.omega0, run.phi_rate0, run.law,
                        lawp, run.hold, rtol, atol, run.spin_exit, run.turns,
                        *(out[k][a:b] for k in keys))

    map_threads(share, range(0, n, size), threads)
    return out


def _adaptive(th: np.ndarray, cc: np.ndarray, phi0: float, lawp: np.ndarray,
              run: RunSettings) -> dict[str, Any]:
    """``method="dop853"``: every cell of the (c~ ``cc``, theta0 ``th``) grid at phi0
    ``phi0`` by the adaptive DOP853 at :data:`DOP_RTOL` (the result of
    :func:`compute_grid`)."""
    nr, nc = cc.size, th.size
    ref = _reference(np.tile(th, nr), np.full(nr * nc, phi0), np.repeat(np.arange(nr), nc),
                     lawp, run, DOP_RTOL, DOP_ATOL)
    if not np.all(ref["ok"]):
        raise RuntimeError(f"{int(np.sum(~ref['ok']))} cells failed to integrate (step "
                           "size underflow)")
    shape = (nr, nc)
    return {**{k: ref[k].reshape(shape) for k in ("energy", "state", "tumbled", "phi_end")},
            "uncertain": np.zeros(shape, np.bool_), "refined": 0, "rechecked": 0,
            "changed": 0, "evals": int(ref["nfev"].sum())}


def compute_block(spec: Any, rows: slice, cols: slice) -> Any:
    """The 3-D model's block of a map (:mod:`tetherdyn.maps.models`): fast pass and
    accuracy pass (module docstring) of the cells ``rows`` x ``cols`` of ``spec``, with one
    halo column each side as the planar block has, so that results do not depend on how
    the grid is split.

    Parameters
    ----------
    spec : tetherdyn.maps.spec.SpatialSpec
        The map (out of the plane).
    rows, cols : slice
        The block's c~ rows and theta0 columns.

    Returns
    -------
    tetherdyn.maps.block.Block
        With ``extra = {"phi_end": ...}``.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_inputs import make_sweep3d
    >>> spec = make_sweep3d([-1.0, 0.2, 1.2], [0.3, 0.5], 10.0, phi0=0.0175).base
    >>> compute_block(spec, slice(0, 2), slice(0, 3)).state.tolist()
    [[1, 0, 2], [1, 1, 2]]
    """
    from tetherdyn.core.model import turning_angle

    from .block import Block

    start, stop, _ = cols.indices(spec.theta0.size)
    lo, hi = max(0, start - 1), min(spec.theta0.size, stop + 1)
    cs = spec.c[rows]
    code, lawp = law_rows(cs, spec.ratio, spec.law, spec.stop_ramp)
    g = _compute_rows(np.ascontiguousarray(spec.theta0[lo:hi]), np.full(cs.size, spec.phi0),
                      lawp, RunSettings.of_spec(spec, code), step=spec.step,
                      margin=spec.margin, inner=slice(start - lo, stop - lo))
    e, state = g["energy"], g["state"]
    return Block(energy=e, state=state,
                 amplitude=np.where(state == OSCILLATING, turning_angle(e), np.nan),
                 tumbled=g["tumbled"], uncertain=g["uncertain"], refined=g["refined"],
                 rechecked=g["rechecked"], changed=g["changed"], evals=g["evals"],
                 extra={"phi_end": g["phi_end"]})


def classify_cell(spec: Any, c: float, theta0: float) -> int:
    """The 3-D state of one cell of ``spec`` by the DOP853 reference (rtol 1e-12), as the
    accuracy pass settles it: the boundaries' bisection (:mod:`tetherdyn.maps.boundary`).

    Parameters
    ----------
    spec : tetherdyn.maps.spec.SpatialSpec
    c, theta0 : float
        The cell's reel rate c~ (1) and initial angle (rad).

    Returns
    -------
    int
        0 oscillating, 1 / 2 spinning prograde / retrograde, 3 undetermined.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_inputs import make_sweep3d
    >>> classify_cell(make_sweep3d([0.2], [0.3], 10.0, phi0=0.05).base, 0.3, 1.2)
    2
    """
    code, lawp = law_rows(np.array([c]), spec.ratio, spec.law, spec.stop_ramp)
    ref = _reference(np.array([theta0]), np.array([spec.phi0]), np.zeros(1, np.int64), lawp,
                     RunSettings.of_spec(spec, code), REF_RTOL, REF_ATOL)
    return int(ref["state"][0])


def _turns(spec: Any) -> bool:
    """Whether ``spec`` classifies by the sign-change criterion (a turn of theta' in the
    hold) rather than by E3 and the passage."""
    return spec.criterion == "sign-change"
