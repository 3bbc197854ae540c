"""Determinants and singularity conditions against independent numbers (tests/reference.py:
plain DH matrices and finite differences), the seeds' closed forms, and the command line."""
from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
from itertools import combinations

import numpy as np
import pytest
import reference as ref
import sympy as sp
from conftest import ROOT, robot_specs
from label_geometry import check_conditions

from derive.analysis.singularities.conditions import explain, zero_set
from derive.analysis.singularities.determinant import analyse
from derive.kinematics.numeric import evaluator
from derive.kinematics.serial import ROWS, SerialModel
from derive.simplify.trig import TrigRing, flint_factor_list
from derive.spec.load import load_spec

SERIAL = robot_specs("serial")
IDS = [p.stem for p in SERIAL]
SQUARE = [p for p in SERIAL if p.stem != "iiwa14"]


@functools.lru_cache(maxsize=None)
def result(stem: str, numeric: bool = False, rows: tuple[str, ...] | None = None):
    model = SerialModel(load_spec(str(ROOT / "robots" / f"{stem}.yaml")),
                        numeric_geometry=numeric)
    return analyse(model, rows)


def values(model: SerialModel) -> dict:
    return {s: sp.Float(v) for s, v in model.spec.parameter_values().items()}


def numeric(model: SerialModel, expr: sp.Expr):
    # the compiled evaluator (derive/kinematics/numeric.py, checked against sympy in
    # test_numeric), not lambdify, which prints every expression first
    f = evaluator(sp.Matrix([sp.sympify(expr)]), model.q, values(model))
    return lambda q: float(f(*q)[0, 0])


def reference_rows(model: SerialModel, rows, q) -> np.ndarray:
    return ref.fd_jacobian(model.spec, q)[[ROWS.index(r) for r in rows]]


def _scale(J: np.ndarray) -> float:
    """|det J| never exceeds this (the largest singular value to the power of the size)."""
    return float(np.linalg.norm(J, 2) ** J.shape[1])


# -- the ring ---------------------------------------------------------------------------------
def test_ring_factors_modulo_the_circle_identity(rng):
    """Factors that only exist modulo s^2 + c^2 = 1 are found, and the product of what
    factor() returns equals the input at random angles."""
    q = sp.symbols("q1:4", real=True)
    a, b = sp.symbols("a b", real=True)
    R = TrigRing(q, [True] * 3, [a, b])
    s, c = R.s, R.c
    cases = [
        # s3 (a c2 + b c23) with s3^2 written as 1 - c3^2: no polynomial factor s3 left
        (c[1] * s[2] * a + b * c[1] * c[2] * s[2] + b * s[1] * c[2] ** 2 - b * s[1], 2),
        (1 - c[0] ** 2, 1),                    # = s1^2
        (3 * c[0] + 4 * s[0], 1),              # irreducible, though it splits in half angles
        (s[0] ** 2 + c[0] ** 2, 0),            # = 1
    ]
    for expr, count in cases:
        P = R.poly(expr)
        k, parts = R.factor(P)
        assert len(parts) == count, (expr, parts)
        f = sp.lambdify(q + (a, b), R.to_expr(P))
        g = sp.lambdify(q + (a, b), k * sp.Mul(*[R.to_expr(F) ** m for F, m in parts]))
        for _ in range(5):
            x = rng.uniform(-3, 3, size=5)
            assert f(*x) == pytest.approx(g(*x), rel=1e-12, abs=1e-12)
    k, parts = R.factor(R.poly(1 - c[0] ** 2))
    assert parts[0][1] == 2 and str(R.contracted(parts[0][0])) == "sin(q1)"
    assert R.factor(R.poly(s[0] ** 2 + c[0] ** 2 - 1))[0] == 0


def test_flint_factoring_is_sympys_factor_list(rng):
    """derive.simplify.trig.flint_factor_list gives what sympy's factor_list gives (content, each
    factor primitive with a positive leading coefficient, the same order), on products with
    rational content, repeated factors and negative leading coefficients."""
    x, y, z = sp.symbols("x y z")
    cases = [sp.Rational(-2, 3) * (x - 1) ** 2 * (2 * x + 3 * y) * (y * z - x) ** 3,
             6 * x ** 2 - 6, -x * y * z, sp.Rational(5, 7), (x ** 2 + y ** 2 + z ** 2) * (x - z)]
    for _ in range(3):
        a, b = (sum(int(rng.integers(-4, 5)) * m for m in (x, y, z, x * y, 1)) for _ in "ab")
        cases.append(sp.expand(a * b ** 2 * (a + 1)))
    for expr in cases:
        P = sp.Poly(expr, x, y, z, domain=sp.QQ)
        assert flint_factor_list(P) == P.factor_list(), expr
    assert flint_factor_list(sp.Poly(0, x, y, domain=sp.QQ)) == (0, [])


def test_derive_keeps_sympys_ground_types():
    """python-flint is installed, but sympy keeps the ground types it had without it."""
    out = subprocess.run([sys.executable, "-c", "import derive, sympy; "
                          "print(sympy.external.gmpy.GROUND_TYPES)"], capture_output=True,
                         text=True, env={k: v for k, v in os.environ.items()
                                         if k != "SYMPY_GROUND_TYPES"}, check=True)
    assert out.stdout.strip() in ("python", "gmpy")


def test_contraction_writes_angle_sums():
    q = sp.symbols("q1:4", real=True)
    R = TrigRing(q, [True] * 3)
    expr = sp.cos(q[0] + q[1] + q[2]) + 2 * sp.sin(q[1] + q[2])
    assert R.contracted(R.poly(expr)) == expr


# -- determinants against independent numbers ----------------------------------------------------
@pytest.mark.parametrize("path", SQUARE, ids=[p.stem for p in SQUARE])
def test_det_equals_det_of_reference_jacobian(path, rng):
    res = result(path.stem)
    det = numeric(res.model, res.determinant.expr)
    for _ in range(4):
        q = ref.random_q(res.model.spec, rng)
        J = reference_rows(res.model, res.rows, q)
        assert det(q) == pytest.approx(np.linalg.det(J), abs=1e-7 * _scale(J))


@pytest.mark.parametrize("stem", ["puma560", "puma560_craig", "stanford", "planar3r"])
def test_numeric_geometry_gives_the_same_determinant(stem, rng):
    sym, num = result(stem), result(stem, True)
    assert not any(f.expr.free_symbols - set(num.model.q) for f in num.determinant.factors)
    a, b = numeric(sym.model, sym.determinant.expr), numeric(num.model, num.determinant.expr)
    for _ in range(3):
        q = ref.random_q(sym.model.spec, rng)
        assert b(q) == pytest.approx(a(q), rel=1e-9, abs=1e-12)


def _reference_moved(model: SerialModel, q, frame, point, frames, J) -> np.ndarray:
    """The reference Jacobian carried to another frame and reference point by hand:
    v_p = v_tool + w x (p - p_tool), then both parts rotated into the frame."""
    by_label = {"base": np.eye(4), "tool": frames[-1], **dict(enumerate(frames[:-1]))}
    if point == "wrist":
        point = next(k for k, pos in model.frame_position.items()
                     if pos == model.wrist_position and k not in ("base",))
    r = by_label[point][:3, 3] - frames[-1][:3, 3]
    v = J[:3] + np.cross(J[3:].T, r).T
    R = by_label[frame][:3, :3]
    return np.vstack([R.T @ v, R.T @ J[3:]])


def _check_det_at(res, frames, points, rng) -> None:
    idx = [ROWS.index(r) for r in res.rows]
    det = numeric(res.model, res.determinant.expr)
    for q in [ref.random_q(res.model.spec, rng) for _ in range(2)]:
        dh, J0 = ref.dh_frames(res.model.spec, q), ref.fd_jacobian(res.model.spec, q)
        for frame in frames:
            for point in points:
                J = _reference_moved(res.model, q, frame, point, dh, J0)[idx]
                assert np.linalg.det(J) == pytest.approx(det(q), abs=1e-7 * _scale(J)), \
                    (frame, point)


@pytest.mark.parametrize("stem", ["puma560", "stanford"])
def test_full_twist_determinant_is_invariant_under_frame_and_point(stem, rng):
    res = result(stem)
    n = res.model.n
    _check_det_at(res, ["base", "tool", *range(n + 1)], ["tool", "wrist", *range(n + 1)], rng)


@pytest.mark.parametrize("stem", ["planar3r", "scara", "anthropomorphic"])
def test_row_subset_determinant_is_invariant_where_the_choice_allows(stem, rng):
    """For row subsets only some frames and points keep det J_S; the ones the automatic
    choice may use really do (and the check is not vacuous: SCARA's z-down frames flip
    the sign of three rows)."""
    res = result(stem)
    _check_det_at(res, [f for f, _ in res.setup.frames], [p for p, _ in res.setup.points], rng)
    if stem == "scara":
        assert 2 not in [f for f, _ in res.setup.frames]
        with pytest.raises(AssertionError):
            _check_det_at(res, [2], ["tool"], rng)
    if stem == "anthropomorphic":
        assert [p for p, _ in res.setup.points] == ["tool"]


@pytest.mark.parametrize("stem", ["puma560", "puma560_craig", "stanford"])
def test_wrist_decoupling(stem, rng):
    """At the wrist centre J12 = 0 and det J = det J11 * det J22 (seed 004)."""
    res = result(stem)
    model = res.model
    assert res.determinant.point == "wrist"
    assert [b.rows for b in res.determinant.blocks] == [ROWS[:3], ROWS[3:]]
    J = model.jacobian("base", "wrist")
    assert all(e == 0 for e in J[:3, 3:])
    f = sp.lambdify(model.q, J.xreplace(values(model)), "numpy")
    det = numeric(model, res.determinant.expr)
    q = ref.random_q(model.spec, rng)
    Jn = np.array(f(*q), dtype=float)
    sign = res.determinant.block_sign
    assert sign * np.linalg.det(Jn[:3, :3]) * np.linalg.det(Jn[3:, 3:]) == pytest.approx(det(q))


# -- the seeds and the classic conditions -----------------------------------------------------
def _same(a: sp.Expr, b: sp.Expr) -> bool:
    return sp.expand(sp.expand_trig(a - b)) == 0


def test_planar_2r_seed():
    res = result("planar2r")
    a1, a2 = (res.model.spec.symbols[k] for k in ("a1", "a2"))
    q2 = res.model.q[1]
    assert res.rows == ("vx", "vy")
    assert _same(res.determinant.expr, a1 * a2 * sp.sin(q2))
    (c,) = explain(res)
    assert c.solutions == (0, sp.pi) and c.label.startswith("elbow")


def test_planar_3r_seed():
    res = result("planar3r")
    l1, l2 = (res.model.spec.symbols[k] for k in ("l1", "l2"))
    assert res.rows == ("vx", "vy", "wz")
    assert _same(res.determinant.expr, l1 * l2 * sp.sin(res.model.q[1]))


def test_anthropomorphic_position_determinant_seed():
    """Seeds 001/004: det J_P = -a2 a3 s3 (a2 c2 + a3 c23)."""
    res = result("anthropomorphic")
    a2, a3 = (res.model.spec.symbols[k] for k in ("a2", "a3"))
    _, q2, q3 = res.model.q
    assert res.rows == ("vx", "vy", "vz")
    expected = -a2 * a3 * sp.sin(q3) * (a2 * sp.cos(q2) + a3 * sp.cos(q2 + q3))
    assert res.determinant.expr == expected           # the same form, not only the same value
    labels = {str(c.factor.expr): c.label for c in explain(res)}
    assert labels["sin(q3)"].startswith("elbow: arm stretched or folded")
    assert labels["a2*cos(q2) + a3*cos(q2 + q3)"].startswith("shoulder: tool point on the first")


def test_stanford_arm_and_wrist_factors():
    res = result("stanford")
    q = res.model.q
    got = {(str(f.expr), f.multiplicity) for f in res.determinant.factors}
    assert got == {("sin(q2)", 1), ("q3", 2), ("sin(q5)", 1)}
    assert abs(res.determinant.constant) == 1
    labels = {str(c.factor.expr): c.label for c in explain(res)}
    assert labels["sin(q5)"].startswith("wrist: axes of q4 and q6 aligned")
    assert labels["q3"].startswith("elbow")
    assert labels["sin(q2)"].startswith("shoulder")
    assert q[2] in res.determinant.expr.free_symbols


@pytest.mark.parametrize("stem", ["puma560", "puma560_craig"])
def test_puma_factors_into_wrist_elbow_shoulder_times_a_constant(stem):
    res = result(stem)
    sym = res.model.spec.symbols
    a2, a3, d4 = sym["a2"], sym["a3"], sym["d4"]
    _, q2, q3, _, q5, _ = res.model.q
    det = res.determinant
    assert det.architecture == ((a2, 1),) and det.constant in (a2, -a2)
    assert [str(e) for e in (f.expr for f in det.factors)] == [
        str(a3 * sp.sin(q3) + d4 * sp.cos(q3)),
        str(a2 * sp.cos(q2) + a3 * sp.cos(q2 + q3) - d4 * sp.sin(q2 + q3)),
        str(sp.sin(q5))]
    labels = [c.label.split(":")[0] for c in explain(res)]
    assert labels == ["elbow", "shoulder", "wrist"]


def test_puma_numeric_geometry_factors():
    """Floats are factored exactly: the same three conditions, each the symbolic one with
    the default lengths put in (up to scale)."""
    sym, num = result("puma560"), result("puma560", True)
    assert len(num.determinant.factors) == 3
    assert [c.label.split(":")[0] for c in explain(num)] == ["elbow", "shoulder", "wrist"]
    rng = np.random.default_rng(1)
    for fs, fn in zip(sym.determinant.factors, num.determinant.factors):
        a, b = numeric(sym.model, fs.expr), numeric(num.model, fn.expr)
        ratios = [a(q) / b(q) for q in (rng.uniform(-3, 3, 6) for _ in range(3))]
        assert np.allclose(ratios, ratios[0], rtol=1e-9)


# -- every printed factor, on its zero set ---------------------------------------------------
@pytest.mark.parametrize("path", SQUARE, ids=[p.stem for p in SQUARE])
def test_every_factor_vanishes_and_drops_rank_on_its_zero_set(path, rng):
    res = result(path.stem)
    model = res.model
    vals = {s: float(v) for s, v in model.spec.parameter_values().items()}
    det = numeric(model, res.determinant.expr)
    generic = ref.random_q(model.spec, rng)
    Jg = reference_rows(model, res.rows, generic)
    assert np.linalg.svd(Jg, compute_uv=False)[-1] > 1e-3 * np.linalg.norm(Jg)
    for factor in res.determinant.factors:
        f = numeric(model, factor.expr)
        samples = zero_set(res.ring, factor, model, vals, rng)
        assert len(samples) >= 3, factor.expr
        for q in samples:
            assert abs(f(q)) < 1e-9
            J = reference_rows(model, res.rows, q)
            assert abs(np.linalg.det(J)) < 1e-7 * _scale(J)
            assert abs(det(q)) < 1e-9 * _scale(J)
            sv = np.linalg.svd(J, compute_uv=False)
            assert sv[-1] < 1e-6 * sv[0], (factor.expr, q)


def test_conditions_solutions_and_limits():
    conds = {str(c.factor.expr): c for c in explain(result("puma560"))}
    s5 = conds["sin(q5)"]
    assert s5.solutions == (0, sp.pi) and s5.note == "pi outside the joint limits"
    stanford = {str(c.factor.expr): c for c in explain(result("stanford"))}
    assert stanford["q3"].solutions == (0,) and stanford["q3"].note == "outside the joint limits"
    elbow = conds["a3*sin(q3) + d4*cos(q3)"]
    a3, d4 = 0.0203, 0.4318
    for x in elbow.solutions:
        v = float(x.xreplace({s: sp.Float(v) for s, v in values(result("puma560").model).items()}))
        assert a3 * np.sin(v) + d4 * np.cos(v) == pytest.approx(0, abs=1e-12)


@pytest.mark.parametrize("stem", [pytest.param(s, marks=() if s == "puma560" else pytest.mark.slow)
                                  for s in IDS])            # PUMA in `make test`, the rest slow
def test_every_factor_is_labelled_with_geometry_that_holds(stem, rng):
    """Every factor with a zero set (of det J, of each maximal minor) carries a label whose
    claim holds on the zero set and not at random configurations, and realising that
    geometry by sweeping one joint makes the factor vanish (tests/label_geometry.py)."""
    res = result(stem)
    dets = [(res.determinant, explain(res))] + [(m, explain(res, m)) for m in res.minors
                                                 if not m.is_zero]
    realised = sum(check_conditions(res, det, conds, rng) for det, conds in dets)
    assert realised >= 1


# -- redundant arms ----------------------------------------------------------------------------
def test_redundant_arm_iiwa14(rng):
    """iiwa14 (one test, one analysis): each maximal minor equals the reference minor; their
    squares sum to det(J J^T); the common factor s4 (elbow stretched) drops the rank; the JSON
    lists the minors; the emitted functions evaluate correctly."""
    res = result("iiwa14")
    model = res.model
    assert res.redundant and res.rows == ROWS
    assert [m.columns for m in res.minors] == list(combinations(range(7), 6))
    minors = [numeric(model, m.expr) for m in res.minors]
    gram = numeric(model, res.determinant.expr)
    for _ in range(3):
        q = ref.random_q(model.spec, rng)
        J = ref.fd_jacobian(model.spec, q)
        for m, cols in zip(minors, res.minors):
            sub = J[:, list(cols.columns)]
            assert m(q) == pytest.approx(np.linalg.det(sub), abs=1e-7 * _scale(sub))
        assert gram(q) == pytest.approx(np.linalg.det(J @ J.T), rel=1e-6)
    assert res.minors[3].is_zero                      # without the elbow joint q4
    common = [f for f in res.determinant.factors if f.poly is not None]
    assert [str(f.expr) for f in common] == ["sin(q4)"]
    q = ref.random_q(model.spec, rng)
    q[3] = 0.0
    sv = np.linalg.svd(ref.fd_jacobian(model.spec, q), compute_uv=False)
    assert sv[-1] < 1e-6 * sv[0]
    check_redundant_json(res, rng)
    funcs = check_emitted(res, rng)
    assert {"det_jjt", "maximal_minors", "manipulability", "singularity_elbow"} <= set(funcs)


def check_redundant_json(res, rng) -> None:
    from derive.printing.singularities import to_json
    doc = json.loads(to_json(res, explain(res), [(m, explain(res, m)) for m in res.minors],
                             None))
    assert set(doc) == {"name", "joints", "parameters", "determinant", "constant", "factors",
                        "minors"}
    assert len(doc["minors"]) == 7
    assert all({"joints", "determinant", "constant", "factors"} == set(m) for m in doc["minors"])
    assert doc["minors"][3] == {"joints": ["q1", "q2", "q3", "q5", "q6", "q7"],
                                "determinant": "0", "constant": "0", "factors": []}
    names = {k: sp.Symbol(k, real=True) for k in doc["joints"] + list(doc["parameters"])}
    q = [*rng.uniform(-2, 2, 7), *doc["parameters"].values()]
    for m in doc["minors"]:
        det = sp.lambdify(list(names.values()), sp.sympify(m["determinant"], locals=names))
        prod = sp.lambdify(list(names.values()), sp.sympify(m["constant"], locals=names) * sp.Mul(*[
            sp.sympify(f["expression"], locals=names) ** f["multiplicity"]
            for f in m["factors"]]))
        assert det(*q) == pytest.approx(prod(*q), rel=1e-9, abs=1e-12)


# -- the command line ---------------------------------------------------------------------------
def test_cli_json_contract(rng, capsys):
    # in process: capsys holds stdout alone, as a pipe would (the real `python -m derive` is
    # run by test_cli, test_malformed_corpus, test_injection and test_urdf_errors)
    code, stdout, stderr = run_main(capsys, "singularities", "robots/puma560.yaml",
                                    "--format", "json")
    assert code == 0, stderr
    doc = json.loads(stdout)
    assert set(doc) == {"name", "joints", "parameters", "determinant", "constant", "factors"}
    assert doc["joints"] == [f"q{i}" for i in range(1, 7)]
    assert doc["parameters"] == {"a2": 0.4318, "a3": 0.0203, "d3": 0.15005, "d4": 0.4318}
    names = {k: sp.Symbol(k, real=True) for k in doc["joints"] + list(doc["parameters"])}
    det = sp.sympify(doc["determinant"], locals=names)
    product = sp.sympify(doc["constant"], locals=names) * sp.Mul(*[
        sp.sympify(f["expression"], locals=names) ** f["multiplicity"] for f in doc["factors"]])
    for f in doc["factors"]:
        assert set(f) == {"expression", "multiplicity", "joints", "label"}
        assert set(f["joints"]) == {str(s) for s in
                                    sp.sympify(f["expression"], locals=names).free_symbols
                                    if str(s) in doc["joints"]}
    assert [f["label"].split(":")[0] for f in doc["factors"]] == ["elbow", "shoulder", "wrist"]
    subs = {names[k]: v for k, v in doc["parameters"].items()}
    for _ in range(3):
        x = dict(zip((names[k] for k in doc["joints"]), rng.uniform(-3, 3, 6)))
        assert float(det.subs(subs).subs(x)) == pytest.approx(float(product.subs(subs).subs(x)))


def run_main(capsys, *args: str) -> tuple[int, str, str]:
    from derive.cli.main import main
    code = main([str(ROOT / a) if a.startswith("robots/") else a for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_text_and_at(capsys):
    code, text, _ = run_main(capsys, "singularities", "robots/puma560.yaml",
                             "--at", "q1=0, q2=30deg, q3=0.2, q4=pi/3, q5=0, q6=1")
    assert code == 0
    assert "det J = a2 * (a3*s3 + d4*c3) * (a2*c2 + a3*c23 - d4*s23) * s5" in text
    assert "  s5 = 0" in text and "q5 = 0 or pi" in text
    assert "architecture conditions" in text and "  a2 = 0" in text
    assert "rank 5 of 6" in text
    lost = text.split("lost directions")[1].splitlines()[1].strip(" ()")
    n = np.array([float(x) for x in lost.split(",")])
    spec = load_spec(str(ROOT / "robots/puma560.yaml"))
    J = ref.fd_jacobian(spec, np.array([0, np.pi / 6, 0.2, np.pi / 3, 0, 1]))
    assert np.linalg.norm(n) == pytest.approx(1, abs=1e-5)
    assert np.abs(n @ J).max() < 1e-5                   # no joint rates give this twist


@pytest.mark.parametrize("args,needle", [
    (["--at", "q1=0,q2=x"], "--at: unknown symbol 'x'"),
    (["--at", "q1=0"], "--at: missing q2"),
    (["--at", "q1=0,q1=1,q2=0"], "--at: q1 given twice"),
    (["--at", "q3=0"], "--at: unknown joint 'q3'"),
    (["--at", "q1=__import__('os'),q2=0"], "--at: unexpected character"),
    (["--rows", "vx,vq"], "--rows: unknown row 'vq'"),
    (["--rows", "vx,vy,vz"], "--rows: rows vx vy vz have rank 2 < 3"),
])
def test_cli_bad_input_is_one_line_and_exit_2(capsys, args, needle):
    code, out, err = run_main(capsys, "singularities", "robots/planar2r.yaml", *args)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "robots/planar2r.yaml" in lines[0]


def test_cli_rows_option_and_latex(capsys):
    code, out, _ = run_main(capsys, "singularities", "robots/planar3r.yaml", "--rows", "planar",
                            "--format", "latex")
    assert code == 0
    assert "\\det J = l_{1} l_{2} s_{2}" in out
    assert "s_{2} &= 0" in out


# -- emitted functions -----------------------------------------------------------------------------
@pytest.mark.parametrize("stem", ["puma560", "stanford", "planar2r"])
def test_emitted_expressions(stem, rng):
    funcs = check_emitted(result(stem), rng)
    assert ("det_jacobian" in funcs) and ("manipulability" in funcs)
    if stem == "puma560":
        assert {"singularity_wrist", "singularity_elbow", "singularity_shoulder"} <= set(funcs)


def check_emitted(res, rng) -> dict:
    """The provider's functions, evaluated: det_jacobian is numpy's det of the evaluated
    symbolic Jacobian, manipulability is sqrt(det(J J^T)), each factor zeroes det."""
    from derive.codegen.providers.singularities import functions_of
    model = res.model
    funcs = {f.name: f for f in functions_of(res)}
    idx = [ROWS.index(r) for r in res.rows]
    Jf = evaluator(model.J[idx, :], model.q, values(model))
    one = {k: numeric(model, f.outputs[0][1][0, 0]) for k, f in funcs.items()
           if f.returns_scalar}
    vals = {s: float(v) for s, v in model.spec.parameter_values().items()}
    for _ in range(3):
        q = ref.random_q(model.spec, rng)
        J = np.array(Jf(*q), dtype=float)
        if res.redundant:
            assert one["det_jjt"](q) == pytest.approx(np.linalg.det(J @ J.T), rel=1e-9)
        else:
            assert one["det_jacobian"](q) == pytest.approx(np.linalg.det(J), rel=1e-9,
                                                           abs=1e-12)
        assert one["manipulability"](q) == pytest.approx(np.sqrt(abs(np.linalg.det(J @ J.T))),
                                                         rel=1e-7)
    factors = [f for k, f in funcs.items() if k.startswith("singularity_")]
    assert factors and all(f.doc.split(" = 0")[0] for f in factors)
    for c, f in zip([c for c in res.determinant.factors if c.poly is not None], factors):
        assert f.outputs[0][1][0, 0] == c.expr
        for q in zero_set(res.ring, c, model, vals, rng, count=2):
            sv = np.linalg.svd(np.array(Jf(*q), dtype=float), compute_uv=False)
            assert sv[-1] < 1e-6 * sv[0]
    return funcs


def test_readme_shows_the_current_puma_output():
    from derive.printing.singularities import to_text
    res = result("puma560")
    text = to_text(res, explain(res), [], None)
    assert f"```\n{text}\n```" in (ROOT / "README.md").read_text()


def test_closed_chain_specs_go_to_the_closed_chain_command(monkeypatch, capsys):
    """A spec that is not serial is handed, arguments and all, to the closed-chain handler
    (stand-ins for that handler and the spec here)."""
    import types

    import derive.cli.singularities as command
    import derive.spec.load
    seen = []
    monkeypatch.setattr(command, "closed_chain", lambda args: seen.append(args) or 7)
    monkeypatch.setattr(derive.spec.load, "load_spec", lambda path, **links: types.SimpleNamespace(
        kind="closed_chain"))
    code, out, _ = run_main(capsys, "singularities", "robots/fourbar.yaml", "--format", "json")
    assert code == 7 and len(seen) == 1
    assert seen[0].spec.endswith("robots/fourbar.yaml") and seen[0].format == "json"
    assert out == ""


UR5 = """
name: ur5
convention: standard
parameters: {d1: 0.089159, a2: -0.425, a3: -0.39225, d4: 0.10915, d5: 0.09465, d6: 0.0823}
joints:
  - {type: revolute, a: 0,  alpha: pi/2,  d: d1}
  - {type: revolute, a: a2, alpha: 0,     d: 0}
  - {type: revolute, a: a3, alpha: 0,     d: 0}
  - {type: revolute, a: 0,  alpha: pi/2,  d: d4}
  - {type: revolute, a: 0,  alpha: -pi/2, d: d5}
  - {type: revolute, a: 0,  alpha: 0,     d: d6}
"""


def test_arm_without_a_spherical_wrist_ur5(tmp_path, rng):
    """A UR5 (no spherical wrist, no point where J12 = 0): the published
    det J = a2 a3 s3 s5 (a2 c2 + a3 c23 + d5 s234), with its three classic labels."""
    path = tmp_path / "ur5.yaml"
    path.write_text(UR5)
    model = SerialModel(load_spec(str(path)))
    res = analyse(model)
    sym = model.spec.symbols
    q = model.q
    expected = (sym["a2"] * sym["a3"] * sp.sin(q[2]) * sp.sin(q[4]) *
                (sym["a2"] * sp.cos(q[1]) + sym["a3"] * sp.cos(q[1] + q[2]) +
                 sym["d5"] * sp.sin(q[1] + q[2] + q[3])))
    assert res.determinant.expr == expected
    det = numeric(model, res.determinant.expr)
    for _ in range(3):
        x = ref.random_q(model.spec, rng)
        J = ref.fd_jacobian(model.spec, x)
        assert det(x) == pytest.approx(np.linalg.det(J), abs=1e-7 * _scale(J))
    labels = [c.label.split(":")[0] for c in explain(res)]
    assert labels == ["elbow", "shoulder", "wrist"]


def test_the_rings_memos_give_what_a_fresh_ring_computes():
    """TrigRing.factor_terms and determinant.present keep their results per ring (the
    minors of a redundant arm repeat blocks and factors): a repeated call returns the first
    result (a fresh list), equal to what a fresh ring computes."""
    from derive.analysis.singularities import determinant as D
    model = SerialModel(load_spec("robots/puma560.yaml"), numeric_geometry=True)
    ring = TrigRing(model.q, [True] * model.n)
    M = model.J[:3, :3]
    gens, terms = ring.det_terms(M)
    c, parts = ring.factor_terms(gens, terms)
    parts.append(None)                      # the caller's list is its own
    c2, parts2 = ring.factor_terms(gens, terms)
    assert (c2, parts2) == (c, parts[:-1]) and len(ring._factored) == 1
    other = TrigRing(model.q, [True] * model.n)
    c3, parts3 = other.factor_terms(*other.det_terms(M))
    assert c3 == c and [(other.to_expr(P), m) for P, m in parts3] == \
        [(ring.to_expr(P), m) for P, m in parts2]
    shown = D.present(ring, parts2[-1][0])
    assert D.present(ring, parts2[-1][0]) is shown
    again = D.present(other, parts3[-1][0])
    assert again[0] == shown[0] and again[2] == shown[2]
    assert other.to_expr(again[1]) == ring.to_expr(shown[1])


def test_split_is_memoised_by_pattern():
    from derive.analysis.singularities import blocks
    pattern = [[1, 1, 0], [0, 1, 0], [1, 0, 1]]
    got = blocks.split(pattern)
    assert blocks.split([[bool(x) for x in r] for r in pattern]) is got
    assert got == blocks._split.__wrapped__(tuple(tuple(bool(x) for x in r) for r in pattern))
    assert got.blocks == (((0,), (0,)), ((1,), (1,)), ((2,), (2,)))


def test_setup_numeric_jacobians_equal_the_chain_s():
    """Setup.numeric reuses each sample's frames: the same numbers as the chain's own
    Jacobian in every admissible frame and at every point."""
    from derive.analysis.singularities.determinant import prepare
    from derive.analysis.singularities.frames import row_indices
    setup = prepare(SerialModel(load_spec("robots/puma560.yaml")))
    idx = row_indices(setup.rows)
    for _, fpos in setup.frames:
        for _, ppos in setup.points:
            for q, J in zip(setup.samples, setup.numeric(fpos, ppos)):
                np.testing.assert_array_equal(J, setup.chain.jacobian(q, fpos, ppos)[idx])


def test_permanent_is_memoised_by_its_entries():
    from derive.analysis.singularities import blocks
    cost = [[2, 0, 1], [1, 3, 0], [0, 1, 4]]
    assert blocks.permanent(cost) == 2 * 3 * 4 + 1 * 1 * 1 == 25
    hits = blocks._permanent.cache_info().hits
    assert blocks.permanent([tuple(r) for r in cost]) == 25
    assert blocks._permanent.cache_info().hits == hits + 1
