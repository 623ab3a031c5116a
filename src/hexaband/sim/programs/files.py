"""Program files as a controller's tools export them: ``#/`` header lines, then ``#N`` lines that
begin the text of buffer N.

::

    #/ Controller version  = 5.00
    #/ Date = 08/08/2006 17:03
    #/ User remarks =
    #0
    ... buffer 0 ...
    #8
    ... buffer 8 ...

The header lines describe the file and are not part of any buffer. Text before the first ``#N``
line belongs to buffer 0 (an exported file may carry its ``#0`` at the end of the remarks header, as
the older EPICS driver's ``SPiiPlus_EPICS.prg`` does). Line numbers within a buffer count from the
line after its separator, as the controller numbers a buffer's lines; a program loaded from a file
reports its errors with the buffer and that line.
"""

from __future__ import annotations

import re

from ...errors import InputError

__all__ = ["split_program_file", "AUTOEXEC"]

AUTOEXEC = "AUTOEXEC"           # the label a controller starts at power-up (and here at load)
_SEPARATOR = re.compile(r"^#\s*(\d+)\s*$")
_HEADER = re.compile(r"^#/")


def split_program_file(text: str, buffers: int = 10) -> dict[int, str]:
    """The program text of every buffer a program file names, by buffer number.

    Raises
    ------
    InputError
        For a buffer number outside 0..buffers-1, or one that appears twice.
    """
    out: dict[int, str] = {}
    buffer, lines, named, header = 0, [], False, True

    def store() -> None:
        if named or any(line.strip() for line in lines):
            out[buffer] = "\n".join(lines).rstrip("\n") + "\n"

    for number, raw in enumerate(text.replace("\r\n", "\n").replace("\r", "\n").split("\n"), start=1):
        if header and _HEADER.match(raw):
            continue                       # the file's description, before any buffer's text
        header = False
        m = _SEPARATOR.match(raw)
        if m is None:
            lines.append(raw)
            continue
        store()
        buffer, lines, named = int(m.group(1)), [], True
        if not 0 <= buffer < buffers:
            raise InputError(f"program file line {number}: buffer #{buffer}; buffers are 0..{buffers - 1}")
        if buffer in out:
            raise InputError(f"program file line {number}: buffer #{buffer} appears twice")
    store()
    return out
