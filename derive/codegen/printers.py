"""Expression printers, one per language, both extending sympy's printers.

Shared rules: literals round-trip exactly (the shortest decimal that reads back to the same
double, or float for ``--scalar float``), integer powers are products (``t*t``), ``x**-1`` is a
division, and only the functions in :data:`~derive.codegen.straightline.ALLOWED_FUNCTIONS`
print (the lowering rejects anything else before a printer sees it).
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import sympy as sp
from sympy.codegen.ast import float32, float64, real
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.str import StrPrinter

from derive.codegen.straightline import ALLOWED_FUNCTIONS
from derive.errors import CodegenError

_POW = PRECEDENCE["Pow"]


def double_literal(value: sp.Expr) -> str:
    """Shortest decimal that reads back to the nearest double: full precision, no noise."""
    text = repr(float(value))
    if "inf" in text or "nan" in text:
        raise CodegenError(f"literal {value} is not finite")
    if "e" not in text and "." not in text:
        text += ".0"
    return text


def float_literal(value: sp.Expr) -> str:
    """Shortest decimal that reads back to the nearest float, with the F suffix."""
    f = np.float32(float(value))
    if not np.isfinite(f):
        raise CodegenError(f"literal {value} does not fit a float")
    text = np.format_float_positional(f, unique=True, trim="0") if abs(f) >= 1e-4 or f == 0 \
        else np.format_float_scientific(f, unique=True, trim="0")
    if text.endswith("."):
        text += "0"
    if "e" not in text and "." not in text:
        text += ".0"
    return text + "F"


def _int_power(printer, base: sp.Expr, n: int) -> str:
    b = printer.parenthesize(base, PRECEDENCE["Pow"])
    return "*".join([b] * n)


class CPrinter(C99CodePrinter):
    """C99 in double or float. ``names`` maps input and parameter symbols to C lvalues
    (``q[0]``, ``p->a2``); temporaries print as their own names."""

    def __init__(self, scalar: str = "double", names: Mapping[sp.Symbol, str] | None = None
                 ) -> None:
        alias = float32 if scalar == "float" else float64
        # order="none": print sums in sympy's canonical argument order (deterministic) and
        # skip the lexicographic re-sort, which dominates printing time on big expressions
        super().__init__({"type_aliases": {real: alias}, "order": "none"})
        self.scalar = scalar
        self.names = dict(names or {})

    def literal(self, value: sp.Expr) -> str:
        return float_literal(value) if self.scalar == "float" else double_literal(value)

    def doprint(self, expr, assign_to=None) -> str:
        """sympy's ``CodePrinter.doprint``, without its two passes over the whole tree where
        they cannot change the text (a fifth of the C printing time): rewriting ``re`` of
        real UnevaluatedExpr, which the lowering never emits (``re`` is outside the
        allow-list and fails in :meth:`_print_Function` either way), and indenting a code
        block, which one printed expression is not. Anything else (an assignment, number
        constants or unsupported nodes to declare first, several lines) takes sympy's
        own path."""
        if assign_to is not None or not isinstance(expr, sp.Basic):
            return super().doprint(expr, assign_to)
        self._not_supported = set()
        self._number_symbols = set()
        text = self._print(expr)
        plain = not self._not_supported and not self._number_symbols and "\n" not in text
        self._not_supported = set()
        self._number_symbols = set()
        return text.lstrip(" \t") if plain else super().doprint(expr)

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return self.names.get(expr, expr.name)

    def _print_Float(self, expr: sp.Float) -> str:
        return self.literal(expr)

    def _print_Integer(self, expr: sp.Integer) -> str:
        return self.literal(expr)

    def _print_Rational(self, expr: sp.Rational) -> str:
        return self.literal(expr)

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, e = expr.base, expr.exp
        one = self.literal(1)
        if e.is_Integer:
            n = int(e)
            if n > 0:
                return _int_power(self, base, n)
            if n == -1:
                return f"{one}/{self.parenthesize(base, _POW)}"
            return f"{one}/({_int_power(self, base, -n)})"
        if e == sp.Rational(1, 2):
            return f"{self._fn('sqrt')}({self._print(base)})"
        if e == -sp.Rational(1, 2):
            return f"{one}/{self._fn('sqrt')}({self._print(base)})"
        raise CodegenError(f"cannot print power {expr}")

    def _fn(self, name: str) -> str:
        return name + ("f" if self.scalar == "float" else "")

    def _print_Function(self, expr: sp.Function) -> str:
        name = type(expr).__name__
        if name not in ALLOWED_FUNCTIONS:
            raise CodegenError(f"function {name} is not in the allow-list")
        cname = "fabs" if name == "Abs" else name
        return f"{self._fn(cname)}({', '.join(self._print(a) for a in expr.args)})"

    _print_sin = _print_cos = _print_sqrt = _print_Abs = _print_Function

    def _print_Piecewise(self, expr: sp.Expr) -> str:
        raise CodegenError("Piecewise is not emitted (no branches in generated code)")


class PythonPrinter(StrPrinter):
    """Python arithmetic over whatever ``sin``, ``cos`` and ``sqrt`` are bound to (math for
    one real configuration, numpy for batches and complex steps)."""

    def __init__(self, names: Mapping[sp.Symbol, str] | None = None) -> None:
        super().__init__({"order": "none"})
        self.names = dict(names or {})

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return self.names.get(expr, expr.name)

    def _print_Float(self, expr: sp.Float) -> str:
        return double_literal(expr)

    def _print_Integer(self, expr: sp.Integer) -> str:
        return double_literal(expr)

    def _print_Rational(self, expr: sp.Rational) -> str:
        return double_literal(expr)

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        base, e = expr.base, expr.exp
        if e.is_Integer:
            n = int(e)
            if n > 0:
                return _int_power(self, base, n)
            if n == -1:
                return f"1.0/{self.parenthesize(base, _POW)}"
            return f"1.0/({_int_power(self, base, -n)})"
        if e == sp.Rational(1, 2):
            return f"sqrt({self._print(base)})"
        if e == -sp.Rational(1, 2):
            return f"1.0/sqrt({self._print(base)})"
        raise CodegenError(f"cannot print power {expr}")

    def _print_Function(self, expr: sp.Function) -> str:
        name = type(expr).__name__
        if name not in ALLOWED_FUNCTIONS:
            raise CodegenError(f"function {name} is not in the allow-list")
        return f"{name.lower()}({', '.join(self._print(a) for a in expr.args)})"

    _print_Abs = _print_Function

    def _print_Piecewise(self, expr: sp.Expr) -> str:
        raise CodegenError("Piecewise is not emitted")
