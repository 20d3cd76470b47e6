"""The option factories that simulate, validate and equilibria share (cli/options.py)."""

from __future__ import annotations

import json
import math

import pytest
from click.testing import CliRunner

from tetherdyn.cli import cli

VALIDATE = ["validate", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
            "--length-initial", "20km", "--ratio", "2", "--c", "0.5"]


def test_simulate_reads_theta0_in_degrees_and_echoes_radians() -> None:
    r = CliRunner().invoke(cli, ["simulate", "--c", "0.3", "--ratio", "2", "--theta0",
                                 "12deg", "--json"])
    assert r.exit_code == 0, r.output
    # 12 deg by hand: 12 * pi / 180 rad
    assert json.loads(r.output)["theta0"] == pytest.approx(12 * math.pi / 180, rel=1e-15)


@pytest.mark.parametrize("args", [["simulate", "--c", "0.3", "--ratio", "2"], VALIDATE],
                         ids=["simulate", "validate"])
@pytest.mark.parametrize(("extra", "said"), [
    (["--theta0", "north"], "'north' is not an angle"),
    (["--theta0", "0.1", "--phi-rate0", "fast"], "'fast' is not an angle"),
    ([], "--theta0"),
], ids=["theta0", "phi-rate0", "missing"])
def test_a_bad_shared_option_is_one_error_line_and_exit_2(args: list[str], extra: list[str],
                                                          said: str) -> None:
    r = CliRunner().invoke(cli, [*args, *extra])
    assert r.exit_code == 2
    lines = [ln for ln in r.output.splitlines() if ln.strip()]
    assert said in r.output and sum(ln.startswith("error:") for ln in lines) == 1, r.output


def test_equilibria_json_help_keeps_its_own_sentence() -> None:
    r = CliRunner().invoke(cli, ["equilibria", "--help"])
    assert r.exit_code == 0
    assert "Eigenvalues are [real, imaginary] pairs, per unit tau." in " ".join(r.output.split())
