"""Printing expressions in the seeds' compact notation: s1 = sin(q1), c23 = cos(q2 + q3).

Only sines and cosines of sums of joint variables with unit coefficients get the short form;
anything else (an offset, a difference) prints as written, so nothing is hidden.

Decimals print for people (text, LaTeX and JSON alike) as the shortest decimal of at most 15
significant digits (what a double holds, DBL_DIG) within 1e-14 of the value, relatively. So a
sine computed to more digits inside derive (kinematics/chain.py) prints like every other
number, and the roundoff of adding a file's decimals in binary (0.000177799999999999 for
0.0001778) does not print; a change below 1e-14 is a hundred times under what counts as
noise (1e-12 of an entry's scale). Emitted code prints the model's values in full
(codegen/printers.py).

Text and LaTeX move signs out of sums for people. In a product, a sum factor is negated and
the product's sign flipped when all its terms are negative, or, under a minus, when that
leaves fewer signs or as many without a ``-(-``. So ``-(-a*s5 - b*c5)*s234`` prints as
``(a*s5 + b*c5)*s234`` and ``-(-x*s3 + y*s3 + z)*s2`` as ``(x*s3 - y*s3 - z)*s2``, and no
sign is added in front of a product that had none over a mixed sum. The value is the same
expression; JSON keeps the form derive computed (``plain`` reads back to it exactly).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import sympy as sp
from sympy.printing.latex import LatexPrinter
from sympy.printing.str import StrPrinter


SIGNIFICANT = 15       # digits a double holds
RELATIVE = 1e-14       # what the printed decimal may differ by


def decimal_digits(value: sp.Float) -> int:
    """How many significant digits ``value`` prints with (see the module docstring)."""
    x = float(value)
    if x == 0 or not math.isfinite(x):
        return 1
    for digits in range(1, SIGNIFICANT):
        if abs(float(f"{x:.{digits - 1}e}") - x) <= RELATIVE * abs(x):
            return digits
    return SIGNIFICANT


def decimal(value: sp.Float) -> sp.Float:
    """``value`` as the Float it prints as: no more digits than :func:`decimal_digits`."""
    digits = decimal_digits(value)
    return sp.Float(f"{float(value):.{digits - 1}e}", max(digits, 1))


class DecimalStrPrinter(StrPrinter):
    """StrPrinter writing decimals as :func:`decimal` does, without padding zeros."""

    _default_settings = {**StrPrinter._default_settings, "full_prec": False}

    def _print_Float(self, expr: sp.Float) -> str:
        return super()._print_Float(decimal(expr))


def joint_indices(arg: sp.Expr, joints: Sequence[sp.Symbol]) -> list[int] | None:
    """1-based joint indices if ``arg`` is q_i + q_j + ... with unit coefficients."""
    index = {q: i + 1 for i, q in enumerate(joints)}
    terms = sp.Add.make_args(arg)
    out = []
    for t in terms:
        if t not in index:
            return None
        out.append(index[t])
    if len(set(out)) != len(out):
        return None
    return sorted(out)


def _suffix(ids: list[int]) -> str:
    if all(i < 10 for i in ids):
        return "".join(str(i) for i in ids)
    return "_".join(str(i) for i in ids)


class TrigStrPrinter(DecimalStrPrinter):
    """StrPrinter writing sin/cos of joint sums as s1, c23."""

    def __init__(self, joints: Sequence[sp.Symbol], settings: dict | None = None) -> None:
        super().__init__(settings or {})
        self.joints = tuple(joints)

    def _short(self, expr: sp.Expr, letter: str) -> str | None:
        ids = joint_indices(expr.args[0], self.joints)
        return None if ids is None else letter + _suffix(ids)

    def _print_sin(self, expr: sp.Expr) -> str:
        return self._short(expr, "s") or super()._print_Function(expr)

    def _print_cos(self, expr: sp.Expr) -> str:
        return self._short(expr, "c") or super()._print_Function(expr)


class TrigLatexPrinter(LatexPrinter):
    """LatexPrinter writing sin/cos of joint sums as s_{1}, c_{23}."""

    def __init__(self, joints: Sequence[sp.Symbol], settings: dict | None = None) -> None:
        super().__init__(settings or {})
        self.joints = tuple(joints)

    def _print_Function(self, expr: sp.Expr, exp: str | None = None) -> str:
        if isinstance(expr, (sp.sin, sp.cos)):
            ids = joint_indices(expr.args[0], self.joints)
            if ids is not None:
                letter = "s" if isinstance(expr, sp.sin) else "c"
                base = f"{letter}_{{{','.join(map(str, ids)) if max(ids) > 9 else _suffix(ids)}}}"
                return f"{base}^{{{exp}}}" if exp else base
        return super()._print_Function(expr, exp)

    def _print_Float(self, expr: sp.Float) -> str:
        return super()._print_Float(decimal(expr))

    def _print_Symbol(self, expr: sp.Symbol, style: str = "plain") -> str:
        name = expr.name
        if len(name) > 1 and name[0].isalpha() and name[1:].isdigit():
            return f"{name[0]}_{{{name[1:]}}}"
        return super()._print_Symbol(expr, style)


def _negative_terms(s: sp.Add) -> int:
    return sum(1 for t in s.args if t.could_extract_minus_sign())


def signs_outward(expr: sp.Expr) -> sp.Expr:
    """``expr`` with signs moved out of sum factors of products (equal as an expression;
    see the module docstring)."""
    done: dict[sp.Expr, sp.Expr] = {}

    def walk(e: sp.Expr) -> sp.Expr:
        if e.is_Atom or not isinstance(e, sp.Expr):
            return e
        got = done.get(e)
        if got is not None:
            return got
        args = [walk(a) for a in e.args]
        flips = 0
        if e.is_Mul:
            negative = e.could_extract_minus_sign()
            for i, a in enumerate(args):
                if not a.is_Add:
                    continue
                minus, n = _negative_terms(a), len(a.args)
                # under a minus: flip when that leaves fewer signs, or as many and no "-(-"
                if minus == n or (negative and (
                        2 * minus > n or n - minus <= minus + 1
                        and a.as_ordered_terms()[0].could_extract_minus_sign())):
                    args[i] = -a
                    negative = not negative
                    flips += 1
        if flips or any(a is not b for a, b in zip(args, e.args)):
            out = e.func(*args)
            out = -out if flips % 2 else out
        else:
            out = e
        done[e] = out
        return out

    return walk(expr)


def text(expr: sp.Expr, joints: Sequence[sp.Symbol]) -> str:
    return TrigStrPrinter(joints).doprint(signs_outward(expr))


def latex(expr: sp.Expr, joints: Sequence[sp.Symbol]) -> str:
    return TrigLatexPrinter(joints).doprint(signs_outward(expr))


def plain(expr: sp.Expr) -> str:
    """A string that ``sympy.sympify`` reads back to the same expression (decimals as
    :func:`decimal` prints them)."""
    return DecimalStrPrinter({"order": None}).doprint(expr)
