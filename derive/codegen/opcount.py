"""Operation counts of expressions as the printers write them (what the generated headers
quote and the optimiser minimises)."""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import sympy as sp

from derive.errors import CodegenError


@dataclass
class OpCount:
    """Operations as the printers write them: ``a - b`` is one add, ``a/b`` one div."""

    add: int = 0
    mul: int = 0
    div: int = 0
    neg: int = 0
    calls: Counter = field(default_factory=Counter)

    def __iadd__(self, other: "OpCount") -> "OpCount":
        self.add += other.add
        self.mul += other.mul
        self.div += other.div
        self.neg += other.neg
        self.calls.update(other.calls)
        return self

    @property
    def arithmetic(self) -> int:
        return self.add + self.mul + self.div + self.neg

    def summary(self) -> str:
        parts = [f"{self.mul} mul", f"{self.add} add", f"{self.div} div", f"{self.neg} neg"]
        parts += [f"{n} {name}" for name, n in sorted(self.calls.items())]
        return ", ".join(parts)


def count_ops(expr: sp.Expr, *, in_sum: bool = False) -> OpCount:
    ops = OpCount()
    _count(expr, in_sum, ops)
    return ops


def _count(expr: sp.Expr, in_sum: bool, ops: OpCount) -> None:
    """Add ``expr``'s operations to ``ops`` (one count for the whole tree: a temporary's
    count is made of thousands of nodes' on a 7-joint arm)."""
    if expr.is_Atom:
        return
    if isinstance(expr, sp.Add):
        ops.add += len(expr.args) - 1
        for a in expr.args:
            _count(a, True, ops)
        return
    if isinstance(expr, sp.Mul):
        coeff, rest = expr.as_coeff_Mul()
        num, den = [], []
        for f in sp.Mul.make_args(rest):
            if isinstance(f, sp.Pow) and f.exp.is_Rational and f.exp < 0:
                den.append(sp.Pow(f.base, -f.exp))
            else:
                num.append(f)
        if coeff not in (1, -1):
            num.append(coeff)
        elif coeff == -1 and not in_sum:
            ops.neg += 1
        ops.mul += max(len(num) - 1, 0) + max(len(den) - 1, 0)
        ops.div += 1 if den else 0
        for f in num + den:
            _count(f, False, ops)
        return
    if isinstance(expr, sp.Pow):
        e = expr.exp
        _count(expr.base, False, ops)
        if e.is_Integer:
            n = int(e)
            ops.mul += abs(n) - 1
            ops.div += 1 if n < 0 else 0
        elif e == sp.Rational(1, 2):
            ops.calls["sqrt"] += 1
        elif e == -sp.Rational(1, 2):
            ops.calls["sqrt"] += 1
            ops.div += 1
        else:
            raise CodegenError(f"power {expr} is not an integer power or a square root")
        return
    if isinstance(expr, sp.Function):
        name = type(expr).__name__
        ops.calls["fabs" if name == "Abs" else name] += 1
        for a in expr.args:
            _count(a, False, ops)
        return
    raise CodegenError(f"cannot count operations of {type(expr).__name__}")
