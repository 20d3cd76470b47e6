"""Compile numba's kernels into its on-disk cache before the test workers start.

Each pytest-xdist worker is a fresh interpreter. On a cold cache (a fresh CI venv) both
workers would compile the same kernels, ~22 s of CPU each, since nearly every kernel is used
by test files on both. ``tests/conftest.py`` instead runs this script twice at once, one
GROUP per core, before the workers start (~12 s of wall time, measured with both groups
cold); the workers then load the compiled kernels from the cache. On a warm cache this
costs about the two imports (~1 s).

Usage: ``python tests/warm_kernels.py GROUP`` with GROUP one of :data:`GROUPS`. The calls
are tiny public ones with the argument types the library itself passes, so they compile the
same specializations the tests use.
"""

from __future__ import annotations

import math
import sys

#: TSS-1R's orbit and masses, 10:1 in 3 h with a 4 min stop; errors in every start input.
MISSION = dict(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
               length_final=2.07e3, duration=3 * 3600.0, stop_ramp=240.0)
SIGMAS = dict(theta=math.radians(5.0), rate=1e-5, c=0.02, length_final=0.01)


def fixed_step() -> None:
    """The fixed-step kernels: the planar map's (every law, criterion and stop), the planar
    Monte Carlo's (lock-step and row engines) and the 3-D map's fast pass."""
    from tetherdyn.maps.block import warm_up
    from tetherdyn.maps.spatial_engine import load_kernels
    from tetherdyn.mission.dispersion import Sigmas, dispersion
    from tetherdyn.mission.spec import Mission

    warm_up()
    dispersion(Mission(**MISSION), 8, Sigmas(**SIGMAS), seed=1)
    dispersion(Mission(**MISSION), 8, Sigmas(**SIGMAS), seed=1, method="rows")
    load_kernels(reference=False)


def adaptive() -> None:
    """The adaptive 3-D DOP853 loop: the 3-D map's accuracy pass and the 3-D Monte Carlo."""
    from tetherdyn.maps.spatial_engine import load_kernels
    from tetherdyn.mission.dispersion import Sigmas, dispersion
    from tetherdyn.mission.spec import Mission

    load_kernels(fast=False)
    dispersion(Mission(**MISSION), 8, Sigmas(**SIGMAS, phi=0.01), seed=1)


#: What each of the two processes compiles (12.4 s and 9.5 s when cold, on one core each).
GROUPS = {"fixed_step": fixed_step, "adaptive": adaptive}


if __name__ == "__main__":
    GROUPS[sys.argv[1]]()
