"""How the command line reports failures: one line (or a short bullet list), never a traceback.

Exit codes: 0 done; 1 the input is valid but the answer is "no" (unreachable pose, refused
program, failed check); 2 the input is bad (argument, option or file); 3 an internal error (a bug:
the message says so). Every command runs inside ``HexabandGroup.invoke``, which maps exceptions to
these codes; ``HexabandCommand`` parses negative numbers as arguments while still naming misspelt
options.
"""

from __future__ import annotations

import os
import re
import traceback

import typer
from typer.core import TyperCommand, TyperGroup

from ..errors import HexabandError, UnreachablePoseError

__all__ = ["EXIT_REFUSED", "EXIT_BAD_INPUT", "EXIT_INTERNAL", "HexabandCommand", "HexabandGroup", "report"]

EXIT_REFUSED, EXIT_BAD_INPUT, EXIT_INTERNAL = 1, 2, 3
_NUMBER = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)
_REFUSALS: tuple[type[BaseException], ...] = (UnreachablePoseError,)


def _refusal_types() -> tuple[type[BaseException], ...]:
    """Errors meaning "valid but refused" (exit 1); imported late to keep start-up light."""
    from ..motion.program import ProgramRefusedError

    return _REFUSALS + (ProgramRefusedError,)


def _lines(message: str) -> str:
    """Several problems as a bullet list, one problem as one line."""
    parts = [p.strip() for p in message.splitlines() if p.strip()]
    if len(parts) <= 1:
        return parts[0] if parts else message
    if len(parts) == 2:
        return f"{parts[0].rstrip(':')}: {parts[1]}"
    return parts[0].rstrip(":") + ":\n" + "\n".join(f"  • {p.lstrip('•- ')}" for p in parts[1:])


def report(exc: BaseException) -> int:
    """Print ``exc`` as an error line on stderr; return the exit code it means."""
    if isinstance(exc, HexabandError):
        refused = isinstance(exc, _refusal_types())
        label = ("unreachable" if isinstance(exc, UnreachablePoseError) else "refused") if refused else "error"
        typer.echo(f"{label}: {_lines(str(exc))}", err=True)
        return EXIT_REFUSED if refused else EXIT_BAD_INPUT
    if isinstance(exc, OSError):
        where = f"{exc.filename}: " if exc.filename else ""
        typer.echo(f"error: {where}{exc.strerror or exc}", err=True)
        return EXIT_BAD_INPUT
    if isinstance(exc, (UnicodeDecodeError, ValueError, OverflowError)):
        typer.echo(f"error: {exc}", err=True)
        return EXIT_BAD_INPUT
    typer.echo(f"internal error: {type(exc).__name__}: {exc} (a bug in hexaband; please report it with the "
               "command line; HEXABAND_DEBUG=1 shows the traceback)", err=True)
    return EXIT_INTERNAL


def _handled_by_typer(exc: BaseException) -> bool:
    """Usage errors, Exit and Abort: typer prints (or quietly ends with) these itself."""
    return type(exc).__module__.split(".")[0] in ("typer", "click")


class HexabandGroup(TyperGroup):
    """The top-level group: runs a command and turns any exception into an error line and exit code."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except Exception as exc:           # the one place every failure becomes a message
            if _handled_by_typer(exc):
                raise
            if os.environ.get("HEXABAND_DEBUG"):     # the traceback too, and still the exit code it means
                traceback.print_exc()
            raise typer.Exit(report(exc)) from None


class HexabandCommand(TyperCommand):
    """A command whose positional numbers may be negative (``ik 0 0 -600 0 0 -5``).

    Click would read ``-600`` as an option. Before parsing, tokens that look like negative
    numbers (and are not an option's value) move behind ``--`` with the other positional
    arguments, in order; everything else, a misspelt option included, is parsed as usual, so
    ``--levl`` is reported as "No such option" with the closest names.
    """

    def parse_args(self, ctx, args: list[str]) -> list[str]:
        takes_value = {}
        for param in self.params:
            if param.param_type_name == "option":
                for name in param.opts + param.secondary_opts:
                    takes_value[name] = 0 if param.is_flag or param.count else param.nargs
        options: list[str] = []
        positional: list[str] = []
        i = 0
        while i < len(args):
            token = args[i]
            if token == "--":
                positional.extend(args[i + 1:])
                break
            if _NUMBER.match(token) or not token.startswith("-") or token == "-":
                positional.append(token)
            else:
                options.append(token)
                n = takes_value.get(token.split("=", 1)[0], 0) if "=" not in token else 0
                options.extend(args[i + 1:i + 1 + n])
                i += n
            i += 1
        return super().parse_args(ctx, options + (["--", *positional] if positional else []))

