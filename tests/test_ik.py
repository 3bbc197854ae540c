"""Inverse differential kinematics through the emitted C: rates, null space, gradients,
status codes and seed 004's comparison of CLIK schemes (compiled, loaded by ctypes)."""
from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
import sympy as sp
from conftest import ROOT

from derive.errors import SpecError
from derive.report import clik
from derive.spec.load import load_spec

LO = np.array([-2 * math.pi, -math.pi / 2, -3 * math.pi / 2])
HI = np.array([2 * math.pi, math.pi / 2, -math.pi / 2])
# max |e_P| (m) of each scheme over 4 s, measured; +-10 % would catch a wrong gain, error
# formula or integration (e.g. K_O = 500 instead of 100 moves clik-inverse by far more)
MAX_POSITION_ERROR = {
    "open-loop": 1.849e-3, "clik-inverse": 8.480e-6, "pinv": 4.303e-6,
    "transpose": 8.565e-3, "null-manipulability": 4.701e-6, "null-joint-limits": 1.745e-4,
}


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return clik.build_library(tmp_path_factory.mktemp("clik"))


def test_seed_comparison_of_six_schemes(lib):
    runs = {r.scheme: r for r in (clik.simulate(lib, s) for s in clik.SCHEMES)}
    for name, want in MAX_POSITION_ERROR.items():
        r = runs[name]
        assert r.status == 0
        assert r.position_error.max() == pytest.approx(want, rel=0.1), name
    # open loop drifts: the error grows over time; CLIK is orders of magnitude smaller
    ol = runs["open-loop"].position_error
    assert ol[-1] > 10 * ol[200] > 10 * ol[20]
    assert ol.max() > 100 * runs["clik-inverse"].position_error.max()
    assert runs["clik-inverse"].orientation_error.max() < 1e-6
    assert runs["transpose"].position_error.max() > 100 * runs["pinv"].position_error.max()
    # free orientation: phi is not tracked by the position-only schemes
    assert runs["pinv"].orientation_error.max() > 0.5
    # null-space objectives: higher manipulability; joints kept within qlim
    assert runs["null-manipulability"].manipulability.min() > \
        runs["pinv"].manipulability.min() + 0.03
    assert runs["pinv"].q[:, 1].min() < LO[1] - 0.2           # plain pinv leaves [-pi/2, pi/2]
    q = runs["null-joint-limits"].q
    assert np.all(q >= LO - 1e-6) and np.all(q <= HI + 1e-6)


def _call(lib, name, *arrays, scalar=None):
    d = ctypes.POINTER(ctypes.c_double)
    f = getattr(lib, f"planar3r_clik_{name}")
    f.restype = ctypes.c_int
    args = [np.ascontiguousarray(a, dtype=float) for a in arrays]
    out = np.zeros(3)
    extra = [ctypes.c_double(scalar)] if scalar is not None else []
    rc = f(*[a.ctypes.data_as(d) for a in args], *extra, out.ctypes.data_as(d))
    return rc, out


def test_rates_singular_status_and_null_space_projection(lib, rng):
    J = lambda q: clik_jacobian(lib, q)                                   # noqa: E731
    # stretched arm: q2 = q3 = 0 is singular for the pose task
    rc, qdot = _call(lib, "rates_inverse", [0.3, 0.0, 0.0], [1, 0, 0, 0, 0, 0])
    assert rc == 1 and not qdot.any()
    rc, qdot = _call(lib, "rates_pinv_position", [0.3, 0.0, 0.0], [1, 0, 0, 0, 0, 0])
    assert rc == 1 and not qdot.any()
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, 3)
        v = rng.uniform(-1, 1, 6)
        qa = rng.uniform(-1, 1, 3)
        Jt = J(q)[[0, 1], :]
        rc, qdot = _call(lib, "rates_nullspace_position", q, v, qa)
        rc0, qp = _call(lib, "rates_pinv_position", q, v)
        assert rc == rc0 == 0
        # J (qdot - J+ v) = J (I - J+ J) qdot_a = 0, and the task is met
        np.testing.assert_allclose(Jt @ (qdot - qp), 0, atol=1e-12)
        np.testing.assert_allclose(Jt @ qdot, v[:2], atol=1e-12)
        # DLS at lambda -> 0 tends to the pseudo-inverse; large lambda shrinks the rates
        _, small = _call(lib, "rates_dls_position", q, v, scalar=1e-7)
        _, big = _call(lib, "rates_dls_position", q, v, scalar=10.0)
        np.testing.assert_allclose(small, qp, rtol=1e-6, atol=1e-9)
        assert np.linalg.norm(big) < np.linalg.norm(qp)


def clik_jacobian(lib, q):
    d = ctypes.POINTER(ctypes.c_double)
    J = np.zeros(18)
    q = np.ascontiguousarray(q, dtype=float)
    lib.planar3r_clik_jacobian(q.ctypes.data_as(d), J.ctypes.data_as(d))
    return J.reshape(6, 3)


def test_task_rows_errors(tmp_path):
    text = (ROOT / "robots" / "planar3r_clik.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("position: [vx, vy]", "position: [vx, vq]"))
    with pytest.raises(SpecError) as exc:
        load_spec(str(bad))
    assert "tasks.position" in str(exc.value) and "vq" in str(exc.value)
    assert f"{bad}:" in str(exc.value)


def test_default_task_rows_by_the_probe_are_the_expanded_rows():
    """The code generator's default task rows (model_tasks: an entry's value at the probe
    decides it is not 0, the expansion only near 0) are the rows sympy's expansion finds
    not identically zero, on arms with rows that are (planar, SCARA) and with runtime
    geometry."""
    from derive.analysis.ik import model_tasks
    from derive.kinematics.serial import SerialModel
    from derive.spec.tasks import tasks_of
    seen = set()
    for name in ("planar2r", "planar3r", "scara", "polar_rrp", "puma560"):
        spec = load_spec(str(ROOT / "robots" / f"{name}.yaml"))
        for numeric in (True, False):
            model = SerialModel(spec, numeric_geometry=numeric)
            got = model_tasks(model)
            assert got == tasks_of(spec, model.J, lambda e: sp.expand(e) != 0), name
            seen.add(len(got[0][1]))
    assert seen >= {3, 4, 6}
