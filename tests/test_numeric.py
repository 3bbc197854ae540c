"""The compiled evaluator (derive/kinematics/numeric.py) against sympy's own evaluation."""
from __future__ import annotations

import mpmath
import numpy as np
import pytest
import sympy as sp

from derive.kinematics.numeric import Program, evaluator

x, y, z = sp.symbols("x y z", real=True)

EXPRESSIONS = [
    x * sp.sin(y) + sp.cos(x + y) ** 2 - 3 * z,
    sp.sqrt(x ** 2 + y ** 2 + 1) / (z ** 2 + 2),
    1 / sp.sqrt(x ** 2 + 1) + sp.Rational(2, 3) * x ** -2,
    sp.atan2(y, x) + sp.Abs(z) * sp.pi,
    sp.exp(x) * sp.log(y ** 2 + 1) + sp.tan(z / 3),
    (x ** 2 + 1) ** sp.Rational(3, 2) + sp.asin(y / 2) - sp.acos(z / 3) + sp.atan(x),
    sp.Max(x, y) + sp.Min(y, z),            # no table entry: lambdify of the subtree
    sp.Float("0.4318") * sp.sin(x) * sp.cos(y) * sp.sin(x),
]


@pytest.mark.parametrize("k", range(len(EXPRESSIONS)))
def test_program_equals_sympy_evaluation(k, rng):
    e = EXPRESSIONS[k]
    program = Program([e], [x, y, z])
    for _ in range(5):
        vals = rng.uniform(0.2, 1.5, 3)
        want = float(e.evalf(30, subs=dict(zip((x, y, z), vals))))
        got = program.run([np.float64(v) for v in vals])[0]
        assert abs(got - want) <= 1e-14 * max(1.0, abs(want)), (e, vals, got, want)
        with mpmath.workdps(40):
            got_mp = program.run([mpmath.mpf(float(v)) for v in vals], precision="mpmath")[0]
            want_mp = sp.N(e.subs(dict(zip((x, y, z), [sp.Float(float(v), 40)
                                                        for v in vals]))), 40)
            assert abs(got_mp - mpmath.mpf(str(want_mp))) < mpmath.mpf(10) ** -35


def test_shared_subtrees_are_computed_once():
    s = sp.sin(x + y)
    program = Program([s * z, s + z, s ** 2], [x, y, z])
    sins = [instr for instr in program.code if len(instr) == 3 and instr[1] is sp.sin]
    assert len(sins) == 1


def test_deep_expressions_do_not_recurse():
    e = x
    for k in range(5000):
        e = sp.Add(sp.Mul(e, y, evaluate=False), k, evaluate=False)
    got = Program([e], [x, y]).run([np.float64(0.5), np.float64(0.5)])[0]
    want = 0.5
    for k in range(5000):
        want = want * 0.5 + k
    assert got == pytest.approx(want, rel=1e-12)


def test_a_symbol_that_is_not_an_argument_is_refused():
    with pytest.raises(ValueError, match="not an argument"):
        Program([x + y], [x])


def test_evaluator_broadcasts_and_keeps_the_matrix_shape(rng):
    M = sp.Matrix([[sp.sin(x), y], [x * y, sp.Integer(2)]])
    f = evaluator(M, [x, y])
    xs, ys = rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)
    out = f(xs, ys)
    assert out.shape == (2, 2, 7)
    np.testing.assert_allclose(out[0, 0], np.sin(xs), rtol=0, atol=0)
    np.testing.assert_array_equal(out[1, 1], np.full(7, 2.0))
    # complex arguments (the complex-step checks) stay complex
    h = 1e-30
    d = f(np.array(0.3 + 1j * h), np.array(0.2))[0, 0].imag / h
    assert d == pytest.approx(np.cos(0.3), rel=1e-15)


def test_mpmath_constants_follow_the_working_precision():
    """The mpmath constants of a program are evaluated once per precision: a run at a higher
    precision gets pi to that precision, not the digits cached at a lower one."""
    program = Program([sp.pi * x + sp.Rational(1, 3)], [x])
    with mpmath.workdps(20):
        low = program.run([mpmath.mpf(1)], precision="mpmath")[0]
        assert program.run([mpmath.mpf(1)], precision="mpmath")[0] == low
    with mpmath.workdps(60):
        high = program.run([mpmath.mpf(1)], precision="mpmath")[0]
        assert abs(high - (mpmath.pi + mpmath.mpf(1) / 3)) < mpmath.mpf(10) ** -55
        assert abs(high - low) > mpmath.mpf(10) ** -30


def test_reuse_gives_program_run_values_and_keeps_what_did_not_change():
    """Reuse runs parts of one program: the same mpf values as Program.run, and a value is
    recomputed only when an argument it depends on (or the precision) changed."""
    from derive.kinematics.numeric import Reuse
    a = sp.sin(x) * sp.cos(y) + sp.pi * x            # in x, y
    b = a * z + sp.sqrt(z ** 2 + 1)                  # shares a, also in z
    program = Program([], [x, y, z])
    sa, sb = program.add([a]), program.add([b])
    reuse = Reuse(program)
    with mpmath.workdps(30):
        v = {0: mpmath.mpf("0.3"), 1: mpmath.mpf("-1.1"), 2: mpmath.mpf("0.7")}
        assert reuse.run(sa, v) == Program([a], [x, y, z]).run(list(v.values()),
                                                              precision="mpmath")
        kept = list(reuse.reg)
        got = reuse.run(sb, {**v, 2: mpmath.mpf("0.9")})
        assert got == Program([b], [x, y, z]).run([v[0], v[1], mpmath.mpf("0.9")],
                                                 precision="mpmath")
        # a's subtree (x, y only) was kept, not recomputed
        assert all(reuse.reg[i] is kept[i] for i in range(len(kept))
                   if kept[i] is not None and not reuse.masks[i] & 0b100)
        x4 = mpmath.mpf("0.4")
        got = reuse.run(sa, {0: x4, 1: v[1]})
        assert got == Program([a], [x, y]).run([x4, v[1]], precision="mpmath")
    with mpmath.workdps(60):             # the same arguments, another precision
        high = reuse.run(sa, {0: x4, 1: v[1]})[0]
        assert abs(high - got[0]) > mpmath.mpf(10) ** -40     # recomputed at 60 digits
        assert high == Program([a], [x, y]).run([x4, v[1]], precision="mpmath")[0]
