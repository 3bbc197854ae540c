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
from sympy.printing.precedence import (PRECEDENCE, PRECEDENCE_FUNCTIONS, PRECEDENCE_VALUES,
                                       precedence, precedence_Mul)
from sympy.printing.str import StrPrinter

from derive.codegen.straightline import ALLOWED_FUNCTIONS
from derive.errors import CodegenError

_POW = PRECEDENCE["Pow"]
# CodePrinter's level for the one factor after a unary minus: between a product and a power
_UNARY_MINUS = 0.5 * (PRECEDENCE["Pow"] + PRECEDENCE["Mul"])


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


# -- sympy's printing of sums and products, without its costly steps ----------------------
# sympy's printers ask ``precedence`` of every term and factor twice, and the precedence of
# a product asks whether it could extract a minus sign, which builds the negated product;
# printing a product with a negative coefficient builds the product without the sign. That
# was most of the printing time. The methods below print exactly the same text (the tests
# compare them with sympy's on the shapes they cover) and hand every other shape to sympy.

_RULES: dict[type, tuple] = {}      # expression type -> its precedence rule, as sympy finds it


def fast_precedence(item) -> int:
    """``sympy.printing.precedence.precedence(item)``, the same number, with the rule found
    once per type and a product's sign read off its coefficient."""
    if hasattr(item, "precedence") or isinstance(item, type):
        return precedence(item)
    rule = _RULES.get(type(item))
    if rule is None:
        rule = _RULES[type(item)] = _rule(type(item))
    if rule is precedence_Mul:
        return _precedence_mul(item)
    return rule(item) if callable(rule) else rule


def _rule(t: type):
    for cls in t.mro():
        if cls.__name__ in PRECEDENCE_FUNCTIONS:
            return PRECEDENCE_FUNCTIONS[cls.__name__]
        if cls.__name__ in PRECEDENCE_VALUES:
            return PRECEDENCE_VALUES[cls.__name__]
    return PRECEDENCE["Atom"]


def _precedence_mul(item: sp.Mul) -> int:
    """``precedence_Mul``: ``could_extract_minus_sign`` of a product is the sign of a finite
    numeric coefficient (the negated product it builds equals the product only for an
    infinite one, which goes to sympy)."""
    if any(hasattr(a, "precedence") and isinstance(a, sp.Function)
           and a.precedence < PRECEDENCE["Mul"] for a in item.args):
        return PRECEDENCE["Mul"]
    c = item.args[0]
    if not c.is_Number:
        return PRECEDENCE["Mul"]
    if not _finite_number(c):
        return precedence_Mul(item)
    return PRECEDENCE["Add"] if c.is_extended_negative else PRECEDENCE["Mul"]


def _finite_number(c: sp.Expr) -> bool:
    return c.is_Rational or (c.is_Float and c.is_finite)


def _plain_factors(expr: sp.Mul) -> tuple[str, list[sp.Expr]] | None:
    """(sign, factors) as sympy's product printers find them (``as_coeff_Mul``, then
    ``_keep_coeff`` of the negated coefficient), for a commutative product with a finite
    numeric coefficient or none, no other number, no nested product and no power but of a
    non-number to a positive rational exponent (nothing for a denominator); None for any
    other product."""
    if not expr.is_commutative:
        return None
    args = expr.args
    c = args[0]
    number = c.is_Number
    if number and not _finite_number(c):
        return None
    for a in args[1:] if number else args:
        # (a nested product is flattened by sympy's printers, a power of a number printed
        # as an unevaluated product's factor)
        if a.is_Number or a.is_Mul or a.is_Pow and (
                a.base.is_Number or not (a.exp.is_Rational and a.exp.is_positive)):
            return None
    if number and c.is_extended_negative:
        c = -c
        return "-", ([] if c is sp.S.One else [c]) + list(args[1:])
    return "", list(args)


class _Arithmetic:
    """The parts both printers take from sympy's StrPrinter: ``parenthesize`` and
    ``_print_Add`` (as in sympy, with :func:`fast_precedence`)."""

    def parenthesize(self, item, level, strict=False) -> str:
        prec = fast_precedence(item)
        if prec < level or (not strict and prec <= level):
            return "(%s)" % self._print(item)
        return self._print(item)

    def _print_Add(self, expr, order=None) -> str:
        terms = self._as_ordered_terms(expr, order=order)
        prec = fast_precedence(expr)
        parts = []
        for term in terms:
            t = self._print(term)
            if t.startswith("-") and not term.is_Add:
                sign = "-"
                t = t[1:]
            else:
                sign = "+"
            if term.is_Add or fast_precedence(term) < prec:
                parts.extend([sign, "(%s)" % t])
            else:
                parts.extend([sign, t])
        sign = parts.pop(0)
        return ("" if sign == "+" else sign) + " ".join(parts)


class CPrinter(_Arithmetic, C99CodePrinter):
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

    def _print_Mul(self, expr: sp.Mul, **kwargs) -> str:
        """sympy's CodePrinter ``_print_Mul`` text, for the products :func:`_plain_factors`
        covers (a product that is a math macro, ``M_2_PI``, goes to sympy as well)."""
        found = None if kwargs or expr in self.math_macros else _plain_factors(expr)
        if found is None:
            return super()._print_Mul(expr, **kwargs)
        sign, factors = found
        if len(factors) == 1 and sign == "-":
            return sign + self.parenthesize(factors[0], _UNARY_MINUS)
        prec = fast_precedence(expr)
        return sign + "*".join([self.parenthesize(f, prec) for f in factors])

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


class PythonPrinter(_Arithmetic, StrPrinter):
    """Python arithmetic over whatever ``sin``, ``cos`` and ``sqrt`` are bound to (math for
    one real configuration, numpy for batches and complex steps)."""

    def __init__(self, names: Mapping[sp.Symbol, str] | None = None) -> None:
        super().__init__({"order": "none"})
        self.names = dict(names or {})

    def _print_Symbol(self, expr: sp.Symbol) -> str:
        return self.names.get(expr, expr.name)

    def _print_Mul(self, expr: sp.Mul) -> str:
        """StrPrinter's ``_print_Mul`` text, for the products :func:`_plain_factors` covers
        with an integer coefficient or none (a rational one prints as a division)."""
        found = _plain_factors(expr)
        c = expr.args[0]
        if found is None or (c.is_Rational and c.q != 1):
            return super()._print_Mul(expr)
        sign, factors = found
        prec = fast_precedence(expr)
        return sign + "*".join([self.parenthesize(f, prec, strict=False) for f in factors])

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
