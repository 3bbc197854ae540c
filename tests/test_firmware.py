"""The on-target harness (tests/firmware, `make firmware-test`): its verdicts can fail, and the
generated self-tests pass on the emulated Cortex-M4F and Cortex-M3.

Skipped, with the reason, where the Arm toolchain or QEMU is missing (`make firmware-test`
installs them; these tests never install anything)."""
from __future__ import annotations

import pathlib
import re
import shutil
import subprocess

import pytest

from firmware import harness
from header_notes import broken_notes

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _missing() -> list[str]:
    missing = [tool for tool in (harness.GCC, harness.NM, harness.QEMU) if not shutil.which(tool)]
    if shutil.which(harness.GCC):
        specs = subprocess.run([harness.GCC, "-print-file-name=rdimon.specs"],
                               capture_output=True, text=True).stdout.strip()
        if not pathlib.Path(specs).is_file():
            missing.append("newlib's rdimon.specs (libnewlib-arm-none-eabi)")
    return missing


pytestmark = pytest.mark.skipif(bool(_missing()), reason="on-target toolchain missing: "
                                + ", ".join(_missing()) + " (make firmware-test installs it)")
M4F, M3 = harness.TARGETS


def _copy(robot: str, dest: pathlib.Path) -> pathlib.Path:
    src = dest / "src" / robot
    shutil.copytree(ROOT / "generated" / robot, src)
    return src


@pytest.mark.parametrize("target", harness.TARGETS, ids=lambda t: t.name)
def test_double_self_test_passes_on_target(tmp_path, target):
    src = _copy("planar2r", tmp_path)
    b = harness.build_and_run(harness.Build("planar2r", "double", target, tmp_path / "b"), src)
    assert b.ok, b.detail
    assert b.checks > 0
    assert b.text["planar2r_jacobian"] > 0 and "planar2r_jacobian" in b.stack


def test_a_wrong_result_fails_on_target(tmp_path):
    # one cos turned into a sin in the emitted C: the expected values no longer hold
    src = _copy("planar2r", tmp_path)
    c = src / "planar2r.c"
    text = c.read_text()
    assert "const double" in text
    # the first call (the sin/cos fallback of <NAME>_SINCOS, which newlib builds take)
    c.write_text(re.sub(r"\bcos\(", "sin(", text, count=1))
    b = harness.build_and_run(harness.Build("planar2r", "double", M3, tmp_path / "b"), src)
    assert not b.ok
    assert "self-test failed (exit 1)" in b.detail
    assert "FAIL " in b.detail


def test_a_stack_over_the_header_bound_or_an_unlisted_libm_call_fails(tmp_path):
    src = _copy("planar2r", tmp_path)
    h = src / "planar2r.h"
    h.write_text(broken_notes(h.read_text(), "planar2r"))
    b = harness.build_and_run(harness.Build("planar2r", "double", M4F, tmp_path / "b"), src)
    assert not b.ok and b.checks > 0          # the self-test passed; the notes did not
    assert "stack over the header's bound: planar2r_jacobian:" in b.detail
    assert "bound 8" in b.detail and "libm line: sin" in b.detail
    assert b.over_bound == [line for line in b.over_bound if "planar2r_jacobian:" in line]


def test_a_fault_fails_on_target(tmp_path):
    # a processor fault must end the run with a failure, not hang until the timeout
    src = _copy("planar2r", tmp_path)
    test = src / "test_planar2r.c"
    test.write_text(test.read_text().replace(
        "int main(void)\n{", "int main(void)\n{\n    *(volatile int *)0x30000000 = 1;", 1))
    b = harness.build_and_run(harness.Build("planar2r", "double", M4F, tmp_path / "b"), src)
    assert not b.ok
    assert "exit 134" in b.detail and "processor fault" in b.detail


def test_double_helpers_are_found_in_a_float_object(tmp_path):
    src = tmp_path / "f.c"
    src.write_text("#include <math.h>\nfloat f(float x) { return (float)sin(x) * 0.5F; }\n"
                   "float g(float x) { return sinf(x) * 0.5F; }\n")
    for target, helpers in ((M4F, {"sin", "__aeabi_f2d", "__aeabi_d2f"}),
                            (M3, {"sin", "__aeabi_f2d", "__aeabi_d2f"})):
        obj = tmp_path / f"f-{target.name}.o"
        subprocess.run([harness.GCC, *target.cflags, "-O2", "-c", str(src), "-o", str(obj)],
                       check=True)
        assert set(harness.double_references(obj)) == helpers
    clean = tmp_path / "g.c"
    clean.write_text("#include <math.h>\nfloat g(float x) { return sinf(x) * 0.5F; }\n")
    obj = tmp_path / "g.o"
    subprocess.run([harness.GCC, *M3.cflags, "-O2", "-c", str(clean), "-o", str(obj)], check=True)
    assert harness.double_references(obj) == []


def test_worst_stack_follows_calls():
    frames = {"a": 16, "b": 40, "c": 8}
    edges = {"a": ["b", "c", "sinf"], "b": ["c"]}
    assert harness.worst_stack("a", frames, edges) == 16 + 40 + 8
    assert harness.worst_stack("c", frames, edges) == 8


@pytest.mark.slow
def test_every_robot_on_target(tmp_path, capsys):
    """The whole `make firmware-test` run: every robot, float and double, M4F and M3."""
    rc = harness.main(["--out", str(tmp_path), "--jobs", "2"])
    out = capsys.readouterr().out
    assert rc == 0, out[-4000:]
    assert "on-target builds passed" in out
