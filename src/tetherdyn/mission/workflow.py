"""The design workflow, one library call (:func:`run_design`): the nominal design or the
fastest safe reel-in (by start-angle error or by a probability of failure), the design at the
answer, a dispersion, the comparison of laws and the ``design --json`` envelope.

``tetherdyn design`` checks its flags, builds a :class:`DesignRequest`, calls
:func:`run_design` and writes and renders what it returns (:class:`DesignRun`); the report,
command table and ephemerides are written from the run by the command line, which owns the
files a user asked for.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable, Iterator
from typing import Any, Protocol

from tetherdyn.core import limits

from .spec import Mission

#: The deprecation of ``--p-spin-max`` (one release: on stderr and in the JSON ``warnings``).
P_SPIN_DEPRECATION = ("--p-spin-max is deprecated; use --p-fail-max (P(fail): a sample "
                      "spins, exceeds the amplitude limit, goes slack anywhere, the stop "
                      "included, or exceeds a reel limit); --p-spin-max keeps its old "
                      "meaning, P(spin) alone, for one release")


class Bar(Protocol):
    """A progress callback ``bar(done, total)`` that is closed when its job ends."""

    def __call__(self, done: int, total: int) -> None: ...  # pragma: no cover

    def close(self) -> None: ...  # pragma: no cover


class Reporter(Protocol):
    """How a workflow tells its caller what it is doing: a status around each step with no
    count, a progress bar for each counted scan, and warnings for the user."""

    def status(self, label: str) -> contextlib.AbstractContextManager[None]:
        ...  # pragma: no cover

    def bar(self, label: str) -> Bar: ...  # pragma: no cover

    def warn(self, message: str) -> None: ...  # pragma: no cover


class _SilentBar:
    def __call__(self, done: int, total: int) -> None:
        return None

    def close(self) -> None:
        return None


class Quiet:
    """The reporter that says nothing (the default of :func:`run_design`)."""

    @contextlib.contextmanager
    def status(self, label: str) -> Iterator[None]:
        yield

    def bar(self, label: str) -> Bar:
        return _SilentBar()

    def warn(self, message: str) -> None:
        return None


@dataclasses.dataclass(frozen=True)
class DesignRequest:
    """What ``tetherdyn design`` asks for, every input already checked.

    Attributes
    ----------
    mission : Mission
        The mission (its layers merged).
    angle_error : float
        Start-angle error the design must tolerate (rad).
    fastest : bool
        Search the shortest safe reel-in instead of designing the mission's.
    p_target : float or None
        With ``fastest``: the largest P (95 % upper bound) over the dispersion's sigmas,
        instead of the angle-error search; None: the angle-error search.
    by_fail : bool
        The P target bounds P(fail) (True) or, deprecated, P(spin) alone (False).
    dispersion : tuple or None
        ``(samples, Sigmas, seed)`` of the dispersion (samples None: only the P search's).
    compare_laws : bool
        The design with every length law side by side.
    max_steps : float
        Integrator steps of each trajectory.
    layers : tuple of (str, dict)
        The input layers, echoed in the envelope.
    preset : str or None
        The preset's name, if one was used.
    """

    mission: Mission
    angle_error: float
    fastest: bool = False
    p_target: float | None = None
    by_fail: bool = True
    dispersion: tuple[Any, ...] | None = None
    compare_laws: bool = False
    max_steps: float = limits.SIMULATE_MAX_STEPS
    layers: tuple[tuple[str, dict[str, Any]], ...] = ()
    preset: str | None = None

    @property
    def nominal_angle_error(self) -> float | None:
        """The angle error of the nominal design: none for a search by probability (its
        starts are the samples')."""
        return None if self.fastest and self.p_target is not None else self.angle_error


@dataclasses.dataclass(frozen=True)
class DesignRun:
    """What :func:`run_design` returns.

    Attributes
    ----------
    out : dict
        The ``design --json`` object, its envelope complete (without the ``warnings`` that
        a JSON printer adds, and without the files written after the run).
    design : Design
        The design flown: the nominal one, or the design at the fastest answer.
    mission : Mission
        The mission flown (with ``fastest``: the answer's duration and stop).
    fastest : object or None
        The search's answer (``Fastest``, ``FastestPFail`` or ``FastestPSpin``).
    dispersion : object or None
        The dispersion (``Dispersion``), if asked for.
    """

    out: dict[str, Any]
    design: Any
    mission: Mission
    fastest: Any = None
    dispersion: Any = None


def run_design(request: DesignRequest, reporter: Reporter | None = None) -> DesignRun:
    """The design workflow of ``tetherdyn design``, every step a library call.

    Parameters
    ----------
    request : DesignRequest
        The checked inputs.
    reporter : Reporter or None
        Status, progress and warnings (None: :class:`Quiet`).

    Returns
    -------
    DesignRun
        The JSON object and the objects behind it.

    Examples
    --------
    >>> from tetherdyn.mission.config import preset
    >>> run = run_design(DesignRequest(Mission(**preset("tss-1r"), hold=0), angle_error=0.0,
    ...                                layers=(("preset tss-1r", preset("tss-1r")),),
    ...                                preset="tss-1r"))
    >>> run.out["decision"]["basis"], run.out["inputs"]["preset_source"]
    ('nominal', 'Stone & Bonifazi, GRL 25(4) 1998')
    """
    from .decision import compare_laws
    from .design import design as run
    from .envelope import envelope

    report = Quiet() if reporter is None else reporter
    mission, fast = request.mission, None
    if request.fastest:
        fast, found = _search(request, report)
        d, mission = _design_at_answer(request, fast, report)
        out = {**d.summary(), "fastest": found}
        found["nominal_checks"] = _nominal_checks(mission, fast, d, request)
    else:
        with report.status("design: the nominal reel-in, start window and stop ramp"):
            d = run(mission, angle_error=request.nominal_angle_error,
                    max_steps=request.max_steps)
        out = d.summary()
    disp = _dispersion(request, d, report)
    if disp is not None:
        out["dispersion"] = disp.summary()
    if request.compare_laws:
        with report.status("compare-laws: the design with the other law"):
            out["compare_laws"] = compare_laws(d, max_steps=request.max_steps)
    envelope(out, layers=list(request.layers), preset=request.preset, options=dict(
        fastest=request.fastest, compare_laws=request.compare_laws,
        p_spin_max=request.p_target, max_steps=request.max_steps,
        angle_error=request.angle_error))
    return DesignRun(out=out, design=d, mission=mission, fastest=fast, dispersion=disp)


def _search(request: DesignRequest, report: Reporter) -> tuple[Any, dict[str, Any]]:
    """The fastest search (by angle error, or by P(fail) / P(spin) over the samples) and its
    JSON object."""
    if request.p_target is None:
        from .search import fastest

        fast = _with_bar(report, "fastest: c~ scan",
                         lambda bar: fastest(request.mission, request.angle_error,
                                             progress=bar))
        return fast, fast.summary()
    from .dispersion import fastest_p_fail, fastest_p_spin

    n, sig, seed = request.dispersion or (None, None, 0)
    if not request.by_fail:
        report.warn(P_SPIN_DEPRECATION)
    search = fastest_p_fail if request.by_fail else fastest_p_spin
    fast = _with_bar(report, f"fastest: P({'fail' if request.by_fail else 'spin'}) scan of c~",
                     lambda bar: search(request.mission, request.p_target, sig, seed,
                                        samples=n, progress=bar))
    found = dataclasses.asdict(fast)
    if not request.by_fail:  # hoisted into the JSON's top-level warnings
        found["warnings"] = [P_SPIN_DEPRECATION]
    return fast, found


def _with_bar(report: Reporter, label: str, job: Callable[[Bar], Any]) -> Any:
    """``job(bar)`` with a progress bar that is closed however the job ends."""
    bar = report.bar(label)
    try:
        return job(bar)
    finally:
        bar.close()


def _design_at_answer(request: DesignRequest, fast: Any, report: Reporter
                      ) -> tuple[Any, Mission]:
    """The design at the search's answer, its plan the answer's: its duration and its stop.

    A designed stop stays designed (the design's plan at the answer is the search's); a
    search by probability sized the ramp for its samples, which the answer flies.
    """
    from .design import design as run

    mission = request.mission
    auto = mission.stop_ramp == "auto"
    by_p = request.p_target is not None
    ramp = None if auto and not by_p else getattr(fast, "stop_ramp", None)
    answer = dataclasses.replace(mission, duration=fast.t_reel, rate=None,
                                 **({} if ramp is None else {"stop_ramp": ramp}))
    with report.status("fastest: the design at the answer"):
        d = run(answer, angle_error=request.nominal_angle_error, max_steps=request.max_steps)
    if auto and by_p:
        d = dataclasses.replace(d, stop_ramp_designed=True)
    return d, answer


def _nominal_checks(answer: Mission, fast: Any, d: Any, request: DesignRequest
                    ) -> dict[str, Any]:
    """The nominal checks at the fastest answer (:func:`~.decision.nominal_checks`)."""
    from .decision import nominal_checks

    return nominal_checks(answer, fast.t_reel, at=d, angle_error=request.nominal_angle_error)


def _dispersion(request: DesignRequest, d: Any, report: Reporter) -> Any:
    """The dispersion of the plan flown, or None without ``--dispersion N``."""
    if request.dispersion is None or request.dispersion[0] is None:
        return None
    from .dispersion import dispersion

    with report.status(f"dispersion: {request.dispersion[0]} samples"):
        return dispersion(d.flown_mission, *request.dispersion)
