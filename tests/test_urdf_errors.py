"""Bad URDF files and bad chain choices: one line naming file, line and field; exit 2; nothing
on stdout; no traceback. Also: numbers stay exact where the file writes them so."""
from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import pytest
import sympy as sp

from derive.cli.main import main
from derive.spec.urdf import load_urdf

ROOT = pathlib.Path(__file__).resolve().parent.parent

GOOD = """<robot name="t">
  <link name="a"/>
  <link name="b"/>
  <link name="c"/>
  <joint name="j1" type="revolute">
    <parent link="a"/>
    <child link="b"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="b"/>
    <child link="c"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2"/>
  </joint>
</robot>
"""
LAUGHS = """<?xml version="1.0"?>
<!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;">]>
<robot name="&lol2;"/>
"""

# (id, replacements on GOOD or a whole text, extra argv, line (None: none), message part)
CASES = [
    ("malformed", [('xyz="0 0 0.2"', 'xyz="0 0 0.1.2"')], [], 15,
     "joint j2 <origin> xyz: malformed number '0.1.2'"),
    ("count", [('xyz="0 0 0.2"', 'xyz="0 0.2"')], [], 15, "expected 3 numbers, got 2"),
    ("nan", [('rpy="0 0 0"/>\n    <axis xyz="0 1 0"', 'rpy="nan 0 0"/>\n    <axis xyz="0 1 0"')],
     [], 15, "malformed number 'nan'"),
    ("huge", [('xyz="0 0 0.2"', 'xyz="0 0 1e999"')], [], 15, "'1e999' is outside the range"),
    ("xacro_expr", [('xyz="0 0 0.2"', 'xyz="0 0 ${d1}"')], [], 15, "run xacro first"),
    ("unknown_type", [('"j2" type="revolute"', '"j2" type="revolut"')], [], 12,
     "joint j2 type: unknown joint type 'revolut'"),
    ("missing_link", [('<child link="c"/>', '<child link="d"/>')], [], 14,
     "no link named 'd'"),
    ("missing_parent", [('<parent link="b"/>', '<!-- gone -->')], [], 12, "missing <parent>"),
    ("two_parents", [('<parent link="b"/>', '<parent link="a"/>'),
                     ('<child link="c"/>', '<child link="b"/>')], [], 12,
     "link 'b' is already the child of joint 'j1' (line 5); a URDF is a tree"),
    ("loop", [('<parent link="a"/>', '<parent link="c"/>')], [], 5,
     "the joints form a loop: b -> c -> b"),
    ("self_loop", [('<parent link="b"/>', '<parent link="c"/>')], [], 12,
     "joins link 'c' to itself"),
    ("duplicate_link", [('<link name="c"/>', '<link name="b"/>')], [], 4,
     "duplicate link name (first on line 3)"),
    ("duplicate_joint", [('"j2" type', '"j1" type')], [], 12,
     "duplicate joint name (first on line 5)"),
    ("floating", [('"j2" type="revolute"', '"j2" type="floating"')], [], 12,
     "a floating joint is not a single-axis joint"),
    ("mimic", [('<axis xyz="0 1 0"/>', '<mimic joint="j1"/>')], [], 16,
     "mimic joints on the chain are not supported"),
    ("zero_axis", [('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0.0"/>')], [], 16,
     "the axis is the zero vector"),
    ("no_limit", [('<limit lower="-2" upper="2"/>', '<!-- gone -->')], [], 12,
     "missing <limit>"),
    ("limits_swapped", [('<limit lower="-2" upper="2"/>', '<limit lower="2" upper="-2"/>')],
     [], 17, "lower limit 2 is above upper limit -2"),
    ("two_roots", [('<link name="c"/>', '<link name="c"/><link name="d"/>')], [], 4,
     "a second root link besides 'a'"),
    ("mismatched_tag", [('  </joint>\n</robot>', '  </joint2>\n</robot>')], [], 18,
     "invalid XML: mismatched tag"),
    ("entity", [('name="t"', 'name="&t;"')], [], 1, "invalid XML: undefined entity"),
    ("not_robot", [("<robot", "<model"), ("</robot>", "</model>")], [], 1,
     "the root element is <model>, not <robot>"),
    ("xacro_macro", [('<link name="c"/>', '<link name="c"/><xacro:include filename="x"/>')],
     [], 4, "expand it with xacro first"),
    ("billion_laughs", LAUGHS, [], 2, "a DOCTYPE declaration is not allowed"),
    ("external_entity", '<!DOCTYPE r SYSTEM "/etc/passwd">\n<robot/>', [], 1,
     "a DOCTYPE declaration is not allowed"),
    ("not_xml", "hello: world\n", [], 1, "invalid XML: syntax error"),
    ("empty", "", [], 1, "invalid XML: no element found"),
    ("no_links", '<robot name="r">\n</robot>\n', [], 1, "the robot has no <link>"),
    ("unknown_base", [], ["--base", "nope"], None, "--base: no link named 'nope'"),
    ("unknown_tip", [], ["--tip", "nope"], None, "--tip: no link named 'nope'"),
    ("no_path", [], ["--base", "c", "--tip", "a"], None,
     "--base: no path from 'c' to 'a': 'c' is not an ancestor of 'a'"),
    ("same_link", [], ["--base", "b", "--tip", "b"], None, "--tip: base and tip are the same"),
    ("only_fixed", [('"j2" type="revolute"', '"j2" type="fixed"')], ["--base", "b"], None,
     "--tip: no moving joint between 'b' and 'c'"),
    ("several_leaves", [('<link name="c"/>', '<link name="c"/><link name="d"/>'),
                        ("</robot>", '<joint name="j3" type="fixed"><parent link="b"/>'
                         '<child link="d"/></joint>\n</robot>')], [], None,
     "--tip: link 'a' has 2 leaf links below it (c, d); name the tip link"),
]


def _text(spec) -> str:
    if isinstance(spec, str):
        return spec
    text = GOOD
    for old, new in spec:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


def _run(capsys, argv) -> tuple[int, str, str]:
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def test_the_good_file_is_good(tmp_path, capsys):
    path = tmp_path / "t.urdf"
    path.write_text(GOOD)
    rc, out, err = _run(capsys, ["jacobian", str(path)])
    assert (rc, err) == (0, "") and "column 2 (q2: j2, revolute)" in out


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_urdf_one_line_error(case, tmp_path, capsys):
    _, spec, argv, line, message = case
    path = tmp_path / "bad.urdf"
    path.write_text(_text(spec))
    rc, out, err = _run(capsys, ["jacobian", str(path), *argv])
    assert rc == 2 and out == ""
    assert err.count("\n") == 1, err
    where = f"{path}:{line}: " if line is not None else f"{path}: "
    assert err.startswith(f"derive: error: {where}"), err
    assert message in err, err


def test_spec_file_errors_name_the_spec_line(tmp_path, capsys):
    (tmp_path / "t.urdf").write_text(GOOD)
    cases = [
        ("name: t\nkind: urdf\n", 1, "urdf: missing urdf"),
        ("name: t\nkind: urdf\nurdf: t.urdf\nbase_link: a\ntip_link: zz\n", 5,
         "tip_link: no link named 'zz'"),
        ("name: t\nkind: urdf\nurdf: t.urdf\nbase_link: c\ntip_link: a\n", 4,
         "base_link: no path from 'c' to 'a'"),
        ("name: t\nkind: urdf\nurdf: t.urdf\nconvention: standard\n", 4,
         "convention: unknown field 'convention'"),
        ("name: t\nkind: urdf\nurdf: missing.urdf\n", None, "cannot read file"),
    ]
    for text, line, message in cases:
        spec = tmp_path / "t.yaml"
        spec.write_text(text)
        rc, out, err = _run(capsys, ["fk", str(spec)])
        assert rc == 2 and out == "" and err.count("\n") == 1, err
        if line is not None:
            assert err.startswith(f"derive: error: {spec}:{line}: "), err
        assert message in err, err
    # an error inside the URDF names the URDF's line
    (tmp_path / "t.urdf").write_text(_text([('xyz="0 0 0.2"', 'xyz="0 0 x"')]))
    spec.write_text("name: t\nkind: urdf\nurdf: t.urdf\n")
    rc, out, err = _run(capsys, ["fk", str(spec)])
    assert rc == 2 and err.startswith(f"derive: error: {tmp_path / 't.urdf'}:15: "), err
    # --base/--tip belong to .urdf files
    rc, out, err = _run(capsys, ["jacobian", str(ROOT / "robots" / "ur5.yaml"), "--tip", "tool0"])
    assert rc == 2 and "--base/--tip select the links of a .urdf file" in err


def test_exit_code_and_no_traceback_from_the_command(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text(LAUGHS)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-m", "derive", "jacobian", str(path)],
                          capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr


def test_numbers_stay_as_written(tmp_path):
    text = _text([('xyz="0 0 0.1" rpy="0 0 0"', 'xyz="0.0 1 -0" rpy="1.5708 1.5707963267948966 -3"'),
                  ('<limit lower="-1" upper="1"/>',
                   '<limit lower="-3.141592653589793" upper="1.5"/>')])
    path = tmp_path / "n.urdf"
    path.write_text(text)
    spec = load_urdf(str(path), tolerance=None)     # --exact-input
    (x, y, z), (roll, pitch, yaw) = spec.joints[0].origins[0].xyz, spec.joints[0].origins[0].rpy
    assert x is sp.S.Zero and y is sp.S.One and z is sp.S.Zero
    assert isinstance(roll, sp.Float) and roll == sp.Float("1.5708")
    assert spec.snaps == () and "exactly as written" in spec.snap_summary()
    recognised = load_urdf(str(path))                  # 1.5708 is 3.7e-6 from pi/2
    assert recognised.joints[0].origins[0].rpy == (sp.pi / 2, sp.pi / 2, sp.Integer(-3))
    assert [(s.line, s.field, s.written, s.used) for s in recognised.snaps] == \
        [(spec.joints[0].line + 3, "joint j1 <origin> rpy roll", "1.5708", sp.pi / 2)]
    assert pitch == sp.pi / 2 and yaw == sp.Integer(-3)
    assert spec.joints[0].qlim == (-sp.pi, sp.Float("1.5"))
    assert spec.joints[1].axis == (0, 1, 0) and all(isinstance(c, sp.Integer)
                                                   for c in spec.joints[1].axis)
    # a length that happens to be the double of pi/4 stays a Float: only angles are angles
    path.write_text(_text([('xyz="0 0 0.1"', 'xyz="0 0 0.7853981633974483"')]))
    assert isinstance(load_urdf(str(path)).joints[0].origins[0].xyz[2], sp.Float)
