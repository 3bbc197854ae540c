"""The 7-joint DH arms `make bench` times (benchmarks/dh_tables/): their specs describe the
arms they name, checked against constructions that share nothing with derive's DH code."""
from __future__ import annotations

import pathlib

import numpy as np
import sympy as sp

import derive

TABLES = pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "dh_tables"


def _fk_function(path: pathlib.Path):
    arm = derive.load(str(path))
    T = arm.fk()
    f = sp.lambdify(list(arm.q), T, modules="numpy")
    return lambda q: np.asarray(f(*q), dtype=float)


def _rot(w: np.ndarray, th: float) -> np.ndarray:
    K = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def _screw(w, p, th: float) -> np.ndarray:
    """exp([xi] th) of a revolute joint with unit axis w through point p."""
    w, p = np.asarray(w, float), np.asarray(p, float)
    R = _rot(w, th)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = (np.eye(3) - R) @ p
    return T


# Kinova Gen3 in its zero (vertical) pose, from the user guide's link dimensions: each joint's
# axis in the base frame and a point on it (the z sums are the guide's segment lengths); the
# odd joints turn about -z, the even ones about +y.
GEN3_AXES = [((0, 0, -1), (0, 0, 0)),
             ((0, 1, 0), (0, -0.0054, 0.1564 + 0.1284)),
             ((0, 0, -1), (0, -0.0054 - 0.0064, 0)),
             ((0, 1, 0), (0, -0.0118 - 0.0064, 0.2848 + 0.2104 + 0.2104)),
             ((0, 0, -1), (0, -0.0182 - 0.0064, 0)),
             ((0, 1, 0), (0, -0.0246, 0.7056 + 0.2084 + 0.1059)),
             ((0, 0, -1), (0, -0.0246, 0))]
GEN3_TOOL = (0, -0.0246, 1.0199 + 0.1059 + 0.0615)


def test_kinova_gen3_matches_the_product_of_exponentials():
    fk = _fk_function(TABLES / "kinova_gen3.yaml")
    home = fk(np.zeros(7))
    assert np.allclose(home[:3, 3], GEN3_TOOL, atol=1e-12)
    M = np.eye(4)
    M[:3, :3] = home[:3, :3]
    M[:3, 3] = GEN3_TOOL
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 7)
        T = np.eye(4)
        for (w, p), th in zip(GEN3_AXES, q):
            T = T @ _screw(w, p, th)
        assert np.allclose(fk(q), T @ M, atol=1e-12), q


def _dh_standard(a, alpha, d, theta) -> np.ndarray:
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                     [0, sa, ca, d], [0, 0, 0, 1]])


SAWYER = [(0.081, -np.pi / 2, 0.317), (0, -np.pi / 2, 0.1925), (0, -np.pi / 2, 0.4),
          (0, -np.pi / 2, 0.1685), (0, -np.pi / 2, 0.4), (0, -np.pi / 2, 0.1363),
          (0, 0, 0.13375)]


def test_sawyer_class_arm_is_the_issue_table():
    fk = _fk_function(TABLES / "sawyer.yaml")
    rng = np.random.default_rng(4)
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, 7)
        T = np.eye(4)
        for (a, alpha, d), th in zip(SAWYER, q):
            T = T @ _dh_standard(a, alpha, d, th)
        assert np.allclose(fk(q), T, atol=1e-12), q


def test_the_optimiser_scaling_arm_of_seven_joints_is_the_sawyer_class_arm(tmp_path):
    """bench_optimiser's scaling table says its 7-joint chain is the Sawyer-class arm."""
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "bench_optimiser", TABLES.parent / "bench_optimiser.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    (tmp_path / "offsets7.yaml").write_text(bench.scaling_spec(7))
    fk = _fk_function(tmp_path / "offsets7.yaml")
    sawyer = _fk_function(TABLES / "sawyer.yaml")
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 7)
        assert np.allclose(fk(q), sawyer(q), atol=1e-12), q
