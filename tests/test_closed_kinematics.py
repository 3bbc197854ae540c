"""Every closed-chain robot: K, K*, J, J* and J_eq against independent numeric routes.

* K and K* against central differences of eta, at random configurations on and off the
  constraint manifold;
* the linear rows of J and J* against differences of the output point, the angular rows against
  differences of the output body's orientation built numerically from its points (or its rpy,
  or its chain's forward kinematics);
* on the manifold, J_eq from a linear solve against (a) differences of the output along the
  manifold's tangent, where eta stays zero to second order, and (b) differences along a path
  that re-solves the passive variables by Newton at every step;
* the symbolic J_eq (adjugate over det K*) and the factored det K* against plain numerics.
"""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from closed_helpers import ROBOTS, central_difference, close, model
from conftest import robot_specs

from derive.kinematics import closed_solve as solve
from derive.kinematics.numeric import evaluator
from derive.simplify.trig import product
from derive.spec.load import load_spec

CLOSED = [p.stem for p in robot_specs("closed_chain")]


def test_every_mechanism_of_issue_5_is_in_robots():
    assert {"four_bar", "rps3", "stewart_gough", "five_bar", "planar_3rrr",
            "delta"} <= set(CLOSED)


def _off_manifold(m, rng):
    theta0, phi0 = solve.home_configuration(m)
    return (theta0 + 0.3 * rng.uniform(-1, 1, m.n), phi0 + 0.3 * rng.uniform(-1, 1, m.m))


@pytest.mark.parametrize("name", CLOSED)
def test_K_and_Kstar_are_the_derivatives_of_eta(name, rng):
    m = model(name)
    for _ in range(3):
        theta, phi = _off_manifold(m, rng)
        eta_t = lambda t: m.numeric("eta", t, phi).ravel()  # noqa: E731
        eta_p = lambda p: m.numeric("eta", theta, p).ravel()  # noqa: E731
        assert close(m.numeric("K", theta, phi), central_difference(eta_t, theta))
        assert close(m.numeric("Kstar", theta, phi), central_difference(eta_p, phi))
        assert m.Kstar.shape == (m.m, m.m)


def _frame(m, theta, phi):
    return solve.output_frame(m, theta, phi)


def _angular_difference(m, theta, phi, wrt: str) -> np.ndarray:
    """Columns of vee(dR R^T) by central differences of the numerically built frame."""
    R = _frame(m, theta, phi)
    x0 = theta if wrt == "theta" else phi
    cols = []
    for k in range(len(x0)):
        h = 1e-6 * max(1.0, abs(x0[k]))
        e = np.zeros(len(x0))
        e[k] = h
        if wrt == "theta":
            Rp, Rm = _frame(m, theta + e, phi), _frame(m, theta - e, phi)
        else:
            Rp, Rm = _frame(m, theta, phi + e), _frame(m, theta, phi - e)
        W = (Rp - Rm) / (2 * h) @ R.T
        cols.append([W[2, 1], W[0, 2], W[1, 0]])
    return np.array(cols).T


@pytest.mark.parametrize("name", CLOSED)
def test_J_and_Jstar_are_the_output_twist_per_rate(name, rng):
    m = model(name)
    for _ in range(3):
        theta, phi = _off_manifold(m, rng)
        J, Js = m.numeric("J", theta, phi), m.numeric("Jstar", theta, phi)
        point_t = lambda t: solve.output_point(m, t, phi)  # noqa: E731
        point_p = lambda p: solve.output_point(m, theta, p)  # noqa: E731
        assert close(J[:3], central_difference(point_t, theta))
        assert close(Js[:3], central_difference(point_p, phi))
        if m.angular_defined:
            assert close(J[3:], _angular_difference(m, theta, phi, "theta"), rtol=1e-5)
            assert close(Js[3:], _angular_difference(m, theta, phi, "phi"), rtol=1e-5)
        else:
            assert not J[3:].any() and not Js[3:].any()
            assert "zero" in m.angular_note


@pytest.mark.parametrize("name", CLOSED)
def test_Jeq_moves_the_output_along_the_constraint_manifold(name, rng):
    m = model(name)
    for theta, phi in solve.sample_configurations(m, rng, 3):
        Jeq, status = solve.jacobian_eq(m, theta, phi)
        assert status == solve.OK
        rates = solve.passive_rates(m, theta, phi)
        for k in range(m.n):
            dt = np.zeros(m.n)
            dt[k] = 1.0
            dp = rates @ dt
            h = 1e-5
            # the tangent keeps eta zero to second order ...
            drift = np.abs(m.numeric("eta", theta + h * dt, phi + h * dp)).max()
            assert drift < 1e-7
            # ... and the output moves along it as J_eq says
            v = (solve.output_point(m, theta + h * dt, phi + h * dp)
                 - solve.output_point(m, theta - h * dt, phi - h * dp)) / (2 * h)
            assert close(v, Jeq[:3, k], rtol=1e-6)


@pytest.mark.parametrize("name", CLOSED)
def test_Jeq_matches_a_path_that_resolves_the_passive_variables(name, rng):
    m = model(name)
    for theta, phi in solve.sample_configurations(m, rng, 3):
        Jeq, status = solve.jacobian_eq(m, theta, phi)
        assert status == solve.OK
        assert close(Jeq, solve.jacobian_eq_by_resolving(m, theta, phi), rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("name", [n for n in CLOSED if load_spec(str(ROBOTS / f"{n}.yaml")).m <= 3])
def test_symbolic_Jeq_and_factored_det_Kstar_match_numerics(name, rng):
    m = model(name)
    sym = m.Jeq_symbolic
    assert sym is not None
    N, d = sym
    # the compiled evaluator (derive/kinematics/numeric.py, checked against sympy in
    # test_numeric): lambdify prints the rps3's adjugate for most of a CPU second
    f = evaluator(N / d, list(m.variables), m.parameter_values())
    const, factors = m.det_Kstar
    g = evaluator(sp.Matrix([product(const, factors)]), list(m.variables), m.parameter_values())
    for theta, phi in solve.sample_configurations(m, rng, 3):
        Jeq, _ = solve.jacobian_eq(m, theta, phi)
        assert close(f(*theta, *phi), Jeq)
        assert np.isclose(g(*theta, *phi)[0, 0], np.linalg.det(m.numeric("Kstar", theta, phi)),
                          rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("name", CLOSED)
def test_solve_passive_recovers_a_perturbed_configuration(name, rng):
    m = model(name)
    for theta, phi in solve.sample_configurations(m, rng, 2):
        sol = solve.solve_passive(m, theta, phi + 0.02 * rng.uniform(-1, 1, m.m))
        assert sol.status == solve.OK
        assert np.allclose(sol.phi, phi, atol=1e-9)
        assert np.abs(m.numeric("eta", theta, sol.phi)).max() <= solve.TOLERANCE


FIVE_BAR_LINK_BODY = (ROBOTS / "five_bar.yaml").read_text().replace(
    "  point: left                   # the tip; no output body, so rows wx, wy, wz are zero",
    "  point: left\n  body: left")


def test_a_chain_as_output_body(tmp_path, rng):
    """output.body naming a chain: the angular rows are that chain's (its distal link)."""
    path = tmp_path / "five_bar_body.yaml"
    path.write_text(FIVE_BAR_LINK_BODY)
    from derive.kinematics.closed import ClosedChainModel
    m = ClosedChainModel(load_spec(str(path)))
    assert m.angular_defined and "chain 'left'" in m.angular_note
    for theta, phi in solve.sample_configurations(m, rng, 2):
        J, Js = m.numeric("J", theta, phi), m.numeric("Jstar", theta, phi)
        assert np.allclose(J[5], [1, 0]) and np.allclose(Js[5], [1, 0])   # wz = theta1' + phi1'
        assert close(J[3:], _angular_difference(m, theta, phi, "theta"), rtol=1e-5)
        Jeq, _ = solve.jacobian_eq(m, theta, phi)
        assert close(Jeq, solve.jacobian_eq_by_resolving(m, theta, phi), rtol=1e-6, atol=1e-6)
