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


#: The quantity a library check names -> the flag that sets it, where the flag is not the
#: name's words joined by "-" (those are found without a table: "c points" -> --c-points).
_FLAG_OF_NAME = {
    "final length": "--length-final", "initial length": "--length-initial",
    "samples": "--dispersion", "c~": "--c", "c tilde": "--c", "orbit altitude": "--altitude",
    "altitude": "--altitude", "perigee altitude": "--altitude", "reel rate": "--rate",
    "duration": "--duration", "rate": "--rate", "omega0": "--omega0",
}
#: The quantity a library message starts with: its words before "(unit)", "must", "is", ...
_LEADING_NAME = re.compile(r"(?:the )?([a-z][a-z0-9_~ ]*?)\s*(?:\(|must\b|is\b|are\b|does\b|"
                           r"cannot\b|has\b|needs\b|should\b|,|:)")
#: A message about a path: "output 'r.txt' ...", "output folder 'nodir' ...".
_PATH_NAME = re.compile(r"(?:output|input|file)(?: folder| file)? '([^']+)'")


def _given(flag: str, argv: list[str]) -> bool:
    return any(a == flag or a.startswith(flag + "=") for a in argv)


def _flag_for(text: str, argv: list[str]) -> str | None:
    """The flag of ``argv`` a library message is about, or None (see :func:`cli_message`)."""
    import itertools
    import os.path

    path = _PATH_NAME.match(text)
    if path:
        where = os.path.normpath(path.group(1))
        for flag, value in itertools.pairwise(argv):
            if flag.startswith("--") and where in (os.path.normpath(value),
                                                   os.path.dirname(os.path.normpath(value))):
                return flag
        return None
    lead = _LEADING_NAME.match(text)
    if not lead:
        return None
    name = lead.group(1).strip()
    base = _FLAG_OF_NAME.get(name, "--" + re.sub(r"[ _]+", "-", name))
    for flag in (base, base + "-range", base + "-points"):
        if _given(flag, argv):
            return flag
    return None


def cli_message(text: str, argv: list[str] | None = None) -> str:
    """A library message in the command line's words: flags, not Python keywords.

    With ``argv`` (the command's arguments), a message about a quantity or a path that
    does not already name a flag is prefixed by the flag that set it, e.g.
    "final length (m) must be > 0" after ``--length-final -2km`` becomes
    "--length-final: final length (m) must be > 0".

    Examples
    --------
    >>> cli_message("c points must be an integer >= 1, got 0", ["map", "--c-points", "0"])
    '--c-points: c points must be an integer >= 1, got 0'
    >>> cli_message("output exists; pass --force (force=True)")
    'output exists; pass --force'
    """
    for pattern, repl in _PYTHON_WORDS:
        text = pattern.sub(repl, text)
    if argv and not re.match(r"--[a-z]", text):
        flag = _flag_for(text, argv)
        if flag is not None:
            text = f"{flag}: {text}"
    return text


def _error(message: str) -> None:
    """The one ``error:`` line: what it quotes (a file's text, a lock's host) printed with
    newlines and terminal escapes as escapes (:func:`tetherdyn.files.reprs.printable`)."""
    from tetherdyn.files.reprs import printable

    click.echo(f"error: {printable(message)}", err=True)


class TetherdynGroup(click.Group):
    """A group whose errors are one ``error:`` line and exit status 2, never a traceback."""

    def main(self, args: Any = None, prog_name: str | None = None,  # type: ignore[override]
             complete_var: str | None = None, standalone_mode: bool = True,
             **extra: Any) -> Any:
        argv = [str(a) for a in (sys.argv[1:] if args is None else args)]
        try:
            rv = super().main(args, prog_name or "tetherdyn", complete_var,
                              standalone_mode=False, **extra)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.ClickException as exc:
            from tetherdyn.cli.options import usage_hint  # "--theta0 12 deg": write 12deg

            _error(usage_hint(exc.format_message(), argv))
            sys.exit(2)
        except (ValueError, TypeError) as exc:
            _error(cli_message(str(exc), argv))
            sys.exit(2)
        except OSError as exc:  # a file that could not be read or written mid-run
            where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
            _error(f"{exc.strerror or exc}{where}")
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
    from tetherdyn.cli import control, design, dynamics, figures, maps, optimize, validate

    for command in (dynamics.equilibria, dynamics.simulate, maps.map_, maps.sweep_,
                    figures.figures, design.design, validate.validate, figures.explore,
                    control.control, optimize.optimize):
        cli.add_command(command)


_register()


def main() -> None:
    """Console-script entry point."""
    cli()
