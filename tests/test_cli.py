"""The command line: JSON that sympify reads back to the model, help, formats, frames."""
from __future__ import annotations

import ast
import gc
import json
import pathlib
import subprocess
import sys

import pytest
import sympy as sp

from derive.cli.main import main
from derive.kinematics.serial import SerialModel
from derive.spec.load import load_spec

ROOT = pathlib.Path(__file__).resolve().parent.parent
PUMA = str(ROOT / "robots" / "puma560.yaml")


def _run(capsys, *argv: str) -> str:
    assert main(list(argv)) == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("frame,point", [("base", "tool"), ("tool", "tool"), ("3", "wrist")])
def test_jacobian_json_reads_back_to_the_model(capsys, frame, point):
    data = json.loads(_run(capsys, "jacobian", PUMA, "--format", "json", "--frame", frame,
                           "--point", point))
    assert set(data) == {"name", "joints", "parameters", "frame", "point", "rows", "matrix"}
    assert data["name"] == "puma560"
    assert data["joints"] == [f"q{i}" for i in range(1, 7)]
    assert data["parameters"] == {"a2": 0.4318, "a3": 0.0203, "d3": 0.15005, "d4": 0.4318}
    assert data["rows"] == ["vx", "vy", "vz", "wx", "wy", "wz"]
    model = SerialModel(load_spec(PUMA))
    f = int(frame) if frame.isdigit() else frame
    J = model.jacobian(f, point)
    names = {s.name: s for s in list(model.q) + list(model.spec.symbols.values())}
    back = sp.Matrix([[sp.sympify(e, locals=names) for e in row] for row in data["matrix"]])
    assert back.shape == (6, 6)
    assert all(sp.expand(a - b) == 0 for a, b in zip(back, J))


def test_fk_json_and_text(capsys):
    data = json.loads(_run(capsys, "fk", PUMA, "--format", "json"))
    assert len(data["matrix"]) == 4 and data["matrix"][3] == ["0", "0", "0", "1"]
    text = _run(capsys, "fk", PUMA)
    assert "px  =" in text and "c23" in text


def test_text_uses_seed_notation(capsys):
    out = _run(capsys, "jacobian", str(ROOT / "robots" / "anthropomorphic.yaml"))
    assert "vx = -(a2*c2 + a3*c23)*s1" in out
    assert "sin(" not in out.split("\n", 3)[3]


def test_latex(capsys):
    out = _run(capsys, "jacobian", str(ROOT / "robots" / "planar2r.yaml"), "--format", "latex")
    assert out.startswith("J = \\begin{bmatrix}") and "s_{12}" in out


def test_numeric_geometry(capsys):
    out = _run(capsys, "jacobian", str(ROOT / "robots" / "planar2r.yaml"), "--numeric")
    assert "a1" not in out and "1.0*s1" in out


def test_bad_frame_is_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["jacobian", PUMA, "--frame", "elbow"])
    assert exc.value.code == 2
    assert main(["jacobian", PUMA, "--frame", "9"]) == 2
    assert "no frame 9" in capsys.readouterr().err


def test_no_wrist_is_one_line_error(capsys):
    assert main(["jacobian", str(ROOT / "robots" / "scara.yaml"), "--point", "wrist"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "no wrist centre" in err


def test_command_line_parser_imports_no_heavy_library():
    # every command pays for what building the parser imports; sympy and numpy alone are
    # about 0.4 s of a command's start-up, so only the chosen handler imports them
    code = ("import sys; from derive.cli.main import build_parser; build_parser(); "
            "print(sorted(m for m in ('sympy', 'numpy', 'jinja2', 'casadi', 'mpmath', 'flint', "
            "'importlib.metadata') if m in sys.modules))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin"})
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"


def test_help_lists_every_command():
    res = subprocess.run([sys.executable, "-m", "derive", "--help"], capture_output=True,
                         text=True, cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin"})
    assert res.returncode == 0
    from derive.cli.main import build_parser
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    for name in sub.choices:
        assert name in res.stdout


def test_the_command_process_freezes_its_objects_at_the_end_and_callers_do_not():
    # the process's own command freezes what it made when it ends (no collection at exit);
    # main(argv) leaves a caller's objects to the collector
    code = ("import gc, sys\nfrom derive.cli import main as m\ncalls = []\n"
            "freeze = gc.freeze\ngc.freeze = lambda: (calls.append(1), freeze())\n"
            "rc = m.main(['fk', 'no-such-spec.yaml'])\nafter_argv = len(calls)\n"
            "sys.argv = ['derive', 'fk', 'no-such-spec.yaml']\nrc2 = m.main()\n"
            "print(repr((rc, after_argv, rc2, len(calls))), file=sys.stderr)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin"})
    assert res.returncode == 0, res.stderr
    rc, after_argv, rc2, calls = ast.literal_eval(res.stderr.strip().splitlines()[-1])
    # an error exit too: after the imports' freeze (_collect_rarely) and at the end
    assert (rc, after_argv, rc2, calls) == (2, 0, 2, 2)


def test_the_command_process_tunes_the_garbage_collector_and_callers_keep_theirs():
    # `derive` / `python -m derive` (main() with no argv) collects rarely; main(argv), as a
    # test or a script calls it, leaves the caller's thresholds as they were
    code = ("import gc, sys\nfrom derive.cli import main as m\nbefore = gc.get_threshold()\n"
            "sys.argv = ['derive', '--help']\ntry:\n    m.main()\nexcept SystemExit:\n    pass\n"
            "print(repr((before, gc.get_threshold(), m.GC_THRESHOLDS)), file=sys.stderr)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin"})
    assert res.returncode == 0, res.stderr
    before, after, wanted = ast.literal_eval(res.stderr.strip().splitlines()[-1])
    assert after == wanted != before
    mine = gc.get_threshold()
    with pytest.raises(SystemExit):
        main(["--help"])
    assert gc.get_threshold() == mine
