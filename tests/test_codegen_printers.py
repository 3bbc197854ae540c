"""Printers and lowering: allow-list, literals, powers, float mode, shared sin/cos, CSE."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
import sympy as sp

from derive.codegen.options import Options
from derive.codegen.printers import CPrinter, PythonPrinter, double_literal, float_literal
from derive.codegen.straightline import fold_numbers, lower, replaced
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
        # a float as it is, as the templates pass their numbers
        assert double_literal(float(x)) == double_literal(sp.Float(float(x)))
        if text is not None:
            assert float_literal(float(x)) == text
    assert double_literal(sp.Rational(1, 4)) == "0.25"
    assert double_literal(3) == double_literal(sp.Float(3)) == "3.0"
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


def _random_trig_expr(rng, atoms, symbols, depth=3):
    """A sum or product of random terms over sines, cosines, symbols and numbers."""
    if depth == 0 or rng.random() < 0.2:
        pick = rng.integers(4)
        if pick == 0:
            return sp.Float(float(rng.uniform(-2, 2)), 30)
        if pick == 1:
            return sp.Rational(int(rng.integers(-5, 6)), int(rng.integers(1, 4)))
        pool = atoms if pick == 2 else symbols
        return pool[int(rng.integers(len(pool)))]
    kids = [_random_trig_expr(rng, atoms, symbols, depth - 1)
            for _ in range(int(rng.integers(2, 4)))]
    pick = rng.integers(4)
    if pick == 0:
        return sp.Add(*kids)
    if pick == 1:
        return sp.Mul(*kids)
    if pick == 2:
        return sp.Pow(kids[0], int(rng.integers(-2, 4)))
    return sp.sqrt(kids[0] ** 2 + 1)


def _same_tree(a, b):
    return a == b and sp.srepr(a) == sp.srepr(b)


def test_replaced_is_xreplace(rng):
    """straightline.replaced gives exactly what xreplace gives (the same tree, argument order
    included), where it puts renamed sums and products together itself and where it must
    leave them to sympy: atoms renamed alike or to a symbol already there (terms and factors
    then merge), a number times a sum, two numbers, like terms and repeated bases that
    sympy's constructors never leave but unevaluated nodes can hold."""
    x, y = sp.symbols("x y", real=True)
    s1, c1, s12, c2 = sp.symbols("s1 c1 s12 c2", real=True)
    atoms = [sp.sin(q1), sp.cos(q1), sp.sin(q1 + q2), sp.cos(q2)]
    fresh = dict(zip(atoms, [s1, c1, s12, c2]))
    exprs = [_random_trig_expr(rng, atoms, [x, y, q3]) for _ in range(300)]
    unevaluated = [sp.Mul(2, x + sp.sin(q1), evaluate=False),
                   sp.Mul(sp.Float(0.5, 30), x + sp.cos(q1), evaluate=False),
                   sp.Add(sp.sin(q1) * x, 2 * x * sp.sin(q1), evaluate=False),
                   sp.Add(x, sp.sin(q1), 2, 3, evaluate=False),
                   sp.Mul(sp.sin(q1), sp.sin(q1) ** 2, x, evaluate=False),
                   sp.Mul(sp.sqrt(2), sp.sqrt(3), sp.cos(q1), evaluate=False),
                   sp.Mul(1, x, sp.cos(q1), evaluate=False),
                   sp.Add(0, x, sp.cos(q2), evaluate=False),
                   sp.Pow(2 + 4 * sp.sin(q1), 2, evaluate=False) * x,
                   sp.Add(sp.Mul(0, x, evaluate=False), sp.sin(q1), evaluate=False),
                   sp.Add(sp.Pow(2, -1, evaluate=False), sp.sin(q1), evaluate=False),
                   sp.Mul(sp.exp(x), sp.exp(sp.sin(q1)), evaluate=False)]
    merging = {**fresh, sp.cos(q1): s1, sp.cos(q2): x}
    for mapping in (fresh, merging, {**fresh, sp.sin(q1): -s1, sp.cos(q2): sp.Float(0.5)}):
        got = replaced(exprs + unevaluated, mapping)
        for e, g in zip(exprs + unevaluated, got):
            assert _same_tree(g, e.xreplace(mapping)), e
    # an unchanged subtree comes back as the object passed in, not an equal copy
    kept = x * y + q3
    assert replaced([kept, kept * sp.sin(q1)], fresh)[0] is kept


def _printer_corpus(rng):
    x, y = sp.symbols("x y", real=True)
    atoms = [sp.sin(q1), sp.cos(q2), sp.Abs(q3), sp.sqrt(x)]
    exprs = [_random_trig_expr(rng, atoms, [x, y, q1, q2]) for _ in range(400)]
    exprs += [-x, -2 * x, sp.Float(-1.0, 30) * x, -x * (x + y), -(x + y) * y ** 2,
              -x / y, -2 * x / (y + 1), sp.Rational(-2, 3) * x * y, sp.Rational(3, 2) * x,
              x * y ** -2, -sp.sqrt(x) * y, (x + y) ** 2 * -3, 2 * sp.sin(x) / sp.cos(y),
              sp.Mul(2, x + y, evaluate=False), sp.Mul(-1, x + y, evaluate=False),
              sp.Mul(1, x, y, evaluate=False), sp.Mul(x, 3, evaluate=False),
              sp.Mul(x, sp.Pow(2, 3, evaluate=False), evaluate=False), x * sp.pi,
              sp.Mul(-1, x * y, evaluate=False), sp.Mul(-1, sp.Rational(2, 3), evaluate=False),
              sp.Add(x, y + q1, evaluate=False), sp.Mul(-2, x + y, evaluate=False),
              2 / sp.pi, sp.pi / 2, sp.oo * x, -x * sp.zoo, x - y, -x - y, x * y - 2]
    return exprs


@pytest.mark.parametrize("scalar", ["double", "float"])
def test_printers_print_sums_and_products_as_sympy(scalar, rng):
    """The printers' own parenthesize, _print_Add and _print_Mul (sympy's, with a cheaper
    precedence and sign) give the text of sympy's methods on every shape: negative and
    rational coefficients, divisions, powers, unevaluated products and infinities (those
    go to sympy)."""
    from sympy.printing.c import C99CodePrinter
    from sympy.printing.str import StrPrinter

    class SympysC(CPrinter):
        parenthesize = StrPrinter.parenthesize
        _print_Add = StrPrinter._print_Add
        _print_Mul = C99CodePrinter._print_Mul

    class SympysPython(PythonPrinter):
        parenthesize = StrPrinter.parenthesize
        _print_Add = StrPrinter._print_Add
        _print_Mul = StrPrinter._print_Mul

    pairs = [(CPrinter(scalar, {q1: "q[0]"}), SympysC(scalar, {q1: "q[0]"})),
             (PythonPrinter({q2: "p_q2"}), SympysPython({q2: "p_q2"}))]
    for e in _printer_corpus(rng):
        for ours, theirs in pairs:
            try:
                want = theirs.doprint(e)
            except Exception as exc:        # outside the allow-list, or no C for zoo
                with pytest.raises(type(exc)):
                    ours.doprint(e)
                continue
            assert ours.doprint(e) == want, e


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
