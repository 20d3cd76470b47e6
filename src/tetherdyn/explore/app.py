"""The explorer's page: one :class:`Explorer` per browser session (Panel + Bokeh).

Layout: the controls on the left; the map in the middle (zoom, pan, hover, click); the clicked
cell's trajectory (phase plane, theta(tau), tension) and its summary on the right; below, the
designer and the exports. Long work (a live map, a clicked cell, a design) runs on the
explorer's workers (:mod:`~tetherdyn.explore.work`: daemon threads, bounded, superseded work
stops) and comes back to the page with ``doc.add_next_tick_callback``, so the busy indicator
shows meanwhile, other visitors are served and Ctrl-C never waits for it. Nothing starts
before the page's websocket is open (``pn.state.onload``).

The page is assembled from one module per panel: :mod:`~tetherdyn.explore.map_panel`,
:mod:`~tetherdyn.explore.trajectory_panel`, :mod:`~tetherdyn.explore.designer` and
:mod:`~tetherdyn.explore.exports`; the input parsing is :mod:`~tetherdyn.explore.inputs`.
This module holds the session: its controls, error pane, permalink and layout.

Nothing here computes physics: every number shown comes from :func:`tetherdyn.retrieval_map`,
:func:`tetherdyn.simulate`, :func:`tetherdyn.core.equilibria.branches` or
:func:`tetherdyn.mission.design.design`.
"""

from __future__ import annotations

import html
import threading
from typing import Any

import panel as pn
from panel.io.state import set_curdoc

from tetherdyn._lazy import moved_names
from tetherdyn.core.control import CONTROLLERS
from tetherdyn.core.laws import LAW_NAMES
from tetherdyn.maps.criteria import CRITERIA
from tetherdyn.maps.inputs import DEFAULT_SIGN_CHANGE_HOLD

from . import work
from .designer import DesignerPanel
from .exports import ExportPanel
from .inputs import DEFAULT_POINTS, DEFAULT_TRAJECTORY_HOLD, OPEN_LOOP, short
from .map_panel import COLOUR_BY, MAP_HEIGHT, MapPanel
from .trajectory_panel import TrajectoryPanel

__all__ = ["Explorer"]

#: Names this module used to re-export, each with the module that defines it: they
#: still import from here, with a DeprecationWarning, until 0.2.
MOVED = {**dict.fromkeys(("ENERGY_COLOUR_MAX", "EQUILIBRIUM_SAMPLES", "STATE_COLOURS",
                          "STATE_NAMES", "STATE_TICKS"), "tetherdyn.explore.map_panel"),
         **dict.fromkeys(("LiveParams", "MAX_LIVE_POINTS", "angle", "fmt", "integer",
                          "live_params", "load_stored", "number", "warm_up",
                          "warm_up_controllers"), "tetherdyn.explore.inputs"),
         "DESIGN_DEFAULTS": "tetherdyn.explore.designer",
         "SUMMARY_ROWS": "tetherdyn.explore.trajectory_panel"}
__getattr__ = moved_names(__name__, MOVED)


#: The error pane's look (an alert box): its text is always plain, escaped.
ERROR_STYLE = {"color": "#842029", "background": "#f8d7da", "border": "1px solid #f5c2c7",
               "border-radius": "4px", "padding": "6px 12px"}


class Explorer(MapPanel, TrajectoryPanel, DesignerPanel, ExportPanel):
    """One browser session of the explorer; ``layout`` is the Panel object served.

    Parameters
    ----------
    stored : xarray.Dataset, optional
        A stored map or sweep (:func:`~tetherdyn.explore.inputs.load_stored`); None computes
        maps live from the page's controls.

    Examples
    --------
    An explorer needs a Panel session: :func:`tetherdyn.explore.make_server` serves one per
    visitor at ``/explore``. It is built from one class per panel:

    >>> from tetherdyn.explore.app import Explorer
    >>> [k.__name__ for k in Explorer.__mro__[1:5]]
    ['MapPanel', 'TrajectoryPanel', 'DesignerPanel', 'ExportPanel']
    """

    def __init__(self, stored: Any = None) -> None:
        self.doc = pn.state.curdoc
        self.location = pn.state.location
        self.stored = stored
        self.ds: Any = None
        self.params: dict[str, Any] = {}
        self.result: Any = None
        self.generation = 0  # of the map; a job of an older one stops (work.check)
        self.cell_generation = 0  # of the clicked cell
        self._partial: Any = None  # (generation, reel-in run, hold) while its hold is flown
        self.painted = -1  # the map generation drawn in part (a controlled map filling in)
        self._ready = False
        self._setting_cell = False
        # Work that ends before the page is shown waits for it (a result scheduled on the
        # document before its session exists can be lost: the page said "computing").
        self._loaded = False
        self._at_load: list[Any] = []
        self._load_lock = threading.Lock()
        self._build_widgets()
        self._build_map()
        self._build_verdict()
        self.layout = self._build_layout()
        self._restore(self._query())
        self._ready = True
        # The first map starts now, while the browser loads the page; its result is shown
        # once the page is (see _later).
        self.refresh()
        pn.state.onload(self._on_load)
        if self.doc is not None:
            self.doc.on_session_destroyed(self._closed)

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
        self.w_control = pn.widgets.Select(name="controller", value=OPEN_LOOP, width=130,
                                           options=[OPEN_LOOP, *CONTROLLERS],
                                           css_classes=["td-control"])
        # One input per gain of any controller; the chosen controller's are shown.
        self.w_gains = {g.name: t(name=f"gain {g.name}", value=short(g.default), width=130,
                                  css_classes=[f"td-gain-{g.name}"], visible=False)
                        for ctl in CONTROLLERS.values() for g in ctl.gains}
        self.w_colour = pn.widgets.RadioButtonGroup(name="colour by", options=list(COLOUR_BY),
                                                    value="state", css_classes=["td-colour"])
        self.live_widgets = {"ratio": self.w_ratio, "omega0": self.w_omega0, "law": self.w_law,
                             "stop_ramp": self.w_ramp, "criterion": self.w_criterion,
                             "hold": self.w_hold, "c_points": self.w_cpts,
                             "theta0_points": self.w_thpts, "c_lo": self.w_clo,
                             "c_hi": self.w_chi, "theta0_lo": self.w_thlo,
                             "theta0_hi": self.w_thhi, "control": self.w_control,
                             **{f"gain_{k}": w for k, w in self.w_gains.items()}}
        self.w_control.param.watch(lambda _e: self._show_gains(), "value")
        self.w_cell_c = t(name="cell c~", value="", css_classes=["td-cell-c"], width=150)
        self.w_cell_th = t(name="cell theta0 (rad)", value="", css_classes=["td-cell-th"],
                           width=150)
        self.w_traj_hold = t(name="hold shown", value=f"{DEFAULT_TRAJECTORY_HOLD:.6g}",
                             width=90, css_classes=["td-traj-hold"])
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
        # HTML of escaped text, not Markdown: a message quotes what the URL or a file held.
        self.error = pn.pane.HTML("", visible=False, css_classes=["td-error"], min_width=300,
                                  styles=ERROR_STYLE)
        for w in (*self.live_widgets.values(), *self.sliders.values()):
            w.param.watch(lambda _e: self.refresh(), "value")
        self.w_colour.param.watch(lambda _e: self._recolour(), "value")
        for w in (self.w_cell_c, self.w_cell_th, self.w_traj_hold):
            w.param.watch(lambda _e: self.run_cell(), "value")

    def _show_gains(self) -> None:
        """Show the chosen controller's gain inputs (with their meaning as a tooltip)."""
        ctl = CONTROLLERS.get(self.w_control.value)
        names = {g.name: g.doc for g in ctl.gains} if ctl is not None else {}
        for name, w in self.w_gains.items():
            w.visible = name in names
            if name in names:
                w.description = names[name]

    def show_error(self, message: str) -> None:
        """Show ``message`` in the page's error pane.

        Parameters
        ----------
        message : str
            What was wrong (shown escaped).

        Returns
        -------
        None
        """
        self.error.object = f"<b>error:</b> {html.escape(message)}"
        self.error.visible = True

    def _closed(self, _context: Any) -> None:
        """The page closed: its waiting work is dropped and its running work stops."""
        self.generation += 1
        self.cell_generation += 1
        for worker, kind in ((work.MAPS, "map"), (work.CELLS, "cell"), (work.CELLS, "design")):
            worker.cancel((self, kind))

    def clear_error(self) -> None:
        """Hide the error pane.

        Returns
        -------
        None
        """
        self.error.visible = False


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
        self._show_gains()
        if query.get("hold_shown"):  # validated when the cell is run
            self.w_traj_hold.value = query["hold_shown"]
        self._pending_cell = (query.get("cell_c", ""), query.get("cell_theta0", ""))
        self._pending_view = query.get("view", "")

    def _update_url(self) -> None:
        loc = self.location
        if loc is None:
            return
        q = {"colour": self.w_colour.value}
        if self.stored is None:
            ctl = CONTROLLERS.get(self.w_control.value)
            shown = {f"gain_{g.name}" for g in ctl.gains} if ctl is not None else set()
            q.update({k: str(w.value) for k, w in self.live_widgets.items()
                      if not k.startswith("gain_") or k in shown})
        else:
            q.update({k: str(w.value) for k, w in self.sliders.items()})
        if self.w_cell_c.value and self.w_cell_th.value:
            q.update(cell_c=self.w_cell_c.value, cell_theta0=self.w_cell_th.value,
                     hold_shown=str(self.w_traj_hold.value))
        xr_, yr = self.fig.x_range, self.fig.y_range
        q["view"] = ",".join(f"{v:.8g}" for v in (xr_.start, xr_.end, yr.start, yr.end))
        loc.update_query(**q)


    def _later(self, fn: Any) -> None:
        """Run ``fn`` on this session's event loop, with this session as Panel's current
        document (a worker thread's result must not land in another visitor's page); before
        the page is shown, once it is (:meth:`_on_load`)."""
        doc = self.doc

        def run() -> None:
            with set_curdoc(doc):
                fn()

        with self._load_lock:
            if not self._loaded:
                self._at_load.append(fn)
                return
        doc.add_next_tick_callback(run)

    def _on_load(self) -> None:
        """The page is shown: what finished meanwhile is shown now, then the designer and
        the exports are added below (a first page with fewer widgets lays out sooner)."""
        with self._load_lock:
            self._loaded = True
            waiting, self._at_load = self._at_load, []
        for fn in waiting:
            fn()
        self.doc.add_next_tick_callback(self._add_below)

    def built(self) -> None:
        """Build the panels that follow the first page (the plots, the designer, the
        exports), once; what draws into them calls this first.

        Returns
        -------
        None
        """
        if not hasattr(self, "traj_figs"):
            self._build_trajectory()
            self._build_designer()
            self._build_exports()

    def _add_below(self) -> None:
        """The trajectory's tabs, the designer and the exports, after the first page."""
        self.built()
        with pn.io.hold(self.doc):
            self.traj.append(pn.Tabs(("phase plane", self.traj_figs[0]),
                                     ("theta(tau)", self.traj_figs[1]),
                                     ("tension", self.traj_figs[2]),
                                     ("dumbbell", pn.Column(self.anim_fig, self.player)),
                                     ("summary", self.summary), dynamic=True))
            designer = pn.Column("### Designer", pn.GridBox(*self.design_inputs.values(),
                                                            self.w_design_law, ncols=5),
                                 self.w_design_go, self.design_out)
            exports = pn.Column("### Export", pn.Row(self.w_png, self.dl_nc, self.dl_zarr),
                                pn.Row(self.dl_csv, self.dl_json),
                                pn.pane.Markdown("Permalink: the address bar holds this "
                                                 "view."))
            self.layout.append(pn.Row(designer, exports))


    # ------------------------------------------------------------------ layout

    def _build_layout(self) -> Any:
        if self.stored is None:
            w, g = self.live_widgets, self.w_gains
            controls = pn.Column(
                "### Live map", pn.Row(w["ratio"], w["omega0"]), pn.Row(w["law"], w["stop_ramp"]),
                pn.Row(w["criterion"], w["hold"]), pn.Row(w["c_points"], w["theta0_points"]),
                pn.Row(w["c_lo"], w["c_hi"]), pn.Row(w["theta0_lo"], w["theta0_hi"]),
                pn.Row(self.w_control, g["k"]), pn.Row(g["a"], g["b"]),
                pn.Row(g["t_min"], g["t_max"]), width=300)
        else:
            controls = pn.Column("### Stored map", *self.sliders.values(), width=300)
        header = pn.Row(pn.pane.Markdown("## tetherdyn explore", margin=(0, 10)),
                        self.spinner, self.status)
        # The first page: the controls, the map and the cell's verdict. The trajectory's
        # plots (only the tab shown drawn), the designer and the exports follow once it is
        # shown (_add_below), so the map comes first.
        self.traj = pn.Column(pn.Row(self.w_cell_c, self.w_cell_th, self.w_traj_hold),
                              self.verdict, min_height=MAP_HEIGHT)
        return pn.Column(header, self.error,
                         pn.Row(controls, pn.Column(self.map_pane, pn.Row(
                             pn.pane.Markdown("colour by", margin=(12, 5, 0, 40)),
                             self.w_colour)), self.traj))
