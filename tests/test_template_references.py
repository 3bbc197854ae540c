"""The mpmath references of the template algorithms (derive.codegen.template_references):
the same results as the algorithms' definitions to working precision, the same decisions as
the emitted code's tests, and no reference where a decision sits at its threshold."""
from __future__ import annotations

import mpmath
import pytest
from mpmath import mp

from derive.codegen import reference, status
from derive.codegen import template_references as tr
from derive.codegen.unit import Array, TemplateFunction, Unit

TOL = {"double": 1e-14, "float": 6e-6}


def mpf_rows(rows):
    return [[mp.mpf(x) for x in r] for r in rows]


def close(a, b, tol=1e-25):
    return all(abs(x - y) <= tol * (1 + abs(y)) for x, y in zip(a, b))


def test_qr_solve_is_the_least_norm_solution():
    with mp.workdps(tr.DPS):
        A = mpf_rows([[0.3, -1.2], [2.0, 0.7], [-0.4, 0.1], [1.1, 1.9]])    # A^T w = v
        v = [mp.mpf(0.5), mp.mpf(-2.25)]
        w = tr.QR.of(A).solve(v)
        # least norm: w = A (A^T A)^-1 v
        M = mpmath.matrix(A)
        expected = M * mpmath.lu_solve(M.T * M, mpmath.matrix(v))
        assert close(w, [expected[i] for i in range(4)])
        assert not tr.QR.of(A).singular(TOL)


def test_qr_pivots_like_the_c_code_and_reveals_rank():
    with mp.workdps(tr.DPS):
        F = tr.QR.of(mpf_rows([[1, 3, 3], [0, 4, 4], [0, 0, 0]]))
        assert F.perm[0] == 1                  # the first of two equal column norms
        assert F.ratio() == 0 and F.singular(TOL)
        with pytest.raises(tr.NoReference):    # between the double and float tolerances
            tr.QR.of(mpf_rows([[1, 0], [0, 1e-9]])).singular(TOL)


def test_kstar_qr_solves_kstar_and_tests_its_rank_like_the_c_code():
    """closed chains factor K*^T: solve(b) is K*^-1 b and the rank test is the serial one."""
    with mp.workdps(tr.DPS):
        A = mpf_rows([[1, 2, 0], [2, 1, 1], [0, 1, 3]])
        F = tr.kstar_qr(A)
        assert F.perm[0] == 2                  # row 2 of K* (column 2 of K*^T) is longest
        b = [mp.mpf(1), mp.mpf(-1), mp.mpf(2)]
        assert close(tr.matvec(A, F.solve(b)), b)
        assert not F.singular(TOL)
        assert tr.kstar_qr(mpf_rows([[1, 2], [2, 4]])).singular(TOL)
        # LU pivots 1e-8 and 1e-8 (a 1e-12 pivot test passes it), sigma_min / sigma_max 1e-16
        assert tr.kstar_qr(mpf_rows([[1e-8, 1], [0, 1e-8]])).singular(TOL)


def test_decide_refuses_the_band_between_the_thresholds():
    assert tr.decide(mp.mpf(1e-16), TOL, "x")
    assert not tr.decide(mp.mpf(1e-3), TOL, "x")
    for x in (2e-15, 1e-10, 5e-5):
        with pytest.raises(tr.NoReference):
            tr.decide(mp.mpf(x), TOL, "x")


NEWTON = {"newton_tol": 1e-12, "step_tol": 8 * 2.0 ** -52,
          "tol": {"double": 8 * 2.0 ** -52, "float": 8 * 2.0 ** -23}}


def _sqrt2(ctx, guess):
    with mp.workdps(tr.DPS):
        return tr.newton(ctx, lambda p: [p[0] ** 2 - 2], lambda p: [[2 * p[0]]],
                         [mp.mpf(guess)])


def test_newton_reaches_the_root_to_working_precision():
    phi, name = _sqrt2({**NEWTON, "max_iter": 50}, 1.5)
    assert name == "OK"
    with mp.workdps(tr.DPS):
        assert abs(phi[0] - mp.sqrt(2)) < mp.mpf(10) ** -25


def test_newton_fails_only_where_the_failure_is_clear():
    # two steps from 1000 stay far from any root: NOT_CONVERGED, phi the guess
    assert _sqrt2({**NEWTON, "max_iter": 2}, 1000.0) == ([mp.mpf(1000)], "NOT_CONVERGED")
    # three steps from 1.5 end at max |eta| = 4.5e-12, just short of tol: no reference
    with pytest.raises(tr.NoReference):
        _sqrt2({**NEWTON, "max_iter": 3}, 1.5)
    # a singular K* at the guess
    with mp.workdps(tr.DPS):
        assert tr.newton({**NEWTON, "max_iter": 50}, lambda p: [p[0] ** 2 + 1],
                         lambda p: [[2 * p[0]]], [mp.mpf(0)]) == ([0], "SINGULAR")


def _fn(macro, context, inputs=(), outputs=()):
    return TemplateFunction("f", "", macro, inputs=inputs, outputs=outputs, context=context)


def test_ellipsoid_axes_and_signs_and_no_reference_at_equal_axes():
    f = _fn("velocity_ellipsoid", {"jacobian": "J", "rows": [0, 1], "n": 2})

    def call(J):
        return lambda name, x: [[mp.mpf(v) for v in J]]
    with mp.workdps(tr.DPS):
        axes, directions = tr.velocity_ellipsoid(f, call([0, -1, 2, 0]), {})
        assert axes == [2, 1]
        assert directions == [0, 1, 1, 0]      # u_1 = e_y, u_2 = e_x (largest entry +)
        with pytest.raises(tr.NoReference):
            tr.velocity_ellipsoid(f, call([1, 0, 0, 1]), {})


def test_dls_rates_match_the_damped_formula_and_singular_at_zero_damping():
    J = [[1, 2, 0], [0, 1, 1]]                 # task rows 0, 1 of a 2x3 Jacobian
    f = _fn("ik_rates", {"jacobian": "J", "rows": [0, 1], "M": 2, "kind": "dls",
                         "tol": TOL})

    def call(name, x):
        return [[mp.mpf(v) for r in J for v in r]]
    with mp.workdps(tr.DPS):
        twist = [mp.mpf(v) for v in (0.3, -0.7, 0, 0, 0, 0)]
        lam = mp.mpf(0.25)
        x = {"q": [mp.mpf(0)] * 3, "twist": twist, "lambda": [lam]}
        qdot, st = tr.ik_rates(f, call, x)
        Jm = mpmath.matrix(J)
        expected = Jm.T * mpmath.lu_solve(Jm * Jm.T + lam ** 2 * mpmath.eye(2),
                                          mpmath.matrix(twist[:2]))
        assert st == [status.OK] and close(qdot, [expected[i] for i in range(3)])
        J[1] = [2, 4, 0]                       # rank 1
        assert tr.ik_rates(f, call, {**x, "lambda": [mp.mpf(0)]})[1] == [status.SINGULAR]


def test_a_macro_without_a_reference_is_an_error_naming_it():
    fn = _fn("no_such_macro", {}, (Array("q", (1,), "q"),), (Array("y", (1,), "y"),))
    unit = Unit("u", "u.yaml", "serial", [], {"N": 1}, {}, functions=[fn])
    with pytest.raises(ValueError, match="no_such_macro"):
        reference.reference_cases(unit)


def test_qr_is_memoised_per_matrix_and_precision():
    """QR.of keeps its factorizations (the references of one configuration factor the same
    J_t^T many times): the same values at the same precision give the same object, with the
    factors QR._of computes; another precision or another matrix is factored again."""
    A = [[0.3, -1.2], [2.0, 0.7], [-0.4, 0.1]]
    with mp.workdps(tr.DPS):
        F = tr.QR.of(mpf_rows(A))
        assert tr.QR.of(mpf_rows(A)) is F
        G = tr.QR._of(mpf_rows(A))
        assert (F.r, F.beta, F.perm, F.a) == (G.r, G.beta, G.perm, G.a)
        assert tr.QR.of(mpf_rows([[0.3, -1.2], [2.0, 0.7], [-0.4, 0.2]])) is not F
    with mp.workdps(2 * tr.DPS):
        H = tr.QR.of(mpf_rows(A))
        assert H is not F and H.r[0] == tr.QR._of(mpf_rows(A)).r[0]


def test_references_substitute_parameters_only_where_they_occur():
    """Expressions without parameters are compiled as they are; with parameters (a
    runtime-parameter unit) the defaults are substituted; a symbol that is neither an
    argument nor a parameter is still refused."""
    import sympy as sp
    q, d, e = sp.symbols("q d e", real=True)
    values = {d: sp.Float(0.5)}
    from derive.kinematics.numeric import Program, Reuse
    program = Program([], [q])
    with mp.workdps(tr.DPS):
        for expr, want in ((sp.sin(q) * d + 1, mp.sin(1) / 2 + 1), (sp.sin(q) + 1,
                                                                     mp.sin(1) + 1)):
            slots = reference._add(program, [expr], values)
            got = Reuse(program).run(slots, {0: mp.mpf(1)})[0]
            assert abs(got - want) < mp.mpf(10) ** -25
    with pytest.raises(ValueError, match="not an argument"):
        reference._add(program, [sp.sin(q) * e], values)
