"""Manipulability: ellipsoids against eigen-decompositions of J J^T from finite differences,
Yoshikawa's measure symbolic against numeric, and the isotropy solver against the seeds."""
from __future__ import annotations

import math

import numpy as np
import pytest
import reference as ref
import sympy as sp
from test_seeds import identical, model, trig

from derive.analysis.manipulability import (condition_number, factored, force_ellipsoid,
                                            grid_evaluator, isotropy, part_jacobian, solution_text,
                                            task_jacobian, transmission_ratios, vanishes,
                                            velocity_ellipsoid, yoshikawa, yoshikawa_symbolic)

SMALL = ["planar2r", "planar3r", "anthropomorphic", "polar_rrp", "scara", "spherical_wrist"]


def _fd_part(m, q, rows):
    return ref.fd_jacobian(m.spec, q)[rows]


@pytest.mark.parametrize("name", SMALL + ["puma560", "iiwa14"])
def test_ellipsoids_against_eigen_decomposition(name, rng):
    m = model(name)
    for part, offset in (("linear", 0), ("angular", 3)):
        Jp, names = part_jacobian(m, part)
        if not names:
            continue
        rows = [("vx", "vy", "vz", "wx", "wy", "wz").index(r) for r in names]
        f = grid_evaluator(Jp, m.q, m.spec.parameter_values())
        for _ in range(3):
            q = ref.random_q(m.spec, rng)
            J = f(*q)
            Jfd = _fd_part(m, q, rows)
            lam, V = np.linalg.eigh(Jfd @ Jfd.T)           # ascending
            ve, fe = velocity_ellipsoid(J), force_ellipsoid(J)
            np.testing.assert_allclose(ve.semi_axes, np.sqrt(np.clip(lam[::-1], 0, None)),
                                       atol=1e-6)
            gaps = np.abs(np.diff(ve.semi_axes))
            for k in range(len(names)):
                isolated = (k == 0 or gaps[k - 1] > 1e-3) and (k == len(names) - 1 or
                                                               gaps[k] > 1e-3)
                if ve.semi_axes[k] > 1e-3 and isolated:   # a direction defined up to sign
                    u = ve.directions[:, k]
                    assert abs(abs(u @ V[:, ::-1][:, k]) - 1) < 1e-6
                    # seed 004's transmission ratios along u_i are sigma_i and 1/sigma_i
                    beta, alpha = transmission_ratios(J, u)
                    if ve.semi_axes[-1] > 1e-6:
                        assert beta == pytest.approx(ve.semi_axes[k], rel=1e-9)
                    assert alpha == pytest.approx(1 / ve.semi_axes[k], rel=1e-9)
            nz = ve.semi_axes > 1e-9
            np.testing.assert_allclose(fe.semi_axes[nz], 1 / ve.semi_axes[nz], rtol=1e-12)
            if J.shape[1] >= J.shape[0]:
                assert yoshikawa(J) ** 2 == pytest.approx(np.linalg.det(Jfd @ Jfd.T),
                                                          rel=1e-6, abs=1e-8)


def test_ellipse_boundaries_lie_on_the_quadrics(rng):
    """v^T (J J^T)^-1 v = 1 on the velocity ellipse and f^T J J^T f = 1 on the force one;
    the farthest image of a unit joint rate is sigma_max."""
    m = model("planar2r")
    Jp, _ = part_jacobian(m, "linear")
    J = grid_evaluator(Jp, m.q, m.spec.parameter_values())(0.3, 1.1)
    G = J @ J.T
    v = velocity_ellipsoid(J).boundary(73)
    f = force_ellipsoid(J).boundary(73)
    np.testing.assert_allclose(np.einsum("im,ij,jm->m", v, np.linalg.inv(G), v), 1, atol=1e-12)
    np.testing.assert_allclose(np.einsum("im,ij,jm->m", f, G, f), 1, atol=1e-12)
    t = np.linspace(0, 2 * np.pi, 20001)
    speeds = np.linalg.norm(J @ np.vstack([np.cos(t), np.sin(t)]), axis=0)
    assert speeds.max() == pytest.approx(velocity_ellipsoid(J).semi_axes[0], rel=1e-7)
    assert speeds.min() == pytest.approx(velocity_ellipsoid(J).semi_axes[1], rel=1e-7)


def test_planar_2r_ellipse_does_not_depend_on_q1(rng):
    """Seed 000: all ellipses at one radius are the same, turned by q1."""
    m = model("planar2r")
    Jp, _ = part_jacobian(m, "linear")
    f = grid_evaluator(Jp, m.q, m.spec.parameter_values())
    q2 = 1.2
    a = velocity_ellipsoid(f(0.0, q2))
    for q1 in rng.uniform(-np.pi, np.pi, 3):
        b = velocity_ellipsoid(f(q1, q2))
        np.testing.assert_allclose(b.semi_axes, a.semi_axes, rtol=1e-12)
        R = np.array([[np.cos(q1), -np.sin(q1)], [np.sin(q1), np.cos(q1)]])
        for k in range(2):
            assert abs(abs(b.directions[:, k] @ (R @ a.directions[:, k])) - 1) < 1e-12


def test_condition_number_and_singular_configuration():
    m = model("planar2r")
    Jp, _ = part_jacobian(m, "linear")
    f = grid_evaluator(Jp, m.q, m.spec.parameter_values())
    assert condition_number(f(0.4, 0.0)) == math.inf
    assert yoshikawa(f(0.4, 0.0)) == pytest.approx(0, abs=1e-15)
    J = f(0.4, 0.9)
    s = np.linalg.svd(J, compute_uv=False)
    assert condition_number(J) == pytest.approx(s[0] / s[1], rel=1e-14)


def test_seed_004_two_link_measure():
    """w = |det J| = a1 a2 |s2|, printed as written."""
    m = model("planar2r")
    Jp, _ = part_jacobian(m, "linear")
    a1, a2 = m.spec.symbols["a1"], m.spec.symbols["a2"]
    assert sp.expand(yoshikawa_symbolic(Jp, m) - sp.Abs(a1 * a2 * sp.sin(m.q[1]))) == 0


@pytest.mark.parametrize("name", SMALL)
def test_symbolic_measure_matches_numeric(name, rng):
    m = model(name)
    task = task_jacobian(m)
    w = yoshikawa_symbolic(task.matrix, m)
    fw = grid_evaluator(sp.Matrix([w]), m.q, m.spec.parameter_values())
    fJ = grid_evaluator(task.matrix, m.q, m.spec.parameter_values())
    for _ in range(4):
        q = ref.random_q(m.spec, rng)
        assert fw(*q)[0, 0] == pytest.approx(yoshikawa(fJ(*q)), rel=1e-9, abs=1e-12)


def test_anthropomorphic_measure_factors_like_the_textbook():
    """|det J_P| = a2 a3 |s3 (a2 c2 + a3 c23)|: elbow and shoulder singularities."""
    m = model("anthropomorphic")
    Jp, _ = part_jacobian(m, "linear")
    det = factored(Jp.det(), m)
    assert identical(sp.Matrix([sp.Abs(det)]),
                     sp.Matrix([sp.Abs(trig(m, "[a2*a3*s3*(a2*c2 + a3*c23)]")[0])]))


def test_planar_2r_isotropy_comes_out_of_the_solver():
    """Seed 000: isotropic only for l1 = sqrt(2) l2 at q2 = 135 degrees (and its mirror)."""
    m = model("planar2r")
    iso = isotropy(m, "linear")
    a1, a2 = m.spec.symbols["a1"], m.spec.symbols["a2"]
    q2 = m.q[1]
    assert iso.solved and set(iso.unknowns) == {q2, a1}
    got = {(sp.nsimplify(s[q2]), sp.simplify(s[a1] / a2)) for s in iso.solutions}
    assert got == {(3 * sp.pi / 4, sp.sqrt(2)), (-3 * sp.pi / 4, sp.sqrt(2))}
    # the conditions are the seed's l1^2 + 2 l1 l2 c2 = 0 and l2^2 + l1 l2 c2 = 0
    seed = [a1 ** 2 + 2 * a1 * a2 * sp.cos(q2), a2 ** 2 + a1 * a2 * sp.cos(q2)]
    for c in iso.conditions:
        assert any(sp.expand(c - k * s) == 0 for s in seed for k in (1, -1))
    assert "q2 = 3*pi/4 (135 deg), a1 = sqrt(2)*a2" in [solution_text(s, m) for s in
                                                      iso.solutions]


def _cond_at(m, part, sol, base_values):
    values = dict(base_values)
    values.update({u: v for u, v in sol.items() if u in m.spec.symbols.values()})
    values = {k: sp.sympify(v).xreplace(values) for k, v in values.items()}
    Jp, _ = part_jacobian(m, part)
    q = [float(sp.N(sol.get(qk, 0.37))) for qk in m.q]
    return condition_number(grid_evaluator(Jp, m.q, values)(*q))


@pytest.mark.parametrize("name,part", [("planar2r", "linear"), ("anthropomorphic", "linear"),
                                       ("spherical_wrist", "angular")])
def test_isotropic_solutions_have_unit_condition_number(name, part):
    m = model(name)
    iso = isotropy(m, part)
    assert iso.solutions
    for sol in iso.solutions:
        assert _cond_at(m, part, sol, m.spec.parameter_values()) == pytest.approx(1, abs=1e-12)
        # and nudging any joint of the solution breaks isotropy
        nudged = {u: (v + sp.Rational(1, 10) if u in m.q else v) for u, v in sol.items()}
        assert _cond_at(m, part, nudged, m.spec.parameter_values()) > 1.01


def test_never_isotropic_parts_are_reported():
    m = model("anthropomorphic")
    iso = isotropy(m, "angular")              # z1 and z2 parallel: rank 2 at most
    assert iso.solved and not iso.solutions
    assert any(c.is_number and c != 0 for c in iso.conditions)


def test_mixed_joint_types_flag_unit_dependence():
    assert isotropy(model("polar_rrp"), "linear").unit_dependent
    assert not isotropy(model("planar2r"), "linear").unit_dependent


def test_large_arms_are_not_attempted():
    iso = isotropy(model("puma560"), "linear")
    assert not iso.solved and "not attempted" in iso.note


def test_task_jacobians():
    assert task_jacobian(model("planar3r")).names == ("vx", "vy", "wz")
    assert task_jacobian(model("anthropomorphic")).names == ("vx", "vy", "vz")
    assert task_jacobian(model("spherical_wrist")).names == ("wx", "wy", "wz")
    assert task_jacobian(model("scara")).names == ("vx", "vy", "vz", "wz")
    t = task_jacobian(model("iiwa14"))
    assert not t.square and t.matrix.shape == (6, 7)


def test_vanishes_modulo_the_circle():
    m = model("planar3r")
    q1, q2, q3 = m.q
    l1 = m.spec.symbols["l1"]
    assert vanishes(sp.sin(q1 + q2) ** 2 + sp.cos(q1 + q2) ** 2 - 1, m)
    assert vanishes(l1 * (sp.cos(q1) ** 2 * sp.sin(q2) + sp.sin(q1) ** 2 * sp.sin(q2)
                          - sp.sin(q2)), m)
    assert not vanishes(sp.sin(q1) * sp.cos(q2) - sp.sin(q1 + q2), m)
    assert not vanishes(l1 * sp.sin(q3) ** 2, m)


def test_cli_manipulability(capsys):
    import json

    from derive.cli.main import main
    m = model("planar2r")
    assert main(["manipulability", m.spec.path, "--at", "0.3,135deg", "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    lin = data["parts"]["linear"]
    assert lin["isotropy"]["solutions"] == ["q2 = -3*pi/4 (-135 deg), a1 = sqrt(2)*a2",
                                            "q2 = 3*pi/4 (135 deg), a1 = sqrt(2)*a2"]
    Jfd = ref.fd_jacobian(m.spec, np.array([0.3, 3 * np.pi / 4]))[:2]
    np.testing.assert_allclose(lin["velocity_semi_axes"],
                               np.linalg.svd(Jfd, compute_uv=False), rtol=1e-7)
    assert lin["w_text"] == "Abs(a1*a2*s2)"
    assert main(["manipulability", m.spec.path, "--at", "0.3"]) == 2
    err = capsys.readouterr().err
    assert err == "derive: error: --at: expected 2 values, got 1\n"


def test_expands_nonzero_is_the_expansion_test():
    """part_rows' entry test (a 30-digit probe first, the expansion near 0) answers as
    ``sp.expand(e) != 0``, on every serial robot's J and on entries that are zero only
    after expanding."""
    from conftest import robot_specs

    from derive.kinematics.numeric import expands_nonzero
    from derive.kinematics.serial import SerialModel
    from derive.spec.load import load_spec
    for path in robot_specs("serial")[:6]:
        J = SerialModel(load_spec(str(path))).J
        for e in list(J)[::5]:
            assert expands_nonzero(e) == (sp.expand(e) != 0)
    q, a = sp.symbols("q a", real=True)
    hidden = a * (sp.cos(q) + 1) * (sp.cos(q) - 1) - a * sp.cos(q) ** 2 + a
    assert not expands_nonzero(hidden) and sp.expand(hidden) == 0
    assert expands_nonzero(a * sp.cos(q)) and not expands_nonzero(sp.S.Zero)
