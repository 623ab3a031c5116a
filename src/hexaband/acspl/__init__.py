"""ACSPL+, the language: lexer, parser, syntax tree with its walker, errors, the program generator
and the paper's listing. Running programs is the twin's job (``hexaband.sim.programs``)."""

from .errors import AcsplError, CompileError, RuntimeFault
from .format import format_value
from .parser import parse, parse_expression

__all__ = ["AcsplError", "CompileError", "RuntimeFault", "format_value", "parse", "parse_expression"]
