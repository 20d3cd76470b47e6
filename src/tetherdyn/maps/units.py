"""Units of the map and sweep summaries (what ``map`` and ``sweep`` print and ``--json``
gives), as pint unit strings; counts, fractions, R and times in tau = Omega t are pure
numbers ("1")."""

from __future__ import annotations

#: The states of a 3-D map (:data:`tetherdyn.maps.spatial.STATE_MEANINGS_3D`), each counted.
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
