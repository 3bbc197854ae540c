"""Statics of closed chains: tau = J_eq^T F, the Stewart-Gough force matrix H and its relation
to J_eq, and the four-bar's gain singularity as a force singularity of its truss."""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from closed_helpers import model
from conftest import robot_specs

from derive.analysis import closed_statics as statics
from derive.kinematics import closed_solve as solve
from derive.simplify.trig import product, ring_normal

CLOSED = [p.stem for p in robot_specs("closed_chain")]


@pytest.mark.parametrize("name", CLOSED)
def test_actuator_forces_balance_the_wrench_by_virtual_work(name, rng):
    """tau . dtheta = F . dX along a path that re-solves the passive variables."""
    m = model(name)
    for theta, phi in solve.sample_configurations(m, rng, 2):
        F = rng.normal(size=6)
        tau, status = statics.actuator_forces(m, theta, phi, F)
        assert status == solve.OK
        dX = solve.jacobian_eq_by_resolving(m, theta, phi)
        assert np.allclose(tau, dX.T @ F, rtol=1e-6, atol=1e-6)


def test_force_matrix_is_the_inverse_transpose_of_Jeq(rng):
    m = model("stewart_gough")
    for theta, phi in solve.sample_configurations(m, rng, 3):
        H = statics.force_matrix_numeric(m, theta, phi)
        Jeq, _ = solve.jacobian_eq(m, theta, phi)
        p = solve.output_point(m, theta, phi)
        Hp = statics.wrench_transform_to_point(p) @ H
        assert np.allclose(Hp @ Jeq.T, np.eye(6), atol=1e-9)
        # two routes to the leg forces for a wrench at the platform origin
        F = rng.normal(size=6)
        tau, _ = statics.actuator_forces(m, theta, phi, F)
        assert np.allclose(np.linalg.solve(Hp, F), tau, atol=1e-9)
        # the columns are unit leg directions with their moments about the base origin
        for leg, col in zip(statics.legs(m), H.T):
            b = m.point_numeric(leg.base_point)(*theta, *phi).ravel()
            assert np.isclose(np.linalg.norm(col[:3]), 1.0)
            assert np.allclose(col[3:], np.cross(b, col[:3]))


def test_force_matrix_needs_prismatic_legs():
    assert statics.force_matrix(model("rps3")) is None      # legs end in a triangle, not legs
    assert statics.force_matrix(model("four_bar")) is None
    assert statics.force_matrix(model("stewart_gough")).shape == (6, 6)


def test_symbolic_actuator_forces_are_Jeq_transposed(rng):
    m = model("four_bar")
    T = statics.actuator_forces_symbolic(m)
    f = sp.lambdify(list(m.variables), T.xreplace(m.parameter_values()), "numpy")
    for theta, phi in solve.sample_configurations(m, rng, 2):
        Jeq, _ = solve.jacobian_eq(m, theta, phi)
        assert np.allclose(np.array(f(*theta, *phi), dtype=float), Jeq.T)


def test_four_bar_gain_singularity_is_the_force_singularity_of_its_truss():
    """With theta1 locked the coupler and rocker form a truss at O3; its force matrix is
    [u2 u3] (unit vectors along links 2 and 3) and det K* = l2 l3 det [u2 u3] (seed 000)."""
    m = model("four_bar")
    t1, p1, p2 = m.variables
    l2, l3 = m.spec.symbols["l2"], m.spec.symbols["l3"]
    u2 = sp.Matrix([sp.cos(t1 + p2), sp.sin(t1 + p2)])
    u3 = sp.Matrix([sp.cos(p1), sp.sin(p1)])
    truss = u2.row_join(u3)
    assert ring_normal(product(*m.det_Kstar) - l2 * l3 * truss.det()) == 0
