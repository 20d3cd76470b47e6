"""The Python API's discoverable names and ``.plot()`` methods.

``dir(tetherdyn)`` lists the whole public API, lazy names included, without loading them;
a simulation result, a map Dataset (``ds.tetherdyn``) and a design result each have a
``.plot()`` that returns a matplotlib Figure drawing that result. The plotting backend is
loaded at call time (the layers below ``plots`` never import it statically: the
import-linter contract checks that, and the fresh interpreter below that it stays unloaded).
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure

import tetherdyn as td

LAZY_API = ("retrieval_map", "sweep", "boundaries", "open_map", "write_map", "design",
            "Mission", "Design", "plots")


def test_dir_lists_the_lazy_api_without_loading_it():
    code = ("import sys, tetherdyn as td; names = dir(td); "
            f"print(all(n in names for n in {LAZY_API!r}), "
            "any(m in sys.modules for m in ('matplotlib', 'numba', 'tetherdyn.plots')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["True", "False"]
    assert set(LAZY_API) <= set(td.__all__)
    from tetherdyn.mission import design as mission_design

    assert td.Mission is mission_design.Mission and td.design is mission_design.design
    assert td.plots.plot_map is not None and td.plots.__name__ == "tetherdyn.plots"


def test_simulation_result_plot_draws_the_run():
    r = td.simulate(0.3, 10.0, 0.2, hold=10.0)
    fig = r.plot()
    assert isinstance(fig, Figure)
    axes = fig.get_axes()
    assert len(axes) == 3  # phase plane, theta(tau), tension(tau)
    theta_line = axes[1].get_lines()[0]
    np.testing.assert_array_equal(theta_line.get_xdata(), r.tau)
    np.testing.assert_array_equal(theta_line.get_ydata(), r.theta)
    np.testing.assert_array_equal(axes[2].get_lines()[0].get_ydata(), r.tension)
    assert "oscillating" in fig.subfigs[0].get_suptitle()


def test_map_dataset_accessor_plots_one_map():
    th, c = np.linspace(-1.5, 1.5, 12), np.linspace(0.05, 0.7, 9)
    ds = td.retrieval_map(th, c, 10.0)
    fig = ds.tetherdyn.plot()
    assert isinstance(fig, Figure)
    image = fig.axes[0].get_images()[0].get_array()
    np.testing.assert_array_equal(np.asarray(image), (ds["state"].values == 0).astype(float))
    amp = ds.tetherdyn.plot(kind="amplitude")
    assert isinstance(amp, Figure) and "amplitude" in amp.axes[0].get_title().lower()
    with pytest.raises(ValueError, match="kind must be one of state, amplitude"):
        ds.tetherdyn.plot(kind="energy")
    sw = td.sweep(th, c, [5.0, 10.0])
    with pytest.raises(ValueError, match=r"holds 2 maps .*ds.isel\(ratio=0\)"):
        sw.tetherdyn.plot()
    one = sw.isel(ratio=1).tetherdyn.plot()
    np.testing.assert_array_equal(np.asarray(one.axes[0].get_images()[0].get_array()),
                                  (ds["state"].values == 0).astype(float))
    with pytest.raises(ValueError, match="not a tetherdyn theta0-c~ map"):
        ds[["energy"]].tetherdyn.plot()


@pytest.mark.slow  # ~6 s: a fresh interpreter's imports (CI: slow checks)
def test_a_stored_map_opened_in_a_new_interpreter_has_the_accessor(tmp_path):
    from tetherdyn.maps import make_spec

    path = tmp_path / "m.nc"
    td.write_map(make_spec(np.linspace(-1, 1, 6), np.linspace(0.1, 0.6, 5), 5.0), path)
    code = ("import sys, tetherdyn as td; ds = td.open_map(sys.argv[1]); "
            "print(type(ds.tetherdyn.plot()).__name__)")
    out = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True,
                         text=True, check=True).stdout.split()
    assert out == ["Figure"]


def test_design_result_plot_draws_angle_and_tension_in_newtons():
    d = td.design(td.Mission(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
                             length_final=2e3, duration=3 * 3600.0,
                             amplitude_limit=math.radians(10), hold=0.0))
    fig = d.plot()
    assert isinstance(fig, Figure) and len(fig.axes) == 3
    tension = fig.axes[1].get_lines()[0].get_ydata()
    assert float(np.max(tension)) == pytest.approx(d.tension_max, rel=1e-6)
    assert fig.axes[1].get_ylabel() == "tension (N)"
