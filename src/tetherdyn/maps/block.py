"""One block of a map: the fast pass, then the accuracy pass, on a few c~ rows.

How a block is computed (all numerics in :mod:`tetherdyn.numerics.planar`):

1. fast pass: each c~ row advances in lock-step with the conformally symplectic splitting
   integrator at step ``step`` (default :data:`~.spec.DEFAULT_STEP` = 0.2). During a
   retrieval (R > 1: the tether only shortens, smooth stop included) a cell stops as soon as
   it is certainly spinning: E > 2 + :data:`~.spec.SPIN_EXIT_MARGIN` (the true E is then
   > 2, after which E never returns below 3/2: :func:`tetherdyn.core.model.spin_exit_energy`;
   the margin covers the fast pass's worst measured error, ~1e-3). During a deployment
   (R < 1) no such rule holds and every cell is integrated to the end;
2. accuracy pass, halving: cells in doubt, i.e. E within ``margin`` (1e-2) of 3/2, next
   (along theta0) to a cell of another class, or where the criterion and the energy
   disagree, are rerun at step/2. The difference of the two estimates the error of the finer
   one (Richardson, order 4: err(h/2) ~ |E_h - E_h/2| / 15). Cells whose class changed
   between the two steps, or whose finer E lies within ``10 err + ref_margin`` of 3/2, are
   rerun at step/4 the same way (:data:`HALVINGS` = 2);
3. accuracy pass, reference: cells still in doubt after the last halving are recomputed
   with the compiled DOP853 reference (rtol 1e-12, atol 1e-14). A cell whose reference E is
   within ``uncertain_tol`` (1e-9) of 3/2 is flagged ``uncertain``: its class is beyond
   what any double-precision integration over this reel-in can promise.

The counts of a block (cells refined, rechecked with the reference, changed, function
evaluations) travel as one :class:`ChunkCounts`.
"""

from __future__ import annotations

import math
import time
from dataclasses import astuple, dataclass, field, fields
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core.model import OSCILLATING, SEPARATRIX_ENERGY, turning_angle
from tetherdyn.numerics import planar

from .criteria import CRITERIA
from .inputs import make_spec
from .lawcodes import LAWS
from .schema import PLANAR_SCHEMA, SPATIAL_SCHEMA, VARIABLES, Schema, checksum
from .spec import MapSpec

#: Step halvings of the accuracy pass before the reference integrator.
HALVINGS = 2
#: Richardson factor of the fourth-order fast pass: err(h/2) ~ |E_h - E_{h/2}| / (2^4 - 1).
RICHARDSON = 2.0**4 - 1.0
#: A cell is recomputed with the reference when its finer E lies within this many
#: estimated errors (plus ``ref_margin``) of 3/2.
ERRORS_TO_RECHECK = 10.0
#: Stop-ramp durations and hold of the tiny maps that :func:`warm_up` compiles the kernels on.
WARM_UP_RAMPS = (0.0, 0.5)
WARM_UP_HOLD = 2.0


@dataclass(frozen=True)
class ChunkCounts:
    """The counts of a finished chunk, and its checksum: one record of a store.

    Parameters
    ----------
    refined, rechecked, changed : int
        Cells rerun at a finer step, recomputed with the reference, and whose class the
        accuracy pass changed.
    evaluations : int
        Right-hand-side evaluations.
    cells, oscillating, uncertain, tumbled : int
        Cells, and those oscillating, flagged uncertain and tumbled.
    checksum : int
        :func:`tetherdyn.maps.schema.checksum` of the chunk's data (0 in a sum).

    Examples
    --------
    >>> a = ChunkCounts(refined=2, cells=10, checksum=7)
    >>> (a + a).refined, (a + a).checksum
    (4, 0)
    >>> ChunkCounts.from_record(a.record()) == a
    True
    """

    refined: int = 0
    rechecked: int = 0
    changed: int = 0
    evaluations: int = 0
    cells: int = 0
    oscillating: int = 0
    uncertain: int = 0
    tumbled: int = 0
    checksum: int = 0

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Field names, in the order of :meth:`record`."""
        return tuple(f.name for f in fields(cls))

    def record(self) -> list[int]:
        """The counts as a list of ints, in the order of :meth:`names`."""
        return [int(x) for x in astuple(self)]

    @classmethod
    def from_record(cls, values: Any) -> ChunkCounts:
        """The counts of a record (:meth:`record`)."""
        return cls(*(int(x) for x in values))

    def __add__(self, other: ChunkCounts) -> ChunkCounts:
        summed = [a + b for a, b in zip(self.record(), other.record(), strict=True)]
        return ChunkCounts(*summed[:-1], checksum=0)


@dataclass
class Block:
    """Results of one block (rows x cols): the variables of :data:`~.schema.VARIABLES`
    and the accuracy pass's counts.

    Parameters
    ----------
    energy : numpy.ndarray
        Pendulum energy E at the end of the reel-in (1; at the stop for cells retired early).
    state : numpy.ndarray of int8
        State codes (:mod:`tetherdyn.maps.schema`).
    amplitude : numpy.ndarray
        Libration amplitude (rad; NaN when spinning).
    tumbled, uncertain : numpy.ndarray of bool
        |theta| passed pi/2 during the reel-in; class beyond double precision.
    refined, rechecked, changed, evals : int
        Cells rerun at a finer step, recomputed with the reference, whose class changed;
        right-hand-side evaluations.
    extra : dict, optional
        The model's further variables (name -> array; the 3-D model's ``phi_end``), in the
        order of its :attr:`~.schema.Schema.variables`.

    Examples
    --------
    >>> spec = make_spec([0.1, 1.4], [0.3], 10.0)
    >>> block = compute_block(spec, slice(0, 1), slice(0, 2))
    >>> block.state.tolist(), block.counts().cells
    ([[0, 1]], 2)
    """

    energy: np.ndarray
    state: np.ndarray
    amplitude: np.ndarray
    tumbled: np.ndarray
    uncertain: np.ndarray
    refined: int = 0
    rechecked: int = 0
    changed: int = 0
    evals: int = 0
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def stack(cls, blocks: list[Block], axis: int = 0) -> Block:
        """One block of consecutive blocks, counts added: along c~ rows (``axis`` 0, same
        columns) or along theta0 (``axis`` 1, same rows)."""
        if len(blocks) == 1:
            return blocks[0]
        return cls(**{k: np.concatenate([getattr(b, k) for b in blocks], axis=axis)
                      for k in VARIABLES},
                   **{k: sum(getattr(b, k) for b in blocks)
                      for k in ("refined", "rechecked", "changed", "evals")},
                   extra={k: np.concatenate([b.extra[k] for b in blocks], axis=axis)
                          for k in blocks[0].extra})

    def data(self) -> dict[str, np.ndarray]:
        """Variable name -> array (the planar variables, then :attr:`extra`)."""
        return {**{k: getattr(self, k) for k in VARIABLES}, **self.extra}

    def counts(self, *, with_checksum: bool = True) -> ChunkCounts:
        """The block's :class:`ChunkCounts` (checksum 0 unless ``with_checksum``: an
        in-memory result needs none)."""
        return ChunkCounts(
            refined=self.refined, rechecked=self.rechecked, changed=self.changed,
            evaluations=self.evals, cells=int(self.state.size),
            oscillating=int(np.sum(self.state == OSCILLATING)),
            uncertain=int(self.uncertain.sum()), tumbled=int(self.tumbled.sum()),
            checksum=checksum(self.data(), self.schema) if with_checksum else 0)

    @property
    def schema(self) -> Schema:
        """The schema whose variables the block holds (the planar one, or the 3-D one where
        it has ``phi_end``)."""
        return SPATIAL_SCHEMA if self.extra else PLANAR_SCHEMA


def _row_law(spec: MapSpec, c: float) -> tuple[int, np.ndarray]:
    """The kernels' law code and parameter array for the row at c~."""
    law = spec.kernel_law
    return law.code, law.params(c, spec.ratio, spec.stop_ramp)


def reference(spec: MapSpec, c: float, theta0: float
              ) -> tuple[float, float, float, bool, int, int, bool]:
    """One cell with the compiled DOP853 reference, with the map's settings.

    Parameters
    ----------
    spec : MapSpec
        The map (law, R, omega0, stop, hold and tolerances).
    c, theta0 : float
        The cell: reel rate c~ (1) and initial angle (rad).

    Returns
    -------
    tuple
        (E (1), x1 (rad), x2 (1) at the end of the reel-in, tumbled, sign changes, nfev,
        ok); see :func:`tetherdyn.numerics.planar.reference_cell`.

    Examples
    --------
    >>> e, *_, ok = reference(make_spec([0.5], [0.6], 2.0), 0.6, 0.5)
    >>> round(e, 6), ok
    (0.28137, True)
    """
    law, lawp = _row_law(spec, c)
    return planar.reference_cell(theta0, spec.omega0, law, lawp, spec.kernel_hold,
                                  spec.ref_rtol, spec.ref_atol)


def _fast(spec: MapSpec, c: float, th: np.ndarray, step: float) -> tuple[np.ndarray, ...]:
    """The fast pass on one row at ``step``: (E, x2, tumbled, stopped, sign changes, evals)."""
    law, lawp = _row_law(spec, c)
    out = planar.row_outputs(th.size)
    # a writable copy: a read-only theta0 (a frozen spec's) would compile a second signature
    evals = planar.fast_row(np.array(th, dtype=np.float64), spec.omega0, law, lawp,
                             planar.row_schedule(lawp, step, spec.kernel_hold),
                             spec.spin_energy, planar.METHOD, out)
    e, _, x2, tum, stop, signs = out
    return e, x2, tum, stop, signs, evals


def classify_states(spec: MapSpec, e: Any, x2: Any, signs: Any) -> np.ndarray:
    """State codes (0 oscillating, 1/2 spinning pro/retrograde) by the map's criterion.

    Parameters
    ----------
    spec : MapSpec
    e, x2, signs : array_like
        End energy (1), end rate theta' (1) and sign changes of theta' during the hold.

    Returns
    -------
    numpy.ndarray of int8

    Examples
    --------
    >>> classify_states(make_spec([0.1], [0.3], 10.0), [1.2, 2.0], [0.0, -1.0], [0, 0])
    array([0, 2], dtype=int8)
    """
    return spec.rule.classify(e, x2, signs)


def _neighbours_differ(state: np.ndarray) -> np.ndarray:
    diff = state[:, 1:] != state[:, :-1]
    out = np.zeros(state.shape, np.bool_)
    out[:, 1:] |= diff
    out[:, :-1] |= diff
    return out


def compute_block(spec: MapSpec, rows: slice, cols: slice) -> Block:
    """Fast pass, then the accuracy pass, for one block of the grid (module docstring).

    The fast pass also runs one halo column on each side of the block, so that "next to a
    cell of another class" is judged the same way whatever the chunking: results do not
    depend on how the grid is split.

    Parameters
    ----------
    spec : MapSpec
    rows, cols : slice
        The block's c~ rows and theta0 columns.

    Returns
    -------
    Block

    Examples
    --------
    >>> import numpy as np
    >>> spec = make_spec(np.linspace(-1.5, 1.5, 7), [0.3, 0.6], 2.0)
    >>> compute_block(spec, slice(0, 2), slice(0, 7)).state.tolist()
    [[1, 1, 1, 0, 0, 0, 1], [1, 1, 1, 1, 0, 0, 1]]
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
    doubt |= spec.rule.disagrees(e, signs)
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
    amp = np.where(state == OSCILLATING, turning_angle(e), np.nan)
    return Block(energy=e, state=state, amplitude=amp, tumbled=tum, uncertain=uncertain,
                 refined=refined, rechecked=rechecked, changed=int(np.sum(state != state0)),
                 evals=evals)


def load_kernels(spec: MapSpec) -> None:
    """Load (or compile) the kernels ``spec`` uses, on a two-cell map of its law and
    criterion with a hold of :data:`WARM_UP_HOLD`: numba loads a cached kernel on its first
    call, a fixed start-up cost that timings of the map itself should not include.

    Parameters
    ----------
    spec : MapSpec

    Examples
    --------
    >>> load_kernels(make_spec([0.1, 0.2], [0.3], 10.0))
    """
    # The same kernels with a tiny hold: the user's (up to 1e10) would run here, before
    # the lock and out of Ctrl-C's reach (issue 30.17: --hold 1e7 spent 82 s).
    tiny = make_spec(spec.theta0[:2], spec.c[:1], spec.ratio, spec.omega0, law=spec.law,
                     criterion=spec.criterion, hold=WARM_UP_HOLD if spec.hold else None,
                     stop_ramp=min(spec.stop_ramp, 0.5 * math.log(spec.ratio) / spec.c[0]))
    compute_block(tiny, slice(0, 1), slice(0, tiny.theta0.size))
    reference(tiny, float(tiny.c[0]), float(tiny.theta0[0]))


def warm_up() -> float:
    """Compile (or load from cache) every kernel, on tiny maps of every law, criterion and
    stop.

    Returns
    -------
    float
        Seconds taken.

    Examples
    --------
    >>> warm_up() >= 0.0
    True
    """
    t0 = time.perf_counter()
    for law in LAWS:
        for criterion in CRITERIA:
            for ramp in WARM_UP_RAMPS:
                spec = make_spec([0.1, 1.4], [0.3], 5.0, law=law, criterion=criterion,
                                 hold=WARM_UP_HOLD, stop_ramp=ramp)
                compute_block(spec, slice(0, 1), slice(0, 2))
                reference(spec, 0.3, 0.1)
    return time.perf_counter() - t0


def put_block(arrays: Any, item: Any, block: Block) -> None:
    """Write a block's variables into its region of ``arrays``.

    Parameters
    ----------
    arrays : mapping
        Variable name -> array of the sweep's shape (numpy arrays or Zarr arrays).
    item : tetherdyn.maps.spec.Chunk
        Where the block goes (its ``region``).
    block : Block

    Examples
    --------
    >>> from tetherdyn.maps.schema import empty_arrays
    >>> from tetherdyn.maps.spec import Chunk
    >>> spec = make_spec([0.1, 1.4], [0.3], 10.0)
    >>> arrays = empty_arrays(spec.shape)
    >>> put_block(arrays, Chunk((), 0, 0, slice(0, 1), slice(0, 2)),
    ...           compute_block(spec, slice(0, 1), slice(0, 2)))
    >>> arrays["state"].tolist()
    [[0, 1]]
    """
    region = item.region
    for k, v in block.data().items():
        arrays[k][region] = v
