"""A length law defined once, here, by its shape, registered (tetherdyn.register_law), and
flown by name through simulate, the map (Python API and CLI in-process), design and a
dispersion (issue 24). Each is checked against an independent SciPy integration written
here of the planar equations (model notes section 2), driven directly by the analytic law:

    x1' = x2,    x2' = -2 (L~'/L~)(1 + x2) - (3/2) sin 2 x1,
    ln L~ = -ln(R) h(p / tau_r),  so  L~'/L~ = -ln(R) h'(p / tau_r) p' / tau_r,

with p(tau) the smooth stop's warped time (model notes section 8), written out here too.
The quintic pieces the engine flies are checked against the law itself and against the
O(ds^6) bound of quintic Hermite interpolation."""

import itertools
import math

import numpy as np
import pytest
from conftest import assert_one_error_line, invoke_cli
from scipy.integrate import solve_ivp

import tetherdyn as td
from tetherdyn.core import laws, table
from tetherdyn.maps import lawcodes
from tetherdyn.numerics import primitives

# ------------------------------------------------------------------ the law, defined once
#: h(s) = (1 - e^(-K s)) / (1 - e^(-K)): fast first, then slower (not a built-in law).
K = 2.0
NAME = "fast-start"


def fast_start(s):
    """(h, h', h'') of the test's law, per unit s."""
    e = np.exp(-K * s) / -np.expm1(-K)
    return 1.0 / -np.expm1(-K) - e, K * e, -K * K * e


#: max abs(h^(6)) on [0, 1]: K^6 e^(-K s) / (1 - e^(-K)) at s = 0.
H6_MAX = K**6 / -math.expm1(-K)

C, R = 0.1, 10.0
TAU_R = math.log(R) / C


@pytest.fixture(scope="module")
def law():
    """The law registered for this module's tests, and unregistered after them."""
    with td.register_law(NAME, fast_start, description="a test law") as registered:
        yield registered
    assert NAME not in laws.LAW_NAMES


# --------------------------------------------------------------- independent reference
def _progress(t, tau_r, d):
    """(p, p') of the smooth stop's warped time (model notes section 8), written here."""
    t1 = tau_r - 0.5 * d
    if d == 0.0 or t <= t1:
        return t, 1.0
    sig = min((t - t1) / d, 1.0)
    return t1 + d * (0.5 * sig + math.sin(math.pi * sig) / (2 * math.pi)), \
        0.5 * (1.0 + math.cos(math.pi * sig))


def reference(c, ratio, theta0, d=0.0, t_eval=None, omega0=0.0, spin_stop=False):
    """SciPy DOP853 (rtol 1e-12, atol 1e-13) of the planar equations under the analytic
    law; pieces split at the ramp's start. Returns (solution pieces, x1, x2 at the end)."""
    tau_r = math.log(ratio) / c

    def f(t, y):
        p, p1 = _progress(t, tau_r, d)
        log_rate = -math.log(ratio) * float(fast_start(np.array(p / tau_r))[1]) * p1 / tau_r
        return [y[1], -2.0 * log_rate * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]

    def spin(t, y):  # E >= 2.5: certainly spinning (tests/reference.py), ends the run
        return 0.5 * y[1] ** 2 + 1.5 * math.sin(y[0]) ** 2 - 2.5

    spin.terminal, spin.direction = True, 1
    edges = [0.0, tau_r - 0.5 * d, tau_r + 0.5 * d] if d else [0.0, tau_r]
    y, sols = [theta0, omega0], []
    for a, b in itertools.pairwise(edges):
        te = None if t_eval is None else t_eval[(t_eval >= a) & (t_eval <= b)]
        sol = solve_ivp(f, (a, b), y, method="DOP853", rtol=1e-12, atol=1e-13, t_eval=te,
                        events=[spin] if spin_stop else None, dense_output=te is not None)
        sols.append(sol)
        if sol.status == 1:  # stopped at E = 2.5
            return sols, float(sol.y[0, -1]), float(sol.y[1, -1])
        y = sol.y[:, -1] if te is None else sol.sol(b)
    return sols, float(y[0]), float(y[1])


def energy(x1, x2):
    return 0.5 * x2 * x2 + 1.5 * math.sin(x1) ** 2


def amplitude(x1, x2):
    e = energy(x1, x2)
    return math.asin(math.sqrt(2 * e / 3)) if e < 1.5 else None


# ------------------------------------------------------------------------ the law itself
def test_registered_law_is_a_named_law_everywhere(law):
    assert NAME in laws.LAW_NAMES and laws.LAW_NAMES[-1] == NAME
    assert tuple(laws.LAW_NAMES) == (*laws.BUILTIN_LAW_NAMES, NAME)
    assert NAME in lawcodes.LAWS and NAME in list(lawcodes.LAWS)
    assert lawcodes.LAW_CODES[NAME] == primitives.LAW_TABLE
    assert laws.check_law(NAME) == NAME and laws.registered_laws() == {NAME: law}
    made = td.make_law(NAME, C, R)
    assert isinstance(made, laws.ShapeLaw) and made.name == NAME
    assert made.duration == pytest.approx(TAU_R, rel=1e-15)


def test_interpolation_error_is_within_the_quintic_hermite_bound(law):
    """abs(h - H) <= max abs(h^(6)) ds^6 / 46080 on every piece; measured on 20,001 points,
    and of sixth order: twice the pieces, ~64 times smaller."""
    s = np.linspace(0.0, 1.0, 20001)
    h, h1, h2 = fast_start(s)
    ds = 1.0 / law.pieces
    bound = H6_MAX * ds**6 / table.HERMITE5_WEIGHT
    got = table.evaluate(law.shape, s)
    err = np.max(np.abs(got[0] - h))
    assert law.error <= table.SHAPE_TOL and law.error <= bound * (1 + 1e-6) + 1e-16
    assert err <= bound * (1 + 1e-6) + 4e-16, (err, bound)
    # the derivatives: O(ds^5) and O(ds^4) (Hermite error's derivatives), with margins
    assert np.max(np.abs(got[1] - h1)) <= 50 * H6_MAX * ds**5 / 720
    assert np.max(np.abs(got[2] - h2)) <= 50 * H6_MAX * ds**4 / 720
    # the order in h alone (h'' unchecked): the first 16 pieces, then one doubling
    coarse, e16 = table.sampled_shape(fast_start, tol=1.0, accel_tol=math.inf)
    fine, e32 = table.sampled_shape(fast_start, tol=e16 / 2, accel_tol=math.inf)
    assert (coarse[1].shape[0], fine[1].shape[0]) == (16, 32)
    assert 55.0 < e16 / e32 < 70.0  # 2^6 = 64


def test_flown_length_matches_the_analytic_law_in_python_and_kernels(law):
    """L~(tau) = exp(-ln R h(tau / tau_r)): relative error <= ln R times the bound on h."""
    flown = td.make_law(NAME, C, R)
    tau = np.linspace(0.0, TAU_R, 997)
    h, h1, _ = fast_start(tau / TAU_R)
    ell = np.exp(-math.log(R) * h)
    bound = math.log(R) * H6_MAX / law.pieces**6 / table.HERMITE5_WEIGHT
    np.testing.assert_allclose(flown.length(tau), ell, rtol=1.01 * bound + 1e-15, atol=0)
    np.testing.assert_allclose(flown.rate(tau), -C * h1 * ell, rtol=1e-10, atol=0)
    lawp = lawcodes.LAWS[NAME].params(C, R, 0.0)
    for t in (0.0, 0.77, 11.0, TAU_R):
        k = float(flown.length(t))
        assert primitives.length(primitives.LAW_TABLE, lawp, t) == pytest.approx(k, rel=1e-14)
        assert primitives.log_rate(primitives.LAW_TABLE, lawp, t) == pytest.approx(
            float(flown.rate(t)) / k, rel=1e-13)


# ------------------------------------------------------------------------------ simulate
@pytest.mark.parametrize("stop_ramp", [0.0, 3.0])
def test_simulate_flies_the_registered_law(law, stop_ramp):
    """The trajectory against the reference at every sample: 1e-8 rad (simulate's default
    rtol 1e-10 over ~23 units of tau, and the pieces' 1e-12 error in L~)."""
    r = td.simulate(C, R, 0.2, law=NAME, stop_ramp=stop_ramp)
    assert r.law == NAME and r.tau_reel == pytest.approx(TAU_R + 0.5 * stop_ramp)
    sols, x1, x2 = reference(C, R, 0.2, stop_ramp, t_eval=r.tau)
    ref_t = np.concatenate([s.t for s in sols])
    ref_y = np.concatenate([s.y for s in sols], axis=1)
    keep = np.concatenate([[True], np.diff(ref_t) > 0])  # a shared edge appears twice
    np.testing.assert_allclose(ref_t[keep], r.tau, rtol=0, atol=1e-12)
    np.testing.assert_allclose(r.theta, ref_y[0, keep], rtol=0, atol=1e-8)
    np.testing.assert_allclose(r.omega, ref_y[1, keep], rtol=0, atol=1e-8)
    assert r.state == "oscillating"
    assert r.amplitude == pytest.approx(amplitude(x1, x2), abs=1e-8)
    # the start's pull is -L~'(0+) = c~ h'(0); an abrupt stop pushes L~'(stop-)
    assert r.start_impulse == pytest.approx(C * K / -math.expm1(-K), rel=1e-12)
    end_rate = -C * K * math.exp(-K) / -math.expm1(-K) / R
    assert r.stop_impulse == (0.0 if stop_ramp else pytest.approx(end_rate, rel=1e-10))


# ---------------------------------------------------------------------------------- maps
TH = np.linspace(-1.4, 1.4, 13)
CS = np.linspace(0.05, 0.6, 8)
#: The maps' R: 21 of the 104 cells oscillate, and 29 have another verdict under the
#: exponential law (so flying the wrong law fails these tests).
R_MAP = 3.0


@pytest.fixture(scope="module")
def reference_map():
    """(energy, state) of every cell: state 0 oscillating, 1 / 2 spinning with x2 > 0 / < 0
    (E >= 3/2 at the stop; a run reaching E = 2.5 is spinning, tests/reference.py)."""
    e = np.empty((CS.size, TH.size))
    st = np.empty(e.shape, np.int8)
    for i, c in enumerate(CS):
        for j, th in enumerate(TH):
            _, x1, x2 = reference(c, R_MAP, th, spin_stop=True)
            e[i, j] = energy(x1, x2)
            st[i, j] = 0 if e[i, j] < 1.5 else (1 if x2 > 0 else 2)
    return e, st


def _check_map(ds, reference_map):
    e, st = reference_map
    assert ds.attrs["law"] == NAME
    assert ds.state.shape == st.shape
    far = np.abs(e - 1.5) > 1e-3  # away from the separatrix
    assert far.mean() > 0.9 and (st[far] == 0).sum() >= 20
    np.testing.assert_array_equal(ds.state.values[far], st[far])
    osc = far & (st == 0)
    np.testing.assert_allclose(ds.energy.values[osc], e[osc], rtol=0, atol=1e-6)


def test_map_python_api_against_the_reference(law, reference_map):
    _check_map(td.retrieval_map(TH, CS, R_MAP, law=NAME), reference_map)


def test_map_cli_in_process_against_the_reference(law, reference_map, tmp_path):
    out = tmp_path / "m.nc"
    invoke_cli("map", "--law", NAME, "--ratio", R_MAP, "--c-range", CS[0], CS[-1], "--c-points",
               CS.size, "--theta0-range", TH[0], TH[-1], "--theta0-points", TH.size,
               "--out", out, "--quiet", check_rc=0)
    ds = td.open_map(out)
    np.testing.assert_allclose(ds.c.values, CS, rtol=1e-15)
    _check_map(ds, reference_map)


# ------------------------------------------------------------------ design, dispersion
ORBIT = dict(altitude=300e3, mass_a=1e5, mass_b=500.0)
MISSION = dict(**ORBIT, length_initial=20e3, length_final=2e3, duration=6 * 3600.0,
               amplitude_limit=math.radians(40), theta0=0.2, stop_ramp=120.0, hold=0.0)


@pytest.fixture(scope="module")
def designed(law):
    from tetherdyn.mission.design import design
    from tetherdyn.mission.spec import Mission

    return design(Mission(**MISSION, law=NAME))


def test_design_flies_the_registered_law(designed):
    """The design's amplitude is the reference's at its c~, R, theta0 and stop (s -> tau by
    Omega); its largest reel speed is the law's, L_i c h'(0) (the start, analytic)."""
    d = designed
    assert d.mission.law == NAME and d.simulation.law == NAME
    assert d.t_reel == pytest.approx(MISSION["duration"], rel=1e-12)
    assert d.c_tilde == pytest.approx(math.log(10.0) / (MISSION["duration"] * d.orbit_rate),
                                      rel=1e-12)
    _, x1, x2 = reference(d.c_tilde, d.ratio, 0.2, d.stop_ramp * d.orbit_rate)
    assert d.state == "oscillating"
    assert d.amplitude == pytest.approx(amplitude(x1, x2), abs=1e-8)
    speed = 20e3 * math.log(10.0) / MISSION["duration"] * K / -math.expm1(-K)  # m/s
    assert d.reel_speed_max == pytest.approx(speed, rel=1e-9)


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_dispersion_with_zero_sigmas_is_the_nominal_run(designed):
    """Every sample is the nominal start: the dispersion's amplitudes are the design's
    (the fast pass and its recheck: 1e-6 rad), and nothing spins."""
    from tetherdyn.mission.dispersion import dispersion
    from tetherdyn.mission.dispersion_sampling import Sigmas
    from tetherdyn.mission.spec import Mission

    out = dispersion(Mission(**MISSION, law=NAME), 16, Sigmas(), seed=1)
    assert out.p_spin == 0.0 and out.p_exceed == 0.0
    amps = out.outcomes.amplitude
    assert np.ptp(amps) == 0.0
    assert amps[0] == pytest.approx(designed.amplitude, abs=1e-6)
    speed = out.percentiles["reel_speed_max"]
    assert speed["50"] == pytest.approx(designed.reel_speed_max, rel=1e-9)


# ------------------------------------------------------------------------- bad input
def test_clashing_and_bad_names_are_refused():
    for name, needle in (("exponential", "built in"), ("uniform", "built in"),
                         ("table:x.csv", "a letter then"), ("", "a letter then"),
                         ("3d", "a letter then"), (None, "a letter then")):
        with pytest.raises(ValueError, match=needle):
            td.register_law(name, fast_start)
    with td.register_law("once", fast_start):
        with pytest.raises(ValueError, match="already registered"):
            td.register_law("once", fast_start)
    assert "once" not in laws.LAW_NAMES
    with pytest.raises(TypeError, match="shape must be a function"):
        td.register_law("x", 3.0)


def _kinked(s):
    """h'' jumps at s = 1/3 (C^1 only): no quintic fits it to 1e-11."""
    g = np.maximum(s - 1 / 3, 0.0)
    n = 1 + 0.5 * (2 / 3) ** 2
    return (s + 0.5 * g * g) / n, (1 + g) / n, np.where(s > 1 / 3, 1.0, 0.0) / n


@pytest.mark.parametrize(("shape", "needle"), [
    (lambda s: (0.9 * s, 0.9, 0.0), r"h\(1\) = 0.9"),  # ends at L_i R^-0.9, not L_i / R
    (lambda s: (0.1 + 0.9 * s, 0.9, 0.0), r"h\(0\) = 0.1"),
    (lambda s: (s, np.where(s == 0.5, np.nan, 1.0), 0.0), "not finite"),
    (lambda s: (s, 1.0, np.where(s > 0.0, 0.0, np.inf)), "not finite"),  # inf at 0
    (lambda s: (2 * s * s - s, 4 * s - 1, 4.0), "must not decrease"),
    (lambda s: (s, 1.0), "three values"),
    (lambda s: "abc", "must return"),
    (_kinked, "not smooth enough"),
])
def test_bad_shapes_are_one_clear_error(shape, needle):
    with pytest.raises(ValueError, match=needle) as info:
        td.register_law("bad", shape)
    assert "'bad'" in str(info.value) and "\n" not in str(info.value)
    assert "bad" not in laws.LAW_NAMES  # nothing half-registered


def test_unknown_names_are_errors_everywhere():
    from tetherdyn.mission.start_stop import reel_extremes

    with pytest.raises(ValueError, match="not a registered law"):
        td.unregister_law("nope")
    with pytest.raises(ValueError, match="law must be one of exponential, uniform"):
        td.make_law("nope", C, R)
    with pytest.raises(ValueError, match="law must be one of"):
        reel_extremes("nope", [C], [R], 0.0)
    with pytest.raises(ValueError, match="law must be one of"):
        laws.check_law(["not", "a", "name"])
    with pytest.raises(ValueError, match="law must be one of"):
        td.simulate(C, R, 0.1, law="nope")
    with pytest.raises(ValueError, match="law must be one of"):
        td.retrieval_map(TH[:2], CS[:2], R, law="nope")
    for table_ in (lawcodes.LAWS, lawcodes.LAW_CODES):
        with pytest.raises(KeyError):
            table_["nope"]
        assert "nope" not in table_
    with pytest.raises(ValueError, match="law code must be one of"):
        primitives.law_params(primitives.LAW_TABLE, C, R)  # a shaped law's lawp has its shape
    lawp = lawcodes.LAWS["uniform"].params(C, R)  # no code falls through to the uniform law
    for f in (primitives.length, primitives.log_rate, primitives.length_accel):
        with pytest.raises(ValueError, match="unknown length-law code"):
            f(7, lawp, 1.0)
    with pytest.raises(ValueError, match="unknown length-law code"):
        primitives.drift_factors(7, lawp, 1.0, 0.1, False)


def test_cli_unknown_law_names_every_allowed_law():
    with td.register_law("cli-law", fast_start):
        r = invoke_cli("simulate", "--c", "0.1", "--ratio", "10", "--theta0", "0.1",
                       "--law", "nope")
        assert_one_error_line(r, "'cli-law' or 'table:FILE.csv'")
        assert "is not one of 'exponential', 'uniform', " in r.stderr
        invoke_cli("simulate", "--c", "0.1", "--ratio", "10", "--theta0", "0.1", "--law",
                   "cli-law", check_rc=0)
        assert "cli-law" in invoke_cli("map", "--help", check_rc=0).stdout
    r = invoke_cli("simulate", "--c", "0.1", "--ratio", "10", "--theta0", "0.1", "--law",
                   "cli-law")
    assert_one_error_line(r, "'cli-law' is not one of 'exponential', 'uniform'")
    assert r.stderr.count("cli-law") == 1  # unregistered: no longer a choice


def test_explorer_inputs_offer_the_registered_law():
    from tetherdyn.explore.inputs import live_params

    good = {"ratio": "10", "omega0": "0", "law": "explore-law", "criterion": "energy",
            "hold": "40", "stop_ramp": "0", "c_points": "4", "theta0_points": "5",
            "c_lo": "", "c_hi": "", "theta0_lo": "-90deg", "theta0_hi": "90deg"}
    with td.register_law("explore-law", fast_start):
        assert live_params(good).c.size == 4
    with pytest.raises(ValueError, match="law must be one of"):
        live_params(good)


def test_a_law_that_ends_at_rest_needs_no_stop():
    """h = 3 s^2 - 2 s^3 (a cubic: the pieces are exact) starts and ends at rest: no
    impulse at either end, and a design's "auto" stop ramp is 0."""
    from tetherdyn.mission.spec import Mission, check_mission

    def smoothstep(s):
        return 3 * s * s - 2 * s**3, 6 * s - 6 * s * s, 6 - 12 * s

    with td.register_law("smoothstep", smoothstep) as law:
        assert law.pieces == table.FIRST_PIECES and law.error < 1e-15
        assert laws.ends_at_rest("smoothstep")
        r = td.simulate(0.2, 10.0, 0.1, law="smoothstep")
        assert r.start_impulse == 0.0 and abs(r.stop_impulse) < 1e-15
        m = check_mission(Mission(**{**MISSION, "stop_ramp": "auto"}, law="smoothstep"))
        assert m.stop_ramp == 0.0


def test_an_inconsistent_second_derivative_is_refused_and_the_law_s_is_checked():
    """A shape whose h'' is not the derivative of its h' (here off by 1e-3) flies h and L~
    almost right but L~'' and so the tension wrong (an outside audit measured 1e-4 in T~):
    it is refused. The accepted law's h'' is within SHAPE_ACCEL_TOL of the analytic one."""
    def off(s):
        h, h1, h2 = fast_start(s)
        return h, h1, h2 + 1e-3

    with pytest.raises(ValueError, match="h'' does not match"):
        td.register_law("off-accel", off)
    assert "off-accel" not in td.core.laws.LAW_NAMES
    shape, _ = table.sampled_shape(fast_start)
    s = np.linspace(0.0, 1.0, 20001)
    assert np.max(np.abs(table.evaluate(shape, s)[2] - fast_start(s)[2])) <= \
        table.SHAPE_ACCEL_TOL


@pytest.mark.parametrize("shape, message", [
    (lambda s: (s, 1 // 0, 0.0 * s), "raised ZeroDivisionError"),
    (lambda s: (s + 0j, 1.0 + 0 * s, 0.0 * s), "real"),
    (lambda s: (s * (1 + 1e-9), 1 + 1e-9 + 0 * s, 0 * s), r"h\(1\) = 1\.000000001"),
])
def test_a_shape_that_raises_is_complex_or_misses_its_end_is_one_clear_error(shape, message):
    with pytest.raises(ValueError, match=message):
        td.register_law("bad2", shape)


def test_a_name_that_differs_from_a_built_in_law_only_in_case_is_refused():
    with pytest.raises(ValueError, match="built in"):
        td.register_law("Exponential", fast_start)


def test_a_map_flies_one_law_even_if_its_name_is_redefined_while_it_runs():
    """The map looks its law up once: unregistering the name after the first block and
    registering another shape under it (an outside audit found a KeyError, and with a
    redefinition a map of mixed shapes) leaves the map the first law's, cell for cell."""
    from tetherdyn.maps.api import retrieval_map

    th, cs = np.linspace(-1.2, 1.2, 12), np.linspace(0.05, 0.7, 40)  # 40 rows: 5 blocks

    def line(s):  # another shape: the exponential law's h = s
        return s, np.ones_like(s), np.zeros_like(s)

    with td.register_law("swapped", fast_start):
        whole = retrieval_map(th, cs, 3.0, law="swapped", workers=1)
    calls = []

    def swap(done, total):
        calls.append(done)
        if len(calls) == 1:
            td.unregister_law("swapped")
            td.register_law("swapped", line)

    td.register_law("swapped", fast_start)
    try:
        during = retrieval_map(th, cs, 3.0, law="swapped", workers=1, progress=swap)
    finally:
        td.unregister_law("swapped")
    assert len(calls) > 2  # the swap came before most blocks
    np.testing.assert_array_equal(during["state"].values, whole["state"].values)
    np.testing.assert_array_equal(during["energy"].values, whole["energy"].values)
    assert not np.array_equal(whole["state"].values,
                              retrieval_map(th, cs, 3.0, workers=1)["state"].values)
