"""The bead (lumped-mass) tether of issue 27, each check against a reference written here:
a scipy integration of two point masses on an elastic tether (this file's own equations),
the conservation laws computed from the returned states, the discrete string's exact
lateral frequencies, the libration period sqrt(3) Omega, the dumbbell's energy verdict from
this file's own integration of the model notes' equation, the momentum before and after
each absorption, and the CLI's one-line errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from conftest import assert_one_error_line
from scipy.integrate import solve_ivp

from tetherdyn.fidelity import Manoeuvre, simulate_elastic
from tetherdyn.fidelity.beads import BeadTether, run_chain, simulate_beads

MU, R_E = 3.986004418e14, 6378.137e3  # model notes section 6
ALT, MA, MB, LI = 300e3, 1e5, 500.0, 20e3
SHORT = {"altitude": ALT, "mass_a": MA, "mass_b": MB, "length_initial": LI, "ratio": 2.0,
         "c": 0.5, "theta0": 0.1}


def reference_two_mass(c_tilde: float, ratio: float, theta0: float, ea: float,
                       tau: np.ndarray) -> np.ndarray:
    """theta(tau) of two point masses (a above b) on an elastic tether that only pulls,
    T = EA (l - L0) / L0, L0 = L_i exp(-c t), in inverse-square gravity, inertial
    Cartesian coordinates of each mass; theta from the local vertical of their centre of
    mass. The reel-in only (tau <= tau_r). Start: CM on a circular orbit, tether at theta0
    turning with the orbit, reeling at the law's rate, stretched by the rigid tension."""
    rp = R_E + ALT
    n = math.sqrt(MU / rp**3)
    c = c_tilde * n
    mbar = MA * MB / (MA + MB)
    t0 = mbar * n * n * LI * (3.0 * math.cos(theta0) ** 2 - c_tilde**2)
    strain = t0 / ea

    def f(t, s):
        pa, pb, va, vb = s[0:2], s[2:4], s[4:6], s[6:8]
        rho = pa - pb
        ell = math.hypot(*rho)
        l0 = LI * math.exp(-c * t)
        pull = (ea * (ell - l0) / l0 if ell > l0 else 0.0) * rho / ell
        ga = -MU * pa / math.hypot(*pa) ** 3
        gb = -MU * pb / math.hypot(*pb) ** 3
        return np.concatenate([va, vb, ga - pull / MA, gb + pull / MB])

    v = math.sqrt(MU / rp)
    e = np.array([math.cos(theta0), math.sin(theta0)])
    perp = np.array([-e[1], e[0]])
    ell0 = LI * (1 + strain)
    rel_v = -c * ell0 * e + n * ell0 * perp  # d rho / dt: reeling in, turning at Omega
    cm, vcm = np.array([rp, 0.0]), np.array([0.0, v])
    fa, fb = MB / (MA + MB), MA / (MA + MB)
    s0 = np.concatenate([cm + fa * ell0 * e, cm - fb * ell0 * e, vcm + fa * rel_v,
                         vcm - fb * rel_v])
    sol = solve_ivp(f, (0.0, tau[-1] / n), s0, method="DOP853", rtol=1e-11, atol=1e-9,
                    t_eval=tau / n)
    pa, pb = sol.y[0:2], sol.y[2:4]
    cmx, cmy = (MA * pa + MB * pb) / (MA + MB)
    rho = pa - pb
    return np.unwrap(np.arctan2(rho[1], rho[0])) - np.unwrap(np.arctan2(cmy, cmx))


@pytest.mark.slow  # the bead tether's kernels (~6 s of a core to compile cold)
def test_light_stiff_tether_reproduces_two_mass_elastic_model():
    """A 0.02 kg tether (1e-6 kg/m, 3 beads) of EA 1e5 N against this file's two-mass
    integration and the package's elastic model: <= 1e-4 rad over the reel-in (measured
    1.1e-5 rad against both; the tether's mass is 4e-5 of mass b)."""
    m = Manoeuvre(**SHORT, hold=0.0)
    bd = simulate_beads(m, BeadTether(3, 1e-6, 1e5))
    reel = bd.tau <= bd.tau_reel
    ref = reference_two_mass(0.5, 2.0, 0.1, 1e5, bd.tau[reel])
    assert np.max(np.abs(bd.theta[reel] - ref)) <= 1e-4
    el = simulate_elastic(m, 1e5)
    assert np.max(np.abs(np.interp(el.tau, bd.tau, bd.theta) - el.theta)) <= 1e-4
    assert bd.extra["beads_left"][-1] == 1  # two of three absorbed at the reel


def _energy_momentum(run, m: Manoeuvre, tether: BeadTether, beads: int):
    """Total energy (J) and angular momentum about the Earth's centre (kg m^2/s) at every
    sample, from the positions, velocities and masses: kinetic, point-mass gravity, and
    the tension-only segments' strain energy EA (d - r)^2 / (2 r) where d > r; rest lengths
    l = L_i / (N + 1) and L_f - N l at the reel (no bead absorbed)."""
    p, v, mass = run.extra["positions"], run.extra["velocities"], run.extra["masses"]
    ell = m.length_initial / (beads + 1)
    rest = np.full(beads + 1, ell)
    rest[0] = m.length_initial / m.ratio - beads * ell
    r = np.hypot(p[..., 0], p[..., 1])
    kinetic = 0.5 * (mass * (v**2).sum(axis=-1)).sum(axis=1)
    potential = -(MU * mass / r).sum(axis=1)
    d = np.hypot(*np.moveaxis(np.diff(p, axis=1), -1, 0))
    stretch = np.maximum(d - rest, 0.0)
    strain = (0.5 * tether.stiffness * stretch**2 / rest).sum(axis=1)
    h = (mass * (p[..., 0] * v[..., 1] - p[..., 1] * v[..., 0])).sum(axis=1)
    return kinetic + potential + strain, h


@pytest.mark.slow  # the bead tether's kernels (~6 s of a core to compile cold)
def test_energy_and_angular_momentum_conserved_without_damping_or_reeling():
    """One orbit's hold after a reel-in too short to absorb a bead (R = 1.001): total energy
    and angular momentum drift <= 1e-8 relative (measured 1.4e-10 and 1e-15; the energy's
    error, the Verlet step's O((Omega dt)^2) ripple of the orbit's energy, is also within 1 %
    of the libration's scale m_bar Omega^2 L^2: measured 0.16 %)."""
    m = Manoeuvre(**{**SHORT, "ratio": 1.001, "c": 0.1}, hold=2 * math.pi)
    tether = BeadTether(5, 8e-3, 1e6)
    run = simulate_beads(m, tether)
    held = run.tau > run.tau_reel
    e, h = _energy_momentum(run, m, tether, 5)
    e, h = e[held], h[held]
    assert np.max(np.abs(e - e[0])) / abs(e[0]) <= 1e-8
    assert np.max(np.abs(h - h[0])) / abs(h[0]) <= 1e-8
    scale = m.m_bar * m.orbit_rate**2 * (m.length_initial / m.ratio) ** 2
    assert np.max(np.abs(e - e[0])) <= 1e-2 * scale


def _mode_frequency(beads: int, k: int, tension: float, mass: float, ell: float,
                    stiffness: float) -> float:
    """The measured frequency of lateral mode k of a taut chain, fixed ends (rad/s): zero
    crossings of its modal coordinate."""
    strain = tension / stiffness
    spacing = ell * (1 + strain)
    j = np.arange(beads + 2)
    shape = np.sin(j * k * math.pi / (beads + 1))
    pos = np.stack([j * spacing, 1e-3 * spacing * shape], axis=1)
    masses = np.full(beads + 2, mass)
    masses[[0, -1]] = 1e15  # fixed ends
    omega = 2 * math.sqrt(tension / (mass * spacing)) * math.sin(k * math.pi / (2 * (beads + 1)))
    times = np.linspace(0.0, 6 * 2 * math.pi / omega, 4000)[1:]
    p, _ = run_chain(pos, np.zeros_like(pos), masses, ell, stiffness, times, gravity=False)
    q = p[:, :, 1] @ shape
    up = np.nonzero((q[:-1] > 0) != (q[1:] > 0))[0]
    crossing = times[up] - q[up] * (times[up + 1] - times[up]) / (q[up + 1] - q[up])
    half = np.polyfit(np.arange(crossing.size), crossing, 1)[0]
    return math.pi / half


@pytest.mark.slow  # the bead tether's kernels (~6 s of a core to compile cold)
@pytest.mark.parametrize("k", [1, 2, 5])
def test_taut_string_lateral_modes_match_the_discrete_string(k):
    """N = 9 beads of 1 kg, segments 100 m under 100 N (fixed heavy ends, no gravity): mode
    k's frequency is the discrete string's exact omega_k = 2 sqrt(T / (m l)) sin(k pi /
    (2 (N + 1))) (l the stretched spacing; for a chain of point masses this, not the
    continuum's k pi / L sqrt(T / rho), is the right reference), within 5e-4 relative
    (measured 1.8e-6, 7.3e-6, 2.2e-5 for k = 1, 2, 5: the Verlet step's (omega dt)^2 / 24)."""
    beads, tension, mass, ell, ea = 9, 100.0, 1.0, 100.0, 1e4
    spacing = ell * (1 + tension / ea)
    exact = 2 * math.sqrt(tension / (mass * spacing)) * math.sin(k * math.pi / (2 * (beads + 1)))
    measured = _mode_frequency(beads, k, tension, mass, ell, ea)
    assert measured == pytest.approx(exact, rel=5e-4)
    if k == 1:  # and the continuum's, to the discretisation's (pi / 2 (N + 1))^2 / 6
        continuum = math.pi / ((beads + 1) * spacing) * math.sqrt(tension * spacing / mass)
        assert measured == pytest.approx(continuum, rel=5e-3)


@pytest.mark.slow  # the bead tether's kernels (~6 s of a core to compile cold)
def test_libration_period_of_a_stiff_massive_tether():
    """A 2 km tether as heavy as mass b (0.25 kg/m, 10 beads), EA 1e6 N (strain 6e-6),
    librating 0.05 rad after a negligible reel-in: period 2 pi / (sqrt(3) Omega) within
    0.5 % (measured over six periods: +0.05 %)."""
    m = Manoeuvre(altitude=ALT, mass_a=MA, mass_b=MB, length_initial=2e3, ratio=1.0001,
                  c=0.05, theta0=0.05, hold=24.0)
    run = simulate_beads(m, BeadTether(10, 0.25, 1e6))
    held = run.tau > run.tau_reel
    tau, th = run.tau[held], run.theta[held]
    i = np.nonzero((th[:-1] < 0) & (th[1:] >= 0))[0]
    up = tau[i] - th[i] * (tau[i + 1] - tau[i]) / (th[i + 1] - th[i])
    assert up.size >= 5
    period = np.polyfit(np.arange(up.size), up, 1)[0]
    assert period == pytest.approx(2 * math.pi / math.sqrt(3), rel=5e-3)


def reference_energy(c: float, ratio: float, theta0: float) -> float:
    """The dumbbell's pendulum energy E at the end of the reel-in (model notes sections 2
    and 4), from this file's own integration of x2' = 2 c (1 + x2) - 3/2 sin 2 x1."""
    tau_r = math.log(ratio) / c
    sol = solve_ivp(lambda t, x: [x[1], 2 * c * (1 + x[1]) - 1.5 * math.sin(2 * x[0])],
                    (0.0, tau_r), [theta0, 0.0], method="DOP853", rtol=1e-11, atol=1e-12)
    x1, x2 = sol.y[:, -1]
    return 0.5 * x2**2 + 1.5 * math.sin(x1) ** 2


@pytest.mark.slow  # the bead tether's kernels (~6 s of a core to compile cold)
@pytest.mark.parametrize(("c", "ratio", "theta0"), [(0.5, 2.0, 0.1), (0.5, 2.0, -1.0)])
def test_verdicts_far_from_the_boundary_agree_with_the_dumbbell(c, ratio, theta0):
    """A light tether (0.2 kg) reaches the dumbbell's verdict where E is far from 3/2."""
    energy = reference_energy(c, ratio, theta0)
    assert abs(energy - 1.5) > 0.3  # far from the separatrix
    m = Manoeuvre(**{**SHORT, "c": c, "ratio": ratio, "theta0": theta0}, hold=4.0,
                  stop_ramp=0.5)
    run = simulate_beads(m, BeadTether(4, 1e-5, 1e6))
    assert run.state == ("oscillating" if energy < 1.5 else "spinning")


@pytest.mark.slow  # the bead tether's kernels (~6 s of a core to compile cold)
def test_absorption_conserves_mass_and_momentum():
    """Each absorption: total mass and momentum the same before and after (to round-off),
    one bead fewer, the centre of mass moved by at most the absorbed bead's share of the
    reel segment."""
    m = Manoeuvre(**{**SHORT, "ratio": 3.0}, hold=0.0)
    run = simulate_beads(m, BeadTether(5, 8e-3, 1e6))
    (p0, v0, m0), (p1, v1, m1) = run.extra["absorb_before"], run.extra["absorb_after"]
    assert len(run.extra["absorbed"]) == 4  # 5 beads of 3.3 km, L from 20 to 6.7 km
    for k in range(4):
        mom0 = (m0[k][:, None] * v0[k]).sum(axis=0)
        mom1 = (m1[k][:, None] * v1[k]).sum(axis=0)
        assert np.abs(mom1 - mom0).max() <= 1e-13 * np.hypot(*mom0)
        assert m1[k].sum() == pytest.approx(m0[k].sum(), rel=1e-15)
        assert (m1[k][1:-1] > 0).sum() == (m0[k][1:-1] > 0).sum() - 1
        cm0 = (m0[k][:, None] * p0[k]).sum(axis=0) / m0[k].sum()
        cm1 = (m1[k][:, None] * p1[k]).sum(axis=0) / m1[k].sum()
        bead = 8e-3 * LI / 6
        assert np.hypot(*(cm1 - cm0)) <= bead * 0.03 * LI / 6 / m0[k].sum() + 1e-6


@pytest.mark.slow  # the bead tether's kernels (~6 s of a core to compile cold)
def test_drag_takes_energy():
    """The exponential atmosphere's drag on the beads lowers the total energy."""
    m = Manoeuvre(**{**SHORT, "ratio": 1.001, "c": 0.1}, hold=1.0)
    e = []
    for drag in (False, True):
        tether = BeadTether(3, 8e-3, 1e6, drag=drag)
        e.append(_energy_momentum(simulate_beads(m, tether), m, tether, 3)[0][-1])
    assert e[1] < e[0] - 1.0


LIGHT = ("--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg", "--length-initial",
         "20km", "--ratio", "2", "--c", "0.5", "--theta0", "0.1", "--hold", "0.5",
         "--stop-ramp", "0.5", "--elastic", "1e5N")


@pytest.mark.slow  # the bead tether's kernels (~6 s of a core to compile cold)
def test_validate_beads_json(run_cli):
    out = json.loads(run_cli("validate", *LIGHT, "--beads", "3", "--tether-density", "1e-5kg/m",
                             "--json", check_rc=0).stdout)
    for k in ("theta_end_beads", "state_beads", "tension_min_beads", "slack_beads",
              "theta_end_elastic", "state_reduced", "slack_intervals_beads_s"):
        assert k in out
    assert out["tether_mass"] == pytest.approx(0.2) and out["units"]["tether_mass"] == "kg"
    assert out["verdicts_agree"] and set(out["slack_verdicts"]) == {"reduced", "elastic",
                                                                   "beads"}
    assert abs(out["theta_end_beads"] - out["theta_end_elastic"]) < 1e-3
    assert out["derived"]["tether_density"] == 1e-5 and out["units"]["bead_segment"] == "m"
    text = run_cli("validate", *LIGHT, "--beads", "3", "--tether-density", "1e-5kg/m",
                   check_rc=0).stdout
    assert "beads oscillating" in text and "tether mass (beads)" in text


@pytest.mark.parametrize(("args", "needle"), [
    (("--beads", "3", "--tether-density", "-8g/m"), "--tether-density"),
    (("--beads", "0", "--tether-density", "8g/m"), "--beads"),
    (("--beads", "1000000", "--tether-density", "8g/m"), "--beads"),
    (("--beads", "3", "--tether-density", "8g"), "linear density"),
    (("--beads", "3",), "--tether-density"),
    (("--tether-density", "8g/m",), "--beads"),
])
def test_bad_bead_inputs_are_one_error_line(run_cli, args, needle):
    assert_one_error_line(run_cli("validate", *LIGHT, *args), needle)


def test_beads_need_an_elastic_tether(run_cli):
    args = [a for a in LIGHT if a not in ("--elastic", "1e5N")]
    assert_one_error_line(run_cli("validate", *args, "--beads", "3", "--tether-density",
                                  "8g/m"), "--elastic")


@pytest.mark.slow  # the bead tether's kernels (~6 s of a core to compile cold)
def test_gap_map_file(run_cli, tmp_path):
    import xarray as xr

    out = tmp_path / "gap.nc"
    i, j = LIGHT.index("--c"), LIGHT.index("--theta0")
    args = [*LIGHT[:i], *LIGHT[i + 2:j], *LIGHT[j + 2:]]
    gap = ("--gap-map", "--beads", "2", "--tether-density", "1e-5kg/m", "--c-range", "0.3",
           "0.4", "--c-points", "2", "--theta0-points", "2", "--theta0-range", "-1.0", "0.1",
           "--out", str(out), "--json")
    res = json.loads(run_cli("validate", *args, *gap, check_rc=0).stdout)
    assert res["cells"] == 4 and res["units"]["tether_mass"] == "kg"
    with xr.open_dataset(out) as ds:
        assert ds.attrs["Conventions"] == "CF-1.10" and ds["agree"].shape == (2, 2)
        for k in ("state_reduced", "state_beads", "agree", "amplitude_difference"):
            assert k in ds
        assert ds["amplitude_difference"].attrs["units"] == "rad"
        for k in ("state_reduced", "state_beads"):  # CF flags: -1 (step cap) is a flag too
            a = ds[k].attrs
            assert len(a["flag_meanings"].split()) == len(a["flag_values"]), k
            assert -1 not in a["flag_values"] or "step_cap_reached" in a["flag_meanings"]
        assert list(ds["state_beads"].attrs["flag_values"]) == [-1, 0, 1, 2]
        assert int(ds["agree"].sum()) == 4  # a light tether: the dumbbell's verdicts
        spin = ds["state_reduced"].sel(theta0=-1.0).values
        assert (spin > 0).all() and np.isnan(ds["amplitude_difference"].sel(theta0=-1.0)).all()
    assert_one_error_line(run_cli("validate", *args, *gap), "--force")
    run_cli("validate", *args, *gap, "--force", check_rc=0)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["gap.nc"]
