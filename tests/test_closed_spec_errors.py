"""Malformed closed-chain specs: one line naming file, line and field; exit 2; no output."""
from __future__ import annotations

import pytest

from derive.cli.main import main

GOOD = """\
name: mech
kind: closed_chain
parameters: {d: 0.3, l1: 0.25, l2: 0.35}
actuated: [theta1, theta2]
passive:
  - phi1
  - {name: phi2, type: revolute}
chains:
  left:
    convention: standard
    joints:
      - {type: revolute, var: theta1, a: l1, alpha: 0, d: 0}
      - {type: revolute, var: phi1, a: l2, alpha: 0, d: 0}
  right:
    convention: standard
    base: {xyz: [d, 0, 0]}
    joints:
      - {type: revolute, var: theta2, a: l1, alpha: 0, d: 0}
      - {type: revolute, var: phi2, a: l2, alpha: 0, d: 0}
points:
  mid: {centroid: [left, right]}
  p0: [0, 0, 0]
constraints:
  - {coincide: [left, right], axes: [x, y]}
output:
  point: mid
home: {theta1: 120deg, theta2: 60deg, phi1: -60deg, phi2: 60deg}
"""

BODY = """\
name: slider
kind: closed_chain
parameters: {r: 1}
actuated: [{name: s, type: prismatic}]
passive: [a]
bodies:
  plate:
    xyz: [s, 0, 0]
    rpy: [0, 0, a]
    points: {p: [r, 0, 0], q: [0, r, 0], u: [2*r, 0, 0]}
constraints:
  - s + r*cos(a) - 1
output:
  point: plate.p
  body: [plate, plate.p, plate.q]
"""


def _edit(base: str, old: str, new: str) -> str:
    assert old in base, old
    return base.replace(old, new)


CASES = [
    ("missing-actuated", _edit(GOOD, "actuated: [theta1, theta2]\n", ""), None, "actuated",
     "missing list of actuated"),
    ("empty-passive", _edit(GOOD, "passive:\n  - phi1\n  - {name: phi2, type: revolute}",
                            "passive: []"), 5, "passive", "empty"),
    ("variable-is-parameter", _edit(GOOD, "[theta1, theta2]", "[theta1, l1]"), 4,
     "actuated[2]", "name of a parameter"),
    ("duplicate-variable", _edit(GOOD, "[theta1, theta2]", "[theta1, theta1]"), 4,
     "actuated[2]", "duplicate"),
    ("reserved-variable", _edit(GOOD, "[theta1, theta2]", "[theta1, q2]"), 4, "actuated[2]",
     "reserved"),
    ("bad-variable-type", _edit(GOOD, "type: revolute}\nchains", "type: spherical}\nchains"), 7,
     "passive[2].type", "unknown variable type"),
    ("variable-unknown-field", _edit(GOOD, "type: revolute}\nchains", "kind: revolute}\nchains"),
     7, "passive[2].kind", "unknown field"),
    ("not-square", _edit(GOOD, "axes: [x, y]}", "axes: [x, y, z]}"), 24, "constraints",
     "3 equations for 2 passive"),
    ("constant-equation", _edit(GOOD, "  - {coincide: [left, right], axes: [x, y]}",
                                "  - l1 - l2\n  - theta1 + phi1"), 24, "constraints[1]",
     "does not depend"),
    ("unknown-symbol", _edit(GOOD, "  - {coincide: [left, right], axes: [x, y]}",
                             "  - l3*cos(theta1) - phi1\n  - theta2 + phi2"), 24,
     "constraints[1]", "unknown symbol 'l3'"),
    ("injection", _edit(GOOD, "  - {coincide: [left, right], axes: [x, y]}",
                        "  - \"__import__('os').system('true')\"\n  - phi1"), 24,
     "constraints[1]", "unexpected character"),
    ("unknown-point", _edit(GOOD, "[left, right], axes", "[left, elbow], axes"), 24,
     "constraints[1].coincide[2]", "unknown point 'elbow'"),
    ("same-point", _edit(GOOD, "[left, right], axes", "[left, left], axes"), 24,
     "constraints[1].coincide", "the same"),
    ("bad-axis", _edit(GOOD, "axes: [x, y]}", "axes: [x, w]}"), 24, "constraints[1].axes",
     "distinct axes"),
    ("two-helpers", _edit(GOOD, "axes: [x, y]}", "axes: [x, y], distance: [left, right]}"), 24,
     "constraints[1]", "expected an equation"),
    ("distance-without-length", _edit(GOOD, "{coincide: [left, right], axes: [x, y]}",
                                      "{distance: [left, right]}"), 24,
     "constraints[1].length", "missing length"),
    ("negative-length", _edit(GOOD, "{coincide: [left, right], axes: [x, y]}",
                              "{distance: [left, right], length: -1}"), 24,
     "constraints[1].length", "positive"),
    ("chain-without-convention", _edit(GOOD, "  left:\n    convention: standard\n", "  left:\n"),
     9, "chains.left.convention", "no default"),
    ("joint-without-var", _edit(GOOD, "var: theta1, ", ""), 12, "chains.left.joints[1].var",
     "missing var"),
    ("joint-unknown-var", _edit(GOOD, "var: theta1, ", "var: theta9, "), 12,
     "chains.left.joints[1].var", "unknown variable 'theta9'"),
    ("var-twice", _edit(GOOD, "var: phi2, ", "var: phi1, "), 19, "chains.right.joints[2].var",
     "already drives"),
    ("joint-unknown-field", _edit(GOOD, "var: theta1, a: l1,", "var: theta1, length: l1,"), 12,
     "chains.left.joints[1].length", "unknown field"),
    ("joint-missing-alpha", _edit(GOOD, "var: theta1, a: l1, alpha: 0,", "var: theta1, a: l1,"),
     12, "chains.left.joints[1].alpha", "missing alpha"),
    ("joint-type-mismatch", _edit(GOOD, "{name: phi2, type: revolute}",
                                  "{name: phi2, type: prismatic}"), 19,
     "chains.right.joints[2].type", "declared prismatic"),
    ("chain-bad-base", _edit(GOOD, "xyz: [d, 0, 0]", "xyz: [d, 0]"), 16,
     "chains.right.base.xyz", "expected 3 values"),
    ("point-clashes-with-chain", _edit(GOOD, "  p0: [0, 0, 0]", "  left: [0, 0, 0]"), 22,
     "points.left", "already the name"),
    ("short-point", _edit(GOOD, "  p0: [0, 0, 0]", "  p0: [0, 0]"), 22, "points.p0",
     "expected [x, y, z]"),
    ("one-point-centroid", _edit(GOOD, "{centroid: [left, right]}", "{centroid: [left]}"), 21,
     "points.mid.centroid", "two or more"),
    ("missing-output", _edit(GOOD, "output:\n  point: mid\n", ""), None, "output",
     "missing output"),
    ("output-unknown-point", _edit(GOOD, "point: mid", "point: tip"), 26, "output.point",
     "unknown point 'tip'"),
    ("output-two-body-points", _edit(GOOD, "point: mid", "point: mid\n  body: [left, right]"), 27,
     "output.body", "expected three points"),
    ("output-unknown-body", _edit(GOOD, "point: mid", "point: mid\n  body: platform"), 27,
     "output.body", "neither a chain nor a body"),
    ("home-missing-value", _edit(GOOD, ", phi2: 60deg}", "}"), 27, "home", "missing values"),
    ("home-unknown-variable", _edit(GOOD, ", phi2: 60deg}", ", phi2: 60deg, phi3: 0}"), 27,
     "home.phi3", "unknown field"),
    ("unknown-top-level-field", GOOD + "legs: []\n", 28, "legs", "unknown field"),
    ("unknown-kind", _edit(GOOD, "closed_chain", "parallel"), 2, "kind", "closed_chain"),
    ("passive-in-no-constraint", _edit(GOOD, "  - {coincide: [left, right], axes: [x, y]}",
                                       "  - theta1 + phi1\n  - theta2 + phi1"), 7, "passive",
     "'phi2' appears in no constraint"),
    ("body-without-xyz", _edit(BODY, "    xyz: [s, 0, 0]\n", ""), 7, "bodies.plate.xyz",
     "missing xyz"),
    ("body-point-uses-variable", _edit(BODY, "p: [r, 0, 0]", "p: [s, 0, 0]"), 10,
     "bodies.plate.points.p[0]", "unknown symbol 's'"),
    ("collinear-body-points", _edit(BODY, "[plate, plate.p, plate.q]",
                                    "[plate, plate.p, plate.u]"), 15, "output.body",
     "collinear"),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_closed_spec_one_line_error(case, tmp_path, capsys, monkeypatch):
    name, text, line, field, words = case
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    monkeypatch.chdir(tmp_path)
    code = main(["closed", str(path)])
    out, err = capsys.readouterr()
    assert code == 2, err
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    msg = lines[0]
    prefix = f"derive: error: {path}"
    assert msg.startswith(prefix + (f":{line}:" if line else ":")), msg
    if field:
        assert f" {field}: " in msg, msg
    assert words in msg, msg
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]


@pytest.mark.parametrize("text", [GOOD, BODY], ids=["chains", "body"])
def test_the_good_specs_are_good(text, tmp_path, capsys):
    path = tmp_path / "good.yaml"
    path.write_text(text)
    assert main(["closed", str(path), "--show", "K,Kstar"]) == 0
    assert "K* = d eta/d phi" in capsys.readouterr().out


@pytest.mark.parametrize("argv,words", [
    (["--at", "theta1=1,phi1=x"], "not a number"),
    (["--at", "theta1=1,omega=2"], "unknown name 'omega'"),
    (["--at", "phi1=1"], "missing theta1"),
    (["--at", "theta1=1,theta1=2"], "given twice"),
    (["--rows", "vx,speed"], "rows must be"),
])
def test_bad_command_line_values(argv, words, capsys):
    import pathlib
    spec = str(pathlib.Path(__file__).resolve().parent.parent / "robots" / "five_bar.yaml")
    assert main(["singularities", spec, *argv]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.strip().splitlines()) == 1 and words in err, err


SLIDER_CRANK = """
name: slider_crank
kind: closed_chain
parameters: {r: 0.1, l: 0.3}
actuated: [theta1]
passive: [phi2, %s]
constraints:
  - r*cos(theta1) + l*cos(phi2) - x
  - r*sin(theta1) - l*sin(phi2)
points:
  slider: [x, 0, 0]
output: {point: slider}
"""


@pytest.mark.parametrize("declared, expected", [("x", "prismatic"),
                                                ("{name: x, type: prismatic}", "prismatic"),
                                                ("{name: x, type: revolute}", "revolute")])
def test_a_bare_slider_variable_is_a_length(tmp_path, declared, expected):
    """A bare name that drives no joint is typed from its use: outside sin/cos a length; a
    declared type always wins; the angle phi2 stays revolute."""
    from derive.spec.load import load_spec
    path = tmp_path / "slider.yaml"
    path.write_text(SLIDER_CRANK % declared)
    spec = load_spec(str(path))
    assert [(v.name, v.type) for v in spec.passive] == [("phi2", "revolute"), ("x", expected)]
    assert spec.actuated[0].type == "revolute"
