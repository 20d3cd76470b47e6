"""Compile numba's kernels into its on-disk cache before the test workers start.

Each pytest-xdist worker is a fresh interpreter. On a cold cache (a fresh CI venv) both
workers would compile the same kernels, ~30 s of CPU each, since nearly every kernel is used
by test files on both. ``tests/conftest.py`` instead runs this script twice at once, one
GROUP per core, before the workers start; the workers then load the compiled kernels from
the cache (~0.1 s each). On a warm cache this costs about the two imports (~1 s).

Usage: ``python tests/warm_kernels.py GROUP`` with GROUP one of :data:`GROUPS`. The calls
are tiny public ones with the argument types the library itself passes, so they compile the
same specializations the tests use.
"""

from __future__ import annotations

import math
import sys


def maps() -> None:
    """The planar map kernels (every law, criterion and stop) and the 3-D map kernels."""
    from tetherdyn.maps.block import warm_up
    from tetherdyn.maps.spatial_engine import load_kernels

    warm_up()
    load_kernels()


def dispersions() -> None:
    """The Monte Carlo kernels: the planar lockstep and row engines, and the 3-D one."""
    from tetherdyn.mission.dispersion import Sigmas, dispersion
    from tetherdyn.mission.spec import Mission

    mission = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
                      length_final=2.07e3, duration=3 * 3600.0, stop_ramp=240.0)
    planar = Sigmas(theta=math.radians(5.0), rate=1e-5, c=0.02, length_final=0.01)
    dispersion(mission, 8, planar, seed=1)
    dispersion(mission, 8, planar, seed=1, method="rows")
    dispersion(mission, 8, Sigmas(theta=0.01, phi=0.01), seed=1)


#: What each of the two processes compiles (~15 s each when cold, on one core).
GROUPS = {"maps": maps, "dispersions": dispersions}


if __name__ == "__main__":
    GROUPS[sys.argv[1]]()
