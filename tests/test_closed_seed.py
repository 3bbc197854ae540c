"""Seed 000's closed chains, reproduced: the four-bar's K and K*, the 3-RPS's loop-closure
equations, det K*, [J_V], [J_V*], direct kinematics, [J_V]_eq and [J_w]_eq tables and the gain
singularity data, and the Stewart-Gough force matrix in the vertical-leg configuration.

The seed's print errors are checked as such: its [J_w] and [J_w*] tables satisfy
[J_w]_eq = [J_w] - [J_w*] K*^-1 K only with three minus signs restored; "eigenvalues" of the
two-DOF gain example are singular values; the velocity-ellipsoid values do not follow.
"""
from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
import sympy as sp
from closed_helpers import model

from derive.analysis import closed_statics as statics
from derive.analysis.singularities import closed as singularities
from derive.kinematics import closed_solve as solve
from derive.kinematics.closed import ClosedChainModel
from derive.simplify.trig import product, ring_normal
from derive.spec.load import load_spec

ISSUE_FOUR_BAR = """\
name: four_bar
kind: closed_chain
parameters: {l0: 1.0, l1: 0.4, l2: 1.0, l3: 0.8}
actuated: [theta1]
passive: [phi1, phi2]
constraints:                    # eta(theta, phi) = 0, one expression per equation
  - l1*cos(theta1) + l2*cos(theta1 + phi2) - l0 - l3*cos(phi1)
  - l1*sin(theta1) + l2*sin(theta1 + phi2) - l3*sin(phi1)
points:                         # named points, [x, y, z] expressions of theta and phi
  tip: [l1*cos(theta1) + l2*cos(theta1 + phi2), l1*sin(theta1) + l2*sin(theta1 + phi2), 0]
output:
  point: tip                    # the point whose linear velocity forms rows vx, vy, vz
"""

S = sp.sin
C = sp.cos


def _syms(m: ClosedChainModel, *names: str):
    table = {s.name: s for s in list(m.variables) + list(m.spec.symbols.values())}
    return [table[n] for n in names]


def _same(a: sp.Matrix, b: sp.Matrix) -> bool:
    return a.shape == b.shape and all(ring_normal(x - y) == 0 for x, y in zip(a, b))


def test_the_issue_four_bar_loads_and_gives_the_seed_K_and_Kstar(tmp_path):
    path = tmp_path / "four_bar.yaml"
    path.write_text(ISSUE_FOUR_BAR)
    m = ClosedChainModel(load_spec(str(path)))
    t1, p1, p2, l1, l2, l3 = _syms(m, "theta1", "phi1", "phi2", "l1", "l2", "l3")
    K = sp.Matrix([-l1 * S(t1) - l2 * S(t1 + p2), l1 * C(t1) + l2 * C(t1 + p2)])
    Ks = sp.Matrix([[l3 * S(p1), -l2 * S(t1 + p2)], [-l3 * C(p1), l2 * C(t1 + p2)]])
    assert m.K == K                      # structurally, as the seed prints them
    assert m.Kstar == Ks
    assert _same(m.K, model("four_bar").K)
    # det K* = -l2 l3 sin(theta1 + phi2 - phi1): gain when coupler and rocker align
    assert ring_normal(product(*m.det_Kstar) + l2 * l3 * S(t1 + p2 - p1)) == 0


FOUR_BAR_CHAINS = """\
name: four_bar_chains
kind: closed_chain
parameters: {l0: 1.0, l1: 0.4, l2: 1.0, l3: 0.8}
actuated: [theta1]
passive: [phi1, phi2]
chains:
  crank:      # O1 -> O2 -> O3
    convention: standard
    joints:
      - {type: revolute, var: theta1, a: l1, alpha: 0, d: 0}
      - {type: revolute, var: phi2, a: l2, alpha: 0, d: 0}
  rocker:     # O4 -> O3
    convention: modified
    base: {xyz: [l0, 0, 0]}
    joints:
      - {type: revolute, var: phi1, a: 0, alpha: 0, d: 0}
    tool: {xyz: [l3, 0, 0]}
constraints:
  - {coincide: [crank, rocker], axes: [x, y]}
output:
  point: crank
"""


def test_four_bar_from_two_dh_chains_gives_the_seed_equations(tmp_path):
    path = tmp_path / "four_bar_chains.yaml"
    path.write_text(FOUR_BAR_CHAINS)
    m = ClosedChainModel(load_spec(str(path)))
    seed = model("four_bar")
    names = {s.name: s for s in list(seed.variables) + list(seed.spec.symbols.values())}
    rename = {s: names[s.name] for s in list(m.variables) + list(m.spec.symbols.values())}
    assert _same(m.eta.xreplace(rename), seed.eta)
    assert _same(m.J.xreplace(rename), seed.J)
    assert _same(m.Jstar.xreplace(rename), seed.Jstar)


FOUR_BAR_ONE_CHAIN = """\
name: four_bar_loop
kind: closed_chain
parameters: {l0: 1.0, l1: 0.4, l2: 1.0, l3: 0.8}
actuated: [theta1]
passive: [phi2, psi3]
chains:
  loop:       # O1 -> O2 -> O3 -> back to the ground pivot O4
    convention: standard
    joints:
      - {type: revolute, var: theta1, a: l1, alpha: 0, d: 0}
      - {type: revolute, var: phi2, a: l2, alpha: 0, d: 0}
      - {type: revolute, var: psi3, a: l3, alpha: 0, d: 0}
points:
  O4: [l0, 0, 0]
  O3: [l1*cos(theta1) + l2*cos(theta1 + phi2), l1*sin(theta1) + l2*sin(theta1 + phi2), 0]
constraints:
  - {coincide: [loop, O4], axes: [x, y]}
output:
  point: O3
"""


def test_a_chain_closed_back_on_the_base_gives_the_same_equivalent_jacobian(tmp_path, rng):
    path = tmp_path / "four_bar_loop.yaml"
    path.write_text(FOUR_BAR_ONE_CHAIN)
    loop = ClosedChainModel(load_spec(str(path)))
    seed = model("four_bar")
    for theta, phi in solve.sample_configurations(seed, rng, 3):
        # the loop's third joint angle: rocker direction phi1 seen from the coupler
        psi3 = phi[0] + np.pi - theta[0] - phi[1]
        q = (theta, np.array([phi[1], psi3]))
        assert np.abs(loop.numeric("eta", *q)).max() < 1e-12
        Jl, sl = solve.jacobian_eq(loop, *q)
        Js, ss = solve.jacobian_eq(seed, theta, phi)
        assert sl == ss == solve.OK
        assert np.allclose(Jl, Js, atol=1e-10)


# -- 3-RPS ----------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def rps():
    return model("rps3")


def _unit_base(m: ClosedChainModel, M: sp.Matrix) -> sp.Matrix:
    return M.xreplace({m.spec.symbols["rb"]: 1})


def test_rps3_loop_closure_equations_come_out_of_the_geometry(rps):
    l1, l2, l3, c1, c2, c3 = _syms(rps, "l1", "l2", "l3", "theta1", "theta2", "theta3")
    a = rps.spec.symbols["a"]

    def eta(li, lj, ti, tj):
        return (3 - 3 * a ** 2 + li ** 2 + lj ** 2 + li * lj * C(ti) * C(tj)
                - 2 * li * lj * S(ti) * S(tj) - 3 * li * C(ti) - 3 * lj * C(tj))
    seed = sp.Matrix([eta(l1, l2, c1, c2), eta(l2, l3, c2, c3), eta(l3, l1, c3, c1)])
    assert _unit_base(rps, rps.eta) == sp.expand(seed)


def test_rps3_det_Kstar_is_the_seeds(rps):
    l1, l2, l3, t1, t2, t3 = _syms(rps, "l1", "l2", "l3", "theta1", "theta2", "theta3")
    s1, s2, s3, c1, c2, c3 = S(t1), S(t2), S(t3), C(t1), C(t2), C(t3)
    seed = ((3 * l1 * s1 - l1 * l2 * s1 * c2 - 2 * l1 * l2 * c1 * s2)
            * (3 * l2 * s2 - l2 * l3 * s2 * c3 - 2 * l2 * l3 * c2 * s3)
            * (3 * l3 * s3 - l1 * l3 * c1 * s3 - 2 * l1 * l3 * s1 * c3)
            + (3 * l1 * s1 - l1 * l3 * s1 * c3 - 2 * l1 * l3 * c1 * s3)
            * (3 * l2 * s2 - l1 * l2 * c1 * s2 - 2 * l1 * l2 * s1 * c2)
            * (3 * l3 * s3 - l2 * l3 * c2 * s3 - 2 * l2 * l3 * s2 * c3))
    det = product(*rps.det_Kstar).xreplace({rps.spec.symbols["rb"]: 1})
    assert ring_normal(det - seed) == 0
    # printed as l1 l2 l3 times the seed's sum of two products, not its expansion
    factors = [f for f, _ in rps.det_Kstar[1]]
    assert factors[:3] == [l1, l2, l3] and isinstance(factors[3], sp.Add)
    assert len(factors[3].args) == 2


def test_rps3_JV_and_JV_star_are_the_seeds(rps):
    l1, l2, l3, t1, t2, t3 = _syms(rps, "l1", "l2", "l3", "theta1", "theta2", "theta3")
    r = sp.sqrt(3) / 2
    half = sp.Rational(1, 2)
    JV = sp.Matrix([[-C(t1), half * C(t2), half * C(t3)], [0, -r * C(t2), r * C(t3)],
                    [S(t1), S(t2), S(t3)]]) / 3
    JVs = sp.Matrix([[l1 * S(t1), -half * l2 * S(t2), -half * l3 * S(t3)],
                     [0, r * l2 * S(t2), -r * l3 * S(t3)],
                     [l1 * C(t1), l2 * C(t2), l3 * C(t3)]]) / 3
    assert sp.expand(rps.J[:3, :] - JV) == sp.zeros(3, 3)
    assert sp.expand(rps.Jstar[:3, :] - JVs) == sp.zeros(3, 3)


@pytest.mark.parametrize("lengths,guess,printed", [
    ((2 / 3, 3 / 5, 3 / 4), (0.7, 0.3, 0.8), (0.7593, 0.2851, 0.8028)),
    ((0.5, 1.0, 2.0), (0.45, 0.7, 0.3), (0.4, 0.7535, 0.2402)),
])
def test_rps3_direct_kinematics(rps, lengths, guess, printed):
    sol = solve.solve_passive(rps, lengths, guess)
    assert sol.status == solve.OK
    assert np.allclose(sol.phi, printed, atol=6e-5)


SEED_JV_EQ = np.array([[-0.2313, 0.5372, 0.0114], [0.0722, -0.6758, 0.1951],
                       [1.1765, -1.6830, 0.9223]])
SEED_JW_EQ = np.array([[2.1409, -6.4331, 0.4665], [0.0072, -4.1216, 1.6048],
                       [0.1565, 0.4570, -0.3285]])
SEED_JW = np.array([[-1.4147, 1.3103, 1.6929], [0.2092, 0.7130, 0.8537],
                    [-1.3628, -0.1286, 0.6743]])
SEED_JW_STAR = np.array([[0.6682, 0.8774, -0.3316], [-1.6372, 0.4175, 0.1672],
                         [1.4206, 0.0226, 0.1321]])
LENGTHS = np.array([2 / 3, 3 / 5, 3 / 4])


def _first_configuration(m):
    sol = solve.solve_passive(m, LENGTHS, (0.7593, 0.2851, 0.8028))
    assert sol.status == solve.OK
    return LENGTHS, sol.phi


def test_rps3_equivalent_jacobian_tables(rps):
    theta, phi = _first_configuration(rps)
    Jeq, status = solve.jacobian_eq(rps, theta, phi)
    assert status == solve.OK
    assert np.abs(Jeq[:3] - SEED_JV_EQ).max() < 6e-5
    assert np.abs(Jeq[3:] - SEED_JW_EQ).max() < 6e-5


def test_rps3_angular_tables_need_three_signs_restored(rps):
    theta, phi = _first_configuration(rps)
    M = solve.passive_rates(rps, theta, phi)          # -K*^-1 K
    fits = []
    for k in range(4):
        for flips in itertools.combinations(range(18), k):
            entries = np.concatenate([SEED_JW.ravel(), SEED_JW_STAR.ravel()])
            entries[list(flips)] *= -1
            Jw, Jws = entries[:9].reshape(3, 3), entries[9:].reshape(3, 3)
            if np.abs(Jw + Jws @ M - SEED_JW_EQ).max() < 2e-3:
                fits.append(flips)
    # J_w[0,2], J_w[2,2] and J_w*[2,2] lost their minus signs, and nothing else fits
    assert fits == [(2, 8, 17)]


def test_rps3_angular_rows_depend_on_the_frame_but_Jw_eq_does_not(rps):
    theta, phi = _first_configuration(rps)
    other = ClosedChainModel(dataclasses.replace(
        rps.spec, output=dataclasses.replace(rps.spec.output, body=("leg2", "leg3", "leg1"))))
    assert np.abs(other.numeric("J", theta, phi)[3:] - rps.numeric("J", theta, phi)[3:]).max() \
        > 0.05
    a, _ = solve.jacobian_eq(rps, theta, phi)
    b, _ = solve.jacobian_eq(other, theta, phi)
    assert np.allclose(a, b, atol=1e-12)


GAIN_AT = dict(l1=0.575, l2=0.483, l3=0.544, theta1=-0.3441, theta2=-0.0138, theta3=0.2320)


def _at(m, values):
    theta = np.array([values[v.name] for v in m.spec.actuated])
    phi = np.array([values[v.name] for v in m.spec.passive])
    return theta, phi


def test_rps3_gain_singularity_eigen_data(rps):
    theta, phi = _at(rps, GAIN_AT)
    Ks = rps.numeric("Kstar", theta, phi)
    w, V = np.linalg.eig(Ks)
    order = np.argsort(w.real)
    assert np.allclose(w.real[order], [-0.5565, 0.0, 0.4509], atol=5e-4)
    seed_vectors = np.array([[-0.8098, 0.3571, -0.4656], [-0.3109, -0.8743, -0.3727],
                             [-0.0877, -0.4781, -0.8739]])
    for vec, seed in zip(V.real[:, order].T, seed_vectors):
        assert min(np.abs(vec - seed).max(), np.abs(vec + seed).max()) < 5e-4
    # gained velocity of the centroid: the columns of J_V* the seed prints, times the null vector
    JVs = rps.numeric("Jstar", theta, phi)[:3]
    seed_cols = np.array([[-0.0647, 0, 0.1804], [0.0011, -0.0019, 0.1610],
                          [-0.0208, -0.0361, 0.1763]]).T
    assert np.abs(JVs - seed_cols).max() < 3e-4
    c = singularities.classify(rps, theta, phi, ["vx", "vy", "vz"])
    assert c.kinds == ["gain"] and len(c.null_passive) == 1
    null = c.null_passive[0]
    assert min(np.abs(null - seed_vectors[1]).max(), np.abs(null + seed_vectors[1]).max()) < 5e-4
    assert np.allclose(c.gained_velocity[0][:3], JVs @ null)


def _gain_point_near(m, l_fixed, guess):
    """Solve eta = 0 and det K* = 0 for (l3, theta) with l1, l2 fixed (Newton, FD)."""
    def F(x):
        theta = np.array([*l_fixed, x[0]])
        return np.concatenate([m.numeric("eta", theta, x[1:]).ravel(),
                               [np.linalg.det(m.numeric("Kstar", theta, x[1:]))]])
    x = np.array(guess, dtype=float)
    for _ in range(30):
        f = F(x)
        if np.abs(f).max() < 1e-13:
            break
        Jf = np.array([(F(x + h) - F(x - h)) / 2e-7 for h in np.eye(4) * 1e-7]).T
        x = x - np.linalg.solve(Jf, f)
    return np.array([*l_fixed, x[0]]), x[1:]


def test_rps3_gain_configuration_lies_near_an_exact_gain_singularity(rps):
    theta, phi = _gain_point_near(rps, (0.575, 0.483), (0.544, -0.3441, -0.0138, 0.2320))
    assert abs(theta[2] - 0.544) < 2e-3 and np.abs(phi - [-0.3441, -0.0138, 0.2320]).max() < 0.02
    c = singularities.classify(rps, theta, phi, ["vx", "vy", "vz"], tol=1e-8)
    assert "gain" in c.kinds and c.residual < 1e-12


def test_rps3_two_dof_gain_eigenvalues_are_singular_values(rps):
    theta, phi = _at(rps, dict(l1=1.9363, l2=2.9998, l3=1.9363, theta1=1.3096, theta2=0.9817,
                               theta3=1.3096))
    Ks = rps.numeric("Kstar", theta, phi)
    sv = np.linalg.svd(Ks, compute_uv=False)
    assert abs(sv[0] - 3.9680) < 5e-4 and sv[1] < 1e-3 and sv[2] < 1e-3
    assert abs(np.abs(np.linalg.eigvals(Ks)).max() - 3.9680) > 1.0   # not eigenvalues
    c = singularities.classify(rps, theta, phi, ["vx", "vy", "vz"])
    assert c.kinds == ["gain"] and len(c.null_passive) == 2


def test_rps3_seed_loss_point_is_a_constraint_singularity(rps):
    """det [J_V]_eq = 0 at (0.5, 1, 1.971): there det K* and det K vanish together and
    rank [K K*] = 2, so J_eq is a limit along the branch, which changes sign there."""
    printed = dict(l1=0.5, l2=1.0, l3=1.9710, theta1=1.1691, theta2=0.4781, theta3=0.2355)
    theta, phi = _gain_point_near(rps, (0.5, 1.0), (1.971, 1.1691, 0.4781, 0.2355))
    assert abs(theta[2] - 1.9711) < 1e-4 and np.abs(phi - [1.1690, 0.4782, 0.2356]).max() < 1e-4
    sv = np.linalg.svd(np.hstack([rps.numeric("K", theta, phi), rps.numeric("Kstar", theta, phi)]),
                       compute_uv=False)
    assert sv[-1] < 1e-6 * sv[0]
    assert abs(np.linalg.det(rps.numeric("K", theta, phi))) < 1e-6
    dets = []
    phi_b = np.array([1.1681, 0.4798, 0.2327])
    for l3 in (1.968, 1.970, 1.972, 1.974):
        sol = solve.solve_passive(rps, (0.5, 1.0, l3), phi_b)
        assert sol.status == solve.OK
        Jeq, _ = solve.jacobian_eq(rps, (0.5, 1.0, l3), sol.phi)
        dets.append(np.linalg.det(Jeq[:3]))
        phi_b = sol.phi
    assert dets[0] > 0 and dets[1] > 0 and dets[2] < 0 and dets[3] < 0
    c = singularities.classify(rps, *_at(rps, printed), ["vx", "vy", "vz"])
    assert c.kinds == ["constraint", "gain", "loss"]


def test_rps3_printed_velocity_ellipsoid_does_not_follow_from_the_model(rps):
    sol = solve.solve_passive(rps, (0.5, 1.0, 2.0), (0.4, 0.7535, 0.2402))
    Jeq, _ = solve.jacobian_eq(rps, (0.5, 1.0, 2.0), sol.phi)
    sv = np.linalg.svd(Jeq[:3], compute_uv=False)
    assert np.allclose(sv, [2.3429, 0.5645, 0.2980], atol=2e-4)
    printed = np.array([0.3724, 0.3162, 0.2031])
    assert np.abs(sv - printed).max() > 0.05 and np.abs(np.sort(1 / sv)[::-1] - printed).max() > 0.05


# -- Stewart-Gough --------------------------------------------------------------------------
def _regular_same_size(m):
    params = dict(m.spec.parameters)
    params.update(rp=params["rb"], beta_b=sp.pi / 6, beta_p=sp.pi / 6)
    return ClosedChainModel(dataclasses.replace(m.spec, parameters=params))


def test_stewart_vertical_legs_force_matrix_rank():
    seed = _regular_same_size(model("stewart_gough"))
    h = 0.8
    theta = np.full(6, h)
    phi = np.array([0, 0, h, 0, 0, 0.0])
    assert np.abs(seed.numeric("eta", theta, phi)).max() < 1e-14
    H = statics.force_matrix_numeric(seed, theta, phi)
    zero_rows = [i for i in range(6) if np.abs(H[i]).max() < 1e-14]
    assert zero_rows == [0, 1, 5]                   # Fx, Fy and Mz cannot be resisted
    assert np.linalg.matrix_rank(H) == 3
    gF = H[:3].T @ H[:3]
    assert np.linalg.matrix_rank(gF) == 1           # only vertical forces
    c = singularities.classify(seed, theta, phi, list(singularities.ROWS))
    assert "gain" in c.kinds and len(c.null_passive) == 3


def test_regular_hexagons_are_architecture_singular_and_the_default_is_not(rng):
    default = model("stewart_gough")
    seed = _regular_same_size(default)
    theta0, phi0 = solve.home_configuration(default)
    for _ in range(3):
        phi = phi0 + np.concatenate([0.1 * rng.uniform(-1, 1, 3), 0.2 * rng.uniform(-1, 1, 3)])
        for m, singular in ((seed, True), (default, False)):
            # leg lengths that assemble this pose
            P = {leg.length: np.linalg.norm(
                m.point_numeric(leg.platform_point)(*theta0, *phi).ravel()
                - m.point_numeric(leg.base_point)(*theta0, *phi).ravel())
                for leg in statics.legs(m)}
            theta = np.array([P[s] for s in m.theta])
            assert np.abs(m.numeric("eta", theta, phi)).max() < 1e-12
            H = statics.force_matrix_numeric(m, theta, phi)
            assert (abs(np.linalg.det(H)) < 1e-12) == singular
