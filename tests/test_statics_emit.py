"""Emitted statics and ellipsoid functions: the Python module against independent numpy
references, the C build against it through derive verify, and the omitted-part rule."""
from __future__ import annotations

import functools

import numpy as np
import pytest
import reference as ref
from conftest import ROOT

from derive.codegen import verify
from derive.codegen.providers.statics import canonical_svd, repeated_everywhere

# robots/ specs are derived once per worker (tests/session_cache.py)
pytestmark = pytest.mark.usefixtures("derived_once")


@functools.lru_cache(maxsize=None)
def _prep(name: str):
    """verify.prepare once per robot: the Python test and the C test of the anthropomorphic
    arm use the same build (run_checks reads it and changes nothing)."""
    return verify.prepare(str(ROOT / "robots" / f"{name}.yaml"))


@pytest.mark.parametrize("name", ["planar2r", "anthropomorphic"])
def test_emitted_python_against_numpy_references(name, rng):
    prep = _prep(name)
    ns, spec = prep.python, prep.spec
    for _ in range(3):
        q = ref.random_q(spec, rng)
        gamma = rng.uniform(-5, 5, 6)
        Jfd = ref.fd_jacobian(spec, q)
        np.testing.assert_allclose(ns["joint_torques"](q, gamma), Jfd.T @ gamma, atol=1e-7)
        for part, rows in (("linear", slice(0, 3)), ("angular", slice(3, 6))):
            if f"velocity_ellipsoid_{part}" not in ns:
                continue
            axes, U = ns[f"velocity_ellipsoid_{part}"](q)
            A = Jfd[rows]
            keep = [r for r in range(A.shape[0]) if np.abs(A[r]).max() > 1e-9] \
                if name == "planar2r" else list(range(A.shape[0]))
            A = A[keep]
            np.testing.assert_allclose(axes, canonical_svd(A)[0], atol=1e-7)
            # u_i are unit eigenvectors of J J^T with eigenvalues sigma_i^2
            np.testing.assert_allclose(U.T @ U, np.eye(len(axes)), atol=1e-12)
            np.testing.assert_allclose(A @ A.T @ U, U * axes ** 2, atol=1e-6)
            big = np.argmax(np.abs(U), axis=0)
            assert np.all(U[big, np.arange(U.shape[1])] > 0)


def test_c_ellipsoid_and_torques_verify_for_a_rank_deficient_part():
    """Anthropomorphic arm: the angular part has rank 2 (z1 parallel to z2) at every
    configuration; the C one-sided Jacobi still agrees with numpy's SVD of casadi's J."""
    report = verify.run_checks(_prep("anthropomorphic"), configs=4)
    ours = [s for s in report.scores if s.function.startswith(("velocity_ellipsoid",
                                                                "joint_torques"))]
    compilers = verify.available_compilers()
    # gcc: tau against symbolic, perturbed geometry, casadi, FD and float (5), each ellipsoid
    # against casadi's SVD and float against double (4), Python 2 + 2 * 2; each further
    # compiler (clang): tau double, runtime and float (3), each ellipsoid double and float
    # against gcc's (4)
    assert len(ours) >= 15 + 7 * (len(compilers) - 1) and all(s.ok for s in ours), \
        "\n" + report.table()
    checks = {s.check for s in ours}
    assert "C gcc double vs J^T F, J by casadi AD of an FK built from the spec" in checks
    for part in ("linear", "angular"):
        mine = {s.check for s in ours if s.function == f"velocity_ellipsoid_{part}"}
        assert "C gcc double vs SVD (numpy) of J by casadi AD" in mine
        for cc in compilers[1:]:
            assert f"C {cc} double vs C gcc double" in mine


def test_structurally_repeated_axes_are_omitted():
    """Polar RRP: its angular part has sigma = 1, 1, 0 everywhere; no function is emitted for
    it and the header says why."""
    prep = _prep("polar_rrp")
    header = prep.files["polar_rrp.h"]
    assert "polar_rrp_velocity_ellipsoid_linear(" in header
    assert "polar_rrp_velocity_ellipsoid_angular(" not in header
    assert "velocity_ellipsoid_angular omitted: two of its semi-axes are equal" in header
    m = prep.model
    assert repeated_everywhere(m, [3, 4, 5]) and not repeated_everywhere(m, [0, 1, 2])
