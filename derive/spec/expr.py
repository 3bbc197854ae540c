"""Whitelisted parser for the expressions written in spec files.

Spec values are data, so they are tokenised and parsed here by a small recursive-descent
grammar that can only build sympy numbers, the named symbols it is given and a fixed set of
functions. Nothing is evaluated or sympified: a string such as ``__import__('os')`` is simply
not in the grammar.

    expr   := term (('+' | '-') term)*
    term   := unary (('*' | '/') unary)*
    unary  := ('+' | '-') unary | power
    power  := atom (('^' | '**') unary)?
    atom   := NUMBER ['deg'] | NAME ['deg'] | FUNC '(' expr ')' | '(' expr ')' ['deg']

Values are bounded as they are built, so no spec can make derive hang or exhaust memory on
its arithmetic: an exponent must be a small integer or a simple rational (``MAX_EXPONENT``,
``MAX_ROOT``), a power of numbers is sized by logarithms before it is computed, and every
result is checked (:func:`check_bounded`) for its tree size (``MAX_NODES``, counting shared
subtrees each time they occur, which is what a substituted parameter chain multiplies) and the
magnitude of every number in it (between ``1/MAX_MAGNITUDE`` and ``MAX_MAGNITUDE``, or zero).
Digits are ASCII only: ``１.５`` or ``١.٥`` is an unexpected character, not a number.
"""
from __future__ import annotations

import re
from collections.abc import Callable, Mapping

import sympy as sp

from derive.errors import SpecError

MAX_LENGTH = 2000
MAX_DEPTH = 60
MAX_EXPONENT = 64            # |n| of an integer exponent
MAX_ROOT = 12                # q of a rational exponent p/q
MAX_MAGNITUDE_DIGITS = 100   # |x| <= 10^100 and, unless x == 0, |x| >= 10^-100
MAX_MAGNITUDE = sp.Integer(10) ** MAX_MAGNITUDE_DIGITS
MAX_NODES = 2000             # nodes of one value's expression tree

FUNCTIONS: dict[str, Callable[[sp.Expr], sp.Expr]] = {
    "sqrt": sp.sqrt,
    "sin": sp.sin,
    "cos": sp.cos,
}
CONSTANTS: dict[str, sp.Expr] = {
    "pi": sp.pi,
    "deg": sp.pi / 180,
}
RESERVED = frozenset(FUNCTIONS) | frozenset(CONSTANTS)

_TOKEN = re.compile(r"""
    (?P<ws>[ \t\r\n]+)
  | (?P<number>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)
  | (?P<name>[A-Za-z][A-Za-z0-9_]*)
  | (?P<op>\*\*|[-+*/^(),])
""", re.VERBOSE)


def _tokens(text: str) -> list[tuple[str, str, int]]:
    out: list[tuple[str, str, int]] = []
    pos = 0
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if m is None:
            raise SpecError(f"unexpected character {text[pos]!r} at column {pos + 1} in "
                            f"expression {text!r}")
        kind = m.lastgroup
        assert kind is not None
        if kind != "ws":
            out.append((kind, m.group(), pos))
        pos = m.end()
    return out


RANGE = (f"outside the range derive accepts (10^-{MAX_MAGNITUDE_DIGITS} to "
         f"10^{MAX_MAGNITUDE_DIGITS} or 0, at most {MAX_MAGNITUDE_DIGITS} digits)")


def check_number_text(text: str) -> None:
    """Refuse a decimal literal (ASCII digits, optional point and exponent, no sign) whose
    value is out of range, judged from its digits alone, before any big number is built."""
    mantissa, _, exponent = text.lower().partition("e")
    whole, _, fraction = mantissa.partition(".")
    digits = whole + fraction
    first = len(digits) - len(digits.lstrip("0"))
    if first == len(digits):
        return  # zero
    if len(exponent.lstrip("+-")) > 6 or len(digits) > 10 * MAX_MAGNITUDE_DIGITS:
        raise SpecError(f"number {_short(text)} is {RANGE}")
    lead = len(whole) - 1 - first + int(exponent or 0)  # decimal exponent of the first digit
    if not -MAX_MAGNITUDE_DIGITS <= lead < MAX_MAGNITUDE_DIGITS:
        raise SpecError(f"number {_short(text)} is {RANGE}")


def _number(text: str) -> sp.Expr:
    check_number_text(text)
    if re.fullmatch(r"[0-9]+", text):
        return sp.Integer(text)
    return sp.Float(text)


def _short(text: str) -> str:
    return repr(text if len(text) <= 40 else text[:37] + "...")


def _out_of_range(x: sp.Expr) -> bool:
    """|x| above MAX_MAGNITUDE, or nonzero below 1/MAX_MAGNITUDE, or a fraction of more than
    MAX_MAGNITUDE_DIGITS digits, for a number x."""
    if isinstance(x, sp.Rational):
        return abs(x.p) > MAX_MAGNITUDE or x.q > MAX_MAGNITUDE
    if x.is_zero:
        return False
    for part in sp.N(x, 15).as_real_imag():
        # a part that does not evaluate to a float counts as out of range
        if not part.is_zero and not (part.is_Float and _TINY <= abs(part) <= _HUGE):
            return True
    return False


_TINY = sp.Float(f"1e-{MAX_MAGNITUDE_DIGITS}")
_HUGE = sp.Float(f"1e{MAX_MAGNITUDE_DIGITS}")


def check_bounded(value: sp.Expr) -> None:
    """Raise a SpecError unless ``value`` is small enough for every later stage: at most
    MAX_NODES nodes (shared subtrees counted at every occurrence, as printing and substitution
    see them), every number and every power of numbers in it within range, and every power of
    a symbol of exponent at most MAX_EXPONENT."""
    for count, node in enumerate(sp.preorder_traversal(value)):
        if count >= MAX_NODES:
            raise SpecError(f"expression grows past {MAX_NODES} terms (parameters substituted)")
        if node.is_Number and _out_of_range(node):
            raise SpecError(f"a number in the expression is {RANGE}")
        if node.is_Pow:
            if node.base.is_number:
                if _out_of_range(node):
                    raise SpecError(f"a power in the expression is {RANGE}")
            elif not node.exp.is_Rational or abs(node.exp) > MAX_EXPONENT:
                raise SpecError(f"exponent {_short(sp.sstr(node.exp))} is too large (at most "
                                f"{MAX_EXPONENT})")
    if value.is_number and _out_of_range(value):
        raise SpecError(f"the value is {RANGE}")


class _Parser:
    def __init__(self, text: str, symbols: Mapping[str, sp.Expr]) -> None:
        self.text = text
        self.symbols = symbols
        self.toks = _tokens(text)
        self.i = 0
        self.depth = 0

    def peek(self) -> tuple[str, str, int] | None:
        return self.toks[self.i] if self.i < len(self.toks) else None

    def take(self, value: str | None = None) -> tuple[str, str, int]:
        tok = self.peek()
        if tok is None:
            raise SpecError(f"expression {self.text!r} ends too early")
        if value is not None and tok[1] != value:
            raise SpecError(f"expected {value!r} at column {tok[2] + 1} in {self.text!r}")
        self.i += 1
        return tok

    def parse(self) -> sp.Expr:
        if not self.toks:
            raise SpecError("empty expression")
        value = self.expr()
        tok = self.peek()
        if tok is not None:
            raise SpecError(f"unexpected {tok[1]!r} at column {tok[2] + 1} in {self.text!r}")
        return value

    def _enter(self) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise SpecError(f"expression {self.text[:40]!r}... nests too deeply")

    def expr(self) -> sp.Expr:
        value = self.term()
        while (tok := self.peek()) is not None and tok[1] in "+-":
            self.take()
            rhs = self.term()
            value = value + rhs if tok[1] == "+" else value - rhs
        return value

    def term(self) -> sp.Expr:
        value = self.unary()
        while (tok := self.peek()) is not None and tok[1] in ("*", "/"):
            self.take()
            rhs = self.unary()
            if tok[1] == "*":
                value = value * rhs
            else:
                if rhs.is_zero:
                    raise SpecError(f"division by zero in {self.text!r}")
                value = value / rhs
        return value

    def unary(self) -> sp.Expr:
        tok = self.peek()
        if tok is not None and tok[1] in "+-":
            self.take()
            self._enter()
            value = self.unary()
            self.depth -= 1
            return -value if tok[1] == "-" else value
        return self.power()

    def power(self) -> sp.Expr:
        base = self.atom()
        tok = self.peek()
        if tok is not None and tok[1] in ("^", "**"):
            self.take()
            self._enter()
            exponent = self.unary()
            self.depth -= 1
            exponent = self._exponent(exponent, base.is_number)
            if base.is_zero and exponent.is_negative:
                raise SpecError(f"division by zero in {self.text!r}")
            if base.is_number and not base.is_zero:
                # log10 |base^e| before computing it: 9^9^9 is refused, not evaluated
                size = abs(exponent) * abs(sp.log(abs(sp.N(base, 15)), 10))
                if size > MAX_MAGNITUDE_DIGITS:
                    raise SpecError(f"power in {_short(self.text)} is {RANGE}")
            return base ** exponent
        return base

    def _exponent(self, e: sp.Expr, numeric_base: bool) -> sp.Expr:
        """An exponent: a rational p/q with q <= MAX_ROOT (a decimal such as 0.5 is read as
        the rational it writes), |p/q| <= MAX_EXPONENT unless the base is a number (whose
        power is then sized by its logarithm)."""
        limit = MAX_MAGNITUDE_DIGITS * 40 if numeric_base else MAX_EXPONENT
        if isinstance(e, sp.Float) and abs(e) <= limit:
            e = sp.Rational(str(e))
        if not isinstance(e, sp.Rational) or e.q > MAX_ROOT or abs(e) > limit:
            raise SpecError(f"exponent in {_short(self.text)} must be an integer of at most "
                            f"{limit} or a fraction p/q with q <= {MAX_ROOT}, got "
                            f"{_short(sp.sstr(e))}")
        return e

    def _degrees(self, value: sp.Expr) -> sp.Expr:
        tok = self.peek()
        if tok is not None and tok[0] == "name" and tok[1] == "deg":
            self.take()
            return value * sp.pi / 180
        return value

    def atom(self) -> sp.Expr:
        kind, text, pos = self.take()
        if kind == "number":
            return self._degrees(_number(text))
        if text == "(":
            self._enter()
            value = self.expr()
            self.depth -= 1
            self.take(")")
            return self._degrees(value)
        if kind == "name":
            if text in FUNCTIONS:
                self.take("(")
                self._enter()
                arg = self.expr()
                self.depth -= 1
                self.take(")")
                if text == "sqrt" and arg.is_negative:
                    raise SpecError(f"square root of a negative number in {self.text!r}")
                return FUNCTIONS[text](arg)
            if text in CONSTANTS:
                return CONSTANTS[text]
            if text in self.symbols:
                return self._degrees(self.symbols[text])
            known = ", ".join(sorted(self.symbols)) or "none"
            raise SpecError(f"unknown symbol {text!r} in {self.text!r} (known: {known}, pi, deg)")
        raise SpecError(f"unexpected {text!r} at column {pos + 1} in {self.text!r}")


def parse_expression(text: str, symbols: Mapping[str, sp.Expr]) -> sp.Expr:
    """The sympy value of ``text``, built only from numbers, ``symbols`` and the whitelist."""
    if len(text) > MAX_LENGTH:
        raise SpecError(f"expression longer than {MAX_LENGTH} characters")
    value = _Parser(text, symbols).parse()
    check_bounded(value)
    return value
