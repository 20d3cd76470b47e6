"""Issue 29, figures as a class: every figure tetherdyn draws has angle axes in radians with
readable ticks, every axis label names its unit (no degrees anywhere: one convention, colour
bars included), no legend covers an axes' data area, and an equilibrium's legend entry is a
line or a marker, never a box. The same checks walk every figure the ``figures`` command
makes (slow) and the report's figures."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

#: Words of an axis label that make it an angle axis (its unit must be rad).
ANGLE_WORDS = re.compile(r"angle|amplitude|\\theta|\\varphi|x_1")
#: An axis label's unit: "(...)" at its end, or a nondimensional quantity written as such.
UNIT = re.compile(r"\([^()]*\)\s*$|\$[^$]*\$\s*$|^samples$|Omega|\\Omega")


def _draw(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    root = fig.get_figure(root=True) if hasattr(fig, "get_figure") else fig
    if root.canvas is None or not isinstance(root.canvas, FigureCanvasAgg):
        FigureCanvasAgg(root)
    root.canvas.draw()
    return root.canvas.get_renderer()


def _is_colorbar(ax) -> bool:
    return hasattr(ax, "_colorbar") or ax.get_label() == "<colorbar>"


def check_figure(fig, name: str = "") -> None:
    """The class checks on one drawn figure (see the module docstring)."""
    from matplotlib.patches import Patch

    renderer = _draw(fig)
    root = fig.get_figure(root=True) if hasattr(fig, "get_figure") else fig
    axes = [ax for ax in root.get_axes() if ax.get_visible() and ax.axison]
    data_boxes = [ax.get_window_extent(renderer) for ax in axes if not _is_colorbar(ax)]
    legends = [ax.get_legend() for ax in axes if ax.get_legend() is not None]
    legends += list(root.legends) + [lg for sf in root.subfigs for lg in sf.legends]
    for lg in legends:
        box = lg.get_window_extent(renderer)
        for data in data_boxes:
            overlap = (min(box.x1, data.x1) - max(box.x0, data.x0),
                       min(box.y1, data.y1) - max(box.y0, data.y0))
            assert min(overlap) <= 1.0, f"{name}: a legend covers an axes' data area"
        for handle, text in zip(lg.legend_handles, lg.get_texts(), strict=True):
            if "equilibri" in text.get_text() and "(saddle)" not in text.get_text():
                assert not isinstance(handle, Patch), f"{name}: {text.get_text()} is a box"
    for ax in axes:
        for axis in (ax.xaxis, ax.yaxis):
            label = axis.get_label_text()
            if not label or not axis.get_visible() or not axis.get_ticklabels():
                continue
            assert "deg" not in label and "°" not in label, f"{name}: {label!r} in degrees"
            assert UNIT.search(label), f"{name}: {label!r} names no unit"
            if ANGLE_WORDS.search(label) and "/" not in label.split("(")[0][-3:]:
                if "rad" not in label:
                    continue  # an angle-like word in a nondimensional label (rates, E)
                lo, hi = sorted(axis.get_view_interval())
                ticks = [t for t in axis.get_majorticklocs() if lo - 1e-9 <= t <= hi + 1e-9]
                assert len(ticks) >= 3, f"{name}: {label!r} has ticks {ticks}"
                shown = [t.get_text() for t in axis.get_ticklabels() if t.get_text()]
                if hi - lo >= 3 * math.pi / 8:  # multiples of pi/8, labelled as such
                    steps = np.array(ticks) / (math.pi / 8)
                    assert np.allclose(steps, np.round(steps)), f"{name}: {label!r} {ticks}"
                    assert any("pi" in s for s in shown), f"{name}: {label!r} {shown}"


# --------------------------------------------------------------------------- builders


def _small_map(ratio: float = 10.0):
    import tetherdyn as td

    return td.retrieval_map(np.linspace(-1.5, 1.5, 16), np.linspace(0.05, 0.7, 12), ratio)


def _builders():
    from tetherdyn import plots
    from tetherdyn.core.equilibria import branches

    br = branches(np.linspace(-0.75, 0.75, 61))

    def phase():
        from tetherdyn.dynamics.portrait import phase_portrait

        return plots.plot_phase_portrait(phase_portrait(0.3, n=11))

    def reel_in():
        from tetherdyn.dynamics.portrait import reel_in_runs

        return plots.plot_reel_in(reel_in_runs(0.3, 10.0, offsets=(0.03, 0.1), hold=4.0))

    def simulation():
        import tetherdyn as td

        return td.simulate(0.3, 10.0, 0.2, hold=5.0).plot()

    def phi_map():
        from tetherdyn.maps.spatial import phi_map as run
        from tetherdyn.plots.spatial import plot_phi_map

        return plot_phi_map(run(np.linspace(-0.4, 0.8, 7), [0.0, 0.05, 0.1], 0.3, 10.0),
                            0.2058)

    return {
        "fig2_bifurcation": lambda: plots.plot_bifurcation(br),
        "fig3_discriminant": lambda: plots.plot_discriminant(br),
        "fig9_eigenvalues": lambda: plots.plot_eigenvalues(br),
        "fig4_phase_portrait": phase,
        "fig5_reel_in": reel_in,
        "fig6_map": lambda: plots.plot_map(_small_map()),
        "fig7_amplitude_map": lambda: plots.plot_amplitude_map(_small_map()),
        "fig8_map_ratios": lambda: plots.plot_map_panels([_small_map(r) for r in (4.0, 10.0)]),
        "simulation_plot": simulation,
        "fig13_phi_map": phi_map,
    }


BUILDERS = _builders()


@pytest.mark.parametrize("name", list(BUILDERS))
def test_each_figure_meets_the_class_checks(name):
    check_figure(BUILDERS[name](), name)


def test_the_checks_can_fail():
    """The checker itself: a legend inside the data, a degree axis and a bare angle axis
    with two ticks are each caught."""
    from tetherdyn.plots._style import axes

    ax = axes()
    ax.plot([0, 1], [0, 1], label="a line")
    ax.legend(loc="center")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    with pytest.raises(AssertionError, match="covers"):
        check_figure(ax.figure)
    ax = axes()
    ax.plot([0, 1], [0, 1])
    ax.set_xlabel(r"angle $\theta$ (deg)")
    ax.set_ylabel("y (m)")
    with pytest.raises(AssertionError, match="degrees"):
        check_figure(ax.figure)
    ax = axes()
    ax.plot([0, 1.5], [0, 1])
    ax.set_xticks([0.0, 1.5])
    ax.set_xlabel(r"angle $\theta$ (rad)")
    ax.set_ylabel("y (m)")
    with pytest.raises(AssertionError, match="ticks"):
        check_figure(ax.figure)


def test_angle_ticks_are_multiples_of_pi_over_8_and_adapt_to_the_view():
    from tetherdyn.plots._style import angle_axis, axes

    ax = axes(width=5.0)
    ax.set_xlim(-math.pi / 2, math.pi / 2)
    angle_axis(ax.xaxis)
    _draw(ax.figure)
    ticks = ax.xaxis.get_majorticklocs()
    assert len(ticks) == 9 and np.allclose(ticks / (math.pi / 8), np.arange(-4, 5))
    labels = [t.get_text() for t in ax.xaxis.get_ticklabels()]
    assert labels[0] == r"$-\pi/2$" and labels[1] == r"$-3\pi/8$" and labels[4] == "0"
    ax.set_xlim(0.40, 0.45)  # a narrow view: decimal radians, still several ticks
    _draw(ax.figure)
    assert len([t for t in ax.xaxis.get_majorticklocs() if 0.40 <= t <= 0.45]) >= 3


def test_report_figures_meet_the_class_checks():
    """The design report's figures (history, map, window): radians, legends outside."""
    from tetherdyn.mission.config import preset
    from tetherdyn.mission.design import design
    from tetherdyn.mission.spec import Mission
    from tetherdyn.plots.design import plot_design_map, plot_history, plot_window

    d = design(Mission(**preset("tss-1r"), amplitude_limit="10 deg"))
    check_figure(plot_history(d), "history")
    check_figure(plot_window(d), "window")
    check_figure(plot_design_map(_small_map(d.ratio), d), "map")
    assert plot_history(d).axes[0].get_title().startswith("Reel-in ends")  # no "mission"


@pytest.mark.slow
def test_every_figure_of_the_figures_command(tmp_path, monkeypatch):
    """Every figure ``tetherdyn figures`` makes, as it makes it (a small grid)."""
    from tetherdyn.reports import figures as job

    made = {}
    real = job._save

    def keep(fig, path, dpi):
        made[path.stem] = fig
        real(fig, path, dpi)

    monkeypatch.setattr(job, "_save", keep)
    written = job.make_figures(tmp_path / "figs", grid=24, dpi=50)
    assert set(made) == set(job.TITLES)
    for name, fig in made.items():
        check_figure(fig, name)
    text = " ".join([w.caption for w in written]
                    + [f"{k} {v}" for w in written for k, v in w.params.items()])
    for ascii_math in ASCII_MATH:
        assert ascii_math not in text, ascii_math


#: ASCII spellings of the figures' math that a caption must not use.
ASCII_MATH = ("c~", "x1*", "theta0", "theta", "Omega", "sqrt(", "+-", "tau_r", "phi0", "m_bar")


def test_captions_use_the_figures_math_not_ascii():
    """The index captions and parameters (the text of every string of the figures job but
    its progress labels) use Unicode math (c̃, x₁*, θ₀, π), not c~, x1*."""
    import inspect

    from tetherdyn.reports import figures as job

    source = "".join(inspect.getsource(getattr(job, name)) for name in sorted(vars(job))
                     if name == "_make_figures" or name.startswith("_fig"))  # and its steps
    strings = re.findall(r'"((?:[^"\\]|\\.)*)"', source)
    # the text shown: f-string fields (code) and progress labels ("fig13 theta0-phi0 map") out
    shown = " ".join(re.sub(r"\{[^{}]*\}", "", s) for s in strings
                     if not re.match(r"fig\d+[ _]", s))
    for ascii_math in ASCII_MATH:
        assert ascii_math not in shown, ascii_math
    assert "c̃" in shown and "x₁*" in shown and "θ₀" in shown
