"""The SPiiPlus binary array protocol, as the EPICS motorAcsMotion driver uses it (docs/protocol.md).

Request ``D3 cmd len16LE body D6``; reply ``E3 cmd len16LE data E6`` with little-endian data; an
error as the 11-byte frame ``E3 cmd 06 00 ?NNNN CR E6``; a write acknowledged by ``E9 cmd``.

Reads: ``F0`` (64-bit reals) / ``F1`` (32-bit integers), body ``%??`` + size byte + ``VAR(i0,i1)(j0,j1)``.
More than 1400 data bytes go in slices: the first request is ``41`` (reals) / ``44`` (integers), the
following ``42`` / ``45`` with body ``%N%??`` + size + the same variable text for slice N = 1, 2, …;
bit 7 of a reply's length high byte says that another slice follows.
Writes: ``F2`` (reals) / ``F3`` (integers), body ``%>>`` + size + ``VAR(i0,i1)(j0,j1)`` + ``/%`` + data;
larger ones as ``37``/``38`` (reals) or ``3A``/``3B`` (integers) with ``%N`` in front, N = 0, 1, …,
each carrying as many whole values as fit in 1400 bytes after the command text.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..control import codes
from ..control.codes import error_of
from ..errors import ControllerRefused

__all__ = ["Frame", "FRAME_START", "FRAME_END", "REPLY_START", "REPLY_END", "ACK", "MAX_PACKET_DATA",
           "READ_COMMANDS", "WRITE_COMMANDS", "handle_frame", "read_request", "write_request", "error_frame",
           "parse_reply"]

FRAME_START, FRAME_END = 0xD3, 0xD6
REPLY_START, REPLY_END = 0xE3, 0xE6
ACK = 0xE9
SLICE_AVAILABLE = 0x80
MAX_PACKET_DATA = 1400
REAL, INT = 8, 4
# command byte → (value size, first request of a sliced read)
READ_COMMANDS = {0xF0: (REAL, True), 0xF1: (INT, True), 0x41: (REAL, True), 0x44: (INT, True),
                 0x42: (REAL, False), 0x45: (INT, False)}
WRITE_COMMANDS = {0xF2: REAL, 0xF3: INT, 0x37: REAL, 0x38: REAL, 0x39: REAL, 0x3A: INT, 0x3B: INT}
_VAR = re.compile(rb"^([A-Za-z_]\w*)\((\d+),(\d+)\)\((\d+),(\d+)\)$")


@dataclass(frozen=True)
class Frame:
    """One binary request as received: the command byte and the body (between length and D6);
    ``ended`` is False when the byte after the body was not D6."""

    command: int
    body: bytes
    ended: bool = True


def error_frame(command: int, code: int) -> bytes:
    """``E3 cmd 06 00 ?NNNN CR E6`` (the code written with four digits)."""
    text = f"?{int(code):04d}"[:5].encode() + b"\r"
    return bytes([REPLY_START, command, len(text), 0]) + text + bytes([REPLY_END])


def _reply(command: int, data: bytes, more: bool = False) -> bytes:
    n = len(data)
    return bytes([REPLY_START, command, n & 0xFF, (n >> 8) | (SLICE_AVAILABLE if more else 0)]) + data + \
        bytes([REPLY_END])


def _target(spec: bytes) -> tuple[str, int, int, int, int]:
    m = _VAR.match(spec)
    if m is None:
        raise ControllerRefused(codes.SYNTAX, f"binary request variable {spec[:60]!r}: write VAR(i0,i1)(j0,j1)")
    name = m.group(1).decode().upper() if m.group(1).decode().upper() in codes.AXIS_VARIABLES else m.group(1).decode()
    i0, i1, j0, j1 = (int(m.group(k)) for k in range(2, 6))
    if i1 < i0 or j1 < j0:
        raise ControllerRefused(codes.INDEX_OUT_OF_RANGE, f"{spec.decode()}: an index range must not fall")
    return name, i0, i1, j0, j1


def _values(ctl: Any, name: str, i0: int, i1: int, j0: int, j1: int) -> np.ndarray:
    """The values of a variable range: an axis variable (i = axis, j = 0) or a global array."""
    if name in codes.AXIS_VARIABLES:
        if i1 > 7 or (j0, j1) != (0, 0):
            raise ControllerRefused(codes.INDEX_OUT_OF_RANGE, f"{name}({i0},{i1})({j0},{j1}): axes are 0..7 and the "
                                    "second range is (0,0)")
        return np.array([ctl.variable(name, a) for a in range(i0, i1 + 1)], dtype=np.float64)
    programs = ctl.programs
    if name not in programs.globals:
        raise ControllerRefused(codes.UNDEFINED_VARIABLE, f"{name} is neither an axis variable nor a global")
    value = np.atleast_1d(np.asarray(programs.globals[name], dtype=np.float64))
    grid = value.reshape(value.shape[0], -1) if value.ndim > 1 else value[:, None]
    if i1 >= grid.shape[0] or j1 >= grid.shape[1]:
        raise ControllerRefused(codes.INDEX_OUT_OF_RANGE, f"{name}({i0},{i1})({j0},{j1}) outside its "
                                f"{grid.shape[0]}×{grid.shape[1]} elements")
    # Row-major as the driver reads a 2-D array back: the first index varies slowest.
    return grid[i0:i1 + 1, j0:j1 + 1].reshape(-1)


def _pack(values: np.ndarray, size: int) -> bytes:
    if size == REAL:
        return values.astype("<f8").tobytes()
    return np.asarray(np.trunc(values), dtype=np.int64).astype("<i4").tobytes()


def _read(ctl: Any, frame: Frame, size: int, first: bool) -> bytes:
    body = frame.body
    slice_no = 0
    if not first:
        m = re.match(rb"^%(\d+)", body)
        if m is None:
            raise ControllerRefused(codes.SYNTAX, "slice request: the body must start with %N")
        slice_no, body = int(m.group(1)), body[m.end():]
    if not body.startswith(b"%??") or len(body) < 5 or body[3] != size:
        raise ControllerRefused(codes.SYNTAX, f"read request: the body must be %?? + size byte {size} + variable")
    data = _pack(_values(ctl, *_target(body[4:])), size)
    start = slice_no * MAX_PACKET_DATA
    if start >= len(data) and data:
        raise ControllerRefused(codes.INDEX_OUT_OF_RANGE, f"slice {slice_no}: the data has "
                                f"{-(-len(data) // MAX_PACKET_DATA)} slices")
    chunk = data[start:start + MAX_PACKET_DATA]
    return _reply(frame.command, chunk, more=start + MAX_PACKET_DATA < len(data))


def _write(ctl: Any, frame: Frame, size: int, protect: Callable[[str], None] | None) -> bytes:
    body = frame.body
    slice_no = 0
    m = re.match(rb"^%(\d+)(?=%>>)", body)
    if m is not None:
        slice_no, body = int(m.group(1)), body[m.end():]
    if not body.startswith(b"%>>") or len(body) < 5 or body[3] != size:
        raise ControllerRefused(codes.SYNTAX, f"write request: the body must be %>> + size byte {size} + variable")
    end = body.find(b"/%", 4)
    if end < 0:
        raise ControllerRefused(codes.SYNTAX, "write request: no /% before the data")
    spec, payload = body[4:end], body[end + 2:]
    name, i0, i1, j0, j1 = _target(spec)
    if protect is not None:
        protect(name)
    if len(payload) % size:
        raise ControllerRefused(codes.BAD_ARGUMENT, f"write request: {len(payload)} data bytes are not whole values")
    values = np.frombuffer(payload, dtype="<f8" if size == REAL else "<i4").astype(np.float64)
    total = (i1 - i0 + 1) * (j1 - j0 + 1)
    per_packet = (MAX_PACKET_DATA - len(spec) - 8) // size if m is not None else total
    offset = slice_no * per_packet
    if offset + len(values) > total or not np.all(np.isfinite(values)):
        raise ControllerRefused(codes.INDEX_OUT_OF_RANGE, f"write of {len(values)} value(s) at {offset} into "
                                f"{total} element(s) of {name}, or a value that is not finite")
    if name in codes.AXIS_VARIABLES:
        if i1 > 7 or (j0, j1) != (0, 0):
            raise ControllerRefused(codes.INDEX_OUT_OF_RANGE, f"{name}: axes are 0..7 and the second range is (0,0)")
        for k, v in enumerate(values):
            ctl.set_variable(name, i0 + offset + k, float(v))
    else:
        programs = ctl.programs
        if name not in programs.globals:
            raise ControllerRefused(codes.UNDEFINED_VARIABLE, f"{name} is not a global variable")
        target = programs.globals[name]
        if not isinstance(target, np.ndarray):
            programs.write(name, float(values[0]))
        else:
            grid = target.reshape(target.shape[0], -1) if target.ndim > 1 else target[:, None]
            block = grid[i0:i1 + 1, j0:j1 + 1]
            flat = block.reshape(-1).copy()
            flat[offset:offset + len(values)] = values
            grid[i0:i1 + 1, j0:j1 + 1] = flat.reshape(block.shape)
    return bytes([ACK, frame.command])


def handle_frame(ctl: Any, frame: Frame, protect: Callable[[str], None] | None = None) -> tuple[bytes, int]:
    """(reply bytes, code) for one binary request on the twin ``ctl`` (code 0 when it succeeded).

    ``protect(name)`` raises ControllerRefused for a variable the server does not let the network write.
    """
    try:
        if not frame.ended:
            raise ControllerRefused(codes.SYNTAX, "binary request not ended by D6")
        if frame.command in READ_COMMANDS:
            size, first = READ_COMMANDS[frame.command]
            return _read(ctl, frame, size, first), 0
        if frame.command in WRITE_COMMANDS:
            return _write(ctl, frame, WRITE_COMMANDS[frame.command], protect), 0
        raise ControllerRefused(codes.NOT_SUPPORTED, f"binary command 0x{frame.command:02X} not known")
    except Exception as exc:      # noqa: BLE001 - every failure of a request is an error frame
        code = error_of(exc)[0]
        return error_frame(frame.command, code), code


# ----- the client's side ----------------------------------------------------------------------------
def read_request(name: str, i0: int, i1: int, j0: int = 0, j1: int = 0, real: bool = True,
                 slice_no: int | None = None) -> bytes:
    """The bytes of an array read (``F0``/``F1``; ``41``/``44`` for a sliced read; ``42``/``45`` slice N)."""
    size = REAL if real else INT
    text = f"{name}({i0},{i1})({j0},{j1})".encode()
    count = (i1 - i0 + 1) * (j1 - j0 + 1) * size
    if slice_no:
        command, body = (0x42 if real else 0x45), f"%{slice_no}".encode() + b"%??" + bytes([size]) + text
    else:
        large = count > MAX_PACKET_DATA
        command = (0x41 if large else 0xF0) if real else (0x44 if large else 0xF1)
        body = b"%??" + bytes([size]) + text
    return bytes([FRAME_START, command, len(body) & 0xFF, len(body) >> 8]) + body + bytes([FRAME_END])


def write_request(name: str, i0: int, values: np.ndarray, real: bool = True) -> bytes:
    """The bytes of a one-packet array write (``F2``/``F3``) of values to ``name(i0, i0+n-1)(0,0)``."""
    size = REAL if real else INT
    data = np.asarray(values, dtype="<f8" if real else "<i4").tobytes()
    text = f"{name}({i0},{i0 + len(values) - 1})(0,0)".encode()
    body = b"%>>" + bytes([size]) + text + b"/%" + data
    if len(body) > MAX_PACKET_DATA:
        raise ControllerRefused(codes.BAD_ARGUMENT, f"write of {len(values)} values does not fit one packet")
    command = 0xF2 if real else 0xF3
    return bytes([FRAME_START, command, len(body) & 0xFF, len(body) >> 8]) + body + bytes([FRAME_END])


def parse_reply(head: bytes, data: bytes, real: bool = True) -> np.ndarray:
    """Values of a reply's data (raises ControllerRefused for an error frame)."""
    if data[:1] == b"?" and data.endswith(b"\r") and len(data) == 6:
        raise ControllerRefused(int(data[1:5]), codes.code_text(int(data[1:5])))
    return np.frombuffer(data, dtype="<f8" if real else "<i4").astype(np.float64)
