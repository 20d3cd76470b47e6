"""Long checks (``-m slow``, run by CI after the default suite when time allows)."""

import math

import numpy as np
import pytest
from reference import reference_energy

import tetherdyn as td

pytestmark = pytest.mark.slow


def test_full_range_map_against_scipy_on_boundary_and_random_cells():
    """R = 10 over the note's whole square: every class decided by the engine matches
    scipy's DOP853 (rtol 1e-12) on 1200 cells next to class boundaries and 300 at random,
    except cells within 1e-9 of the separatrix."""
    th = np.linspace(-math.pi / 2, math.pi / 2, 200)
    c = np.linspace(0.75 / 200, 0.75, 200)
    ds = td.retrieval_map(th, c, 10.0)
    state = ds["state"].values
    near = np.zeros(state.shape, bool)
    d = state[:, 1:] != state[:, :-1]
    near[:, 1:] |= d
    near[:, :-1] |= d
    rng = np.random.default_rng(11)
    cand = np.argwhere(near)
    picks = [tuple(x) for x in cand[rng.choice(len(cand), size=min(1200, len(cand)),
                                                replace=False)]]
    picks += [(int(rng.integers(200)), int(rng.integers(200))) for _ in range(300)]
    wrong = []
    for i, j in picks:
        e, s, _ = reference_energy(float(c[i]), 10.0, float(th[j]))
        if abs(e - 1.5) > 1e-9 and s != state[i, j]:
            wrong.append((c[i], th[j], e))
    assert wrong == []
