"""Every malformed input of the corpus (tests/malformed.py): exit 2, one line naming file,
line and field, no traceback, nothing written; through `generate` and the kind's own command.

The CLI runs in-process (derive.cli.main) so the few hundred cases stay fast; a sample runs
as a real subprocess to prove no traceback reaches stderr. Cases that build a model before
they fail (closed chains that do not assemble, a 100k-link URDF) are marked slow.
"""
from __future__ import annotations

import collections
import importlib
import os
import pathlib
import subprocess
import sys

import pytest

from derive.cli.main import main
from derive.errors import one_line
from malformed import Case, corpus, handwritten, robot_mutations, urdf_mutations

CASES = corpus()
COMMAND = {"serial": "jacobian", "urdf": "jacobian", "closed_chain": "closed"}


def _params(cases: list[Case]):
    return [pytest.param(c, id=c.id, marks=[pytest.mark.slow] if c.slow else [])
            for c in cases]


def test_the_corpus_is_large_and_half_mutations():
    mutations = len(robot_mutations()) + len(urdf_mutations())
    assert len(CASES) >= 200
    assert mutations >= len(CASES) / 2
    ids = collections.Counter(c.id for c in CASES)
    assert not [i for i, n in ids.items() if n > 1]
    assert len(handwritten()) >= 150


def _write(case: Case, root: pathlib.Path) -> str:
    inputs = root / "in"
    inputs.mkdir()
    for name, data in {**case.files, **{k: v.encode() for k, v in case.aux.items()}}.items():
        p = inputs / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    return str(inputs / case.entry)


def check_error(case: Case, path: str, rc: int, out: str, err: str) -> None:
    assert rc == 2, (rc, err)
    assert out == ""
    assert "Traceback" not in err
    assert err.endswith("\n") and err.count("\n") == 1, err
    prefix = f"derive: error: {one_line(path)}"
    assert err.startswith(prefix), err
    rest = err[len(prefix):]
    if case.line is not None:
        assert rest.startswith(f":{case.line}: "), err
        rest = rest[len(f":{case.line}: "):]
    else:
        rest = rest.split(": ", 1)[1] if rest.startswith(":") else rest[2:]
    if case.field is not None:
        assert rest.startswith(case.field), err
    assert case.needs in err


@pytest.mark.parametrize("case", _params(CASES))
def test_malformed_input_is_one_located_line(case: Case, tmp_path, capsys):
    path = _write(case, tmp_path)
    out_dir = tmp_path / "out"
    for command in case.commands or ("generate", COMMAND[case.kind]):
        argv = [command, path, *case.extra]
        if command == "generate":
            argv += ["--out", str(out_dir)]
        rc = main(argv)
        captured = capsys.readouterr()
        check_error(case, path, rc, captured.out, captured.err)
        assert not out_dir.exists() or not any(out_dir.iterdir())


# one serial, one URDF and one closed-chain case in make test (each process is about 0.7 CPU-s
# of imports); the others under make test-all. Every case also runs in process above.
SUBPROCESS_SAMPLE = ["power-0", "urdf-entity-bomb", "closed-tower-constraint"]
SUBPROCESS_SLOW = ["nest-flow-5000", "alias-bomb", "newline-in-name"]


@pytest.mark.parametrize("cid", SUBPROCESS_SAMPLE + [
    pytest.param(c, marks=pytest.mark.slow) for c in SUBPROCESS_SLOW])
def test_no_traceback_reaches_stderr(cid, tmp_path):
    case = next(c for c in CASES if c.id == cid)
    path = _write(case, tmp_path)
    env = dict(os.environ, PYTHONPATH=str(pathlib.Path(__file__).resolve().parent.parent))
    p = subprocess.run([sys.executable, "-m", "derive", "generate", path, "--out",
                        str(tmp_path / "out")], capture_output=True, text=True, env=env,
                       timeout=600)
    check_error(case, path, p.returncode, p.stdout, p.stderr)
    assert not (tmp_path / "out").exists()


def _one_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def test_budget_stops_generic_geometry_naming_the_stage(tmp_path, capsys):
    """Eight joints with generic twists are within the joint limit but take the simplifier
    many minutes: the budget stops it with one line naming the stage and the field the work
    follows (joints, at its line), nothing written."""
    rows = "".join(f"  - {{type: revolute, a: 0.{i + 1}, alpha: {0.3 + i / 10}, d: 0.{i + 2}}}\n"
                   for i in range(8))
    spec = tmp_path / "g8.yaml"
    spec.write_text(f"name: g8\nconvention: standard\njoints:\n{rows}")
    # 0.3 s: loading the spec takes a few hundredths, so the budget runs out in the derivation
    rc = main(["--budget", "0.3", "generate", str(spec), "--out", str(tmp_path / "out"),
               "--quiet"])
    err = _one_error(capsys)
    assert rc == 2 and err.startswith(f"derive: error: {spec}:3: joints: "), err
    assert "0.3 s of CPU time" in err, err
    stage = err.split(": ")[4]
    assert stage in ("building the kinematic model", "deriving the functions to emit",
                     "simplifying and emitting code"), err
    assert not (tmp_path / "out").exists()


ROBOTS_DIR = pathlib.Path(__file__).resolve().parent.parent / "robots"
ONE_JOINT = "name: one\nconvention: standard\njoints:\n  - {type: revolute, a: 1, alpha: 0, d: 0}\n"


def test_a_budget_error_names_the_spec_it_stopped_in_among_several(tmp_path, capsys):
    """`generate` with several specs: the error names the spec whose work ran out (its
    joints line), not `<input>` or the first spec."""
    first = tmp_path / "one.yaml"
    first.write_text(ONE_JOINT)
    iiwa = ROBOTS_DIR / "iiwa14.yaml"
    line = next(i for i, t in enumerate(iiwa.read_text().splitlines(), 1)
                if t.startswith("joints:"))
    # the one-joint spec costs a few hundredths once this process has generated it (the first
    # generate of a process also imports what generating needs); the iiwa14, over a CPU
    # second: a budget of 0.5 s runs out in the second spec with a wide margin either way
    assert main(["generate", str(first), "--out", str(tmp_path / "warm"), "--quiet"]) == 0
    capsys.readouterr()
    rc = main(["--budget", "0.5", "generate", str(first), str(iiwa), "--out",
               str(tmp_path / "out"), "--quiet"])
    err = _one_error(capsys)
    assert rc == 2 and err.startswith(f"derive: error: {iiwa}:{line}: joints: "), err
    assert "<input>" not in err and "CPU time" in err, err
    assert not (tmp_path / "out").exists()


def test_a_budget_error_in_a_closed_chain_names_its_constraints(tmp_path, capsys):
    spec = ROBOTS_DIR / "rps3.yaml"
    line = next(i for i, t in enumerate(spec.read_text().splitlines(), 1)
                if t.startswith("constraints:"))
    # loading the spec takes a few hundredths, generating it about half a CPU second
    rc = main(["--budget", "0.2", "generate", str(spec), "--out", str(tmp_path / "out"),
               "--quiet"])
    err = _one_error(capsys)
    assert rc == 2 and err.startswith(f"derive: error: {spec}:{line}: constraints: "), err


def test_a_budget_error_in_a_urdf_names_the_chain_at_its_first_joint(capsys):
    urdf = pathlib.Path(__file__).resolve().parent / "data" / "integer_axes.urdf"
    line = next(i for i, t in enumerate(urdf.read_text().splitlines(), 1)
                if "<joint" in t and 'type="fixed"' not in t)
    # the URDF reader is imported when the first URDF is read: in a process that has read
    # none yet, importing it would spend most of a 0.05 s budget before the chain is known
    importlib.import_module("derive.spec.urdf")
    rc = main(["--budget", "0.05", "singularities", str(urdf)])
    err = _one_error(capsys)
    assert rc == 2 and err.startswith(f"derive: error: {urdf}:{line}: chain "), err


def test_a_budget_error_that_library_code_wraps_is_still_the_budget_error():
    """numpy's polynomial arithmetic catches any exception and raises "ValueError: Coefficient
    arrays have no common type" from it; the budget's signal landing there once turned the
    one-line error into a traceback (a CI run of the URDF case above). The budget error in
    the chain is what comes out."""
    from derive import budget

    def wrapping_library():
        try:
            while True:
                pass
        except Exception as exc:
            raise ValueError("Coefficient arrays have no common type") from exc

    with pytest.raises(budget.BudgetExceeded, match="stopped after 0.05 s"):
        with budget.limited(0.05):
            wrapping_library()
    with pytest.raises(ValueError, match="not the budget"):   # other errors pass unchanged
        with budget.limited(5):
            raise ValueError("not the budget")


def test_a_budget_error_that_library_code_swallows_is_still_the_budget_error():
    """numpy's ``Polynomial.__add__`` catches any exception and answers NotImplemented, so
    Python raises "TypeError: unsupported operand type(s) for +" with no trace of the budget
    (a CI run of the URDF case above, when the signal landed there). Once the budget is
    spent, what comes out is the budget error; a command within its budget keeps its own."""
    from derive import budget

    def swallowing_library() -> object:
        try:
            while True:
                pass
        except Exception:
            return NotImplemented

    with pytest.raises(budget.BudgetExceeded, match="stopped after 0.05 s"):
        with budget.limited(0.05):
            if swallowing_library() is NotImplemented:
                raise TypeError("unsupported operand type(s) for +")
    with pytest.raises(TypeError, match="within the budget"):
        with budget.limited(5):
            raise TypeError("within the budget")


def test_a_budget_error_before_the_chain_is_known_says_there_is_no_line(tmp_path, capsys):
    """Still reading a 30,000-link URDF when the budget runs out: no line or field exists
    for the work yet, and the error says so."""
    links = "".join(f'<link name="l{i}"/>' for i in range(30001))
    joints = "".join(f'<joint name="j{i}" type="{"revolute" if i == 0 else "fixed"}">'
                     f'<parent link="l{i}"/><child link="l{i + 1}"/><axis xyz="0 0 1"/>'
                     f'<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
                     for i in range(30000))
    urdf = tmp_path / "long.urdf"
    urdf.write_text(f'<robot name="long">{links}{joints}</robot>')
    rc = main(["--budget", "0.3", "jacobian", str(urdf)])
    err = _one_error(capsys)
    assert rc == 2 and err.startswith(f"derive: error: {urdf}: "), err
    assert err.rstrip().endswith("no line or field to point at: the work was on the file as "
                                 "a whole"), err


def test_a_recursion_error_names_the_spec_line_and_field(tmp_path, capsys, monkeypatch):
    """The last guard (recursion depth) locates its error like the budget, and names the
    spec being worked on among several."""
    from derive.codegen import generate as codegen_generate
    real = codegen_generate.build_unit

    def deep(spec, **kw):
        if spec.name == "five_bar":
            raise RecursionError("maximum recursion depth exceeded")
        return real(spec, **kw)
    monkeypatch.setattr(codegen_generate, "build_unit", deep)
    first = tmp_path / "one.yaml"
    first.write_text(ONE_JOINT)
    spec = ROBOTS_DIR / "five_bar.yaml"
    line = next(i for i, t in enumerate(spec.read_text().splitlines(), 1)
                if t.startswith("constraints:"))
    rc = main(["generate", str(first), str(spec), "--out", str(tmp_path / "out"), "--quiet"])
    err = _one_error(capsys)
    assert rc == 2 and err.startswith(
        f"derive: error: {spec}:{line}: constraints: deriving the functions to emit: the "
        "expressions are nested too deeply to derive (RecursionError)"), err


def test_two_specs_with_one_name_name_the_second(tmp_path, capsys):
    first, second = tmp_path / "one.yaml", tmp_path / "again.yaml"
    first.write_text(ONE_JOINT)
    second.write_text(ONE_JOINT)
    rc = main(["generate", str(first), str(second), "--out", str(tmp_path / "out"), "--quiet"])
    err = _one_error(capsys)
    assert rc == 2 and err.startswith(f"derive: error: {second}: name: its name 'one' is "
                                      f"also the name of {first}"), err
    assert not (tmp_path / "out").exists()


def test_an_angle_that_looks_like_degrees_warns(tmp_path, capsys):
    spec = tmp_path / "s.yaml"
    spec.write_text("name: arm\nconvention: standard\njoints:\n"
                    "  - {type: revolute, a: 1, alpha: 0, d: 0, offset: -90}\n"
                    "  - {type: revolute, a: 1, alpha: 90deg, d: 0, qlim: [-3*pi, 170]}\n"
                    "  - {type: prismatic, a: 1, alpha: 0, theta: 0, offset: 100}\n")
    assert main(["jacobian", str(spec)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err == [
        f"derive: warning: {spec}:4: joints[1].offset: angle -90 has no unit and is more "
        "than 2 pi: it is read as -90 radians; for degrees write -90deg",
        f"derive: warning: {spec}:5: joints[2].qlim: angle 170 has no unit and is more than "
        "2 pi: it is read as 170 radians; for degrees write 170deg"]


def test_an_output_directory_that_cannot_be_made_is_one_line(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    spec = pathlib.Path(__file__).resolve().parent.parent / "robots" / "planar2r.yaml"
    rc = main(["generate", str(spec), "--out", str(blocker / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"derive: error: {blocker}") and "cannot write" in err, err
