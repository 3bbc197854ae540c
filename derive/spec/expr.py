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
"""
from __future__ import annotations

import re
from collections.abc import Callable, Mapping

import sympy as sp

from derive.errors import SpecError

MAX_LENGTH = 2000
MAX_DEPTH = 60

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
    (?P<ws>\s+)
  | (?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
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


def _number(text: str) -> sp.Expr:
    if re.fullmatch(r"\d+", text):
        return sp.Integer(text)
    value = sp.Float(text)
    if not value.is_finite:
        raise SpecError(f"number {text!r} is not finite")
    return value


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
                if rhs == 0:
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
            if base == 0 and exponent.is_negative:
                raise SpecError(f"division by zero in {self.text!r}")
            return base ** exponent
        return base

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
    return _Parser(text, symbols).parse()
