"""Equilibria and linear stability against independent references.

References: the right-hand side of model notes section 2 written here (not the package's),
its roots found numerically (brentq), its central-difference Jacobian and numpy's eigenvalue
solver, closed forms of the determinant and discriminant (notes section 3), and the
trace-determinant classification of planar linear systems (e.g. Strogatz, Nonlinear Dynamics
and Chaos, 5.2).
"""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import brentq

import tetherdyn as td
from tetherdyn.core.equilibria import EXISTENCE_LIMIT, FOCUS_NODE_C


def own_rhs(x1: float, x2: float, c: float) -> np.ndarray:
    """Notes section 2 during the reel-in: x1' = x2, x2' = 2 c~ (1 + x2) - (3/2) sin 2 x1."""
    return np.array([x2, 2.0 * c * (1.0 + x2) - 1.5 * math.sin(2.0 * x1)])


def closed_form(c: float) -> tuple[float, float]:
    """3 cos 2 x1 on the lower and upper branch: sin 2 x1 = 4c/3 gives cos 2 x1 =
    +sqrt(1 - (4c/3)^2) on the lower branch (|2 x1| < pi/2) and minus that on the upper."""
    root = math.sqrt(max(0.0, 9.0 - 16.0 * c * c))
    return root, -root


def numerical_zeros(c: float) -> list[float]:
    """Zeros of x2' on x2 = 0 over [-pi/2, pi/2], by bracketing on a fine grid."""
    f = lambda x: float(own_rhs(x, 0.0, c)[1])  # noqa: E731
    grid = np.linspace(-math.pi / 2 - 1e-3, math.pi / 2 + 1e-3, 20001)
    vals = np.array([f(x) for x in grid])
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:], strict=True):
        if fa == 0.0:
            roots.append(a)
        elif fa * fb < 0:
            roots.append(brentq(f, a, b, xtol=1e-15))
    # x1 = -pi/2 and +pi/2 are one configuration: keep (-pi/2, pi/2]
    return [x for x in roots if -math.pi / 2 + 1e-9 < x <= math.pi / 2 + 1e-9]


@pytest.mark.parametrize("c", [-0.7, -0.4, -0.05, 0.0, 0.05, 0.3, 0.6, 0.74])
def test_closed_form_matches_numerical_zeros(c):
    eqs = td.equilibria(c)
    found = numerical_zeros(c)
    assert sorted(e.theta for e in eqs) == pytest.approx(sorted(found), abs=1e-12)
    for e in eqs:
        x1p, x2p = td.rhs(e.theta, 0.0, -c)
        assert abs(x1p) == 0 and abs(x2p) < 1e-14


def fd_jacobian(theta: float, c: float, h: float = 1e-6) -> np.ndarray:
    J = np.zeros((2, 2))
    for j, d in enumerate(np.eye(2) * h):
        fp = own_rhs(theta + d[0], d[1], c)
        fm = own_rhs(theta - d[0], -d[1], c)
        J[:, j] = (fp - fm) / (2 * h)
    return J


@given(st.floats(min_value=-0.7499, max_value=0.7499, allow_nan=False))
def test_eigenvalues_against_finite_difference_jacobian(c):
    for e, det in zip(td.equilibria(c), closed_form(c), strict=True):
        J = fd_jacobian(e.theta, c)
        assert np.allclose(J, e.jacobian, atol=1e-8)  # central differences: O(h^2) ~ 1e-12
        ref = np.sort_complex(np.linalg.eigvals(J))
        got = np.sort_complex(e.eigenvalues)
        assert np.allclose(ref, got, atol=1e-6)  # eig of a perturbed matrix: sqrt(1e-8) near a
        # double root, well below 1e-6 elsewhere
        assert e.trace == pytest.approx(np.trace(J), abs=1e-8)
        assert e.determinant == pytest.approx(np.linalg.det(J), abs=1e-8)
        # closed forms: asin near 4c/3 = 1 loses ~eps / sqrt(1 - (4c/3)^2) ~ 1e-14
        assert e.determinant == pytest.approx(det, abs=1e-12)
        assert e.discriminant == pytest.approx(c * c - det, abs=1e-12)


@given(st.floats(min_value=-0.7499, max_value=0.7499, allow_nan=False).filter(lambda c: c != 0))
def test_type_from_trace_and_determinant(c):
    lower, upper = td.equilibria(c)
    det_lower, det_upper = closed_form(c)
    # Lower: det = 3 cos 2x1 > 0, trace 2c: unstable for reel-in, stable for deployment;
    # focus when the eigenvalues are complex (c^2 < det).
    kind = "focus" if c * c < det_lower else "node"
    assert lower.type == ("unstable " if c > 0 else "stable ") + kind
    assert lower.label == "spiral"
    # Upper: det < 0 for every c: a saddle (the note calls it a node)
    assert det_upper < 0 and upper.type == "saddle" and upper.label == "nodal"
    ev = np.sort(np.linalg.eigvals(fd_jacobian(upper.theta, c)))
    assert ev[1].real > 0 > ev[0].real and abs(ev[0].imag) == abs(ev[1].imag) == 0
    got = upper.eigenvalues
    assert got[0].real > 0 > got[1].real and abs(got[0].imag) == abs(got[1].imag) == 0


def test_branch_locations():
    c = 0.3
    lower, upper = td.equilibria(c)
    assert 0 < lower.theta < math.pi / 4 < upper.theta < math.pi / 2
    assert math.sin(2 * lower.theta) == pytest.approx(4 * c / 3, abs=1e-15)
    lower_n, upper_n = td.equilibria(-c)
    assert lower_n.theta == pytest.approx(-lower.theta)
    assert upper_n.theta == pytest.approx(-upper.theta)


def test_center_saddle_node_and_none():
    lower, upper = td.equilibria(0.0)
    assert lower.type == "center" and lower.theta == 0.0
    assert upper.type == "saddle" and upper.theta == pytest.approx(math.pi / 2)
    (merged,) = td.equilibria(EXISTENCE_LIMIT)
    assert merged.type == "saddle-node" and merged.theta == pytest.approx(math.pi / 4)
    (merged_n,) = td.equilibria(-EXISTENCE_LIMIT)
    assert merged_n.theta == pytest.approx(-math.pi / 4)
    assert td.equilibria(0.7500001) == [] and td.equilibria(-2.0) == []


def test_focus_node_transition():
    # c^4 + 16 c^2 - 9 = 0 (model notes section 3)
    assert FOCUS_NODE_C**4 + 16 * FOCUS_NODE_C**2 - 9 == pytest.approx(0, abs=1e-13)
    assert FOCUS_NODE_C == pytest.approx(0.7376, abs=1e-4)
    assert td.equilibria(FOCUS_NODE_C - 1e-6)[0].type == "unstable focus"
    assert td.equilibria(FOCUS_NODE_C + 1e-6)[0].type == "unstable node"


@given(st.floats(-10, 10), st.floats(-10, 10))
def test_classify_invariants(tr, det):
    kind = td.classify(tr, det)
    if det < -1e-12:
        assert kind == "saddle"
    elif det > 1e-12 and abs(tr) > 1e-12:
        assert kind.startswith("stable" if tr < 0 else "unstable")
        disc = tr * tr - 4 * det
        if abs(disc) > 1e-9:  # clear of the degenerate-node tolerance (DEGENERATE_RTOL)
            assert kind.endswith("focus" if disc < 0 else "node")



def test_nullclines():
    x = np.linspace(-1.5, 1.5, 7)
    c = 0.3
    assert np.all(td.theta_nullcline(x) == 0)
    y = td.omega_nullcline(x, c)
    _, x2p = td.rhs(x, y, -c)
    assert np.allclose(x2p, 0, atol=1e-14)
    with pytest.raises(ValueError, match="vertical lines"):
        td.omega_nullcline(x, 0.0)


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_bad_c(bad):
    with pytest.raises(ValueError, match="finite"):
        td.equilibria(bad)


def test_repeated_eigenvalue_boundary_is_a_degenerate_node():
    # the root of c^4 + 16 c^2 - 9 = 0 from numpy's polynomial roots, not from the package
    roots = np.roots([1.0, 0.0, 16.0, 0.0, -9.0])
    c_star = float(max(r.real for r in roots if abs(r.imag) < 1e-12))
    assert c_star == pytest.approx(0.7375661, abs=1e-7)
    # at the root: the discriminant is zero to rounding and the type says so
    lower = td.equilibria(c_star)[0]
    assert abs(lower.discriminant) < 1e-12
    assert lower.type == "unstable degenerate node"
    assert td.equilibria(-c_star)[0].type == "stable degenerate node"
    # one part in 1e9 either side: the discriminant is ~2e-8, far outside the tolerance
    assert td.equilibria(c_star * (1 - 1e-9))[0].type == "unstable focus"
    assert td.equilibria(c_star * (1 + 1e-9))[0].type == "unstable node"
    assert td.equilibria(-c_star * (1 - 1e-9))[0].type == "stable focus"
    assert td.equilibria(-c_star * (1 + 1e-9))[0].type == "stable node"
    # the rounded value sits 4e-9 above the root: a genuine (thin) node
    assert td.equilibria(0.7375661)[0].type == "unstable node"
