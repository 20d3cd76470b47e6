"""Retrieval maps cell by cell against an independent scipy DOP853 reference."""

import math

import numpy as np
import pytest
from reference import reference_energy, reference_states

import tetherdyn as td
from tetherdyn.maps.inputs import make_spec
from tetherdyn.maps.schema import VARIABLES


@pytest.fixture(scope="module")
def small_map():
    th = np.linspace(-math.pi / 2, math.pi / 2, 17)
    c = np.linspace(0.1, 0.75, 14)
    ds = td.retrieval_map(th, c, 10.0)
    ref_e, ref_s, ref_stop = reference_states(c, th, 10.0)
    return ds, ref_e, ref_s, ref_stop


def test_small_map_cell_by_cell(small_map):
    ds, ref_e, ref_s, ref_stop = small_map
    assert ds["state"].dims == ("c", "theta0") and ds["state"].dtype == np.int8
    resolvable = np.abs(ref_e - 1.5) > 1e-9
    assert np.array_equal(ds["state"].values[resolvable], ref_s[resolvable])
    # energy where neither run stopped early: the fast pass at step 0.05 is good to ~1e-4
    # (order 4; measured worst 1.1e-4 on R = 10 rows), refined cells to ~1e-6
    full = ~ref_stop & (ds["energy"].values < 2.05)
    assert np.max(np.abs(ds["energy"].values[full] - ref_e[full])) < 1e-3
    osc = ds["state"].values == 0
    assert np.allclose(ds["amplitude"].values[osc], np.arcsin(np.sqrt(2 * ref_e[osc] / 3)),
                       atol=1e-3)
    assert np.all(np.isnan(ds["amplitude"].values[~osc]))


def test_attrs_record_everything(small_map):
    ds = small_map[0]
    for key in ("ratio", "omega0", "law", "criterion", "step", "margin", "ref_rtol",
                "ref_atol", "tetherdyn_version", "created", "rechecked", "changed",
                "refined", "fast_integrator", "reference_integrator"):
        assert key in ds.attrs, key
    assert ds.attrs["ratio"] == 10.0 and ds.attrs["criterion"] == "energy"
    assert list(ds["state"].attrs["flag_values"]) == [0, 1, 2]
    assert ds["state"].attrs["flag_meanings"].split() == [
        "oscillating", "spinning_prograde", "spinning_retrograde"]


def test_lower_equilibrium_cells_oscillate():
    # a start at the lower equilibrium stays there (notes section 5)
    c = np.array([0.1, 0.3, 0.6])
    for ci in c:
        x = 0.5 * math.asin(4 * ci / 3)
        ds = td.retrieval_map([x], [ci], 10.0)
        assert int(ds["state"][0, 0]) == 0
        assert float(ds["amplitude"][0, 0]) == pytest.approx(x, abs=1e-4)


def test_uniform_law_against_reference():
    th = np.linspace(-1.2, 1.2, 9)
    c = np.array([0.15, 0.4, 0.7])
    ds = td.retrieval_map(th, c, 5.0, law="uniform")
    ref_e, ref_s, _ = reference_states(c, th, 5.0, law="uniform")
    ok = np.abs(ref_e - 1.5) > 1e-9
    assert np.array_equal(ds["state"].values[ok], ref_s[ok])


def test_sign_change_criterion_agrees_with_energy_away_from_separatrix():
    th = np.linspace(-math.pi / 2, math.pi / 2, 41)
    c = np.linspace(0.05, 0.75, 15)
    e = td.retrieval_map(th, c, 5.0)
    s = td.retrieval_map(th, c, 5.0, criterion="sign-change", hold=60.0)
    away = np.abs(e["energy"].values - 1.5) > 0.02
    assert away.sum() > 500
    assert np.array_equal(e["state"].values[away], s["state"].values[away])
    assert s.attrs["criterion"] == "sign-change" and s.attrs["hold"] == 60.0


def test_nonzero_omega0_and_deployment():
    th = np.linspace(-1.0, 1.0, 5)
    ds = td.retrieval_map(th, [0.2, 0.5], 10.0, omega0=0.3)
    for i, c in enumerate([0.2, 0.5]):
        for j, t in enumerate(th):
            e, s, _ = reference_energy(c, 10.0, t, 0.3)
            if abs(e - 1.5) > 1e-9:
                assert ds["state"].values[i, j] == s
    dep = td.retrieval_map(th, [-0.3], 0.2)  # deployment: c~ < 0, R < 1
    for j, t in enumerate(th):
        e, s, _ = reference_energy(-0.3, 0.2, t)
        assert dep["state"].values[0, j] == s


def test_threads_and_chunks_do_not_change_results():
    th = np.linspace(-1.5, 1.5, 50)
    c = np.linspace(0.05, 0.7, 11)
    a = td.retrieval_map(th, c, 10.0, workers=1, chunks=(11, 50))
    b = td.retrieval_map(th, c, 10.0, workers=2, chunks=(3, 7))
    for k in VARIABLES:
        np.testing.assert_array_equal(a[k].values, b[k].values)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(theta0=[], c=[0.1], ratio=10.0), "theta0 must not be empty"),
        (dict(theta0=[0.1], c=[0.0, 0.1], ratio=10.0), "c~ = 0|must not contain 0"),
        (dict(theta0=[0.1], c=[-0.1, 0.1], ratio=10.0), "sign"),
        (dict(theta0=[np.nan], c=[0.1], ratio=10.0), "finite"),
        (dict(theta0=[0.1], c=[0.1], ratio=-1.0), "ratio"),
        (dict(theta0=[0.1], c=[0.1], ratio=1.0), "ratio"),
        (dict(theta0=[0.1], c=[0.1], ratio=10.0, criterion="vibes"), "criterion"),
        (dict(theta0=[0.1], c=[0.1], ratio=10.0, law="cubic"), "law"),
        (dict(theta0=[0.1], c=[0.1], ratio=10.0, step=2.0), "step"),
    ],
)
def test_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        td.retrieval_map(**kwargs)


def test_grid_too_big_for_memory():
    with pytest.raises(ValueError, match="zarr"):
        make_spec(np.zeros(10), np.full(10, 0.1), 10.0, max_cells=50)


def test_boundaries_refined_against_reference():
    from tetherdyn.maps.boundary import boundaries

    th = np.linspace(-math.pi / 2, math.pi / 2, 60)
    ds = td.retrieval_map(th, [0.2, 0.45], 10.0)
    table = boundaries(ds, tol=1e-10)
    assert len(table) >= 2
    assert set(table.columns) >= {"c", "theta0_boundary", "state_below", "state_above"}
    assert (table["bracket"] <= 1e-10).all()
    for row in table.itertuples():
        # scipy's DOP853 puts the two sides of each boundary, 1e-9 rad (10 tol) away, in the
        # table's classes. (Not 1e-7: near the saddle other crossings can lie that close.)
        below = reference_energy(row.c, 10.0, row.theta0_boundary - 1e-9)[1]
        above = reference_energy(row.c, 10.0, row.theta0_boundary + 1e-9)[1]
        assert (below, above) == (row.state_below, row.state_above)


def test_tumbled_against_reference_events():
    """``tumbled`` (|theta| passed pi/2 during the reel-in) against scipy's event location,
    leaving out grazing cells whose largest |theta| is within 1e-3 of pi/2 (the fast pass
    looks at step points 0.05 apart)."""
    from scipy.integrate import solve_ivp

    th = np.linspace(-1.5, 1.5, 13)
    n = th.size
    c = np.array([0.1, 0.3, 0.6])
    ds = td.retrieval_map(th, c, 10.0)
    checked = 0
    for i, ci in enumerate(c):
        tau_r = math.log(10.0) / ci

        def f(t, y, ci=ci):  # a row's cells stacked: [theta of each, theta' of each]
            return np.concatenate([y[n:], 2 * ci * (1 + y[n:]) - 1.5 * np.sin(2 * y[:n])])

        # one solve a row (its cells share tau_r); scipy's error norm is the RMS over the
        # components, so rtol / sqrt(n) keeps each cell within the per-cell rtol 1e-11
        sol = solve_ivp(f, (0, tau_r), np.concatenate([th, np.zeros(n)]), method="DOP853",
                        rtol=1e-11 / math.sqrt(n), atol=1e-12 / math.sqrt(n),
                        dense_output=True)
        peaks = np.max(np.abs(sol.sol(np.linspace(0, tau_r, 20001))[:n]), axis=1)
        for j, (t0, peak) in enumerate(zip(th, peaks, strict=True)):
            if abs(peak - math.pi / 2) > 1e-3:
                assert bool(ds["tumbled"].values[i, j]) == (peak > math.pi / 2), (ci, t0)
                checked += 1
    assert checked >= 30


def test_polynomial_sine_of_the_fast_kernel():
    from tetherdyn.numerics.primitives import fast_sin as _sin

    x = np.concatenate([np.linspace(-50, 50, 20001), [0.0, 1e-300, math.pi, -math.pi / 2]])
    err = max(abs(_sin(float(v)) - math.sin(float(v))) for v in x)
    assert err < 2e-15


def test_public_boundaries_is_the_function_whatever_was_imported_first():
    import tetherdyn.maps.boundary  # noqa: F401  (the submodule must not shadow the function)

    assert callable(td.boundaries) and td.boundaries.__name__ == "boundaries"
