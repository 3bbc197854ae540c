"""The hostile-input harness (derive.codegen.hostile) on generated/: a fast subset here, every
robot with 1e4 calls per function in `make test-all` and `make test-hostile`."""
from __future__ import annotations

import pathlib
import re
import shutil

import pytest

from derive.codegen import hostile

ROOT = pathlib.Path(__file__).resolve().parents[1]
GENERATED = ROOT / "generated"
ALL = sorted(p.name for p in GENERATED.iterdir() if (p / f"{p.name}.h").exists())

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc is not installed")


# The fast subset builds at -O0: the sanitizers instrument the same code (at -O0 every
# access, where -O1 may drop some), and gcc -O1 with ASan and UBSan takes 6.5 CPU-s on the
# PUMA's source against 1.2 s at -O0. `make test-hostile` and the slow test below build at
# hostile.OPT (gcc -O1).
FAST_OPT = "-O0"


@needs_gcc
@pytest.mark.parametrize("name", ["puma560", "stewart_gough"])
def test_hostile_fast_subset(name, tmp_path):
    ok, text = hostile.run(GENERATED / name, 1000, "gcc", tmp_path, opt=FAST_OPT)
    assert ok, text


@pytest.mark.slow
@pytest.mark.parametrize("cc", ["gcc", "clang"])
@pytest.mark.parametrize("name", ALL)
def test_hostile_every_robot(name, cc, tmp_path):
    if shutil.which(cc) is None:
        pytest.skip(f"{cc} is not installed")
    ok, text = hostile.run(GENERATED / name, 10_000, cc, tmp_path)
    assert ok, text


def test_prototypes_cover_every_declared_function():
    header = (GENERATED / "puma560" / "puma560.h").read_text()
    protos = hostile.prototypes(header)
    declared = re.findall(r"^[a-z]+ puma560_\w+\(", header, re.M)
    assert len(protos) == len(declared) == 22 + 5      # and the five *_tol twins
    pinv = next(p for p in protos if p.name == "puma560_rates_pinv")
    assert pinv.ret == "int"
    assert [(a.name, a.kind, a.size) for a in pinv.params] == [
        ("q", "in", 6), ("twist", "in", 6), ("qdot", "out", 6)]
    assert hostile.singular_joints((GENERATED / "puma560" / "test_puma560.c").read_text())


@needs_gcc
@pytest.mark.parametrize("name", ["planar2r"])
def test_harness_catches_a_missing_nonfinite_check(name, tmp_path):
    """Remove the twist check from a source: rates_dls returns 0 with NaN qdot. The planar
    2R's source (20 KB) has the same rates_dls check as the PUMA's (100 KB), and the driver
    is the one every robot gets."""
    d = tmp_path / name
    d.mkdir()
    for f in (f"{name}.h", f"{name}.c", f"test_{name}.c"):
        text = (GENERATED / name / f).read_text()
        if f.endswith(".c") and not f.startswith("test_"):
            assert "bad |= !isfinite(twist[i]);" in text
            text = text.replace("bad |= !isfinite(twist[i]);", "")
        (d / f).write_text(text)
    ok, text = hostile.run(GENERATED / name, 300, "gcc", tmp_path / "clean", opt=FAST_OPT)
    assert ok, text                       # the same harness passes on the unbroken source
    ok, text = hostile.run(d, 300, "gcc", tmp_path / "work", opt=FAST_OPT)
    assert not ok
    assert f"non-finite input without {name.upper()}_NONFINITE" in text


@needs_gcc
@pytest.mark.slow
def test_harness_catches_a_missing_rank_test_at_a_gain_singularity(tmp_path):
    """Disable the four-bar's QR rank test: at the self-test's exact gain singularity
    (det K* = 0) kstar_rcond and jacobian_eq no longer fail."""
    d = tmp_path / "four_bar"
    d.mkdir()
    for f in ("four_bar.h", "four_bar.c", "test_four_bar.c"):
        text = (GENERATED / "four_bar" / f).read_text()
        if f == "four_bar.c":
            assert "singular = 1;" in text
            text = text.replace("singular = 1;", "singular = 0;")
        (d / f).write_text(text)
    assert hostile.gain_singularities((d / "test_four_bar.c").read_text())
    ok, text = hostile.run(d, 300, "gcc", tmp_path / "work")
    assert not ok
    assert "at an exact gain singularity" in text
