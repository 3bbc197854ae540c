"""URDF chains against Pinocchio's reading of the same files, and the kinematics battery of
test_kinematics on URDF fixtures.

The files are the example-robot-data package's (UR3/5/10, Panda, Kinova, xArm7, Z1, SO-100,
SO-101, Baxter, Talos arm, double pendulum), robots/ur5.urdf and tests/data/odd_axes.urdf.
Pinocchio (``pin``) builds its own model of each file; its frame Jacobians and placements are
the reference, to 1e-10.
"""
from __future__ import annotations

import importlib.metadata
import json
import pathlib

import numpy as np
import pytest
import reference as ref
import sympy as sp
import test_kinematics as tk

from derive.kinematics.numeric import evaluator
from derive.kinematics.serial import SerialModel
from derive.spec.load import load_spec
from derive.spec.urdf import load_urdf, read_urdf

ROOT = pathlib.Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
TOL = 1e-10


def _erd_robots() -> pathlib.Path | None:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    path = pathlib.Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return path if path.is_dir() else None


ERD = _erd_robots()
slow = pytest.mark.slow

# (file, base link or None for the root, tip link); heavy ones (general float rotations
# everywhere, 10^4 operations in J) are slow.
CASES = [
    pytest.param("erd:ur_description/urdf/ur5_robot.urdf", None, "tool0", id="ur5"),
    pytest.param("erd:ur_description/urdf/ur3_robot.urdf", "base_link", "ee_link", id="ur3",
                 marks=slow),
    pytest.param("erd:ur_description/urdf/ur10_joint_limited_robot.urdf", None, "tool0",
                 id="ur10", marks=slow),
    pytest.param("erd:panda_description/urdf/panda.urdf", None, "panda_hand_tcp", id="panda"),
    pytest.param("erd:z1_description/urdf/z1.urdf", None, "gripperStator", id="z1"),
    pytest.param("erd:so_arm_description/urdf/so100.urdf", None, "jaw", id="so100", marks=slow),
    pytest.param("erd:talos_data/robots/talos_left_arm.urdf", None, "gripper_left_base_link",
                 id="talos_left_arm"),
    pytest.param("erd:double_pendulum_description/urdf/double_pendulum.urdf", None, None,
                 id="double_pendulum"),
    pytest.param("erd:kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector",
                 id="kinova", marks=slow),
    pytest.param("erd:xarm_description/urdf/xarm7.urdf", None, "link_eef", id="xarm7",
                 marks=slow),
    pytest.param("erd:so_arm_description/urdf/so101.urdf", None, "gripper_link", id="so101",
                 marks=slow),
    pytest.param("erd:baxter_description/urdf/baxter.urdf", "torso", "left_hand_link",
                 id="baxter_left", marks=slow),
    pytest.param("erd:tiago_description/robots/tiago_no_hand.urdf", "torso_lift_link",
                 "arm_tool_link", id="tiago_arm", marks=slow),
    pytest.param("erd:so_arm_description/urdf/so101.urdf", "base_link", "gripper_frame_link",
                 id="so101_frame", marks=slow),
    pytest.param("robots/ur5.urdf", None, None, id="robots_ur5"),
    pytest.param("tests/data/odd_axes.urdf", None, "tip_a", id="odd_axes_a"),
    pytest.param("tests/data/odd_axes.urdf", None, "tip_b", id="odd_axes_b"),
    pytest.param("tests/data/odd_axes.urdf", "l1", "tip_b", id="odd_axes_l1_b"),
]


def _path(name: str) -> str:
    if name.startswith("erd:"):
        if ERD is None:
            pytest.skip("example-robot-data is not installed")
        return str(ERD / name[4:])
    return str(ROOT / name)


class PinocchioChain:
    """Pinocchio's model of a URDF, driven by our chain's joint values."""

    def __init__(self, path: str, spec) -> None:
        self.pin = pytest.importorskip("pinocchio")
        self.model = self.pin.buildModelFromUrdf(path)
        self.data = self.model.createData()
        self.joints = [self.model.joints[self.model.getJointId(j.name)] for j in spec.joints]
        self.cols = [jm.idx_v for jm in self.joints]
        self.base = self.model.getFrameId(spec.base_link, self.pin.BODY)
        self.links = [self.model.getFrameId(j.child, self.pin.BODY) for j in spec.joints]
        self.tip = self.model.getFrameId(spec.tip_link, self.pin.BODY)

    def configure(self, q: np.ndarray) -> None:
        qp = self.pin.neutral(self.model)
        for jm, value in zip(self.joints, q):
            if jm.nq == 1:
                qp[jm.idx_q] = value
            else:  # continuous joints are (cos, sin) in Pinocchio
                qp[jm.idx_q:jm.idx_q + 2] = (np.cos(value), np.sin(value))
        self.q = qp
        self.pin.framesForwardKinematics(self.model, self.data, qp)
        self.pin.computeJointJacobians(self.model, self.data, qp)

    def placement(self, frame: int) -> np.ndarray:
        """Pose of ``frame`` in the base link's frame."""
        return np.linalg.inv(self.data.oMf[self.base].homogeneous) @ \
            self.data.oMf[frame].homogeneous

    def jacobian(self, frame: int, local: bool) -> np.ndarray:
        """[v; w] of ``frame``'s origin, in its own axes (local) or the base link's."""
        rf = self.pin.LOCAL if local else self.pin.LOCAL_WORLD_ALIGNED
        J = self.pin.getFrameJacobian(self.model, self.data, frame, rf)[:, self.cols]
        if local:
            return J
        R = self.data.oMf[self.base].rotation
        return np.vstack([R.T @ J[:3], R.T @ J[3:]])


def bounds(spec) -> tuple[float, float, float]:
    """(position m, orientation rad, linear Jacobian entries) by which the recognised chain
    may differ from Pinocchio's reading of the file as written: TOL plus the printed bound;
    a linear column w x r changes by at most |dw| |r| + 2 dp (r at most the chain's reach)."""
    dev = spec.deviation
    if dev is None:
        return TOL, TOL, TOL
    reach = sum(float(np.linalg.norm([float(c) for c in p.xyz]))
                for j in spec.joints for p in j.written_origins) + \
        sum(float(np.linalg.norm([float(c) for c in p.xyz])) for p in spec.written_tip_origins)
    dp, dr = dev.bound_position, dev.bound_orientation
    return TOL + dp, TOL + dr, TOL + dr * reach + 2 * dp


def assert_pose_near(T: np.ndarray, expected: np.ndarray, dp: float, dr: float, msg="") -> None:
    from derive.spec.snap import rotation_distance
    assert np.linalg.norm(T[:3, 3] - expected[:3, 3]) <= dp, msg
    assert rotation_distance(T[:3, :3], expected[:3, :3]) <= dr, msg


@pytest.mark.parametrize("name,base,tip", CASES)
def test_jacobians_and_frames_match_pinocchio(name, base, tip, rng):
    """The recognised chain against Pinocchio on the file as written, within the printed
    deviation bound; the chain read with --exact-input to 1e-10."""
    path = _path(name)
    pc = None
    for spec in (load_urdf(path, base, tip), load_urdf(path, base, tip, tolerance=None)):
        model = SerialModel(spec)
        pc = pc or PinocchioChain(path, spec)
        dp, dr, dj = bounds(spec)
        J = evaluator(model.J, model.q)
        J_tool = evaluator(model.jacobian(frame="tool"), model.q)
        T = evaluator(model.fk, model.q)
        links = [evaluator(model.pose(k + 1), model.q) for k in range(model.n)]
        for _ in range(3):
            q = ref.random_q(spec, rng)
            pc.configure(q)
            for got, ref_J in ((J(*q), pc.jacobian(pc.tip, local=False)),
                               (J_tool(*q), pc.jacobian(pc.tip, local=True))):
                np.testing.assert_allclose(got[:3], ref_J[:3], rtol=0, atol=dj)
                np.testing.assert_allclose(got[3:], ref_J[3:], rtol=0, atol=dr)
            assert_pose_near(T(*q), pc.placement(pc.tip), dp, dr)
            for k, f in enumerate(links):
                assert_pose_near(f(*q), pc.placement(pc.links[k]), dp, dr, f"link {k + 1}")


@pytest.mark.parametrize("name,base,tip", [c for c in CASES if c.id in
                                           ("panda", "z1", "odd_axes_a", "odd_axes_l1_b")])
def test_link_frame_jacobians_match_pinocchio(name, base, tip, rng):
    """Link k's twist is the first k columns of J at frame k's origin, in frame k."""
    path = _path(name)
    spec = load_urdf(path, base, tip)
    model = SerialModel(spec)
    pc = PinocchioChain(path, spec)
    q = ref.random_q(spec, rng)
    pc.configure(q)
    for k in range(1, model.n + 1):
        Jk = evaluator(model.jacobian(frame=k, point=k), model.q)(*q)
        expected = pc.jacobian(pc.links[k - 1], local=True)
        np.testing.assert_allclose(Jk[:, :k], expected[:, :k], rtol=0, atol=TOL)
        np.testing.assert_allclose(expected[:, k:], 0, atol=TOL)


def test_every_shipped_urdf_parses():
    if ERD is None:
        pytest.skip("example-robot-data is not installed")
    files = sorted(ERD.rglob("*.urdf"))
    assert len(files) > 20
    failed = {}
    for f in files:
        try:
            read_urdf(str(f))
        except Exception as exc:  # noqa: BLE001 - collected and compared below
            failed[f.name] = str(exc)
    # ur3.urdf in example-robot-data is an empty <robot> (its xacro expanded to nothing)
    assert set(failed) <= {"ur3.urdf"}, failed
    if "ur3.urdf" in failed:
        assert "has no <link>" in failed["ur3.urdf"]


@slow
def test_every_chain_of_every_shipped_urdf_matches_pinocchio(rng):
    """Root to every leaf of every shipped URDF (about 400 chains of 1..7 moving joints; chains
    through mimic joints, or with no moving joint, are refused and counted)."""
    if ERD is None:
        pytest.skip("example-robot-data is not installed")
    from derive.errors import SpecError
    checked = refused = 0
    for f in sorted(ERD.rglob("*.urdf")):
        try:
            robot = read_urdf(str(f))
        except SpecError:
            continue
        parents = {j.parent for j in robot.joints.values()}
        for leaf in (link for link in robot.links if link not in parents):
            try:
                spec = load_urdf(str(f), None, leaf)
            except SpecError as exc:
                assert "mimic" in exc.message or "no moving joint" in exc.message \
                    or "same link" in exc.message, exc
                refused += 1
                continue
            if spec.n > 7:
                continue
            model = SerialModel(spec)
            pc = PinocchioChain(str(f), spec)
            q = ref.random_q(spec, rng)
            pc.configure(q)
            _, dr, dj = bounds(spec)
            J, expected = evaluator(model.J, model.q)(*q), pc.jacobian(pc.tip, local=False)
            np.testing.assert_allclose(J[:3], expected[:3], rtol=0, atol=dj,
                                       err_msg=f"{f.name} -> {leaf}")
            np.testing.assert_allclose(J[3:], expected[3:], rtol=0, atol=dr,
                                       err_msg=f"{f.name} -> {leaf}")
            checked += 1
    assert checked > 300 and refused < checked


# -- the test_kinematics battery on URDF spec files --------------------------------------------

# robots/ur5.yaml is in robots/, so test_kinematics itself runs it; iiwa14_aligned.urdf is
# checked equal to the DH iiwa14 (test_urdf_dh.py), which test_kinematics runs. Frames and
# Jacobians at every link are Pinocchio's business above; these are the rest.
FIXTURES = [DATA / "odd_axes_a.yaml", DATA / "odd_axes_b.yaml"]
BATTERY = [tk.test_fk_matches_plain_dh_matrices, tk.test_velocity_propagation_equals_jacobian,
           tk.test_link_velocities_equal_link_jacobians,
           tk.test_jacobian_dot_matches_finite_differences]


@pytest.mark.parametrize("check", BATTERY, ids=[f.__name__[5:] for f in BATTERY])
@pytest.mark.parametrize("path", FIXTURES, ids=[p.stem for p in FIXTURES])
def test_kinematics_battery(path, check, rng):
    check(path, rng)


@pytest.mark.parametrize("angles,extract", [("zyz", tk._zyz), ("rpy", tk._rpy)])
@pytest.mark.parametrize("path", FIXTURES, ids=[p.stem for p in FIXTURES])
def test_analytical_jacobian_battery(path, angles, extract, rng):
    tk.test_analytical_jacobian_is_derivative_of_angles(path, angles, extract, rng)


def test_urdf_spec_looks_like_a_serial_spec():
    spec = load_spec(str(ROOT / "robots" / "ur5.yaml"))
    assert (spec.name, spec.kind, spec.n, spec.convention) == ("ur5", "serial", 6, "urdf")
    assert spec.q == sp.symbols("q1:7", real=True)
    assert spec.parameters == {} and spec.symbols == {} and spec.parameter_values() == {}
    assert spec.base is None and spec.tool is None
    assert [j.type for j in spec.joints] == ["revolute"] * 6
    assert [j.name for j in spec.joints][:2] == ["shoulder_pan_joint", "shoulder_lift_joint"]
    assert spec.joints[0].qlim == (-2 * sp.pi, 2 * sp.pi)
    assert all(j.offset == 0 and j.flip is False for j in spec.joints)
    assert spec.path.endswith("ur5.yaml") and spec.urdf.endswith("ur5.urdf")
    assert (spec.base_link, spec.tip_link) == ("base_link", "tool0")


def test_commands_print_urdf_chains(capsys):
    from derive.cli.main import main
    ur5 = str(ROOT / "robots" / "ur5.urdf")
    assert main(["jacobian", ur5, "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    model = SerialModel(load_urdf(ur5))
    assert doc["joint_names"][0] == "shoulder_pan_joint" and doc["parameters"] == {}
    M = sp.Matrix([[sp.sympify(e, locals={str(q): q for q in model.q}) for e in row]
                   for row in doc["matrix"]])
    q = np.linspace(-1.2, 1.3, 6)
    np.testing.assert_allclose(evaluator(M, model.q)(*q), evaluator(model.J, model.q)(*q),
                               rtol=0, atol=1e-12)
    assert main(["jacobian", ur5]) == 0
    text = capsys.readouterr().out
    assert "column 2 (q2: shoulder_lift_joint, revolute)" in text and "convention: urdf" in text
    assert "c23" in text and "3.14159" not in text
    assert main(["fk", ur5, "--base", "shoulder_link", "--tip", "wrist_1_link",
                 "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["joint_names"] == ["shoulder_lift_joint", "elbow_joint", "wrist_1_joint"]
    assert doc["matrix"][3] == ["0", "0", "0", "1"]


def _ur5_sub_chain(tmp_path, capsys):
    import derive
    from derive.cli.main import main
    ur5 = str(ROOT / "robots" / "ur5.urdf")
    links = ["--base", "shoulder_link", "--tip", "wrist_1_link"]
    assert main(["generate", ur5, *links, "--out", str(tmp_path / "cli"), "--quiet"]) == 0
    capsys.readouterr()
    return ur5, links, derive.load(ur5, base="shoulder_link", tip="wrist_1_link")


def test_generate_takes_the_chain_of_a_urdf(tmp_path, capsys):
    # a sub-chain of the UR5 (3 joints) through the command line and through the API: both
    # emit that chain, not the file's default one
    from derive.cli.main import main
    ur5, _, model = _ur5_sub_chain(tmp_path, capsys)
    assert "#define UR5_N 3" in (tmp_path / "cli" / "ur5" / "ur5.h").read_text()
    model.generate(tmp_path / "api")
    for name in ("ur5.h", "ur5.c", "ur5.py", "test_ur5.c"):
        assert (tmp_path / "api" / "ur5" / name).read_bytes() == \
            (tmp_path / "cli" / "ur5" / name).read_bytes(), name
    assert main(["generate", ur5, ur5, "--base", "shoulder_link", "--out",
                 str(tmp_path / "two")]) == 2
    assert "--base selects the chain of one .urdf file" in capsys.readouterr().err


@pytest.mark.slow
def test_verify_takes_the_chain_of_a_urdf(tmp_path, capsys, gcc_only):
    from derive.cli.main import main
    ur5, links, model = _ur5_sub_chain(tmp_path, capsys)
    report = model.verify(configs=2)
    assert report.ok and report.scores
    assert main(["verify", ur5, *links, "--configs", "2", "--quiet", "--dir",
                 str(tmp_path / "cli")]) == 0
    assert "checks passed" in capsys.readouterr().out
