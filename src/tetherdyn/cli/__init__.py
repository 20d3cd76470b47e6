"""The ``tetherdyn`` command line.

Angles are radians; an angle option also accepts a ``deg`` (or ``rad``) suffix, e.g.
``12deg``. JSON output is always in radians. Every input error ends with one line on stderr
beginning ``error:``, exit status 2, no traceback and no file written.
"""

from __future__ import annotations

import re
import sys
from typing import Any

import click

from tetherdyn import __version__

#: Python keyword spellings in library messages -> the command line's words (one place):
#: "pass --force (force=True)" -> "pass --force", "(max_steps= in Python)" -> "",
#: a bare "force=True" -> "--force".
_PYTHON_WORDS = (
    (re.compile(r"\s*\([a-z_]+=(?:True|False| in Python)\)"), ""),
    (re.compile(r"\b([a-z][a-z0-9]*(?:_[a-z0-9]+)*)=True\b"),
     lambda m: "--" + m.group(1).replace("_", "-")),
)


def cli_message(text: str) -> str:
    """A library message in the command line's words: flags, not Python keywords."""
    for pattern, repl in _PYTHON_WORDS:
        text = pattern.sub(repl, text)
    return text


class TetherdynGroup(click.Group):
    """A group whose errors are one ``error:`` line and exit status 2, never a traceback."""

    def main(self, args: Any = None, prog_name: str | None = None,  # type: ignore[override]
             complete_var: str | None = None, standalone_mode: bool = True,
             **extra: Any) -> Any:
        try:
            rv = super().main(args, prog_name or "tetherdyn", complete_var,
                              standalone_mode=False, **extra)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.ClickException as exc:
            click.echo(f"error: {exc.format_message()}", err=True)
            sys.exit(2)
        except (ValueError, TypeError) as exc:
            click.echo(f"error: {cli_message(str(exc))}", err=True)
            sys.exit(2)
        except OSError as exc:  # a file that could not be read or written mid-run
            where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
            click.echo(f"error: {exc.strerror or exc}{where}", err=True)
            sys.exit(2)
        except MemoryError:
            click.echo("error: out of memory; no existing output was replaced", err=True)
            sys.exit(2)
        except (click.Abort, KeyboardInterrupt):
            click.echo("error: interrupted", err=True)
            sys.exit(130)
        sys.exit(rv if isinstance(rv, int) else 0)


@click.group(cls=TetherdynGroup, context_settings={"help_option_names": ["-h", "--help"],
                                                   "show_default": True})
@click.version_option(__version__, prog_name="tetherdyn")
def cli() -> None:
    """tetherdyn: analysis and design of no-spin tethered-satellite retrieval."""


def _register() -> None:
    """Add the commands; their modules import only click at this point (the library loads
    inside each command), so ``tetherdyn --help`` stays fast."""
    from tetherdyn.cli import design, dynamics, figures, maps, validate

    for command in (dynamics.equilibria, dynamics.simulate, maps.map_, maps.sweep_,
                    figures.figures, design.design, validate.validate, figures.explore):
        cli.add_command(command)


_register()

from tetherdyn.cli.design import _dispersion_table as _dispersion_table  # noqa: E402 (tests)


def main() -> None:
    """Console-script entry point."""
    cli()
