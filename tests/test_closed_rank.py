"""Closed chains decide the rank of K* with the serial criterion (derive.codegen.status):
pivoted Householder QR of K*^T, singular when some |R_kk| <= tol |R_00|, tol = 8 M eps.

* The LU pivot test it replaced (a pivot <= 1e-12 of max |K*_ij|) passes a K* with
  sigma_min / sigma_max = 1e-16; the QR test, in C and in Python, does not.
* The QR ratio is the sigma ratio within fixed factors: sigma_min / sigma_max <= min |R_kk| /
  |R_00| <= sqrt(M) c_M sigma_min / sigma_max, c_M = sqrt(4^M + 6M - 1) / 3 (column-pivoted
  QR: |R_00| >= sigma_max / sqrt(M), min |R_kk| <= c_M sigma_min); the LU pivot ratio has no
  such bound.
* Every factor of det K* that `derive singularities` prints gives a self-test case at an exact
  zero, where jacobian_eq, solve_passive (and their _tol twins) return SINGULAR and
  kstar_rcond 0, in C and in Python.
"""
from __future__ import annotations

import ctypes
import math
import pathlib
import re
import shutil
import subprocess

import mpmath
import numpy as np
import pytest

from derive.analysis.singularities.closed import gain_condition
from derive.codegen import status
from derive.codegen import template_references as tr
from derive.codegen.build import model_for
from derive.codegen.generate import render_spec
from derive.codegen.hostile import gain_singularities
from derive.codegen.options import Options
from derive.codegen.providers import closed
from derive.spec.load import load_spec

ROOT = pathlib.Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated"
CLOSED = ["delta", "five_bar", "four_bar", "planar_3rrr", "rps3", "stewart_gough"]
EPS = 2.0 ** -52
D = ctypes.POINTER(ctypes.c_double)
needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")

# K* = [[t, 1], [0, t]]: LU pivots t and t, sigma_min / sigma_max ~ t^2
TOY = """\
name: toy
kind: closed_chain
actuated: [t]
passive: [p1, p2]
constraints:
  - t*p1 + p2
  - t*p2
points:
  tip: [p1, p2, 0]
output:
  point: tip
home: {t: 0.5, p1: 0.0, p2: 0.0}
"""


def old_lu_pivot_ratio(A: np.ndarray) -> float:
    """min |pivot| / max |A_ij| of LU with partial pivoting: the test the closed chains used
    before (singular when <= 1e-12), kept here as the counterfactual."""
    A = np.array(A, dtype=float)
    m = len(A)
    scale = np.abs(A).max()
    smallest = math.inf
    for k in range(m):
        best = k + int(np.argmax(np.abs(A[k:, k])))
        smallest = min(smallest, abs(A[best, k]))
        A[[k, best]] = A[[best, k]]
        A[k + 1:, k:] -= np.outer(A[k + 1:, k] / A[k, k], A[k, k:])
    return smallest / scale


def qr_ratio(A: np.ndarray) -> float:
    """min |R_kk| / |R_00| of the pivoted QR of A^T, by the reference algorithm."""
    with mpmath.workdps(tr.DPS):
        return float(tr.kstar_qr([[mpmath.mpf(float(x)) for x in row] for row in A]).ratio())


def sigma_ratio(A: np.ndarray) -> float:
    with mpmath.workdps(tr.DPS):
        s = mpmath.svd_r(mpmath.matrix(A.tolist()), compute_uv=False)
        return float(min(s) / max(s))


def _python(path: pathlib.Path) -> dict:
    ns: dict = {}
    exec(compile(path.read_text(), path.name, "exec"), ns)
    return ns


def _library(directory: pathlib.Path, name: str, work: pathlib.Path) -> ctypes.CDLL:
    lib = work / f"lib{name}.so"
    subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", "-shared", str(directory / f"{name}.c"),
                    "-o", str(lib), "-lm"], check=True, capture_output=True)
    return ctypes.CDLL(str(lib))


def _c(lib, fn: str, *args, restype=ctypes.c_int):
    f = getattr(lib, fn)
    f.restype = restype
    f.argtypes = [ctypes.c_double if isinstance(a, float) else D for a in args]
    return f(*[a if isinstance(a, float) else a.ctypes.data_as(D) for a in args])


@needs_gcc
def test_qr_test_catches_a_rank_drop_the_old_lu_test_missed(tmp_path):
    (tmp_path / "toy.yaml").write_text(TOY)
    _, files = render_spec(str(tmp_path / "toy.yaml"), Options(), ("c", "python"))
    d = tmp_path / "toy"
    d.mkdir()
    for fname, text in files.items():
        (d / fname).write_text(text)
    lib, py = _library(d, "toy", tmp_path), _python(d / "toy.py")
    theta, phi = np.array([1e-8]), np.array([0.3, -0.2])
    Ks = np.zeros(4)
    _c(lib, "toy_Kstar", theta, phi, Ks, restype=None)
    Ks = Ks.reshape(2, 2)
    assert np.array_equal(Ks, [[1e-8, 1.0], [0.0, 1e-8]])
    tol = 8 * 2 * EPS
    assert old_lu_pivot_ratio(Ks) == pytest.approx(1e-8)       # > 1e-12: "regular" before
    assert sigma_ratio(Ks) < 1.01e-16 < tol                    # numerically rank-deficient
    assert qr_ratio(Ks) < tol
    Jeq = np.full(6, 7.0)
    assert _c(lib, "toy_jacobian_eq", theta, phi, Jeq) == status.SINGULAR and not Jeq.any()
    assert _c(lib, "toy_kstar_rcond", theta, phi, restype=ctypes.c_double) == 0.0
    guess = phi.copy()
    assert _c(lib, "toy_solve_passive", theta, guess) == status.SINGULAR
    assert np.array_equal(guess, phi)
    assert int(py["jacobian_eq"](theta, phi)[1]) == status.SINGULAR
    assert py["kstar_rcond"](theta, phi) == 0.0
    assert int(py["solve_passive"](theta, phi)[1]) == status.SINGULAR
    # the caller's tol moves the decision, the same in C and Python: at t = 1e-6
    # (sigma ratio 1e-12) the default solves; tol 1e-10 refuses; tol < 0 is a bad argument
    theta = np.array([1e-6])
    assert _c(lib, "toy_jacobian_eq", theta, phi, Jeq) == status.OK
    assert int(py["jacobian_eq"](theta, phi)[1]) == status.OK
    for fn in ("jacobian_eq_tol",):
        assert _c(lib, f"toy_{fn}", theta, phi, 1e-10, Jeq) == status.SINGULAR
        assert int(py[fn](theta, phi, 1e-10)[1]) == status.SINGULAR
        assert _c(lib, f"toy_{fn}", theta, phi, -1.0, Jeq) == status.BAD_ARGUMENT
        assert int(py[fn](theta, phi, -1.0)[1]) == status.BAD_ARGUMENT
        assert _c(lib, f"toy_{fn}", theta, phi, tol, Jeq) == status.OK
    guess = phi.copy()
    assert _c(lib, "toy_solve_passive_tol", theta, guess, 1e-10) == status.SINGULAR
    assert int(py["solve_passive_tol"](theta, phi, 1e-10)[1]) == status.SINGULAR
    assert int(py["solve_passive_tol"](theta, phi, -1.0)[1]) == status.BAD_ARGUMENT
    guess = phi.copy()
    assert _c(lib, "toy_solve_passive_tol", theta, guess, -1.0) == status.BAD_ARGUMENT
    assert np.array_equal(guess, phi)
    # and a generic configuration converges to the root phi = 0 with either
    p, st = py["solve_passive"](np.array([0.5]), phi)
    assert int(st) == status.OK and np.abs(p).max() < 1e-12


def _bound(m: int) -> float:
    return math.sqrt(m) * math.sqrt(4 ** m + 6 * m - 1) / 3


def _kstar_samples(name: str, count: int, rng: np.random.Generator):
    """K* of the emitted Python at random configurations near home and near each
    self-test gain singularity, moved by 10^-k (k = 2..14), so the samples span every
    conditioning from regular to exactly singular."""
    py = _python(GENERATED / name / f"{name}.py")
    text = (GENERATED / name / f"test_{name}.c").read_text()
    spec = load_spec(str(ROOT / "robots" / f"{name}.yaml"))
    theta0, phi0 = closed.home(model_for(spec))
    points = [(np.array(theta0), np.array(phi0))]
    points += [(np.array(t), np.array(p)) for t, p in gain_singularities(text)]
    out = []
    for _ in range(count):
        t, p = points[rng.integers(len(points))]
        h = 10.0 ** -rng.integers(2, 15)
        out.append(py["Kstar"](t + h * rng.standard_normal(t.shape),
                               p + h * rng.standard_normal(p.shape)))
    return out


@pytest.mark.parametrize("name", ["four_bar"])
def test_qr_ratio_is_the_sigma_ratio_within_fixed_factors(name):
    rng = np.random.default_rng(3)
    for Ks in _kstar_samples(name, 30, rng):
        s, q = sigma_ratio(Ks), qr_ratio(Ks)
        assert s * (1 - 1e-12) <= q <= _bound(len(Ks)) * s * (1 + 1e-12) + 1e-300


@pytest.mark.slow
@pytest.mark.parametrize("name", CLOSED)
def test_qr_ratio_is_the_sigma_ratio_within_fixed_factors_every_spec(name):
    rng = np.random.default_rng(4)
    worst = 0.0
    for Ks in _kstar_samples(name, 200, rng):
        s, q = sigma_ratio(Ks), qr_ratio(Ks)
        assert s * (1 - 1e-12) <= q <= _bound(len(Ks)) * s * (1 + 1e-12) + 1e-300
        worst = max(worst, q / s if s else 1.0)
    assert worst <= _bound(len(Ks))


def _printed_gain_factors(name: str) -> int:
    model = model_for(load_spec(str(ROOT / "robots" / f"{name}.yaml")))
    cond = gain_condition(model)
    if not cond.available:
        return 0
    variables = set(model.theta) | set(model.phi)
    return sum(1 for f in cond.factors if f.expression.free_symbols & variables)


def _selftest_singular_cases(name: str) -> list[dict[str, list[float]]]:
    """Per gain-singularity case of test_<name>.c: function -> expected values."""
    text = (GENERATED / name / f"test_{name}.c").read_text()
    out = []
    for block in re.split(r"\n/\* case \d+ \*/\n", text)[1:]:
        if "/* gain singularity" not in block:
            continue
        block = block.split("int main(void)")[0]
        out.append({m.group(1): [float(x) for x in m.group(2).replace("\n", " ").split(",")
                                 if x.strip()]
                    for m in re.finditer(r"static const double (\w+)_\d+\[\d+\] = \{(.*?)\};",
                                         block, re.S)})
    return out


def _check_singular_everywhere(name: str, work: pathlib.Path) -> int:
    cases = _selftest_singular_cases(name)
    assert len(cases) == _printed_gain_factors(name)
    lib, py = _library(GENERATED / name, name, work), _python(GENERATED / name / f"{name}.py")
    for case in cases:
        for fn in ("jacobian_eq_status", "jacobian_eq_tol_status", "solve_passive_status",
                   "solve_passive_tol_status"):
            assert case[fn] == [status.SINGULAR], (name, fn)
        assert case["kstar_rcond_rcond"] == [0.0]
        theta, phi, tol = np.array(case["theta"]), np.array(case["phi"]), case["tol"][0]
        Jeq = np.zeros(6 * len(theta))
        assert _c(lib, f"{name}_jacobian_eq", theta, phi, Jeq) == status.SINGULAR
        assert _c(lib, f"{name}_jacobian_eq_tol", theta, phi, tol, Jeq) == status.SINGULAR
        assert _c(lib, f"{name}_solve_passive", theta, phi.copy()) == status.SINGULAR
        assert _c(lib, f"{name}_kstar_rcond", theta, phi, restype=ctypes.c_double) == 0.0
        assert int(py["jacobian_eq"](theta, phi)[1]) == status.SINGULAR
        assert int(py["jacobian_eq_tol"](theta, phi, tol)[1]) == status.SINGULAR
        assert int(py["solve_passive"](theta, phi)[1]) == status.SINGULAR
        assert py["kstar_rcond"](theta, phi) == 0.0
    return len(cases)


@needs_gcc
@pytest.mark.parametrize("name", ["four_bar"])
def test_every_printed_gain_factor_is_singular_in_c_and_python(name, tmp_path):
    assert _check_singular_everywhere(name, tmp_path) == 1


@needs_gcc
@pytest.mark.slow
@pytest.mark.parametrize("name", CLOSED)
def test_every_printed_gain_factor_is_singular_every_spec(name, tmp_path):
    expected = {"delta": 1, "five_bar": 1, "four_bar": 1, "planar_3rrr": 1, "rps3": 4,
                "stewart_gough": 0}
    assert _check_singular_everywhere(name, tmp_path) == expected[name]
