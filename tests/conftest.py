from __future__ import annotations

import atexit
import functools
import logging
import os
import pathlib
import sys

import numpy as np
import pytest

import derive  # noqa: F401  before any sympy import: it keeps sympy's ground types

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

ROBOTS = sorted(p for p in (ROOT / "robots").glob("*.yaml"))


def _end_worker_without_teardown() -> None:
    """An xdist worker's last exit handler: end the process with os._exit once its results
    are sent and the other exit handlers have run (they run first: they registered later),
    skipping the interpreter's teardown, a last collection and the freeing of every object
    the tests made (sympy's caches among them: about a second, during which the controller
    waits for the process before it prints the summary). As ``derive.cli.main.run`` does
    for the command; here only where xdist started the process and the session finished
    (pytest_unconfigure ran): otherwise the normal exit, as always."""
    if not _SESSION_DONE or sys.getprofile() is not None or sys.gettrace() is not None:
        return
    logging.shutdown()                      # registered before this module was imported
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):
        return
    os._exit(0)


_SESSION_DONE = False
if os.environ.get("PYTEST_XDIST_WORKER"):
    atexit.register(_end_worker_without_teardown)


def pytest_unconfigure(config) -> None:
    global _SESSION_DONE
    _SESSION_DONE = hasattr(config, "workerinput")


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
