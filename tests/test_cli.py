"""The command line: JSON that sympify reads back to the model, help, formats, frames."""
from __future__ import annotations

import ast
import gc
import json
import os
import pathlib
import subprocess
import sys
import textwrap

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


def test_the_command_process_tunes_the_collector_and_exits_without_teardown(capsys):
    # `derive` / `python -m derive` (cli.main.run): the collector is tuned, and the process
    # ends by os._exit once stdout is flushed and the atexit handlers have run, with the
    # command's exit code; main(argv), as a test or a script calls it, changes neither
    spec = str(ROOT / "robots" / "planar2r.yaml")
    code = ("import atexit, gc, sys\nfrom derive.cli import main as m\n"
            "atexit.register(lambda: print('atexit', gc.get_threshold() == m.GC_THRESHOLDS, "
            "file=sys.stderr))\n"
            # an object only the interpreter's teardown would finalise
            "class Torn:\n    def __del__(self):\n        print('teardown', file=sys.stderr)\n"
            "torn = Torn()\nsys.argv = ['derive'] + sys.argv[1:]\nm.run()\n"
            "print('not reached', file=sys.stderr)\n")
    env = {"PYTHONPATH": str(ROOT), "PATH": "/usr/bin"}
    res = subprocess.run([sys.executable, "-c", code, "fk", spec], capture_output=True,
                         text=True, cwd=ROOT, env=env)
    assert res.returncode == 0, res.stderr
    assert res.stderr.split() == ["atexit", "True"]
    assert main(["fk", spec]) == 0
    assert res.stdout == capsys.readouterr().out != ""
    bad = subprocess.run([sys.executable, "-c", code, "fk", spec + ".missing"],
                         capture_output=True, text=True, cwd=ROOT, env=env)
    assert bad.returncode == 2 and "derive: error:" in bad.stderr
    assert "atexit True" in bad.stderr and "teardown" not in bad.stderr
    mine = gc.get_threshold()
    with pytest.raises(SystemExit):
        main(["--help"])
    assert gc.get_threshold() == mine


def test_the_command_process_imports_and_threads_only_what_it_uses():
    # run() stands in for sympy.tensor.tensor (imported by every sum's constructor, with
    # sympy.combinatorics, only to test for tensor terms) and gives numpy's OpenBLAS one
    # thread (it would start a spinning one per further core); a DH spec imports no URDF
    # module (the reader, its recognition, XML)
    code = ("import atexit, json, sys\nfrom derive.cli import main as m\n"
            "atexit.register(lambda: print(json.dumps([sorted(k for k in sys.modules "
            "if k.startswith(('sympy.combinatorics', 'sympy.tensor.tensor', "
            "'derive.spec.urdf', 'derive.spec.snap', 'derive.spec.xmltree'))), "
            "open('/proc/self/status').read().split('Threads:')[1].split()[0], "
            "'numpy' in sys.modules]), file=sys.stderr))\n"
            "sys.argv = ['derive'] + sys.argv[1:]\nm.run()\n")
    res = subprocess.run([sys.executable, "-c", code, "singularities", "--format", "json",
                          str(ROOT / "robots" / "planar2r.yaml")], capture_output=True,
                         text=True, cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin"})
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stderr.strip().splitlines()[-1]) == [["sympy.tensor.tensor"], "1",
                                                               True]
    assert "determinant" in json.loads(res.stdout) and "snapped" not in res.stdout


def test_an_environments_blas_threads_stand(monkeypatch):
    from derive.cli.main import BLAS_THREADS, one_blas_thread
    for name in BLAS_THREADS:
        monkeypatch.delenv(name, raising=False)
    one_blas_thread()
    assert all(os.environ[name] == "1" for name in BLAS_THREADS)
    for name in BLAS_THREADS:
        monkeypatch.setenv(name, "2")
    one_blas_thread()
    assert all(os.environ[name] == "2" for name in BLAS_THREADS)


def test_sympys_tensor_module_is_imported_past_the_stand_in_on_first_other_use():
    # sums build as before; then the first other use imports the real module everywhere
    code = textwrap.dedent("""\
        import sys
        from derive.cli.main import defer_sympy_tensor
        defer_sympy_tensor()
        import sympy as sp
        x = sp.Symbol("x")
        assert str(sp.Add(x, 2 * x ** 2, 1)) == "2*x**2 + x + 1"
        held = sys.modules["sympy.tensor.tensor"]
        assert type(held).__name__ == "_TensorStandIn"
        assert "sympy.combinatorics" not in sys.modules
        from sympy.tensor.tensor import TensExpr
        import sympy.tensor.tensor as T
        assert issubclass(TensExpr, sp.Expr) and T.TensExpr is TensExpr
        assert sys.modules["sympy.tensor.tensor"] is T is sp.tensor.tensor is not held
        assert held.TensExpr is TensExpr and held.TensAdd is T.TensAdd
        L = T.TensorIndexType("L")
        i = T.tensor_indices("i", L)
        A, B = T.tensor_heads("A,B", [L])
        assert isinstance(sp.Add(A(i), B(i)), T.TensAdd)
        print("ok")
        """)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin"})
    assert res.returncode == 0 and res.stdout == "ok\n", res.stderr


def test_a_urdf_chains_singularities_still_say_what_recognition_did(capsys):
    assert main(["singularities", "--format", "json", str(ROOT / "robots" / "ur5.urdf")]) == 0
    assert "snapped" in json.loads(capsys.readouterr().out)


def test_the_normal_exit_when_a_profiler_is_attached_still_freezes_the_heap():
    # with a profiler attached run() takes Python's normal exit (the profiler writes its
    # results then), after freezing what the command made (no collection over it at exit)
    code = ("import gc, sys\nfrom derive.cli import main as m\ncalls = []\n"
            "freeze = gc.freeze\ngc.freeze = lambda: (calls.append(1), freeze())\n"
            "sys.setprofile(lambda *a: None)\nsys.argv = ['derive', 'fk', 'no-such-spec.yaml']\n"
            "try:\n    m.run()\nexcept SystemExit as exc:\n    sys.setprofile(None)\n"
            "    print(repr((exc.code, len(calls))), file=sys.stderr)\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin"})
    # after the imports' freeze (_collect_rarely) and at the end
    assert ast.literal_eval(res.stderr.strip().splitlines()[-1]) == (2, 2), res.stderr
