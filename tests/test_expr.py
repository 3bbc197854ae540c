"""The whitelist expression parser keeps exact values exact and builds nothing else."""
from __future__ import annotations

import pytest
import sympy as sp

from derive.errors import SpecError
from derive.spec.expr import parse_expression

a = sp.Symbol("a", real=True)


@pytest.mark.parametrize("text,value", [
    ("pi/2", sp.pi / 2), ("-90deg", -sp.pi / 2), ("1/3", sp.Rational(1, 3)),
    ("2^3", sp.Integer(8)), ("2**-1", sp.Rational(1, 2)), ("sqrt(3)/2", sp.sqrt(3) / 2),
    ("-a*2 + 1", 1 - 2 * a), ("(a + 1)deg", (a + 1) * sp.pi / 180), ("30*deg", sp.pi / 6),
    ("cos(pi/3)", sp.Rational(1, 2)), ("a^2", a ** 2), ("--a", a), ("1e-3", sp.Float("1e-3")),
])
def test_values(text, value):
    assert parse_expression(text, {"a": a}) == value


def test_decimals_stay_decimal():
    v = parse_expression("0.4318", {})
    assert isinstance(v, sp.Float) and str(v) == "0.431800000000000"


@pytest.mark.parametrize("text", [
    "__import__('os')", "a.__class__", "lambda: 1", "[1]", "a[0]", "x", "sin", "sin(1, 2)",
    "1 +", "(1", "1)", "", "2 3", "a;b", "'a'", "os.system", "exp(1)", "1/0", "1/(a-a)",
    "(" * 100 + "1" + ")" * 100, "-" * 200 + "1",
])
def test_rejected(text):
    with pytest.raises(SpecError):
        parse_expression(text, {"a": a})
