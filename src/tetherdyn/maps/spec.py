"""What determines a map or a sweep: :class:`MapSpec` and :class:`SweepSpec`.

A sweep is a set of 2-D maps that share the (c~, theta0) grid and every setting, one per
(R, omega0) pair. Scalar R or omega0 are attrs, arrays are lead dimensions: the result has
dims ("ratio", "omega0", "c", "theta0") with the scalar ones left out, and a map is the
sweep with no lead dimensions (:func:`as_sweep`). Engines and sinks take only sweeps.

The unit of storage and of resume is a chunk (:class:`Chunk`) of one map's grid. Inputs
are validated once, by :func:`tetherdyn.maps.inputs.make_spec` and
:func:`~tetherdyn.maps.inputs.make_sweep`, which build these.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field, replace
from typing import Any, ClassVar, NamedTuple

import numpy as np

from tetherdyn.core.model import spin_exit_energy

from .criteria import CRITERIA, Criterion
from .lawcodes import LAWS, KernelLaw
from .schema import PLANAR_SCHEMA, SPATIAL_SCHEMA, Schema

#: Margin above E = 2 before the fast pass retires a cell as certainly spinning: 50 times
#: the fast pass's worst measured energy error (~1e-3 at the default step).
SPIN_EXIT_MARGIN = 0.05
#: Fast-pass step: SRKN_6^b at 0.2 has a worst energy error of ~3e-4 on the R = 10 map
#: (median 5e-7), well inside ``margin``.
DEFAULT_STEP = 0.2
#: Cells whose fast-pass E lies within this of 3/2 are refined: 30 times the fast pass's
#: worst energy error at the default step (~3e-4).
DEFAULT_MARGIN = 1e-2


class Chunk(NamedTuple):
    """One storage chunk of a sweep.

    Parameters
    ----------
    lead : tuple of int
        Its map: indices along the lead dims (empty for a map).
    i, j : int
        Its chunk indices along c~ and theta0.
    rows, cols : slice
        Its rows (c~) and columns (theta0) of the grid.

    Examples
    --------
    >>> ch = Chunk((1,), 0, 2, slice(0, 8), slice(1024, 1536))
    >>> ch.key, ch.region[0]
    ((1, 0, 2), 1)
    """

    lead: tuple[int, ...]
    i: int
    j: int
    rows: slice
    cols: slice

    @property
    def key(self) -> tuple[int, ...]:
        """Index of the chunk's record in the chunk grid: ``(*lead, i, j)``."""
        return (*self.lead, self.i, self.j)

    @property
    def region(self) -> tuple[Any, ...]:
        """Index of the chunk's cells in a variable of the sweep's shape."""
        return (*self.lead, self.rows, self.cols)


@dataclass(frozen=True)
class MapSpec:
    """Everything that determines one 2-D map; validated by :func:`make_spec`.

    Parameters
    ----------
    theta0, c : numpy.ndarray
        Initial angles (rad) and nondimensional reel rates c~ (1) of the grid.
    ratio : float
        Length ratio R = L_i / L_f (1).
    omega0 : float
        Initial rate d theta / d tau (1).
    law, criterion : str
        Names in :data:`tetherdyn.maps.lawcodes.LAWS` and
        :data:`tetherdyn.maps.criteria.CRITERIA`.
    hold, step, stop_ramp : float
        Hold of the sign-change criterion, fast-pass step and smooth-stop duration D
        (nondimensional time tau = Omega t).
    margin, ref_margin, uncertain_tol : float
        Energy margins of the accuracy pass (1).
    ref_rtol, ref_atol : float
        Tolerances of the DOP853 reference.
    chunks : tuple of int
        Rows x columns of one storage chunk.

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_spec
    >>> spec = make_spec([0.1, 0.2, 0.3], [0.3, 0.6], 10.0)
    >>> spec.shape, spec.rule.name, spec.kernel_law.name
    ((2, 3), 'energy', 'exponential')
    """

    theta0: np.ndarray = field(repr=False)
    c: np.ndarray = field(repr=False)
    ratio: float
    omega0: float = 0.0
    law: str = "exponential"
    criterion: str = "energy"
    hold: float = 0.0
    step: float = DEFAULT_STEP
    margin: float = DEFAULT_MARGIN
    stop_ramp: float = 0.0
    ref_rtol: float = 1e-12
    ref_atol: float = 1e-14
    ref_margin: float = 1e-7
    uncertain_tol: float = 1e-9
    chunks: tuple[int, int] = (8, 512)

    #: The model that computes the map (a name of :data:`tetherdyn.maps.models.MODELS`).
    model: ClassVar[str] = "planar"

    @property
    def schema(self) -> Schema:
        """What the map's Dataset holds (:mod:`tetherdyn.maps.schema`)."""
        return PLANAR_SCHEMA

    @property
    def in_plane(self) -> bool:
        """Whether every cell stays in the orbital plane (the planar kernels apply)."""
        return True

    @property
    def shape(self) -> tuple[int, int]:
        """(c~ rows, theta0 columns)."""
        return (self.c.size, self.theta0.size)

    @property
    def rule(self) -> Criterion:
        """The criterion object (:mod:`tetherdyn.maps.criteria`)."""
        return CRITERIA[self.criterion]

    @functools.cached_property
    def kernel_law(self) -> KernelLaw:
        """The law as the kernels take it (:mod:`tetherdyn.maps.lawcodes`), looked up once
        per spec and process: every block of a map flies the same law, even if a registered
        law is unregistered or redefined (or a table's file changes) while the map runs."""
        return LAWS[self.law]

    def __getstate__(self) -> dict[str, Any]:
        # a process the spec is sent to (a Dask worker) looks its law up itself: a table's
        # entry holds a closure, which does not pickle
        state = dict(self.__dict__)
        state.pop("kernel_law", None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    @property
    def kernel_hold(self) -> float:
        """The hold the kernels integrate: ``hold`` if the criterion needs one, else 0."""
        return self.hold if self.rule.needs_hold else 0.0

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
        """Chunks along c~ and theta0."""
        (nr, nc), (rc, cc) = self.shape, self.chunks
        return (math.ceil(nr / rc), math.ceil(nc / cc))

    def cost(self, rows: slice, cols: slice) -> float:
        """Estimated work of a chunk: cells x reel-in duration ln(R)/c~."""
        n = len(range(*cols.indices(self.theta0.size)))
        return float(n * np.sum(abs(math.log(self.ratio)) / np.abs(self.c[rows])))


@dataclass(frozen=True)
class SpatialSpec(MapSpec):
    """A 3-D map (the dumbbell out of the orbital plane): a :class:`MapSpec` whose cells
    start at phi0 with rate phi_rate0; validated by
    :func:`tetherdyn.maps.spatial_inputs.make_sweep3d`.

    ``hold`` is the 3-D hold after the reel-in (ended at the first passage of theta through
    +-pi/2); ``criterion`` is "energy" (E3, and the passage in the hold).

    Parameters
    ----------
    phi0, phi_rate0 : float
        Out-of-plane start (rad) and its rate d phi / d tau (1) of every cell.

    Examples
    --------
    >>> from tetherdyn.maps.spatial_inputs import make_sweep3d
    >>> spec = make_sweep3d([0.1, 0.2], [0.3], 10.0, phi0=0.05).base
    >>> spec.model, spec.in_plane, spec.schema.variables[-1], spec.kernel_hold > 0
    ('spatial', False, 'phi_end', True)
    """

    phi0: float = 0.0
    phi_rate0: float = 0.0
    model: ClassVar[str] = "spatial"

    @property
    def schema(self) -> Schema:
        """The 3-D map's variables (phi_end, state 3)."""
        return SPATIAL_SCHEMA

    @property
    def in_plane(self) -> bool:
        """phi0 = 0 with phi_rate0 = 0: the cells never leave the plane, the planar kernels
        compute them (the 3-D verdict is then the planar one)."""
        return self.phi0 == 0.0 and self.phi_rate0 == 0.0

    @property
    def kernel_hold(self) -> float:
        """The 3-D hold out of the plane; in the plane, the planar criterion's (none)."""
        return super().kernel_hold if self.in_plane else self.hold


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: the shared 2-D settings and the swept R and omega0 values.

    Parameters
    ----------
    base : MapSpec
        The settings every map shares (its ``ratio`` and ``omega0`` are the first values).
    ratios, omega0s : numpy.ndarray
        The R (1) and omega0 (1) values.
    ratio_dim, omega0_dim : bool
        Whether R and omega0 are dimensions (else attrs).
    phis : numpy.ndarray, optional
        The phi0 values (rad) of a 3-D sweep (a :class:`SpatialSpec` base).
    phi_dim : bool, optional
        Whether phi0 is a dimension (the last lead one).

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> sw = make_sweep([0.1, 0.2], [0.3], [5.0, 10.0])
    >>> sw.dims, sw.shape, sw.spec((1,)).ratio
    (('ratio', 'c', 'theta0'), (2, 1, 2), 10.0)
    """

    base: MapSpec
    ratios: np.ndarray
    omega0s: np.ndarray
    ratio_dim: bool
    omega0_dim: bool
    phis: np.ndarray | None = None
    phi_dim: bool = False

    @property
    def lead_dims(self) -> tuple[str, ...]:
        """The swept dimensions, ("ratio", "omega0", "phi0") or fewer."""
        return (("ratio",) * self.ratio_dim + ("omega0",) * self.omega0_dim
                + ("phi0",) * self.phi_dim)

    @property
    def lead_shape(self) -> tuple[int, ...]:
        """Sizes of the lead dimensions."""
        return ((self.ratios.size,) * self.ratio_dim + (self.omega0s.size,) * self.omega0_dim
                + ((self.phis.size,) if self.phi_dim and self.phis is not None else ()))

    @property
    def dims(self) -> tuple[str, ...]:
        """Dimensions of every variable."""
        return (*self.lead_dims, "c", "theta0")

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of every variable."""
        return (*self.lead_shape, *self.base.shape)

    @property
    def chunks(self) -> tuple[int, ...]:
        """Storage chunk of every variable: one map at a time along the lead dims."""
        return (1,) * len(self.lead_shape) + self.base.chunks

    @property
    def chunk_grid(self) -> tuple[int, ...]:
        """Chunks along every dimension."""
        return (*self.lead_shape, *self.base.chunk_grid())

    @property
    def n_chunks(self) -> int:
        """Number of storage chunks."""
        return int(np.prod(self.chunk_grid))

    def spec(self, lead: tuple[int, ...]) -> MapSpec:
        """The map at lead index ``lead``."""
        k = 0
        ratio, omega0 = float(self.ratios[0]), float(self.omega0s[0])
        if self.ratio_dim:
            ratio, k = float(self.ratios[lead[0]]), 1
        if self.omega0_dim:
            omega0, k = float(self.omega0s[lead[k]]), k + 1
        if self.phi_dim and self.phis is not None:
            spec = replace(self.base, ratio=ratio, omega0=omega0,
                           phi0=float(self.phis[lead[k]]))
        else:
            spec = replace(self.base, ratio=ratio, omega0=omega0)
        spec.__dict__["kernel_law"] = self.base.kernel_law  # every map flies the base's law
        return spec

    def items(self) -> Iterator[Chunk]:
        """Every storage chunk, map by map."""
        for lead in np.ndindex(*self.lead_shape):
            for i, j, rows, cols in self.base.chunk_slices():
                yield Chunk(tuple(int(x) for x in lead), i, j, rows, cols)

    def cost(self, item: Chunk) -> float:
        """Estimated work of a chunk (:meth:`MapSpec.cost`)."""
        return self.spec(item.lead).cost(item.rows, item.cols)

    def params(self) -> dict[str, Any]:
        """Parameters for attrs and resume checks (R and omega0 as values or lists)."""
        out = self.base.params()
        out["ratio"] = [float(x) for x in self.ratios] if self.ratio_dim else float(
            self.ratios[0])
        out["omega0"] = [float(x) for x in self.omega0s] if self.omega0_dim else float(
            self.omega0s[0])
        if self.phi_dim and self.phis is not None:
            out["phi0"] = [float(x) for x in self.phis]
        return out


def as_sweep(spec: MapSpec | SweepSpec) -> SweepSpec:
    """A map as the sweep with no lead dimensions (a sweep is returned as it is).

    Parameters
    ----------
    spec : MapSpec or SweepSpec

    Returns
    -------
    SweepSpec

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_spec
    >>> as_sweep(make_spec([0.1], [0.3], 10.0)).dims
    ('c', 'theta0')
    """
    if isinstance(spec, SweepSpec):
        return spec
    return SweepSpec(base=spec, ratios=np.array([spec.ratio]), omega0s=np.array([spec.omega0]),
                     ratio_dim=False, omega0_dim=False)
