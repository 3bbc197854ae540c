"""The status contract (derive.codegen.status) on the rows of issue 14's table, through the
compiled generated/ code (ctypes) and the generated Python: every row returns a non-zero
status, or status 0 with a correct result."""
from __future__ import annotations

import ctypes
import math
import pathlib
import re
import subprocess

import numpy as np
import pytest

from derive.kinematics import closed_solve as solve
from derive.codegen import status

ROOT = pathlib.Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated"
D = ctypes.POINTER(ctypes.c_double)


class _Libraries(dict):
    """generated/<name>/<name>.c built with gcc -O2 as a shared library on first use: a worker
    builds only the robots its tests call (each build is about a CPU-second)."""

    def __init__(self, root: pathlib.Path) -> None:
        super().__init__()
        self.root = root

    def __missing__(self, name: str) -> ctypes.CDLL:
        lib = self.root / f"lib{name}.so"
        subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", "-shared",
                        str(GENERATED / name / f"{name}.c"), "-o", str(lib), "-lm"],
                       check=True, capture_output=True)
        self[name] = ctypes.CDLL(str(lib))
        return self[name]


@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    return _Libraries(tmp_path_factory.mktemp("status"))


def _python(name: str) -> dict:
    ns: dict = {}
    exec(compile((GENERATED / name / f"{name}.py").read_text(), f"{name}.py", "exec"), ns)
    return ns


def _p(x: np.ndarray):
    return x.ctypes.data_as(D)


def _call(lib, fn: str, *args) -> int:
    f = getattr(lib, fn)
    f.restype = ctypes.c_int
    return f(*[_p(a) if isinstance(a, np.ndarray) else a for a in args])


def test_status_codes_are_defined_once():
    header = (GENERATED / "puma560" / "puma560.h").read_text()
    py = _python("puma560")
    for name, value, _ in status.CODES:
        assert f"#define PUMA560_{name} {value} " in header
        assert py[name] == value
    assert (solve.OK, solve.SINGULAR, solve.NO_CONVERGENCE) == (
        status.OK, status.SINGULAR, status.NOT_CONVERGED)


PUMA_ELBOW = np.array([0.3, -0.5, math.atan2(-0.4318, 0.0203), 0.7, 0.0, -0.2])


def test_puma_exact_elbow_singularity_is_singular(libs):
    lib, py = libs["puma560"], _python("puma560")
    J = py["jacobian"](PUMA_ELBOW)
    s = np.linalg.svd(J, compute_uv=False)
    assert s[-1] < 1e-15 * s[0]
    twist = np.array([0.1, -0.2, 0.3, 0.05, 0.1, -0.1])
    qdot = np.full(6, 7.0)
    for fn, args in (("rates_pinv", (twist,)), ("rates_inverse", (twist,)),
                     ("rates_nullspace", (twist, np.ones(6)))):
        assert _call(lib, f"puma560_{fn}", PUMA_ELBOW, *args, qdot) == status.SINGULAR
        assert (qdot == 0).all()
        qdot[:] = 7.0
        got, st = py[fn](PUMA_ELBOW, *args)
        assert st == status.SINGULAR and (got == 0).all()
    assert _call(lib, "puma560_manipulability_gradient", PUMA_ELBOW, qdot) == status.SINGULAR
    assert py["manipulability_gradient"](PUMA_ELBOW)[1] == status.SINGULAR
    # near (not at) the singularity the solve is correct, with status 0
    q = PUMA_ELBOW + np.array([0, 0, 1e-3, 0, 0.3, 0])
    assert _call(lib, "puma560_rates_pinv", q, twist, qdot) == status.OK
    assert np.allclose(qdot, np.linalg.pinv(py["jacobian"](q)) @ twist, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("slot", [0, 3, 5])
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nonfinite_twist_and_gain(libs, slot, bad):
    lib = libs["puma560"]
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    twist = np.full(6, 0.1)
    twist[slot] = bad
    qdot = np.full(6, 7.0)
    for fn in ("rates_inverse", "rates_pinv"):
        assert _call(lib, f"puma560_{fn}", q, twist, qdot) == status.NONFINITE
        assert (qdot == 0).all()
    assert _call(lib, "puma560_rates_nullspace", q, twist, np.zeros(6), qdot) \
        == status.NONFINITE
    lib.puma560_rates_dls.argtypes = [D, D, ctypes.c_double, D]
    assert _call(lib, "puma560_rates_dls", q, np.full(6, 0.1), bad, qdot) == status.NONFINITE
    K = np.ones(6)
    K[slot] = bad
    pose = np.array([0.3, 0.1, 0.5, 1.0, 0.0, 0.0, 0.0])
    z = np.zeros(6)
    outs = [np.full(6, 7.0) for _ in range(3)]
    lib.puma560_clik_step.argtypes = [D] * 8 + [ctypes.c_double, ctypes.c_int,
                                                ctypes.c_int] + [D] * 3
    for scheme in range(3):
        assert _call(lib, "puma560_clik_step", q, z, pose, z, z, K, np.ones(6), z, 0.01,
                     scheme, 0, *outs) == status.NONFINITE
        assert all((o == 0).all() for o in outs)
    assert _call(lib, "puma560_clik_step", q, z, pose, z, z, np.ones(6), np.ones(6), z,
                 bad, 0, 0, *outs) == status.NONFINITE


@pytest.mark.parametrize("name", ["puma560", "iiwa14", "stanford"])
def test_zyz_at_beta_zero(name):
    py = _python(name)
    q = np.zeros(py["N"])
    R = py["fk"](q)[:3, :3]
    assert math.hypot(R[0, 2], R[1, 2]) < 1e-15       # beta = 0 (or pi) at q = 0
    got, st = py["analytical_jacobian_zyz"](q)
    assert st == status.SINGULAR and (got == 0).all()
    q[1] = 0.4
    got, st = py["analytical_jacobian_zyz"](q)
    assert st == status.OK and np.isfinite(got).all()


# The C guard is one template's code on every arm: make test runs it on the PUMA 560, whose
# library the other rows load anyway; the 7-joint iiwa14 and the Stanford arm (a gcc -O2
# build of about a CPU-second each, for this row alone) run under -m slow.
@pytest.mark.parametrize("name", ["puma560", pytest.param("iiwa14", marks=pytest.mark.slow),
                                  pytest.param("stanford", marks=pytest.mark.slow)])
def test_zyz_at_beta_zero_in_c(libs, name):
    lib, py = libs[name], _python(name)
    q = np.zeros(py["N"])
    JA = np.full(6 * py["N"], 7.0)
    assert _call(lib, f"{name}_analytical_jacobian_zyz", q, JA) == status.SINGULAR
    assert (JA == 0).all()
    q[1] = 0.4
    assert _call(lib, f"{name}_analytical_jacobian_zyz", q, JA) == status.OK
    got, _ = py["analytical_jacobian_zyz"](q)
    assert np.isfinite(JA).all() and np.allclose(JA.reshape(got.shape), got, atol=1e-12)


@pytest.mark.parametrize("leg", [1e300, math.inf, math.nan])
def test_stewart_gough_extreme_legs(libs, leg):
    lib, py = libs["stewart_gough"], _python("stewart_gough")
    theta = np.full(6, 1.0)
    theta[2] = leg
    guess = np.full(6, 0.1)
    phi = guess.copy()
    st = _call(lib, "stewart_gough_solve_passive", theta, phi)
    assert st != status.OK and np.array_equal(phi, guess)
    p2, st2 = py["solve_passive"](theta, guess)
    assert int(st2) != status.OK and np.array_equal(p2, guess)
    Jeq = np.full(36, 7.0)
    st = _call(lib, "stewart_gough_jacobian_eq", theta, guess, Jeq)
    if not math.isfinite(leg):
        assert st == status.NONFINITE
    assert st != status.OK or np.isfinite(Jeq).all()


def test_rps3_converges_from_home_in_its_selftest():
    text = (GENERATED / "rps3" / "test_rps3.c").read_text()
    home = text.index("/* home, phi guess 0.01 from the solution */")
    m = re.compile(r"solve_passive_status_(\d+)\[1\] = \{\n    ([-0-9.]+),").search(text, home)
    assert m and float(m.group(2)) == status.OK
    assert f"rps3_solve_passive(theta_{m.group(1)}, solve_passive_phi)" in text


PUMA_TOL = 8 * 6 * 2.0 ** -52          # the default rank tolerance of the 6x6 solves


def _tol_calls(lib, py, q, tol):
    """(C status, C output, Python status, Python output) of every *_tol function at q."""
    twist = np.array([0.1, -0.2, 0.3, 0.05, 0.1, -0.1])
    qa = np.linspace(-0.3, 0.3, 6)
    lib.puma560_rates_dls_tol.argtypes = [D, D, ctypes.c_double, ctypes.c_double, D]
    for fn in ("rates_inverse_tol", "rates_pinv_tol", "rates_nullspace_tol",
               "manipulability_gradient_tol"):
        getattr(lib, f"puma560_{fn}").argtypes = None
    cases = {"rates_inverse_tol": (twist,), "rates_pinv_tol": (twist,),
             "rates_dls_tol": (twist, 0.0), "rates_nullspace_tol": (twist, qa),
             "manipulability_gradient_tol": ()}
    out = {}
    for fn, args in cases.items():
        c_out = np.full(6, 7.0)
        f = getattr(lib, f"puma560_{fn}")
        f.restype = ctypes.c_int
        c_args = [_p(a) if isinstance(a, np.ndarray) else ctypes.c_double(a)
                  for a in (q, *args)]
        st = f(*c_args, ctypes.c_double(tol), _p(c_out))
        got, py_st = py[fn](q, *args, tol)
        out[fn] = (st, c_out, int(py_st), np.asarray(got))
    return out


def test_tol_functions_with_the_default_tol_are_the_plain_functions(libs):
    lib, py = libs["puma560"], _python("puma560")
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    twist = np.array([0.1, -0.2, 0.3, 0.05, 0.1, -0.1])
    for fn, (st, c_out, py_st, py_out) in _tol_calls(lib, py, q, PUMA_TOL).items():
        plain = fn[:-len("_tol")]
        want = np.full(6, 7.0)
        args = {"rates_dls": (twist, ctypes.c_double(0.0)),
                "rates_nullspace": (twist, np.linspace(-0.3, 0.3, 6)),
                "manipulability_gradient": ()}.get(plain, (twist,))
        assert _call(lib, f"puma560_{plain}", q, *args, want) == st == py_st == status.OK
        assert np.array_equal(c_out, want), fn          # bit for bit
        assert np.allclose(py_out, c_out, rtol=1e-12, atol=1e-12), fn


def test_tol_functions_at_an_exact_singularity_and_near_one(libs):
    lib, py = libs["puma560"], _python("puma560")
    # the default tol: non-zero at the exact elbow singularity, in C and in Python
    for fn, (st, c_out, py_st, _) in _tol_calls(lib, py, PUMA_ELBOW, PUMA_TOL).items():
        assert st == py_st == status.SINGULAR and (c_out == 0).all(), fn
    # 1e-7 rad from it, sigma_min / sigma_max is about 1e-8: the default accepts it, and a
    # larger tol flags it, with the same verdict in C and Python
    near = PUMA_ELBOW + np.array([0, 0, 1e-7, 0, 0.3, 0])
    J = py["jacobian"](near)
    s = np.linalg.svd(J, compute_uv=False)
    assert 1e-10 < s[-1] / s[0] < 1e-6
    for fn, (st, c_out, py_st, py_out) in _tol_calls(lib, py, near, PUMA_TOL).items():
        assert st == py_st == status.OK, fn
        assert np.allclose(py_out, c_out, rtol=1e-5, atol=1e-5), fn
    for fn, (st, c_out, py_st, _) in _tol_calls(lib, py, near, 1e-6).items():
        assert st == py_st == status.SINGULAR and (c_out == 0).all(), fn


@pytest.mark.parametrize("tol,want", [(-1e-9, status.BAD_ARGUMENT), (math.nan, status.NONFINITE),
                                      (math.inf, status.NONFINITE)])
def test_tol_functions_refuse_a_bad_tol(libs, tol, want):
    lib, py = libs["puma560"], _python("puma560")
    q = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    for fn, (st, c_out, py_st, _) in _tol_calls(lib, py, q, tol).items():
        assert st == py_st == want and (c_out == 0).all(), fn


def test_guard_reduced_in_the_trig_ring():
    """sin(beta)^2 / cos(pitch)^2 reduced with s^2 + c^2 = 1 where that leaves one term; a
    long normal form keeps the two squared entries of R the outputs already compute."""
    import sympy as sp
    from derive.codegen.build import model_for
    from derive.codegen.providers.serial_kinematics import representation_squared
    from derive.kinematics.serial import guard_squared
    from derive.spec.load import load_spec

    scara = model_for(load_spec(str(ROOT / "robots" / "scara.yaml")))
    assert representation_squared(scara, "rpy") == 1
    polar = model_for(load_spec(str(ROOT / "robots" / "polar_rrp.yaml")))
    q2 = polar.q[1]
    assert representation_squared(polar, "rpy") == sp.cos(q2) ** 2
    assert representation_squared(polar, "zyz") == sp.sin(q2) ** 2
    arm = model_for(load_spec(str(ROOT / "robots" / "anthropomorphic.yaml")))
    assert representation_squared(arm, "rpy") == guard_squared(arm.fk[:3, :3], "rpy")


def test_never_singular_representation_has_no_test(tmp_path):
    """The SCARA's cos(pitch) is 1 everywhere: no guard is computed and the status is OK for
    every finite q, NONFINITE otherwise, with the int signature of every analytical Jacobian."""
    src = (GENERATED / "scara" / "scara.c").read_text()
    body = src.split("int scara_analytical_jacobian_rpy(const double q[SCARA_N], "
                     "double JA[6*SCARA_N])\n{", 1)[1].split("\n}\n", 1)[0]
    assert "SCARA_SINGULAR" not in body and "const double guard" not in body
    assert "return SCARA_OK;" in body
    lib = tmp_path / "libscara.so"
    subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", "-shared",
                    str(GENERATED / "scara" / "scara.c"), "-o", str(lib), "-lm"],
                   check=True, capture_output=True)
    c = ctypes.CDLL(str(lib))
    py = _python("scara")
    JA = np.full(6 * py["N"], 7.0)
    for q in (np.zeros(py["N"]), np.array([0.3, -1.2, 0.05, 2.0])):
        assert _call(c, "scara_analytical_jacobian_rpy", q, JA) == status.OK
        got, st = py["analytical_jacobian_rpy"](q)
        assert st == status.OK and np.allclose(JA.reshape(6, -1), got, atol=1e-12)
        assert np.allclose(got[:3], py["jacobian"](q)[:3], atol=1e-12)   # [v; ...]
    q = np.array([0.3, math.nan, 0.0, 0.0])
    assert _call(c, "scara_analytical_jacobian_rpy", q, JA) == status.NONFINITE
    assert (JA == 0).all()
