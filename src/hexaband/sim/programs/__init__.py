"""ACSPL+ programs in the twin: compilation onto the controller's memory and the program buffers."""

from .buffers import BufferState, ImmediateResult, ProgramManager

__all__ = ["BufferState", "ImmediateResult", "ProgramManager"]
