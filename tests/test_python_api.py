"""The README's "Python API" examples run as doctests, and the API agrees with the command line
because the command line calls it."""
from __future__ import annotations

import doctest
import json
import os
import re

import pytest
from conftest import ROOT

import derive
from derive.api import Model, NotApplicable
from derive.cli.main import main
from derive.errors import SpecError

# robots/ specs are derived once per worker (tests/session_cache.py)
pytestmark = pytest.mark.usefixtures("derived_once")


def readme_examples() -> str:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Python API", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert blocks, "the README's Python API section has no python block"
    return "\n".join(blocks)


def test_readme_python_api_examples_run_as_doctests(monkeypatch, gcc_only):
    # gcc_only: the example's arm.verify() is the planar 2R, whose gcc and clang builds
    # test_codegen_generated verifies; here the point is the API call and its .ok
    monkeypatch.chdir(ROOT)
    parser = doctest.DocTestParser()
    test = parser.get_doctest(readme_examples(), {}, "README.md (Python API)", "README.md", 0)
    assert len(test.examples) >= 20
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0 and result.attempted == len(test.examples)


def test_a_wrong_example_is_caught():
    """The doctest runner above really compares: a changed expectation fails."""
    test = doctest.DocTestParser().get_doctest(">>> 1 + 1\n3\n", {}, "x", "x", 0)
    runner = doctest.DocTestRunner()
    runner.run(test, out=lambda _: None)
    assert runner.summarize(verbose=False).failed == 1


def run_cli(capsys, *argv: str) -> str:
    assert main(list(argv)) == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("stem", ["planar2r", "stanford", "puma560"])
def test_the_api_and_the_cli_print_the_same_jacobian(stem, capsys):
    path = str(ROOT / "robots" / f"{stem}.yaml")
    cli = json.loads(run_cli(capsys, "jacobian", path, "--format", "json"))["matrix"]
    J = derive.load(path).jacobian()
    assert cli == [[str(J[r, c]) for c in range(J.cols)] for r in range(J.rows)]


def test_the_api_and_the_cli_give_the_same_singularity_json(capsys):
    path = str(ROOT / "robots" / "puma560.yaml")
    cli = json.loads(run_cli(capsys, "singularities", path, "--format", "json"))
    assert derive.load(path).singularities().json == cli


def test_closed_chain_singularity_json_is_the_cli_json(capsys):
    path = str(ROOT / "robots" / "four_bar.yaml")
    cli = json.loads(run_cli(capsys, "singularities", path, "--format", "json"))
    assert derive.load(path).singularities().json == cli


def test_what_does_not_apply_is_a_one_line_error():
    four_bar = derive.load(ROOT / "robots" / "four_bar.yaml")
    with pytest.raises(NotApplicable, match="closed chain"):
        four_bar.jacobian()
    with pytest.raises(NotApplicable, match="serial chain"):
        derive.load(ROOT / "robots" / "planar2r.yaml").closed()
    with pytest.raises(SpecError, match="zyz or rpy"):
        derive.load(ROOT / "robots" / "planar2r.yaml").analytical_jacobian("xyz")


def test_bad_input_raises_spec_error_with_file_and_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nconvention: standard\njoints:\n  - {type: revolute, a: 1 +}\n")
    with pytest.raises(SpecError) as exc:
        derive.load(bad)
    assert f"{bad}:4" in str(exc.value)


def test_urdf_chains_load_with_base_and_tip():
    ur5 = derive.load(ROOT / "robots" / "ur5.urdf", base="base_link", tip="tool0")
    assert isinstance(ur5, Model) and len(ur5.q) == 6 and ur5.jacobian().shape == (6, 6)


def test_conditions_display_in_the_compact_notation():
    s = derive.load(ROOT / "robots" / "puma560.yaml").singularities()
    shown = [f._repr_latex_() for f in s.factors]
    assert shown[-1].startswith("$s_{5} = 0") and "c_{23}" in shown[1]
    assert "s_{5}" in s._repr_latex_()


def test_import_derive_is_cheap():
    """The API (and sympy) load on first use of derive.load, not on import derive."""
    import subprocess
    import sys
    code = ("import sys, derive; print('sympy' in sys.modules, derive.__version__); "
            "derive.load; print('sympy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, "PYTHONPATH": str(ROOT)}).stdout.split()
    assert out == ["False", derive.__version__, "True"]


def test_closed_chain_statics_is_jeq_transposed_times_the_wrench():
    """tau = J_eq^T F symbolically, against the numeric J_eq (LU of K*) at home."""
    import numpy as np

    from derive.analysis.closed_statics import actuator_forces
    from derive.kinematics import closed_solve
    four_bar = derive.load(ROOT / "robots" / "four_bar.yaml")
    model = four_bar.closed()
    theta, phi = closed_solve.home_configuration(model)
    F = [0.3, -1.2, 0.0, 0.0, 0.0, 0.7]
    tau = four_bar.statics(F)
    at = {**dict(zip(model.theta, theta)), **dict(zip(model.phi, phi)),
          **model.parameter_values()}
    value = np.array(tau.subs(at).evalf(), dtype=float).ravel()
    expected, status = actuator_forces(model, theta, phi, F)
    assert status == 0 and np.allclose(value, expected, rtol=1e-10, atol=1e-12)
