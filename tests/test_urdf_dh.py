"""A URDF and a DH spec of the same robot give the same kinematics.

Every DH spec in robots/ is written out as a URDF here (one fixed joint per constant DH motion,
one moving joint per variable, numbers as ``repr`` of their doubles), and loaded back; its tool
pose and Jacobians must equal the DH model's. tests/data/iiwa14_aligned.urdf is a hand-written
axis-aligned URDF of robots/iiwa14.yaml; robots/ur5.urdf is checked against the UR5 URDF that
example-robot-data ships.
"""
from __future__ import annotations

import pathlib

import numpy as np
import pytest
import reference as ref
import sympy as sp
from conftest import robot_specs

from derive.kinematics.numeric import evaluator
from derive.kinematics.serial import SerialModel
from derive.spec.load import load_spec
from derive.spec.serial import SerialSpec
from derive.spec.urdf import load_urdf

ROOT = pathlib.Path(__file__).resolve().parent.parent
DH = [p for p in robot_specs("serial") if isinstance(load_spec(str(p)), SerialSpec)]


def _row_motions(spec: SerialSpec, i: int) -> list[tuple[str, str, float | None]]:
    """Joint i's DH row as (kind, axis, value) with value None for the variable's motion."""
    j = spec.joints[i]
    v = spec.parameter_values()

    def num(e) -> float:
        return float(sp.sympify(e).xreplace(v))

    if j.type == "revolute":
        var = [("rot", "z", num(j.offset)), ("rot", "z", None)]
        rest = [("trans", "z", num(j.d))]
    else:
        var = [("rot", "z", num(j.theta)), ("trans", "z", num(j.offset)), ("trans", "z", None)]
        rest = []
    if spec.convention == "standard":
        return var + rest + [("trans", "x", num(j.a)), ("rot", "x", num(j.alpha))]
    return [("rot", "x", num(j.alpha)), ("trans", "x", num(j.a))] + var + rest


def dh_as_urdf(spec: SerialSpec) -> str:
    """URDF text of a DH spec: link frames between every two elementary motions."""
    v = spec.parameter_values()
    lines = [f'<robot name="{spec.name}_urdf">']
    joints: list[str] = []
    count = [0]

    def link() -> str:
        count[0] += 1
        lines.append(f'  <link name="l{count[0]}"/>')
        return f"l{count[0]}"

    def pose_joint(pose, parent: str) -> str:
        child = link()
        xyz = " ".join(repr(float(sp.sympify(e).xreplace(v))) for e in pose.xyz)
        rpy = " ".join(repr(float(sp.sympify(e).xreplace(v))) for e in pose.rpy)
        joints.append(f'  <joint name="f{child}" type="fixed"><parent link="{parent}"/>'
                      f'<child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/></joint>')
        return child

    parent = link()
    if spec.base is not None:
        parent = pose_joint(spec.base, parent)
    for i, j in enumerate(spec.joints):
        for kind, axis, value in _row_motions(spec, i):
            vec = {"x": "1 0 0", "y": "0 1 0", "z": "0 0 1"}[axis]
            if value is None:
                child = link()
                sign = "-" if j.flip else ""
                direction = vec.replace("1", f"{sign}1")
                limit = ""
                if j.qlim is not None:
                    lo, hi = (repr(float(sp.sympify(e).xreplace(v))) for e in j.qlim)
                    limit = f'<limit lower="{lo}" upper="{hi}" effort="1" velocity="1"/>'
                jtype = j.type if (j.qlim is not None or j.type == "prismatic") else "continuous"
                if jtype == "prismatic" and not limit:
                    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
                joints.append(f'  <joint name="q{i + 1}" type="{jtype}"><parent link="{parent}"/>'
                              f'<child link="{child}"/><axis xyz="{direction}"/>{limit}</joint>')
                parent = child
                continue
            if value == 0:
                continue
            child = link()
            text = repr(value)
            origin = (f'xyz="{vec.replace("1", text)}"' if kind == "trans" else
                      f'rpy="{vec.replace("1", text)}"')
            joints.append(f'  <joint name="f{child}" type="fixed"><parent link="{parent}"/>'
                          f'<child link="{child}"/><origin {origin}/></joint>')
            parent = child
    if spec.tool is not None:
        parent = pose_joint(spec.tool, parent)
    return "\n".join(lines + joints + ["</robot>", ""])


# What robots/ lacks: flipped joints, offsets, prismatic offsets, a rotated base, both
# conventions.
ODD_DH = {
    f"odd_{convention}": f"""name: odd_{convention}
convention: {convention}
parameters: {{l1: 0.3, l2: 0.25}}
joints:
  - {{type: revolute, a: 0.1, alpha: pi/2, d: l1, offset: pi/6, flip: true}}
  - {{type: prismatic, a: l2, alpha: -pi/2, theta: pi/2, offset: 0.2, qlim: [-0.1, 0.3]}}
  - {{type: prismatic, a: 0, alpha: 0.4, theta: -0.3, flip: true}}
  - {{type: revolute, a: 0.05, alpha: -pi/2, d: 0.1, offset: -20deg, qlim: [-2, 2]}}
base: {{xyz: [0.1, -0.2, 0.05], rpy: [0.1, -0.2, pi/2]}}
tool: {{xyz: [0, 0, 0.07], rpy: [pi, 0, 0.3]}}
""" for convention in ("standard", "modified")}


@pytest.fixture(params=[p.stem for p in DH] + list(ODD_DH))
def dh_path(request, tmp_path) -> pathlib.Path:
    if request.param in ODD_DH:
        path = tmp_path / f"{request.param}.yaml"
        path.write_text(ODD_DH[request.param])
        return path
    return next(p for p in DH if p.stem == request.param)


def test_dh_spec_written_as_urdf_has_the_same_kinematics(dh_path, tmp_path, rng):
    path = dh_path
    dh_spec = load_spec(str(path))
    urdf = tmp_path / f"{path.stem}.urdf"
    urdf.write_text(dh_as_urdf(dh_spec))
    spec = load_urdf(str(urdf))
    assert spec.n == dh_spec.n
    assert [j.type for j in spec.joints] == [j.type for j in dh_spec.joints]
    dh, ur = SerialModel(dh_spec, numeric_geometry=True), SerialModel(spec)
    for a, b in ((dh.fk, ur.fk), (dh.J, ur.J)):
        f, g = evaluator(a, dh.q), evaluator(b, ur.q)
        for _ in range(3):
            q = ref.random_q(dh_spec, rng)
            np.testing.assert_allclose(g(*q), f(*q), rtol=0, atol=1e-12)
    # exact angles (pi/2 written as 1.5707963267948966) keep the expressions as short as DH
    assert sp.count_ops(ur.J) <= sp.count_ops(dh.J)


def test_axis_aligned_iiwa_urdf_equals_dh_iiwa(rng):
    dh_spec = load_spec(str(ROOT / "robots" / "iiwa14.yaml"))
    spec = load_urdf(str(ROOT / "tests" / "data" / "iiwa14_aligned.urdf"))
    dh, ur = SerialModel(dh_spec, numeric_geometry=True), SerialModel(spec)
    for point in ("tool", "wrist"):
        f = evaluator(dh.jacobian(point=point), dh.q)
        g = evaluator(ur.jacobian(point=point), ur.q)
        for _ in range(4):
            q = ref.random_q(dh_spec, rng)
            np.testing.assert_allclose(g(*q), f(*q), rtol=0, atol=1e-12)
    f, g = evaluator(dh.fk, dh.q), evaluator(ur.fk, ur.q)
    q = ref.random_q(dh_spec, rng)
    np.testing.assert_allclose(g(*q), f(*q), rtol=0, atol=1e-12)
    for a, b in zip(dh_spec.joints, spec.joints):  # 170deg written as 2.9670597283903604
        np.testing.assert_allclose([float(x) for x in b.qlim], [float(x) for x in a.qlim],
                                   rtol=1e-15)
    assert sp.count_ops(ur.J) <= sp.count_ops(dh.J)


def test_robots_ur5_urdf_equals_the_shipped_ur5():
    """robots/ur5.urdf writes pi/2 where ur_description writes 1.57079632679 (5e-12 short)."""
    import test_urdf
    if test_urdf.ERD is None:
        pytest.skip("example-robot-data is not installed")
    ours = SerialModel(load_spec(str(ROOT / "robots" / "ur5.yaml")))
    shipped = SerialModel(load_urdf(str(test_urdf.ERD / "ur_description/urdf/ur5_robot.urdf"),
                                    "base_link", "tool0"))
    assert [j.name for j in ours.spec.joints] == [j.name for j in shipped.spec.joints]
    rng = np.random.default_rng(5)
    for a, b in ((ours.J, shipped.J), (ours.fk, shipped.fk)):
        f, g = evaluator(a, ours.q), evaluator(b, ours.q)
        for _ in range(4):
            q = rng.uniform(-np.pi, np.pi, 6)
            np.testing.assert_allclose(f(*q), g(*q), rtol=0, atol=1e-10)
