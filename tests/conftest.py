from __future__ import annotations

import functools
import pathlib
import sys

import numpy as np
import pytest

import derive  # noqa: F401  before any sympy import: it keeps sympy's ground types

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

ROBOTS = sorted(p for p in (ROOT / "robots").glob("*.yaml"))


def robot_specs(kind: str = "serial") -> list[pathlib.Path]:
    return [p for p in ROBOTS if _kinds()[p] == kind]


@functools.lru_cache(maxsize=None)
def _kinds() -> dict[pathlib.Path, str]:
    # every test module parametrizes over robots/ at collection: load each spec once
    from derive.spec.load import load_spec
    return {p: load_spec(str(p)).kind for p in ROBOTS}


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


@pytest.fixture
def gcc_only(monkeypatch):
    """derive verify builds with gcc alone, as on a machine without clang: for tests whose
    point is not the compiler matrix (progress lines, --dir, a failing check). The full
    matrix of those robots is verified elsewhere (test_codegen_generated and others)."""
    from derive.codegen import verify
    monkeypatch.setattr(verify, "available_compilers", lambda: ["gcc"])


@pytest.fixture(scope="session", autouse=True)
def _session_caches(tmp_path_factory):
    """derive verify's builds compiled once per distinct source (tests/session_cache.py)."""
    from derive.codegen import verify
    from session_cache import cached_compile_all
    base = tmp_path_factory.getbasetemp()
    store = (base.parent if base.name.startswith("popen-gw") else base) / "verify-builds"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(verify, "compile_all", cached_compile_all(verify.compile_all, store))
        yield


@pytest.fixture(scope="session")
def _derived_specs():
    from session_cache import DerivedOnce
    return DerivedOnce()


@pytest.fixture
def derived_once(_derived_specs, monkeypatch):
    """verify.prepare and generate.render_spec of a robots/ spec derive it once per worker
    (tests/session_cache.py): for tests whose point is not the derivation. Not for a test
    that patches the pipeline."""
    with _derived_specs.active(monkeypatch) as cache:
        yield cache
