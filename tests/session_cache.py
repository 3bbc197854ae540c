"""What the test session derives or compiles once and reuses (installed by conftest.py).

Two caches, each keyed by everything its result depends on (derive itself keeps one jinja2
environment per process and template directories, ``emit.environment``):

- **Compiled verify builds** (:func:`cached_compile_all`, on for the whole session): ``derive
  verify`` compiles one translation unit per compiler. Many tests verify the same spec with the
  same emitted files (the planar 2R through the CLI, the API, the report, ``--dir``), so a build
  is kept per (compiler, flags, every source file's bytes) and copied into the verify's own
  directory. Different sources (a test's printer bug, ``--trig poly``) are a different key and
  compile; a failing compile is never cached (it reruns where derive put it, so its message is
  the real one). The builds live under the session's shared base temp directory, so the two
  xdist workers share them.
- **Derived specs** (:func:`derived_once`, the ``derived_once`` fixture, opt-in per test or
  module): ``verify.prepare`` and ``generate.render_spec`` of a committed spec (``robots/``)
  with the same arguments return the first call's result, per worker. Only for tests whose
  point is not the derivation itself: a test that monkeypatches the pipeline (a printer bug,
  a budget, a progress threshold) must not opt in; a budget or a lowered progress threshold
  bypasses the cache anyway.
"""
from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import hashlib
import pathlib
import shutil
import signal

ROOT = pathlib.Path(__file__).resolve().parent.parent
ROBOTS = ROOT / "robots"


# ---- compiled builds -------------------------------------------------------------------

def _sources_digest(root: pathlib.Path, extra: list[str]) -> str:
    h = hashlib.sha256("\0".join(extra).encode())
    for p in sorted(root.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(root)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()[:32]


def cached_compile_all(original, store: pathlib.Path):
    """A drop-in for ``verify.compile_all`` that compiles each distinct build once."""
    from derive.codegen import verify

    def compile_all(root, compilers, lib_source, test_sources, opt):
        key = _sources_digest(root, [opt, lib_source, *test_sources,
                                     *verify.WARNINGS, *verify.FLOAT_WARNINGS])
        home = store / key
        home.mkdir(parents=True, exist_ok=True)
        with open(store / f"{key}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)           # the other worker may be building it
            missing = [cc for cc in compilers if not (home / cc / ".done").exists()]
            if missing:
                # build where it stays: the self-tests' rpath names the library's directory
                for p in root.iterdir():
                    target = home / p.name
                    if p.is_dir():
                        shutil.rmtree(target, ignore_errors=True)
                        shutil.copytree(p, target)
                    else:
                        shutil.copy2(p, target)
                for cc in missing:
                    shutil.rmtree(home / cc, ignore_errors=True)
                try:
                    original(home, missing, lib_source, test_sources, opt)
                except Exception:
                    for cc in missing:
                        shutil.rmtree(home / cc, ignore_errors=True)
                    # the real error, from derive's own directory
                    return original(root, compilers, lib_source, test_sources, opt)
                for cc in missing:
                    (home / cc / ".done").touch()
        out = {}
        for cc in compilers:
            shutil.copytree(home / cc, root / cc, ignore=shutil.ignore_patterns(".done"))
            out[cc] = root / cc
        return out

    return compile_all


# ---- derived specs ---------------------------------------------------------------------

def _committed(path) -> pathlib.Path | None:
    p = pathlib.Path(str(path)).resolve()
    return p if p.parent == ROBOTS and p.is_file() else None


def _bypass(progress) -> bool:
    """A budget is armed (its CPU timer runs below derive's default of 300 s) or a test
    lowered the progress threshold so that every stage prints: derive must do the work."""
    import derive.printing.progress as progress_module
    remaining = signal.getitimer(signal.ITIMER_PROF)[0]
    if 0 < remaining < 100:
        return True
    return (progress is not None and progress.enabled
            and progress_module.THRESHOLD_SECONDS < 1.0)


class DerivedOnce:
    """Memoised ``prepare`` and ``render_spec`` of committed specs (one per worker)."""

    def __init__(self) -> None:
        from derive.codegen import generate, verify
        self.prepare_real = verify.prepare
        self.render_real = generate.render_spec
        self.memo: dict = {}
        self.hits = 0

    def prepare(self, path, *, template_dirs=(), extra_functions=(), snap="spec",
                base_link=None, tip_link=None, trig="libm", progress=None):
        spec = _committed(path)
        kwargs = dict(template_dirs=template_dirs, extra_functions=extra_functions, snap=snap,
                      base_link=base_link, tip_link=tip_link, trig=trig)
        if spec is None or template_dirs or extra_functions or _bypass(progress):
            return self.prepare_real(path, progress=progress, **kwargs)
        key = ("prepare", str(spec), str(path), snap, base_link, tip_link, trig)
        if key not in self.memo:
            self.memo[key] = self.prepare_real(path, progress=progress, **kwargs)
        else:
            self.hits += 1
        prep = self.memo[key]
        from derive.printing.progress import Progress
        prog = (progress or Progress.quiet()).for_spec(prep.spec.name)
        return dataclasses.replace(prep, files=dict(prep.files),
                                   sources={v: dict(f) for v, f in prep.sources.items()},
                                   units=dict(prep.units), progress=prog)

    def render_spec(self, path, options, langs, *, prefix=None, build=(), snap="spec",
                    base_link=None, tip_link=None, progress=None):
        spec = _committed(path)
        kwargs = dict(prefix=prefix, build=build, snap=snap, base_link=base_link,
                      tip_link=tip_link)
        if spec is None or _bypass(progress):
            return self.render_real(path, options, langs, progress=progress, **kwargs)
        key = ("render", str(spec), str(path), repr(options), tuple(langs), prefix,
               tuple(build), snap, base_link, tip_link)
        if key not in self.memo:
            self.memo[key] = self.render_real(path, options, langs, progress=progress,
                                              **kwargs)
        else:
            self.hits += 1
        name, files = self.memo[key]
        return name, dict(files)

    @contextlib.contextmanager
    def active(self, monkeypatch):
        from derive.codegen import generate, verify
        monkeypatch.setattr(verify, "prepare", self.prepare)
        monkeypatch.setattr(generate, "render_spec", self.render_spec)
        yield self
