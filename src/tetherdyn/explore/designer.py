"""The explorer's designer panel: a mission in physical units, parsed like
``tetherdyn design``, designed on the explorer's worker with
:func:`tetherdyn.mission.design.design`, and put on the map (the recommended start and its window).

:class:`DesignerPanel` is a mixin of :class:`tetherdyn.explore.app.Explorer`: it writes the map
panel's ``mission_src`` and ``window_src`` and, for a live map, the session's R, law, omega0
and stop-ramp controls.
"""

from __future__ import annotations

import html
from typing import Any

import panel as pn

from tetherdyn.core import checks as _checks
from tetherdyn.core.laws import LAW_NAMES

from . import work
from .inputs import short


def decision_html(out: dict[str, Any]) -> str:
    """The designer's result: the decision of ``tetherdyn design`` (``out["decision"]``, of
    :func:`tetherdyn.mission.decision.decide`) as HTML, rendered, not re-derived: the
    verdict, the CLI's decision line, the plan and its margins with their units, what to
    change (the decision's advice: the stop ramp's among it), then the checks in words.

    Parameters
    ----------
    out : dict
        The ``design --json`` object (:func:`tetherdyn.mission.envelope.envelope`).

    Returns
    -------
    str
        HTML, every text escaped.

    Examples
    --------
    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> from tetherdyn.mission.envelope import envelope
    >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...             length_initial="20 km", length_final="2 km", duration="3 h", hold=0)
    >>> page = decision_html(envelope(design(m).summary(), layers=[("designer", {})]))
    >>> ">GO</b>" in page, "no_spin" in page
    (True, False)
    """
    from tetherdyn.reports.design_text import CHECK_NAMES, decision_line, q

    dec = out["decision"]
    e = html.escape
    w = dec["theta0_window"]
    ramp = dec["stop_ramp"]
    rows = [
        ("law", dec["law"]), ("reel-in time t_r", q(dec["t_reel"], "s")),
        ("reel rate c~ = c / Omega", q(dec["c_tilde"], "", 6)),
        ("reel rate c", q(dec["rate"], "1/s")),
        ("stop ramp", "abrupt stop" if not ramp else q(ramp, "s") + (
            " (designed)" if dec["stop_ramp_designed"] else "")),
        ("shortest safe stop ramp", q(dec["recommended_stop_ramp"], "s")),
        ("start angle theta0", q(dec["theta0"], "rad")),
        ("start window", "none" if w is None else f"{q(w[0], 'rad')} to {q(w[1], 'rad')}"),
        ("start error tolerated", q(dec["angle_error"], "rad")),
        ("final amplitude", f"{q(dec['amplitude'], 'rad')} (limit "
                            f"{q(dec['amplitude_limit'], 'rad')}, margin "
                            f"{q(dec['amplitude_margin'], 'rad')})"),
        ("least tension", f"{q(dec['tension_min'], 'N')} (limit "
                          f"{q(dec['tension_limit'], 'N')}, margin "
                          f"{q(dec['tension_margin'], 'N')})")]
    table = "".join(f"<tr><td>{e(k)}</td><td class='td-dec-{i}'>{e(v)}</td></tr>"
                    for i, (k, v) in enumerate(rows))
    checks = "".join(f"<li>{'pass' if ok else '<b>FAIL</b>'} {e(CHECK_NAMES.get(k, k))}</li>"
                     for k, ok in (dec["checks"] or {}).items())
    advice = (f"<div class='td-advice'><b>what to change:</b> {e(dec['advice'])}</div>"
              if dec["advice"] else "")
    warns = "".join(f"<li>warning: {e(x)}</li>" for x in out.get("warnings", ())
                    if "deprecated" not in x)
    verdict = "GO" if dec["go"] else "NO-GO"
    colour = "#1e7b34" if dec["go"] else "#b02a37"
    return (f"<div class='td-design-out'><div style='font-size:1.1em'>design verdict: "
            f"<b class='td-go' "
            f"style='color:{colour}'>{verdict}</b></div>"
            f"<div class='td-decision'>{e(decision_line(out))}</div>{advice}"
            f"<table class='td-table' style='font-size:0.85em'>{table}</table>"
            f"<ul>{checks}{warns}</ul><div>{e(out['recommended'])}.</div></div>")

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
        layers = [("designer", values)]
        work.CELLS.submit((self, "design"), lambda: self._design(mission, err, layers))

    def _design(self, mission: Any, err: float, layers: list[Any]) -> None:
        from tetherdyn.mission.design import design
        from tetherdyn.mission.envelope import envelope

        try:
            d = design(mission, angle_error=err)
            # the object `tetherdyn design --json` prints, its decision included
            out = envelope(d.summary(), layers=layers, options={"angle_error": err})
        except Exception as exc:  # a bad mission (ValueError) or worse: shown in the page
            message = str(exc) if isinstance(exc, (ValueError, TypeError)) else (
                f"internal error: {type(exc).__name__}: {exc}")
            self._later(lambda: self._design_failed(message))
            return
        self._later(lambda: self._show_design(d, out))

    def _design_failed(self, message: str) -> None:
        self.spinner.value = False
        self.design_out.object = ""
        self.show_error(message)

    def _show_design(self, d: Any, out: dict[str, Any]) -> None:
        self.spinner.value = False
        self.clear_error()
        self.mission_src.data = {"x": [d.theta0], "y": [d.c_tilde]}
        if d.theta0_window is not None:
            self.window_src.data = {"x0": [d.theta0_window[0]], "x1": [d.theta0_window[1]],
                                    "y": [d.c_tilde]}
        else:
            self.window_src.data = {"x0": [], "x1": [], "y": []}
        self.design_out.object = decision_html(out)
        if self.stored is None:  # show the mission on its own map: its R, law, omega0, ramp
            self.w_law.value = d.mission.law
            self.w_omega0.value = f"{d.omega0 / d.orbit_rate:.6g}"
            self.w_ramp.value = f"{d.stop_ramp * d.orbit_rate:.6g}"  # D = Omega x the ramp
            self.w_ratio.value = short(d.ratio)
        elif abs(float(self.params.get("ratio", d.ratio)) - d.ratio) > 1e-9 * d.ratio:
            self.design_out.object += (f"<div><b>note:</b> the stored map has R = "
                                       f"{self.params['ratio']:g}, the mission R = "
                                       f"{d.ratio:g}</div>")

