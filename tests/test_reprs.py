"""Issue 29, the Python API's reprs as a class: every result's plain repr is at most 400
characters and starts with its verdict or type (no arrays, no Jacobians); its notebook repr
(``_repr_html_``) puts the decision first; ``to_quantities`` keeps counts as ints."""

from __future__ import annotations

import pytest

import tetherdyn as td
from tetherdyn.core.equilibria import equilibria
from tetherdyn.files.reprs import MAX_REPR
from tetherdyn.mission.design import design
from tetherdyn.mission.spec import Mission

MISSION = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg", length_initial="20 km",
                  length_final="2 km", duration="3 h", hold=0)


@pytest.fixture(scope="module")
def results():
    return {"design": design(MISSION), "simulate": td.simulate(0.3, 10.0, 0.2, hold=5.0),
            "simulate 3-D": td.simulate(0.3, 10.0, 0.2, phi0=0.01, hold=5.0),
            "lower": equilibria(0.3)[0], "upper": equilibria(0.3)[1]}


@pytest.mark.parametrize("name", ["design", "simulate", "simulate 3-D", "lower", "upper"])
def test_plain_repr_is_short_and_leads_with_the_verdict(results, name):
    r = results[name]
    text = repr(r)
    assert len(text) <= MAX_REPR, (len(text), text)
    assert "array(" not in text and "jacobian" not in text
    head = text.split("(", 1)[1].split(",")[0]
    expected = {"design": "GO", "lower": "lower", "upper": "upper"}.get(name) or r.state
    assert head == expected, text


def test_equilibrium_repr_is_the_readmes():
    assert repr(equilibria(0.3)[0]).startswith("Equilibrium(lower, unstable focus,")
    assert repr(equilibria(0.3)[1]).startswith("Equilibrium(upper, saddle,")


@pytest.mark.parametrize("name", ["design", "simulate", "lower"])
def test_html_repr_puts_the_decision_first(results, name):
    r = results[name]
    page = r._repr_html_()
    decision = {"design": "GO", "lower": "unstable focus"}.get(name) or r.state
    assert page.index(decision) < page.index("<table")
    assert "<script" not in page


def test_a_no_go_design_says_so_first_in_red():
    import dataclasses

    d = design(dataclasses.replace(MISSION, stop_ramp=0.0))  # the abrupt stop: a push
    assert not d.go
    assert repr(d).startswith("Design(NO-GO: fails ") and "no_stop_slack" in repr(d)
    page = d._repr_html_()
    assert "#b30000" in page and page.index("NO-GO") < page.index("<table")


def test_to_quantities_keeps_counts_as_ints(results):
    q = results["simulate"].to_quantities()
    for key in ("nfev", "status"):
        assert type(q[key]) is int, (key, q[key])
    assert q["theta_end"].units == "radian" and q["tau_reel"].dimensionless


def test_a_map_has_a_short_repr_and_an_html_view_with_its_share_first():
    import numpy as np

    ds = td.retrieval_map(np.linspace(-1.5, 1.5, 8), np.linspace(0.05, 0.7, 6), 10.0)
    share = f"{100 * float((ds['state'] == 0).mean()):.1f} % of the starts end oscillating"
    assert repr(ds.tetherdyn).startswith(f"Map({share}") and len(repr(ds.tetherdyn)) <= 400
    page = ds.tetherdyn._repr_html_()
    assert page.index(share) < page.index("<table") and "ratio" in page


# --------------------------------------------------------------------------- every result type


def _every_result():
    """One of every public result type (cheap: the costly searches built from their fields),
    with the text its repr must start with (the decision, verdict or type first)."""
    import math

    import numpy as np

    from tetherdyn.core.equilibria import branches
    from tetherdyn.dynamics.amplification import amplification
    from tetherdyn.dynamics.portrait import phase_portrait
    from tetherdyn.mission.bands import Band, Fastest
    from tetherdyn.mission.dispersion_result import FastestPFail
    from tetherdyn.mission.optimize import Optimum

    band = Band(0.02, 0.75, 2653.8, 99517.6, 1.149, 0.176, 0.1105, 0.948, False)
    fastest = Fastest(0.75, 8.68e-4, 2653.8, math.radians(1), 0.774, 0.797, 0.75, 0.1105,
                      1459894, bands=[band] * 40, starts=35, stop_ramp=120.0, theta0=0.2)
    p_fail = FastestPFail(0.5, 5e-4, 4600.0, 0.01, 400, 0.0, (0.0, 0.0095), 0.52, 12,
                          dispersion={"samples": 400, "percentiles": {"a": list(range(99))}},
                          p_fail_max=0.01, p_fail=0.0, p_fail_ci=(0.0, 0.0095))
    n = np.zeros(500)
    optimum = Optimum(mission=MISSION, angle_error=0.0175, theta0=0.2,
                      fastest_exponential_theta0=0.2, t_reel=3000.0, amplitude_end=0.1,
                      amplitude_worst=0.15, tension_min=0.2, tension_max=2.0,
                      fastest_exponential_t_reel=5000.0, fastest_exponential_duration=5200.0,
                      fastest_exponential_stop_ramp=200.0, status="Solve_Succeeded",
                      iterations=40, success=True, time=n, length=n, speed=n, accel=n,
                      tension=n, theta=n, verification={"agree": True, "design_go": True})
    eq = equilibria(0.3)
    return {
        "Equilibria": (eq, "[Equilibrium(lower, unstable focus"),
        "Branches": (branches(np.linspace(-0.7, 0.7, 29)), "Branches(29 values of c~"),
        "PhasePortrait": (phase_portrait(0.3, n=5), "PhasePortrait(c~=0.3, equilibria="),
        "Amplification": (amplification([0.2], [3.0], hold=1.0), "Amplification(growth up"),
        "Band": (band, "Band(c~ from 0.02 to 0.75"),
        "Fastest": (fastest, "Fastest(fastest safe: t_r=2654 s at c~=0.75"),
        "FastestPFail": (p_fail, "FastestPFail(fastest: t_r=4600 s at c~=0.5"),
        "Optimum": (optimum, "Optimum(GO: t_r=3000 s"),
    }


def _dispersion_results() -> dict[str, tuple[object, str]]:
    """A dispersion's result types, each with the start of its repr."""
    import math

    from tetherdyn.mission.dispersion import dispersion
    from tetherdyn.mission.dispersion_sampling import Sigmas

    disp = dispersion(MISSION, 20, Sigmas(theta=math.radians(1)), 0)
    return {"Dispersion": (disp, f"Dispersion(P(fail)={disp.p_fail:.4g} of 20 samples"),
            "Outcomes": (disp.outcomes, "Outcomes(0 of 20 samples spin"),
            "Samples": (disp.data, "Samples(20 samples, theta0=<20 values>")}


NAMES = ("Equilibria", "Branches", "PhasePortrait", "Amplification", "Band", "Fastest",
         "FastestPFail", "Optimum")
DISPERSION_NAMES = ("Dispersion", "Outcomes", "Samples")


@pytest.fixture(scope="module")
def every():
    return _every_result()


@pytest.fixture(scope="module")
def dispersions():
    return _dispersion_results()


def _check_short_repr(obj, head):
    text = repr(obj)
    assert len(text) <= MAX_REPR, (len(text), text)
    assert text.startswith(head), text
    for leak in ("array(", "jacobian", "Band(c_tilde", "{'", "[0, 1, 2", "\n"):
        assert leak not in text, (leak, text)


@pytest.mark.parametrize("name", NAMES)
def test_every_result_type_has_a_short_repr_without_arrays(every, name):
    _check_short_repr(*every[name])


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
@pytest.mark.parametrize("name", DISPERSION_NAMES)
def test_every_dispersion_result_has_a_short_repr_without_arrays(dispersions, name):
    _check_short_repr(*dispersions[name])


def test_equilibria_are_a_list_with_a_notebook_view_types_first():
    eq = equilibria(0.3)
    assert isinstance(eq, list) and [e.branch for e in eq] == ["lower", "upper"]
    page = eq._repr_html_()
    assert page.index("lower: unstable focus; upper: saddle") < page.index("<table")
    assert "no equilibrium" in equilibria(0.8)._repr_html_() and equilibria(0.8) == []


def test_to_quantities_keeps_every_count_an_int(every):
    """Counts (evaluations, starts, nfev, status, sign changes) are numbers, not pint
    quantities; physical values are quantities of their unit."""
    import pint

    fastest = every["Fastest"][0]
    q = fastest.to_quantities()
    assert type(q["evaluations"]) is int and type(q["starts"]) is int
    assert isinstance(q["t_reel"], pint.Quantity) and q["t_reel"].units == "second"
    assert isinstance(q["bands"][0]["t_reel_low"], pint.Quantity)
    s = td.simulate(0.3, 10.0, 0.2, hold=20.0).to_quantities()
    assert type(s["sign_changes"]) is int and type(s["direction"]) is int
    assert isinstance(s["tension_min"], pint.Quantity)


def test_a_3d_run_shows_its_type_and_out_of_plane_amplitude(results):
    planar, spatial = results["simulate"], results["simulate 3-D"]
    page = spatial._repr_html_()
    assert "SpatialSimulationResult" in page and "out_of_plane_amplitude" in page
    assert page.index(spatial.state) < page.index("<table")
    assert "out_of_plane" not in planar._repr_html_() + repr(planar)
    assert repr(spatial).startswith(f"SpatialSimulationResult({spatial.state}, ")


# --------------------------------------------------------------------------- issue 25


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_a_controlled_design_and_a_fidelity_run_have_short_reprs_decision_first():
    from tetherdyn.fidelity import Manoeuvre, simulate_inertial
    from tetherdyn.mission.config import mission_from, preset
    from tetherdyn.mission.control_design import design_controlled

    tss = mission_from({**preset("tss-1r"), "amplitude_limit": "10 deg"})
    go = design_controlled(tss, "rate-damping", {"k": 0.6})
    tight = mission_from({**preset("tss-1r"), "amplitude_limit": "1 deg"})
    nogo = design_controlled(tight, "rate-damping", {"k": 0.6})  # ends at 7 deg
    assert go.go and not nogo.go
    run = simulate_inertial(Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0,
                                      length_initial=20e3, ratio=2.0, c=0.5, theta0=0.1,
                                      hold=0.5))
    for obj, head in ((go, "ControlledDesign(GO, control=rate-damping, gains=(k=0.6), "),
                      (nogo, "ControlledDesign(NO-GO: fails "),
                      (run, f"Trajectory({run.state}, model=inertial, ")):
        text = repr(obj)
        assert len(text) <= MAX_REPR and text.startswith(head), text
        for leak in ("array(", "{'", "\n"):
            assert leak not in text, (leak, text)
    assert "t_reel=" in repr(go) and " s," in repr(go)
    page = nogo._repr_html_()
    assert "#b30000" in page and page.index("NO-GO") < page.index("<table")
    assert go._repr_html_().index("GO") < go._repr_html_().index("<table")
    page = run._repr_html_()
    assert page.index(run.state) < page.index("<table") and " N<" in page
