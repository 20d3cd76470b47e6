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
from .inputs import CELL_TEXT_TOL, CONTROL_HOLD, LiveParams, control_work, live_params, short

#: Energy colour scale 0..3, so the separatrix E = 3/2 sits mid-palette.
ENERGY_COLOUR_MAX = 3.0
#: Points along c~ of the equilibrium curves overlaid on the map.
EQUILIBRIUM_SAMPLES = 400
#: Colours of the states 0, 1, 2 (oscillating, spinning prograde, spinning retrograde).
STATE_COLOURS = ("#1b3a6b", "#f2b134", "#d9534f")
STATE_NAMES = ("oscillating", "spinning prograde", "spinning retrograde")
STATE_TICKS = {0: "osc.", 1: "prograde", 2: "retrograde"}
COLOUR_BY = ("state", "energy", "amplitude")
#: The colour mapper's settings of each colouring (one mapper, changed in place).
COLOURINGS: dict[str, dict[str, Any]] = {
    "state": {"palette": list(STATE_COLOURS), "low": -0.5, "high": 2.5,
              "high_color": "#999999", "nan_color": "#999999"},
    "energy": {"palette": "Viridis256", "low": 0.0, "high": ENERGY_COLOUR_MAX, "high_color": None,
               "nan_color": "#999999"},
    "amplitude": {"palette": "Viridis256", "low": 0.0, "high": 90.0, "high_color": None,
                  "nan_color": "#dddddd"}}
#: The colour bar's ticks of each colouring.
COLOUR_TICKS = {"state": [0, 1, 2], "energy": [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0],
                "amplitude": [0, 15, 30, 45, 60, 75, 90]}
#: Decimals of E in the hover (the map's energies are float32 on the page: ~7 digits).
HOVER_ENERGY_DIGITS = 6
#: What the hover adds to a spinning cell's E.
SPIN_ENERGY_NOTE = "(a lower bound: the map stops a sure spinner early)"
#: The map figure's size in the page, CSS px (the legend sits right of the colour bar).
MAP_WIDTH, MAP_HEIGHT = 740, 480
#: Byte of a cell not (yet) computed (state -1 as uint8), and of a flag a map lacks.
NOT_COMPUTED = 255


def _number(value: Any) -> str:
    """A parameter as the page shows it: ``:g`` for a number, else its text (a stored map's
    attribute may hold anything)."""
    if isinstance(value, (int, float, np.number)) and not isinstance(value, bool):
        return f"{float(value):g}"
    return str(value)


def _text(value: Any) -> str:
    """A parameter for the page's HTML: :func:`_number`, escaped."""
    return html.escape(_number(value))


def _first_is_small(p: LiveParams) -> bool:
    """A map cheap enough to compute while the first page is built
    (:data:`~tetherdyn.explore.work.FIRST_MAP_STEPS`)."""
    from tetherdyn.maps.inputs import make_sweep, work_steps

    sw = make_sweep(p.theta0, p.c, p.ratio, p.omega0, law=p.law, criterion=p.criterion,
                    hold=p.hold, stop_ramp=p.stop_ramp)
    return work_steps(sw) <= work.FIRST_MAP_STEPS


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
        # "image" is what is drawn (one of state, energy, amplitude: a recolour swaps the
        # column, which repaints); th_text and c_text are the grid's values as the cell
        # inputs take them (what the hover shows and a click simulates).
        self.map_src = ColumnDataSource({k: [] for k in (
            "image", "state", "energy", "amplitude", "tumbled", "x", "y", "dw", "dh",
            "th_text", "c_text")})
        self.images: dict[str, Any] = {}
        # One mapper and one ticker, changed in place on a recolour (BokehJS redraws the
        # image for a change of its mapper's properties, not for another mapper).
        self.mapper = LinearColorMapper(**COLOURINGS["state"])
        self.ticker = FixedTicker(ticks=COLOUR_TICKS["state"])
        fig = figure(title="theta0-c~ map", x_axis_label="theta0 (rad)",
                     y_axis_label="c~ = c / Omega", tools="pan,wheel_zoom,box_zoom,reset",
                     active_scroll="wheel_zoom", width=MAP_WIDTH, height=MAP_HEIGHT,
                     name="td-map",
                     x_range=Range1d(-1.6, 1.6), y_range=Range1d(0.0, 0.75))
        fig.add_tools(SaveTool(filename="tetherdyn_map"))
        self.image = fig.image(image="image", x="x", y="y", dw="dw", dh="dh",
                               source=self.map_src, color_mapper=self.mapper)
        state_fmt = CustomJSHover(code=f"return {list(STATE_NAMES)!r}[value] "
                                       "|| 'not computed'")
        bool_fmt = CustomJSHover(code=f"return value == {NOT_COMPUTED} ? 'not computed' : "
                                      "(value ? 'yes' : 'no')")
        # The cell under the mouse, as a click takes it: the centre's values, not the mouse's.
        grid_fmt = {axis: CustomJSHover(args={"src": self.map_src}, code=f"""
            const ii = special_vars.image_index;
            const t = ii == null || !src.data.{col}.length ? null : src.data.{col}[0][ii.{k}];
            return t == null ? '' : t{unit};""") for axis, col, k, unit in (
            ("$x", "th_text", "i", " + ' rad'"), ("$y", "c_text", "j", ""))}
        # A spinning cell has no amplitude (NaN in the map), said in words.
        amplitude_fmt = CustomJSHover(args={"src": self.map_src}, code="""
            const ii = special_vars.image_index;
            if (ii == null || !src.data.amplitude.length) { return ''; }
            const a = src.data.amplitude[ii.index][ii.flat_index];
            return a == null || isNaN(a) ? 'none (it spins)' : a.toFixed(3) + ' deg';""")
        # A spinning cell's E is a lower bound: the fast pass retires a cell that is certain to
        # spin (E above the early-exit energy while the tether only shortens) before the end of
        # the reel-in, and E can only grow after that (tetherdyn.core.model.spin_exit_energy).
        energy_fmt = CustomJSHover(args={"src": self.map_src}, code=f"""
            const ii = special_vars.image_index;
            const st = ii == null ? 0 : src.data.state[ii.index][ii.flat_index];
            const e = value.toFixed({HOVER_ENERGY_DIGITS});
            return (st == 1 || st == 2) ? '>= ' + e + ' {SPIN_ENERGY_NOTE}' : e;""")
        fig.add_tools(HoverTool(renderers=[self.image], tooltips=[
            ("c~", "$y{custom}"), ("theta0", "$x{custom}"), ("state", "@state{custom}"),
            ("E", "@energy{custom}"), ("amplitude", "$index{custom}"),
            ("tumbled", "@tumbled{custom}")],
            formatters={"@state": state_fmt, "@tumbled": bool_fmt,
                        "@energy": energy_fmt, "$index": amplitude_fmt, **grid_fmt}))
        self.colourbar = ColorBar(color_mapper=self.mapper, width=10, title="state",
                                  ticker=self.ticker, major_label_overrides=STATE_TICKS)
        fig.add_layout(self.colourbar, "right")
        self.eq_src = {b: ColumnDataSource({"x": [], "y": []}) for b in ("lower", "upper")}
        fig.line("x", "y", source=self.eq_src["lower"], color="white", line_width=2.5,
                 legend_label="lower equilibrium")
        fig.line("x", "y", source=self.eq_src["upper"], color="#bbbbbb", line_width=2,
                 line_dash="dashed", legend_label="upper equilibrium,\nsaddle")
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
        # Right of the colour bar, in a side panel of its own: nothing covers the map, and
        # the PNG export (the figure's canvas) holds the legend whole.
        legend = fig.legend[0]
        legend.label_text_font_size = "8pt"
        legend.glyph_width = 14
        legend.spacing = 2
        legend.border_line_alpha = 0.0
        legend.background_fill_color = "#eeeeee"
        fig.add_layout(legend, "right")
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
        if p.control is not None and control_work(p) > work.CONTROL_MAX_TAU:
            self.show_error(
                f"a {p.control} map of {p.c.size} x {p.theta0.size} cells needs "
                f"{control_work(p):.3g} cell-tau of flight, more than the explorer's cap of "
                f"{work.CONTROL_MAX_TAU:.3g} (a smaller grid, or faster reel rates: a "
                "higher 'c~ from')")
            return
        if p.control is None and not self._loaded and _first_is_small(p):
            # The first map of a page, when small, is in the page itself (computed while
            # the session is built, ~0.2 s): no second round trip before it shows.
            from tetherdyn.maps.api import retrieval_map

            ds = retrieval_map(p.theta0, p.c, p.ratio, p.omega0, law=p.law,
                               criterion=p.criterion, hold=p.hold, stop_ramp=p.stop_ramp)
            self._apply_map(gen, ds, {"ratio": p.ratio, "omega0": p.omega0, "law": p.law,
                                      "criterion": p.criterion, "hold": p.hold,
                                      "stop_ramp": p.stop_ramp})
            return
        self.spinner.value = True
        what = "map" if p.control is None else f"{p.control} map"
        self.status.object = (f"computing a {p.c.size} x {p.theta0.size} {what} "
                              f"(R = {p.ratio:g})...")
        # One map at a time for the whole server (work.MAPS); this session's newer map
        # replaces its waiting one, and a running one stops at its next chunk.
        work.MAPS.submit((self, "map"), lambda: self._compute(gen, p))

    def _compute(self, gen: int, p: LiveParams) -> None:
        from tetherdyn.maps.api import retrieval_map

        stop = work.check(lambda: self.generation, gen)
        params = {"ratio": p.ratio, "omega0": p.omega0, "law": p.law,
                  "criterion": p.criterion, "hold": p.hold, "stop_ramp": p.stop_ramp}
        try:
            stop()
            if p.control is not None:
                params.update(control=p.control, gains=p.gains, hold=CONTROL_HOLD)
                ds = self._controlled(gen, p, params, stop)
            else:
                ds = retrieval_map(p.theta0, p.c, p.ratio, p.omega0, law=p.law,
                                   criterion=p.criterion, hold=p.hold,
                                   stop_ramp=p.stop_ramp, progress=stop,
                                   max_steps=work.LIVE_MAX_STEPS)
            self._later(lambda: self._apply_map(gen, ds, params))
        except work.Superseded:
            return  # a newer map (or the page closed): nothing to show
        except (ValueError, TypeError) as exc:
            message = work.page_message(exc)
            self._later(lambda: self._fail(gen, message))
        except Exception as exc:  # shown in the page; the server keeps serving
            message = f"internal error: {type(exc).__name__}: {exc}"
            self._later(lambda: self._fail(gen, message))


    def _controlled(self, gen: int, p: LiveParams, params: dict[str, Any],
                    stop: Any) -> Any:
        """The controlled map by :func:`tetherdyn.maps.control.control_map`, a few c~ rows at a
        time (fastest first), stopping between them when superseded; the page shows the map
        filling in every :data:`~tetherdyn.explore.work.PARTIAL_EVERY_S`."""
        import time

        import xarray as xr

        from tetherdyn.core.model import amplitude
        from tetherdyn.maps.control import control_map

        rows: list[Any] = []
        order = np.arange(p.c.size)[::-1]  # the fast reel rates first
        shown = time.monotonic()
        for k in range(0, order.size, 4):
            stop()
            idx = np.sort(order[k:k + 4])
            rows.append(control_map(p.theta0, p.c[idx], p.ratio, p.control, p.gains,
                                    omega0=p.omega0, law=p.law, stop_ramp=p.stop_ramp,
                                    hold=CONTROL_HOLD))
            if k + 4 < order.size and time.monotonic() - shown >= work.PARTIAL_EVERY_S:
                shown = time.monotonic()
                part = (xr.concat(rows, "c").sortby("c").reindex(c=p.c), params, k + 4,
                        order.size)
                self._later(lambda part=part: self._apply_partial(gen, *part))
        done = xr.concat(rows, "c").sortby("c")
        energy = done["energy_end"].values
        state = done["state"].values.astype(np.int8)
        return xr.Dataset(
            {"state": (("c", "theta0"), state),
             "energy": (("c", "theta0"), energy),
             "amplitude": (("c", "theta0"), np.where(state == 0, amplitude(energy), np.nan)),
             "tumbled": (("c", "theta0"), np.full(state.shape, NOT_COMPUTED, np.uint8))},
            coords={"c": p.c, "theta0": p.theta0}, attrs=dict(done.attrs))

    def _apply_partial(self, gen: int, done: Any, params: dict[str, Any], rows: int,
                       total: int) -> None:
        """A controlled map filling in: the rows done so far (the others not computed)."""
        if gen != self.generation:
            return
        state = done["state"].fillna(-1).astype(np.int16).values
        with pn.io.hold(self.doc):
            self._paint(done["theta0"].values, done["c"].values, {
                "state": state, "energy": done["energy_end"].values,
                "amplitude": np.full(state.shape, np.nan),
                "tumbled": np.full(state.shape, NOT_COMPUTED)},
                keep_view=self.painted == gen)
            self.painted = gen
            self.status.object = (f"computing the {html.escape(params['control'])} map: "
                                  f"{rows} of {total} c~ rows done (grey: not yet)...")

    def _paint(self, th: np.ndarray, c: np.ndarray, fields: dict[str, np.ndarray],
               keep_view: bool) -> tuple[float, float, float, float]:
        """Put a map's fields in the image source (the colour chosen drawn); its extent."""
        dth = (th[-1] - th[0]) / max(1, th.size - 1) or 1e-3
        dc = (c[-1] - c[0]) / max(1, c.size - 1) or 1e-3
        self.images = {
            "state": fields["state"].astype(np.uint8),  # -1 (not computed) wraps to 255
            "energy": np.asarray(fields["energy"], dtype=np.float32),
            "amplitude": np.degrees(fields["amplitude"]).astype(np.float32)}
        key = self.w_colour.value if self.w_colour.value in COLOUR_BY else "state"
        self.map_src.data = {
            "image": [self.images[key]], **{k: [v] for k, v in self.images.items()},
            "tumbled": [np.asarray(fields["tumbled"]).astype(np.uint8)],
            "x": [th[0] - dth / 2], "y": [c[0] - dc / 2],
            "dw": [th[-1] - th[0] + dth], "dh": [c[-1] - c[0] + dc],
            "th_text": [[short(v, CELL_TEXT_TOL * dth) for v in th]],
            "c_text": [[short(v, CELL_TEXT_TOL * dc) for v in c]]}
        extent = (th[0] - dth / 2, th[-1] + dth / 2, c[0] - dc / 2, c[-1] + dc / 2)
        if not keep_view:
            self.fig.x_range.update(start=extent[0], end=extent[1])
            self.fig.y_range.update(start=extent[2], end=extent[3])
        return extent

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
        # A map that filled in (controlled) keeps the view it has; a new map shows whole.
        filled = self.painted == self.generation
        self.ds, self.params = ds, params
        th, c = ds["theta0"].values, ds["c"].values
        state = ds["state"].values
        x0, x1, y0, y1 = self._paint(th, c, {k: ds[k].values for k in (
            "state", "energy", "amplitude", "tumbled")}, keep_view=True)
        view = self._pending_view
        self._pending_view = ""
        try:
            vx0, vx1, vy0, vy1 = (float(v) for v in view.split(","))
            if all(math.isfinite(v) for v in (vx0, vx1, vy0, vy1)) and vx0 < vx1 and vy0 < vy1:
                x0, x1, y0, y1 = vx0, vx1, vy0, vy1
        except ValueError:
            pass
        if not filled or view:
            self.fig.x_range.update(start=x0, end=x1)
            self.fig.y_range.update(start=y0, end=y1)
        self._equilibria(c, params.get("law", "exponential"))
        osc, cells = int(np.sum(state == 0)), int(state.size)
        # A stored map's attributes are the file's: escaped, whatever they hold.
        flown = (f"{_text(params.get('criterion', 'energy'))}" if "control" not in params else
                 f"{_text(params['control'])} control ("
                 + ", ".join(f"{html.escape(k)} = {_text(v)}" for k, v in params["gains"].items())
                 + "), energy at the end")
        self.status.object = (
            f"R = {_text(params['ratio'])}, omega0 = {_text(params['omega0'])}, "
            f"{_text(params.get('law', 'exponential'))}, {flown}: "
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
        self.mapper.update(**COLOURINGS[key])
        self.ticker.ticks = COLOUR_TICKS[key]
        # every tick's label given (an empty dict would not replace the state's labels)
        self.colourbar.major_label_overrides = STATE_TICKS if key == "state" else {
            v: f"{v:g}" for v in COLOUR_TICKS[key]}
        self.colourbar.title = {"state": "state", "energy": "E",
                                "amplitude": "amplitude (deg)"}[key]
        if self.images:  # the drawn column changes too: Bokeh repaints the image
            self.map_src.data["image"] = [self.images[key]]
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
        texts = self.map_src.data  # the hover's text of this cell
        self.w_cell_c.value = texts["c_text"][0][i]
        self._setting_cell = False
        self.w_cell_th.value = texts["th_text"][0][j]
