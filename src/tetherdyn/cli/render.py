"""Rendering: JSON, tables, progress bars and notes on the terminal."""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator, Mapping
from typing import Any

import click

#: Parameters of a command that are not inputs of the computation (not echoed).
NOT_INPUTS = ("as_json", "quiet")
#: People's names of the keys a table row may be given by (the JSON keys, unchanged there):
#: key -> name; a key not here is shown with its underscores as spaces.
LABELS: dict[str, str] = {
    "c": "reel rate c~ = c/Ω", "ratio": "length ratio R = L_i/L_f", "law": "length law",
    "tau_reel": "reel-in time τᵣ", "hold": "hold after the reel-in", "theta0": "start angle θ₀",
    "omega0": "start rate θ′₀", "theta_end": "end angle θ", "omega_end": "end rate θ′",
    "energy": "pendulum energy E at the end", "margin": "energy margin E − 3/2 (< 0 librates)",
    "state": "end state", "amplitude": "libration amplitude", "tension_min": "least tension",
    "tension_max": "greatest tension", "slack": "slack", "stop_ramp": "stop ramp",
    "stop_impulse": "impulse at the stop (< 0: a push)", "stop_slack": "the stop needs a push",
    "tumbled": "tumbled (θ passed ±π/2)", "nfev": "right-hand-side evaluations",
    "message": "integrator", "phi0": "start angle out of plane φ₀",
    "phi_rate0": "start rate out of plane φ′₀", "phi_end": "end angle out of plane φ",
    "phi_rate_end": "end rate out of plane φ′", "phi_max": "largest |φ|",
    "out_of_plane_amplitude": "out-of-plane amplitude", "cells": "cells",
    "oscillating_fraction": "share oscillating", "tumbled_fraction": "share that tumbled",
    "undetermined_fraction": "share undetermined", "seconds": "time taken",
    "refined": "cells refined at the boundary", "rechecked": "cells rechecked (reference)",
    "changed": "verdicts changed by the recheck", "uncertain": "cells still uncertain",
    "shape": "grid", "recomputed_chunks": "chunks recomputed", "boundaries": "boundary points",
    "evaluations": "right-hand-side evaluations", "planar_slices": "planar slices",
    "spinning_prograde_fraction": "share spinning prograde",
    "spinning_retrograde_fraction": "share spinning retrograde",
    "oscillating": "cells oscillating", "spinning_prograde": "cells spinning prograde",
    "spinning_retrograde": "cells spinning retrograde", "undetermined": "cells undetermined",
}


def label(key: str) -> str:
    """A row's name for people: :data:`LABELS`, or the key's words.

    >>> label("oscillating_fraction"), label("nfev"), label("c"), label("end state")
    ('share oscillating', 'right-hand-side evaluations', 'reel rate c~ = c/Ω', 'end state')
    """
    return LABELS.get(key, key.replace("_", " "))


def emit_json(payload: dict[str, Any], units: Mapping[str, str] | None = None, *,
              encoding: Mapping[str, str] | None = None,
              inputs: Mapping[str, Any] | None = None) -> None:
    """Print a command's JSON document: ``tetherdyn_version``, the payload's keys as they
    are, ``inputs`` (the command's parsed options, angles in rad) and ``units`` (dotted key
    -> pint unit string of every numeric field, from the ``units`` table and the inputs'
    units, by :func:`tetherdyn.mission.units.unit_map`; a payload that brings its own
    ``inputs`` or ``units``, like design's and validate's envelopes, keeps them).
    ``encoding`` documents how values are encoded (e.g. complex numbers); ``inputs``
    replaces or adds echoed inputs (e.g. parsed values for an option given as text)."""
    from tetherdyn import __version__
    from tetherdyn.cli.options import INPUT_UNITS
    from tetherdyn.files.jsonable import json_ready
    from tetherdyn.mission.units import unit_map

    ctx = click.get_current_context(silent=True)
    echoed = {} if ctx is None else {k: v for k, v in ctx.params.items()
                                      if k not in NOT_INPUTS}
    echoed.update(inputs or {})
    doc: dict[str, Any] = {"tetherdyn_version": __version__,
                           **{k: v for k, v in payload.items() if k != "tetherdyn_version"}}
    doc.setdefault("inputs", echoed)
    if encoding:
        doc["encoding"] = dict(encoding)
    doc = json_ready(doc)
    input_units = {f"inputs.{k}": v for k, v in INPUT_UNITS.items()}
    doc["units"] = {**unit_map(doc, {**input_units, **(units or {})}),
                    **(doc.get("units") or {})}
    click.echo(json.dumps(doc, indent=2, allow_nan=False))


#: The text-only unit of a nondimensional time: the number, then the orbits it spans.
TAU_UNIT = "tau"


def _text(value: Any, unit: str) -> str:
    """One value as text: a nondimensional time also in orbits (tau = 2 pi is one)."""
    import math

    from tetherdyn.mission.units import format_quantity

    if unit == TAU_UNIT:
        if isinstance(value, (int, float)) and not isinstance(value, bool) and value:
            orbits = format_quantity(value / (2 * math.pi), "1", 3)
            return f"{format_quantity(value, '1')} ({orbits} orbits)"
        return format_quantity(value, "1")
    return format_quantity(value, unit)


def print_quantities(title: str, rows: list[tuple[str, Any, str]]) -> None:
    """A two-column table of (quantity, value with its unit): each number through
    :func:`tetherdyn.mission.units.format_quantity` (4 significant figures, angles also in
    degrees, long times in min/h), None as a dash, flags as yes/no; the unit
    :data:`TAU_UNIT` shows a nondimensional time also in orbits. A quantity given by its
    key is named for people (:func:`label`); the table has the one style of every command
    (:func:`tetherdyn.reports.design_text.pairs`: a heading rule, no box)."""
    from tetherdyn.reports.design_text import pairs

    out = []
    for key, val, unit in rows:
        if isinstance(val, (list, tuple)) and all(isinstance(v, (int, float)) for v in val):
            text = " × ".join(_text(v, unit) for v in val)
        else:
            text = _text(val, unit)
        out.append((label(key), text))
    click.echo(pairs(title, out))


class _LineEnds:
    """stderr as rich writes to it, remembering whether the last write ended its line, so
    that a bar or spinner stopped mid-line is ended with a newline (:meth:`end_line`)
    before anything else is written: merged with stdout (``2>&1``), no output line starts
    on a progress line."""

    def __init__(self) -> None:
        import sys

        sys.stdout.flush()  # what stdout holds goes before the bar
        self.stream = sys.stderr
        self.open = False

    def write(self, text: str) -> int:
        if text:
            self.open = not text.endswith("\n")
        return self.stream.write(text)

    def flush(self) -> None:
        self.stream.flush()

    def isatty(self) -> bool:
        return bool(getattr(self.stream, "isatty", lambda: False)())

    def fileno(self) -> int:
        return self.stream.fileno()

    @property
    def encoding(self) -> str:
        return getattr(self.stream, "encoding", "utf-8") or "utf-8"

    def end_line(self) -> None:
        if self.open:
            self.stream.write("\n")
            self.open = False
        self.stream.flush()


class Progress:
    """A rich progress bar on stderr that appears only once a job has run for
    :attr:`DELAY` seconds; its last line always ends with a newline (:class:`_LineEnds`)."""

    #: Seconds a job runs before its bar appears (short jobs show none).
    DELAY = 1.0

    def __init__(self, label: str, quiet: bool) -> None:
        import time

        self.label, self.quiet, self.t0 = label, quiet, time.perf_counter()
        self.bar: Any = None
        self.task: Any = None

    def __call__(self, done: int, total: int) -> None:
        import time

        if self.quiet:
            return
        if self.bar is None:
            if time.perf_counter() - self.t0 < self.DELAY and done < total:
                return
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, TimeRemainingColumn
            from rich.progress import Progress as RichProgress

            self.stream = _LineEnds()
            self.bar = RichProgress("[progress.description]{task.description}", BarColumn(),
                                    MofNCompleteColumn(), TimeRemainingColumn(),
                                    console=Console(file=self.stream), transient=False)
            self.bar.start()
            self.task = self.bar.add_task(self.label, total=total)
        self.bar.update(self.task, completed=done, total=total)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()
            self.stream.end_line()

    @staticmethod
    @contextlib.contextmanager
    def status(label: str, quiet: bool = False) -> Iterator[None]:
        """A rich spinner with ``label`` on stderr while a step with no count runs, and
        one line with its time after it (stdout, the JSON's, is never touched)."""
        import time

        if quiet:
            yield
            return
        from rich.console import Console

        stream = _LineEnds()
        con = Console(file=stream)
        t0 = time.perf_counter()
        with con.status(label):
            yield
        stream.end_line()
        con.print(f"{label}: done in {time.perf_counter() - t0:.1f} s", highlight=False)
        stream.end_line()


def status(quiet: bool) -> Any:
    """The status-line writer of a command: one line on stderr per call (e.g. "compiling
    kernels…" before a first-call compile), None with ``--quiet``."""
    if quiet:
        return None

    def write(message: str) -> None:
        click.echo(message, err=True)

    return write


def note(message: str) -> None:
    """One ``note:`` line on stderr (newlines and terminal escapes printed as escapes)."""
    from tetherdyn.files.reprs import printable

    click.echo(f"note: {printable(message)}", err=True)
