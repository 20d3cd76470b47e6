"""The explorer's trajectory panel: a clicked (or typed) cell simulated with
:func:`tetherdyn.simulate`, drawn as the phase plane, theta(tau), the tension with its slack
intervals, the dumbbell animation, the verdict and the CLI's summary table.

:class:`TrajectoryPanel` is a mixin of :class:`tetherdyn.explore.app.Explorer`: it reads the
session's cell inputs, the map's parameters (``params``), the map panel's ``cell_src`` and the
exports' trajectory buttons.
"""

from __future__ import annotations

import html
import math
from typing import Any

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, Range1d, Span
from bokeh.plotting import figure

from tetherdyn.core import checks as _checks

from . import work
from .inputs import CONTROL_HOLD, angle, fmt, number
from .map_panel import STATE_COLOURS

#: The summary tab's rows: key -> (what it is, its unit). Units: "rad" (shown in rad and
#: deg), "tau" (nondimensional time, Omega t), "rate" (d/dtau), "tension" (T / (m_bar Omega^2
#: L_i)), "length" (L / L_i), "1" (a pure number), "text", "yes/no", "count".
SUMMARY_ROWS: dict[str, tuple[str, str]] = {
    "control": ("controller", "text"), "gains": ("gains", "text"),
    "c": ("reel rate c~ = c / Omega", "1"), "ratio": ("length ratio R = L_i / L_f", "1"),
    "law": ("length law", "text"), "theta0": ("start angle theta0", "rad"),
    "omega0": ("start rate omega0", "rate"), "tau_reel": ("reel-in time tau_r", "tau"),
    "hold": ("hold after the reel-in", "tau"), "theta_end": ("end angle", "rad"),
    "omega_end": ("end rate", "rate"), "energy": ("energy E at the end", "1"),
    "margin": ("margin E - 3/2 (< 0 librates)", "1"), "state": ("verdict", "text"),
    "state_sign_change": ("verdict of the sign-change test", "text"),
    "amplitude": ("final amplitude", "rad"),
    "length_end": ("length at the end of the reel-in", "length"),
    "length_final": ("length at the end", "length"),
    "tension_min": ("least tension", "tension"), "tension_max": ("greatest tension", "tension"),
    "tension_saturated": ("time at a tension limit", "tau"),
    "reel_speed_min": ("least reel speed L~'", "rate"),
    "reel_speed_max": ("greatest reel speed L~'", "rate"),
    "reel_accel_min": ("least reel acceleration L~''", "accel"),
    "reel_accel_max": ("greatest reel acceleration L~''", "accel"),
    "slack": ("slack (tension <= 0)", "yes/no"), "stop_ramp": ("stop ramp D", "tau"),
    "stop_impulse": ("stop impulse", "rate"), "stop_slack": ("stop needs a push", "yes/no"),
    "tumbled": ("tumbled (passed +-90 deg)", "yes/no"),
    "finished": ("reel reached the final length", "yes/no"),
    "nfev": ("right-hand side evaluations", "count"), "message": ("integrator", "text")}
#: Units of the nondimensional kinds (the model notes' scales).
SCALES = {"tau": "(tau = Omega t)", "rate": "(per unit tau)", "accel": "(per unit tau^2)",
          "tension": "m_bar Omega^2 L_i", "length": "L_i", "1": "(nondimensional)"}
#: Significant figures of the summary tab (the JSON and CSV exports keep them all).
SUMMARY_DIGITS = 4
#: What the verdict pane says while a clicked cell's hold is flown (its verdict, the
#: reel-in's end, and the reel-in are shown first), and if that run then fails.
PENDING = "the hold is being flown (the reel-in is shown)"
HOLD_FAILED = "the hold was not flown (the error above)"


def quantity(value: Any, unit: str) -> str:
    """One value of the summary tab with its unit (:data:`SUMMARY_ROWS`' kinds).

    Examples
    --------
    >>> from tetherdyn.explore.trajectory_panel import quantity
    >>> quantity(0.7154990436957795, "rad"), quantity(7.675283643313486, "tau")
    ('0.7155 rad (41°)', '7.675 (tau = Omega t)')
    >>> quantity(True, "yes/no"), quantity(2305, "count"), quantity({"k": 0.6}, "text")
    ('yes', '2305', 'k = 0.6')
    """
    from tetherdyn.mission.units import format_quantity

    if unit == "yes/no":
        return "yes" if value else "no"
    if isinstance(value, dict):
        return ", ".join(f"{k} = {v:g}" for k, v in value.items())
    if unit in ("text", "count") or isinstance(value, str) or value is None:
        return "—" if value is None else str(value)
    if unit == "rad":
        return format_quantity(float(value), "rad", SUMMARY_DIGITS)
    return f"{format_quantity(float(value), '1', SUMMARY_DIGITS)} {SCALES[unit]}"


class ControlledRun:
    """A clicked cell flown with a feedback law (:func:`tetherdyn.maps.control.fly_controlled`),
    with the attributes the trajectory panel and the exports read.

    Examples
    --------
    >>> from tetherdyn.explore.trajectory_panel import ControlledRun
    >>> from tetherdyn.maps.control import fly_controlled
    >>> r = ControlledRun(*fly_controlled(0.3, 10.0, 0.2, "rate-damping", {"k": 0.6}))
    >>> r.state, int(r.phase.max()), round(r.amplitude, 4)
    ('oscillating', 1, 0.2052)
    """

    def __init__(self, summary: dict[str, Any], series: dict[str, Any]) -> None:
        from tetherdyn.core.model import amplitude

        self._summary, self.series = summary, series
        for key in ("c", "ratio", "law", "theta0", "omega0", "hold", "stop_ramp",
                    "energy", "tau_reel", "slack", "tumbled", "control", "gains"):
            setattr(self, key, summary[key])
        self.state = str(summary["state"]).replace("_", " ")  # the map's names
        for key in ("tau", "theta", "omega", "length", "tension"):
            setattr(self, key, np.asarray(series[key]))
        self.phase = (self.tau > self.tau_reel).astype(np.int8)
        amp = float(amplitude(self.energy))
        self.amplitude = None if self.state != "oscillating" else amp
        self.state_sign_change = None
        taut = self.tension > 0.0  # the slack intervals: runs of steps without tension
        edges = np.flatnonzero(np.diff(np.r_[0, (~taut).astype(np.int8), 0]))
        self.slack_intervals = [(float(self.tau[a]), float(self.tau[min(b, self.tau.size - 1)]))
                                for a, b in zip(edges[::2], edges[1::2], strict=True)]

    def summary(self) -> dict[str, Any]:
        """The run's figures (:func:`~tetherdyn.maps.control.fly_controlled`'s summary)."""
        return {**self._summary, "state": self.state}


class TrajectoryPanel:
    """The clicked cell's retrieval (a mixin of :class:`~tetherdyn.explore.app.Explorer`).

    Examples
    --------
    >>> from tetherdyn.explore.app import Explorer
    >>> from tetherdyn.explore.trajectory_panel import TrajectoryPanel
    >>> issubclass(Explorer, TrajectoryPanel)
    True
    """

    def run_cell(self) -> None:
        """Simulate the cell in the cell inputs and draw its trajectory.

        ``simulate`` runs on :data:`~tetherdyn.explore.work.CELLS` with the explorer's cap
        (:data:`~tetherdyn.explore.work.CELL_MAX_STEPS`), never on the server's event loop;
        a newer cell of this session supersedes it (it stops at its next progress report).

        Returns
        -------
        None
            The trajectory arrives on the page later; a bad cell or hold shows in the
            error pane.
        """
        if self._setting_cell or not self._ready or self.ds is None:
            return
        if not (self.w_cell_c.value and self.w_cell_th.value):
            return
        p = self.params
        try:
            c = number("cell c~", self.w_cell_c.value)
            th = angle("cell theta0", self.w_cell_th.value)
            if "control" in p and p["control"] is not None:
                from tetherdyn.core.control import TENSION, get_controller

                # a tension law's verdict is E after the map's hold: the same hold here
                hold = CONTROL_HOLD if get_controller(p["control"]).kind == TENSION else (
                    _checks.nonnegative("hold shown", number("hold shown",
                                                             self.w_traj_hold.value)))
            elif p.get("criterion") == "sign-change":
                hold = _checks.positive("hold", number("hold", p["hold"]))
            else:
                hold = _checks.nonnegative("hold shown", number("hold shown",
                                                                self.w_traj_hold.value))
            args = (c, number("R", p["ratio"]), th, number("omega0", p["omega0"]))
            kw = {"hold": hold, "law": str(p.get("law", "exponential")),
                  "stop_ramp": number("stop ramp", p.get("stop_ramp", 0.0))}
            if p.get("control") is not None:
                kw.update(control=p["control"], gains=p["gains"])
        except (ValueError, TypeError) as exc:
            self.show_error(str(exc))
            return
        # the energy verdict is the reel-in's end: it (and the reel-in) can be shown before
        # the hold is flown; the sign-change test's verdict is the hold's
        early = ("control" not in kw and p.get("criterion") != "sign-change"
                 and hold > 0.0)
        self.cell_generation += 1
        gen = self.cell_generation
        work.CELLS.submit((self, "cell"), lambda: self._simulate(gen, args, kw, early))

    def _simulate(self, gen: int, args: tuple[float, ...], kw: dict[str, Any],
                  early: bool = False) -> None:
        """Run the cell (``early``: first its reel-in alone, shown at once, then the whole
        run with the hold, which replaces it)."""
        from tetherdyn.dynamics.trajectory import simulate

        try:
            if "control" in kw:
                from tetherdyn.maps.control import fly_controlled

                c, ratio, th, om = args
                r = ControlledRun(*fly_controlled(c, ratio, th, kw.pop("control"),
                                                  kw.pop("gains"), omega0=om, **kw))
            else:
                check = work.check(lambda: self.cell_generation, gen)
                if early:
                    reel = simulate(*args, **{**kw, "hold": 0.0},
                                    max_steps=work.CELL_MAX_STEPS, progress=check)
                    self._later(lambda: self._show_cell(gen, reel, partial=kw["hold"]))
                r = simulate(*args, **kw, max_steps=work.CELL_MAX_STEPS, progress=check)
        except work.Superseded:
            return
        except Exception as exc:  # a bad cell (ValueError) or worse: shown in the page
            message = work.page_message(exc) if isinstance(exc, (ValueError, TypeError)) else (
                f"internal error: {type(exc).__name__}: {exc}")
            self._later(lambda: self._cell_failed(gen, message))
            return
        self._later(lambda: self._show_cell(gen, r))

    def _cell_failed(self, gen: int, message: str) -> None:
        if gen == self.cell_generation:
            self.show_error(message)
            if self._partial is not None and self._partial[0] == gen:  # its reel-in shown
                _, reel, hold = self._partial
                self.verdict.object = self._verdict_html(reel, hold,
                                                         ("td-hold-failed", HOLD_FAILED))
                self.summary.object = ""

    def _show_cell(self, gen: int, r: Any, partial: float | None = None) -> None:
        """Draw the run ``r`` of cell generation ``gen`` (``partial``: the hold of the whole
        run to follow, ``r`` its reel-in only: the verdict is final, the hold's figures are
        not yet; the worker hands both over in order, through :meth:`_later`)."""
        if gen != self.cell_generation:
            return  # superseded
        self._partial = None if partial is None else (gen, r, partial)
        self.built()
        with pn.io.hold(self.doc):
            self.clear_error()
            self.result = r if partial is None else None
            self._draw_trajectory(r, partial)
            self._update_url()

    def _build_verdict(self) -> None:
        """The cell's verdict pane (in the first page; the plots follow it)."""
        self.verdict = pn.pane.HTML("click a cell of the map (or type one above)",
                                    css_classes=["td-verdict"], width=400, height=110)

    def _build_trajectory(self) -> None:
        opts = {"width": 400, "height": 230, "tools": "pan,wheel_zoom,box_zoom,reset,save"}
        self.reel_src = ColumnDataSource({"tau": [], "theta": [], "omega": [], "tension": []})
        self.hold_src = ColumnDataSource({"tau": [], "theta": [], "omega": [], "tension": []})
        self.slack_src = ColumnDataSource({"left": [], "right": []})
        phase = figure(title="phase plane", x_axis_label="theta (rad)",
                       y_axis_label="d theta / d tau", **opts)
        theta = figure(title="theta(tau)", x_axis_label="tau = Omega t",
                       y_axis_label="theta (rad)", **opts)
        tension = figure(title="tension (slack shaded)", x_axis_label="tau = Omega t",
                         y_axis_label="T / (m_bar Omega^2 L_i)", x_range=theta.x_range, **opts)
        for src, dash, colour, label in ((self.reel_src, "solid", "#1f77b4", "reel-in"),
                                         (self.hold_src, "dashed", "#ff7f0e", "hold")):
            style = {"source": src, "line_dash": dash, "line_width": 1.6, "color": colour,
                     "legend_label": label}
            phase.line("theta", "omega", **style)
            theta.line("tau", "theta", **style)
            tension.line("tau", "tension", **style)
        tension.quad(left="left", right="right", bottom=-1e6, top=1e6, source=self.slack_src,
                     fill_color="#d9534f", fill_alpha=0.25, line_alpha=0.0,
                     legend_label="slack")
        tension.add_layout(Span(location=0.0, dimension="width", line_color="#d9534f",
                                line_dash="dotted"))
        self.stop_spans = [Span(location=0.0, dimension="height", line_color="grey",
                                line_dash="dotted", visible=False) for _ in range(2)]
        theta.add_layout(self.stop_spans[0])
        tension.add_layout(self.stop_spans[1])
        for f in (phase, theta, tension):
            f.legend.location = "top_right"
            f.legend.label_text_font_size = "8pt"
            f.legend.background_fill_alpha = 0.5
        self.traj_figs = (phase, theta, tension)
        self._build_animation()
        # Fixed sizes: a new trajectory then redraws these panes without a page re-layout;
        # the summary scrolls within the plots' height.
        self.summary = pn.pane.HTML("", css_classes=["td-summary"], width=400, height=280,
                                    styles={"overflow-y": "auto"})

    def _build_animation(self) -> None:
        """The dumbbell in the orbital frame (local vertical up), played in the browser."""
        self.anim_src = ColumnDataSource({"tau": [], "theta": [], "length": []})
        self.rod_src = ColumnDataSource({"x": [0.0, 0.0], "y": [-0.5, 0.5]})
        fig = figure(title="dumbbell (orbital frame, L / L_i)", width=400, height=250,
                     x_range=Range1d(-0.6, 0.6), y_range=Range1d(-0.6, 0.6),
                     x_axis_label="along-track", y_axis_label="local vertical",
                     tools="reset,save", match_aspect=True)
        fig.line("x", "y", source=self.rod_src, line_width=2, color="#555555")
        fig.scatter("x", "y", source=self.rod_src, size=10, color="#1f77b4")
        fig.add_layout(Span(location=0.0, dimension="height", line_color="#bbbbbb",
                            line_dash="dotted"))
        self.player = pn.widgets.Player(name="tau", start=0, end=1, value=0, interval=40,
                                        loop_policy="once", width=380, show_value=False)
        # Each frame puts the rod at theta(tau) with the length L(tau) the simulation gives
        # (symmetric about the centre of mass: the page does not know the masses).
        self.player.jscallback(args={"anim": self.anim_src, "rod": self.rod_src}, value="""
            const i = Math.min(cb_obj.value, anim.data.tau.length - 1);
            if (i < 0) { return; }
            const th = anim.data.theta[i], half = anim.data.length[i] / 2;
            rod.data = {x: [-half * Math.sin(th), half * Math.sin(th)],
                        y: [-half * Math.cos(th), half * Math.cos(th)]};""")
        self.anim_fig = fig

    def _draw_trajectory(self, r: Any, partial: float | None = None) -> None:
        """Draw ``r`` (``partial``: the hold of the run it is the reel-in of)."""
        hold = r.hold if partial is None else partial
        # the files are the whole run's
        self.dl_csv.disabled = self.dl_json.disabled = partial is not None
        step = max(1, r.tau.size // 600)  # at most ~600 frames
        self.anim_src.data = {"tau": r.tau[::step], "theta": r.theta[::step],
                              "length": r.length[::step]}
        self.player.param.update(end=max(1, len(r.tau[::step]) - 1), value=0)
        half = 0.5 * float(r.length[0])
        self.rod_src.data = {"x": [-half * math.sin(r.theta0), half * math.sin(r.theta0)],
                             "y": [-half * math.cos(r.theta0), half * math.cos(r.theta0)]}
        for tag, src in ((0, self.reel_src), (1, self.hold_src)):
            m = r.phase == tag
            if tag == 1 and np.any(m):  # join the dashed hold to the end of the reel-in
                m = m | (np.arange(m.size) == np.argmax(m) - 1)
            src.data = {"tau": r.tau[m], "theta": r.theta[m], "omega": r.omega[m],
                        "tension": r.tension[m]}
        self.slack_src.data = {"left": [a for a, _ in r.slack_intervals],
                               "right": [b for _, b in r.slack_intervals]}
        t_min, t_max = float(np.min(r.tension)), float(np.max(r.tension))
        pad = 0.05 * max(t_max - t_min, 1e-9)
        tens_fig = self.traj_figs[2]
        tens_fig.y_range.update(start=min(t_min, 0.0) - pad, end=t_max + pad)
        for s in self.stop_spans:
            s.location, s.visible = r.tau_reel, True
        self.cell_src.data = {"x": [r.theta0], "y": [r.c]}
        self.verdict.object = self._verdict_html(
            r, hold, None if partial is None else ("td-pending", PENDING))
        if partial is not None:
            self.summary.object = "<p class='td-pending'>the hold is being flown…</p>"
            return
        s = r.summary()
        rows = [(k, label, quantity(s[k], unit)) for k, (label, unit) in SUMMARY_ROWS.items()
                if k in s]
        self.summary.object = ("<table class='td-table' style='font-size:0.8em'>" + "".join(
            f"<tr><td>{html.escape(label)}</td><td class='td-v-{k}'>{html.escape(text)}</td>"
            "</tr>" for k, label, text in rows) + "</table>")

    def _verdict_html(self, r: Any, hold: float, note: tuple[str, str] | None) -> str:
        """The verdict pane of run ``r`` flown with ``hold``: the verdict, then the hold's
        slack and tumbling, or ``note`` (css class, text) in their place, and the command."""
        amp = "—" if r.amplitude is None else f"{math.degrees(r.amplitude):.6g} deg"
        colour = STATE_COLOURS[0] if r.state == "oscillating" else STATE_COLOURS[2]
        extra = ""
        if r.state_sign_change is not None:
            extra = (f"; sign-change test: <span class='td-sign-state'>"
                     f"{html.escape(str(r.state_sign_change))}</span>")
        command = (f"tetherdyn simulate --c {r.c!r} --ratio {r.ratio!r} --theta0 {r.theta0!r}"
                   f" --omega0 {r.omega0!r} --hold {hold!r} --law {r.law}"
                   f" --stop-ramp {r.stop_ramp!r}")
        if isinstance(r, ControlledRun):
            command += f" --control {r.control}" + "".join(
                f" --gain {k}={v!r}" for k, v in r.gains.items())
        return (
            f"<div style='font-size:1.15em'>verdict: <b style='color:{colour}' "
            f"class='td-state'>{html.escape(str(r.state))}</b>, "
            f"E = <b class='td-energy'>{fmt(r.energy)}</b>, "
            f"amplitude <b class='td-amplitude'>{amp}</b>{extra}</div>"
            + (f"<div class='{note[0]}'>{note[1]}</div>" if note is not None else
               f"<div>slack: {'yes' if r.slack else 'no'}, tumbled: "
               f"{'yes' if r.tumbled else 'no'}</div>")
            + f"<code>{html.escape(command)}</code>")

