"""derive generate --build cmake,pkgconfig and --prefix: the generated C as a library a CMake or a
pkg-config project links; and the output folder's manners (umask, collisions, --force)."""
from __future__ import annotations

import os
import shutil
import stat
import subprocess

import pytest
from conftest import ROOT

from derive.cli.main import main

SPEC = str(ROOT / "robots" / "planar2r.yaml")

# robots/ specs are derived once per worker (tests/session_cache.py)
pytestmark = pytest.mark.usefixtures("derived_once")
needs_cmake = pytest.mark.skipif(shutil.which("cmake") is None,
                                 reason="cmake is not installed (Debian package cmake)")
needs_pkgconfig = pytest.mark.skipif(shutil.which("pkg-config") is None,
                                     reason="pkg-config is not installed (Debian package "
                                     "pkgconf)")


def generate(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["generate", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def run(cmd: list[str], cwd=None, env=None) -> subprocess.CompletedProcess:
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, f"{' '.join(cmd)}\n{done.stdout}\n{done.stderr}"
    return done


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The planar 2R generated as library `arm`, built and installed with CMake to a prefix."""
    root = tmp_path_factory.mktemp("cmake")
    assert main(["generate", SPEC, "--out", str(root / "gen"), "--prefix", "arm",
                 "--build", "cmake,pkgconfig"]) == 0
    src = root / "gen" / "arm"
    if shutil.which("cmake") is None:
        return root, src, None
    run(["cmake", "-S", str(src), "-B", str(root / "build"), "-DCMAKE_BUILD_TYPE=Release"])
    run(["cmake", "--build", str(root / "build")])
    run(["cmake", "--install", str(root / "build"), "--prefix", str(root / "prefix")])
    return root, src, root / "prefix"


def test_build_files_and_prefixed_symbols_are_written(installed):
    _, src, _ = installed
    assert sorted(p.name for p in src.iterdir()) == [
        "CMakeLists.txt", "arm.c", "arm.h", "arm.pc.in", "arm.py", "test_arm.c"]
    header = (src / "arm.h").read_text()
    assert "void arm_jacobian(" in header and "planar2r_" not in header
    cmake = (src / "CMakeLists.txt").read_text()
    assert "add_library(arm::arm ALIAS arm)" in cmake and "install(EXPORT armTargets" in cmake


@needs_cmake
def test_a_cmake_consumer_finds_links_and_runs_the_self_test(installed):
    root, src, prefix = installed
    assert (prefix / "include" / "arm.h").is_file()
    consumer = root / "consumer"
    consumer.mkdir()
    shutil.copy(src / "test_arm.c", consumer / "test_arm.c")
    (consumer / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.13)\nproject(consumer LANGUAGES C)\n"
        "find_package(arm REQUIRED)\nadd_executable(selftest test_arm.c)\n"
        "target_link_libraries(selftest PRIVATE arm::arm)\n")
    run(["cmake", "-S", str(consumer), "-B", str(consumer / "build"),
         f"-DCMAKE_PREFIX_PATH={prefix}"])
    run(["cmake", "--build", str(consumer / "build")])
    done = run([str(consumer / "build" / "selftest")])
    assert "fail" not in done.stdout.lower()


@needs_cmake
@needs_pkgconfig
def test_a_pkg_config_consumer_links_and_runs_the_self_test(installed):
    root, src, prefix = installed
    pcdir = next(prefix.rglob("arm.pc")).parent
    env = {**os.environ, "PKG_CONFIG_PATH": str(pcdir)}
    flags = run(["pkg-config", "--cflags", "--libs", "--static", "arm"], env=env).stdout.split()
    assert f"-I{prefix / 'include'}" in flags and "-larm" in flags and "-lm" in flags
    exe = root / "pc_selftest"
    run(["cc", "-std=c99", str(src / "test_arm.c"), "-o", str(exe), *flags])
    run([str(exe)])


def test_a_prefix_that_is_not_a_c_name_is_a_one_line_error(tmp_path, capsys):
    code, _, err = generate(capsys, SPEC, "--out", str(tmp_path), "--prefix", "int")
    assert code == 2 and "--prefix" in err and "C keyword" in err and err.count("\n") == 1
    code, _, err = generate(capsys, SPEC, "--out", str(tmp_path), "--prefix", "9lives")
    assert code == 2 and "not an identifier" in err
    assert list(tmp_path.iterdir()) == []


def test_build_files_need_the_c_sources(tmp_path, capsys):
    code, _, err = generate(capsys, SPEC, "--out", str(tmp_path), "--lang", "python",
                            "--build", "cmake")
    assert code == 2 and "--build" in err and list(tmp_path.iterdir()) == []


def test_output_follows_the_umask(tmp_path, capsys):
    old = os.umask(0o022)
    try:
        assert generate(capsys, SPEC, "--out", str(tmp_path / "out"))[0] == 0
    finally:
        os.umask(old)
    folder = tmp_path / "out" / "planar2r"
    assert stat.S_IMODE(folder.stat().st_mode) == 0o755
    assert {stat.S_IMODE(p.stat().st_mode) for p in folder.iterdir()} == {0o644}


def test_a_folder_generated_from_another_spec_is_refused_unless_forced(tmp_path, capsys):
    other = tmp_path / "other.yaml"
    other.write_text((ROOT / "robots" / "planar2r.yaml").read_text())
    out = str(tmp_path / "out")
    assert generate(capsys, SPEC, "--out", out)[0] == 0
    before = (tmp_path / "out" / "planar2r" / "planar2r.h").read_text()
    code, _, err = generate(capsys, str(other), "--out", out)
    assert code == 2 and "not from" in err and "--force" in err
    assert (tmp_path / "out" / "planar2r" / "planar2r.h").read_text() == before
    assert generate(capsys, str(other), "--out", out, "--force")[0] == 0
    assert "other.yaml" in (tmp_path / "out" / "planar2r" / "planar2r.h").read_text()
    assert generate(capsys, str(other), "--out", out)[0] == 0      # its own output: replaced


def test_a_folder_with_files_derive_did_not_write_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "planar2r").mkdir(parents=True)
    (out / "planar2r" / "notes.txt").write_text("mine\n")
    code, _, err = generate(capsys, SPEC, "--out", str(out))
    assert code == 2 and "notes.txt was not generated by derive" in err
    assert (out / "planar2r" / "notes.txt").read_text() == "mine\n"


def test_two_specs_with_one_output_folder_are_an_error(tmp_path, capsys):
    twin = tmp_path / "twin.yaml"
    twin.write_text((ROOT / "robots" / "planar2r.yaml").read_text())
    code, _, err = generate(capsys, SPEC, str(twin), "--out", str(tmp_path / "out"))
    assert code == 2 and "collide" in err and not (tmp_path / "out").exists()
    code, _, err = generate(capsys, SPEC, str(ROOT / "robots" / "scara.yaml"), "--prefix", "x",
                            "--out", str(tmp_path / "out"))
    assert code == 2 and "--prefix" in err


def verify(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(["verify", SPEC, "--configs", "2", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_verify_dir_checks_the_files_on_disk(tmp_path, capsys, gcc_only):
    assert generate(capsys, SPEC, "--out", str(tmp_path), "--scalar", "float")[0] == 0
    code, out, _ = verify(capsys, "--dir", str(tmp_path))
    assert code == 0 and "the float build, as derive generates it now" in out
    source = tmp_path / "planar2r" / "planar2r.c"
    text = source.read_text()
    body = text.index("planar2r_jacobian(")
    k = text.index(" + ", body)
    source.write_text(text[:k] + " - " + text[k + 3:])        # a wrong sign on disk
    code, out, err = verify(capsys, "--dir", str(tmp_path / "planar2r"))
    assert code == 1 and "which differ from what derive generates now" in out
    failed = [line for line in out.splitlines() if "FAIL" in line]
    assert any(line.startswith("jacobian ") for line in failed)
    assert not any(line.startswith(("fk ", "jacobian_dot ")) for line in failed)


def test_verify_dir_refuses_files_of_another_spec(tmp_path, capsys):
    other = tmp_path / "other.yaml"
    other.write_text((ROOT / "robots" / "planar2r.yaml").read_text())
    assert generate(capsys, str(other), "--out", str(tmp_path / "out"))[0] == 0
    # --quiet: on a loaded machine a stage can pass the progress threshold, and a progress
    # line is not part of the error
    code, _, err = verify(capsys, "--dir", str(tmp_path / "out"), "--quiet")
    assert code == 2 and "not from" in err and err.count("\n") == 1
