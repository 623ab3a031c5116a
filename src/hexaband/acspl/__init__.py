"""ACSPL+ for the robot: lexer, parser, compiler and the program buffers that run in the twin."""

from .errors import AcsplError, CompileError, RuntimeFault
from .interpreter import ProgramManager, format_value
from .parser import parse, parse_expression

__all__ = ["AcsplError", "CompileError", "RuntimeFault", "ProgramManager", "format_value", "parse",
           "parse_expression"]
