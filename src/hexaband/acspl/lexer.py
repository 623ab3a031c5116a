"""ACSPL+ lexer: text → tokens with 1-based line and column. Names are case-insensitive (upper-cased)."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING

from . import errors as codes
from .commands import COMMANDS
from .errors import CompileError

if TYPE_CHECKING:
    from .limits import Deadline

__all__ = ["Token", "tokenize", "SWITCH_COMMANDS"]

# Statements that take switches (PTP/rv): a "/" right after one of these, at the start of a
# statement, begins switches; everywhere else "/" divides. Every command statement of the table
# takes them, and these others.
SWITCH_COMMANDS = {"DC", "STOPDC", "MPTP", "TRACK"}


@dataclass(frozen=True)
class Token:
    """kind: NUMBER, NAME, BIT (.#NAME, or .N right after a name or a closing parenthesis), STRING
    ("text": the text without its quotes), SWITCH (/letters after a command), OP, NEWLINE, EOF."""

    kind: str
    text: str
    line: int
    column: int
    value: float | None = None


_TOKEN = re.compile(r"""
    (?P<space>[ \t\r]+)
  | (?P<string>"[^"\n]*")
  | (?P<comment>!.*)
  | (?P<newline>\n)
  | (?P<number>0[xX][0-9A-Fa-f]+|(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?)
  | (?P<bit>\.\#[A-Za-z_][A-Za-z0-9_]*)
  | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<op><>|<=|>=|[-+*/()=<>,;:&|^~.\[\]])
""", re.VERBOSE | re.ASCII)     # ASCII: \d is 0-9 only, so "٣" or "１２" is no number
_LETTERS = re.compile(r"[A-Za-z]+")


def _takes_switches(name: str) -> bool:
    return name in SWITCH_COMMANDS or name in COMMANDS


def _starts_statement(tokens: list[Token], k: int) -> bool:
    """True if tokens[k] begins a statement: first of the text or of a line, or after a label."""
    return k == 0 or tokens[k - 1].kind == "NEWLINE" or (tokens[k - 1].text == ":" and k >= 2
                                                         and tokens[k - 2].kind == "NAME")


def tokenize(text: str, buffer: int | None = None, deadline: "Deadline | None" = None) -> list[Token]:
    """Split ACSPL+ text into tokens; ``;`` becomes a statement separator like a newline does.

    A ``/`` that directly follows a command (of COMMANDS or SWITCH_COMMANDS) at the start of a statement (no
    space) and is followed by letters is a command switch (``PTP/rv``); elsewhere ``/`` divides.
    """
    tokens: list[Token] = []
    line, line_start, pos = 1, 0, 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        column = pos - line_start + 1
        if m is None:
            digit = " (numbers are written with the ASCII digits 0-9)" if text[pos].isdigit() else ""
            raise CompileError(codes.SYNTAX, f"unexpected character {text[pos]!r}{digit}", buffer, line, column)
        kind = m.lastgroup
        lexeme = m.group()
        if deadline is not None and not len(tokens) & 1023:
            deadline.check(line)             # also within one long line
        if kind == "newline":
            tokens.append(Token("NEWLINE", "\n", line, column))
            if deadline is not None:
                deadline.check(line)
            line += 1
            line_start = m.end()
        elif kind == "number" and lexeme.startswith(".") and tokens and lexeme[1:].isdigit() \
                and (tokens[-1].text == ")" or tokens[-1].kind == "NAME") and text[pos - 1] not in " \t":
            # MFLAGS(0).30, FLAGS.3: a numbered bit of the variable before it, not the number .30
            tokens.append(Token("BIT", lexeme[1:], line, column))
        elif kind == "string":
            tokens.append(Token("STRING", lexeme[1:-1], line, column))
        elif kind == "number":
            value = float(int(lexeme, 16)) if lexeme.lower().startswith("0x") else float(lexeme)
            if not math.isfinite(value):
                raise CompileError(codes.BAD_ARGUMENT, f"number {lexeme} is out of range", buffer, line, column)
            tokens.append(Token("NUMBER", lexeme, line, column, value))
        elif kind == "bit":
            tokens.append(Token("BIT", lexeme[2:].upper(), line, column))
        elif kind == "name":
            tokens.append(Token("NAME", lexeme.upper(), line, column))
        elif kind == "op":
            letters = _LETTERS.match(text, pos + 1) if lexeme == "/" else None
            if letters and tokens and tokens[-1].kind == "NAME" and _takes_switches(tokens[-1].text) \
                    and text[pos - 1] not in " \t" and _starts_statement(tokens, len(tokens) - 1):
                letters = letters.group()
                tokens.append(Token("SWITCH", letters.upper(), line, column))
                pos = pos + 1 + len(letters)
                continue
            tokens.append(Token("NEWLINE" if lexeme == ";" else "OP", lexeme, line, column))
        pos = m.end()
    tokens.append(Token("NEWLINE", "\n", line, pos - line_start + 1))
    tokens.append(Token("EOF", "", line, pos - line_start + 1))
    return tokens
