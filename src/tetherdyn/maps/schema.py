"""The map Dataset's schema, in one place: variables, dtypes, fills, attrs, coordinates,
state codes and the CF global attributes; and what a model's maps take (:class:`Capabilities`),
declared with no kernel imported.

Every writer (the in-memory Dataset, the Zarr store, the NetCDF file) and every reader (the
checksums of a resume, the CSV of boundaries) takes these from here.

**Units of the map and sweep summaries (what ``map`` and ``sweep`` print and ``--json``
gives), as pint unit strings; counts, fractions, R and times in tau = Omega t are pure
numbers ("1")**.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

import numpy as np

from tetherdyn._version import __version__
from tetherdyn.core.model import OSCILLATING, SPINNING_PROGRADE, SPINNING_RETROGRADE
from tetherdyn.files.jsonable import BOOLEAN_MEANINGS, flag_attrs

#: The state codes of a cell after the reel-in (:data:`tetherdyn.core.model.OSCILLATING`,
#: the spins) and their names (the ``state`` variable's CF ``flag_values`` and
#: ``flag_meanings``, the CSV's state names).
STATE_NAMES = ("oscillating", "spinning_prograde", "spinning_retrograde")
STATE_FLAGS = np.array([OSCILLATING, SPINNING_PROGRADE, SPINNING_RETROGRADE], dtype=np.int8)
STATE_MEANINGS = " ".join(STATE_NAMES)

#: The CF flag attributes of a boolean variable (``tumbled``, ``uncertain``): in a file an
#: int8 0/1 flag (:func:`tetherdyn.files.jsonable.cf_booleans`), read back as booleans.
BOOLEAN_FLAG = flag_attrs(BOOLEAN_MEANINGS)
#: How each variable is stored in a file, where it differs from :data:`DTYPE` (booleans as
#: int8 0/1 flags; a store written before issue 29 holds Zarr booleans, read the same).
STORED_DTYPE: dict[str, Any] = {"tumbled": np.int8, "uncertain": np.int8}

#: The data variables of a map, in the order of their checksum.
VARIABLES = ("energy", "state", "amplitude", "tumbled", "uncertain")
#: Stored dtype of each variable.
DTYPE: dict[str, Any] = {"energy": np.float64, "state": np.int8, "amplitude": np.float64,
                         "tumbled": np.bool_, "uncertain": np.bool_}
#: What a cell not yet computed holds (a Zarr store's fill value; -1: no state yet).
FILL: dict[str, Any] = {"energy": np.nan, "state": -1, "amplitude": np.nan, "tumbled": False,
                        "uncertain": False}
#: Bytes of one cell over the stored variables.
STORED_BYTES_PER_CELL = sum(np.dtype(t).itemsize for t in DTYPE.values())

#: The state codes of the 3-D model: the planar ones and 3, undetermined (E3 >= 3/2 and no
#: passage of theta through +-pi/2 within the hold).
UNDETERMINED = 3
STATE_NAMES_3D = (*STATE_NAMES, "undetermined")
STATE_FLAGS_3D = np.array([*STATE_FLAGS, UNDETERMINED], dtype=np.int8)
STATE_MEANINGS_3D = " ".join(STATE_NAMES_3D)
#: The variables of the 3-D model: the planar ones, then phi at the end of the reel-in (the
#: order of their checksum).
VARIABLES_3D = (*VARIABLES, "phi_end")
DTYPE_3D: dict[str, Any] = {**DTYPE, "phi_end": np.float64}
FILL_3D: dict[str, Any] = {**FILL, "phi_end": np.nan}

#: CF attributes of the variables and coordinates.
VAR_ATTRS: dict[str, dict[str, Any]] = {
    "energy": {"long_name": "pendulum energy E at the end of the reel-in (for cells that "
                            "stopped early as certainly spinning: E at the stop, a lower "
                            "bound)", "units": "1"},
    "state": {"long_name": "state after the reel-in", "flag_values": STATE_FLAGS,
              "flag_meanings": STATE_MEANINGS},
    "amplitude": {"long_name": "libration amplitude after the reel-in (NaN when spinning)",
                  "units": "rad"},
    "tumbled": {"long_name": "|theta| passed pi/2 during the reel-in", **BOOLEAN_FLAG},
    "uncertain": {"long_name": "reference E within uncertain_tol of 3/2: class not "
                               "resolvable", **BOOLEAN_FLAG},
    "c": {"long_name": "nondimensional reel rate c~ = c / Omega", "units": "1"},
    "theta0": {"long_name": "initial angle from local vertical", "units": "rad"},
    "ratio": {"long_name": "length ratio R = L_i / L_f of the reel-in", "units": "1"},
    "omega0": {"long_name": "initial rate d theta / d tau (tau = Omega t)", "units": "1"},
}
#: CF attributes of the 3-D model's variables and of the phi0 coordinate (and its
#: companion in degrees).
VAR_ATTRS_3D: dict[str, dict[str, Any]] = {
    **VAR_ATTRS,
    "energy": {"long_name": "Jacobi integral E3 at the end of the reel-in (for cells that "
                            "stopped early as certainly spinning: E3 at the stop)",
               "units": "1"},
    "state": {"long_name": "state after the reel-in (3-D)", "flag_values": STATE_FLAGS_3D,
              "flag_meanings": STATE_MEANINGS_3D},
    "amplitude": {"long_name": "bound on the angle from the local vertical after the "
                               "reel-in (NaN unless oscillating)", "units": "rad"},
    "tumbled": {"long_name": "theta passed +-pi/2 during the reel-in", **BOOLEAN_FLAG},
    "uncertain": {"long_name": "reference E3 within 1e-9 of 3/2: class not resolvable",
                  **BOOLEAN_FLAG},
    "phi_end": {"long_name": "phi at the end of the reel-in", "units": "rad"},
    "phi0": {"long_name": "initial angle out of the orbital plane (positive toward the "
                          "orbit normal)", "units": "rad"},
}
PHI0_DEG_ATTRS = {"long_name": "initial angle out of the orbital plane", "units": "degree"}
#: The grid's dimensions (a sweep's lead dimensions, ``LEAD_DIMS``, come first).
GRID_DIMS = ("c", "theta0")
LEAD_DIMS = ("ratio", "omega0")
#: The per-map counters of the accuracy pass, summed into the attrs.
COUNTERS = ("refined", "rechecked", "changed", "evaluations")

#: Global attributes of every map file (CF 1.10, section 2.6.2).
REFERENCES = (
    "Analysis and Design for No-Spin Tethered Satellite Retrieval (engineering note), "
    "Fig. 6 and eqs. 1-21, with the corrections of the tetherdyn model notes; "
    "S. Blanes, P.C. Moan, J. Comput. Appl. Math. 142 (2002) 313-330 (fast integrator); "
    "E. Hairer, S.P. Norsett, G. Wanner, Solving ODEs I (1993), DOP853 (reference)")


def state_name(code: int) -> str:
    """The name of a state code (see :data:`STATE_NAMES`).

    Parameters
    ----------
    code : int
        0, 1 or 2.

    Returns
    -------
    str

    Examples
    --------
    >>> state_name(SPINNING_RETROGRADE)
    'spinning_retrograde'
    """
    if isinstance(code, bool) or int(code) != code or not 0 <= int(code) < len(STATE_NAMES):
        raise ValueError(f"a state code is 0, 1 or 2 ({STATE_MEANINGS}), got {code!r}")
    return STATE_NAMES[int(code)]


#: What the state codes and units of a planar map mean (its ``comment``).
COMMENT = ("state 0 oscillating, 1 spinning prograde, 2 spinning retrograde after the "
           "reel-in; angles in rad, rates and durations nondimensional (tau = Omega t)")
#: The planar maps' fast integrator (the ``fast_integrator`` attr).
FAST_INTEGRATOR = ("conformally symplectic splitting, Blanes-Moan SRKN_6b order-4 "
                   "composition (exact drift with reel-in, kick by gravity gradient)")
#: The same of the 3-D maps and sweeps (state 3 = undetermined; the splitting on the sphere).
COMMENT_3D = ("state 0 oscillating (E3 < 3/2), 1 spinning prograde, 2 spinning "
              "retrograde, 3 undetermined (E3 >= 3/2, no passage within the hold); "
              "angles in rad, rates and durations nondimensional (tau = Omega t)")
FAST_INTEGRATOR_3D = ("SRKN splitting on the sphere, Blanes-Moan SRKN_6b order-4 "
                      "composition (the planar one at phi = 0)")


def source_3d(law: str, engine: str) -> str:
    """The ``source`` text of a 3-D map or sweep (without the leading ``tetherdyn X:``).

    Parameters
    ----------
    law : str
        Length law.
    engine : str
        Which engine computed it, e.g. "3-D map engine".

    Returns
    -------
    str

    Examples
    --------
    >>> source_3d("uniform", "3-D map engine")[:40]
    'rigid dumbbell out of the orbital plane '
    """
    return (f"rigid dumbbell out of the orbital plane (unit vector) on a circular orbit, "
            f"{law} length law, {engine}")


def cf_attrs(title: str, source: str, comment: str, fast_integrator: str,
             seconds: float) -> dict[str, Any]:
    """The CF global attributes (CF 1.10, section 2.6.2) every map file opens with.

    Parameters
    ----------
    title, source, comment, fast_integrator : str
        What the file holds, how it was computed (after ``tetherdyn X:``), what its codes
        and units mean, and the fast pass's integrator.
    seconds : float
        Compute time, s.

    Returns
    -------
    dict
        Conventions, title, institution, source, history, references, comment,
        tetherdyn_version, created, fast_integrator, reference_integrator, seconds.

    Examples
    --------
    >>> cf_attrs("a map", "a test", COMMENT, FAST_INTEGRATOR, 1.5)["source"][-6:]
    'a test'
    """
    created = datetime.now(UTC).isoformat(timespec="seconds")
    return {
        "Conventions": "CF-1.10",
        "title": title,
        "institution": "computed with tetherdyn",
        "source": f"tetherdyn {__version__}: {source}",
        "history": f"{created} tetherdyn {__version__}: map computed",
        "references": REFERENCES,
        "comment": comment,
        "tetherdyn_version": __version__,
        "created": created,
        "fast_integrator": fast_integrator,
        "reference_integrator": "DOP853 (compiled), rtol=ref_rtol, atol=ref_atol",
        "seconds": seconds,
    }


def global_attrs(sw: Any, counters: dict[str, int], seconds: float) -> dict[str, Any]:
    """The attrs that make a map or sweep reproducible, CF global attributes included.

    Parameters
    ----------
    sw : tetherdyn.maps.spec.SweepSpec
        The sweep (a map is the sweep with no lead dimensions).
    counters : dict
        Totals of :data:`COUNTERS` (empty while a store is being written).
    seconds : float
        Compute time, s.

    Returns
    -------
    dict
        Attribute name -> value (the swept R, omega0 or phi0 are coordinates, not attrs);
        those of the sweep's model (:attr:`Schema.title`, :attr:`Schema.model_attrs`).

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_spec
    >>> from tetherdyn.maps.spec import as_sweep
    >>> attrs = global_attrs(as_sweep(make_spec([0.1, 0.2], [0.3], 10.0)), {}, 0.0)
    >>> attrs["Conventions"], attrs["ratio"], attrs["law"]
    ('CF-1.10', 10.0, 'exponential')
    """
    schema = sw.base.schema
    attrs = cf_attrs(
        "tetherdyn theta0-c~ retrieval map" + (" sweep" if sw.lead_dims else "")
        + schema.title, schema.source.format(law=sw.base.law), schema.comment,
        schema.fast_integrator, seconds)
    params = sw.params()
    for dim in sw.lead_dims:  # swept values are coordinates, not attrs
        params.pop(dim)
    attrs.update(params)
    attrs.update(schema.model_attrs)
    if "criterion" in schema.model_attrs:  # a 3-D model's: said in words
        attrs["criterion"] = CRITERIA_3D[sw.base.criterion]
    if getattr(sw, "phis", None) is not None:  # a 3-D sweep: its slices in the plane
        attrs["planar_slices"] = int(sum(sw.spec(lead).in_plane
                                         for lead in np.ndindex(*sw.lead_shape)))
    attrs.update(counters)
    return attrs


#: The criterion of the 3-D maps and sweeps (their ``criterion`` attr).
CRITERION_3D = "energy (E3); with E3 >= 3/2 a passage within the hold"
#: The ``criterion`` attr of a 3-D map or sweep, by its spec's criterion.
CRITERIA_3D = {"energy": CRITERION_3D,
               "sign-change": "sign-change: oscillating when theta' changes sign within the "
                              "hold (every cell held)"}


def criterion_3d(attr: str) -> str:
    """The criterion's name from a 3-D map's ``criterion`` attr (:data:`CRITERIA_3D`).

    Examples
    --------
    >>> criterion_3d(CRITERIA_3D["sign-change"]), criterion_3d(CRITERION_3D)
    ('sign-change', 'energy')
    """
    return next((k for k, v in CRITERIA_3D.items() if v == attr), "energy")


@dataclass(frozen=True)
class Schema:
    """What a model's maps hold: the declared half of a model's contract
    (:mod:`tetherdyn.maps.models` holds the computed half).

    Parameters
    ----------
    variables : tuple of str
        Data variables, in the order of their checksum.
    dtype, fill, var_attrs : dict
        Each variable's dtype, the value of a cell not yet computed, and the CF attributes
        of the variables and coordinates.
    state_names : tuple of str
        The state codes' names (code = index).
    title, source, comment, fast_integrator : str
        The CF global attributes' model-specific parts (``source`` a format of ``law``).
    model_attrs : dict
        Further global attributes of the model's maps.
    bytes_per_cell : int
        Memory of one cell across the results and working arrays while it is computed.

    Examples
    --------
    >>> PLANAR_SCHEMA.variables == VARIABLES, SPATIAL_SCHEMA.variables[-1]
    (True, 'phi_end')
    """

    variables: tuple[str, ...]
    dtype: dict[str, Any]
    fill: dict[str, Any]
    var_attrs: dict[str, dict[str, Any]]
    state_names: tuple[str, ...]
    title: str
    source: str
    comment: str
    fast_integrator: str
    model_attrs: dict[str, Any]
    bytes_per_cell: int

    @property
    def stored_bytes_per_cell(self) -> int:
        """Bytes of one cell over the stored variables."""
        return sum(np.dtype(self.dtype[k]).itemsize for k in self.variables)


#: The planar model's maps.
PLANAR_SCHEMA = Schema(
    VARIABLES, DTYPE, FILL, VAR_ATTRS, STATE_NAMES, "",
    "planar rigid dumbbell on a circular orbit, {law} length law, batch map engine",
    COMMENT, FAST_INTEGRATOR, {}, 64)
#: The 3-D model's maps (state 3 undetermined, phi_end); its slices in the plane are
#: computed by the planar kernels (the same numbers).
SPATIAL_SCHEMA = Schema(
    VARIABLES_3D, DTYPE_3D, FILL_3D, VAR_ATTRS_3D, STATE_NAMES_3D, " (3-D dumbbell)",
    "rigid dumbbell out of the orbital plane (unit vector) on a circular orbit, {law} "
    "length law, batch map engine (slices in the plane by the planar kernels)",
    COMMENT_3D, FAST_INTEGRATOR_3D,
    {"criterion": CRITERION_3D, "model": "3-D dumbbell (unit vector)", "method": "fast"}, 128)


def map3d_attrs(axes: str, engine: str, params: dict[str, Any], counters: dict[str, Any],
                seconds: float) -> dict[str, Any]:
    """The global attributes of a 3-D map (``map --phi0``, ``map --axes theta0,phi0``): the
    CF ones of every map file (:func:`cf_attrs`), its parameters and its counts.

    Parameters
    ----------
    axes : str
        The map's axes for the title, e.g. "theta0-c~" or "theta0-phi0".
    engine : str
        Which engine computed it (for ``source``).
    params : dict
        The parameters (``law`` among them; phi0, hold, ...).
    counters : dict
        The accuracy pass's counts (:data:`COUNTERS`) and the undetermined fraction.
    seconds : float
        Compute time, s.

    Returns
    -------
    dict

    Examples
    --------
    >>> a = map3d_attrs("theta0-c~", "3-D map engine", {"law": "uniform", "phi0": 0.1},
    ...                 {"evaluations": 7}, 0.5)
    >>> a["title"], a["Conventions"], a["phi0"], a["evaluations"], a["seconds"]
    ('tetherdyn theta0-c~ retrieval map (3-D dumbbell)', 'CF-1.10', 0.1, 7, 0.5)
    """
    attrs = cf_attrs(f"tetherdyn {axes} retrieval map (3-D dumbbell)",
                     source_3d(params["law"], engine), COMMENT_3D, FAST_INTEGRATOR_3D,
                     seconds)
    attrs["criterion"] = CRITERION_3D
    attrs.update(params)
    attrs.update(counters)
    return attrs


def state_counters(schema: Schema, state: Any) -> dict[str, float]:
    """The attrs a model's maps carry about their states beyond the counts: the share of
    undetermined cells (``undetermined_fraction``) where the model has that state.

    Parameters
    ----------
    schema : Schema
    state : array_like
        The state codes of every cell.

    Returns
    -------
    dict

    Examples
    --------
    >>> state_counters(SPATIAL_SCHEMA, [0, 3, 1, 3]), state_counters(PLANAR_SCHEMA, [0])
    ({'undetermined_fraction': 0.5}, {})
    """
    if "undetermined" not in schema.state_names:
        return {}
    code = schema.state_names.index("undetermined")
    return {"undetermined_fraction": float(np.mean(np.asarray(state) == code))}


def coords(sw: Any) -> dict[str, tuple[str, np.ndarray, dict[str, Any]]]:
    """The coordinates of a sweep's Dataset: name -> (dim, values, attrs).

    Parameters
    ----------
    sw : tetherdyn.maps.spec.SweepSpec

    Returns
    -------
    dict
        Lead dimensions first (ratio, omega0 where swept), then c (1) and theta0 (rad).

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> list(coords(make_sweep([0.1, 0.2], [0.3], [5.0, 10.0])))
    ['ratio', 'c', 'theta0']
    """
    out: dict[str, tuple[str, np.ndarray, dict[str, Any]]] = {}
    if sw.ratio_dim:
        out["ratio"] = ("ratio", sw.ratios, VAR_ATTRS["ratio"])
    if sw.omega0_dim:
        out["omega0"] = ("omega0", sw.omega0s, VAR_ATTRS["omega0"])
    if getattr(sw, "phi_dim", False):
        out["phi0"] = ("phi0", sw.phis, VAR_ATTRS_3D["phi0"])
        out["phi0_deg"] = ("phi0", np.degrees(sw.phis), PHI0_DEG_ATTRS)
    out["c"] = ("c", sw.base.c, VAR_ATTRS["c"])
    out["theta0"] = ("theta0", sw.base.theta0, VAR_ATTRS["theta0"])
    return out


def aux_coords(sw: Any) -> tuple[str, ...]:
    """The coordinates of a sweep's Dataset that are not a dimension (a 3-D sweep's
    ``phi0_deg``): what each variable's CF ``coordinates`` attribute names.

    Parameters
    ----------
    sw : tetherdyn.maps.spec.SweepSpec

    Returns
    -------
    tuple of str

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_sweep
    >>> aux_coords(make_sweep([0.1, 0.2], [0.3], 10.0))
    ()
    """
    return ("phi0_deg",) if getattr(sw, "phi_dim", False) else ()


def empty_arrays(shape: tuple[int, ...], schema: Schema = PLANAR_SCHEMA
                 ) -> dict[str, np.ndarray]:
    """Every variable at its fill value, in memory.

    Parameters
    ----------
    shape : tuple of int
        The sweep's shape (lead dims, c, theta0).
    schema : Schema, optional
        The model's variables (default the planar map's).

    Returns
    -------
    dict
        Variable name -> array of its stored dtype.

    Examples
    --------
    >>> int(empty_arrays((2, 3))["state"][0, 0])
    -1
    """
    return {k: np.full(shape, schema.fill[k], schema.dtype[k]) for k in schema.variables}


def build_dataset(sw: Any, arrays: dict[str, np.ndarray], attrs: dict[str, Any]) -> Any:
    """Assemble arrays, coordinates and attrs into an ``xarray.Dataset``.

    Parameters
    ----------
    sw : tetherdyn.maps.spec.SweepSpec
    arrays : dict
        Variable name -> array of the sweep's shape.
    attrs : dict
        Global attributes (:func:`global_attrs`).

    Returns
    -------
    xarray.Dataset

    Examples
    --------
    >>> from tetherdyn.maps.inputs import make_spec
    >>> from tetherdyn.maps.spec import as_sweep
    >>> sw = as_sweep(make_spec([0.1, 0.2], [0.3], 10.0))
    >>> build_dataset(sw, empty_arrays(sw.shape), {})["state"].dims
    ('c', 'theta0')
    """
    import xarray as xr

    from . import accessor  # noqa: F401  (registers ds.tetherdyn)

    schema = sw.base.schema
    data = {k: (sw.dims, arrays[k], schema.var_attrs[k]) for k in schema.variables}
    return xr.Dataset(data, coords=coords(sw), attrs=attrs)


def checksum(arrays: Any, schema: Schema = PLANAR_SCHEMA) -> int:
    """BLAKE2b (8 bytes, as a signed int64) of a chunk's variables as stored.

    Each variable in its stored dtype (:attr:`Schema.dtype`), C order, in the order of
    :attr:`Schema.variables`: the same bytes whether the chunk comes from memory or a store.

    Parameters
    ----------
    arrays : mapping
        Variable name -> array (anything ``numpy.ascontiguousarray`` takes).
    schema : Schema, optional
        The model's variables (default the planar map's).

    Returns
    -------
    int

    Examples
    --------
    >>> a = empty_arrays((1, 2))
    >>> checksum(a) == checksum({k: v.copy() for k, v in a.items()})
    True
    """
    h = hashlib.blake2b(digest_size=8)
    for k in schema.variables:
        h.update(np.ascontiguousarray(arrays[k], dtype=schema.dtype[k]).tobytes())
    return int.from_bytes(h.digest(), "little", signed=True)


@dataclass(frozen=True)
class Capabilities:
    """What a model's maps take beyond the grid (the command line refuses the rest).

    Parameters
    ----------
    criteria : tuple of str
        The criteria it classifies by (names of :data:`~tetherdyn.maps.criteria.CRITERIA`).
    chunks, resume, dask, boundaries : bool
        Whether it takes ``--chunks``, ``--resume``, ``--workers``/``--scheduler`` and
        ``--boundaries``.

    Examples
    --------
    >>> from tetherdyn.maps.spatial import CAPABILITIES
    >>> CAPABILITIES.refused({"--criterion sign-change": True, "--resume": True})
    ['--criterion sign-change', '--resume']
    """

    criteria: tuple[str, ...] = ("energy", "sign-change")
    chunks: bool = True
    resume: bool = True
    dask: bool = True
    boundaries: bool = True

    def takes(self, option: str) -> bool:
        """Whether the model takes the command-line ``option`` (e.g. "--resume",
        "--criterion sign-change")."""
        if option.startswith("--criterion "):
            return option.split(" ", 1)[1] in self.criteria
        flag = {"--chunks": self.chunks, "--resume": self.resume,
                "--workers": self.dask, "--scheduler": self.dask,
                "--boundaries": self.boundaries}
        return flag.get(option.split(" ", 1)[0], True)

    def refused(self, given: dict[str, bool]) -> list[str]:
        """The options among ``given`` (option -> whether it was given) it does not take."""
        return [k for k, on in given.items() if on and not self.takes(k)]


# ---- units of the summaries ----------------------------------------------------------
#: The states of a 3-D map (:data:`STATE_MEANINGS_3D`), each counted.
STATES_3D = ("oscillating", "spinning_prograde", "spinning_retrograde", "undetermined")
#: The summary of :func:`tetherdyn.maps.store.write_map` and :func:`~tetherdyn.maps.store.summary`.
SUMMARY_UNITS: dict[str, str] = {
    "cells": "1", "oscillating_fraction": "1", "seconds": "s", "refined": "1",
    "rechecked": "1", "changed": "1", "uncertain": "1", "ratio": "1",
    "tumbled_fraction": "1", "shape": "1", "recomputed_chunks": "1", "boundaries": "1",
    # a 3-D sweep's (tetherdyn.maps.spatial_sweep.summary): the share of each state
    **{f"{name}_fraction": "1" for name in STATES_3D}, "evaluations": "1", "hold": "1",
    "planar_slices": "1",
}
#: The summary of :func:`tetherdyn.maps.spatial.summary` (``write_spatial_map`` and
#: ``spatial_phi.write_phi_map``).
SPATIAL_SUMMARY_UNITS: dict[str, str] = {
    "cells": "1", **{name: "1" for name in STATES_3D}, "undetermined_fraction": "1",
    "ratio": "1", "phi0": "rad", "phi_rate0": "1", "c": "1", "hold": "1", "refined": "1",
    "rechecked": "1", "changed": "1", "evaluations": "1", "seconds": "s",
    **{f"{name}_fraction": "1" for name in STATES_3D}, "uncertain": "1", "shape": "1",
}
