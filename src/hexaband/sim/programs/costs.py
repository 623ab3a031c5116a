"""The instruction budget's prices: what a statement costs in budget operations.

One operation per node of the syntax tree executed: a statement costs 1 plus the nodes of its
expressions; a loop charges its body's cost per turn (the Python and the native BLOCK functions
charge alike, so that both spend a buffer's budget the same).
"""

from __future__ import annotations

from ...acspl import ast as A

__all__ = ["own_cost", "body_cost"]


def own_cost(stmt: A.Stmt) -> int:
    """Operations of a statement itself: 1 plus the nodes of its expressions (not of nested bodies)."""
    if isinstance(stmt, A.If):
        return 1 + sum(len(list(A.nodes(cond))) for cond, _, _ in stmt.branches)
    fields = [getattr(stmt, name) for name in stmt.__dataclass_fields__ if name not in ("line", "column", "body")]
    return 1 + sum(len(list(A.nodes(value))) for value in fields)


def body_cost(statements: tuple[A.Stmt, ...]) -> int:
    """Operations of one pass over a body: every statement once, IF branches all counted, nested loops
    at their own cost only (their turns charge themselves)."""
    total = 0
    for stmt in statements:
        total += own_cost(stmt)
        if isinstance(stmt, A.If):
            total += sum(body_cost(body) for body in A.bodies(stmt))
    return total
