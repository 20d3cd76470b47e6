"""The explorer's page: one :class:`Explorer` per browser session (Panel + Bokeh).

Layout: the controls on the left; the map in the middle (zoom, pan, hover, click); the clicked
cell's trajectory (phase plane, theta(tau), tension) and its summary on the right; below, the
designer and the exports. Long work (a live map, a design) runs on a daemon thread and comes
back to the page with ``doc.add_next_tick_callback``, so the busy indicator shows meanwhile
and Ctrl-C never waits for it.

Nothing here computes physics: every number shown comes from :func:`tetherdyn.retrieval_map`,
:func:`tetherdyn.simulate`, :func:`tetherdyn.core.equilibria.branches` or
:func:`tetherdyn.mission.design.design`.
"""

from __future__ import annotations

import html
import io as _io
import json
import math
import os
import shutil
import tempfile
import threading
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import panel as pn
from bokeh.events import RangesUpdate, Tap
from bokeh.models import (
    BasicTicker,
    ColorBar,
    ColumnDataSource,
    CustomJSHover,
    FixedTicker,
    HoverTool,
    LinearColorMapper,
    Range1d,
    SaveTool,
    Span,
)
from bokeh.plotting import figure
from panel.io.state import set_curdoc

from tetherdyn.core import checks as _checks
from tetherdyn.core.laws import LAW_NAMES
from tetherdyn.maps.api import CRITERIA, DEFAULT_SIGN_CHANGE_HOLD
from tetherdyn.mission import units

#: Largest live grid along each axis (1000 x 1000 = 1e6 cells, ~64 MB of working memory).
MAX_LIVE_POINTS = 1000
#: Default live grid: fast enough to redraw well inside a second on two cores.
DEFAULT_POINTS = 200
#: Hold shown after the reel-in of a clicked cell (two orbits), when the criterion needs none.
DEFAULT_TRAJECTORY_HOLD = 4.0 * math.pi
#: Energy colour scale 0..3, so the separatrix E = 3/2 sits mid-palette.
ENERGY_COLOUR_MAX = 3.0
#: Points along c~ of the equilibrium curves overlaid on the map.
EQUILIBRIUM_SAMPLES = 400
#: Colours of the states 0, 1, 2 (oscillating, spinning prograde, spinning retrograde).
STATE_COLOURS = ("#1b3a6b", "#f2b134", "#d9534f")
STATE_NAMES = ("oscillating", "spinning prograde", "spinning retrograde")
#: The rows of the CLI's ``simulate`` table, in its order.
SUMMARY_ROWS = ("c", "ratio", "law", "tau_reel", "theta0", "omega0", "theta_end", "omega_end",
                "energy", "margin", "state", "amplitude", "tension_min", "tension_max",
                "slack", "stop_ramp", "stop_impulse", "stop_slack", "tumbled", "nfev",
                "message")
STATE_TICKS = {0: "osc.", 1: "prograde", 2: "retrograde"}
COLOUR_BY = ("state", "energy", "amplitude")
DESIGN_DEFAULTS = {"altitude": "300 km", "mass_a": "1e5 kg", "mass_b": "518 kg",
                   "length_initial": "20.7 km", "length_final": "2.07 km",
                   "duration": "3 h", "amplitude_limit": "10 deg", "stop_ramp": "0 s"}


# --------------------------------------------------------------------------- input parsing


def number(name: str, text: Any) -> float:
    """A finite number typed in the page (the CLI's ``FiniteFloat``)."""
    try:
        value = float(str(text).strip())
    except ValueError:
        raise ValueError(f"{name}: {text!r} is not a number") from None
    return _checks.finite(name, value)


def integer(name: str, text: Any, hi: int) -> int:
    """A grid size from 1 to ``hi``."""
    try:
        value = int(str(text).strip())
    except ValueError:
        raise ValueError(f"{name}: {text!r} is not a whole number") from None
    if not 1 <= value <= hi:
        raise ValueError(f"{name} must be from 1 to {hi} (the live grid cap), got {value}")
    return value


def angle(name: str, text: Any) -> float:
    """An angle in rad, or with a unit (``12deg``), via :func:`tetherdyn.mission.units.parse`."""
    return units.parse(str(text), "angle", name)


def fmt(value: Any) -> str:
    """A value as the CLI's table prints it."""
    if isinstance(value, float):
        return f"{value:.10g}"
    return str(value)


@dataclass(frozen=True)
class LiveParams:
    """One validated set of live-map controls."""

    ratio: float
    omega0: float
    law: str
    criterion: str
    hold: float | None
    stop_ramp: float
    theta0: np.ndarray
    c: np.ndarray


def live_params(values: dict[str, Any]) -> LiveParams:
    """Validate the live-map controls once, as the CLI's ``map`` command does."""
    from tetherdyn.maps.api import build_grid

    ratio = number("R", values["ratio"])
    omega0 = number("omega0", values["omega0"])
    law = _checks.choice("law", values["law"], LAW_NAMES)
    criterion = _checks.choice("criterion", values["criterion"], CRITERIA)
    hold = None
    if criterion == "sign-change":
        hold = _checks.positive("hold", number("hold", values["hold"]))
    stop_ramp = _checks.nonnegative("stop ramp", number("stop ramp", values["stop_ramp"]))
    nc = integer("c~ points", values["c_points"], MAX_LIVE_POINTS)
    nth = integer("theta0 points", values["theta0_points"], MAX_LIVE_POINTS)
    lo, hi = str(values["c_lo"]).strip(), str(values["c_hi"]).strip()
    c_range = None if not lo and not hi else (number("c~ from", lo), number("c~ to", hi))
    th_range = (angle("theta0 from", values["theta0_lo"]), angle("theta0 to", values["theta0_hi"]))
    th, c = build_grid(ratio, c_range, nc, th_range, nth)
    _checks.reel_in(float(c[0]), ratio)
    _checks.reel_in(float(c[-1]), ratio)
    return LiveParams(ratio, omega0, law, criterion, hold, stop_ramp, th, c)


# --------------------------------------------------------------------------- start-up


def load_stored(path: str | os.PathLike[str]) -> Any:
    """Open ``--map`` at start-up (the browser never names a file)."""
    from tetherdyn.maps.api import open_map

    ds = open_map(path)
    if "state" not in ds or not {"c", "theta0"} <= set(ds["state"].dims):
        raise ValueError(f"{str(path)!r} is not a tetherdyn map or sweep")
    return ds


def warm_up() -> None:
    """Compile (or load from cache) the map kernels on a tiny grid before serving."""
    from tetherdyn.maps.api import retrieval_map

    retrieval_map([0.1, 0.2], [0.3], 10.0)


# --------------------------------------------------------------------------- the page


class Explorer:
    """One browser session of the explorer; ``layout`` is the Panel object served."""

    def __init__(self, stored: Any = None) -> None:
        self.doc = pn.state.curdoc
        self.location = pn.state.location
        self.stored = stored
        self.ds: Any = None
        self.params: dict[str, Any] = {}
        self.result: Any = None
        self.generation = 0
        self._ready = False
        self._setting_cell = False
        self._build_widgets()
        self._build_map()
        self._build_trajectory()
        self._build_designer()
        self._build_exports()
        self.layout = self._build_layout()
        self._restore(self._query())
        self._ready = True
        self.refresh()

    # ------------------------------------------------------------------ widgets

    def _build_widgets(self) -> None:
        t = pn.widgets.TextInput
        self.w_ratio = t(name="R = L_i / L_f", value="10", css_classes=["td-ratio"], width=130)
        self.w_omega0 = t(name="omega0 (d theta / d tau)", value="0",
                          css_classes=["td-omega0"], width=130)
        self.w_law = pn.widgets.Select(name="law", options=list(LAW_NAMES),
                                       value="exponential", width=130, css_classes=["td-law"])
        self.w_ramp = t(name="stop ramp D", value="0", css_classes=["td-ramp"], width=130)
        self.w_criterion = pn.widgets.Select(name="criterion", options=list(CRITERIA),
                                             value="energy", width=130)
        self.w_hold = t(name="hold (sign-change)", value=f"{DEFAULT_SIGN_CHANGE_HOLD:g}",
                        width=130)
        self.w_cpts = t(name="c~ points", value=str(DEFAULT_POINTS), css_classes=["td-cpts"],
                        width=130)
        self.w_thpts = t(name="theta0 points", value=str(DEFAULT_POINTS),
                         css_classes=["td-thpts"], width=130)
        self.w_clo = t(name="c~ from", value="", placeholder="auto", width=130)
        self.w_chi = t(name="c~ to", value="", placeholder="auto", width=130)
        self.w_thlo = t(name="theta0 from", value="-90deg", width=130)
        self.w_thhi = t(name="theta0 to", value="90deg", width=130)
        self.w_colour = pn.widgets.RadioButtonGroup(name="colour by", options=list(COLOUR_BY),
                                                    value="state", css_classes=["td-colour"])
        self.live_widgets = {"ratio": self.w_ratio, "omega0": self.w_omega0, "law": self.w_law,
                             "stop_ramp": self.w_ramp, "criterion": self.w_criterion,
                             "hold": self.w_hold, "c_points": self.w_cpts,
                             "theta0_points": self.w_thpts, "c_lo": self.w_clo,
                             "c_hi": self.w_chi, "theta0_lo": self.w_thlo,
                             "theta0_hi": self.w_thhi}
        self.w_cell_c = t(name="cell c~", value="", css_classes=["td-cell-c"], width=170)
        self.w_cell_th = t(name="cell theta0 (rad)", value="", css_classes=["td-cell-th"],
                           width=170)
        self.w_traj_hold = t(name="hold shown", value=f"{DEFAULT_TRAJECTORY_HOLD:.6g}",
                             width=110)
        self.sliders: dict[str, Any] = {}
        if self.stored is not None:
            for dim in ("ratio", "omega0"):
                if dim in self.stored.dims:
                    values = [float(v) for v in self.stored[dim].values]
                    self.sliders[dim] = pn.widgets.DiscreteSlider(
                        name=dim, options={f"{v:g}": v for v in values}, value=values[0],
                        css_classes=[f"td-slider-{dim}"])
        self.spinner = pn.indicators.LoadingSpinner(value=False, width=28, height=28,
                                                    css_classes=["td-busy"])
        self.status = pn.pane.HTML("", css_classes=["td-status"], min_width=300)
        self.error = pn.pane.Alert("", alert_type="danger", visible=False,
                                   css_classes=["td-error"], min_width=300)
        for w in (*self.live_widgets.values(), *self.sliders.values()):
            w.param.watch(lambda _e: self.refresh(), "value")
        self.w_colour.param.watch(lambda _e: self._recolour(), "value")
        for w in (self.w_cell_c, self.w_cell_th, self.w_traj_hold):
            w.param.watch(lambda _e: self.run_cell(), "value")

    def show_error(self, message: str) -> None:
        self.error.object = f"**error:** {html.escape(message)}"
        self.error.visible = True

    def clear_error(self) -> None:
        self.error.visible = False

    # ------------------------------------------------------------------ the map

    def _build_map(self) -> None:
        self.map_src = ColumnDataSource({k: [] for k in ("state", "energy", "amplitude",
                                                         "tumbled", "x", "y", "dw", "dh")})
        self.mappers = {
            "state": LinearColorMapper(palette=list(STATE_COLOURS), low=-0.5, high=2.5,
                                       high_color="#999999"),
            "energy": LinearColorMapper(palette="Viridis256", low=0.0,
                                        high=ENERGY_COLOUR_MAX),
            "amplitude": LinearColorMapper(palette="Viridis256", low=0.0, high=90.0,
                                           nan_color="#dddddd"),
        }
        fig = figure(title="theta0-c~ map", x_axis_label="theta0 (rad)",
                     y_axis_label="c~ = c / Omega", tools="pan,wheel_zoom,box_zoom,reset",
                     active_scroll="wheel_zoom", width=560, height=480,
                     x_range=Range1d(-1.6, 1.6), y_range=Range1d(0.0, 0.75))
        fig.add_tools(SaveTool(filename="tetherdyn_map"))
        self.image = fig.image(image="state", x="x", y="y", dw="dw", dh="dh",
                               source=self.map_src, color_mapper=self.mappers["state"])
        state_fmt = CustomJSHover(code=f"return {list(STATE_NAMES)!r}[value] "
                                       "|| 'not computed'")
        bool_fmt = CustomJSHover(code="return value ? 'yes' : 'no'")
        fig.add_tools(HoverTool(renderers=[self.image], tooltips=[
            ("c~", "$y{0.00000}"), ("theta0", "$x{0.00000} rad"), ("state", "@state{custom}"),
            ("E", "@energy{0.000000}"), ("amplitude", "@amplitude{0.000} deg"),
            ("tumbled", "@tumbled{custom}")],
            formatters={"@state": state_fmt, "@tumbled": bool_fmt}))
        self.colourbar = ColorBar(color_mapper=self.mappers["state"], width=10,
                                  title="state", ticker=FixedTicker(ticks=[0, 1, 2]),
                                  major_label_overrides=STATE_TICKS)
        fig.add_layout(self.colourbar, "right")
        self.eq_src = {b: ColumnDataSource({"x": [], "y": []}) for b in ("lower", "upper")}
        fig.line("x", "y", source=self.eq_src["lower"], color="white", line_width=2.5,
                 legend_label="lower equilibrium")
        fig.line("x", "y", source=self.eq_src["upper"], color="#bbbbbb", line_width=2,
                 line_dash="dashed", legend_label="upper equilibrium (saddle)")
        self.cell_src = ColumnDataSource({"x": [], "y": []})
        fig.scatter("x", "y", source=self.cell_src, marker="circle_x", size=14,
                    fill_color=None, line_color="#e8467c", line_width=2.5,
                    legend_label="clicked cell")
        self.mission_src = ColumnDataSource({"x": [], "y": []})
        self.window_src = ColumnDataSource({"x0": [], "x1": [], "y": []})
        fig.segment("x0", "y", "x1", "y", source=self.window_src, color="#33cc66",
                    line_width=5, legend_label="start window")
        fig.scatter("x", "y", source=self.mission_src, marker="star", size=20,
                    fill_color="#33cc66", line_color="black", legend_label="mission")
        legend = fig.legend[0]
        legend.orientation = "horizontal"
        legend.label_text_font_size = "8pt"
        legend.glyph_width = 14
        legend.spacing = 4
        legend.border_line_alpha = 0.0
        legend.background_fill_color = "#dddddd"
        fig.add_layout(legend, "below")
        fig.on_event(Tap, self._on_tap)
        fig.on_event(RangesUpdate, lambda _e: self._update_url())
        fig.css_classes = ["td-map-figure"]
        self.fig = fig
        self.map_pane = pn.pane.Bokeh(fig, css_classes=["td-map"])

    def _query(self) -> dict[str, str]:
        args = getattr(pn.state, "session_args", None) or {}
        return {k: v[0].decode("utf-8", "replace") for k, v in args.items() if v}

    def _restore(self, query: dict[str, str]) -> None:
        """Put a permalink's values into the widgets (they are validated when used)."""
        for key, w in self.live_widgets.items():
            if key in query:
                if isinstance(w, pn.widgets.Select):
                    if query[key] in w.options:
                        w.value = query[key]
                else:
                    w.value = query[key]
        for key, w in self.sliders.items():
            if key in query:
                try:
                    v = float(query[key])
                except ValueError:
                    continue
                if v in w.options.values():
                    w.value = v
        if query.get("colour") in COLOUR_BY:
            self.w_colour.value = query["colour"]
        self._pending_cell = (query.get("cell_c", ""), query.get("cell_theta0", ""))
        self._pending_view = query.get("view", "")

    def _update_url(self) -> None:
        loc = self.location
        if loc is None:
            return
        q = {"colour": self.w_colour.value}
        if self.stored is None:
            q.update({k: str(w.value) for k, w in self.live_widgets.items()})
        else:
            q.update({k: str(w.value) for k, w in self.sliders.items()})
        if self.w_cell_c.value and self.w_cell_th.value:
            q.update(cell_c=self.w_cell_c.value, cell_theta0=self.w_cell_th.value)
        xr_, yr = self.fig.x_range, self.fig.y_range
        q["view"] = ",".join(f"{v:.8g}" for v in (xr_.start, xr_.end, yr.start, yr.end))
        loc.update_query(**q)

    def refresh(self) -> None:
        """Recompute (live) or reselect (stored) the map after a control changed."""
        if not self._ready:
            return
        self.generation += 1
        gen = self.generation
        if self.stored is not None:
            ds = self.stored
            for dim, w in self.sliders.items():
                ds = ds.sel({dim: w.value})
            params = dict(ds.attrs)
            for dim, w in self.sliders.items():
                params[dim] = float(w.value)
            self._apply_map(gen, ds, params)
            return
        try:
            p = live_params({k: w.value for k, w in self.live_widgets.items()})
        except (ValueError, TypeError) as exc:
            self.show_error(str(exc))
            return
        self.spinner.value = True
        self.status.object = (f"computing a {p.c.size} x {p.theta0.size} map "
                              f"(R = {p.ratio:g})...")
        threading.Thread(target=self._compute, args=(gen, p), daemon=True).start()

    def _compute(self, gen: int, p: LiveParams) -> None:
        from tetherdyn.maps.api import retrieval_map

        try:
            ds = retrieval_map(p.theta0, p.c, p.ratio, p.omega0, law=p.law,
                               criterion=p.criterion, hold=p.hold, stop_ramp=p.stop_ramp)
            params = {"ratio": p.ratio, "omega0": p.omega0, "law": p.law,
                      "criterion": p.criterion, "hold": p.hold, "stop_ramp": p.stop_ramp}
            self._later(lambda: self._apply_map(gen, ds, params))
        except (ValueError, TypeError) as exc:
            message = str(exc)
            self._later(lambda: self._fail(gen, message))
        except Exception as exc:  # shown in the page; the server keeps serving
            message = f"internal error: {type(exc).__name__}: {exc}"
            self._later(lambda: self._fail(gen, message))

    def _later(self, fn: Any) -> None:
        """Run ``fn`` on this session's event loop, with this session as Panel's current
        document (a worker thread's result must not land in another visitor's page)."""
        doc = self.doc

        def run() -> None:
            with set_curdoc(doc):
                fn()

        doc.add_next_tick_callback(run)

    def _fail(self, gen: int, message: str) -> None:
        if gen == self.generation:
            self.spinner.value = False
            self.status.object = "map unchanged"
            self.show_error(message)

    def _apply_map(self, gen: int, ds: Any, params: dict[str, Any]) -> None:
        if gen != self.generation:
            return
        with pn.io.hold(self.doc):  # one message to the browser, not one per change
            self._show_map(ds, params)

    def _show_map(self, ds: Any, params: dict[str, Any]) -> None:
        self.ds, self.params = ds, params
        th, c = ds["theta0"].values, ds["c"].values
        dth = (th[-1] - th[0]) / max(1, th.size - 1)
        dc = (c[-1] - c[0]) / max(1, c.size - 1)
        dth = dth or 1e-3
        dc = dc or 1e-3
        state = ds["state"].values
        self.map_src.data = {
            "state": [state.astype(np.uint8)],  # -1 (not computed) wraps to 255
            "energy": [ds["energy"].values.astype(np.float32)],
            "amplitude": [np.degrees(ds["amplitude"].values).astype(np.float32)],
            "tumbled": [ds["tumbled"].values.astype(np.uint8)],
            "x": [th[0] - dth / 2], "y": [c[0] - dc / 2],
            "dw": [th[-1] - th[0] + dth], "dh": [c[-1] - c[0] + dc]}
        x0, x1, y0, y1 = th[0] - dth / 2, th[-1] + dth / 2, c[0] - dc / 2, c[-1] + dc / 2
        view = self._pending_view
        self._pending_view = ""
        try:
            vx0, vx1, vy0, vy1 = (float(v) for v in view.split(","))
            if all(math.isfinite(v) for v in (vx0, vx1, vy0, vy1)) and vx0 < vx1 and vy0 < vy1:
                x0, x1, y0, y1 = vx0, vx1, vy0, vy1
        except ValueError:
            pass
        self.fig.x_range.update(start=x0, end=x1)
        self.fig.y_range.update(start=y0, end=y1)
        self._equilibria(c, params.get("law", "exponential"))
        osc, cells = int(np.sum(state == 0)), int(state.size)
        self.status.object = (
            f"R = {params['ratio']:g}, omega0 = {params['omega0']:g}, "
            f"{params.get('law', 'exponential')}, {params.get('criterion', 'energy')}: "
            f"<b>oscillating fraction <span class='td-osc-frac'>{osc / cells:.6f}</span></b> "
            f"(<span class='td-osc-count'>{osc}</span> of "
            f"<span class='td-cells'>{cells}</span> cells, {c.size} c~ x {th.size} theta0)")
        self.fig.title.text = (f"theta0-c~ map, R = {params['ratio']:g}, "
                               f"omega0 = {params['omega0']:g}")
        self.spinner.value = False
        self.clear_error()
        cell = self._pending_cell
        self._pending_cell = ("", "")
        if cell[0] and cell[1]:
            self.w_cell_c.value, self.w_cell_th.value = cell
        elif self.w_cell_c.value and self.w_cell_th.value:
            self.run_cell()
        self._update_url()

    def _equilibria(self, c: np.ndarray, law: str) -> None:
        from tetherdyn.core.equilibria import branches

        if law != "exponential":  # the curves are the exponential law's (constant c~)
            for src in self.eq_src.values():
                src.data = {"x": [], "y": []}
            return
        cs = np.linspace(float(c.min()), float(c.max()), EQUILIBRIUM_SAMPLES)
        br = branches(cs)
        for b, src in self.eq_src.items():
            src.data = {"x": br.theta[b], "y": cs}

    def _recolour(self) -> None:
        key = self.w_colour.value if self.w_colour.value in COLOUR_BY else "state"
        self.image.glyph.image = key
        self.image.glyph.color_mapper = self.mappers[key]
        self.colourbar.color_mapper = self.mappers[key]
        if key == "state":
            self.colourbar.ticker = FixedTicker(ticks=[0, 1, 2])
            self.colourbar.major_label_overrides = STATE_TICKS
        else:
            self.colourbar.ticker = BasicTicker()
            self.colourbar.major_label_overrides = {}
        self.colourbar.title = {"state": "state", "energy": "E",
                                "amplitude": "amplitude (deg)"}[key]
        self._update_url()

    # ------------------------------------------------------------------ a cell

    def _on_tap(self, event: Any) -> None:
        if self.ds is None:
            return
        try:
            x = _checks.finite("clicked theta0", event.x)
            y = _checks.finite("clicked c~", event.y)
        except (ValueError, TypeError) as exc:
            self.show_error(str(exc))
            return
        th, c = self.ds["theta0"].values, self.ds["c"].values
        j, i = int(np.argmin(np.abs(th - x))), int(np.argmin(np.abs(c - y)))
        self._setting_cell = True
        self.w_cell_c.value = repr(float(c[i]))
        self._setting_cell = False
        self.w_cell_th.value = repr(float(th[j]))

    def run_cell(self) -> None:
        """Simulate the cell in the cell inputs and draw its trajectory."""
        from tetherdyn.dynamics.trajectory import simulate

        if self._setting_cell or not self._ready or self.ds is None:
            return
        if not (self.w_cell_c.value and self.w_cell_th.value):
            return
        p = self.params
        try:
            c = number("cell c~", self.w_cell_c.value)
            th = angle("cell theta0", self.w_cell_th.value)
            if p.get("criterion") == "sign-change":
                hold = float(p["hold"])
            else:
                hold = _checks.nonnegative("hold shown", number("hold shown",
                                                                self.w_traj_hold.value))
            r = simulate(c, float(p["ratio"]), th, float(p["omega0"]), hold=hold,
                         law=str(p.get("law", "exponential")),
                         stop_ramp=float(p.get("stop_ramp", 0.0)))
        except (ValueError, TypeError) as exc:
            self.show_error(str(exc))
            return
        with pn.io.hold(self.doc):
            self.clear_error()
            self.result = r
            self._draw_trajectory(r)
            self._update_url()

    def _build_trajectory(self) -> None:
        opts = {"width": 420, "height": 230, "tools": "pan,wheel_zoom,box_zoom,reset,save"}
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
        self.verdict = pn.pane.HTML("click a cell of the map (or type one above)",
                                    css_classes=["td-verdict"], width=420, height=120)
        # Fixed sizes: a new trajectory then redraws these panes without a page re-layout.
        self.summary = pn.pane.HTML("", css_classes=["td-summary"], width=420, height=560)

    def _build_animation(self) -> None:
        """The dumbbell in the orbital frame (local vertical up), played in the browser."""
        self.anim_src = ColumnDataSource({"tau": [], "theta": [], "length": []})
        self.rod_src = ColumnDataSource({"x": [0.0, 0.0], "y": [-0.5, 0.5]})
        fig = figure(title="dumbbell (orbital frame, L / L_i)", width=420, height=300,
                     x_range=Range1d(-0.6, 0.6), y_range=Range1d(-0.6, 0.6),
                     x_axis_label="along-track", y_axis_label="local vertical",
                     tools="reset,save", match_aspect=True)
        fig.line("x", "y", source=self.rod_src, line_width=2, color="#555555")
        fig.scatter("x", "y", source=self.rod_src, size=10, color="#1f77b4")
        fig.add_layout(Span(location=0.0, dimension="height", line_color="#bbbbbb",
                            line_dash="dotted"))
        self.player = pn.widgets.Player(name="tau", start=0, end=1, value=0, interval=40,
                                        loop_policy="once", width=400, show_value=False)
        # Each frame puts the rod at theta(tau) with the length L(tau) the simulation gives
        # (symmetric about the centre of mass: the page does not know the masses).
        self.player.jscallback(args={"anim": self.anim_src, "rod": self.rod_src}, value="""
            const i = Math.min(cb_obj.value, anim.data.tau.length - 1);
            if (i < 0) { return; }
            const th = anim.data.theta[i], half = anim.data.length[i] / 2;
            rod.data = {x: [-half * Math.sin(th), half * Math.sin(th)],
                        y: [-half * Math.cos(th), half * Math.cos(th)]};""")
        self.anim_fig = fig

    def _draw_trajectory(self, r: Any) -> None:
        self.dl_csv.disabled = self.dl_json.disabled = False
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
        s = r.summary()
        amp = "—" if r.amplitude is None else f"{math.degrees(r.amplitude):.6g} deg"
        colour = STATE_COLOURS[0] if r.state == "oscillating" else STATE_COLOURS[2]
        extra = ""
        if r.state_sign_change is not None:
            extra = (f"; sign-change test: <span class='td-sign-state'>"
                     f"{r.state_sign_change}</span>")
        self.verdict.object = (
            f"<div style='font-size:1.15em'>verdict: <b style='color:{colour}' "
            f"class='td-state'>{r.state}</b>, E = <b class='td-energy'>{fmt(r.energy)}</b>, "
            f"amplitude <b class='td-amplitude'>{amp}</b>{extra}</div>"
            f"<div>slack: {'yes' if r.slack else 'no'}, tumbled: "
            f"{'yes' if r.tumbled else 'no'}</div>"
            f"<code>tetherdyn simulate --c {r.c!r} --ratio {r.ratio!r} --theta0 {r.theta0!r}"
            f" --omega0 {r.omega0!r} --hold {r.hold!r} --law {r.law}"
            f" --stop-ramp {r.stop_ramp!r}</code>")
        rows = [(k, s[k]) for k in SUMMARY_ROWS]
        if "state_sign_change" in s:
            rows.insert(11, ("state (sign-change test)", s["state_sign_change"]))
        self.summary.object = ("<table class='td-table' style='font-size:0.85em'>" + "".join(
            f"<tr><td><b>{html.escape(k)}</b></td><td class='td-v-{html.escape(k.split()[0])}'>"
            f"{html.escape(fmt(v))}</td></tr>" for k, v in rows) + "</table>")

    # ------------------------------------------------------------------ designer

    def _build_designer(self) -> None:
        t = pn.widgets.TextInput
        self.design_inputs = {
            key: t(name=key.replace("_", " "), value=DESIGN_DEFAULTS.get(key, ""), width=140,
                   css_classes=[f"td-d-{key}"])
            for key in ("altitude", "mass_a", "mass_b", "length_initial", "length_final",
                        "duration", "rate", "amplitude_limit", "stop_ramp")}
        self.design_inputs["rate"].placeholder = "or a rate, e.g. 2e-4 1/s"
        self.w_design_law = pn.widgets.Select(name="law", options=list(LAW_NAMES),
                                              value="exponential", width=140)
        self.w_design_go = pn.widgets.Button(name="Put the mission on the map",
                                             button_type="primary", css_classes=["td-d-go"])
        self.w_design_go.on_click(lambda _e: self.run_design())
        self.design_out = pn.pane.HTML("", css_classes=["td-design"], width=520)

    def run_design(self) -> None:
        """Parse the designer's inputs like ``tetherdyn design`` and run it on a thread."""
        from tetherdyn.mission.config import merge_layers, mission_from

        values = {k: w.value.strip() for k, w in self.design_inputs.items() if w.value.strip()}
        values["law"] = _checks.choice("law", self.w_design_law.value, LAW_NAMES)
        try:
            mission = mission_from(merge_layers([("designer", values)]))
        except (ValueError, TypeError) as exc:
            self.show_error(str(exc))
            return
        self.spinner.value = True
        self.design_out.object = "designing..."
        threading.Thread(target=self._design, args=(mission,), daemon=True).start()

    def _design(self, mission: Any) -> None:
        from tetherdyn.mission.design import design

        try:
            d = design(mission)
        except Exception as exc:  # a bad mission (ValueError) or worse: shown in the page
            message = str(exc) if isinstance(exc, (ValueError, TypeError)) else (
                f"internal error: {type(exc).__name__}: {exc}")
            self._later(lambda: self._design_failed(message))
            return
        self._later(lambda: self._show_design(d))

    def _design_failed(self, message: str) -> None:
        self.spinner.value = False
        self.design_out.object = ""
        self.show_error(message)

    def _show_design(self, d: Any) -> None:
        self.spinner.value = False
        self.clear_error()
        self.mission_src.data = {"x": [d.theta0], "y": [d.c_tilde]}
        if d.theta0_window is not None:
            self.window_src.data = {"x0": [d.theta0_window[0]], "x1": [d.theta0_window[1]],
                                    "y": [d.c_tilde]}
        else:
            self.window_src.data = {"x0": [], "x1": [], "y": []}
        window = ("none" if d.theta0_window is None else
                  f"{math.degrees(d.theta0_window[0]):.4g} to "
                  f"{math.degrees(d.theta0_window[1]):.4g} deg")
        amp = "—" if d.amplitude is None else f"{math.degrees(d.amplitude):.4g} deg"
        checks = "".join(f"<li>{'ok' if v else '<b>FAIL</b>'} {html.escape(k)}</li>"
                         for k, v in d.checks.items())
        warns = "".join(f"<li>warning: {html.escape(w)}</li>" for w in d.warnings)
        self.design_out.object = (
            f"<div style='font-size:1.1em'>design verdict: <b class='td-go'>"
            f"{'GO' if d.go else 'NO GO'}</b> ({d.state}, amplitude {amp})</div>"
            f"<div>c~ = {d.c_tilde:.6g}, R = {d.ratio:.6g}, tau_r = {d.tau_reel:.4g}, "
            f"t_r = {d.t_reel / 60:.4g} min, theta0 = {math.degrees(d.theta0):.4g} deg</div>"
            f"<div>start window: <span class='td-window'>{window}</span></div>"
            f"<ul>{checks}{warns}</ul><div>{html.escape(d.recommended)}.</div>")
        if self.stored is None:  # show the mission on its own map: its R, law, omega0, ramp
            self.w_law.value = d.mission.law
            self.w_omega0.value = repr(d.omega0 / d.omega)
            self.w_ramp.value = repr(d.mission.stop_ramp * d.omega)
            self.w_ratio.value = repr(d.ratio)
        elif abs(float(self.params.get("ratio", d.ratio)) - d.ratio) > 1e-9 * d.ratio:
            self.design_out.object += (f"<div><b>note:</b> the stored map has R = "
                                       f"{self.params['ratio']:g}, the mission R = "
                                       f"{d.ratio:g}</div>")

    # ------------------------------------------------------------------ exports

    def _build_exports(self) -> None:
        fd = pn.widgets.FileDownload
        self.dl_nc = fd(callback=self._map_nc, filename="retrieval_map.nc",
                        label="map .nc", button_type="light", css_classes=["td-dl-nc"])
        self.dl_zarr = fd(callback=self._map_zarr, filename="retrieval_map.zarr.zip",
                          label="map .zarr (zip)", button_type="light")
        self.dl_csv = fd(callback=self._traj_csv, filename="trajectory.csv",
                         label="trajectory .csv", button_type="light",
                         css_classes=["td-dl-csv"])
        self.dl_json = fd(callback=self._traj_json, filename="trajectory.json",
                          label="trajectory .json", button_type="light")
        for dl in (self.dl_csv, self.dl_json):  # enabled once a cell has been clicked
            dl.disabled = True
        self.w_png = pn.widgets.Button(name="map .png", button_type="light",
                                       css_classes=["td-dl-png"])
        # The PNG is drawn by Bokeh's own save tool, in the browser, of the view as shown.
        self.w_png.js_on_click(args={"fig": self.fig}, code="""
            const view = Bokeh.index.get_one(fig);
            view.export().to_blob().then((blob) => {
              const a = document.createElement('a');
              a.href = URL.createObjectURL(blob);
              a.download = 'tetherdyn_map.png';
              document.body.appendChild(a); a.click(); a.remove();
            });""")

    def _current_map(self) -> Any:
        if self.ds is None:
            raise ValueError("no map yet")
        ds = self.ds.copy()
        ds.attrs = {k: (int(v) if isinstance(v, bool) else
                        ("none" if v is None else (json.dumps(v) if isinstance(v, (list, dict))
                                                   else v)))
                    for k, v in ds.attrs.items()}
        return ds

    def _map_nc(self) -> _io.BytesIO:
        from tetherdyn.files.atomic import NETCDF_ENGINE

        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "map.nc"
            self._current_map().to_netcdf(path, engine=NETCDF_ENGINE)
            return _io.BytesIO(path.read_bytes())

    def _map_zarr(self) -> _io.BytesIO:
        with tempfile.TemporaryDirectory() as tmp:
            root = Path(tmp) / "map.zarr"
            self._current_map().to_zarr(root, consolidated=False)
            buf = _io.BytesIO()
            with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
                for f in sorted(root.rglob("*")):
                    if f.is_file():
                        zf.write(f, f.relative_to(root).as_posix())
            shutil.rmtree(root, ignore_errors=True)
        buf.seek(0)
        return buf

    def _traj_csv(self) -> _io.BytesIO:
        from tetherdyn.files.atomic import write_series

        if self.result is None:
            raise ValueError("click a cell first")
        with tempfile.TemporaryDirectory() as tmp:
            path = write_series(self.result, Path(tmp) / "trajectory.csv")
            return _io.BytesIO(path.read_bytes())

    def _traj_json(self) -> _io.BytesIO:
        from tetherdyn.files.atomic import json_ready as _json_ready

        if self.result is None:
            raise ValueError("click a cell first")
        r = self.result
        obj = {"summary": r.summary(), "series": {k: getattr(r, k) for k in (
            "tau", "theta", "omega", "length", "tension", "phase")}}
        return _io.BytesIO(json.dumps(_json_ready(obj), allow_nan=False).encode())

    # ------------------------------------------------------------------ layout

    def _build_layout(self) -> Any:
        if self.stored is None:
            w = self.live_widgets
            controls = pn.Column(
                "### Live map", pn.Row(w["ratio"], w["omega0"]), pn.Row(w["law"], w["stop_ramp"]),
                pn.Row(w["criterion"], w["hold"]), pn.Row(w["c_points"], w["theta0_points"]),
                pn.Row(w["c_lo"], w["c_hi"]), pn.Row(w["theta0_lo"], w["theta0_hi"]))
        else:
            controls = pn.Column("### Stored map", *self.sliders.values())
        controls.extend(["colour by", self.w_colour])
        header = pn.Row(pn.pane.Markdown("## tetherdyn explore", margin=(0, 10)),
                        self.spinner, self.status)
        traj = pn.Column(pn.Row(self.w_cell_c, self.w_cell_th, self.w_traj_hold),
                         self.verdict, pn.Tabs(("phase plane", self.traj_figs[0]),
                                               ("theta(tau)", self.traj_figs[1]),
                                               ("tension", self.traj_figs[2]),
                                               ("dumbbell", pn.Column(self.anim_fig,
                                                                      self.player)),
                                               ("summary", self.summary)))
        designer = pn.Column("### Designer", pn.GridBox(*self.design_inputs.values(),
                                                        self.w_design_law, ncols=5),
                             self.w_design_go, self.design_out)
        exports = pn.Column("### Export", pn.Row(self.w_png, self.dl_nc, self.dl_zarr),
                            pn.Row(self.dl_csv, self.dl_json),
                            pn.pane.Markdown("Permalink: the address bar holds this view."))
        return pn.Column(header, self.error,
                         pn.Row(controls, self.map_pane, traj),
                         pn.Row(designer, exports))
