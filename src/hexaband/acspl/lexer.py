"""ACSPL+ lexer: text → tokens with 1-based line and column. Names are case-insensitive (upper-cased)."""

from __future__ import annotations

import re
from dataclasses import dataclass

from . import errors as codes
from .errors import CompileError

__all__ = ["Token", "tokenize"]


@dataclass(frozen=True)
class Token:
    """kind: NUMBER, NAME, BIT (.#NAME), SWITCH (/letters after a command), OP, NEWLINE, EOF."""

    kind: str
    text: str
    line: int
    column: int
    value: float | None = None


_TOKEN = re.compile(r"""
    (?P<space>[ \t\r]+)
  | (?P<comment>!.*)
  | (?P<newline>\n)
  | (?P<number>(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?|0x[0-9A-Fa-f]+)
  | (?P<bit>\.\#[A-Za-z_][A-Za-z0-9_]*)
  | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<op><>|<=|>=|[-+*/()=<>,;:&|^~.\[\]])
""", re.VERBOSE)


def tokenize(text: str, buffer: int | None = None) -> list[Token]:
    """Split ACSPL+ text into tokens; ``;`` becomes a statement separator like a newline does.

    A ``/`` that directly follows a name (no space) and is followed by letters is a command switch
    (``PTP/rv``); elsewhere ``/`` divides.
    """
    tokens: list[Token] = []
    line, line_start, pos = 1, 0, 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        column = pos - line_start + 1
        if m is None:
            raise CompileError(codes.SYNTAX, f"unexpected character {text[pos]!r}", buffer, line, column)
        kind = m.lastgroup
        lexeme = m.group()
        if kind == "newline":
            tokens.append(Token("NEWLINE", "\n", line, column))
            line += 1
            line_start = m.end()
        elif kind == "number":
            value = float(int(lexeme, 16)) if lexeme.lower().startswith("0x") else float(lexeme)
            tokens.append(Token("NUMBER", lexeme, line, column, value))
        elif kind == "bit":
            tokens.append(Token("BIT", lexeme[2:].upper(), line, column))
        elif kind == "name":
            tokens.append(Token("NAME", lexeme.upper(), line, column))
        elif kind == "op":
            if lexeme == "/" and tokens and tokens[-1].kind == "NAME" and pos > 0 and text[pos - 1] not in " \t" \
                    and re.match(r"[A-Za-z]+", text[pos + 1:]):
                letters = re.match(r"[A-Za-z]+", text[pos + 1:]).group()
                tokens.append(Token("SWITCH", letters.upper(), line, column))
                pos = pos + 1 + len(letters)
                continue
            tokens.append(Token("NEWLINE" if lexeme == ";" else "OP", lexeme, line, column))
        pos = m.end()
    tokens.append(Token("NEWLINE", "\n", line, pos - line_start + 1))
    tokens.append(Token("EOF", "", line, pos - line_start + 1))
    return tokens
