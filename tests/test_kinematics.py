"""Every serial robot: J, frames, points, J-dot, analytical J and velocity propagation against
independent numeric references at random configurations."""
from __future__ import annotations

import functools
import numpy as np
import pytest
import reference as ref
import sympy as sp
from conftest import robot_specs

from derive.kinematics.numeric import evaluator
from derive.kinematics.serial import SerialModel, euler_rate_matrix
from derive.spec.load import load_spec

SERIAL = robot_specs("serial")
IDS = [p.stem for p in SERIAL]
CONFIGS = 4


@functools.lru_cache(maxsize=None)
def _model(path) -> SerialModel:
    """One model per spec for the whole file: its FK, J and twists are derived once (the
    tests only read them)."""
    return SerialModel(load_spec(str(path)))


def _num(model: SerialModel, M: sp.Matrix, extra: tuple = ()):
    return evaluator(M, list(model.q) + list(extra), model.spec.parameter_values())


@pytest.mark.parametrize("path", SERIAL, ids=IDS)
def test_fk_matches_plain_dh_matrices(path, rng):
    model = _model(path)
    f = _num(model, model.fk)
    for _ in range(CONFIGS):
        q = ref.random_q(model.spec, rng)
        np.testing.assert_allclose(f(*q), ref.fk(model.spec, q), atol=1e-12)


@pytest.mark.parametrize("path", SERIAL, ids=IDS)
def test_link_frames_match_plain_dh_matrices(path, rng):
    model = _model(path)
    q = ref.random_q(model.spec, rng)
    frames = ref.dh_frames(model.spec, q)
    for i, T in enumerate(model.link_poses()):
        np.testing.assert_allclose(_num(model, T)(*q), frames[i], atol=1e-12)


@pytest.mark.parametrize("path", SERIAL, ids=IDS)
def test_jacobian_matches_finite_differences(path, rng):
    model = _model(path)
    f = _num(model, model.J)
    for _ in range(CONFIGS):
        q = ref.random_q(model.spec, rng)
        J = f(*q)
        Jfd = ref.fd_jacobian(model.spec, q)
        np.testing.assert_allclose(J, Jfd, atol=1e-8, rtol=1e-7)


@pytest.mark.parametrize("path", SERIAL, ids=IDS)
def test_frames_and_points(path, rng):
    """J in frame k is blockdiag(R_k^T, R_k^T) J; J at point p is the shifted twist."""
    model = _model(path)
    q = ref.random_q(model.spec, rng)
    frames = ref.dh_frames(model.spec, q)
    J = _num(model, model.J)(*q)
    p_tool = frames[-1][:3, 3]
    targets = [("tool", frames[-1])] + [(k, frames[k]) for k in range(model.n + 1)]
    for frame, T in targets:
        R = T[:3, :3]
        Jk = _num(model, model.jacobian(frame=frame))(*q)
        np.testing.assert_allclose(Jk[:3], R.T @ J[:3], atol=1e-12)
        np.testing.assert_allclose(Jk[3:], R.T @ J[3:], atol=1e-12)
    for k in range(model.n + 1):
        Jp = _num(model, model.jacobian(point=k))(*q)
        r = p_tool - frames[k][:3, 3]          # v_p = v_tool + w x (p - p_tool)
        shifted = J[:3] - np.cross(J[3:].T, r).T
        np.testing.assert_allclose(Jp[:3], shifted, atol=1e-12)
        np.testing.assert_allclose(Jp[3:], J[3:], atol=1e-12)


@pytest.mark.parametrize("path", SERIAL, ids=IDS)
def test_velocity_propagation_equals_jacobian(path, rng):
    model = _model(path)
    v, w = model.propagate_velocities()[-1]
    R = model.fk[:3, :3]
    twist = sp.Matrix.vstack(R * sp.Matrix(v), R * sp.Matrix(w))
    f = _num(model, twist, model.qd)
    g = _num(model, model.J)
    for _ in range(CONFIGS):
        q = ref.random_q(model.spec, rng)
        qd = rng.normal(size=model.n)
        np.testing.assert_allclose(f(*q, *qd).ravel(), g(*q) @ qd, atol=1e-12)


@pytest.mark.parametrize("path", SERIAL, ids=IDS)
def test_link_velocities_equal_link_jacobians(path, rng):
    """Link frame k's (v_k, w_k) from the recursion equals the first k columns of J at that
    frame's origin, expressed in frame k (later joints do not move link k)."""
    model = _model(path)
    q = ref.random_q(model.spec, rng)
    qd = rng.normal(size=model.n)
    for k, (v, w) in enumerate(model.propagate_velocities()[:-1]):
        got = _num(model, sp.Matrix(list(v) + list(w)), model.qd)(*q, *qd).ravel()
        Jk = _num(model, model.jacobian(frame=k, point=k))(*q)
        np.testing.assert_allclose(got, Jk[:, :k] @ qd[:k], atol=1e-12)


@pytest.mark.parametrize("path", SERIAL, ids=IDS)
def test_jacobian_dot_matches_finite_differences(path, rng):
    model = _model(path)
    Jd = _num(model, model.jacobian_dot(), model.qd)
    Jdqd = _num(model, model.jacobian_dot_qdot(), model.qd)
    J = _num(model, model.J)
    h = 1e-6
    for _ in range(CONFIGS):
        q = ref.random_q(model.spec, rng)
        qd = rng.normal(size=model.n)
        fd = (J(*(q + h * qd)) - J(*(q - h * qd))) / (2 * h)
        got = Jd(*q, *qd)
        np.testing.assert_allclose(got, fd, atol=1e-7, rtol=1e-6)
        np.testing.assert_allclose(Jdqd(*q, *qd).ravel(), got @ qd, atol=1e-12)


def _zyz(R):
    beta = np.arctan2(np.hypot(R[0, 2], R[1, 2]), R[2, 2])
    return np.array([np.arctan2(R[1, 2], R[0, 2]), beta, np.arctan2(R[2, 1], -R[2, 0])])


def _rpy(R):
    return np.array([np.arctan2(R[2, 1], R[2, 2]), np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0])),
                     np.arctan2(R[1, 0], R[0, 0])])


@pytest.mark.parametrize("angles,extract", [("zyz", _zyz), ("rpy", _rpy)])
@pytest.mark.parametrize("path", SERIAL, ids=IDS)
def test_analytical_jacobian_is_derivative_of_angles(path, angles, extract, rng):
    model = _model(path)
    JA = _num(model, model.analytical_jacobian(angles))
    h = 1e-6
    checked = 0
    for _ in range(20):
        q = ref.random_q(model.spec, rng)
        phi = extract(ref.fk(model.spec, q)[:3, :3])
        near_singular = abs(np.sin(phi[1])) < 0.1 if angles == "zyz" else abs(np.cos(phi[1])) < 0.1
        if near_singular:
            continue
        fd = np.zeros((3, model.n))
        for k in range(model.n):
            dq = np.zeros(model.n)
            dq[k] = h
            d = (extract(ref.fk(model.spec, q + dq)[:3, :3])
                 - extract(ref.fk(model.spec, q - dq)[:3, :3]))
            fd[:, k] = (d + np.pi) % (2 * np.pi) - np.pi
        fd /= 2 * h
        got = JA(*q)
        np.testing.assert_allclose(got[3:], fd, atol=1e-6, rtol=1e-6)
        np.testing.assert_allclose(got[:3], ref.fd_jacobian(model.spec, q)[:3], atol=1e-7)
        checked += 1
        if checked == CONFIGS:
            break
    # planar arms have rank-2 orientation: ZYZ beta is always 0 there, so nothing to check
    assert checked > 0 or angles == "zyz"


@pytest.mark.parametrize("angles", ["zyz", "rpy"])
def test_euler_rate_map_inverse_is_an_inverse(angles, rng):
    from derive.kinematics.serial import euler_rate_map_inverse
    a, b, c = sp.symbols("a b c", real=True)
    R = {"zyz": sp.rot_axis3(-a) * sp.rot_axis2(-b) * sp.rot_axis3(-c),
         "rpy": sp.rot_axis3(-c) * sp.rot_axis2(-b) * sp.rot_axis1(-a)}[angles]
    prod = euler_rate_map_inverse(R, angles) * euler_rate_matrix(angles, (a, b, c))
    f = sp.lambdify((a, b, c), prod)
    for _ in range(5):
        x = rng.uniform(0.2, 1.3, size=3)
        np.testing.assert_allclose(np.array(f(*x), dtype=float), np.eye(3), atol=1e-12)


def test_derivative_and_matmul_build_what_sympy_builds():
    """serial.derivative and serial.matmul (J-dot, chain forms) give sympy's diff and matrix
    product expression for expression (srepr), not only equal values: generated/ depends on
    their exact shape."""
    from derive.kinematics.serial import derivative, matmul, vcross
    for name in ("puma560", "stanford", "iiwa14"):
        model = _model(f"robots/{name}.yaml")
        J = model.J
        for e in list(J)[::3]:
            for x in model.q[:4]:
                assert sp.srepr(derivative(e, x)) == sp.srepr(sp.diff(e, x))
        R = model.fk[:3, :3]
        assert sp.srepr(matmul(R, J[:3, :])) == sp.srepr(R * J[:3, :])
        assert sp.srepr(matmul(J[:, :3].T, J[:, :3])) == sp.srepr(J[:, :3].T * J[:, :3])
        a, b = R[:, 2], J[:3, 1]
        assert sp.srepr(vcross(a, b)) == sp.srepr(a.cross(b))
    x, y = sp.symbols("x y")
    assert derivative(sp.Float(0.0) * x + 2, x) == 0
    with pytest.raises(sp.ShapeError):
        matmul(sp.ones(2, 3), sp.ones(2, 3))


def test_rotate_is_memoised_and_equals_its_computation():
    """chain.rotate keeps its results (the singularity analysis and the emitted functions
    rotate the same vectors by the same angles many times): a repeated call is a hit and
    gives what the function computes."""
    from derive.kinematics.chain import rotate
    q1, q2, a = sp.symbols("q1 q2 a", real=True)
    v = (a * sp.cos(q2), sp.Integer(0), a * sp.sin(q2) + sp.Float("0.4318"))
    for axis in ("x", "y", "z"):
        first = rotate(axis, q1 + q2, v)
        hits = rotate.cache_info().hits
        assert rotate(axis, q1 + q2, v) is first
        assert rotate.cache_info().hits == hits + 1
        assert first == rotate.__wrapped__(axis, q1 + q2, v)
    # a numeric angle goes through Float sines and the roundoff filter, memoised alike
    assert rotate("x", sp.Integer(-1), v) == rotate.__wrapped__("x", sp.Integer(-1), v)


def test_derivative_leaves_out_products_with_a_zero_factor():
    """The Leibniz terms whose differentiated factor is zero are skipped (never multiplied
    by 0): the result is still sympy's, and a product whose factors are all constant in x
    has derivative 0."""
    from derive.kinematics.serial import derivative
    q1, q2, a = sp.symbols("q1 q2 a", real=True)
    e = a * sp.cos(q1) * sp.sin(q1 + q2) * (q2 + 2) + sp.sin(q2) * a
    for x in (q1, q2, a):
        assert sp.srepr(derivative(e, x)) == sp.srepr(sp.diff(e, x))
    assert derivative(a * sp.cos(q2), q1) is sp.S.Zero
    # the recursion itself finds what does not depend on x (no free-symbol walk per node)
    f = sp.sqrt(a) * sp.sin(q2) + sp.pi * q1 ** 2 + sp.exp(q2)
    for x in (q1, q2, a):
        assert sp.srepr(derivative(f, x)) == sp.srepr(sp.diff(f, x))


@pytest.mark.parametrize("path", SERIAL, ids=IDS)
def test_singular_everywhere_is_the_expansion_test(path):
    """The analytical-Jacobian provider's "singular at every configuration" (a numeric
    probe first, the expansion only where the probe is near zero) answers as
    ``expand(guard^2) == 0`` does."""
    from derive.codegen.providers.serial_kinematics import singular_everywhere
    from derive.kinematics.serial import guard_squared
    model = _model(path)
    for angles in ("zyz", "rpy"):
        want = sp.expand(guard_squared(model.fk[:3, :3], angles)) == 0
        assert singular_everywhere(model, angles) == want
    assert any(singular_everywhere(_model(p), "zyz") for p in SERIAL)   # a planar arm


def test_power_and_root_build_what_sympy_builds():
    """chain.power and chain.root (squares and square roots of long sums without sympy's
    infinity query) give sympy's expression, for sums, products and numbers alike."""
    from derive.kinematics.chain import power, root
    from derive.simplify.trig import _power
    model = _model("robots/puma560.yaml")
    R = model.fk[:3, :3]
    q1, a = sp.symbols("q1 a", real=True)
    for e in (R[0, 2], R[1, 0], R[0, 2] ** 2 + R[1, 2] ** 2, a * sp.cos(q1), sp.sqrt(2) + 1,
              sp.Integer(3), sp.cos(q1) + sp.Float("0.5")):
        for k in (2, 3):
            assert sp.srepr(power(e, k)) == sp.srepr(e ** k) == sp.srepr(_power(e, k))
        assert sp.srepr(root(e)) == sp.srepr(sp.sqrt(e))


def test_frames_and_origins_do_not_depend_on_the_order_asked():
    """The carried term lists and origins are kept at every position passed (continued from
    the nearest one reached): asking for the frames in any order gives the same Jacobians
    and origins, expression for expression."""
    spec = load_spec("robots/stanford.yaml")
    up, down = SerialModel(spec), SerialModel(spec)
    frames = [*range(spec.n + 1), "tool"]
    points = ["tool", *range(spec.n, -1, -1)]
    got_up = {(f, p): up.jacobian(f, p) for f in frames for p in points}
    got_down = {(f, p): down.jacobian(f, p) for f in reversed(frames) for p in reversed(points)}
    for key, J in got_up.items():
        assert sp.srepr(J) == sp.srepr(got_down[key]), key
    fresh = SerialModel(spec)
    n = len(up.motions)
    for of in range(n + 1):
        for rel in range(n + 1):
            assert sp.srepr(up.origin(of, rel)) == sp.srepr(fresh.origin(of, rel)) == \
                sp.srepr(SerialModel(spec).origin(of, rel)), (of, rel)


def test_plus_and_minus_skip_only_exact_zeros():
    from derive.kinematics.chain import _minus, _plus
    q1, a = sp.symbols("q1 a", real=True)
    e = a * sp.cos(q1) + sp.Float("0.4318") * sp.sin(q1)
    for x, y in ((sp.S.Zero, e), (e, sp.S.Zero), (e, a * sp.sin(q1)), (sp.Float(0.0), e),
                 (sp.S.Zero, sp.S.Zero), (sp.S.Zero, 0), (0, sp.S.Zero), (0, e)):
        assert sp.srepr(_plus(x, y)) == sp.srepr(x + y)
        assert sp.srepr(_minus(x, y)) == sp.srepr(x - y)


def test_from_columns_is_the_matrix_of_those_columns():
    from derive.kinematics.serial import from_columns
    a, b = sp.symbols("a b", real=True)
    cols = [[a, 0, 1], [sp.sin(b), a * b, 2], [0, 0, b]]
    M = from_columns(cols)
    assert M.shape == (3, 3) and M == sp.Matrix(3, 3, lambda r, c: cols[c][r])
    assert from_columns([[a], [b]]) == sp.Matrix([[a, b]])
    assert from_columns([[a, b]]) == sp.Matrix([[a], [b]])
