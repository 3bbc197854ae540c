"""``derive dh``: the DH table of a serial chain, written as a spec that derive loads.

FK of the written spec must equal the source's at random configurations, checked here with
models built independently of the converter's own check: the source's symbolic FK (DH specs in
robots/, the same written out as URDFs by test_urdf_dh, robots/ur5.urdf) and Pinocchio's
placements (the example-robot-data arms).
"""
from __future__ import annotations

import json
import pathlib

import numpy as np
import pytest
import sympy as sp

import reference as ref
from derive.cli.main import main
from derive.kinematics.dh_table import NoDHTable, convert, spec_text
from derive.kinematics.numeric import evaluator
from derive.kinematics.serial import SerialModel
from derive.spec.load import load_spec
from derive.spec.urdf import load_urdf
from test_urdf import ERD, PinocchioChain
from test_urdf_dh import DH, ODD_DH, dh_as_urdf

ROOT = pathlib.Path(__file__).resolve().parent.parent
CONVENTIONS = ("standard", "modified")


def _write_and_load(spec, convention: str, tmp_path: pathlib.Path):
    model = SerialModel(spec, numeric_geometry=True)
    conv = convert(model, convention, name="converted", source=str(spec.path))
    out = tmp_path / f"converted_{convention}.yaml"
    out.write_text(conv.yaml)
    return conv, load_spec(str(out))


def _same_fk(source, written, rng, count: int = 5, atol: float = 1e-10) -> None:
    a = SerialModel(source, numeric_geometry=True)
    b = SerialModel(written, numeric_geometry=True)
    assert written.convention in CONVENTIONS and b.n == a.n
    f, g = evaluator(a.fk, a.q), evaluator(b.fk, b.q)
    for _ in range(count):
        q = ref.random_q(source, rng)
        np.testing.assert_allclose(g(*q), f(*q), rtol=0, atol=atol)


@pytest.fixture(params=[p.stem for p in DH] + list(ODD_DH))
def dh_spec(request, tmp_path):
    if request.param in ODD_DH:
        path = tmp_path / f"{request.param}.yaml"
        path.write_text(ODD_DH[request.param])
        return load_spec(str(path))
    return load_spec(str(next(p for p in DH if p.stem == request.param)))


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_dh_specs_convert_to_either_convention(dh_spec, convention, tmp_path, rng):
    _, written = _write_and_load(dh_spec, convention, tmp_path)
    _same_fk(dh_spec, written, rng)


@pytest.mark.parametrize("convention", CONVENTIONS)
def test_dh_specs_written_as_urdf_come_back_as_dh(dh_spec, convention, tmp_path, rng):
    """DH spec -> URDF (one fixed joint per constant motion) -> derive dh -> the same FK."""
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(dh_as_urdf(dh_spec))
    chain = load_urdf(str(urdf))
    conv, written = _write_and_load(chain, convention, tmp_path)
    _same_fk(dh_spec, written, rng)
    # flips and offsets are carried: the written joints are as many and of the same types
    assert [j.type for j in written.joints] == [j.type for j in dh_spec.joints]


def test_ur5_urdf_gives_the_published_lengths_exactly(tmp_path, rng):
    spec = load_spec(str(ROOT / "robots" / "ur5.urdf"))
    for convention in CONVENTIONS:
        conv, written = _write_and_load(spec, convention, tmp_path)
        _same_fk(spec, written, rng)
        rows = conv.table.rows
        # UR5: d1, a2, a3, d4, d5, d6 (signs follow the frames chosen)
        assert [abs(r.d) for r in rows] == [sp.Rational(s) for s in
                                            ("0.089159", "0", "0", "0.10915", "0.09465",
                                             "0.0823")]
        assert [abs(r.a) for r in rows] == [0, sp.Rational("0.425"), sp.Rational("0.39225"),
                                            0, 0, 0]
        assert all(r.alpha in (0, sp.pi / 2, -sp.pi / 2) for r in rows)
        assert all(r.theta == 0 and not r.flip for r in rows)
        assert written.parameters["d1"] == sp.Float("0.089159")


def test_cli_prints_the_table_and_writes_a_spec_derive_loads(tmp_path, capsys, rng):
    out = tmp_path / "ur5_dh.yaml"
    assert main(["dh", str(ROOT / "robots" / "ur5.urdf"), "--convention", "modified",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "modified (Craig) convention" in text
    assert "shoulder_lift_joint" in text and f"wrote {out}" in text
    written = load_spec(str(out))
    assert written.name == "ur5_dh" and written.convention == "modified"
    _same_fk(load_spec(str(ROOT / "robots" / "ur5.urdf")), written, rng)
    assert main(["fk", str(out)]) == 0


def test_written_spec_loads_without_warnings_when_limits_pass_two_pi(tmp_path, capsys):
    """ur_description writes limits of +-6.28318530718 (4e-13 past 2 pi): the written spec
    states them in degrees, so loading it warns of no unitless angle, and the limits are
    the file's."""
    urdf = tmp_path / "ur5.urdf"
    urdf.write_text((ROOT / "robots" / "ur5.urdf").read_text().replace("6.283185307179586",
                                                                     "6.28318530718"))
    out = tmp_path / "ur5_dh.yaml"
    assert main(["dh", str(urdf), "--out", str(out)]) == 0
    capsys.readouterr()
    written = load_spec(str(out))
    assert main(["fk", str(out)]) == 0
    assert "no unit" not in capsys.readouterr().err
    assert "deg" in out.read_text()
    source = load_spec(str(urdf))
    wide = 0
    for a, b in zip(written.joints, source.joints):
        assert float(a.qlim[1]) == pytest.approx(float(b.qlim[1]), rel=1e-14)
        wide += float(b.qlim[1]) > 2 * np.pi
    assert wide >= 2


def test_cli_json(capsys):
    assert main(["dh", str(ROOT / "robots" / "puma560.yaml"), "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["convention"] == "standard" and len(data["rows"]) == 6
    assert {"theta", "d", "a", "alpha", "type"} <= set(data["rows"][0])
    assert data["fk_deviation"]["position"] < 1e-12


def test_cli_errors(tmp_path, capsys):
    assert main(["dh", str(ROOT / "robots" / "rps3.yaml")]) == 2
    assert "serial chains" in capsys.readouterr().err
    assert main(["dh", str(ROOT / "robots" / "ur5.urdf"), "--name", "9bad"]) == 2
    assert "--name" in capsys.readouterr().err
    assert main(["dh", str(ROOT / "robots" / "ur5.urdf"), "--out",
                 str(tmp_path / "missing" / "x.yaml")]) == 2
    assert not (tmp_path / "missing").exists()


NEARLY_PARALLEL = """<robot name="skewed">
  <link name="l0"/><link name="l1"/><link name="l2"/>
  <joint name="j1" type="continuous"><parent link="l0"/><child link="l1"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.5 0.1 0" rpy="1e-7 0 0"/><axis xyz="0 0 1"/></joint>
</robot>
"""


def test_nearly_parallel_axes_have_no_usable_table(tmp_path, capsys):
    """Axes 1e-7 rad from parallel, 0.1 m apart: the common normal is 1e6 m away."""
    path = tmp_path / "skewed.urdf"
    path.write_text(NEARLY_PARALLEL)
    with pytest.raises(NoDHTable, match=r"joints j1 and j2 .* from parallel"):
        convert(SerialModel(load_urdf(str(path), tolerance=None)), "standard", name="x",
                source="x")
    assert main(["dh", str(path), "--exact-input"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "no usable DH table" in err
    # exactly parallel at the same offset is fine: a planar pair
    path.write_text(NEARLY_PARALLEL.replace('rpy="1e-7 0 0"', 'rpy="0 0 0"'))
    assert main(["dh", str(path)]) == 0


def test_spec_text_is_the_spec_grammar():
    from derive.spec.expr import parse_expression
    for value in (sp.pi / 2, -5 * sp.pi / 12, sp.Rational("0.089159"), sp.Rational(1, 3),
                  sp.sqrt(50773) / 1000, sp.sqrt(2) * sp.Rational(17, 40), sp.Float(0.3),
                  sp.Integer(-2)):
        text = spec_text(value)
        assert abs(float(parse_expression(text, {})) - float(value)) < 1e-15, text
    assert spec_text(sp.Rational("-0.425")) == "-0.425"
    assert spec_text(sp.atan2(3, 4)) == "0.643501108793284"      # 15 digits


# -- example-robot-data arms against Pinocchio -------------------------------------------------
ARMS = [
    ("ur_description/urdf/ur5_robot.urdf", None, "tool0"),
    ("ur_description/urdf/ur3_robot.urdf", "base_link", "ee_link"),
    ("ur_description/urdf/ur10_joint_limited_robot.urdf", None, "tool0"),
    ("panda_description/urdf/panda.urdf", None, "panda_hand_tcp"),
    ("kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector"),
    ("xarm_description/urdf/xarm7.urdf", None, "link_eef"),
    ("z1_description/urdf/z1.urdf", None, "gripperStator"),
    ("so_arm_description/urdf/so100.urdf", None, "jaw"),
    ("so_arm_description/urdf/so101.urdf", None, "gripper_frame_link"),
    ("talos_data/robots/talos_left_arm.urdf", None, "gripper_left_base_link"),
]


@pytest.mark.parametrize("convention", ["standard",
                                        pytest.param("modified", marks=pytest.mark.slow)])
@pytest.mark.parametrize("name,base,tip", ARMS, ids=[a[0].split("/")[-1][:-5] for a in ARMS])
def test_vendor_arms_dh_fk_equals_pinocchio(name, base, tip, convention, tmp_path, rng):
    if ERD is None:
        pytest.skip("example-robot-data is not installed")
    path = str(ERD / name)
    spec = load_urdf(path, base, tip, tolerance=None)     # the file as written, as Pinocchio
    _, written = _write_and_load(spec, convention, tmp_path)
    pc = PinocchioChain(path, spec)
    model = SerialModel(written, numeric_geometry=True)
    T = evaluator(model.fk, model.q)
    for _ in range(5):
        q = ref.random_q(spec, rng)
        pc.configure(q)
        np.testing.assert_allclose(T(*q), pc.placement(pc.tip), rtol=0, atol=1e-9)
