"""Emitted code for closed chains: generated/ is fresh, derive verify passes (gcc and clang,
double, float, runtime parameters; finite differences of eta and of the output, J_eq from numpy
and from the adjugate, Newton from numpy, and along the constraint manifold), and the status
codes of jacobian_eq and solve_passive mean what their documentation says."""
from __future__ import annotations

import ctypes
import pathlib
import re
import subprocess

import numpy as np
import pytest
from closed_helpers import model
from conftest import ROOT, robot_specs

from derive.codegen import generate, verify
from derive.codegen.options import Options
from derive.kinematics import closed_solve as solve

CLOSED = robot_specs("closed_chain")
GENERATED = ROOT / "generated"
# verified in make test; the others (five_bar, 2.8 CPU-s, among them) in make test-all and CI,
# and their freshness in make test
FAST = {"four_bar"}


def _params(path: pathlib.Path):
    return pytest.param(path, id=path.stem,
                        marks=() if path.stem in FAST else (pytest.mark.slow,))


def _assert_fresh(name: str, files: dict[str, str]) -> None:
    stale = [f for f, text in sorted(files.items())
             if not (GENERATED / name / f).exists()
             or (GENERATED / name / f).read_bytes() != text.encode()]
    assert not stale, f"generated/{name} is stale ({', '.join(stale)}): run `make generate`"


@pytest.mark.parametrize("path", [p for p in CLOSED if p.stem not in FAST],
                         ids=[p.stem for p in CLOSED if p.stem not in FAST])
def test_generated_closed_chain_code_is_fresh(path):
    """The mechanisms whose verification is slow: freshness alone in `make test`."""
    _assert_fresh(*generate.render_spec(str(path), Options(), ("c", "python")))


@pytest.mark.parametrize("path", [_params(p) for p in CLOSED])
def test_generated_closed_chain_code_is_fresh_and_verifies(path):
    prep = verify.prepare(str(path))
    name = prep.spec.name
    _assert_fresh(name, prep.files)
    source = re.sub(r"/\*.*?\*/", "", prep.files[f"{name}.c"], flags=re.S)
    for m in re.finditer(r"\b([a-z]\w*)\(", source):
        assert m.group(1) in {"sin", "cos", "sqrt", "fabs", "isfinite", "sincos",
                              "defined"} or \
            m.group(1).startswith(name + "_")
    assert "malloc" not in source and "pow(" not in source
    # verify's default 8 draws: the numpy Newton comparison needs a draw whose guess converges
    # (rps3: 4 of the 8 do; none of the first 3 since the _tol twins changed the draws)
    report = verify.run_checks(prep, configs=8)
    assert report.ok, "\n" + report.table()
    checks = {(s.function, s.check) for s in report.scores}
    for fn, words in (("K", "central differences of the compiled constraints"),
                      ("jacobian", "central differences of the compiled output"),
                      ("jacobian_eq", "numpy J - J* solve(K*, K)"),
                      ("jacobian_eq", "along the manifold tangent"),
                      ("jacobian_eq", "re-solving phi"),
                      ("solve_passive", "numpy Newton"),
                      ("solve_passive", "max |eta| at the solution")):
        assert any(f == fn and words in c for f, c in checks), (fn, words)
    assert any("float" in c for _, c in checks)


def _python(name: str) -> dict:
    ns: dict = {}
    code = (GENERATED / name / f"{name}.py").read_text()
    exec(compile(code, f"{name}.py", "exec"), ns)
    return ns


def _library(name: str, tmp_path: pathlib.Path) -> ctypes.CDLL:
    lib = tmp_path / f"lib{name}.so"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2",
                    "-fPIC", "-shared", str(GENERATED / name / f"{name}.c"), "-o", str(lib),
                    "-lm"], check=True, capture_output=True)
    return ctypes.CDLL(str(lib))


def _ptr(x: np.ndarray):
    return x.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


def test_jacobian_eq_reports_a_singular_Kstar(tmp_path):
    """Coupler and rocker aligned (theta1 + phi2 - phi1 = 0): det K* = 0, status SINGULAR
    with Jeq zero."""
    py = _python("four_bar")
    lib = _library("four_bar", tmp_path)
    theta = np.array([0.3])
    phi = np.array([1.1, 0.8])                      # 0.3 + 0.8 - 1.1 = 0
    Jeq, status = py["jacobian_eq"](theta, phi)
    assert int(status) == solve.SINGULAR and (Jeq == 0).all()
    assert py["kstar_rcond"](theta, phi) == 0.0 or py["kstar_rcond"](theta, phi) < 1e-12
    out = np.zeros(6)
    lib.four_bar_jacobian_eq.restype = ctypes.c_int
    assert lib.four_bar_jacobian_eq(_ptr(theta), _ptr(phi), _ptr(out)) == solve.SINGULAR
    lib.four_bar_kstar_rcond.restype = ctypes.c_double
    assert lib.four_bar_kstar_rcond(_ptr(theta), _ptr(phi)) < 1e-12
    # and a regular configuration next to it is fine, in C and Python alike
    phi2 = np.array([1.1, 0.9])
    Jeq2, status2 = py["jacobian_eq"](theta, phi2)
    assert int(status2) == 0
    assert lib.four_bar_jacobian_eq(_ptr(theta), _ptr(phi2), _ptr(out)) == 0
    assert np.allclose(out, Jeq2.ravel(), atol=1e-13)


def test_solve_passive_status_and_guess(tmp_path):
    """The five-bar's arms cannot meet when the elbows are farther apart than 2 l2: status
    NOT_CONVERGED and phi keeps the guess; from a good guess the solution satisfies the
    constraints."""
    py = _python("five_bar")
    lib = _library("five_bar", tmp_path)
    lib.five_bar_solve_passive.restype = ctypes.c_int
    far = np.array([np.pi, 0.0])                     # elbows 0.8 apart > 2 * 0.35
    guess = np.array([0.3, -0.3])
    phi, status = py["solve_passive"](far, guess)
    assert int(status) == solve.NO_CONVERGENCE and np.array_equal(phi, guess)
    c_phi = guess.copy()
    assert lib.five_bar_solve_passive(_ptr(far), _ptr(c_phi)) == solve.NO_CONVERGENCE
    assert np.array_equal(c_phi, guess)
    m = model("five_bar")
    theta0, phi0 = solve.home_configuration(m)
    phi, status = py["solve_passive"](theta0 + 0.05, phi0)
    c_phi = phi0.copy()
    assert lib.five_bar_solve_passive(_ptr(theta0 + 0.05), _ptr(c_phi)) == 0
    assert int(status) == 0 and np.allclose(c_phi, phi, atol=1e-12)
    assert np.abs(m.numeric("eta", theta0 + 0.05, phi)).max() < 1e-12


def test_python_batches(rng):
    py = _python("rps3")
    m = model("rps3")
    configs = solve.sample_configurations(m, rng, 4)
    theta = np.array([t for t, _ in configs]).reshape(2, 2, 3)
    phi = np.array([p for _, p in configs]).reshape(2, 2, 3)
    Jeq, status = py["jacobian_eq"](theta, phi)
    assert Jeq.shape == (2, 2, 6, 3) and status.shape == (2, 2) and not status.any()
    for k, (t, p) in enumerate(configs):
        ref, _ = solve.jacobian_eq(m, t, p)
        assert np.allclose(Jeq.reshape(4, 6, 3)[k], ref, atol=1e-12)
    guesses = phi + 0.01
    sol, status = py["solve_passive"](theta, guesses)
    assert sol.shape == (2, 2, 3) and not status.any()
    assert np.allclose(sol, phi, atol=1e-10)
    one, s1 = py["solve_passive"](theta[0, 0], guesses[0, 0])
    assert one.shape == (3,) and int(s1) == 0 and np.allclose(one, sol[0, 0])
    assert py["kstar_rcond"](theta, phi).shape == (2, 2)
