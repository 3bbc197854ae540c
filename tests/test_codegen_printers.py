"""Printers and lowering: allow-list, literals, powers, float mode, shared sin/cos, CSE."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
import sympy as sp

from derive.codegen.options import Options
from derive.codegen.printers import CPrinter, PythonPrinter, double_literal, float_literal
from derive.codegen.straightline import fold_numbers, lower
from derive.codegen.unit import Array, ExprFunction
from derive.errors import CodegenError

q1, q2, q3 = sp.symbols("q1 q2 q3", real=True)


def _fn(exprs, inputs=(q1, q2, q3), name="f"):
    M = sp.Matrix(exprs)
    return ExprFunction(name, "test", (Array("q", (len(inputs),), "q", tuple(inputs)),),
                        ((Array("out", (len(M),), "out"), M),))


def test_literals_round_trip_exactly(rng):
    for x in np.concatenate([rng.normal(size=200) * 10.0 ** rng.integers(-8, 8, 200),
                             [0.1, 1 / 3, 2.0 ** -30, 1e300]]):
        assert float(double_literal(sp.Float(float(x)))) == float(x)
        text = float_literal(sp.Float(float(x))) if abs(x) < 3e38 else None
        if text is not None:
            assert text.endswith("F")
            assert np.float32(text[:-1]) == np.float32(x)
    assert double_literal(sp.Rational(1, 4)) == "0.25"
    assert double_literal(sp.Integer(2)) == "2.0"


def test_integer_powers_are_products_and_division():
    p = CPrinter()
    x = sp.Symbol("x", real=True)
    assert p.doprint(x ** 2) == "x*x"
    assert p.doprint(x ** 3) == "x*x*x"
    assert p.doprint(1 / x) == "1.0/x"
    assert p.doprint(x ** -2) == "1.0/(x*x)"
    assert p.doprint(sp.sqrt(x)) == "sqrt(x)"
    assert "pow" not in p.doprint(x ** 5 + 1 / x ** 3)


def test_float_mode_uses_float_functions_and_suffixes():
    x = sp.Symbol("x", real=True)
    text = CPrinter("float").doprint(sp.sin(x) * 0.4318 + sp.sqrt(x) + 2 * x)
    assert "sinf(" in text and "sqrtf(" in text
    numbers = re.findall(r"\d+\.\d*(?:e[-+]?\d+)?F?", text)
    assert numbers and all(n.endswith("F") for n in numbers)


def test_functions_outside_the_allow_list_fail_generation():
    for bad in (sp.exp(q1), sp.tan(q1), sp.sign(q1), sp.atan2(q1, q2), q1 ** sp.Rational(1, 3),
                sp.Piecewise((q1, q1 > 0), (q2, True))):
        with pytest.raises(CodegenError):
            lower(_fn([bad + q2]))


def test_free_symbols_must_be_inputs_or_parameters():
    a = sp.Symbol("a", real=True)
    with pytest.raises(CodegenError, match="free symbol a"):
        lower(_fn([a * q1]))
    assert lower(_fn([a * q1]), parameters=(a,)).parameters == (a,)


def _calls(program):
    return [t.expr for t in program.temps if isinstance(t.expr, (sp.sin, sp.cos))]


def test_each_angle_sin_and_cos_once_and_sums_by_identity():
    exprs = [sp.sin(q1) * sp.cos(q2 + q3), sp.cos(q2 + q3) + sp.sin(q2 + q3) * sp.sin(q2),
             sp.cos(q1) * sp.sin(q1 + q2 + q3), sp.sin(-q3)]
    prog = lower(_fn(exprs))
    calls = _calls(prog)
    assert len(calls) == len(set(calls))
    assert all(c.args[0] in (q1, q2, q3) for c in calls)      # no call on a sum
    assert prog.ops.calls["sin"] == 3 and prog.ops.calls["cos"] == 3
    call_mode = lower(_fn(exprs), options=Options(trig_sums="call"))
    assert any(len(sp.Add.make_args(c.args[0])) > 1 for c in _calls(call_mode))


def _run_program(prog, values):
    env = {"sin": math.sin, "cos": math.cos, "sqrt": math.sqrt}
    pp = PythonPrinter()
    for s, (arr, i) in prog.inputs.items():
        env[s.name] = values[i]
    for t in prog.temps:
        env[t.symbol.name] = eval(pp.doprint(t.expr), env)       # noqa: S307 (test only)
    return [eval(pp.doprint(o.expr), env) for o in prog.outputs]  # noqa: S307


@pytest.mark.parametrize("mode", ["identity", "call"])
def test_lowered_program_equals_expressions(mode, rng):
    exprs = [sp.sin(q1 + q2) ** 2 * q3 + sp.cos(q1 - q3) / (2 + sp.cos(q2)),
             sp.sqrt(1 + sp.sin(q1 + q2 + q3) ** 2) - sp.cos(q2 + q3) * sp.sin(2 * q1),
             sp.cos(q1 + sp.Rational(1, 3)) * q2 ** 3]
    prog = lower(_fn(exprs), options=Options(trig_sums=mode))
    f = sp.lambdify((q1, q2, q3), exprs)
    for _ in range(5):
        x = rng.uniform(-3, 3, 3)
        np.testing.assert_allclose(_run_program(prog, x), f(*x), rtol=1e-13, atol=1e-13)


def test_cse_shares_across_outputs():
    common = sp.sin(q1) * q2 + q3 * sp.cos(q1)
    prog = lower(_fn([common * q1, common * q2, common * q3]))
    # the shared sum is computed once: one add overall
    assert prog.ops.add == 1
    no_cse = lower(_fn([common * q1, common * q2, common * q3]), options=Options(cse=False))
    assert no_cse.ops.add == 3


def test_fold_numbers_makes_equal_copies_one_object():
    """fold_numbers hash-conses: equal subtrees that are distinct objects (sympy's cache
    does not always share them) come back as one, folded the same way, with unchanged
    subtrees kept rather than rebuilt."""
    def distinct(e):      # an equal copy of e that shares no compound node with it
        return type(e)._from_args([distinct(a) for a in e.args]) if e.args else e

    inner = sp.Add(q1 * q2, sp.pi * q3)
    copy = distinct(inner)
    assert copy == inner and copy is not inner and copy.args[0] is not inner.args[0]
    kept = q1 + q2 * q3
    memo: dict = {}
    a = fold_numbers(sp.sin(q1) * inner, memo)
    b = fold_numbers(sp.cos(q2) * copy, memo)
    folded_inner = next(x for x in a.args if isinstance(x, sp.Add))
    folded_copy = next(x for x in b.args if isinstance(x, sp.Add))
    assert folded_inner is folded_copy
    assert folded_inner == q1 * q2 + sp.Float(sp.pi.evalf(30), 30) * q3
    sp.core.cache.clear_cache()      # a rebuilt node would be a new object, not `kept`
    assert fold_numbers(kept, memo) is kept
    # the structure key tells node types apart: same arguments, another operation
    assert fold_numbers(q2 * q3 * q1, memo) == q1 * q2 * q3
    assert fold_numbers(q1 + q2 * q3 + sp.sqrt(2), memo) == q1 + q2 * q3 + sp.Float(
        sp.sqrt(2).evalf(30), 30)
    assert fold_numbers(sp.sqrt(distinct(kept)), memo).base is kept


@pytest.mark.parametrize("scalar", ["double", "float"])
def test_c_printer_prints_as_sympys_code_printer(scalar, rng):
    """CPrinter.doprint's shortcut gives sympy's CodePrinter.doprint text exactly, and
    leaves what it does not cover (number constants, assignments) to sympy."""
    from sympy.printing.codeprinter import CodePrinter
    printer = CPrinter(scalar, {q1: "q[0]"})
    exprs = [q1 * q2 - sp.Float(0.25, 30) * sp.sqrt(q3), -q1 / (q2 + 1) ** 2,
             sp.sin(q1) * sp.cos(q2) + sp.Abs(q3) - 3 * q1 ** 3, -(q1 + q2) * q3,
             sp.Float(-1.5) * q1 * q2 ** -3 + sp.Rational(1, 3)]
    for _ in range(20):
        a, b, c = (sp.Float(x, 30) for x in rng.uniform(-2, 2, 3))
        exprs.append(a * q1 * (b - q2) + c / (q3 * q1 - a))
    for e in exprs:
        assert printer.doprint(e) == CodePrinter.doprint(printer, e)
    with_pi = sp.pi * q1
    assert printer.doprint(with_pi) == CodePrinter.doprint(printer, with_pi)
    assert "M_PI" in printer.doprint(with_pi)
    assert printer.doprint(q1 + q2, assign_to="x") == "x = q[0] + q2;"
