"""Statics: tau = J^T gamma against the inward recursion, an independent numpy moment balance,
the seeds' worked examples, and the wrench/twist transforms."""
from __future__ import annotations

import numpy as np
import pytest
import reference as ref
import sympy as sp
from conftest import robot_specs
from test_seeds import identical, model, trig

from derive.analysis.manipulability import vanishes
from derive.analysis.statics import (frame_twist_transform, frame_wrench_transform,
                                     inward_recursion, joint_torques, joint_torques_by_recursion,
                                     skew, twist_transform, wrench_symbols, wrench_transform)
from derive.kinematics.numeric import evaluator
from derive.kinematics.serial import SerialModel
from derive.spec.load import load_spec

SERIAL = robot_specs("serial")


def seed(m: SerialModel, text: str) -> sp.Matrix:
    """A seed formula in s1/c23 notation with wrench symbols fx..nz (tool frame: tfx..tnz)."""
    real = {s.name: s for s in wrench_symbols() + wrench_symbols("t")}
    M = trig(m, text)
    return M.xreplace({sp.Symbol(k): v for k, v in real.items()})
IDS = [p.stem for p in SERIAL]
W = wrench_symbols()


def _f(m: SerialModel, M: sp.Matrix):
    return evaluator(M, list(m.q) + list(W), m.spec.parameter_values())


def moment_balance_torques(spec, q: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """Independent of derive's chain: from plain DH (or URDF) frames, a revolute joint balances the
    moment of gamma about its own axis, z . ((p_tool - o_axis) x f + n); a prismatic joint
    the force along its axis, z . f."""
    frames = ref.dh_frames(spec, q)
    p_tool = frames[-1][:3, 3]
    f, n = gamma[:3], gamma[3:]
    tau = []
    for i, j in enumerate(spec.joints):
        # joint i+1 turns about z_i (standard) or z_{i+1} (modified); both origins lie on it.
        # A URDF joint's axis is its own `axis`, unchanged by the motion along it.
        T = frames[i] if spec.convention == "standard" else frames[i + 1]
        z, o = T[:3, 2], T[:3, 3]
        if spec.convention == "urdf":
            u = np.array([float(c) for c in j.axis])
            z = T[:3, :3] @ (u / np.linalg.norm(u))
        sign = -1.0 if j.flip else 1.0
        if j.type == "revolute":
            tau.append(sign * z @ (np.cross(p_tool - o, f) + n))
        else:
            tau.append(sign * z @ f)
    return np.array(tau)


@pytest.mark.parametrize("path", SERIAL, ids=IDS)
def test_two_routes_and_moment_balance_agree(path, rng):
    m = SerialModel(load_spec(str(path)))
    a, b = _f(m, joint_torques(m)), _f(m, joint_torques_by_recursion(m))
    for _ in range(4):
        q = ref.random_q(m.spec, rng)
        gamma = rng.uniform(-5, 5, 6)
        ta, tb = a(*q, *gamma)[:, 0], b(*q, *gamma)[:, 0]
        np.testing.assert_allclose(ta, tb, atol=1e-11, rtol=1e-11)
        np.testing.assert_allclose(ta, moment_balance_torques(m.spec, q, gamma), atol=1e-11)
        # virtual work with a finite-difference Jacobian of plain DH matrices
        np.testing.assert_allclose(ta, ref.fd_jacobian(m.spec, q).T @ gamma, atol=1e-7)


@pytest.mark.parametrize("name", ["planar2r", "planar3r", "anthropomorphic", "polar_rrp",
                                  "scara", "spherical_wrist"])
def test_two_routes_agree_symbolically(name):
    m = model(name)
    diff = joint_torques(m) - joint_torques_by_recursion(m)
    assert all(vanishes(e, m) for e in diff)


def test_seed_000_planar_3r_recursion():
    """Seed 000, 3R applying (f'x, f'y, 0) and n'z given in the tool frame: the link wrenches
    for i = 3, 2, 1 and the torques, identical to the seed's forms."""
    m = model("planar3r")
    fx, fy, _, _, _, nz = wrench_symbols("t")
    rec = inward_recursion(m, (fx, fy, 0), (0, 0, nz))
    env = lambda t: seed(m, t.replace("fx", "tfx").replace("fy", "tfy").replace("nz", "tnz"))  # noqa: E731
    assert identical(sp.Matrix(rec.links[3][0]), env("[fx, fy, 0]"))
    assert identical(sp.Matrix(rec.links[3][1]), env("[0, 0, nz + l3*fy]"))
    assert identical(sp.Matrix(rec.links[2][0]), env("[c3*fx - s3*fy, s3*fx + c3*fy, 0]"))
    assert identical(sp.Matrix(rec.links[2][1]), env("[0, 0, nz + l2*(s3*fx + c3*fy) + l3*fy]"))
    assert identical(sp.Matrix(rec.links[1][0]), env("[c23*fx - s23*fy, s23*fx + c23*fy, 0]"))
    assert identical(sp.Matrix(rec.links[1][1]),
                     env("[0, 0, nz + l1*(s23*fx + c23*fy) + l2*(s3*fx + c3*fy) + l3*fy]"))
    assert identical(rec.tau, env("""[nz + fx*(l1*s23 + l2*s3) + fy*(l1*c23 + l2*c3 + l3),
                                      nz + fx*l2*s3 + fy*(l2*c3 + l3), nz + fy*l3]"""))


def test_seed_000_equation_34_is_j_transpose():
    """Seed 000 (34): tau = [J^T] (fx, fy, 0, 0, 0, nz) with base-frame components. The OCR
    prints the third row's first entry as -l2 s123; J's third column has -l3 s123, as the
    seed's own J (19) and the recursion above say."""
    m = model("planar3r")
    fx, fy, _, _, _, nz = W
    tau = joint_torques(m, sp.Matrix([fx, fy, 0, 0, 0, nz]))
    seed = trig(m, """[[-l1*s1 - l2*s12 - l3*s123, l1*c1 + l2*c12 + l3*c123, 0, 0, 0, 1],
                       [-l2*s12 - l3*s123, l2*c12 + l3*c123, 0, 0, 0, 1],
                       [-l3*s123, l3*c123, 0, 0, 0, 1]]""")
    assert identical(tau, seed * sp.Matrix([fx, fy, 0, 0, 0, nz]))
    # and the recursion from the same base-frame wrench proves equal in the trig ring
    rec = joint_torques_by_recursion(m, sp.Matrix([fx, fy, 0, 0, 0, nz]))
    assert all(vanishes(e, m) for e in rec - tau)


def test_seed_002_example_5_1():
    """tau = [[-l1 s1 - l2 s12, l1 c1 + l2 c12], [-l2 s12, l2 c12]] F; at q = 0,
    tau = ((l1 + l2) Fy, l2 Fy): Fx needs no torque."""
    m = model("planar2r")
    fx, fy = W[0], W[1]
    tau = joint_torques(m, sp.Matrix([fx, fy, 0, 0, 0, 0]))
    seed = trig(m, "[[-a1*s1 - a2*s12, a1*c1 + a2*c12], [-a2*s12, a2*c12]]")
    assert identical(tau, seed * sp.Matrix([fx, fy]))
    at0 = tau.subs({m.q[0]: 0, m.q[1]: 0})
    a1, a2 = m.spec.symbols["a1"], m.spec.symbols["a2"]
    assert identical(at0, sp.Matrix([(a1 + a2) * fy, a2 * fy]))


def test_prismatic_and_flipped_joints_take_force_along_their_axis(rng):
    """Polar RRP: the slide's torque is the force along b2 = (c1 s2, s1 s2, c2)."""
    m = model("polar_rrp")
    tau = joint_torques(m)
    assert identical(sp.Matrix([tau[2]]),
                     sp.Matrix([trig(m, "[c1*s2, s1*s2, c2]").dot(sp.Matrix(W[:3]))]))


def test_bad_wrench_shape():
    m = model("planar2r")
    with pytest.raises(ValueError, match="6 components"):
        joint_torques(m, sp.Matrix([1, 2, 3]))


# -- transforms --------------------------------------------------------------------------------
def _num(m: SerialModel, M: sp.Matrix, q: np.ndarray) -> np.ndarray:
    """One evaluation: substituting numbers is cheaper than compiling a function."""
    values = dict(m.spec.parameter_values())
    values.update({qk: sp.Float(v, 17) for qk, v in zip(m.q, q)})
    return np.array(M.xreplace(values).evalf(17), dtype=float)


@pytest.mark.parametrize("name", ["puma560", "puma560_craig", "scara"])
def test_twist_transform_maps_jacobians_between_frames_and_points(name, rng):
    """J expressed in frame k for the velocity of O_k equals X(tool -> k) J(tool frame, tool
    point); and the dual wrench map keeps tau, so power is frame-independent."""
    m = model(name)
    q = ref.random_q(m.spec, rng)
    J_tool = _num(m, m.jacobian("tool", "tool"), q)
    for k in (0, 2, m.n):
        X = _num(m, frame_twist_transform(m, "tool", k), q)
        np.testing.assert_allclose(X @ J_tool, _num(m, m.jacobian(k, k), q), atol=1e-12)
        Wk = _num(m, frame_wrench_transform(m, "tool", k), q)
        gamma_tool = rng.uniform(-3, 3, 6)
        tau_k = _num(m, m.jacobian(k, k), q).T @ (Wk @ gamma_tool)
        np.testing.assert_allclose(tau_k, J_tool.T @ gamma_tool, atol=1e-12)
        np.testing.assert_allclose(X.T @ Wk, np.eye(6), atol=1e-12)


def test_twist_and_wrench_transform_formulas(rng):
    """Seed 004: v2 = [R^T, -R^T S(r); 0, R^T] v1 and gamma1 = X^T gamma2; checked on a
    rigid body by hand: point velocities and the moment about a shifted point."""
    a, b, c = rng.uniform(-np.pi, np.pi, 3)
    R = np.array(sp.rot_axis3(-a) * sp.rot_axis2(-b) * sp.rot_axis1(-c), dtype=float)
    r = rng.uniform(-1, 1, 3)
    X = np.array(twist_transform(sp.Matrix(R), sp.Matrix(r)), dtype=float)
    v1, w1 = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    v2 = R.T @ (v1 + np.cross(w1, r))                # velocity of O2 = O1 + r, in frame 2
    np.testing.assert_allclose(X @ np.concatenate([v1, w1]), np.concatenate([v2, R.T @ w1]),
                               atol=1e-14)
    f2, n2 = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    Wm = np.array(wrench_transform(sp.Matrix(R), sp.Matrix(r)), dtype=float)
    f1 = R @ f2
    np.testing.assert_allclose(Wm @ np.concatenate([f2, n2]),
                               np.concatenate([f1, R @ n2 + np.cross(r, f1)]), atol=1e-14)
    x = rng.uniform(-1, 1, 3)
    np.testing.assert_allclose(np.array(skew(sp.Matrix(r)), dtype=float) @ x, np.cross(r, x),
                               atol=1e-15)


# -- command line --------------------------------------------------------------------------------
def test_cli_statics_json_reads_back(capsys):
    import json

    from derive.cli.main import main
    m = model("planar3r")
    assert main(["statics", m.spec.path, "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["wrench"] == ["fx", "fy", "fz", "nx", "ny", "nz"] and data["frame"] == "base"
    names = {s.name: s for s in list(m.q) + list(m.spec.symbols.values()) + list(W)}
    back = sp.Matrix([sp.sympify(e, locals=names) for e in data["tau"]])
    assert all(sp.expand(e) == 0 for e in back - joint_torques(m))


def test_cli_statics_tool_frame_prints_the_seed_form(capsys):
    from derive.cli.main import main
    assert main(["statics", model("planar3r").spec.path, "--tool-frame"]) == 0
    out = capsys.readouterr().out
    assert "tau1  = l1*(tfx*s23 + tfy*c23) + l2*(tfx*s3 + tfy*c3) + l3*tfy + tnz" in out
    assert "tau3  = l3*tfy + tnz" in out


def test_the_casadi_reference_chain_is_built_once_per_spec():
    """The kinematics and statics oracles share one casadi chain per spec (the last one)."""
    from derive.codegen.oracles.serial import CasadiChain, casadi_chain
    a, b = load_spec("robots/puma560.yaml"), load_spec("robots/stanford.yaml")
    chain = casadi_chain(a)
    assert isinstance(chain, CasadiChain) and casadi_chain(a) is chain
    other = casadi_chain(b)
    assert other is not chain and casadi_chain(b) is other
    assert casadi_chain(a) is not chain        # only the last spec is kept
