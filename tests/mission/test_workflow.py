"""The design workflow as one library call (``tetherdyn.mission.workflow.run_design``, what
``tetherdyn design`` calls; issue 24: "cli/ calls one library workflow per command").

The command's contract (flags, messages, exit codes, JSON keys) is guarded by the design
tests (tests/test_design*.py, test_fastest*.py, test_dispersion*.py, ...); here: the library
call needs no command line, tells its reporter each step, and flies the fastest answer's
duration. The numbers themselves are checked against independent references in those files.
"""

import contextlib
import subprocess
import sys
from dataclasses import replace

from tetherdyn.mission.bands import Fastest
from tetherdyn.mission.config import preset
from tetherdyn.mission.spec import Mission
from tetherdyn.mission.workflow import DesignRequest, Quiet, run_design

TSS = preset("tss-1r")


class Recorder:
    """A reporter that keeps what it was told."""

    def __init__(self):
        self.said = []

    @contextlib.contextmanager
    def status(self, label):
        self.said.append(("status", label))
        yield

    def bar(self, label):
        self.said.append(("bar", label))
        return Quiet().bar(label)

    def warn(self, message):
        self.said.append(("warn", message))


def test_the_workflow_imports_no_command_line():
    # a fresh interpreter: the test process itself has imported click for other tests
    code = ("import sys, tetherdyn.mission.workflow; "
            "print('click' in sys.modules, 'tetherdyn.cli' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.split() == ["False", "False"]


def test_a_nominal_design_reports_its_steps_and_completes_the_envelope():
    rec = Recorder()
    given = dict(TSS, hold=0)
    run = run_design(DesignRequest(Mission(**given), angle_error=0.0,
                                   layers=(("preset tss-1r", given),), preset="tss-1r"), rec)
    assert rec.said == [("status", "design: the nominal reel-in, start window and stop ramp")]
    assert run.fastest is None and run.dispersion is None and run.mission == Mission(**given)
    # the envelope's keys, and the decision is the design's own verdict
    assert {"tetherdyn_version", "inputs", "decision", "units"} <= run.out.keys()
    assert run.out["decision"]["go"] == run.design.go
    assert run.out["inputs"]["preset"] == "tss-1r"


def test_the_fastest_answer_is_flown_at_its_duration(monkeypatch):
    """With a search stubbed (its own tests: tests/test_fastest*.py), the design rendered
    is the one at the answer's duration, with the search's object under "fastest"."""
    from tetherdyn.mission import decision
    from tetherdyn.mission import design as design_module

    given = dict(TSS, hold=0)
    base = Mission(**given)
    nominal = design_module.design(base, angle_error=0.01)
    answer_t = 0.8 * nominal.t_reel

    found = Fastest(c_tilde=nominal.c_tilde / 0.8, rate=nominal.rate / 0.8, t_reel=answer_t,
                    angle_error=0.01, worst_amplitude=0.1, amplitude_margin=0.05,
                    next_c_tilde=nominal.c_tilde / 0.79, tension_min=1.0, evaluations=10,
                    bands=[], starts=3)
    flown = []
    monkeypatch.setattr("tetherdyn.mission.search.fastest", lambda m, err, progress=None: found)
    monkeypatch.setattr(design_module, "design",
                        lambda m, **kw: flown.append(m) or replace(nominal, t_reel=m.duration))
    monkeypatch.setattr(decision, "nominal_checks", lambda *a, **kw: {"go": True, "failed": []})
    rec = Recorder()
    run = run_design(DesignRequest(base, angle_error=0.01, fastest=True,
                                   layers=(("flags", given),)), rec)
    assert [m.duration for m in flown] == [answer_t] and flown[0].rate is None
    assert run.mission.duration == answer_t and run.design.t_reel == answer_t
    assert run.out["fastest"]["t_reel"] == answer_t
    assert run.out["fastest"]["nominal_checks"] == {"go": True, "failed": []}
    assert rec.said == [("bar", "fastest: c~ scan"),
                        ("status", "fastest: the design at the answer")]
