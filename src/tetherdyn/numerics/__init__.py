"""Every compiled (numba) kernel of tetherdyn, in one library, with public names only.

- :mod:`~tetherdyn.numerics.primitives`: what every kernel shares: the DOP853 tableau and
  its step control, the length laws (codes, ``lawp``, the one switch on a law code), the
  fast sines, the parabola's least value;
- :mod:`~tetherdyn.numerics.planar`: the planar maps' fast splitting pass and DOP853
  reference, the least tension of a reel-in, the shortest stop ramp, the planar
  dispersions' batches and their tension;
- :mod:`~tetherdyn.numerics.spatial`: the 3-D cell (unit-vector DOP853, observed for the
  dispersions), the 3-D fast pass on the sphere, the 3-D dispersions' batch;
- :mod:`~tetherdyn.numerics.control`: the controlled flights and maps (DOP853 on the
  4-state);
- :mod:`~tetherdyn.numerics.beads`: the lumped-mass tether (velocity Verlet).

Pure numerics on plain floats and arrays (``cache=True``): no units, files, plots or
options parsing. The package imports :mod:`tetherdyn.core` (the float formulas it compiles)
and numpy, numba and math only; the maps, missions and fidelity models call it. Nothing
here is imported at ``import tetherdyn``: each module loads with the layer that needs it.
"""
