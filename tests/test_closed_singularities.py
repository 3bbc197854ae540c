"""Closed-chain singularities: every printed factor really is singular where it vanishes, the
classification of exact gain, loss and constraint configurations, and the command's output."""
from __future__ import annotations

import functools
import json
import pathlib

import numpy as np
import pytest
import sympy as sp
from closed_helpers import model

from derive.analysis.singularities import closed as S
from derive.cli.main import main
from derive.kinematics import closed_solve as solve

ROBOTS = pathlib.Path(__file__).resolve().parent.parent / "robots"
SMALL = ["four_bar", "five_bar", "delta", "planar_3rrr"]


@functools.lru_cache(maxsize=None)
def _lambdified(m, name):
    """sympy's lambdify of the model's matrix ``name`` over its variables and its geometry
    symbols, once per model and matrix (each point used to print it again)."""
    symbols = list(m.spec.symbols.values())
    return symbols, sp.lambdify(list(m.variables) + symbols, getattr(m, name))


def _numeric(m, name, point):
    theta = [point[s] for s in m.theta]
    phi = [point[s] for s in m.phi]
    symbols, f = _lambdified(m, name)
    return np.array(f(*theta, *phi, *(point[s] for s in symbols)), dtype=float)


@pytest.mark.parametrize("name", SMALL)
def test_every_gain_factor_makes_Kstar_singular(name):
    m = model(name)
    cond = S.gain_condition(m)
    zeros = S._ZeroSets(m)
    assert cond.factors
    for f in cond.factors:
        points = zeros.samples(f.expression)
        assert points, f.expression
        for point in points:
            sv = np.linalg.svd(_numeric(m, "Kstar", point), compute_uv=False)
            assert sv[-1] <= 1e-8 * max(sv[0], 1.0), (f.expression, sv)


@pytest.mark.parametrize("name", SMALL)
def test_every_loss_factor_drops_the_rank_of_the_bordered_matrix(name):
    m = model(name)
    rows = S.default_rows(m)
    cond = S.loss_condition(m, rows)
    assert cond.available and cond.factors
    idx = [S.ROWS.index(r) for r in rows]
    zeros = S._ZeroSets(m)
    for f in cond.factors:
        for point in zeros.samples(f.expression):
            B = np.vstack([np.hstack([_numeric(m, "Kstar", point), _numeric(m, "K", point)]),
                           np.hstack([_numeric(m, "Jstar", point)[idx],
                                      _numeric(m, "J", point)[idx]])])
            # all n x n row choices: the rank of J_eq,R is below n
            sv = np.linalg.svd(B, compute_uv=False)
            assert sv[m.m + m.n - 1] <= 1e-7 * max(sv[0], 1.0), (f.expression, sv)


def test_four_bar_toggle_position_is_a_loss_singularity():
    """Crank and coupler aligned (phi2 = 0): the crank's rate moves nothing."""
    m = model("four_bar")
    l0, l1, l2, l3 = (float(m.spec.parameters[k]) for k in ("l0", "l1", "l2", "l3"))
    c = ((l1 + l2) ** 2 - l0 ** 2 - l3 ** 2) / (2 * l0 * l3)
    phi1 = np.arccos(c)
    o3 = np.array([l0 + l3 * np.cos(phi1), l3 * np.sin(phi1)])
    theta = np.array([np.arctan2(o3[1], o3[0])])
    phi = np.array([phi1, 0.0])
    assert np.abs(m.numeric("eta", theta, phi)).max() < 1e-12
    c = S.classify(m, theta, phi, ["vx", "vy"], tol=1e-9)
    assert c.kinds == ["loss"]
    assert np.allclose(np.abs(c.lost_motions[0]), [1.0])
    Jeq, _ = solve.jacobian_eq(m, theta, phi)
    assert np.abs(Jeq).max() < 1e-12


def test_five_bar_distal_links_aligned_is_a_gain_singularity():
    """Distal links stretched into one line (|E1 - E2| = 2 l2): with both motors locked the
    tip can still move across that line."""
    m = model("five_bar")
    d, l1, l2 = (float(m.spec.parameters[k]) for k in ("d", "l1", "l2"))
    t1 = 2 * np.pi / 3
    e1 = np.array([-d / 2 + l1 * np.cos(t1), l1 * np.sin(t1)])

    def gap(t2):
        e2 = np.array([d / 2 + l1 * np.cos(t2), l1 * np.sin(t2)])
        return np.linalg.norm(e1 - e2) - 2 * l2
    lo, hi = 0.0, np.pi / 2            # gap(lo) > 0 > gap(hi) for this geometry
    assert gap(lo) > 0 > gap(hi)
    for _ in range(100):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if gap(mid) > 0 else (lo, mid)
    t2 = (lo + hi) / 2
    e2 = np.array([d / 2 + l1 * np.cos(t2), l1 * np.sin(t2)])
    tip = (e1 + e2) / 2
    angle = lambda v: np.arctan2(v[1], v[0])  # noqa: E731
    theta = np.array([t1, t2])
    phi = np.array([angle(tip - e1) - t1, angle(tip - e2) - t2])
    assert np.abs(m.numeric("eta", theta, phi)).max() < 1e-12
    c = S.classify(m, theta, phi, ["vx", "vy"], tol=1e-8)
    assert "gain" in c.kinds and "constraint" not in c.kinds
    null = c.null_passive[0]
    assert np.abs(m.numeric("Kstar", theta, phi) @ null).max() < 1e-10
    v = c.gained_velocity[0][:2]
    assert np.linalg.norm(v) > 1e-3                          # the tip moves, motors locked
    assert abs(np.dot(v, e2 - e1)) < 1e-9 * np.linalg.norm(v)   # across the aligned links


def test_regular_configuration_is_regular(rng):
    m = model("rps3")
    theta, phi = solve.home_configuration(m)
    c = S.classify(m, theta, phi, ["vx", "vy", "vz"])
    assert c.kinds == [] and c.label == "regular" and c.constraint_rank == 3


def test_singularities_json_reads_back(capsys):
    assert main(["singularities", str(ROBOTS / "four_bar.yaml"), "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["actuated"] == ["theta1"] and data["passive"] == ["phi1", "phi2"]
    m = model("four_bar")
    names = {s.name: s for s in list(m.variables) + list(m.spec.symbols.values())}
    det = sp.sympify(data["gain"]["determinant"], locals=names)
    f = sp.lambdify(list(m.variables), det.xreplace(m.parameter_values()))
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = rng.uniform(-3, 3, 3)
        assert np.isclose(f(*q), np.linalg.det(m.numeric("Kstar", q[:1], q[1:])))
    labels = {f["expression"]: f["label"] for f in data["loss"]["factors"]}
    assert labels["sin(phi2)"] == "phi2 = 0 or pi"
    assert data["loss"]["rows"] == ["vx", "vy"]


def test_singularities_text_and_at(capsys):
    spec = str(ROBOTS / "rps3.yaml")
    assert main(["singularities", spec, "--at",
                 "l1=0.575,l2=0.483,l3=0.544,theta1=-0.3441,theta2=-0.0138,theta3=0.2320"]) == 0
    out = capsys.readouterr().out
    assert "classification: gain" in out
    assert "(0.3109, 0.8743, 0.3727)" in out or "(-0.3109, -0.8743, -0.3727)" in out
    assert main(["singularities", str(ROBOTS / "delta.yaml")]) == 0
    out = capsys.readouterr().out
    assert "gain singularities" in out and "loss singularities" in out
    assert "-rb*s1 + rp*s1 + x*s1 + z*c1 = 0" in out


def test_at_solves_missing_passive_variables_and_overrides_geometry(capsys):
    spec = str(ROBOTS / "stewart_gough.yaml")
    assert main(["singularities", spec, "--format", "json", "--at",
                 "l1=1,l2=1,l3=1,l4=1,l5=1,l6=1,x=0,y=0,z=1,roll=0,pitch=0,yaw=0,rp=1,"
                 "beta_b=30deg,beta_p=30deg"]) == 0
    data = json.loads(capsys.readouterr().out)
    at = data["at"]
    # the given pose closes every loop: what is left is the roundoff of cos(30 deg) and sums
    assert data["parameters"]["rp"] == 1.0 and 0.0 <= at["residual"] <= 1e-15
    assert "gain" in at["classification"] and len(at["gained_passive_motions"]) == 3
    # without the passive values they are solved from home
    five = str(ROBOTS / "five_bar.yaml")
    assert main(["singularities", five, "--format", "json", "--at",
                 "theta1=115deg,theta2=65deg"]) == 0
    at = json.loads(capsys.readouterr().out)["at"]
    assert at["residual"] < 1e-12 and at["classification"] == ["regular"]


def test_closed_command_json_reads_back(capsys):
    assert main(["closed", str(ROBOTS / "four_bar.yaml"), "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    m = model("four_bar")
    names = {s.name: s for s in list(m.variables) + list(m.spec.symbols.values())}
    for key, M in (("K", m.K), ("Kstar", m.Kstar), ("J", m.J), ("Jstar", m.Jstar)):
        back = sp.Matrix([[sp.sympify(e, locals=names) for e in row] for row in data[key]])
        assert back == M
    assert data["det_Kstar"]["factors"][-1]["expression"] == "sin(-phi1 + phi2 + theta1)"
    Jeq = sp.Matrix([[sp.sympify(e, locals=names) for e in row] for row in data["Jeq"]])
    t1, p1, p2 = m.variables
    l1 = m.spec.symbols["l1"]
    # the tip rides on the rocker, v along (-sin phi1, cos phi1), printed in closed form
    assert Jeq[0] == -l1 * sp.sin(p1) * sp.sin(p2) / sp.sin(-p1 + p2 + t1)
    assert Jeq[1] == l1 * sp.sin(p2) * sp.cos(p1) / sp.sin(-p1 + p2 + t1)


def test_closed_command_at_prints_numbers(capsys):
    assert main(["closed", str(ROBOTS / "rps3.yaml"), "--format", "json", "--show", "Jeq",
                 "--at", "l1=2/3,l2=3/5,l3=3/4", "--wrench", "0,0,1,0,0,0"]) == 0
    data = json.loads(capsys.readouterr().out)
    Jeq = np.array(data["Jeq"])
    assert np.abs(Jeq[:3] - [[-0.2313, 0.5372, 0.0114], [0.0722, -0.6758, 0.1951],
                             [1.1765, -1.6830, 0.9223]]).max() < 6e-5
    assert np.allclose(data["tau"], Jeq[2])
