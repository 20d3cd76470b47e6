"""Controlled maps (issue 25) cell for cell against an independent SciPy integration written
here from the issue's equations (not from the package), on starts chosen next to the
oscillating/spinning boundary, and the lock-step passes' cases that a per-cell pass does not
meet: cells that finish at different times, a rate law's stop inside a step, a tension that
meets its floor, a pass over a single cell.

Tolerances: SciPy's DOP853 at rtol 1e-12, atol 1e-14 is good to ~1e-9 in the end energy
over these runs (halving its tolerances moves it by less). A map's energies are its
lock-step passes': the first (rtol 1e-6) was within 8.1e-5 of the tight flight on the
audit's grids (``benchmarks/control_speed.py --audit``) wherever the tension stayed inside
its limits; where it met one it erred up to 2.1e-2 (Rupp a = 40, b = 5, a slack tether), so
such cells are flown again within 0.25 of 3/2, as are all cells within 2e-2: the second
pass (rtol 1e-9) was within 1e-5, or the tight one decides. So a map's energy is held to
MAP_ENERGY_TOL = 1e-3, to NEAR_TOL = 1e-4 within 2e-2 of 3/2, and to LIMIT_TOL = 1e-2 where
the tension met its floor; verdicts must match exactly wherever the reference is further
than 1e-6 from 3/2 (every cell here is, the test checks it).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tetherdyn.core.control import CONTROLLERS
from tetherdyn.maps.control import control_map
from tetherdyn.numerics.control import CELL_FIELDS, F_E, FAST_RTOL, N_FIELDS, lockstep_cells
from tetherdyn.numerics.primitives import LAW_EXPONENTIAL, law_params

# Every check here flies the controlled map's lock-step kernels, whose cold compile
# takes ~12 s of a core: the slow set (CI runs it), to keep the default suite within 90 s.
pytestmark = pytest.mark.slow

REF = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-14}
#: Agreement of a map's energies with the reference (module docstring).
MAP_ENERGY_TOL = 1e-3
#: ... within NEAR_BAND of 3/2, where the map's second or tight pass decides.
NEAR_TOL, NEAR_BAND = 1e-4, 2e-2
#: ... where the tension met a limit (2.1e-2 at worst, with stiff gains; ~1e-3 here).
LIMIT_TOL = 1e-2
#: No reference cell may lie closer than this to 3/2 (its verdict would be the integrator's).
SEPARATRIX_GAP = 1e-6
HOLD = 2.0 * math.pi


def energy(th: float, om: float) -> float:
    return 0.5 * om * om + 1.5 * math.sin(th) ** 2


def verdict(th: float, om: float) -> int:
    e = energy(th, om)
    return 0 if e < 1.5 else (1 if om > 0.0 else 2)


def ref_rate(th0: float, c: float, k: float, ratio: float, ramp: float = 0.0
             ) -> tuple[float, float, float]:
    """Rate damping, ln L' = s (-c + k theta'), s the stop ramp's cosine fraction over D from
    ln L = -ln R + c D / 2; an abrupt stop at ln L = -ln R. Returns theta, theta', tau at the
    end of the reel-in."""
    lam1 = -math.log(ratio) + 0.5 * c * ramp

    def f(t, y, t1):
        s = 1.0 if t1 is None else 0.5 * (1.0 + math.cos(math.pi * min(1.0, (t - t1) / ramp)))
        r = s * (-c + k * y[1])
        return [y[1], -2.0 * r * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0]), r]

    def stop(t, y, t1):
        return y[2] - lam1
    stop.terminal, stop.direction = True, -1
    s1 = solve_ivp(f, (0.0, 500.0), [th0, 0.0, 0.0], args=(None,), events=stop, **REF)
    y, t = s1.y[:, -1], s1.t[-1]
    if ramp > 0.0:
        s2 = solve_ivp(f, (t, t + ramp), y, args=(t,), **REF)
        y, t = s2.y[:, -1], s2.t[-1]
    return float(y[0]), float(y[1]), float(t)


def ref_tension(th0: float, c: float, a: float, b: float, t_min: float, ratio: float,
                hold: float = HOLD, g: float = 0.0) -> tuple[float, float, bool]:
    """Rupp (g = 0) / Kissel: T = max(t_min, a (L - Lc) + b L' + 3 Lc + g theta'), Lc =
    e^(-c tau) to ln(R)/c, then 1/R for ``hold``. Returns theta, theta' at the end and
    whether the floor was met."""
    tau_r = math.log(ratio) / c
    floor = {"met": False}

    def f(t, y, held):
        lc = 1.0 / ratio if held else math.exp(-c * t)
        tension = max(t_min, a * (y[2] - lc) + b * y[3] + 3.0 * lc + g * y[1])
        floor["met"] |= tension == t_min
        return [y[1], -2.0 * (y[3] / y[2]) * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0]), y[3],
                y[2] * ((y[1] + 1.0) ** 2 - 1.0 + 3.0 * math.cos(y[0]) ** 2) - tension]

    s1 = solve_ivp(f, (0.0, tau_r), [th0, 0.0, 1.0, -c], args=(False,), **REF)
    s2 = solve_ivp(f, (tau_r, tau_r + hold), s1.y[:, -1], args=(True,), **REF)
    return float(s2.y[0, -1]), float(s2.y[1, -1]), floor["met"]


def check_row(ds, i: int, refs: list[tuple[float, float]], floor_met: list[bool] | None = None
              ) -> int:
    """Row i of a map against the references' end states (and whether each met the
    tension's floor); returns the cells near 3/2."""
    near = 0
    for j, (th, om) in enumerate(refs):
        e = energy(th, om)
        assert abs(e - 1.5) > SEPARATRIX_GAP
        assert int(ds["state"][i, j]) == verdict(th, om), (i, j, e)
        got = float(ds["energy_end"][i, j])
        if math.isnan(float(ds["tau_reel"][i, j])):  # a rate-law cell retired early
            assert 2.0 < got <= e + MAP_ENERGY_TOL
        elif abs(e - 1.5) < NEAR_BAND:
            near += 1
            assert got == pytest.approx(e, abs=NEAR_TOL), (i, j)
        else:
            tol = LIMIT_TOL if floor_met is not None and floor_met[j] else MAP_ENERGY_TOL
            assert got == pytest.approx(e, abs=tol), (i, j)
    return near


# starts on both sides of 0 and next to the boundary (found on a 311-start scan of each row:
# the pairs straddle a continuous crossing of E = 3/2)
RATE_STARTS = [-1.2, -0.8, -0.79, -0.3, 0.4, 1.3, 1.31, 1.45]


def test_rate_damping_map_agrees_cell_for_cell_near_the_boundary():
    ds = control_map(RATE_STARTS, [0.6], 10.0, "rate-damping", {"k": 0.6})
    refs = [ref_rate(t0, 0.6, 0.6, 10.0)[:2] for t0 in RATE_STARTS]
    assert check_row(ds, 0, refs) >= 3  # the grid does reach the boundary
    states = ds["state"].values[0]
    assert (states == 0).any() and (states != 0).any()


def test_rate_damping_map_with_a_stop_ramp_agrees_near_the_boundary():
    starts = [-1.2, -1.19, -0.6, 0.5, 1.39, 1.4]
    ds = control_map(starts, [0.45], 10.0, "rate-damping", {"k": 0.4}, stop_ramp=1.5)
    refs = [ref_rate(t0, 0.45, 0.4, 10.0, 1.5)[:2] for t0 in starts]
    assert check_row(ds, 0, refs) >= 2
    tau = ds["tau_reel"].values[0]
    for j, t0 in enumerate(starts):
        if not math.isnan(tau[j]):
            assert tau[j] == pytest.approx(ref_rate(t0, 0.45, 0.4, 10.0, 1.5)[2], abs=1e-6)


RUPP_FLOOR = {"a": 6.0, "b": 2.0, "t_min": 2.0}


def test_rupp_map_with_its_floor_active_agrees_cell_for_cell_near_the_boundary():
    rows = {0.3: [-1.14, -1.13, -0.5, 0.17, 0.18, 0.9],
            0.6: [-0.34, -0.33, -0.9, 0.16, 0.17, 1.2]}
    near = 0
    for c, starts in rows.items():
        ds = control_map(starts, [c], 10.0, "rupp", RUPP_FLOOR)
        refs = [ref_tension(t0, c, 6.0, 2.0, 2.0, 10.0) for t0 in starts]
        assert any(r[2] for r in refs)  # the floor is met
        near += check_row(ds, 0, [r[:2] for r in refs], [r[2] for r in refs])
        assert (ds["tension_min"].values[0] >= 2.0 - 1e-12).all()
    assert near >= 2


def test_lockstep_cells_that_finish_apart_match_their_single_flights():
    """A row whose cells stop (rate law) or spin at very different times: each cell of the
    lock-step pass against SciPy, and against the same pass over that cell alone (the
    sweep's compaction must not mix cells up)."""
    ctl = CONTROLLERS["rate-damping"]
    gp = ctl.params({"k": 0.6})
    th = np.array([1.45, -0.3, 0.9, -1.3, 0.05, 1.2])
    lawp = law_params(LAW_EXPONENTIAL, 0.3, 10.0)
    out, ok = np.empty((th.size, N_FIELDS)), np.empty(th.size, np.bool_)
    lockstep_cells(True, th, 0.0, gp, LAW_EXPONENTIAL, lawp, 10.0, 0.0, FAST_RTOL, out, ok)
    assert ok.all()
    early = out[:, CELL_FIELDS.index("early")] == 1.0
    for j, t0 in enumerate(th):
        th_e, om_e, tau = ref_rate(float(t0), 0.3, 0.6, 10.0)
        e = energy(th_e, om_e)
        if early[j]:
            assert 2.0 < out[j, F_E] <= e + MAP_ENERGY_TOL
        else:
            assert out[j, F_E] == pytest.approx(e, abs=MAP_ENERGY_TOL)
            assert out[j, CELL_FIELDS.index("tau_reel")] == pytest.approx(tau, abs=1e-6)
    tension = CONTROLLERS["rupp"]
    gpt = tension.params(RUPP_FLOOR)
    th = np.array([-1.14, 0.17, 0.9, -0.5])
    out, ok = np.empty((th.size, N_FIELDS)), np.empty(th.size, np.bool_)
    lockstep_cells(False, th, 0.0, gpt, LAW_EXPONENTIAL, lawp, 10.0, HOLD, FAST_RTOL, out, ok)
    for j, t0 in enumerate(th):  # the floor is met: ~5e-4 at this tolerance
        th_e, om_e, _ = ref_tension(float(t0), 0.3, 6.0, 2.0, 2.0, 10.0)
        assert out[j, F_E] == pytest.approx(energy(th_e, om_e), abs=MAP_ENERGY_TOL)
        one, ok1 = np.empty((1, N_FIELDS)), np.empty(1, np.bool_)
        lockstep_cells(False, th[j:j + 1], 0.0, gpt, LAW_EXPONENTIAL, lawp, 10.0, HOLD,
                       FAST_RTOL, one, ok1)
        assert one[0, F_E] == pytest.approx(out[j, F_E], abs=1e-12)  # per-cell steps


def test_the_lockstep_kernels_refuse_a_law_their_controller_cannot_fly():
    """The map's kernels check (controller, law) on entry as the single flight does
    (tests/numerics/test_law_codes.py): the rate law flies the exponential law only."""
    from tetherdyn.numerics.control import control_rows
    from tetherdyn.numerics.primitives import LAW_HOLD, LAW_UNIFORM

    gp = CONTROLLERS["rate-damping"].params({"k": 0.6})
    lawp = law_params(LAW_EXPONENTIAL, 0.3, 10.0)
    th = np.array([0.1, 0.2])
    out, ok = np.empty((th.size, N_FIELDS)), np.empty(th.size, np.bool_)
    with pytest.raises(ValueError, match="exponential law only"):
        lockstep_cells(True, th, 0.0, gp, LAW_UNIFORM, lawp, 10.0, 0.0, FAST_RTOL, out, ok)
    with pytest.raises(ValueError, match="unknown length-law code"):
        lockstep_cells(False, th, 0.0, gp, LAW_HOLD, lawp, 10.0, 0.0, FAST_RTOL, out, ok)
    rows = np.empty((1, th.size, N_FIELDS))
    with pytest.raises(ValueError, match="exponential law only"):
        control_rows(th, 0.0, 2, gp, LAW_UNIFORM, lawp[None, :], 10.0, 0.0, rows)
    with pytest.raises(ValueError, match="unknown controller code"):
        control_rows(th, 0.0, 9, gp, LAW_EXPONENTIAL, lawp[None, :], 10.0, 0.0, rows)
    control_rows(th, 0.0, 2, gp, LAW_EXPONENTIAL, lawp[None, :], 10.0, 0.0, rows)
    assert (rows[0, :, CELL_FIELDS.index("state")] == 0.0).all()  # small starts oscillate


def test_the_single_flight_kernels_refuse_a_law_their_controller_cannot_fly():
    """A tension law's command is any length law; the rate-damping law feeds back on the
    exponential law's rate and reads no other law's parameters, so any other code (it once
    flew as the exponential: the uniform law's reel-in gave the exponential's) is refused,
    as is an unknown controller code (the map's lock-step kernels: the test above)."""
    from tetherdyn.core.control import CONTROL_RATE_DAMPING, CONTROL_RUPP
    from tetherdyn.numerics import control, primitives

    UNKNOWN, R = 7, 10.0

    gp = np.array([4.0, 1.0, 0.0, math.inf, 0.0])
    res = np.zeros(len(control.CELL_FIELDS))
    lp = law_params(LAW_EXPONENTIAL, 0.2, R)

    def cell(code, law):
        control.control_cell(0.1, 0.0, code, gp, law, lp, R, 0.0, 1e-10, res,
                             np.empty((0, 6)))

    def samples(code, law):
        control.sample_cells(np.array([0.1]), np.zeros(1), code, gp[None, :], law,
                             lp[None, :], np.array([R]), 0.0, 1e-10, res[None, :])

    for fly in (cell, samples):
        for code, law, message in [
                (CONTROL_RATE_DAMPING, primitives.LAW_UNIFORM, "exponential law only"),
                (CONTROL_RATE_DAMPING, UNKNOWN, "exponential law only"),
                (CONTROL_RUPP, UNKNOWN, "unknown length-law code"),
                (CONTROL_RUPP, primitives.LAW_HOLD, "unknown length-law code"),
                (9, primitives.LAW_EXPONENTIAL, "unknown controller code")]:
            with pytest.raises(ValueError, match=message):
                fly(code, law)
        res[:] = np.nan
        fly(CONTROL_RUPP, primitives.LAW_UNIFORM)  # a tension law commands any length law
        assert int(res[control.CELL_FIELDS.index("state")]) == 0  # 0.1 rad librates


def test_a_sliver_of_a_phases_last_step_does_not_shrink_the_next_phase():
    """A phase's last step cut to a sliver to land on its end must not become the next
    phase's first step (below the least step the held phase would fail at once), as in the
    planar and 3-D loops (tests/numerics/test_law_codes.py)."""
    from tetherdyn.numerics import control as ctl
    from tetherdyn.numerics.primitives import length, log_rate

    gp = CONTROLLERS["rupp"].params({"a": 4.0, "b": 1.0})
    lawp = law_params(LAW_EXPONENTIAL, 0.3, 10.0)
    t_c = math.log(10.0) / 0.3
    t0 = t_c - 1.0
    w, res, ser = np.zeros((ctl.N_WORK, 4)), np.zeros(N_FIELDS), np.empty((0, 6))
    ctl._start(res)
    y = w[2 * ctl.N_STAGES + 10]
    y[0], y[1], y[2] = 0.1, 0.0, 1.0
    y[3] = log_rate(LAW_EXPONENTIAL, lawp, 0.0) * length(LAW_EXPONENTIAL, lawp, 0.0)
    h0 = float(np.nextafter(t_c, 0.0)) - t0  # lands an ulp short of t_c: a sliver follows
    t1, h1 = ctl._fly(ctl.PH_TENSION, gp, LAW_EXPONENTIAL, lawp, 0.0, 0.0, t0, t_c, y, 0.0,
                      1e-3, ctl.MODE_RUN, h0, res, ser, w)
    assert t1 == t_c and h1 > 0.1  # the step the sliver was cut from, not its growth
    t2, _ = ctl._fly(ctl.PH_TENSION_HELD, gp, LAW_EXPONENTIAL, lawp, 0.1, 0.0, t1, t1 + 1.0,
                     y, 0.0, 1e-3, ctl.MODE_RUN, h1, res, ser, w)
    assert t2 == t1 + 1.0 and res[ctl.F_FINISHED] == 1.0


def test_control_samples_fly_a_registered_law():
    """A shaped law's parameters are longer than a built-in's: the samples' table holds
    them (it was four wide), and each sample is its single flight."""
    import tetherdyn as td
    from tetherdyn.maps.control import control_cells, control_samples

    def shape(s):
        e = np.exp(-2.0 * s) / -np.expm1(-2.0)
        return 1.0 / -np.expm1(-2.0) - e, 2.0 * e, -4.0 * e

    with td.register_law("ctl-fast-start", shape):
        r = control_samples([0.1, -0.4], [0.0, 0.0], [0.3, 0.3], [10.0, 10.0], "rupp",
                            [{"a": 4.0}, {"a": 4.0}], law="ctl-fast-start")
        one = control_cells([0.1, -0.4], 0.3, 10.0, "rupp", {"a": 4.0}, law="ctl-fast-start")
    for key in ("energy_end", "tension_min", "length_end"):
        assert np.array_equal(r[key], one[key]), key


def test_a_slack_tether_under_stiff_gains_is_flown_again():
    """Rupp a = 40, b = 5: the tether goes slack (T~ = 0) and the first pass's energy errs
    by 1e-2 or more here (its error estimate loses its meaning at the kink); the map's must
    be the second pass's."""
    c, t0 = 0.05, 0.93
    th_e, om_e, met = ref_tension(t0, c, 40.0, 5.0, 0.0, 10.0)
    assert met
    e = energy(th_e, om_e)
    assert abs(e - 1.5) < 0.25  # within the band of a cell that met a limit
    ds = control_map([t0], [c], 10.0, "rupp", {"a": 40.0, "b": 5.0})
    assert float(ds["energy_end"][0, 0]) == pytest.approx(e, abs=NEAR_TOL)
    assert int(ds["state"][0, 0]) == verdict(th_e, om_e)


@pytest.mark.slow
@pytest.mark.parametrize(("control", "gains", "ramp"), [
    ("rate-damping", {"k": 0.6}, 0.0),
    ("rate-damping", {"k": -0.3}, 0.0),
    ("rupp", RUPP_FLOOR, 0.0),
    ("rupp", {"a": 4.0, "b": 1.0}, 0.0),
])
def test_a_12_x_12_map_agrees_with_scipy_everywhere(control, gains, ramp):
    th = np.linspace(-1.5, 1.5, 12)
    cs = np.linspace(0.1, 0.7, 12)
    ds = control_map(th, cs, 10.0, control, gains, stop_ramp=ramp)
    full = CONTROLLERS[control].check(gains)
    for i, c in enumerate(cs):
        if control == "rate-damping":
            refs = [ref_rate(float(t0), float(c), full["k"], 10.0, ramp)[:2] for t0 in th]
            check_row(ds, i, refs)
        else:
            refs = [ref_tension(float(t0), float(c), full["a"], full["b"], full["t_min"], 10.0)
                    for t0 in th]
            check_row(ds, i, [r[:2] for r in refs], [r[2] for r in refs])
