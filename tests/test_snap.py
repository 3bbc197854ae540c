"""Recognising the geometry a URDF meant (derive.spec.snap): which values snap, that every
snap is reported (text, JSON, header), that the frames' deviation is measured and bounded,
that the options and the spec field work, and that what is left prints without roundoff."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp
from conftest import ROOT

from derive.cli.main import main
from derive.kinematics.chain import drop_roundoff
from derive.kinematics.numeric import evaluator
from derive.kinematics.serial import SerialModel
from derive.spec.load import load_spec
from derive.spec.snap import (exact_angle, exact_axis, exact_length, link_frames, numeric_joint,
                              rotation_distance, sample_configurations)
from derive.spec.tolerance import Tolerance
from derive.spec.urdf import load_urdf

DATA = ROOT / "tests" / "data"

# what exporters write: six significant digits, pi to 5 decimals, float noise for zero
EXPORTED = """<?xml version="1.0"?>
<robot name="exported">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="tip"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 5.19179e-17 0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.05 0 0" rpy="-1.5708 0 3.14159"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="j3" type="revolute">
    <parent link="l2"/><child link="l3"/>
    <origin xyz="0.4 -2.55351e-15 0" rpy="0 0 0.4"/>
    <axis xyz="0.000001 0.707107 0.707107"/>
    <limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
  <joint name="t" type="fixed">
    <parent link="l3"/><child link="tip"/>
    <origin xyz="0.3 0 0.05" rpy="1.0472 0 0"/>
  </joint>
</robot>
"""


@pytest.fixture()
def exported(tmp_path):
    path = tmp_path / "exported.urdf"
    path.write_text(EXPORTED)
    return str(path)


# -- one value ---------------------------------------------------------------------------------

def test_angles_snap_to_multiples_of_pi_over_12():
    tol = Tolerance().angle
    assert exact_angle(1.5708, tol) == sp.pi / 2          # 3.7e-6 away
    assert exact_angle(-3.14158, tol) == -sp.pi           # SO-100's, 1.3e-5 away
    assert exact_angle(0.261799, tol) == sp.pi / 12
    assert exact_angle(4.18253e-17, tol) == 0
    for genuine in (0.4, 1.8, 0.0486795, 1.5):
        assert exact_angle(genuine, tol) is None
    assert exact_angle(1.5708, 1e-7) is None              # a tighter --snap leaves it


def test_lengths_below_the_tolerance_become_zero():
    assert exact_length(5.19179e-17, 1e-6) == 0 and exact_length(-8.97657e-09, 1e-6) == 0
    assert exact_length(2.2e-5, 1e-6) is None and exact_length(0.0825, 1e-6) is None


def test_axes_become_exact_directions():
    tol = Tolerance().angle
    assert exact_axis((1e-7, -0.99999999, 0), tol)[0] == (0, -1, 0)
    assert exact_axis((0.6, 0, 0.8), tol)[0] == (3, 0, 4)
    assert exact_axis((0, 0.707107, 0.707107), tol)[0] == (0, 1, 1)
    c, s = math.cos(math.pi / 12), math.sin(math.pi / 12)       # 15 degrees: not integers
    exact, change = exact_axis((round(c, 6), round(s, 6), 0), tol)
    assert exact == (sp.cos(sp.pi / 12), sp.sin(sp.pi / 12), 0) and change < 1e-6
    assert exact_axis((0.48, 0.6, 0.64 + 1e-3), tol) is None    # a general direction stays


def test_drop_roundoff_keeps_real_terms_and_drops_cancellation_leftovers():
    x, y = sp.symbols("x y")
    e = (0.36 * sp.sin(x) + 0.8 * sp.cos(x) + sp.Float("8.5e-18")) * sp.cos(y) + 0.1 * x
    assert drop_roundoff(e, 1e-12) == (0.36 * sp.sin(x) + 0.8 * sp.cos(x)) * sp.cos(y) + 0.1 * x
    assert drop_roundoff(1e-6 * x + y, 1e-12) == 1e-6 * x + y


# -- a file as exporters write it ----------------------------------------------------------------

def test_every_snap_is_recorded_with_line_field_written_and_used(exported):
    spec = load_urdf(exported)
    got = {(s.line, s.field): (s.written, s.used) for s in spec.snaps}
    assert got == {
        (6, "joint j1 <origin> xyz y"): ("5.19179e-17", 0),
        (12, "joint j2 <origin> rpy roll"): ("-1.5708", -sp.pi / 2),
        (12, "joint j2 <origin> rpy yaw"): ("3.14159", sp.pi),
        (18, "joint j3 <origin> xyz y"): ("-2.55351e-15", 0),
        (19, "joint j3 <axis> xyz"): ("0.000001 0.707107 0.707107", (0, 1, 1)),
        (24, "joint t <origin> rpy roll"): ("1.0472", sp.pi / 3)}
    assert spec.joints[2].origins[0].rpy[2] == sp.Float("0.4")    # a design angle stays
    assert load_urdf(exported, tolerance=None).snaps == ()


def test_deviation_is_measured_and_bounds_every_configuration(exported, rng):
    spec = load_urdf(exported)
    dev = spec.deviation
    assert 0 < dev.position <= dev.bound_position and 0 < dev.orientation <= dev.bound_orientation
    assert dev.bound_position < 1e-5 and dev.bound_orientation < 3e-5
    written = [numeric_joint(j.written_origins, j.written_axis, True, j.qlim) for j in spec.joints]
    used = [numeric_joint(j.origins, j.axis, True, j.qlim) for j in spec.joints]
    tip_w = numeric_joint(spec.written_tip_origins, (1, 0, 0), True, None).origins
    tip_u = numeric_joint(spec.tip_origins, (1, 0, 0), True, None).origins
    # the measured figure is the largest over the stated configurations
    measured = max(np.linalg.norm(a[:3, 3] - b[:3, 3]) for q in sample_configurations(written, 16)
                   for a, b in zip(link_frames(written, tip_w, q), link_frames(used, tip_u, q)))
    assert measured == pytest.approx(dev.position, rel=1e-12)
    for _ in range(200):   # the bound holds everywhere, not only where it was measured
        q = rng.uniform(-3, 3, spec.n)
        for a, b in zip(link_frames(written, tip_w, q), link_frames(used, tip_u, q)):
            assert np.linalg.norm(a[:3, 3] - b[:3, 3]) <= dev.bound_position
            assert rotation_distance(a[:3, :3], b[:3, :3]) <= dev.bound_orientation
    # and the model built from the recognised chain is that chain
    T = evaluator(SerialModel(spec).fk, SerialModel(spec).q)
    q = np.array([0.3, -0.7, 1.1])
    np.testing.assert_allclose(T(*q), link_frames(used, tip_u, q)[-1], atol=1e-12)


def test_text_and_json_say_what_was_snapped(exported, capsys):
    assert main(["jacobian", exported]) == 0
    text = capsys.readouterr().out
    assert "snapped 6 values to exact geometry" in text and "largest change" in text
    assert "link frames move by at most" in text and "q = 0 and 16 random" in text
    assert main(["jacobian", exported, "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"line": 12, "field": "joint j2 <origin> rpy roll", "written": "-1.5708",
            "used": "-pi/2"}.items() <= doc["snapped"][1].items()
    assert doc["snap"]["frame_deviation"]["bound_position_m"] > 0
    assert main(["singularities", exported, "--rows", "position", "--format", "json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["snapped"]) == 6
    assert main(["fk", exported, "--exact-input", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["snapped"] == [] and doc["snap"]["exact_input"] is True
    assert main(["statics", exported, "--snap", "1e-7"]) == 0     # only the two lengths
    text = capsys.readouterr().out
    assert "snapped 2 values" in text


def test_exact_input_keeps_the_files_numbers(exported, capsys):
    assert main(["jacobian", exported, "--exact-input", "--format", "json"]) == 0
    matrix = json.dumps(json.loads(capsys.readouterr().out)["matrix"])
    assert "3.6732051033466e-6" in matrix        # cos(1.5708): the rounding survives
    assert main(["jacobian", exported, "--format", "json"]) == 0
    matrix = json.dumps(json.loads(capsys.readouterr().out)["matrix"])
    assert "e-" not in matrix and "1.9707" not in matrix and "sin(q2 + 0.4)" in matrix


@pytest.mark.parametrize("argv,message", [
    (["--snap", "abc"], "expected ANGLE or ANGLE,LENGTH"),
    (["--snap", "0.5"], "would merge distinct multiples of pi/12"),
    (["--snap", "1e-5", "--exact-input"], "not allowed with argument"),
])
def test_bad_snap_options_exit_2(exported, argv, message, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["jacobian", exported, *argv])
    assert exc.value.code == 2 and message in capsys.readouterr().err


def test_snap_options_on_a_dh_spec_are_an_error(capsys):
    assert main(["jacobian", str(ROOT / "robots" / "puma560.yaml"), "--exact-input"]) == 2
    assert "recognise the geometry of URDF input" in capsys.readouterr().err


def test_spec_field_snap(tmp_path, exported, capsys):
    def spec(extra: str):
        path = tmp_path / "s.yaml"
        path.write_text(f"name: exp\nkind: urdf\nurdf: {exported}\ntip_link: tip\n{extra}")
        return str(path)
    assert len(load_spec(spec("")).snaps) == 6
    assert load_spec(spec("snap: false\n")).snaps == ()
    assert len(load_spec(spec("snap: {angle: 1.0e-7}\n")).snaps) == 2       # the lengths
    assert len(load_spec(spec("snap: {angle: 1.0e-5, length: 0}\n")).snaps) == 4
    assert len(load_spec(spec("snap: false\n"), snap=Tolerance()).snaps) == 6  # CLI wins
    assert main(["jacobian", spec("snap: {angel: 1}\n")]) == 2
    assert "unknown field 'angel'" in capsys.readouterr().err


def test_generated_header_states_the_snaps(tmp_path, exported):
    from derive.codegen.generate import render_spec
    from derive.codegen.options import Options
    path = tmp_path / "s.yaml"
    path.write_text(f"name: exp\nkind: urdf\nurdf: {exported}\ntip_link: tip\n")
    _, files = render_spec(str(path), Options(), ("c",))
    header = " ".join(line.strip(" *") for line in files["exp.h"].splitlines())
    assert "URDF geometry: snapped 6 values to exact geometry" in header
    assert "link frames move by at most" in header


# -- what is printed after recognition --------------------------------------------------------

def _floats(M: sp.Matrix) -> list[float]:
    return [abs(float(a)) for e in M for a in e.atoms(sp.Float)]


def test_no_roundoff_survives_in_fk_j_and_jdot(exported):
    for path, tip in ((exported, None), (str(DATA / "odd_axes.urdf"), "tip_a"),
                      (str(DATA / "odd_axes.urdf"), "tip_b")):
        model = SerialModel(load_urdf(path, None, tip))
        for M in (model.fk, model.J, model.jacobian_dot()):
            for e in M:
                values = [abs(float(a)) for a in e.atoms(sp.Float)]
                if values:
                    assert min(values) >= 1e-12 * max(values), (path, e)


def test_a_rotation_by_pi_prints_as_a_sign(exported, capsys):
    assert main(["fk", exported]) == 0
    out = capsys.readouterr().out
    assert "+ pi" not in out and "3.14" not in out


def test_numeric_factors_of_det_are_constants_not_conditions(capsys):
    path = str(DATA / "integer_axes.urdf")
    assert main(["singularities", path, "--rows", "position", "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["factors"] and all(f["joints"] for f in doc["factors"])
    assert main(["singularities", path, "--rows", "position"]) == 0
    text = capsys.readouterr().out
    assert "architecture" not in text and "1.4142135623731 = 0" not in text


def test_decimals_print_with_at_most_15_digits_and_no_binary_roundoff(rng):
    """derive/printing/notation.py: a Float prints as the shortest decimal of at most 15
    significant digits within 1e-14 of it (relative): sines computed to 18 digits inside
    derive print like every other number, the roundoff of adding a file's decimals in binary
    does not print, and what prints is that close to the value."""
    from derive.printing import notation
    assert notation.plain(sp.Float("-0.0079") + sp.Float("0.0080778")) == "0.0001778"
    assert notation.plain(sp.Float("0.00790125538621740035", 18)) == "0.0079012553862174"
    assert notation.plain(sp.Float("-0.0303992")) == "-0.0303992"
    for _ in range(200):
        x = sp.Float(float(rng.lognormal(0, 6)) * rng.choice([-1, 1]), 18)
        text = notation.plain(x)
        digits = len(text.lstrip("-").split("e")[0].replace(".", "").strip("0"))
        assert digits <= 15 and abs(float(text) - float(x)) <= 1e-14 * abs(float(x)), (x, text)
    # emitted code keeps every digit a double holds
    from derive.codegen.printers import double_literal
    assert double_literal(sp.Float("0.00790125538621740035", 18)) == "0.007901255386217401"


def test_so101_tip_prints_readable_decimals(capsys):
    """SO-101's tip sits behind a real 2.8 deg rotation (the file's wrist_roll rpy): its
    coefficients print with at most 15 significant digits, none a run of 9s or 0s left by
    binary roundoff, in text and JSON."""
    import re

    import test_urdf as tu
    path = tu._path("erd:so_arm_description/urdf/so101.urdf")
    for fmt in ("text", "json"):
        assert main(["jacobian", path, "--base", "base_link", "--tip", "gripper_frame_link",
                     "--format", fmt]) == 0
        out = capsys.readouterr().out
        body = out if fmt == "text" else json.dumps(json.loads(out)["matrix"])
        if fmt == "text":
            body = body[body.index("column 1"):]          # the entries, not the geometry note
        numbers = re.findall(r"\d+\.\d+(?:e-?\d+)?", body)
        assert numbers and "0.0079012553862174*" in body
        for n in numbers:
            mantissa = n.split("e")[0].replace(".", "").lstrip("0")
            assert len(mantissa) <= 15, n
            assert "9999999" not in mantissa and "0000000" not in mantissa, n


def test_text_moves_signs_out_of_sums_without_changing_the_value(capsys, rng):
    """derive/printing/notation.py: ``-(-a*s5 - b*c5)*s234`` prints as ``(a*s5 + b*c5)*s234``.
    The SO-101 Jacobian printed 24 such double negations before; the rewritten expression
    is the same function (random points), and JSON keeps derive's form."""
    import re

    import test_urdf as tu
    from derive.printing import notation
    path = tu._path("erd:so_arm_description/urdf/so101.urdf")
    assert main(["jacobian", path, "--base", "base_link", "--tip", "gripper_frame_link"]) == 0
    out = capsys.readouterr().out
    body = out[out.index("column 1"):]
    assert "0.0079012553862174*c5)*s234" in body
    assert not re.search(r"-\(-", body), re.search(r".{40}-\(-.{40}", body).group(0)
    spec = load_urdf(path, "base_link", "gripper_frame_link")
    model = SerialModel(spec)
    J = model.J
    moved = J.applyfunc(notation.signs_outward)
    assert moved != J                           # something was rewritten
    diff = evaluator(J - moved, model.q)
    for _ in range(5):
        q = rng.uniform(-math.pi, math.pi, len(model.q))
        assert np.max(np.abs(diff(*q))) < 1e-14
    x, y, z = sp.symbols("x y z")
    assert notation.plain(sp.Mul(-1, -x - y, z)) == "-z*(-x - y)"       # JSON: as computed
    assert notation.text(sp.Mul(-1, -x - y, z), []) == "z*(x + y)"
    assert notation.text(sp.Mul(-x - y, z), []) == "-z*(x + y)"
    assert notation.text(sp.Mul(x - y, z), []) == "z*(x - y)"
    a, b = sp.symbols("a b")
    assert notation.text(-b * (-x * a + y * a + z), []) == "b*(a*x - a*y - z)"   # no -(-
    assert notation.text(-b * (-x * a + y * a + z + b**2), []) == "-b*(-a*x + a*y + b**2 + z)"
