"""Rendering: JSON, tables, progress bars and notes on the terminal."""

from __future__ import annotations

import json
from typing import Any

import click

from tetherdyn.files.atomic import json_ready as _json_ready


def emit_json(obj: Any) -> None:
    click.echo(json.dumps(_json_ready(obj), indent=2, allow_nan=False))


def print_table(title: str, rows: list[tuple[str, Any]]) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title, show_header=False, title_justify="left")
    table.add_column("quantity", style="bold")
    table.add_column("value")
    for key, val in rows:
        if isinstance(val, float):
            val = f"{val:.10g}"
        table.add_row(key, str(val))
    Console(soft_wrap=True).print(table)



class Progress:
    """A rich progress bar on stderr that appears only once a job has run for a second."""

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
            if time.perf_counter() - self.t0 < 1.0 and done < total:
                return
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, TimeRemainingColumn
            from rich.progress import Progress as RichProgress

            self.bar = RichProgress("[progress.description]{task.description}", BarColumn(),
                                    MofNCompleteColumn(), TimeRemainingColumn(),
                                    console=Console(stderr=True), transient=False)
            self.bar.start()
            self.task = self.bar.add_task(self.label, total=total)
        self.bar.update(self.task, completed=done, total=total)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def note(message: str) -> None:
    """One ``note:`` line on stderr."""
    click.echo(f"note: {message}", err=True)
