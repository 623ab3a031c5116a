"""ACSPL+ syntax tree: expression and statement dataclasses, each with its source line and column,
and the one walker over them (``bodies``, ``statements``, ``nodes``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterator


@dataclass(frozen=True)
class Node:
    line: int
    column: int


# ----- expressions ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Number(Node):
    value: float


@dataclass(frozen=True)
class Name(Node):
    """A user variable or constant, with array indices: A, A(i), A(i)(j)."""

    name: str
    indices: tuple["Expr", ...] = ()


@dataclass(frozen=True)
class AxisVariable(Node):
    """A standard per-axis variable: APOS(0), APOS(X), X_APOS."""

    name: str
    axis: "Expr"


@dataclass(frozen=True)
class SystemVariable(Node):
    """A standard variable without an axis: TIME."""

    name: str


@dataclass(frozen=True)
class Bit(Node):
    """Bit access: MST(0).#MOVE."""

    target: "Expr"
    bit: str


@dataclass(frozen=True)
class Unary(Node):
    op: str
    operand: "Expr"


@dataclass(frozen=True)
class Binary(Node):
    op: str
    left: "Expr"
    right: "Expr"


@dataclass(frozen=True)
class Call(Node):
    function: str
    args: tuple["Expr", ...]


Expr = Number | Name | AxisVariable | SystemVariable | Bit | Unary | Binary | Call


# ----- statements -------------------------------------------------------------------------------
@dataclass(frozen=True)
class Declare(Node):
    scope: str            # GLOBAL or LOCAL
    kind: str             # REAL or INT
    names: tuple[tuple[str, tuple[int, ...]], ...]   # name and array dimensions


@dataclass(frozen=True)
class Assign(Node):
    target: Expr
    value: Expr


@dataclass(frozen=True)
class While(Node):
    condition: Expr
    body: tuple["Stmt", ...]
    end_line: int


@dataclass(frozen=True)
class Loop(Node):
    count: Expr
    body: tuple["Stmt", ...]
    end_line: int


@dataclass(frozen=True)
class If(Node):
    branches: tuple[tuple[Expr, tuple["Stmt", ...], int], ...]   # condition, body, line of the condition
    otherwise: tuple["Stmt", ...]
    end_line: int


@dataclass(frozen=True)
class Block(Node):
    body: tuple["Stmt", ...]
    end_line: int


@dataclass(frozen=True)
class Till(Node):
    condition: Expr
    timeout: Expr | None


@dataclass(frozen=True)
class Wait(Node):
    milliseconds: Expr


@dataclass(frozen=True)
class Label(Node):
    name: str


@dataclass(frozen=True)
class Goto(Node):
    label: str


@dataclass(frozen=True)
class CallLabel(Node):
    label: str


@dataclass(frozen=True)
class Ret(Node):
    """RET: back from a CALL or the end of an ON routine."""


@dataclass(frozen=True)
class On(Node):
    condition: Expr
    body: tuple["Stmt", ...]


@dataclass(frozen=True)
class Start(Node):
    buffer: Expr
    label: str | None


@dataclass(frozen=True)
class Stop(Node):
    buffer: Expr | None   # None: this program ends


@dataclass(frozen=True)
class Connect(Node):
    axis: Expr
    formula: Expr


@dataclass(frozen=True)
class Depends(Node):
    axis: Expr
    axes: tuple[Expr, ...]


@dataclass(frozen=True)
class Motion(Node):
    """ENABLE, DISABLE, PTP, JOG, HALT, KILL with their switches, axes and arguments."""

    command: str
    switches: str
    axes: tuple[Expr, ...]
    args: tuple[Expr, ...]


@dataclass(frozen=True)
class SetVariable(Node):
    target: Expr
    value: Expr


@dataclass(frozen=True)
class DataCollection(Node):
    """DC array, n, period, vars; DC/s axis, array, ... (``axis``): one collection per axis; with
    /w (``held``) it starts at the axis's GO."""

    array: str
    samples: Expr
    period: Expr
    variables: tuple[Expr, ...]
    axis: Expr | None = None
    held: bool = False


@dataclass(frozen=True)
class StopDataCollection(Node):
    """STOPDC: end every data collection; STOPDC/s axis (``axis``): that axis's."""

    axis: Expr | None = None


@dataclass(frozen=True)
class Disp(Node):
    """DISP "text", value, ...: a line of text and values on the controller's display channel."""

    items: tuple["str | Expr", ...]


Stmt = (Declare | Assign | While | Loop | If | Block | Till | Wait | Label | Goto | CallLabel | Ret | On | Start | Stop
        | Connect | Depends | Motion | SetVariable | DataCollection | StopDataCollection | Disp)


@dataclass(frozen=True)
class Program:
    statements: tuple[Stmt, ...]
    autoroutines: tuple[On, ...] = field(default=())


# ----- the one walker -----------------------------------------------------------------------------
def bodies(stmt: Node) -> list[tuple["Stmt", ...]]:
    """The statement lists nested in a statement: a loop's or BLOCK's or ON's body, an IF's branches."""
    if isinstance(stmt, (While, Loop, Block, On)):
        return [stmt.body]
    if isinstance(stmt, If):
        return [b for _, b, _ in stmt.branches] + [stmt.otherwise]
    return []


def statements(stmts: "tuple[Stmt, ...] | list[Stmt]") -> "Iterator[Stmt]":
    """Every statement of a list and of the bodies nested in it, depth first, in program order."""
    for stmt in stmts:
        yield stmt
        for body in bodies(stmt):
            yield from statements(body)


def nodes(node: object) -> "Iterator[Node]":
    """Every node under ``node`` (a node, or a tuple or list of them): statements and expressions,
    depth first in source order. An explicit stack, not recursion: a chain of 900 sums is a tree 900
    deep, which nested generators would walk in quadratic time."""
    stack = [node]
    while stack:
        item = stack.pop()
        if isinstance(item, (tuple, list)):
            stack.extend(reversed(item))
        elif isinstance(item, Node):
            yield item
            stack.extend(getattr(item, name) for name in reversed(item.__dataclass_fields__)
                         if name not in ("line", "column"))
