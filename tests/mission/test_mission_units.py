"""Quantities in the mission API: a Mission from SI floats, unit strings and pint
quantities; results back as quantities; one bound shared by the design and the
higher-fidelity models; `validate` with physical rates and durations.

Reference values are worked by hand here from the constants below (not taken from the
code): mu = 3.986004418e14 m^3/s^2 and R_E = 6378137 m (WGS-84, as the model notes).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import pint
import pytest
from conftest import assert_one_error_line, invoke_cli

from tetherdyn.fidelity import Manoeuvre
from tetherdyn.mission import units
from tetherdyn.mission.design import design
from tetherdyn.mission.spec import Mission, check_mission

MU, R_E = 3.986004418e14, 6378137.0
SI = dict(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3, length_final=2e3,
          duration=3 * 3600.0)
#: The same mission in strings with units: 300 km, 100 t, 500 kg, 20 km, 2 km, 180 min.
TEXT = dict(altitude="300 km", mass_a="100 t", mass_b="500kg", length_initial="20 km",
            length_final="2000 m", duration="180 min")


def test_mission_from_strings_quantities_and_floats_is_the_same_si_mission():
    ureg = pint.UnitRegistry()  # a registry of the user's own, not the package's
    quantities = dict(altitude=ureg("300 km"), mass_a=ureg("100 t"), mass_b=500 * ureg.kg,
                      length_initial=ureg("20 km"), length_final=ureg("2 km"),
                      duration=3 * ureg.hour)
    ref = Mission(**SI, theta0=math.radians(12), omega0=math.radians(0.01))
    for given in (TEXT, quantities):
        m = Mission(**given, theta0="12deg", omega0=ureg("0.01 deg/s"))
        for key in ("altitude", "mass_a", "mass_b", "length_initial", "length_final",
                    "duration"):
            assert getattr(m, key) == pytest.approx(SI[key], rel=1e-15), key
            assert isinstance(getattr(m, key), float)
        assert m.theta0 == pytest.approx(12 * math.pi / 180, rel=1e-15)
        assert m.omega0 == pytest.approx(0.01 * math.pi / 180, rel=1e-15)
        assert m.to_quantities()["altitude"].to("km").magnitude == pytest.approx(300.0)
        assert replace(m, theta0=ref.theta0, omega0=ref.omega0) == ref


@pytest.mark.parametrize(("key", "value", "error", "words"), [
    ("altitude", "3 kg", ValueError, "altitude"),
    ("duration", "20 km", ValueError, "duration"),
    ("theta0", "1 m", ValueError, "theta0"),
    ("mass_b", True, TypeError, "mass_b"),
    ("length_final", [2e3], TypeError, "length_final"),
])
def test_mission_refuses_a_wrong_dimension_or_type_naming_the_field(key, value, error, words):
    with pytest.raises(error, match=words):
        Mission(**{**SI, key: value})


def test_array_quantity_is_refused():
    ureg = units.registry()
    with pytest.raises(TypeError, match="one number"):
        Mission(**{**SI, "altitude": ureg.Quantity([3e5, 4e5], "m")})


def test_to_quantities_carries_units_that_convert_to_hand_values():
    d = design(Mission(**TEXT, hold=0))
    q = d.to_quantities()
    r = R_E + 300e3
    omega = math.sqrt(MU / r**3)  # worked here: 1.1568736e-3 rad/s
    assert q["omega"].to("rad/s").magnitude == pytest.approx(omega, rel=1e-12)
    assert q["period"].to("min").magnitude == pytest.approx(2 * math.pi / omega / 60, rel=1e-12)
    assert q["mission"]["altitude"].to("km").magnitude == pytest.approx(300.0, rel=1e-15)
    # c = ln 10 / 10800 s; c~ = c / Omega is a pure number
    assert q["rate"].to("1/h").magnitude == pytest.approx(math.log(10) / 3, rel=1e-12)
    assert q["c_tilde"].dimensionless
    assert q["c_tilde"].magnitude == pytest.approx(math.log(10) / 10800 / omega, rel=1e-12)
    assert q["tension_min"].check("[force]") and q["stop_impulse"].check("[force] * [time]")
    # the old names stay one release, each with a DeprecationWarning naming its removal
    with pytest.warns(DeprecationWarning, match=r"Design\.c is .* 0\.2; use Design\.rate"):
        assert d.c == d.rate
    with pytest.warns(DeprecationWarning, match=r"Design\.omega .* 0\.2; use Design\.orbit_rate"):
        assert d.omega == d.orbit_rate
    assert d.summary()["c"] == d.rate


def test_design_units_map_covers_every_numeric_key_and_has_the_right_dimensions(run_cli):
    p = run_cli("design", "--preset", "tss-1r", "--json", check_rc=0)
    out = json.loads(p.stdout)
    from tetherdyn.mission.envelope import design_units

    assert units.missing_units(out, design_units()) == []
    ureg = units.registry()
    dims = {"tension": "[force]", "t_reel": "[time]", "period": "[time]",
            "altitude": "[length]", "mass": "[mass]"}
    for key, unit in out["units"].items():
        u = ureg.parse_units(unit)  # every unit is one pint reads
        for word, dim in dims.items():
            if word in key.rsplit(".", 1)[-1]:
                assert u.dimensionality == ureg.get_dimensionality(dim), (key, unit)
    assert out["units"]["theta0_window"] == "rad"
    assert out["units"]["mission.length_final"] == "m"


def test_design_and_validate_share_one_tether_length_bound():
    """A tether longer than 10 % of the orbit radius is refused by both, with the same
    words; one just inside is accepted by both (a high orbit keeps the ground out of it)."""
    alt = 20000e3
    r = R_E + alt
    for li, ok in ((0.12 * r, False), (0.09 * r, True)):
        mission = dict(altitude=alt, mass_a=1e5, mass_b=500.0, length_initial=li)
        if ok:
            check_mission(Mission(**mission, length_final=li / 10, duration=3600.0))
            Manoeuvre(**mission, ratio=10.0, c=0.2, theta0=0.1)
            continue
        with pytest.raises(ValueError, match="too long for the orbit radius") as a:
            check_mission(Mission(**mission, length_final=li / 10, duration=3600.0))
        with pytest.raises(ValueError, match="too long for the orbit radius") as b:
            Manoeuvre(**mission, ratio=10.0, c=0.2, theta0=0.1)
        assert str(a.value) == str(b.value)


def test_manoeuvre_from_the_design_mission_by_hand():
    m = Mission(**TEXT, theta0="5deg", omega0="0.01deg/s", hold="90 min", stop_ramp="2 min")
    for e in (0.0, 0.05):
        man = Manoeuvre.from_mission(m, eccentricity=e)
        a = (R_E + 300e3) / (1 - e)
        n = math.sqrt(MU / a**3)  # the mean motion, worked here
        assert man.c == pytest.approx(math.log(10) / (10800 * n), rel=1e-12)
        assert man.ratio == pytest.approx(10.0, rel=1e-15)
        assert man.omega0 == pytest.approx(math.radians(0.01) / n, rel=1e-12)
        assert man.hold == pytest.approx(5400 * n, rel=1e-12)
        assert man.stop_ramp == pytest.approx(120 * n, rel=1e-12)
        assert man.theta0 == pytest.approx(math.radians(5), rel=1e-15)
    # no theta0: the recommended start, the lower equilibrium sin(2 theta) = 4 c~ / 3
    man = Manoeuvre.from_mission(Mission(**TEXT))
    assert math.sin(2 * man.theta0) == pytest.approx(4 * man.c / 3, rel=1e-12)


VALIDATE = ["validate", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
            "--length-initial", "20km", "--theta0", "0.12", "--json"]


def test_validate_takes_physical_rates_and_durations():
    """--length-final/--duration/--omega0 with a unit/--hold with a unit give the run of
    the nondimensional --ratio/--c/--omega0/--hold worked by hand from the mean motion."""
    n = math.sqrt(MU / (R_E + 300e3) ** 3)
    ct, w, hold = math.log(10) / (3 * 3600 * n), math.radians(0.002) / n, 600 * n
    phys = invoke_cli(*VALIDATE, "--length-final", "2km", "--duration", "3h", "--omega0",
                      "0.002deg/s", "--hold", "10min", check_rc=0)
    nondim = invoke_cli(*VALIDATE, "--ratio", "10", "--c", repr(ct), "--omega0", repr(w),
                        "--hold", repr(hold), check_rc=0)
    a, b = json.loads(phys.stdout), json.loads(nondim.stdout)
    assert a["derived"]["c_tilde"] == pytest.approx(ct, rel=1e-12)
    assert a["derived"]["omega0"] == pytest.approx(w, rel=1e-12)
    assert a["derived"]["hold"] == pytest.approx(hold, rel=1e-12)
    # the inputs as given (issue 12)
    assert a["inputs"]["omega0"] == "0.002deg/s" and a["inputs"]["duration"] == "3h"
    # the same manoeuvre to ~1e-12 in c~: results agree far inside the models' own errors
    for key in ("theta_end_reduced", "theta_end_inertial", "tension_max_inertial"):
        assert a[key] == pytest.approx(b[key], rel=1e-8), key
    assert a["tetherdyn_version"] and a["units"]["theta_end_inertial"] == "rad"
    assert units.missing_units(a, dict(a["units"], **{"inputs.max_steps": "1"})) == []


@pytest.mark.parametrize(("args", "words"), [
    (("--ratio", "10", "--length-final", "2km", "--c", "0.2"), "exactly one of --ratio"),
    (("--ratio", "10"), "exactly one of --c, --rate, --duration"),
    (("--ratio", "10", "--c", "0.2", "--duration", "3h"), "exactly one of --c"),
    (("--ratio", "10", "--duration", "3 kg"), "--duration"),
    (("--ratio", "10", "--c", "0.2", "--omega0", "1 m"), "--omega0"),
])
def test_validate_input_errors_name_the_flag(args, words):
    p = invoke_cli(*VALIDATE, *args, check_rc=2)
    assert p.stderr.count("error:") == 1 and words in p.stderr


ELASTIC = ["validate", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
           "--length-initial", "20km", "--ratio", "2", "--c", "0.5", "--theta0", "0.1",
           "--hold", "0.5", "--elastic", "1e7N"]


def test_validate_text_summarises_slack_and_labels_the_elastic_model(monkeypatch):
    import copy

    from tetherdyn.fidelity import compare as fidelity_compare
    from tetherdyn.mission.units import format_quantity as fq
    from tetherdyn.reports import validate_text

    # The JSON and the text run below are the same comparison: run it once (deterministic;
    # its numbers are checked in tests/fidelity/test_fidelity.py), each run gets its own copy.
    real, memo = fidelity_compare.compare, {}

    def compare_once(m, *, progress=None, **kw):
        key = (m, tuple(sorted(kw.items())))
        if key not in memo:
            memo[key] = real(m, progress=progress, **kw)
        out, red, hi = memo[key]
        return copy.deepcopy(out), red, hi

    monkeypatch.setattr(fidelity_compare, "compare", compare_once)
    out = json.loads(invoke_cli(*ELASTIC, "--json", check_rc=0).stdout)
    text = invoke_cli(*ELASTIC, check_rc=0).stdout
    assert validate_text.render(out) == text.rstrip("\n")
    assert "_inertial" not in text and "inertial" not in text and "elastic" in text
    iv = out["slack_intervals_elastic"]  # tau; the summary's seconds worked here from them
    n = out["derived"]["mean_motion"]
    assert len(iv) >= 1 and out["slack_elastic"]["count"] == len(iv)
    row = next(line for line in text.splitlines() if line.startswith("elastic "))
    assert row.split()[1] == str(len(iv))
    assert fq(sum(b - a for a, b in iv) / n, "s") in row
    assert fq(iv[0][0] / n, "s") in row and fq(iv[-1][1] / n, "s") in row
    # the peak snap load is the largest tension once slack began: here the run's maximum
    assert fq(out["tension_max_elastic"], "N") in row
    assert not [k for k in out if k.endswith("_inertial")]  # labelled elastic (issue 12)
    assert "[" not in text and "None" not in text
    assert len(memo) == 1  # the text run was the JSON run's comparison


@pytest.mark.parametrize(("text", "dimension", "si"), [
    ("20 km", "length", 20e3), ("3h", "time", 10800.0), ("90 min", "time", 5400.0),
    ("0.01deg/s", "rate", math.radians(0.01)), ("1e-4 rad/s", "rate", 1e-4),
    ("2e-4 1/s", "frequency", 2e-4), ("2 Hz", "frequency", 2.0), ("10deg", "angle",
    math.radians(10)), ("0.2 rad", "angle", 0.2), ("2 t", "mass", 2e3),
    ("0.1 kN", "force", 100.0), ("10 km/h", "speed", 10 / 3.6),
    ("0.05 kN*s/m", "damping", 50.0), ("0.1 m/s**2", "acceleration", 0.1),
])
def test_documented_unit_forms_still_read(text, dimension, si):
    assert units.parse(text, dimension, "--x") == pytest.approx(si, rel=1e-15)


@pytest.mark.parametrize(("text", "dimension", "words"), [
    ("30000 km percent", "length", "pure number 'percent'"),
    ("300 km deg", "length", "by the angle 'degree'"),
    ("2 ppm h", "time", "pure number 'ppm'"),
    ("5 N count", "force", "pure number 'count'"),
    ("10 deg percent", "angle", "pure number 'percent'"),
    ("10 deg/rad", "angle", "ratio or power of angles"),
    ("1 deg*deg/s", "rate", "ratio or power of angles"),
    ("2e-4 rad/s", "frequency", "by the angle 'radian'"),
])
def test_a_unit_never_scales_a_quantity_by_a_pure_number(text, dimension, words):
    """Issue 30.8: '30000 km percent' was 300 km and '300 km deg' 5.236 km."""
    with pytest.raises(ValueError, match=words) as exc:
        units.parse(text, dimension, "--x")
    assert str(exc.value).startswith(f"--x: '{text}'") and "give a number with" in str(exc.value)
    ureg = units.registry()  # a quantity is held to the same rule
    with pytest.raises(ValueError, match=words):
        units.parse(ureg(text), dimension, "--x")


def test_a_dimensionless_factor_in_a_cli_option_is_one_error_line():
    for flag, text in (("--altitude", "30000 km percent"), ("--length-initial", "20 km deg")):
        args = list(VALIDATE)
        args[args.index(flag) + 1] = text
        assert_one_error_line(invoke_cli(*args, "--ratio", "10", "--c", "0.2"), flag)
