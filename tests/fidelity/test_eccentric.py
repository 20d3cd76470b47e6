"""The reduced libration model on an elliptic orbit (issue 10, item 3) against an independent
time-domain integration written here.

Convention under test (``fidelity/eccentric.py``): the reel-in starts at perigee, tau = n t
with n the mean motion, and omega0 = d theta / d tau = theta_dot(0) / n there.

The reference shares nothing with the package's true-anomaly formulation: it integrates the
orbit itself in time (Newton's r'' = h^2/r^3 - mu/r^2 in units with mu = a = 1, so n = 1 and
tau = t), and the libration in time,

    theta_ddot = -nu_ddot - 2 (L_dot/L)(nu_dot + theta_dot) - 3 (mu/r^3) sin theta cos theta

with the orbit's instantaneous nu_dot = h / r^2 and nu_ddot = -2 h r_dot / r^3. It is the
angular equation phi_ddot = -2 (L_dot/L) phi_dot - (3/2)(mu/r^3) sin 2 theta of the
dumbbell, phi = nu + theta (model notes section 1 with the circular Omega^2 replaced by the
instantaneous mu / r^3).
"""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from tetherdyn.cli import cli
from tetherdyn.fidelity import Manoeuvre, simulate_eccentric, simulate_inertial

SI = dict(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3)
THE_CASE = dict(ratio=10.0, c=0.2, theta0=0.15, omega0=0.25, eccentricity=0.05)
#: Agreement on theta (rad) of two integrations at rtol 1e-12 of the same equation in two
#: formulations (nu and t): their errors are ~1e-11, amplified by up to R = 10 (notes
#: section 5) and by the hold; 1e-7 is far above that and far below the 0.7 rad that the
#: inverted start-rate conversion made.
TOL_THETA = 1e-7


def time_domain(e, c, ratio, theta0, omega0, hold, law="exponential"):
    """Independent run in time; returns (dense solution, tau_r). State (r, r', theta, theta')."""
    tau_r = math.log(ratio) / c
    h = math.sqrt(1.0 - e * e)  # sqrt(mu p), p = a (1 - e^2)
    if law == "exponential":
        def log_rate(t):
            return -c
    else:
        k = (1.0 / ratio - 1.0) / tau_r

        def log_rate(t):
            return k / (1.0 + k * t)

    def f(t, s, reel):
        r, rd, th, thd = s
        nud, nudd = h / r**2, -2.0 * h * rd / r**3
        lr = log_rate(t) if reel else 0.0
        return [rd, h * h / r**3 - 1.0 / r**2, thd,
                -nudd - 2.0 * lr * (nud + thd) - 3.0 / r**3 * math.sin(th) * math.cos(th)]

    s0 = [1.0 - e, 0.0, theta0, omega0]  # perigee; omega0 = theta_dot / n with n = 1
    reel = solve_ivp(f, (0.0, tau_r), s0, args=(True,), method="DOP853", rtol=1e-12,
                     atol=1e-14, dense_output=True)
    held = solve_ivp(f, (tau_r, tau_r + hold), reel.y[:, -1], args=(False,),
                     method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)
    return reel, held, tau_r


def verdict(held, tau_r, hold):
    """|theta| reaches pi/2 from the libration centre during the hold: spinning."""
    t = np.linspace(tau_r, tau_r + hold, 20001)
    th = held.sol(t)[2]
    k = round(float(th[0]) / math.pi)
    return "spinning" if np.max(np.abs(th - k * math.pi)) >= math.pi / 2 else "oscillating"


def test_orbit_reference_is_kepler():
    # the reference's own orbit: period 2 pi (n = 1) and back at perigee, r = 1 - e
    e = 0.2
    h = math.sqrt(1 - e * e)
    sol = solve_ivp(lambda t, s: [s[1], h * h / s[0] ** 3 - 1 / s[0] ** 2], (0, 2 * math.pi),
                    [1 - e, 0.0], method="DOP853", rtol=1e-12, atol=1e-14)
    assert sol.y[0, -1] == pytest.approx(1 - e, abs=1e-9)
    assert sol.y[1, -1] == pytest.approx(0.0, abs=1e-9)


def test_the_issue_case_reduced_agrees_with_the_time_domain_model_and_the_inertial_one():
    hold = 4 * math.pi
    m = Manoeuvre(**SI, **THE_CASE, hold=hold)
    ecc = simulate_eccentric(m)
    reel, held, tau_r = time_domain(0.05, 0.2, 10.0, 0.15, 0.25, hold)
    assert ecc.tau_reel == pytest.approx(tau_r, rel=1e-12)
    assert abs(ecc.theta_end - reel.y[2, -1]) < TOL_THETA
    assert abs(ecc.omega_end - reel.y[3, -1]) < TOL_THETA
    # at the end of the hold
    assert abs(ecc.theta[-1] - held.sol(ecc.tau[-1])[2]) < TOL_THETA
    ref = verdict(held, tau_r, hold)
    assert ref == "oscillating"
    assert ecc.state == ref
    assert simulate_inertial(m).state == ref


@pytest.mark.parametrize(("e", "omega0", "law"), [
    (0.01, -0.5, "exponential"), (0.05, 0.25, "uniform"), (0.2, 0.4, "exponential"),
    (0.2, 0.0, "uniform"), (0.3, -0.3, "exponential"),
])
def test_reduced_theta_follows_the_time_domain_model(e, omega0, law):
    hold = 2.0
    m = Manoeuvre(**SI, ratio=4.0, c=0.3, theta0=-0.2, omega0=omega0, eccentricity=e,
                  law=law, hold=hold)
    ecc = simulate_eccentric(m)
    reel, held, _ = time_domain(e, 0.3, 4.0, -0.2, omega0, hold, law)
    assert abs(ecc.theta_end - reel.y[2, -1]) < TOL_THETA
    assert abs(ecc.omega_end - reel.y[3, -1]) < TOL_THETA
    # along the whole run, on the reduced model's samples
    in_reel = ecc.tau <= ecc.tau_reel
    assert np.max(np.abs(ecc.theta[in_reel] - reel.sol(ecc.tau[in_reel])[2])) < TOL_THETA
    assert np.max(np.abs(ecc.theta[~in_reel] - held.sol(ecc.tau[~in_reel])[2])) < TOL_THETA


def test_the_issue_case_through_validate():
    args = ["validate", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
            "--length-initial", "20km", "--ratio", "10", "--c", "0.2", "--theta0", "0.15",
            "--omega0", "0.25", "--eccentricity", "0.05", "--json"]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["state_reduced"] == out["state_inertial"] == "oscillating"
    assert out["verdicts_agree"] is True
    # the finite tether (L/r = 0.003, amplified ~10x by the reel) separates the two models
    # by a few hundredths of a rad; the inverted start rate gave 1.5 rad
    assert out["max_theta_difference"] < 0.1


def test_validate_help_states_the_convention():
    res = CliRunner().invoke(cli, ["validate", "--help"])
    text = " ".join(res.output.split())
    assert "perigee" in text and "mean motion" in text and "d theta / d tau" in text
