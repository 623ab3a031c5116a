"""The program side of the twin's Controller API: buffers, globals and variables by their ACSPL+ names.

:class:`ProgramAPI` is a base of ``SimController``; it keeps the controller's program methods in one
place, beside the buffers they reach.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from .buffers import ProgramManager

__all__ = ["ProgramAPI"]


class ProgramAPI:
    """Program buffers of a controller that has ``_programs`` (None until first use), ``time`` (s)
    and ``_run(cycles)``."""

    _programs: "ProgramManager | None"

    @property
    def programs(self) -> "ProgramManager":
        """The ACSPL+ program buffers and global variables (created on first use)."""
        if self._programs is None:
            from .buffers import ProgramManager

            self._programs = ProgramManager(self)
        return self._programs

    def program_listing(self, buffer: int) -> str:
        """The program text a buffer holds."""
        return self.programs.listing(buffer)

    def load_program(self, buffer: int, text: str) -> None:
        """Compile ACSPL+ ``text`` into a program buffer (0..9); a CompileError names buffer, line, column."""
        self.programs.load(buffer, text)

    def load_program_file(self, text: str, autoexec: bool = True) -> list[int]:
        """Load an exported program file (``#/`` header lines, ``#N`` buffer separators; see
        :mod:`.files`) into the buffers it names and return their numbers.

        Every buffer compiles before any is replaced, so a file with an error changes nothing (the
        CompileError names the buffer and its line). With ``autoexec`` each buffer with an
        ``AUTOEXEC`` label then starts there, as a controller starts them at power-up.
        """
        from .files import AUTOEXEC, split_program_file

        sections = split_program_file(text, len(self.programs.buffers))
        loaded = [self.programs.compile(index, source) for index, source in sections.items()]
        for item in loaded:
            self.programs.install(item)
        if autoexec:
            for index in sections:
                program = self.programs.buffers[index].program
                if program is not None and AUTOEXEC in program.labels:
                    self.programs.start(index, AUTOEXEC)
        return list(sections)

    def read(self, name: str) -> "float | NDArray[np.float64]":
        """A controller variable by its ACSPL+ name, user units: ``"RPOS(0)"``, ``"X_APOS"``,
        ``"MST(0).#MOVE"``, a program's global or one element of it; a bare array name gives the array."""
        return self.programs.read(name)

    def write(self, name: str, value: float) -> None:
        """Assign a writable controller variable or a global (``"VEL(X)"``, ``"MYVAR(2)"``), user units."""
        self.programs.write(name, value)

    def start(self, buffer: int, label: str | None = None) -> None:
        """Start a loaded buffer at its first line or a label; it runs as simulated time advances."""
        self.programs.start(buffer, label)

    def stop(self, buffer: int) -> None:
        """Stop a buffer."""
        self.programs.stop(buffer)

    def program_status(self, buffer: int) -> dict[str, object]:
        """A buffer's state: ``running``, ``line`` (1-based, last executed), ``error`` (text or None),
        ``error_code`` (int or None)."""
        return self.programs.status(buffer)

    def wait_program(self, buffer: int, timeout: float = 60.0) -> None:
        """Run until the buffer's program stops (ends, STOPs or fails) or ``timeout`` s of simulated time pass."""
        end = self.time + timeout
        while self.programs.running(buffer) and self.time < end - 1e-12:
            self._run(1)
