"""The boundaries CSV of ``tetherdyn map --boundaries`` (issue 12): a commented header with
the unit of every column, state names instead of codes, read back with pandas; each named
state checked against scipy's DOP853 on the test's own right-hand side."""

import math

import numpy as np
import pandas as pd
import pytest
from conftest import invoke_cli
from scipy.integrate import solve_ivp

#: Reference tolerances: E at the end of these short reel-ins to ~1e-12.
REF_RTOL, REF_ATOL = 1e-13, 1e-14
#: A small map: R = 2, 3 rates x 25 angles (a few class changes per row, ~1 s).
RATIO, C_RANGE, C_POINTS, TH_POINTS = 2.0, ("0.3", "0.6"), 3, 25
TOL = 1e-10
NAMES = {0: "oscillating", 1: "spinning_prograde", 2: "spinning_retrograde"}


def state_of(theta0, c, ratio):
    """The state after an exponential reel-in (notes section 2: x1' = x2, x2' = 2 c~ (1 +
    x2) - (3/2) sin 2 x1), by E = x2^2 / 2 + (3/2) sin^2 x1 against 3/2, then theta'."""
    def f(t, y):
        return [y[1], 2.0 * c * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]

    sol = solve_ivp(f, (0.0, math.log(ratio) / c), [theta0, 0.0], method="DOP853",
                    rtol=REF_RTOL, atol=REF_ATOL)
    x1, x2 = sol.y[:, -1]
    e = 0.5 * x2 * x2 + 1.5 * math.sin(x1) ** 2
    return NAMES[0 if e < 1.5 else (1 if x2 > 0 else 2)]


@pytest.fixture(scope="module")
def csv(tmp_path_factory):
    d = tmp_path_factory.mktemp("bcsv")
    invoke_cli("map", "--ratio", RATIO, "--c-range", *C_RANGE, "--c-points", C_POINTS,
               "--theta0-points", TH_POINTS, "--quiet", "--out", d / "m.nc",
               "--boundaries", d / "b.csv", "--tol", TOL, check_rc=0)
    return d / "b.csv"


def test_header_names_every_column_with_its_unit(csv):
    text = csv.read_text()
    header = [line for line in text.splitlines() if line.startswith("#")]
    assert header[0].startswith("# tetherdyn") and "class boundaries" in header[0]
    units = dict(line[2:].split(": ", 1) for line in header if ": " in line[2:]
                 and line[2:].split(": ", 1)[0] in {"c", "theta0_boundary", "bracket", "error"})
    assert units["theta0_boundary"].startswith("rad") and units["error"].startswith("rad")
    assert units["c"].startswith("1")
    assert any("oscillating (0)" in line for line in header)
    assert any(line.startswith("# map: ratio=2.0") and "law=exponential" in line
               for line in header)


def test_pandas_reads_named_states_that_the_reference_confirms(csv):
    table = pd.read_csv(csv, comment="#")
    assert list(table.columns) == ["c", "theta0_boundary", "state_below", "state_above",
                                   "bracket", "error", "method"]
    assert len(table) >= 3
    assert set(table["state_below"]) | set(table["state_above"]) <= set(NAMES.values())
    assert table["theta0_boundary"].dtype == np.float64 and (table["error"] <= TOL).all()
    for row in table.itertuples():
        # 2 tol either side of the boundary (tol is the claimed accuracy)
        assert state_of(row.theta0_boundary - 2 * TOL, row.c, RATIO) == row.state_below, row
        assert state_of(row.theta0_boundary + 2 * TOL, row.c, RATIO) == row.state_above, row


def test_the_csv_module_reads_it_too(csv):
    import csv as csvmod

    with open(csv, newline="") as fh:
        rows = list(csvmod.DictReader(line for line in fh if not line.startswith("#")))
    assert rows and all(r["state_below"] in NAMES.values() for r in rows)
    # the two parsers agree exactly: the numbers are written to round-trip
    table = pd.read_csv(csv, comment="#")
    assert [float(r["theta0_boundary"]) for r in rows] == table["theta0_boundary"].tolist()
