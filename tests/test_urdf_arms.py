"""Every serial arm example-robot-data ships, through the singularity analysis and the
generated code, against Pinocchio reading the file as written (issue 12, item 8).

derive recognises the geometry the file meant (pi/2 for 1.5708) and prints how far any link
frame may move by it; every comparison here allows exactly that printed bound (see
``test_urdf.bounds``), so a recognition that moved a frame further than it says fails. The
Jacobian and frames of the same chains are compared in tests/test_urdf.py. UR5's singularities
and the committed generated/ur5 C (robots/ur5.yaml, a URDF spec) run in ``make test``; the rest
is slow (``make test-all``); sizes and times are in benchmarks/bench_urdf.py.
"""
from __future__ import annotations

import ctypes
import shutil
import subprocess

import numpy as np
import pytest
import reference as ref
import test_urdf as tu
from conftest import ROOT
from label_geometry import check_conditions

from derive.analysis.singularities.conditions import explain
from derive.analysis.singularities.determinant import analyse
from derive.kinematics.serial import ROWS, SerialModel
from derive.spec.urdf import load_urdf

slow = pytest.mark.slow

# (id, file under example-robot-data's robots/, base link or None for the root, tip link)
ARMS = [
    pytest.param("ur5_description", "ur_description/urdf/ur5_robot.urdf", None, "tool0",
                 id="ur5"),                     # the cheap one: in `make test`
    pytest.param("ur3", "ur_description/urdf/ur3_robot.urdf", "base_link", "ee_link", id="ur3",
                 marks=slow),
    pytest.param("ur10", "ur_description/urdf/ur10_robot.urdf", None, "tool0", id="ur10",
                 marks=slow),
    pytest.param("panda", "panda_description/urdf/panda.urdf", None, "panda_hand_tcp",
                 id="panda", marks=slow),
    pytest.param("jaco2", "kinova_description/robots/kinova.urdf", None,
                 "j2s6s200_end_effector", id="jaco2", marks=slow),
    pytest.param("xarm7", "xarm_description/urdf/xarm7.urdf", None, "link_eef", id="xarm7",
                 marks=slow),
    pytest.param("z1", "z1_description/urdf/z1.urdf", None, "gripperStator", id="z1",
                 marks=slow),
    pytest.param("so100", "so_arm_description/urdf/so100.urdf", None, "jaw", id="so100",
                 marks=slow),
    pytest.param("so101", "so_arm_description/urdf/so101.urdf", "base_link",
                 "gripper_frame_link", id="so101", marks=slow),
    pytest.param("baxter_left", "baxter_description/urdf/baxter.urdf", "torso",
                 "left_hand_link", id="baxter_left", marks=slow),
    pytest.param("talos_left", "talos_data/robots/talos_left_arm.urdf", None,
                 "gripper_left_base_link", id="talos_left", marks=slow),
    pytest.param("tiago_arm", "tiago_description/robots/tiago_no_hand.urdf", "torso_lift_link",
                 "arm_tool_link", id="tiago_arm", marks=slow),
]


def _sub_bound(dj: float, dr: float, rows: tuple[str, ...], k: int) -> float:
    """||E||_F for a rows x k block of J whose linear entries may differ by dj and angular
    ones by dr: the most the block's smallest singular value can move."""
    lin = sum(r in ROWS[:3] for r in rows)
    return float(np.sqrt(k * (lin * dj ** 2 + (len(rows) - lin) * dr ** 2)))


@pytest.mark.parametrize("name,file,base,tip", ARMS)
def test_singularities_drop_the_rank_of_pinocchios_jacobian(name, file, base, tip, rng):
    """Every factor derive prints (of det J, of each maximal minor of a 7-joint arm, and the
    common factors of a 5-joint arm's minors) is singular for Pinocchio too: at
    configurations on its zero set, the matching block of Pinocchio's J of the file as
    written has a smallest singular value within the deviation bound of 0, while at random
    configurations it is far from 0. Every such factor carries a label whose geometry holds
    there, and realising that geometry makes the factor vanish (tests/label_geometry.py)."""
    path = tu._path("erd:" + file)
    spec = load_urdf(path, base, tip)
    model = SerialModel(spec)
    pc = tu.PinocchioChain(path, spec)
    _, dr, dj = tu.bounds(spec)
    res = analyse(model)
    rows = [ROWS.index(r) for r in res.rows]
    if res.tall:                       # 5 joints: rank drops where all 5 x 5 minors vanish
        dets = [(res.determinant, explain(res))]
    elif res.redundant:
        dets = [(m, explain(res, m)) for m in res.minors if not m.is_zero]
    else:
        dets = [(res.determinant, explain(res))]
    checked = 0
    for det, conditions in dets:
        cols = list(det.columns)
        bound = _sub_bound(dj, dr, res.rows, len(cols))
        generic = []
        for _ in range(3):
            pc.configure(ref.random_q(spec, rng))
            generic.append(np.linalg.svd(pc.jacobian(pc.tip, local=False)[rows][:, cols],
                                         compute_uv=False)[-1])
        assert max(generic) > 10 * bound, "singular at random configurations"
        for cond in conditions:
            if cond.factor.poly is None:           # the sum of squares of a redundant arm
                continue
            assert cond.samples, f"{cond.factor.expr}: no configuration on its zero set"
            for z in cond.samples[:3]:
                pc.configure(z)
                J = pc.jacobian(pc.tip, local=False)[rows][:, cols]
                sv = np.linalg.svd(J, compute_uv=False)
                assert sv[-1] <= bound + 1e-8 * sv[0], (cond.factor.expr, z, sv[-1], bound)
                checked += 1
        check_conditions(res, det, conditions, np.random.default_rng(len(cols)))
    assert checked >= 3


@slow
@pytest.mark.parametrize("name,file,base,tip", ARMS)
def test_generated_code_matches_pinocchio(name, file, base, tip, tmp_path):
    """``derive verify`` of a ``kind: urdf`` spec of the arm (gcc and clang, double, float and
    runtime parameters, against the symbolic expressions, Python, casadi AD and finite
    differences), plus Pinocchio on the file as written: the compiled J and FK within the
    printed deviation bound."""
    from derive.codegen import verify
    from derive.codegen.checks import Oracle

    path = tu._path("erd:" + file)
    yaml = tmp_path / f"{name}.yaml"
    yaml.write_text(f"name: {name}\nkind: urdf\nurdf: {path}\n"
                    + (f"base_link: {base}\n" if base else "") + f"tip_link: {tip}\n")
    prep = verify.prepare(str(yaml))
    spec = prep.spec
    pc = tu.PinocchioChain(path, spec)
    dp, dr, dj = tu.bounds(spec)

    def jacobian(inputs, call):
        pc.configure(np.asarray(inputs["q"], dtype=float))
        return [pc.jacobian(pc.tip, local=False).ravel()]

    def fk(inputs, call):
        pc.configure(np.asarray(inputs["q"], dtype=float))
        return [pc.placement(pc.tip).ravel()]

    header = prep.files[f"{name}.h"]
    assert "geometry:" in header or spec.deviation is None
    report = verify.run_checks(prep, configs=2, extra_oracles=(
        Oracle("jacobian", "Pinocchio (file as written)", jacobian, max(dj, dr), 0.0),
        Oracle("fk", "Pinocchio (file as written)", fk, max(dp, dr), 0.0)))
    assert report.ok, "\n" + report.table()
    checks = {(s.function, s.check) for s in report.scores}
    assert ("jacobian", "C gcc double vs Pinocchio (file as written)") in checks
    assert ("fk", "C gcc double vs Pinocchio (file as written)") in checks


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")
def test_committed_ur5_code_matches_pinocchio(tmp_path, rng):
    """generated/ur5 (robots/ur5.yaml, read from robots/ur5.urdf), compiled as committed:
    its J and FK against Pinocchio on the URDF as written, within the printed bound."""
    src = ROOT / "generated" / "ur5" / "ur5.c"
    lib = tmp_path / "libur5.so"
    subprocess.run(["gcc", "-std=c99", "-O1", "-shared", "-fPIC", "-I", str(src.parent),
                    str(src), "-o", str(lib), "-lm"], check=True)
    c = ctypes.CDLL(str(lib))
    path = str(ROOT / "robots" / "ur5.urdf")
    spec = load_urdf(path, "base_link", "tool0")
    pc = tu.PinocchioChain(path, spec)
    dp, dr, dj = tu.bounds(spec)
    n = spec.n
    for _ in range(5):
        q = ref.random_q(spec, rng)
        J, T = np.zeros(6 * n), np.zeros(16)
        qa = q.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        c.ur5_jacobian(qa, J.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
        c.ur5_fk(qa, T.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
        pc.configure(q)
        want = pc.jacobian(pc.tip, local=False)
        np.testing.assert_allclose(J.reshape(6, n)[:3], want[:3], rtol=0, atol=dj)
        np.testing.assert_allclose(J.reshape(6, n)[3:], want[3:], rtol=0, atol=dr)
        tu.assert_pose_near(T.reshape(4, 4), pc.placement(pc.tip), dp, dr)
