"""The text output of ``tetherdyn validate``: the reduced model beside the higher-fidelity
one, every number with its unit, slack summarised (count, total, first and last, peak snap
load), the higher-fidelity model named as it is (inertial or elastic)."""

from __future__ import annotations

from typing import Any

from tetherdyn.reports.design_text import pairs, q, table

#: Rows of the side-by-side table: (key stem, label, unit); rates are d theta / d tau.
MODEL_ROWS: tuple[tuple[str, str, str], ...] = (
    ("theta_end", "angle at the end of the reel-in (wrapped)", "rad"),
    ("omega_end", "rate at the end (d theta / d tau)", ""),
    ("state", "end state", ""), ("tension_max", "greatest tension", "N"),
    ("tension_min", "least tension", "N"), ("phi_end", "out-of-plane angle at the end", "rad"),
    ("phi_rate_end", "out-of-plane rate at the end (d phi / d tau)", ""),
    ("phi_max", "largest out-of-plane angle", "rad"),
)


def render(out: dict[str, Any]) -> str:
    """The text output of ``tetherdyn validate``.

    Parameters
    ----------
    out : dict
        The ``validate --json`` object (:func:`tetherdyn.fidelity.compare.compare`).

    Returns
    -------
    str
        The verdicts, a side-by-side table of the two models, the slack summaries and the
        comparison's figures of merit.
    """
    label = out.get("higher_fidelity", "inertial")
    models = [label] + (["beads"] if "state_beads" in out else [])  # validate --beads
    agree = "agree" if out["verdicts_agree"] else "DISAGREE"
    head = f"libration verdicts {agree}: reduced {out['state_reduced']}" + "".join(
        f", {k} {out[f'state_{k}']}" for k in models)
    if "slack_agree" in out:
        head += "\n" + slack_line(out, label)
    head += "".join(f"\nwarning: {w}" for w in out.get("warnings", []))
    rows = []
    for stem, text, unit in MODEL_ROWS:
        vals = [out.get(f"{stem}_{k}") for k in ("reduced", *models)]
        if all(v is None for v in vals):
            continue
        rows.append([text] + [v if isinstance(v, str) else q(v, unit) for v in vals])
    side = table(f"{out['model_reduced']} against "
                 + " and ".join(out[f"model_{k}"] for k in models),
                 ["quantity", "reduced", *models], rows, lambda k: k > 0)
    parts = [head, side]
    slacked = [k for k in ("reduced", *models) if f"slack_{k}" in out]
    if f"slack_{label}" in out:
        parts.append(slack_table({m: out[f"slack_{m}"] for m in slacked}))
    merit = [("largest angle difference over the reel-in", q(out["max_theta_difference"], "rad"))]
    if "state_beads" in out:
        merit += [("largest angle difference, beads", q(out["max_theta_difference_beads"], "rad")),
                  ("tether mass (beads)", q(out["tether_mass"], "kg")),
                  ("beads at the start, at the end", f"{out['beads']}, {out['beads_left']}")]
    if "max_phi_difference" in out:
        merit.append(("largest out-of-plane difference", q(out["max_phi_difference"], "rad")))
    merit += [("reel-in tau_r (Omega0 t_r)", q(out["tau_reel"], "")),
              ("hold (tau; 2 pi is one orbit)", q(out["hold"], "")),
              ("L_i / perigee radius", q(out["length_over_radius"], ""))]
    if "upper_mass" in out:
        merit.append(("upper end (farther from the Earth at theta = 0)",
                      f"mass {out['upper_mass']}"))
    if "plot" in out:
        merit.append(("plot", out["plot"]))
    return "\n\n".join([*parts, pairs("comparison", merit)])


def slack_table(summaries: dict[str, dict[str, Any]]) -> str:
    """Slack of each model in one row: count, total, first and last time, peak snap load."""
    rows = [[model, str(s["count"]), q(s["duration"], "s"), q(s["first"], "s"),
             q(s["last"], "s"), q(s["snap_load_max"], "N")] for model, s in summaries.items()]
    return table("slack (times from the start of the reel-in)",
                  ["model", "intervals", "in all", "first from", "last until",
                   "peak snap load"], rows)


def slack_line(out: dict[str, Any], label: str) -> str:
    """One line: do the two models agree on slack (yes/no, one rule: the tension <= 0
    anywhere, an abrupt stop's push included), and each verdict.

    Parameters
    ----------
    out : dict
        The ``validate --json`` object.
    label : str
        The higher-fidelity model's name in its keys.

    Returns
    -------
    str

    Examples
    --------
    >>> slack_line({"slack_agree": False, "stop_slack_reduced": True,
    ...             "slack_verdicts": {"reduced": True, "elastic": False}}, "elastic")
    'slack verdicts DISAGREE: reduced slack (the abrupt stop needs a push), elastic taut'
    """
    verdicts = out["slack_verdicts"]

    def word(model: str) -> str:
        if not verdicts[model]:
            return "taut"
        return ("slack (the abrupt stop needs a push)"
                if model == "reduced" and out.get("stop_slack_reduced") else "slack")

    agree = "agree" if out["slack_agree"] else "DISAGREE"
    return f"slack verdicts {agree}: " + ", ".join(f"{k} {word(k)}" for k in verdicts)
