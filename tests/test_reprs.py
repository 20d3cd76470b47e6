"""Issue 29, the Python API's reprs as a class: every result's plain repr is at most 400
characters and starts with its verdict or type (no arrays, no Jacobians); its notebook repr
(``_repr_html_``) puts the decision first; ``to_quantities`` keeps counts as ints."""

from __future__ import annotations

import pytest

import tetherdyn as td
from tetherdyn.core.equilibria import equilibria
from tetherdyn.files.reprs import MAX_REPR
from tetherdyn.mission.design import Mission, design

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
