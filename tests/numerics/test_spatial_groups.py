"""The deprecated ``numerics.spatial.fast_groups`` (until 0.2) is the 3-D fast pass the maps
run per row on a pool of threads: the same values as :func:`fast_group` called on each
group, and a DeprecationWarning naming its replacement."""

import numpy as np
import pytest

from tetherdyn.numerics import planar, primitives, spatial


@pytest.mark.slow  # compiles the 3-D fast pass (~5 s cold), maybe beside another worker's
def test_fast_groups_warns_and_equals_fast_group_per_group():
    lawp = np.array([primitives.law_params(0, c, 10.0) for c in (0.3, 0.5)])
    n_main = np.ceil(lawp[:, primitives.P_RAMP_START] / 0.2).astype(np.int64)
    th, ph, starts = np.array([0.2, -0.4, 0.37]), np.array([0.01, 0.3, 0.01]), np.array([0, 2, 3])

    def outputs(n, groups):
        return [np.empty(n), np.empty(n, np.int8), np.empty(n, bool), np.empty(n),
                np.empty(n, bool), np.empty(n, bool), np.zeros(groups, np.int64)]

    old = outputs(3, 2)
    with pytest.warns(DeprecationWarning, match="fast_groups is deprecated and will be "
                      r"removed in tetherdyn 0\.2; call fast_group per group"):
        spatial.fast_groups(th, ph, starts, 0.0, 0.0, 0, lawp, n_main, np.zeros(2, np.int64),
                            0.0, 0, 0.05, False, planar.DRIFT, planar.KICK, *old)
    new = outputs(3, 2)
    for g in range(2):
        a, b = starts[g], starts[g + 1]
        new[6][g] = spatial.fast_group(th[a:b], ph[a:b], 0.0, 0.0, 0, lawp[g], n_main[g], 0,
                                       0.0, 0, 0.05, False, planar.DRIFT, planar.KICK,
                                       *(x[a:b] for x in new[:6]))
    for x, y in zip(old, new, strict=True):
        np.testing.assert_array_equal(x, y)
    assert old[6].min() > 0 and set(old[1].tolist()) <= {0, 1, 2, 3}
