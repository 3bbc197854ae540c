"""derive generate / verify from the command line: outputs, atomicity, errors, staleness."""
from __future__ import annotations

import re
import shutil

import numpy as np
import pytest
from conftest import ROOT

from derive.cli.main import main

PLANAR = str(ROOT / "robots" / "planar2r.yaml")
# derived_once (tests/session_cache.py): on the tests that need the planar 2R's files, not on
# the byte-identical regeneration nor on the tests that patch the pipeline


def usage_error(*args: str) -> int:
    with pytest.raises(SystemExit) as exc:
        main(list(args))
    return exc.value.code


@pytest.mark.usefixtures("derived_once")
def test_generate_writes_every_file(tmp_path):
    assert main(["generate", PLANAR, "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in (tmp_path / "planar2r").iterdir()) == [
        "planar2r.c", "planar2r.h", "planar2r.py", "test_planar2r.c"]
    assert main(["generate", PLANAR, "--out", str(tmp_path / "py"), "--lang", "python"]) == 0
    assert [p.name for p in (tmp_path / "py" / "planar2r").iterdir()] == ["planar2r.py"]


def test_generate_replaces_the_directory_and_is_byte_identical(tmp_path):
    assert main(["generate", PLANAR, "--out", str(tmp_path)]) == 0
    first = {p.name: p.read_bytes() for p in (tmp_path / "planar2r").iterdir()}
    # a file an earlier generation of this spec wrote (its banner names the spec) goes ...
    old = first["planar2r.h"].decode().replace("planar2r.h:", "old_file.h:")
    (tmp_path / "planar2r" / "old_file.h").write_text(old)
    assert main(["generate", PLANAR, "--out", str(tmp_path)]) == 0
    again = {p.name: p.read_bytes() for p in (tmp_path / "planar2r").iterdir()}
    assert again == first
    assert [p.name for p in tmp_path.iterdir()] == ["planar2r"]      # no temporaries left
    # ... a file derive did not write stays unless --force
    (tmp_path / "planar2r" / "leftover.txt").write_text("old")
    assert main(["generate", PLANAR, "--out", str(tmp_path)]) == 2
    assert (tmp_path / "planar2r" / "leftover.txt").exists()
    assert main(["generate", PLANAR, "--out", str(tmp_path), "--force"]) == 0
    assert {p.name: p.read_bytes() for p in (tmp_path / "planar2r").iterdir()} == first


@pytest.mark.usefixtures("derived_once")
def test_float_and_runtime_params_builds(tmp_path):
    assert main(["generate", PLANAR, "--out", str(tmp_path), "--scalar", "float",
                 "--runtime-params", "--lang", "c"]) == 0
    h = (tmp_path / "planar2r" / "planar2r.h").read_text()
    c = (tmp_path / "planar2r" / "planar2r.c").read_text()
    assert "typedef struct planar2r_params" in h
    assert "void planar2r_jacobian(const planar2r_params *p, const float q[PLANAR2R_N], " \
           "float J[6*PLANAR2R_N]);" in h
    assert "double" not in c.split("#include <math.h>")[1]
    assert "sinf(" in c and " sin(" not in c


def test_bad_spec_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, monkeypatch):
    # every stage prints its progress line, as the good spec's stages do on a slow machine:
    # the error is still one line of its own
    monkeypatch.setattr("derive.printing.progress.THRESHOLD_SECONDS", 0.0)
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nconvention: standard\njoints:\n  - {type: revolute, a: 1, "
                   "alpha: 0, d: oops}\n")
    out = tmp_path / "out"
    assert main(["generate", PLANAR, str(bad), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines()
             if not re.fullmatch(r"derive generate planar2r: .* done in \d+\.\d\d s", ln)]
    assert len(lines) == 1 and "bad.yaml:4" in lines[0] and "joints[1].d" in lines[0], err
    assert len(err.splitlines()) > 1                  # the progress lines were there
    assert not out.exists()          # the good spec was not written either


def test_usage_errors_exit_2(tmp_path, capsys):
    assert usage_error("generate", PLANAR, "--lang", "fortran", "--out", str(tmp_path)) == 2
    assert usage_error("generate", PLANAR, "--scalar", "half") == 2
    assert main(["generate", str(tmp_path / "missing.yaml")]) == 2
    assert main(["verify", str(tmp_path / "missing.yaml")]) == 2
    assert not list(tmp_path.iterdir())


@pytest.mark.usefixtures("derived_once")
def test_check_reports_stale_output(tmp_path):
    assert main(["generate", PLANAR, "--out", str(tmp_path)]) == 0
    assert main(["generate", "--check", PLANAR, "--out", str(tmp_path)]) == 0
    target = tmp_path / "planar2r" / "planar2r.c"
    target.write_text(target.read_text().replace("0.0;", "0.5;", 1))
    assert main(["generate", "--check", PLANAR, "--out", str(tmp_path)]) == 1
    shutil.rmtree(tmp_path / "planar2r")
    assert main(["generate", "--check", PLANAR, "--out", str(tmp_path)]) == 1


def test_specs_without_a_provider_are_skipped_explicitly(tmp_path, monkeypatch, capsys):
    from derive.codegen import build
    monkeypatch.setattr(build, "MODELS", {})
    assert main(["generate", PLANAR, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"skip {PLANAR}: no code-generation provider for kind 'serial'" in err
    assert not (tmp_path / "planar2r").exists()


def test_verify_fails_when_the_emitted_code_is_wrong(monkeypatch, capsys, gcc_only):
    """A printer bug (every literal 1% off) must make verify fail with exit 1."""
    from derive.codegen import printers
    real = printers.double_literal
    monkeypatch.setattr(printers, "double_literal",
                        lambda v: real(float(v) * 1.01))
    assert main(["verify", PLANAR, "--configs", "2"]) == 1
    out = capsys.readouterr()
    assert "FAIL" in out.out and "verification failed" in out.err


def test_python_module_shapes_batches_and_complex_step(rng):
    ns: dict = {}
    code = (ROOT / "generated" / "puma560" / "puma560.py").read_text()
    assert "sympy" not in code
    exec(compile(code, "puma560.py", "exec"), ns)
    q = rng.uniform(-1, 1, 6)
    J = ns["jacobian"](q)
    assert J.shape == (6, 6) and J.dtype == np.float64
    batch = rng.uniform(-1, 1, (2, 3, 6))
    Jb = ns["jacobian"](batch)
    assert Jb.shape == (2, 3, 6, 6)
    np.testing.assert_allclose(Jb[1, 2], ns["jacobian"](batch[1, 2]), rtol=0, atol=1e-15)
    assert ns["fk"](q).shape == (4, 4)
    assert ns["jacobian_dot_qdot"](q, q).shape == (6,)
    assert ns["jacobian_dot_qdot"](batch, q).shape == (2, 3, 6)     # broadcasting
    z = q.astype(complex)
    z[1] += 1e-30j
    dT = np.imag(ns["fk"](z)) / 1e-30
    np.testing.assert_allclose(dT[:3, 3], J[:3, 1], atol=1e-14)
    np.testing.assert_allclose(ns["fk"](list(q)), ns["fk"](q))
    with pytest.raises(ValueError):
        ns["jacobian"](np.zeros(5))


@pytest.mark.usefixtures("derived_once")
def test_runtime_params_python_matches_baked(tmp_path, rng):
    spec = ROOT / "robots" / "planar3r.yaml"
    assert main(["generate", str(spec), "--out", str(tmp_path), "--lang", "python",
                 "--runtime-params"]) == 0
    ns: dict = {}
    exec(compile((tmp_path / "planar3r" / "planar3r.py").read_text(), "planar3r.py", "exec"),
         ns)
    q = rng.uniform(-1, 1, 3)
    T0 = ns["fk"](q)
    T1 = ns["fk"](q, ns["DEFAULT_PARAMS"]._replace(l3=ns["DEFAULT_PARAMS"].l3 + 0.1))
    np.testing.assert_allclose(T1[:3, 3] - T0[:3, 3], 0.1 * T0[:3, 0], atol=1e-15)
    import reference as ref

    from derive.spec.load import load_spec
    np.testing.assert_allclose(T0, ref.fk(load_spec(str(spec)), q), atol=1e-14)


@pytest.mark.usefixtures("derived_once")
def test_verify_compiles_exactly_what_generate_writes():
    from derive.codegen import generate, verify
    from derive.codegen.options import Options
    spec = str(ROOT / "robots" / "planar3r.yaml")
    prep = verify.prepare(spec)
    for variant, options in ((verify.VARIANTS[1], Options(scalar="float")),
                             (verify.VARIANTS[2], Options(runtime_params=True))):
        _, files = generate.render_spec(spec, options, ("c",))
        assert files == prep.sources[variant]
