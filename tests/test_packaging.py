"""derive installs like any other package: the wheel carries every module and the templates, and
an installation outside the checkout generates and verifies code."""
from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys
import tomllib
import zipfile

import pytest
from conftest import ROOT

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_every_package_under_derive_is_listed_for_the_wheel():
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "derive").rglob(
        "__init__.py")}
    templates = {"derive.templates"} | {f"derive.templates.{d.name}"
                                        for d in (ROOT / "templates").iterdir() if d.is_dir()}
    assert listed == found | templates


def test_template_directories_are_package_data():
    data = PYPROJECT["tool"]["setuptools"]["package-data"]
    for d in (ROOT / "templates").iterdir():
        if d.is_dir():
            assert data[f"derive.templates.{d.name}"] == ["*.jinja"]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> pathlib.Path:
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out),
                    str(ROOT)], check=True, capture_output=True, timeout=600)
    (path,) = out.glob("derive-*.whl")
    return path


@pytest.mark.slow
def test_the_wheel_carries_every_template_and_module(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for t in (ROOT / "templates").rglob("*.jinja"):
        assert f"derive/templates/{t.relative_to(ROOT / 'templates').as_posix()}" in names
    for m in (ROOT / "derive").rglob("*.py"):
        assert m.relative_to(ROOT).as_posix() in names


@pytest.mark.slow
def test_an_installed_wheel_generates_and_verifies_outside_the_checkout(wheel, tmp_path):
    """A venv of its own with the wheel installed and nothing of the checkout on its path: the
    dependencies come from this environment's site-packages, added by a path file (path
    lines of a .pth file are not processed as site directories, so the checkout's editable
    install stays invisible)."""
    env_dir = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(env_dir)], check=True)
    site = next((env_dir / "lib").glob("python*/site-packages"))
    deps = [p for p in sys.path if p.endswith("site-packages")]
    (site / "deps.pth").write_text("\n".join(deps) + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(env_dir / "bin" / "python"),
                    "install", "--no-deps", "-q", str(wheel)], check=True, timeout=600)
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(ROOT / "robots" / "planar2r.yaml", work / "planar2r.yaml")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    where = subprocess.run([str(env_dir / "bin" / "python"), "-c",
                            "import derive, derive.codegen.emit as e; print(derive.__file__); "
                            "print(e.TEMPLATES)"], cwd=work, env=env, capture_output=True,
                           text=True, check=True)
    module, templates = where.stdout.split()
    assert pathlib.Path(module).is_relative_to(env_dir), module
    assert pathlib.Path(templates).is_relative_to(env_dir), templates
    derive = str(env_dir / "bin" / "derive")
    gen = subprocess.run([derive, "generate", "planar2r.yaml", "--out", "out"], cwd=work, env=env,
                         capture_output=True, text=True, timeout=600)
    assert gen.returncode == 0, gen.stderr
    assert sorted(p.name for p in (work / "out" / "planar2r").iterdir()) == [
        "planar2r.c", "planar2r.h", "planar2r.py", "test_planar2r.c"]
    ver = subprocess.run([derive, "verify", "planar2r.yaml", "--configs", "2"], cwd=work,
                         env=env, capture_output=True, text=True, timeout=900)
    assert ver.returncode == 0, ver.stdout + ver.stderr
    assert "checks passed" in ver.stdout
