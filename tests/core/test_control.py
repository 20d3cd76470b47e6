"""Closed-loop retrieval (issue 25): the laws' linearisation against their closed-form
polynomials and Routh-Hurwitz, and controlled runs and maps against an independent SciPy
integration written here, from the equations of the issue (not from the package).

Tolerances: the compiled cell at its tight tolerance (rtol 1e-12) and SciPy's DOP853 at
rtol 1e-12 agree to ~1e-9 on end states over these ~10-20 tau runs; 1e-6 is the issue's
figure and leaves three orders of margin. Map cells may differ only where the reference end
energy is within 1e-6 of the separatrix 3/2 (no such cell occurs on these grids). A map's
energies are its lock-step passes' away from 3/2 (rtol 1e-6 for rate damping): measured
within 8.1e-5 of the tight flight over 16 x 16 grids at R = 3, 10, 30
(``benchmarks/control_speed.py --audit``), so MAP_ENERGY_TOL = 1e-3 on the rate-damping
grids here; more maps against SciPy in tests/maps/test_control_map.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tetherdyn.core.control import CONTROLLERS, get_controller, linearise
from tetherdyn.maps.control import control_map
from tetherdyn.numerics.control import CELL_FIELDS, REFERENCE_RTOL, control_cell
from tetherdyn.numerics.primitives import LAW_EXPONENTIAL, law_params

#: Agreement of end states with the SciPy reference (see the module docstring).
STATE_TOL = 1e-6
#: Agreement of a map's (fast-pass) energies with the reference (see the module docstring).
MAP_ENERGY_TOL = 1e-3
#: SciPy's tolerances for the reference.
REF = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-14}


def _energy(th: float, om: float) -> float:
    return 0.5 * om * om + 1.5 * math.sin(th) ** 2


# ------------------------------------------------------------------ linearisation


@pytest.mark.parametrize("a", [-1.0, 0.5, 2.9, 3.1, 4.0, 10.0, 40.0])
@pytest.mark.parametrize("b", [-0.5, -0.01, 0.01, 0.3, 1.0, 5.0])
def test_rupp_eigenvalues_are_the_roots_of_its_polynomial_and_rh_decides(a, b):
    lin = linearise("rupp", {"a": a, "b": b})
    want = np.roots([1.0, b, a + 4.0, 3.0 * b, 3.0 * (a - 3.0)])
    got = lin.eigenvalues
    # each root matched to its nearest eigenvalue (the differenced Jacobian: ~1e-8)
    for z in want:
        assert np.min(np.abs(got - z)) < 1e-6 * max(1.0, abs(z))
    assert lin.polynomial == pytest.approx([1.0, b, a + 4.0, 3 * b, 3 * (a - 3)], abs=1e-6)
    assert lin.stable == (a > 3.0 and b > 0.0)
    assert not lin.saturated and lin.about == "station-keeping"


@pytest.mark.parametrize("c", [0.0, 0.2, 0.5, 0.7, -0.3])
@pytest.mark.parametrize("k", [-0.4, 0.0, 0.19, 0.21, 0.6, 1.5])
def test_rate_damping_is_damped_exactly_when_k_exceeds_c(c, k):
    lin = linearise("rate-damping", {"k": k}, c=c)
    cos2 = math.cos(math.asin(4.0 * c / 3.0))
    want = np.roots([1.0, 2.0 * (k - c), 3.0 * cos2])
    for z in want:
        assert np.min(np.abs(lin.eigenvalues - z)) < 1e-6
    if abs(k - c) > 1e-9:
        assert lin.stable == (k > c)


@pytest.mark.parametrize("g", [-3.0, -1.0, 0.0, 1.9, 2.1, 4.0])
@pytest.mark.parametrize(("a", "b"), [(2.5, 1.0), (3.2, 0.4), (6.0, 2.0), (6.0, -0.2)])
def test_kissel_eigenvalues_are_the_roots_of_its_polynomial_and_rh_decides(a, b, g):
    # derived by hand (module docstring): s^4 + b s^3 + (a + 4 - 2 g) s^2 + 3 b s + 3 (a - 3)
    poly = [1.0, b, a + 4.0 - 2.0 * g, 3.0 * b, 3.0 * (a - 3.0)]
    lin = linearise("kissel", {"a": a, "b": b, "g": g})
    for z in np.roots(poly):
        assert np.min(np.abs(lin.eigenvalues - z)) < 1e-6 * max(1.0, abs(z))
    assert lin.polynomial == pytest.approx(poly, abs=1e-6)
    assert lin.stable == (a > 3.0 and b > 0.0 and g < 2.0)


def test_a_saturated_station_keeping_is_open_loop_and_unstable():
    lin = linearise("saturated", {"a": 4, "b": 1, "t_min": 0.0, "t_max": 2.0})
    assert lin.saturated and not lin.stable
    # T~ fixed: (s^2 - 3)(s^2 + 3) + 4 s^2 = s^4 + 4 s^2 - 9
    assert lin.polynomial == pytest.approx([1, 0, 4, 0, -9], abs=1e-6)


def test_gains_are_checked_with_their_names():
    with pytest.raises(ValueError, match="control must be one of rupp, saturated"):
        get_controller("pid")
    with pytest.raises(ValueError, match="has no gain 'k'; its gains are a, b, t_min"):
        CONTROLLERS["rupp"].check({"k": 1})
    with pytest.raises(ValueError, match="t_min of the rupp law must be >= 0"):
        CONTROLLERS["rupp"].check({"t_min": -1})
    with pytest.raises(ValueError, match="t_max must be > t_min"):
        CONTROLLERS["saturated"].check({"t_min": 2, "t_max": 1})
    with pytest.raises(ValueError, match="finite"):
        CONTROLLERS["rate-damping"].check({"k": math.nan})


# ------------------------------------------------------------------ reference runs


def ref_rate_damping(th0, om0, c, k, ratio, ramp=0.0):
    """Rate-damping, from the issue: ln L' = s (-c + k theta'); stop ramp as documented."""
    lam1 = -math.log(ratio) + 0.5 * c * ramp

    def f(t, y, t1):
        s = 1.0 if t1 is None else 0.5 * (1 + math.cos(math.pi * min(1.0, (t - t1) / ramp)))
        r = s * (-c + k * y[1])
        return [y[1], -2 * r * (1 + y[1]) - 1.5 * math.sin(2 * y[0]), r]

    def stop(t, y, t1):
        return y[2] - lam1
    stop.terminal, stop.direction = True, -1
    s1 = solve_ivp(f, (0, 500), [th0, om0, 0.0], args=(None,), events=stop, **REF)
    y, t = s1.y[:, -1], s1.t[-1]
    if ramp > 0:
        s2 = solve_ivp(f, (t, t + ramp), y, args=(t,), **REF)
        y, t = s2.y[:, -1], s2.t[-1]
    return {"theta_end": y[0], "omega_end": y[1], "tau_reel": t, "length_end": math.exp(y[2])}


def ref_tension(th0, om0, c, a, b, t_min, t_max, ratio, hold, g=0.0):
    """Rupp / saturated / Kissel (+ g theta'), from the issue, exponential command, then the
    command held."""
    tau_r = math.log(ratio) / c
    seen = {"sat": 0}

    def f(t, y, held):
        lc = 1.0 / ratio if held else math.exp(-c * t)
        tension = min(t_max, max(t_min, a * (y[2] - lc) + b * y[3] + 3 * lc + g * y[1]))
        if tension in (t_min, t_max):
            seen["sat"] += 1
        return [y[1], -2 * (y[3] / y[2]) * (1 + y[1]) - 1.5 * math.sin(2 * y[0]), y[3],
                y[2] * ((y[1] + 1) ** 2 - 1 + 3 * math.cos(y[0]) ** 2) - tension]

    s1 = solve_ivp(f, (0, tau_r), [th0, om0, 1.0, -c], args=(False,), **REF)
    length_end = s1.y[2, -1]
    s2 = solve_ivp(f, (tau_r, tau_r + hold), s1.y[:, -1], args=(True,), **REF)
    y = s2.y[:, -1]
    return {"theta_end": y[0], "omega_end": y[1], "tau_reel": tau_r,
            "length_end": length_end, "saturated": seen["sat"] > 0}


def _cell(th0, om0, control, gains, c, ratio, hold, ramp=0.0):
    ctl = CONTROLLERS[control]
    res = np.zeros(len(CELL_FIELDS))
    control_cell(th0, om0, ctl.code, ctl.params(gains), LAW_EXPONENTIAL,
                 law_params(LAW_EXPONENTIAL, c, ratio, ramp), ratio, hold, REFERENCE_RTOL, res,
                 np.empty((0, 6)))
    return dict(zip(CELL_FIELDS, res, strict=True))


# (1.3, abrupt) tumbles and spins on; with a ramp it would collapse the length (k theta'
# drives the reel ever faster: no reel-speed limit in this law), so it is flown abrupt only.
@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
@pytest.mark.parametrize(("th0", "ramp"), [(-1.2, 0.0), (-0.4, 0.0), (0.3, 0.0), (1.3, 0.0),
                                           (-1.2, 1.5), (-0.4, 1.5), (0.3, 1.5), (0.9, 1.5)])
def test_rate_damping_runs_match_scipy(th0, ramp):
    got = _cell(th0, 0.05, "rate-damping", {"k": 0.6}, 0.3, 10.0, 0.0, ramp)
    want = ref_rate_damping(th0, 0.05, 0.3, 0.6, 10.0, ramp)
    for key, value in want.items():
        assert got[key] == pytest.approx(value, abs=STATE_TOL), key
    assert got["energy_end"] == pytest.approx(_energy(want["theta_end"], want["omega_end"]),
                                              abs=STATE_TOL)
    assert got["finished"] == 1.0


@pytest.mark.parametrize("th0", [-1.0, 0.6])
@pytest.mark.parametrize(("control", "gains"), [
    ("rupp", {"a": 4.0, "b": 1.0}),
    ("rupp", {"a": 6.0, "b": 2.0, "t_min": 2.0}),           # the floor is active
    ("saturated", {"a": 4.0, "b": 1.0, "t_min": 0.2, "t_max": 2.0}),
    ("kissel", {"a": 4.0, "b": 1.0, "g": -1.5}),
    ("kissel", {"a": 6.0, "b": 0.5, "g": 1.0, "t_min": 1.0}),  # the floor is active
])
@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_tension_law_runs_match_scipy(th0, control, gains):
    full = CONTROLLERS[control].check(gains)
    want = ref_tension(th0, -0.05, 0.3, full["a"], full["b"], full["t_min"],
                       full.get("t_max", math.inf), 10.0, 2 * math.pi, full.get("g", 0.0))
    got = _cell(th0, -0.05, control, gains, 0.3, 10.0, 2 * math.pi)
    for key in ("theta_end", "omega_end", "tau_reel", "length_end"):
        assert got[key] == pytest.approx(want[key], abs=STATE_TOL), key
    # the saturation time is reported where the reference meets a limit, and only there
    assert (got["tension_saturated"] > 0) == want["saturated"]
    assert got["tension_min"] >= full["t_min"] - 1e-12


@pytest.mark.slow  # the controlled map's lock-step kernels (~12 s of a core to compile cold)
def test_a_controlled_map_agrees_cell_for_cell_with_scipy():
    th = np.linspace(-1.45, 1.45, 9)
    ds = control_map(th, [0.25, 0.45], 10.0, "rate-damping", {"k": 0.4})
    for i, c in enumerate((0.25, 0.45)):
        for j, t0 in enumerate(th):
            ref = ref_rate_damping(t0, 0.0, c, 0.4, 10.0)
            e = _energy(ref["theta_end"], ref["omega_end"])
            state = 0 if e < 1.5 else (1 if ref["omega_end"] > 0 else 2)
            assert abs(e - 1.5) > 1e-6  # no cell on the separatrix here
            assert int(ds["state"][i, j]) == state, (c, t0)
            got = float(ds["energy_end"][i, j])
            if math.isnan(float(ds["tau_reel"][i, j])):  # retired early as certainly spinning
                assert 2.0 < got <= e + MAP_ENERGY_TOL
            else:
                assert got == pytest.approx(e, abs=MAP_ENERGY_TOL)


def _ref_state(ref):
    e = _energy(ref["theta_end"], ref["omega_end"])
    return (0 if e < 1.5 else (1 if ref["omega_end"] > 0 else 2)), e


# (c, theta0, k): two cells whose length dips below 1/R and comes back within one step of
# the fast pass (its old verdict oscillating, SciPy's and the tight flight's spinning), and
# two certain spins (k theta' <= 0, E > 2) the map retires early.
@pytest.mark.slow  # the controlled map's lock-step kernels (~12 s of a core to compile cold)
@pytest.mark.parametrize(("c", "th0", "k"), [(0.7215384615384615, 0.03846153846153855, 0.6),
                                           (0.629, -0.577, 0.6), (0.3, 1.2, -0.3),
                                           (0.3, -0.8, 0.6)])
def test_a_map_finds_a_stop_inside_a_step_and_retires_certain_spins(c, th0, k):
    ref = ref_rate_damping(th0, 0.0, c, k, 10.0)
    state, e = _ref_state(ref)
    ds = control_map([th0], [c], 10.0, "rate-damping", {"k": k})
    assert int(ds["state"][0, 0]) == state
    tau = float(ds["tau_reel"][0, 0])
    if math.isnan(tau):  # retired early: E at the exit is a lower bound, above 2
        assert 2.0 < float(ds["energy_end"][0, 0]) <= e and state != 0
    else:
        assert tau == pytest.approx(ref["tau_reel"], abs=1e-3)
        assert float(ds["energy_end"][0, 0]) == pytest.approx(e, abs=MAP_ENERGY_TOL)


@pytest.mark.slow  # the controlled map's lock-step kernels (~12 s of a core to compile cold)
def test_rate_damping_turns_an_8_percent_map_mostly_oscillating():
    from tetherdyn.maps.api import retrieval_map

    th = np.linspace(-math.pi / 2, math.pi / 2, 61)[1:-1]
    closed = control_map(th, 0.3, 10.0, "rate-damping", gain_axis="k", gain_values=[0.6])
    open_loop = retrieval_map(th, [0.3], 10.0)
    frac_closed = float((closed["state"] == 0).mean())
    frac_open = float((open_loop["state"] == 0).mean())
    assert 0.05 < frac_open < 0.11          # the note's open loop: about 8 %
    assert frac_closed > 0.8                 # the loop closed at k = 0.6 > c~ = 0.3
    # and with k = 0 the controller is the open-loop exponential law, verdict for verdict
    k0 = control_map(th, 0.3, 10.0, "rate-damping", gain_axis="k", gain_values=[0.0])
    assert (k0["state"].values[0] == open_loop["state"].values.reshape(-1)).all()


def test_control_map_refuses_bad_input_by_name():
    th = [0.1, 0.2]
    with pytest.raises(ValueError, match="has no gain 'z'"):
        control_map(th, 0.3, 10.0, "rupp", gain_axis="z", gain_values=[1])
    with pytest.raises(ValueError, match="needs c~ > 0"):
        control_map(th, [-0.3], 10.0, "rupp")
    with pytest.raises(ValueError, match="R > 1"):
        control_map(th, [0.3], 0.5, "rupp")


def test_the_spin_exit_is_the_open_loop_maps_rule():
    from tetherdyn.core.model import spin_exit_energy
    from tetherdyn.maps.spec import SPIN_EXIT_MARGIN
    from tetherdyn.numerics.control import SPIN_EXIT

    assert SPIN_EXIT == spin_exit_energy(True, SPIN_EXIT_MARGIN) == 2.0 + SPIN_EXIT_MARGIN


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_a_controlled_run_s_greatest_tension_is_found_inside_its_steps():
    """The greatest tension of a run is located inside every step, as the least is: an
    outside audit found it read at the accepted steps (2.64151 for 2.64221, 2.6e-4 low),
    which a tension rating would check against. Reference: SciPy on the rate law, the
    tension of the model notes sampled densely on its dense output (its own error ~1e-9)."""
    from tetherdyn.maps.control import fly_controlled

    c, ratio, th0, k, ramp, hold = 0.5, 2.0, 0.1, 0.6, 0.5, 0.5
    target = -math.log(ratio) + 0.5 * c * ramp
    tol = dict(method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)

    def rhs(scale):
        def f(t, y):
            s, _ = scale(t)
            r = s * (-c + k * y[1])
            return [y[1], -2 * r * (1 + y[1]) - 1.5 * math.sin(2 * y[0]), r]
        return f

    def tension(t, y, scale):  # T~ = L~ [(theta'+1)^2 - 1 + 3 cos^2] - L~''
        s, sd = scale(t)
        r = s * (-c + k * y[1])
        om_d = -2 * r * (1 + y[1]) - 1.5 * math.sin(2 * y[0])
        rd = s * k * om_d + sd * (-c + k * y[1])
        ell = math.exp(y[2])
        return ell * ((y[1] + 1) ** 2 - 1 + 3 * math.cos(y[0]) ** 2) - ell * (r * r + rd)

    def full(t):
        return 1.0, 0.0

    stop = lambda t, y: y[2] - target  # noqa: E731
    stop.terminal = True
    a = solve_ivp(rhs(full), (0, 50), [th0, 0.0, 0.0], events=stop, **tol)
    t1 = a.t[-1]
    most = max(tension(t, a.sol(t), full) for t in np.linspace(0, t1, 20001))
    s, _ = fly_controlled(c, ratio, th0, "rate-damping", {"k": k}, law="exponential",
                          stop_ramp=ramp, hold=hold)
    # the greatest is in the reel-in here (at tau ~ 0.57), far from the ramp and the hold
    assert s["tension_max"] == pytest.approx(most, abs=1e-7)
