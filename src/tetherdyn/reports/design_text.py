"""The text output of ``tetherdyn design``: the decision first, the inputs echoed, every
number with its unit (:func:`tetherdyn.mission.units.format_quantity`, pint), tables by rich.

:func:`render` takes the same object ``design --json`` prints (with the ``decision`` and
``inputs`` of :func:`tetherdyn.mission.envelope.envelope`), so the text and the JSON agree;
:func:`render_presets` is ``design --preset list``.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from typing import Any

from tetherdyn.mission.units import format_quantity

#: Significant figures of the text tables (the JSON keeps full precision), and of the c~
#: band edges, which are bisected to 1e-6 and must show it.
DIGITS = 4
EDGE_DIGITS = 6
#: Width the tables are laid out for, columns: an ordinary terminal's 100 at most (cells
#: wrap within their column to fit).
WIDTH = 100

#: Mission inputs: (key, label, unit) in the order they are echoed.
INPUT_ROWS: tuple[tuple[str, str, str], ...] = (
    ("altitude", "altitude", "m"), ("mass_a", "end mass a", "kg"),
    ("mass_b", "end mass b", "kg"), ("length_initial", "initial length L_i", "m"),
    ("length_final", "final length L_f", "m"), ("duration", "reel-in time t_r", "s"),
    ("rate", "reel rate c", "1/s"), ("theta0", "start angle theta0", "rad"),
    ("omega0", "start rate omega0", "rad/s"), ("hold", "hold after the reel-in", "s"),
    ("amplitude_limit", "amplitude limit", "rad"), ("tension_limit", "tension limit", "N"),
    ("law", "length law", ""), ("stop_ramp", "stop ramp", "s"), ("name", "name", ""),
)
#: What an input left out means.
INPUT_DEFAULTS = {"theta0": "the recommended start", "hold": "one orbit",
                  "duration": "from the rate", "rate": "from the duration"}
#: Results of the nominal design: (key, label, unit).
RESULT_ROWS: tuple[tuple[str, str, str], ...] = (
    ("omega", "orbital rate Omega", "rad/s"), ("period", "orbital period", "s"),
    ("reduced_mass", "reduced mass", "kg"), ("rate", "reel rate c", "1/s"),
    ("c_tilde", "c~ = c / Omega", ""), ("t_reel", "reel-in time t_r", "s"),
    ("tau_reel", "tau_r = Omega t_r", ""), ("ratio", "R = L_i / L_f", ""),
    ("theta_lower", "lower equilibrium", "rad"), ("theta_upper", "upper equilibrium", "rad"),
    ("theta0", "start angle flown", "rad"), ("state", "end state", ""),
    ("amplitude", "final amplitude", "rad"), ("tension_min", "least tension", "N"),
    ("tension_max", "greatest tension", "N"), ("stop_ramp", "stop ramp flown", "s"),
    ("stop_impulse", "stop impulse (< 0: a push)", "N*s"),
    ("recommended_stop_ramp", "shortest safe stop ramp", "s"),
    ("window_tension_min", "least tension over the error window", "N"),
    ("reel_speed_max", "greatest reel speed", "m/s"),
    ("reel_accel_max", "greatest reel acceleration", "m/s**2"),
    ("growth_predicted", "error growth, predicted (R)", ""),
    ("growth_measured", "error growth, measured", ""),
)
#: Check names in a word or two, for the table columns.
CHECK_SHORT = {"no_spin": "spin", "no_slack": "slack", "no_stop_slack": "stop push",
               "amplitude_within_limit": "amplitude", "tension_above_limit": "tension",
               "window_covers_angle_error": "window", "window_tension_above_limit":
               "window tension", "tension_max_within_limit": "tension max",
               "reel_speed_within_limit": "reel speed", "reel_accel_within_limit":
               "reel accel"}
#: Check names in words.
CHECK_NAMES = {"no_spin": "ends librating (no spin)", "no_slack": "tether taut throughout",
               "no_stop_slack": "stop needs no push",
               "amplitude_within_limit": "final amplitude within the limit",
               "tension_above_limit": "tension above the limit",
               "window_covers_angle_error": "start window covers the start error",
               "window_tension_above_limit": "tension above the limit over the error window",
               "tension_max_within_limit": "greatest tension within its limit",
               "reel_speed_within_limit": "reel speed within its limit",
               "reel_accel_within_limit": "reel acceleration within its limit"}


def q(value: Any, unit: str, digits: int = DIGITS) -> str:
    """One value with its unit (an em dash for None)."""
    return format_quantity(value, unit, digits)


def _console() -> Any:
    from rich.console import Console

    return Console(file=io.StringIO(), width=WIDTH, no_color=True, highlight=False,
                   emoji=False, markup=False)


def table(title: str, columns: list[str], rows: list[list[str]],
          right: Callable[[int], bool] = lambda k: k > 0) -> str:
    """A plain-text table (rich, no colour, no trailing spaces).

    Parameters
    ----------
    title : str
        The title line ("" for none).
    columns : list of str
        Column headings.
    rows : list of list of str
        The cells, already formatted.
    right : callable
        ``right(k)`` True right-aligns column k (default: all but the first).

    Returns
    -------
    str

    Examples
    --------
    >>> table("t", ["a", "b"], [["x", "1 m"]]).splitlines()
    ['t', 'a     b', '───────', 'x   1 m']
    """
    from rich import box
    from rich.table import Table

    t = Table(box=box.SIMPLE_HEAD, pad_edge=False, show_edge=False)
    for k, col in enumerate(columns):
        t.add_column(col, justify="right" if right(k) else "left")
    for r in rows:
        t.add_row(*r)
    con = _console()
    con.print(t)
    lines = [line.rstrip() for line in con.file.getvalue().splitlines() if line.strip()]
    return "\n".join([title, *lines] if title else lines)  # the title on a line of its own


def pairs(title: str, rows: list[tuple[str, str]]) -> str:
    """A two-column (quantity, value) :func:`table`, both left-aligned."""
    return table(title, ["quantity", "value"], [list(r) for r in rows], lambda k: False)


def _verdict(go: bool) -> str:
    return "GO" if go else "NO-GO"


def decision_line(out: dict[str, Any]) -> str:
    """The decision in one sentence (which law and duration to fly, its margin)."""
    d = out["decision"]
    ramp = d.get("stop_ramp")
    fly = (f"the {d['law']} law for t_r = {q(d['t_reel'], 's')}, c~ = "
           f"{q(d['c_tilde'], '', 6)}"
           + ("" if ramp is None else ", abrupt stop" if ramp == 0 else
              f", stop ramp {q(ramp, 's')}" + (" (designed)" if d.get("stop_ramp_designed")
                                                else "")))
    basis = d["basis"]
    margin = (f"final amplitude {q(d['amplitude'], 'rad')} against the "
              f"{q(d['amplitude_limit'], 'rad')} limit (margin "
              f"{q(d['amplitude_margin'], 'rad')}), least tension {q(d['tension_min'], 'N')}")
    key, label = probability_target(d)
    if basis in ("fastest", "fastest_p_spin", "fastest_p_fail") and not d["go"]:
        failed = ", ".join(CHECK_NAMES.get(k, k) for k in d["failed"]) or "a check"
        what = ("the fastest reel-in that tolerates a "
                f"{q(d['angle_error'], 'rad')} start error" if basis == "fastest"
                else f"the fastest with {label} <= {d[key + '_max']:g}")
        advice = f"; {d['advice']}" if d["advice"] else ""
        return (f"decision: NO-GO, {fly}, {what}, fails its nominal checks ({failed} "
                f"failed){advice}")
    if basis in ("fastest_p_spin", "fastest_p_fail"):
        return (f"decision: GO, fly {fly}, the fastest with {label} <= {d[key + '_max']:g} "
                f"(estimate {d[key]:.3g})")
    if basis == "fastest":
        return (f"decision: GO, fly {fly}, the fastest reel-in that tolerates a "
                f"{q(d['angle_error'], 'rad')} start error (the edge of feasibility): "
                f"worst {margin} over the start error")
    if d["go"]:
        why = ", the law with the larger margin" if basis == "compare_laws" else ""
        return f"decision: GO, fly {fly}{why}: {margin}"
    failed = ", ".join(CHECK_NAMES.get(k, k) for k in d["failed"]) or "a check"
    what = (f"no law passes at t_r = {q(d['t_reel'], 's')}" if basis == "compare_laws"
            else f"{fly} fails")
    advice = f"; {d['advice']}" if d["advice"] else ""
    return f"decision: NO-GO, {what} ({failed} failed){advice}"


def _inputs(out: dict[str, Any]) -> str:
    m, inp = out["mission"], out.get("inputs", {})
    source = inp.get("source", {})
    if "radius" in source:
        source = {**source, "altitude": source["radius"]}
    assumed = set(inp.get("preset_assumed") or ())
    from tetherdyn.mission.config import FLOWN_NOTES

    flown = FLOWN_NOTES.get(str(inp.get("preset") or "").lower(), {})
    rows = []
    for key, label, unit in INPUT_ROWS:
        v = m.get(key)
        if key == "name" and not v:
            continue
        text = (v if isinstance(v, str) else q(v, unit)) if v is not None else \
            f"— ({INPUT_DEFAULTS.get(key, 'not given')})"
        where = source.get(key, "default" if v is not None else "")
        if where.startswith("preset") and key in assumed:
            where += " (assumed)"
        elif where.startswith("preset") and key in flown:
            where += f" ({flown[key]})"
        rows.append([label, text, where])
    title = "inputs"
    if inp.get("preset"):
        title += f" (preset {inp['preset']}: {inp.get('preset_source', '')}"
        title += "; (assumed): not flown, an example retrieval)" if assumed else ")"
    return table(title, ["input", "value", "from"], rows, lambda k: False)


def _results(out: dict[str, Any]) -> str:
    rows = [(label, q(out[key], unit) if not isinstance(out[key], str) else out[key])
            for key, label, unit in RESULT_ROWS]
    iv = out["slack_intervals"]
    rows.append(("slack", "none" if not iv else
                 f"{len(iv)} intervals, first at {q(iv[0][0], 's')}, "
                 f"{q(sum(b - a for a, b in iv), 's')} in all"))
    w = out["theta0_window"]
    rows.append(("start window (ends within the limit)",
                 "none" if w is None else f"{q(w[0], 'rad')} to {q(w[1], 'rad')}"))
    rows.append(("tension scale m_bar Omega^2 L_i", q(out["tension_scale"], "N")))
    return pairs(f"nominal design at t_r = {q(out['t_reel'], 's')}: {_verdict(out['go'])}",
                  rows)


def _checks(out: dict[str, Any]) -> str:
    rows = [[CHECK_NAMES.get(k, k), "pass" if ok else "FAIL"] for k, ok in out["checks"].items()]
    return table("checks", ["check", "result"], rows)


def _laws(out: dict[str, Any]) -> str:
    # the end state is in the amplitude ("spins"), the margin the amplitude against the
    # limit (the JSON has both): the table fits WIDTH
    rows = [[law, _verdict(r["go"]), "spins" if r["amplitude"] is None else
             q(r["amplitude"], "rad"), q(r["tension_min"], "N"), q(r["tension_max"], "N"),
             ", ".join(CHECK_SHORT.get(k, k) for k in r["failed"]) or "—"]
            for law, r in out["compare_laws"].items()]
    t = next(iter(out["compare_laws"].values()))["t_reel"]
    return table(f"length laws at t_r = {q(t, 's')}",
                  ["law", "verdict", "final amplitude", "least tension", "greatest tension",
                   "failed"], rows, lambda k: 1 < k < 5)


def _bands(out: dict[str, Any]) -> str:
    """The band table of ``--fastest`` and the note on the answer's margin."""
    from tetherdyn.mission.decision import band_rows

    f = out["fastest"]
    rows = []
    # a band is two lines, its slow edge then its fast one (the table fits WIDTH)
    for b in band_rows(f):
        if b["verdict"] == "fail":
            rows.append(["fail", q(b["c_tilde_low"], "", EDGE_DIGITS), "", "first infeasible",
                         "", ""])
            continue
        low = q(b["c_tilde_low"], "", EDGE_DIGITS)
        rows.append([
            "pass" + (" (chosen)" if b["chosen"] else ""),
            f"≤ {low} (open)" if b["open_low"] else low, q(b["t_reel_high"], "s"),
            q(b["worst_amplitude"], "rad"), q(b["tension_min"], "N"),
            # an open band's low edge is the scan's start, not an edge: no width to give
            "open" if b["open_low"] else f"±{q(100 * b['relative_width'], '', 3)} %"])
        rows.append(["", f"to {q(b['c_tilde_high'], '', EDGE_DIGITS)}",
                     f"to {q(b['t_reel_low'], 's')}", q(b["mid_amplitude"], "rad"), "", ""])
    t = table(f"reel rates c~ by band (every start within ±{q(f['angle_error'], 'rad')} "
              "of the recommended one)",
              ["verdict", "c~", "t_r", "amplitude:\nworst, mid-band", "least\ntension",
               "half-width"], rows, lambda k: k > 0)
    return t + "\n" + edge_note(f, out["mission"]["tension_limit"])


def edge_note(f: dict[str, Any], tension_limit: float) -> str:
    """What the margin of the fastest answer is: the answer is the top edge of its band.

    Examples
    --------
    >>> print(edge_note({"amplitude_margin": 5.68e-7, "tension_min": 2.76,
    ...                  "angle_error": 0.01745}, 0.0))  # doctest: +ELLIPSIS
    the answer is the top edge of its band, the fastest feasible point, so it has no margin \
in the rate: there the worst amplitude is 5.68e-7 rad (3.25e-5°) below the limit and the \
least tension 2.76 N above it...
    """
    return (
        "the answer is the top edge of its band, the fastest feasible point, so it has no "
        f"margin in the rate: there the worst amplitude is {q(f['amplitude_margin'], 'rad')} "
        f"below the limit and the least tension {q(f['tension_min'] - tension_limit, 'N')} "
        "above it; a faster rate leaves the band. The band half-width is "
        "(c~_high - c~_low) / (c~_high + c~_low), the rate error a rate flown at the band's "
        "centre tolerates, not a margin at the answer. No safety factor is applied: to buy "
        "margin, fly a slower rate inside the band, or ask for more with a wider "
        "--angle-error (the start error the whole window must tolerate, now "
        f"{q(f['angle_error'], 'rad')}).")


def probability_target(d: Any) -> tuple[str, str]:
    """(key, label) of a fastest-by-probability result or decision: P(fail) (``p_fail``,
    ``--p-fail-max``) or the deprecated P(spin) (``p_spin``, ``--p-spin-max``).

    >>> probability_target({"p_fail": 0.01}), probability_target({"p_spin": 0.01})
    (('p_fail', 'P(fail)'), ('p_spin', 'P(spin)'))
    """
    has = (lambda k: k in d) if isinstance(d, dict) else (lambda k: hasattr(d, k))
    return ("p_fail", "P(fail)") if has("p_fail") else ("p_spin", "P(spin)")


def _fastest_p_spin(out: dict[str, Any]) -> str:
    f = out["fastest"]
    key, label = probability_target(f)
    lo, hi = f[key + "_ci"]
    rows = [("c~", q(f["c_tilde"], "", 6)), ("reel-in time t_r", q(f["t_reel"], "s"))]
    if f.get("stop_ramp") is not None:
        rows.append(("stop ramp (sized for the samples)", q(f["stop_ramp"], "s")))
    return pairs(f"fastest with {label} <= {f[key + '_max']:g} (95 % upper bound)", [
        *rows, (label, f"{f[key]:.3g} (95 %: {lo:.3g} to {hi:.3g})"),
        ("samples", str(f["samples"])), ("rates tested", str(f["rows"])),
        ("first failing c~", q(f["next_c_tilde"], "", 6))])


def render(out: dict[str, Any]) -> str:
    """The text output of ``tetherdyn design``.

    Parameters
    ----------
    out : dict
        The ``design --json`` object (:func:`tetherdyn.mission.envelope.envelope` completes it).

    Returns
    -------
    str
        The decision, the inputs (each with the layer it came from), the nominal design,
        its checks, and the comparison of laws and the fastest bands when asked; no raw
        dicts, tuples or None.

    Examples
    --------
    >>> from tetherdyn.mission.envelope import envelope
    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...             length_initial="20 km", length_final="2 km", duration="3 h", hold=0)
    >>> text = render(envelope(design(m).summary(), layers=[("flags", {})]))
    >>> print(text.splitlines()[0])
    decision: GO, fly the exponential law for t_r = 10800 s (3 h), c~ = 0.184292, stop ramp \
98.28 s (designed): final amplitude 0.08736 rad (5.01°) against the 1.571 rad (90°) limit \
(margin 1.483 rad (85°)), least tension 0.3416 N
    """
    parts = [decision_line(out), _inputs(out), _results(out), _checks(out)]
    parts.append(out["recommended"] + ".")
    from tetherdyn.mission.design import DEPRECATED_KEYS_NOTE

    # the deprecation of two JSON keys concerns JSON readers only
    parts += [f"warning: {w}" for w in out.get("warnings", []) if w != DEPRECATED_KEYS_NOTE]
    f = out.get("fastest")
    if f is not None:
        parts.append(_fastest_p_spin(out) if "p_spin" in f else _bands(out))
    if out.get("compare_laws"):
        parts.append(_laws(out))
    return "\n\n".join(parts)


def render_presets() -> str:
    """``design --preset list``: every preset's parameters, with units, and its source.

    Examples
    --------
    >>> print(render_presets().splitlines()[0])
    tss-1r: Stone & Bonifazi, GRL 25(4) 1998
    """
    from tetherdyn.mission.config import FLOWN_NOTES, PRESETS, provenance
    from tetherdyn.mission.units import parse

    dims = {"altitude": ("length", "m"), "mass_a": ("mass", "kg"), "mass_b": ("mass", "kg"),
            "length_initial": ("length", "m"), "length_final": ("length", "m"),
            "duration": ("time", "s")}
    labels = dict((k, label) for k, label, _ in INPUT_ROWS)
    parts = []
    for name, p in PRESETS.items():
        where = provenance(name)
        notes = FLOWN_NOTES.get(name, {})
        rows = [[labels.get(k, k), str(v), q(parse(v, dims[k][0], k), dims[k][1]),
                 ("flight (source)" + (f": {notes[k]}" if k in notes else ""))
                 if where[k] == "source" else "assumed (example retrieval)"]
                for k, v in p.items() if k in dims]
        parts.append(f"{name}: {p['source']}\n"
                     + table("", ["input", "as given", "SI", "from"], rows,
                             lambda k: k in (1, 2)))
    parts.append("flight (source): the flown mission's value, from the publication; "
                 "assumed: no flight retrieved its tether, so the final length and the "
                 "reel-in time are an example retrieval, to be overridden")
    return "\n\n".join(parts)
