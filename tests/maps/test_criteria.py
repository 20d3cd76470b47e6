"""The two verdicts of a single run, the exact energy test and the note's sign-change test,
agree away from the separatrix (model notes section 4): the fast version of
test_simulation's R = 10 check, which runs in the slow suite (its spins reach E ~ 1e4 and
take ~1 s each to hold)."""

import math

import numpy as np

import tetherdyn as td

#: Cells whose final E is within this of 3/2 are left out: there the libration period grows
#: without bound and a finite hold cannot show the sign change.
SEPARATRIX_MARGIN = 0.05
#: R = 2 keeps the spins slow (E up to ~50); a hold of 30 covers four libration periods even
#: at E = 3/2 - 0.05 (period 4 K(k^2) / sqrt 3 ~ 7.1 with k^2 = 2E/3).
RATIO, HOLD = 2.0, 30.0


def test_energy_and_sign_change_verdicts_agree_away_from_separatrix():
    rng = np.random.default_rng(7)
    verdicts = []
    for _ in range(25):
        c = rng.uniform(0.1, 0.75)
        th = rng.uniform(-math.pi / 2, math.pi / 2)
        r = td.simulate(c, RATIO, th, hold=HOLD)
        if abs(r.margin) > SEPARATRIX_MARGIN:
            assert r.state == r.state_sign_change, (c, th, r.energy)
            verdicts.append(r.state)
    assert len(verdicts) >= 15
    assert {"oscillating", "spinning"} <= set(verdicts)  # both verdicts are exercised
