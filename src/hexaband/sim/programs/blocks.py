"""A BLOCK body's control flow as Python source: the one walker of the Python and the native code.

Both BLOCK functions (``compiler``: Python on the slots, ``native``: numba on the slot arrays) are the
same Python control flow — ``if``/``elif``/``else``, ``while``, ``for`` over a LOOP's count — with the
budget charged alike (``costs``): a WHILE its body's cost per turn, a LOOP all its turns at entry.
:class:`BodyWriter` writes that flow; a subclass says how an assignment, a condition and a LOOP count
read, which other statements it has, and what a spent budget does.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

from ...acspl import ast as A
from .costs import body_cost, own_cost

if TYPE_CHECKING:
    from ...acspl.limits import Deadline

__all__ = ["BodyWriter"]


class BodyWriter(ABC):
    """Python lines of a BLOCK body; the budget left is the local ``_b`` (an abstract base: the
    compiler's ``_Gen`` and the native ``_Source`` say how statements read).

    Attributes
    ----------
    spent : str
        The statement that ends the function when the budget is spent.
    marks : bool
        True to end each line that may raise with ``# @line:column`` of its ACSPL+ statement.
    """

    spent = "_over_budget()"
    marks = True

    def __init__(self) -> None:
        self.loops = 0
        self.deadline: Deadline | None = None     # checked at every statement of a body (``?1025``)

    # ----- what a subclass says ------------------------------------------------------------------
    @abstractmethod
    def assign(self, stmt: A.Assign) -> str:
        """One assignment as a Python statement."""

    @abstractmethod
    def condition(self, node: A.Expr) -> str:
        """An IF or WHILE condition as a Python boolean expression."""

    @abstractmethod
    def count(self, node: A.Expr) -> str:
        """A LOOP's count as a Python int."""

    @abstractmethod
    def other(self, stmt: A.Stmt) -> str:
        """A statement other than assignment, declaration, IF, WHILE and LOOP (or raise)."""

    # ----- the walker ----------------------------------------------------------------------------
    def mark(self, line: int, column: int) -> str:
        return f"  # @{line}:{column}" if self.marks else ""

    def charge(self, indent: str, cost: str, at: str) -> list[str]:
        """Lines that spend ``cost`` operations of the budget and stop when it is spent."""
        return [f"{indent}_b -= {cost}", f"{indent}if _b < 0: {self.spent}{at}"]

    def body(self, statements: tuple[A.Stmt, ...], indent: str = "    ") -> list[str]:
        out: list[str] = []
        for stmt in statements:
            if self.deadline is not None:
                self.deadline.check(stmt.line, stmt.column)
            at = self.mark(stmt.line, stmt.column)
            if isinstance(stmt, A.Assign):
                out.append(indent + self.assign(stmt) + at)
            elif isinstance(stmt, A.Declare):
                continue
            elif isinstance(stmt, A.If):
                for k, (cond, body, line) in enumerate(stmt.branches):
                    out.append(f"{indent}{'if' if k == 0 else 'elif'} {self.condition(cond)}:"
                               + self.mark(line, stmt.column if k == 0 else 0))
                    out.extend(self.body(body, indent + "    ") or [indent + "    pass"])
                if stmt.otherwise:
                    out.append(f"{indent}else:")
                    out.extend(self.body(stmt.otherwise, indent + "    ") or [indent + "    pass"])
            elif isinstance(stmt, A.While):
                out.append(f"{indent}while {self.condition(stmt.condition)}:{at}")
                out.extend(self.charge(indent + "    ", str(body_cost(stmt.body) + own_cost(stmt)), at))
                out.extend(self.body(stmt.body, indent + "    "))
            elif isinstance(stmt, A.Loop):
                self.loops += 1
                n = f"_n{self.loops}"
                out.append(f"{indent}{n} = max({self.count(stmt.count)}, 0){at}")
                # n over the budget left: spent whatever a turn costs (and n·cost cannot overflow).
                out.append(f"{indent}if {n} > _b: {self.spent}{at}")
                out.extend(self.charge(indent, f"{n} * {body_cost(stmt.body) + 1}", at))
                out.append(f"{indent}for _ in range({n}):")
                out.extend(self.body(stmt.body, indent + "    ") or [indent + "    pass"])
            else:
                out.append(indent + self.other(stmt) + at)
        return out
