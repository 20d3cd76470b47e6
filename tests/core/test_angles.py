"""The one angle parser: every suffix, case and spacing, against math.radians; bad text is
refused with a message that names it. The command line and the 3-D sweep's --phi0 lists use
it (one check each that they agree)."""

import math

import pytest

from tetherdyn.core.checks import parse_angle
from tetherdyn.maps.spatial_inputs import parse_angles


@pytest.mark.parametrize(("text", "expected"), [
    ("12deg", math.radians(12.0)), (" -7.5 DEG ", math.radians(-7.5)), ("0.25rad", 0.25),
    ("1e-3", 1e-3), ("90 deg", math.pi / 2), ("0", 0.0)])
def test_parse_angle(text, expected):
    assert parse_angle(text) == pytest.approx(expected, rel=1e-15, abs=0.0)


@pytest.mark.parametrize("text", ["", "deg", "12 degrees", "nan", "-inf deg", "1,5", "2degrad"])
def test_bad_angles_are_refused_naming_the_text(text):
    with pytest.raises(ValueError, match="angle") as e:
        parse_angle(text)
    assert repr(text) in str(e.value)


def test_command_line_and_sweep_lists_agree(run_cli):
    assert parse_angles("--phi0", "3deg, 0.1") == [parse_angle("3deg"), 0.1]
    bad = run_cli("simulate", "--ratio", "10", "--c", "0.3", "--theta0", "12 degrees")
    assert bad.exit_code == 2 and "'12 degrees' is not an angle" in bad.stderr


def test_angle_grids_and_their_errors():
    import numpy as np

    np.testing.assert_allclose(parse_angles("--phi0", "0:2deg:3"), np.radians([0, 1, 2]),
                               rtol=1e-15)
    for text, needle in [("1:2:0", "N in '1:2:0' must be an integer from 1"),
                         ("1:2:x", "N in '1:2:x' must be"), ("1:2", "must be A:B:N"),
                         ("1deg, x", "'x' is not an angle")]:
        with pytest.raises(ValueError, match=needle):
            parse_angles("--phi0", text)
