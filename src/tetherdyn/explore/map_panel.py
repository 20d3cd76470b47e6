"""The explorer's map panel: the theta0-c~ image, its hover and colour bar, the overlays
(equilibria, clicked cell, mission), and the map's life cycle (recompute or reselect, on a
worker thread for a live map).

:class:`MapPanel` is a mixin of :class:`tetherdyn.explore.app.Explorer`: it reads the session's
controls (``live_widgets``, ``sliders``, ``w_colour``, the cell inputs), its ``doc``,
``spinner``, ``status`` and error pane, and it calls the trajectory panel's ``run_cell`` and
the session's ``_later`` and ``_update_url``.
"""

from __future__ import annotations

import html
import math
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
)
from bokeh.plotting import figure

from tetherdyn.core import checks as _checks

from . import work
from .inputs import LiveParams, live_params

#: Energy colour scale 0..3, so the separatrix E = 3/2 sits mid-palette.
ENERGY_COLOUR_MAX = 3.0
#: Points along c~ of the equilibrium curves overlaid on the map.
EQUILIBRIUM_SAMPLES = 400
#: Colours of the states 0, 1, 2 (oscillating, spinning prograde, spinning retrograde).
STATE_COLOURS = ("#1b3a6b", "#f2b134", "#d9534f")
STATE_NAMES = ("oscillating", "spinning prograde", "spinning retrograde")
STATE_TICKS = {0: "osc.", 1: "prograde", 2: "retrograde"}
COLOUR_BY = ("state", "energy", "amplitude")
#: Decimals of E in the hover (the map's energies are float32 on the page: ~7 digits).
HOVER_ENERGY_DIGITS = 6
#: What the hover adds to a spinning cell's E.
SPIN_ENERGY_NOTE = "(a lower bound: the map stops a sure spinner early)"


def _number(value: Any) -> str:
    """A parameter as the page shows it: ``:g`` for a number, else its text (a stored map's
    attribute may hold anything)."""
    if isinstance(value, (int, float, np.number)) and not isinstance(value, bool):
        return f"{float(value):g}"
    return str(value)


def _text(value: Any) -> str:
    """A parameter for the page's HTML: :func:`_number`, escaped."""
    return html.escape(_number(value))


class MapPanel:
    """The map of one session (a mixin of :class:`~tetherdyn.explore.app.Explorer`).

    Examples
    --------
    >>> from tetherdyn.explore.app import Explorer
    >>> from tetherdyn.explore.map_panel import MapPanel
    >>> issubclass(Explorer, MapPanel)
    True
    """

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
        # A spinning cell's E is a lower bound: the fast pass retires a cell that is certain to
        # spin (E above the early-exit energy while the tether only shortens) before the end of
        # the reel-in, and E can only grow after that (tetherdyn.core.model.spin_exit_energy).
        energy_fmt = CustomJSHover(args={"src": self.map_src}, code=f"""
            const ii = special_vars.image_index;
            const st = ii == null ? 0 : src.data.state[ii.index][ii.flat_index];
            const e = value.toFixed({HOVER_ENERGY_DIGITS});
            return (st == 1 || st == 2) ? '>= ' + e + ' {SPIN_ENERGY_NOTE}' : e;""")
        fig.add_tools(HoverTool(renderers=[self.image], tooltips=[
            ("c~", "$y{0.00000}"), ("theta0", "$x{0.00000} rad"), ("state", "@state{custom}"),
            ("E", "@energy{custom}"), ("amplitude", "@amplitude{0.000} deg"),
            ("tumbled", "@tumbled{custom}")],
            formatters={"@state": state_fmt, "@tumbled": bool_fmt,
                        "@energy": energy_fmt}))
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


    def refresh(self) -> None:
        """Recompute (live) or reselect (stored) the map after a control changed.

        Returns
        -------
        None
            A live map arrives on the page later; a bad control shows in the error pane.
        """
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
        # One map at a time for the whole server (work.MAPS); this session's newer map
        # replaces its waiting one, and a running one stops at its next chunk.
        work.MAPS.submit((self, "map"), lambda: self._compute(gen, p))

    def _compute(self, gen: int, p: LiveParams) -> None:
        from tetherdyn.maps.api import retrieval_map

        stop = work.check(lambda: self.generation, gen)
        try:
            stop()
            ds = retrieval_map(p.theta0, p.c, p.ratio, p.omega0, law=p.law,
                               criterion=p.criterion, hold=p.hold, stop_ramp=p.stop_ramp,
                               progress=stop, max_steps=work.LIVE_MAX_STEPS)
            params = {"ratio": p.ratio, "omega0": p.omega0, "law": p.law,
                      "criterion": p.criterion, "hold": p.hold, "stop_ramp": p.stop_ramp}
            self._later(lambda: self._apply_map(gen, ds, params))
        except work.Superseded:
            return  # a newer map (or the page closed): nothing to show
        except (ValueError, TypeError) as exc:
            message = work.page_message(exc)
            self._later(lambda: self._fail(gen, message))
        except Exception as exc:  # shown in the page; the server keeps serving
            message = f"internal error: {type(exc).__name__}: {exc}"
            self._later(lambda: self._fail(gen, message))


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
        # Bokeh's image is row = y = c~, column = x = theta0, whatever order a stored file has.
        ds = ds.transpose(..., "c", "theta0")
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
        # A stored map's attributes are the file's: escaped, whatever they hold.
        self.status.object = (
            f"R = {_text(params['ratio'])}, omega0 = {_text(params['omega0'])}, "
            f"{_text(params.get('law', 'exponential'))}, "
            f"{_text(params.get('criterion', 'energy'))}: "
            f"<b>oscillating fraction <span class='td-osc-frac'>{osc / cells:.6f}</span></b> "
            f"(<span class='td-osc-count'>{osc}</span> of "
            f"<span class='td-cells'>{cells}</span> cells, {c.size} c~ x {th.size} theta0)")
        self.fig.title.text = (f"theta0-c~ map, R = {_number(params['ratio'])}, "
                               f"omega0 = {_number(params['omega0'])}")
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
