"""``design --commands FILE.csv``: the time-tagged reel command and state table of a design,
what an operator loads into a reel controller.

One row per sample of the design's trajectory (the reel-in, its stop ramp sampled densely,
then the hold): the time since the start of the reel-in, the commanded tether length, reel
speed and acceleration (the length law's own derivatives, exact, not differenced), and the
state the model predicts there, the tension and the angle from the local vertical. SI units
(the angle in degrees, as an operator reads it), each column's unit on a ``#`` line before
the header; read it with ``pandas.read_csv(path, comment="#")``.
"""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn import __version__
from tetherdyn.files.atomic import atomic_path
from tetherdyn.files.checks import check_output

#: The columns, in order: name -> (unit, meaning).
COLUMNS: dict[str, tuple[str, str]] = {
    "time_s": ("s", "time since the start of the reel-in"),
    "length_m": ("m", "commanded tether length L"),
    "speed_m_s": ("m/s", "commanded reel speed dL/dt (< 0 reels in)"),
    "accel_m_s2": ("m/s^2", "commanded reel acceleration d2L/dt2"),
    "tension_N": ("N", "tether tension the model predicts (rigid dumbbell)"),
    "theta_deg": ("deg", "libration angle from the local vertical the model predicts"),
    "phase": ("", "reel_in or hold"),
}
#: Names of the phase flag of the design's trajectory (0 reel, 1 hold).
PHASES = {0: "reel_in", 1: "hold"}


def command_table(d: Any) -> dict[str, np.ndarray]:
    """The columns of the command table of design ``d`` (:data:`COLUMNS`), SI units.

    Parameters
    ----------
    d : Design
        A mission design (:func:`tetherdyn.mission.design.design`).

    Returns
    -------
    dict of str to numpy.ndarray
        One array per column, one entry per sample of the design's trajectory.

    Examples
    --------
    >>> from tetherdyn.mission.design import design
    >>> from tetherdyn.mission.spec import Mission
    >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...             length_initial="20 km", length_final="2 km", duration="3 h", hold=0)
    >>> t = command_table(design(m))
    >>> float(t["length_m"][0]), round(float(t["length_m"][-1]), 6), str(t["phase"][0])
    (20000.0, 2000.0, 'reel_in')
    """
    from tetherdyn.core import scaling
    from tetherdyn.core.laws import make_law

    sim = d.simulation
    omega, li = d.orbit_rate, d.mission.length_initial
    law = make_law(d.mission.law, d.c_tilde, d.ratio, stop_ramp=d.stop_ramp * omega)
    tau = np.asarray(sim.tau, float)
    held = np.asarray(sim.phase) == 1
    reel = np.minimum(tau, law.duration)
    scale = scaling.tension_scale(d.reduced_mass, omega, li)
    return {
        "time_s": tau / omega,
        "length_m": np.asarray(law.length(reel), float) * li,
        "speed_m_s": np.where(held, 0.0, np.asarray(law.rate(reel), float) * li * omega),
        "accel_m_s2": np.where(held, 0.0, np.asarray(law.accel(reel), float) * li * omega**2),
        "tension_N": np.asarray(sim.tension, float) * scale,
        "theta_deg": np.degrees(np.asarray(sim.theta, float)),
        "phase": np.array([PHASES[int(p)] for p in sim.phase]),
    }


def write_commands(d: Any, path: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Write the command table of design ``d`` to a ``.csv`` file, atomically.

    Parameters
    ----------
    d : Design
        The design (the plan flown: its law, duration and stop ramp).
    path : str or os.PathLike
        A ``.csv`` file; an existing one only with ``force`` (and only one tetherdyn made).
    force : bool
        Replace an existing table.

    Returns
    -------
    pathlib.Path
        The file written: ``#`` lines (the mission, then each column's unit and meaning),
        the header ``time_s,length_m,...``, one row per sample.
    """
    p = check_output(path, (".csv",), force=force)
    table = command_table(d)
    m = d.mission
    with atomic_path(p) as tmp, open(tmp, "w", newline="") as fh:
        fh.write(f"# tetherdyn {__version__} design commands: {m.name or 'retrieval'}, "
                 f"{m.law} law from {m.length_initial:g} m to {m.length_final:g} m in "
                 f"{d.t_reel:.6g} s, stop ramp {d.stop_ramp:.6g} s, start angle "
                 f"{math.degrees(d.theta0):.6g} deg, verdict {'GO' if d.go else 'NO-GO'}\n")
        for name, (unit, meaning) in COLUMNS.items():
            fh.write(f"# {name}" + (f" [{unit}]" if unit else "") + f": {meaning}\n")
        w = csv.writer(fh)
        w.writerow(list(COLUMNS))
        for k in range(table["time_s"].size):
            w.writerow([table[c][k] if c == "phase" else repr(float(table[c][k]))
                        for c in COLUMNS])
    return p
