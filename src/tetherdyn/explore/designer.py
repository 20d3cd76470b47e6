"""The explorer's designer panel: a mission in physical units, parsed like
``tetherdyn design``, designed on the explorer's worker with
:func:`tetherdyn.mission.design.design`, and put on the map (the recommended start and its window).

:class:`DesignerPanel` is a mixin of :class:`tetherdyn.explore.app.Explorer`: it writes the map
panel's ``mission_src`` and ``window_src`` and, for a live map, the session's R, law, omega0
and stop-ramp controls.
"""

from __future__ import annotations

import html
import math
from typing import Any

import panel as pn

from tetherdyn.core import checks as _checks
from tetherdyn.core.laws import LAW_NAMES

from . import work

#: The designer's inputs at start: TSS-1R's orbit and masses, R = 10 in 3 h, a 10 deg limit.
DESIGN_DEFAULTS = {"altitude": "300 km", "mass_a": "1e5 kg", "mass_b": "518 kg",
                   "length_initial": "20.7 km", "length_final": "2.07 km",
                   "duration": "3 h", "amplitude_limit": "10 deg", "stop_ramp": "auto",
                   "angle_error": "1 deg"}


class DesignerPanel:
    """The mission designer of one session (a mixin of
    :class:`~tetherdyn.explore.app.Explorer`).

    Examples
    --------
    >>> from tetherdyn.explore.app import Explorer
    >>> from tetherdyn.explore.designer import DesignerPanel
    >>> issubclass(Explorer, DesignerPanel)
    True
    """

    def _build_designer(self) -> None:
        t = pn.widgets.TextInput
        self.design_inputs = {
            key: t(name=key.replace("_", " "), value=DESIGN_DEFAULTS.get(key, ""), width=140,
                   css_classes=[f"td-d-{key}"])
            for key in ("altitude", "mass_a", "mass_b", "length_initial", "length_final",
                        "duration", "rate", "amplitude_limit", "tension_limit", "hold",
                        "stop_ramp", "angle_error")}
        self.design_inputs["stop_ramp"].placeholder = "auto, or a time, e.g. 2 min"
        self.design_inputs["hold"].placeholder = "one orbit"
        self.design_inputs["rate"].placeholder = "or a rate, e.g. 2e-4 1/s"
        self.w_design_law = pn.widgets.Select(name="law", options=list(LAW_NAMES),
                                              value="exponential", width=140)
        self.w_design_go = pn.widgets.Button(name="Put the mission on the map",
                                             button_type="primary", css_classes=["td-d-go"])
        self.w_design_go.on_click(lambda _e: self.run_design())
        self.design_out = pn.pane.HTML("", css_classes=["td-design"], width=520)

    def run_design(self) -> None:
        """Parse the designer's inputs like ``tetherdyn design`` and run it on a worker
        (:data:`~tetherdyn.explore.work.CELLS`, off the server's event loop).

        Returns
        -------
        None
            The result arrives on the page later (or an error in the error pane).
        """
        from tetherdyn.mission import units
        from tetherdyn.mission.config import merge_layers, mission_from

        values = {k: w.value.strip() for k, w in self.design_inputs.items() if w.value.strip()}
        values["law"] = _checks.choice("law", self.w_design_law.value, LAW_NAMES)
        err_text = values.pop("angle_error", "0")
        try:
            err = _checks.nonnegative("angle error (rad)",
                                      units.parse(err_text, "angle", "angle error"))
            mission = mission_from(merge_layers([("designer", values)]))
        except (ValueError, TypeError) as exc:
            self.show_error(str(exc))
            return
        self.spinner.value = True
        self.design_out.object = "designing..."
        work.CELLS.submit((self, "design"), lambda: self._design(mission, err))

    def _design(self, mission: Any, err: float) -> None:
        from tetherdyn.mission.design import design

        try:
            d = design(mission, angle_error=err)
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
        from tetherdyn.mission.decision import decide
        from tetherdyn.reports.design_text import CHECK_NAMES, decision_line

        dec = decide(d.summary())  # the decision the CLI, the JSON and the report show
        checks = "".join(f"<li>{'pass' if v else '<b>FAIL</b>'} "
                         f"{html.escape(CHECK_NAMES.get(k, k))}</li>"
                         for k, v in d.checks.items())
        warns = "".join(f"<li>warning: {html.escape(w)}</li>" for w in d.warnings)
        self.design_out.object = (
            f"<div style='font-size:1.1em'>design verdict: <b class='td-go'>"
            f"{'GO' if dec['go'] else 'NO-GO'}</b></div>"
            f"<div class='td-decision'>{html.escape(decision_line({'decision': dec}))}</div>"
            f"<div>start window: <span class='td-window'>{window}</span></div>"
            f"<ul>{checks}{warns}</ul><div>{html.escape(d.recommended)}.</div>")
        if self.stored is None:  # show the mission on its own map: its R, law, omega0, ramp
            self.w_law.value = d.mission.law
            self.w_omega0.value = repr(d.omega0 / d.orbit_rate)
            self.w_ramp.value = f"{d.stop_ramp * d.orbit_rate:.6g}"
            self.w_ratio.value = repr(d.ratio)
        elif abs(float(self.params.get("ratio", d.ratio)) - d.ratio) > 1e-9 * d.ratio:
            self.design_out.object += (f"<div><b>note:</b> the stored map has R = "
                                       f"{self.params['ratio']:g}, the mission R = "
                                       f"{d.ratio:g}</div>")

