"""The ``uncertain`` flag of maps, on a cell built on the separatrix, and ``boundaries()`` on
a sweep, both against scipy's DOP853 on the test's own right-hand side."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import tetherdyn as td
from tetherdyn.maps.boundary import boundaries
from tetherdyn.maps.sinks import summary

#: Reference tolerances: E at the end of the reel-in to ~1e-13 here (short reel-ins).
REF_RTOL, REF_ATOL = 1e-13, 1e-14
#: maps.MapSpec.uncertain_tol: a reference E this close to 3/2 is flagged uncertain.
UNCERTAIN_TOL = 1e-9


def end_state(theta0, c, ratio, omega0=0.0):
    """(E, x2) at the end of an exponential reel-in, by DOP853 (notes section 2)."""
    def f(t, y):
        return [y[1], 2.0 * c * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]

    sol = solve_ivp(f, (0.0, math.log(ratio) / c), [theta0, omega0], method="DOP853",
                    rtol=REF_RTOL, atol=REF_ATOL)
    x1, x2 = sol.y[:, -1]
    return 0.5 * x2 * x2 + 1.5 * math.sin(x1) ** 2, x2


def state_of(theta0, c, ratio, omega0=0.0):
    e, x2 = end_state(theta0, c, ratio, omega0)
    return 0 if e < 1.5 else (1 if x2 > 0 else 2)


def test_cell_on_the_separatrix_is_flagged_uncertain():
    """Root-find theta0 (c~ = 0.6, R = 2) until the reference E at the end of the reel-in is
    within 1e-11 of 3/2: the map flags that cell, and not its neighbours 1e-6 in E away
    (~1.5e-7 rad), whose opposite classes it gets right."""
    c, ratio = 0.6, 2.0
    lo, hi = 1.1, 1.2  # a class change there, found by a scan of theta0 in steps of 0.1
    gap = lambda x: end_state(x, c, ratio)[0] - 1.5  # noqa: E731
    assert gap(lo) * gap(hi) < 0
    star = brentq(gap, lo, hi, xtol=1e-16)
    assert abs(gap(star)) < 1e-11
    slope = (gap(star + 1e-4) - gap(star - 1e-4)) / 2e-4
    d = 1e-6 / abs(slope)
    cells = [star - d, star, star + d]
    ds = td.retrieval_map(cells, [c], ratio)
    assert ds["uncertain"].values.tolist() == [[False, True, False]]
    assert abs(float(ds["energy"][0, 1]) - 1.5) < UNCERTAIN_TOL
    outer = [state_of(x, c, ratio) for x in (cells[0], cells[2])]
    assert outer[0] != outer[1]
    assert [int(ds["state"][0, 0]), int(ds["state"][0, 2])] == outer
    assert summary(ds)["uncertain"] == 1


def test_cells_far_from_the_separatrix_are_not_uncertain():
    th = np.linspace(-1.5, 1.5, 31)
    ds = td.retrieval_map(th, [0.6], 2.0)
    gaps = np.array([end_state(x, 0.6, 2.0)[0] - 1.5 for x in th])
    assert np.all(np.abs(gaps) > 1e-6)  # no grid cell lies near the separatrix
    assert not ds["uncertain"].values.any()


@pytest.fixture(scope="module")
def sweep3d():
    th = np.linspace(-math.pi / 2, math.pi / 2, 24)
    return td.sweep(th, [0.3, 0.6], [2.0, 10.0], chunks=(2, 8))


def test_boundaries_on_a_sweep(sweep3d):
    """A 3-D sweep (R, c~, theta0) with two ratios: every refined crossing lies inside a
    grid interval whose two cells differ in state; the crossings inside such an interval
    (one, or the two edges of an oscillating sliver thinner than the grid) chain the
    reference classes of its two end cells; and the reference puts crossing -+ 2 tol on the
    table's two sides (tol is the claimed accuracy)."""
    tol = 1e-10
    table = boundaries(sweep3d, tol=tol)
    assert list(table.columns[:5]) == ["ratio", "c", "theta0_boundary", "state_below",
                                       "state_above"]
    assert set(table["ratio"]) == {2.0, 10.0} and (table["error"] <= tol).all()
    th = sweep3d["theta0"].values
    placed = 0
    for i, ratio in enumerate(sweep3d["ratio"].values):
        for k, c in enumerate(sweep3d["c"].values):
            state = sweep3d["state"].values[i, k]
            rows = table[(table["ratio"] == ratio) & (table["c"] == c)]
            for j in np.nonzero(state[1:] != state[:-1])[0]:
                inside = rows[(rows["theta0_boundary"] > th[j])
                              & (rows["theta0_boundary"] < th[j + 1])]
                inside = inside.sort_values("theta0_boundary")
                left, right = state_of(th[j], c, ratio), state_of(th[j + 1], c, ratio)
                if left == right:  # the grid's classes were wrong at an end: nothing to find
                    continue
                chain = [left, *inside["state_above"]]
                assert len(inside) >= 1 and chain[-1] == right, (ratio, c, th[j])
                assert list(inside["state_below"]) == chain[:-1], (ratio, c, th[j])
                placed += len(inside)
    assert len(table) == placed >= 4  # no crossing outside a changing interval
    for row in table.itertuples():
        # near the saddle other crossings can lie 1e-7 away: check 2 tol from this one
        below = state_of(row.theta0_boundary - 2 * tol, row.c, row.ratio)
        above = state_of(row.theta0_boundary + 2 * tol, row.c, row.ratio)
        assert (below, above) == (row.state_below, row.state_above), row
