"""Malformed specs: one line naming file, line and field; exit code 2; no traceback; no output."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from derive.cli.main import main

GOOD = """\
name: arm
convention: standard
parameters: {a1: 1.0, a2: 0.5}
joints:
  - {type: revolute, a: a1, alpha: 0, d: 0}
  - {type: revolute, a: a2, alpha: 0, d: 0}
"""


def _replace(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new)


J1 = "  - {type: revolute, a: a1, alpha: 0, d: 0}"
# (id, spec text, line, field, words the message must contain)
CASES = [
    ("missing-convention", _replace("convention: standard\n", ""), None, "convention",
     "no default"),
    ("unknown-convention", _replace("standard", "craig"), 2, "convention", "unknown convention"),
    ("unknown-joint-type", _replace(J1, "  - {type: spherical, a: a1, alpha: 0, d: 0}"), 5,
     "joints[1].type", "unknown joint type"),
    ("unknown-symbol", _replace("a: a1", "a: a7"), 5, "joints[1].a", "unknown symbol 'a7'"),
    ("string-for-number", _replace("a: a1", "a: 'one metre'"), 5, "joints[1].a", "unknown symbol 'one'"),
    ("list-for-number", _replace("d: 0}", "d: [1, 2]}", ), 5, "joints[1].d", "got a list"),
    ("bool-for-number", _replace("alpha: 0, d: 0}\n  - {type: revolute, a: a2",
                                 "alpha: true, d: 0}\n  - {type: revolute, a: a2"), 5,
     "joints[1].alpha", "got a boolean"),
    ("joints-not-a-list", _replace(J1 + "\n", "").replace(
        "  - {type: revolute, a: a2, alpha: 0, d: 0}", "  first: {type: revolute}"), 5, "joints",
     "expected a list"),
    ("empty-joint-list", GOOD.split("joints:")[0] + "joints: []\n", 4, "joints", "empty"),
    ("non-identifier-name", _replace("name: arm", "name: my arm"), 1, "name",
     "not an identifier"),
    ("c-keyword-name", _replace("name: arm", "name: int"), 1, "name", "C keyword"),
    ("duplicate-parameter", _replace("{a1: 1.0, a2: 0.5}", "\n  a1: 1.0\n  a1: 2.0\n  a2: 0.5"),
     5, "parameters.a1", "duplicate"),
    ("nan", _replace("a: a1", "a: .nan"), 5, "joints[1].a", "not a finite number"),
    ("inf", _replace("a: a1", "a: -.inf"), 5, "joints[1].a", "not a finite number"),
    ("injection-import", _replace("a: a1", "a: \"__import__('os').system('touch pwned')\""), 5,
     "joints[1].a", "unexpected character"),
    ("injection-attribute", _replace("a: a1", "a: a1.__class__"), 5, "joints[1].a",
     "unexpected character"),
    ("injection-lambda", _replace("a: a1", "a: 'lambda: 1'"), 5, "joints[1].a",
     "unexpected character ':'"),
    ("injection-call", _replace("a: a1", "a: exec(a1)"), 5, "joints[1].a",
     "unknown symbol 'exec'"),
    ("division-by-zero", _replace("a: a1", "a: a1/0"), 5, "joints[1].a", "division by zero"),
    ("invalid-yaml", _replace(J1, "  - {type: revolute, a: a1, alpha: 0, d: 0"), 6, None,
     "invalid YAML"),
    ("missing-alpha", _replace("alpha: 0, d: 0}\n  - {type: revolute, a: a2",
                               "d: 0}\n  - {type: revolute, a: a2"), 5, "joints[1].alpha",
     "missing alpha"),
    ("theta-on-revolute", _replace("a: a1, alpha: 0, d: 0}", "a: a1, alpha: 0, d: 0, theta: 1}"),
     5, "joints[1].theta", "its variable"),
    ("bad-qlim", _replace("d: 0}\n  - {type: revolute, a: a2", "d: 0, qlim: [1, -1]}\n"
                          "  - {type: revolute, a: a2"), 5, "joints[1].qlim", "not below"),
    ("short-tool-xyz", GOOD + "tool: {xyz: [0, 0]}\n", 7, "tool.xyz", "expected 3 values"),
    ("non-boolean-flip", _replace("d: 0}\n  - {type: revolute, a: a2", "d: 0, flip: maybe}\n"
                                  "  - {type: revolute, a: a2"), 5, "joints[1].flip",
     "true or false"),
    ("reserved-parameter", _replace("{a1: 1.0, a2: 0.5}", "{a1: 1.0, a2: 0.5, q1: 2}"), 3,
     "parameters.q1", "reserved"),
    ("sympy-clash-parameter", _replace("{a1: 1.0, a2: 0.5}", "{a1: 1.0, a2: 0.5, I: 2}"), 3,
     "parameters.I", "clashes"),
    ("unknown-top-level-field", GOOD + "colour: red\n", 7, "colour", "unknown field"),
    ("python-tag", _replace("a: a1", "a: !!python/object:os.system a1"), 5, None,
     "not allowed"),
    ("duplicate-key-in-joint", _replace("a: a1, alpha: 0", "a: a1, a: 2, alpha: 0"), 5,
     "joints[1].a", "duplicate"),
    ("missing-type", _replace("{type: revolute, a: a1", "{a: a1"), 5, "joints[1].type",
     "missing joint type"),
    ("empty-file", "", None, None, "empty"),
    ("top-level-list", "- 1\n- 2\n", 1, None, "expected a mapping"),
    ("sqrt-negative", _replace("a: a1", "a: sqrt(-2)"), 5, "joints[1].a", "negative"),
]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_spec_one_line_error(case, tmp_path, capsys, monkeypatch):
    name, text, line, field, words = case
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    monkeypatch.chdir(tmp_path)
    code = main(["jacobian", str(path)])
    out, err = capsys.readouterr()
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    msg = lines[0]
    prefix = f"derive: error: {path}"
    assert msg.startswith(prefix + (f":{line}:" if line else ":")), msg
    if field:
        assert f" {field}: " in msg, msg
    assert words in msg, msg
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.yaml"]


def test_missing_file(capsys):
    assert main(["fk", "/nonexistent/robot.yaml"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("derive: error: /nonexistent/robot.yaml: cannot read file")


def test_injection_runs_nothing_in_a_real_process(tmp_path):
    """End to end: a real process, exit code 2, one stderr line, and the payload never ran."""
    spec = tmp_path / "evil.yaml"
    payload = tmp_path / "pwned"
    spec.write_text(_replace("a: a1", f"a: \"__import__('os').system('touch {payload}')\""))
    env = dict(os.environ, PYTHONPATH=os.path.dirname(os.path.dirname(__file__)))
    res = subprocess.run([sys.executable, "-m", "derive", "jacobian", str(spec)],
                         capture_output=True, text=True, env=env, cwd=tmp_path)
    assert res.returncode == 2
    assert res.stdout == ""
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr
    assert not payload.exists()


def test_the_good_spec_is_good(tmp_path, capsys):
    """The malformed cases above are all edits of this spec, which loads."""
    path = tmp_path / "good.yaml"
    path.write_text(textwrap.dedent(GOOD))
    assert main(["jacobian", str(path)]) == 0
    assert "column 2 (q2, revolute)" in capsys.readouterr().out
