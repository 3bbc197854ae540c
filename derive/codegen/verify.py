"""``derive verify SPEC``: compile the emitted C, load it, and prove it numerically.

For each C build (double, float, double with runtime parameters) and each compiler present
(gcc, and clang where installed), the source is compiled once into a shared library with
``-std=c99 -Wall -Wextra -Werror -pedantic -Wvla`` (``-Wdouble-promotion`` for float) and the
self-test ``test_<name>.c`` is built against it and run. At random configurations every
function is then compared with

* a direct numpy evaluation of its unsimplified symbolic outputs (each build, each compiler;
  the runtime-parameter build at randomly perturbed geometry);
* the emitted Python, one configuration at a time and as one batch;
* the oracles its provider returns (:mod:`derive.codegen.oracles`), e.g. casadi AD and finite differences.

The table lists the worst absolute and relative error of each comparison; any failure
raises :class:`~derive.errors.VerificationError` (exit 1).
"""
from __future__ import annotations

import ctypes
import os
import pathlib
import platform
import re
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from derive import budget
from derive.codegen import footprint, status
from derive.codegen.build import build_unit, model_for, providers_for
from derive.codegen.checks import Oracle, Report, Score
from derive.codegen.emit import emit
from derive.codegen.options import Options
from derive.codegen.unit import Array, ExprFunction, TemplateFunction, Unit
from derive.errors import CodegenError, SpecError, VerificationError
from derive.kinematics.numeric import Program
from derive.printing.progress import Progress

WARNINGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wvla"]
FLOAT_WARNINGS = ["-Wdouble-promotion"]
COMPILERS = ("gcc", "clang")
MAX_MAGNITUDE = 1e2          # configurations where any output exceeds this are redrawn
TOLERANCE = {"double": (1e-10, 1e-10), "float": (2e-5, 2e-5)}


@dataclass(frozen=True)
class Variant:
    scalar: str
    runtime: bool
    tag: str                 # "" for the primary build; else its symbols get <name>_<tag>_

    @property
    def label(self) -> str:
        return self.scalar + (" runtime-params" if self.runtime else "")

    @property
    def dirname(self) -> str:
        return self.scalar + ("_rt" if self.runtime else "")


VARIANTS = (Variant("double", False, ""), Variant("float", False, "verify_f32"),
            Variant("double", True, "verify_rt"))


def available_compilers() -> list[str]:
    return [c for c in COMPILERS if shutil.which(c)]


def outputs_of(fn: ExprFunction | TemplateFunction) -> tuple[Array, ...]:
    return fn.result_arrays if isinstance(fn, ExprFunction) else fn.outputs


class CLibrary:
    """ctypes access to one build: ``call(name, inputs, params)`` -> outputs (float64)."""

    def __init__(self, lib: ctypes.CDLL, unit: Unit, variant: Variant) -> None:
        self.lib = lib
        self.unit = unit
        self.prefix = unit.name + (f"_{variant.tag}" if variant.tag else "")
        self.ctype = ctypes.c_float if variant.scalar == "float" else ctypes.c_double
        self.dtype = np.float32 if variant.scalar == "float" else np.float64
        self.functions = {f.name: f for f in unit.functions}
        self.params_type = None
        if unit.runtime_params:
            fields = [(p.name, self.ctype) for p in unit.parameters]
            self.params_type = type("Params", (ctypes.Structure,), {"_fields_": fields})

    def call(self, name: str, inputs: dict[str, np.ndarray],
             params: dict[str, float] | None = None) -> list[np.ndarray]:
        fn = self.functions[name]
        f = getattr(self.lib, f"{self.prefix}_{name}")
        ptr = ctypes.POINTER(self.ctype)
        keep = []
        args: list = []
        if self.params_type is not None:
            values = params or {p.name: float(v) for p, v in self.unit.parameters.items()}
            args.append(ctypes.byref(self.params_type(*[values[p.name]
                                                        for p in self.unit.parameters])))
        inout = fn.inout if isinstance(fn, TemplateFunction) else ()
        written: dict[str, np.ndarray] = {}
        for a in fn.inputs:
            if a.by_value:
                value = float(np.ravel(inputs[a.name])[0])
                args.append(ctypes.c_int(int(value)) if a.by_value == "int"
                            else self.ctype(value))
                continue
            x = np.array(inputs[a.name], dtype=self.dtype)      # a copy: inout arrays change
            keep.append(x)
            args.append(x.ctypes.data_as(ptr))
            if a.name in inout:
                written[a.name] = x
        outs = outputs_of(fn)
        if isinstance(fn, ExprFunction) and fn.returns_scalar:
            f.restype = self.ctype
            return [np.array([f(*args)], dtype=float)]
        returns = fn.returns
        f.restype = {"int": ctypes.c_int, "scalar": self.ctype}.get(returns)
        passed = outs[:-1] if returns else outs
        bufs = {a.name: np.zeros(a.size, dtype=self.dtype) for a in passed
                if a.name not in written}
        value = f(*args, *[b.ctypes.data_as(ptr) for b in bufs.values()])
        bufs.update(written)
        result = [bufs[a.name].astype(float) for a in passed]
        if returns:
            result.append(np.array([value], dtype=float))
        return result


def _run(cmd: list[str], cwd: pathlib.Path) -> None:
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if res.returncode != 0:
        raise VerificationError(f"{cmd[0]} failed in {cwd.name}: {' '.join(cmd[1:])}: "
                                + (res.stdout + res.stderr).strip()[:2000])


def _renames(unit: Unit, variant: Variant) -> list[tuple[str, str]]:
    """File-scope symbols of a secondary build and their verify-only names."""
    if not variant.tag:
        return []
    names = [f"{unit.name}_{f.name}" for f in unit.functions]
    # file-scope names of --trig poly (static, but every build shares one translation unit)
    names += [f"{unit.name}_{n}" for n in ("sincos", "sincos_pair", "sincos2", "v2", "v2u")]
    if unit.runtime_params:
        names += [f"{unit.name}_params", f"{unit.name}_default_params"]
    return [(n, unit.name + f"_{variant.tag}" + n[len(unit.name):]) for n in names]


def write_combined(root: pathlib.Path, units: dict[Variant, Unit],
                   sources: dict[Variant, dict[str, str]]) -> tuple[str, list[str]]:
    """Every build's exact emitted files under root/<variant>/, plus one translation unit
    that includes all the libraries and one per self-test, with the secondary builds'
    external symbols renamed by the preprocessor, so a single compiler invocation builds
    the library and a single one the self-tests."""
    lib_lines = ["/* derive verify: all builds in one translation unit */"]
    tests: list[str] = []
    driver = ["#include <string.h>", ""]
    calls = []
    for variant, files in sources.items():
        unit = units[variant]
        d = root / variant.dirname
        d.mkdir(parents=True, exist_ok=True)
        for fname, text in files.items():
            (d / fname).write_text(text, encoding="utf-8")
        renames = _renames(unit, variant)
        defines = [f"#define {a} {b}" for a, b in renames]
        undefs = [f"#undef {a}" for a, _ in renames]
        guard = f"#undef {unit.name.upper()}_H"
        lib_lines += defines + [f'#include "{variant.dirname}/{unit.name}.c"'] + undefs + [guard]
        entry = f"{unit.name}_selftest_{variant.dirname}"
        wrapper = root / f"selftest_{variant.dirname}.c"
        wrapper.write_text("\n".join(defines + [f"#define main {entry}",
                                                f'#include "{variant.dirname}/test_{unit.name}.c"',
                                                ""]), encoding="utf-8")
        tests.append(wrapper.name)
        driver.append(f"int {entry}(void);")
        calls.append(f'    if (argc > 1 && strcmp(argv[1], "{variant.dirname}") == 0) '
                     f"return {entry}();")
    driver += ["", "int main(int argc, char **argv)", "{", *calls, "    return 2;", "}", ""]
    (root / "selftest_main.c").write_text("\n".join(driver), encoding="utf-8")
    (root / "all_builds.c").write_text("\n".join(lib_lines) + "\n", encoding="utf-8")
    return "all_builds.c", ["selftest_main.c", *tests]


def compile_all(root: pathlib.Path, compilers: list[str], lib_source: str,
                test_sources: list[str], opt: str) -> dict[str, pathlib.Path]:
    """Per compiler: one invocation for the shared library, one for the self-tests."""
    flags = WARNINGS + FLOAT_WARNINGS
    jobs = []
    out: dict[str, pathlib.Path] = {}
    for cc in compilers:
        d = root / cc
        d.mkdir()
        out[cc] = d
        su = ["-fstack-usage", "-fcallgraph-info=su"] if cc == "gcc" else []
        jobs.append([cc, *flags, opt, "-fPIC", "-shared", *su, "-I", str(root),
                     str(root / lib_source), "-o", str(d / "libbuilds.so"), "-lm"])
        jobs.append([cc, *flags, "-O0", "-I", str(root), *[str(root / t) for t in test_sources],
                     str(d / "libbuilds.so"), f"-Wl,-rpath,{d}", "-o", str(d / "selftests"),
                     "-lm"])

    def build(cc_jobs):             # the self-tests link the library: build it first
        for cmd in cc_jobs:
            _run(cmd, root)

    per_cc = [jobs[i:i + 2] for i in range(0, len(jobs), 2)]
    with ThreadPoolExecutor(max_workers=max(1, min(len(per_cc), os.cpu_count() or 1))) as ex:
        list(ex.map(build, per_cc))
    return out


def _symbolic(fn: ExprFunction, unit: Unit, runtime: bool):
    """numpy evaluation of the unsimplified outputs: f(inputs, params) -> flat arrays."""
    args = [s for a in fn.inputs for s in a.symbols]
    params = list(unit.parameters)
    flat = [sp.sympify(e) for _, M in fn.outputs for e in M]
    if not runtime:
        flat = [e.xreplace(unit.parameters) for e in flat]
        params = []
    program = Program(flat, args + params)
    sizes = [a.size for a, _ in fn.outputs]

    def call(inputs: dict[str, np.ndarray], values: dict[str, float] | None = None):
        xs = [x for a in fn.inputs for x in inputs[a.name]]
        ps = [values[p.name] for p in params] if params else []
        vals = np.array([np.broadcast_to(v, ()) for v in program.run([*xs, *ps])],
                        dtype=float)
        out, k = [], 0
        for n in sizes:
            out.append(vals[k:k + n])
            k += n
        if fn.guard is not None:       # drawn configurations keep away from the guard
            out.append(np.zeros(1))
        return out
    return call


def _draw(unit: Unit, rng: np.random.Generator) -> dict[str, np.ndarray]:
    arrays: dict[str, Array] = {}
    for fn in unit.functions:
        for a in fn.inputs:
            arrays.setdefault(a.name, a)
    out = {}
    for name, a in arrays.items():
        ranges = a.sample or ((-1.0, 1.0),) * a.size
        if a.by_value == "int":
            out[name] = np.array([float(rng.integers(int(lo), int(hi) + 1))
                                  for lo, hi in ranges])
        else:
            out[name] = np.array([rng.uniform(lo, hi) for lo, hi in ranges])
    return out


def _stack_usage(root: pathlib.Path) -> dict[str, int]:
    usage: dict[str, int] = {}
    for su in root.glob("**/*.su"):
        for line in su.read_text().splitlines():
            m = re.match(r".*:(\w+)\t(\d+)\t", line)
            if m:
                usage[m.group(1)] = max(usage.get(m.group(1), 0), int(m.group(2)))
    return usage


def footprint_checks(root: pathlib.Path, dirs: dict[str, pathlib.Path], prep: "Prepared",
                     opt: str) -> list[Score]:
    """The headers' resource notes against the compiled library (derive.codegen.footprint).
    Per build, from gcc's call graph: every math function its functions call is on its
    header's libm line and, on x86-64 (where the bound's save area holds), every function's
    measured stack is within the header's bound. Other compilers: every math function the
    library references (nm) is on one of the headers' libm lines."""
    unit = prep.units[VARIANTS[0]]
    headers = {v: prep.sources[v][f"{unit.name}.h"] for v in prep.sources}
    scores = []
    ci = sorted(dirs["gcc"].glob("*.ci")) if "gcc" in dirs else []
    x86 = platform.machine() in ("x86_64", "AMD64")
    if ci:
        frames, edges, _ = footprint.parse_callgraph(ci[0].read_text())
        for variant, header in headers.items():
            renamed = dict(_renames(unit, variant))
            declared = [renamed.get(fn, fn) for fn in footprint.declared_functions(header)]
            called = footprint.libm_references({c for fn in declared for c in edges.get(fn, ())})
            stated = footprint.header_figures(header)
            s = Score("(all)", f"header's libm line{' and stack bound' if x86 else ''} hold "
                      f"(gcc {opt}{', x86-64' if x86 else ''}, {variant.label})", 0, 0,
                      samples=1, numeric=False)
            problems = []
            missing = called - footprint.header_libm(header)
            if missing:
                problems.append("libm line lacks " + ", ".join(sorted(missing)))
            if x86:
                measured = {fn: footprint.worst_stack(renamed.get(fn, fn), frames, edges)
                            for fn in stated if renamed.get(fn, fn) in frames}
                if not stated:
                    problems.append("the header states no stack bound (regenerate it)")
                problems += footprint.over_bound(stated, measured)[:4]
            s.failed_reason = "; ".join(problems)
            scores.append(s)
    listed = set().union(*(footprint.header_libm(h) for h in headers.values()))
    for cc, d in dirs.items():
        if cc == "gcc":
            continue
        res = subprocess.run(["nm", "-D", "--undefined-only", str(d / "libbuilds.so")],
                             capture_output=True, text=True)
        s = Score("(all)", f"math calls on the headers' libm lines (nm, {cc})", 0, 0,
                  samples=1, numeric=False)
        if res.returncode != 0:
            s.failed_reason = f"nm failed: {res.stderr.strip()[:200]}"
        else:
            called = footprint.libm_references([line.split()[-1] for line in
                                                res.stdout.splitlines() if line.strip()])
            if called - listed:
                s.failed_reason = "not listed: " + ", ".join(sorted(called - listed))
        scores.append(s)
    return scores


@dataclass
class Prepared:
    """Everything ``derive verify`` compiles and compares, generated in memory."""

    spec: object
    model: object
    units: dict[Variant, Unit]
    sources: dict[Variant, dict[str, str]]
    files: dict[str, str]              # the primary build's files, Python included
    python: dict                       # the emitted Python module's namespace
    progress: Progress = field(default_factory=Progress.quiet)   # this spec's stages


def prepare(path: str, *, template_dirs=(), extra_functions=(), snap="spec",
            base_link: str | None = None, tip_link: str | None = None,
            trig: str = "libm", progress: Progress | None = None) -> Prepared:
    """Every build's files in memory, emitted with ``--trig trig``; ``progress`` (the
    command's) reports long stages. ``snap``, ``base_link``, ``tip_link``: as for
    :func:`derive.spec.load.load_spec`."""
    from derive.spec.load import load_spec
    spec = load_spec(path, base_link=base_link, tip_link=tip_link, snap=snap)
    prog = (progress or Progress.quiet()).for_spec(spec.name)
    try:
        with budget.stage("deriving the functions to emit"), \
                prog.step("deriving the model and every function's expressions"):
            model = model_for(spec)
            baked = build_unit(spec, model=model)
            # without parameters the runtime-parameter build is the baked one (same
            # signatures, same expressions): derived and lowered once
            runtime = (build_unit(spec, runtime_params=True) if spec.parameter_values()
                       else baked)
        for u in {id(baked): baked, id(runtime): runtime}.values():
            u.functions.extend(extra_functions)
        with budget.stage("simplifying and emitting code"):
            cache: dict = {}
            files = emit(baked, Options(trig=trig), ("c", "python"), template_dirs,
                         cache=cache, progress=prog)
            sources = {
                VARIANTS[0]: {k: v for k, v in files.items() if not k.endswith(".py")},
                VARIANTS[1]: emit(baked, Options(scalar="float", trig=trig), ("c",),
                                  template_dirs, cache=cache, progress=prog),
                # its own references: a provider may normalise symbolic results differently
                # (a singularity factor a2*c2 + ... against 0.4318*c2 + ...)
                VARIANTS[2]: emit(runtime, Options(runtime_params=True, trig=trig), ("c",),
                                  template_dirs,
                                  cache=(cache if runtime is baked
                                         else {"cse_choice": cache["cse_choice"]}),
                                  progress=prog.for_spec(f"{spec.name} (runtime parameters)")),
            }
    except CodegenError as exc:
        raise SpecError(f"cannot generate code: {exc}", file=path) from None
    python: dict = {}
    exec(compile(files[f"{baked.name}.py"], f"<{baked.name}.py>", "exec"), python)
    units = {VARIANTS[0]: baked, VARIANTS[1]: baked, VARIANTS[2]: runtime}
    return Prepared(spec, model, units, sources, files, python, prog)


_PROTOTYPE = re.compile(r"^(?:int|void|double|float) (\w+)\(", re.M)


def on_disk(prep: Prepared, folder: pathlib.Path) -> tuple[Prepared, str]:
    """``prep`` with the files a user generated into ``folder`` in place of the in-memory
    ones, after checking they came from this spec and declare the functions it generates;
    returns it with a note saying what was taken from disk."""
    import dataclasses

    from derive.codegen.generate import banner_source
    name = prep.units[VARIANTS[0]].name
    if not (folder / f"{name}.h").is_file() and (folder / name / f"{name}.h").is_file():
        folder = folder / name
    header = folder / f"{name}.h"
    if not header.is_file():
        raise SpecError(f"{folder} holds no {name}.h: not generated from this spec (or "
                        "generated with another --prefix)", field="--dir")
    text = header.read_text(encoding="utf-8", errors="replace")
    mine, theirs = banner_source(prep.files[f"{name}.h"]), banner_source(text)
    if theirs != mine:
        raise SpecError(f"{header} was generated from {theirs or 'something other than derive'}"
                        f", not from {mine}", field="--dir")
    def build_of(h: str) -> tuple:
        """The functions a header declares and its scalar and geometry notes."""
        return (set(_PROTOTYPE.findall(h)),
                tuple(re.findall(r"^ \* (?:scalar|geometry): .*$", h, re.M)))
    variant = next((v for v in VARIANTS
                    if build_of(prep.sources[v][f"{name}.h"]) == build_of(text)), None)
    if variant is None:
        raise SpecError(f"{header} declares other functions than derive generates from "
                        f"{mine} now (edited, or made by another version): regenerate it",
                        field="--dir")
    sources = dict(prep.sources)
    taken = []
    for fname in sorted(sources[variant]):
        if (folder / fname).is_file():
            sources[variant] = {**sources[variant],
                                fname: (folder / fname).read_text(encoding="utf-8")}
            taken.append(fname)
    files, python = dict(prep.files), prep.python
    if (folder / f"{name}.py").is_file():
        files[f"{name}.py"] = (folder / f"{name}.py").read_text(encoding="utf-8")
        python = {}
        exec(compile(files[f"{name}.py"], str(folder / f"{name}.py"), "exec"), python)
        taken.append(f"{name}.py")
    same = all(sources[variant][f] == prep.sources[variant][f] for f in taken if f in
               sources[variant]) and files[f"{name}.py"] == prep.files[f"{name}.py"]
    note = (f"checked the files in {folder}: {', '.join(taken)} (the {variant.label} build"
            f"{', as derive generates it now' if same else ', which differ from what derive generates now'})")
    return dataclasses.replace(prep, sources=sources, files=files, python=python), note


def verify_spec(path: str, *, configs: int = 8, seed: int = 0,
                compilers: list[str] | None = None, opt: str = "-O2", template_dirs=(),
                extra_functions=(), extra_oracles=(), directory: str | None = None,
                snap="spec", base_link: str | None = None, tip_link: str | None = None,
                trig: str = "libm", progress: Progress | None = None) -> Report:
    """Generate, compile, load and compare; the report's ``ok`` is False on any failure.
    With ``directory``, the files already generated there are compiled and checked instead
    of freshly generated ones (:func:`on_disk`). ``snap``, ``base_link``, ``tip_link``: URDF
    recognition and the chain of a ``.urdf`` file, as for :func:`derive.spec.load.load_spec`;
    ``trig``: the ``--trig`` of the C builds."""
    prep = prepare(path, template_dirs=template_dirs, extra_functions=extra_functions,
                   snap=snap, base_link=base_link, tip_link=tip_link, trig=trig,
                   progress=progress)
    note = None
    if directory is not None:
        prep, note = on_disk(prep, pathlib.Path(directory))
    with budget.stage("compiling and comparing the emitted code"):
        report = run_checks(prep, configs=configs, seed=seed, compilers=compilers, opt=opt,
                            extra_oracles=extra_oracles)
    if note:
        report.lines.insert(0, note)
    return report


def run_checks(prep: Prepared, *, configs: int = 8, seed: int = 0,
               compilers: list[str] | None = None, opt: str = "-O2",
               extra_oracles=()) -> Report:
    """Compile ``prep``'s builds, run their self-tests and compare at random inputs; the
    providers' oracles plus ``extra_oracles`` are the independent references."""
    compilers = available_compilers() if compilers is None else compilers
    if "gcc" not in compilers:
        raise SpecError("derive verify needs gcc on PATH")
    unit = prep.units[VARIANTS[0]]
    report = Report()
    prog = prep.progress
    with tempfile.TemporaryDirectory(prefix="derive-verify-") as tmp:
        root = pathlib.Path(tmp)
        lib_source, test_sources = write_combined(root, prep.units, prep.sources)
        with prog.step(f"compiling every build ({', '.join(compilers)})"):
            dirs = compile_all(root, compilers, lib_source, test_sources, opt)
        libs = {}
        for cc, d in dirs.items():
            handle = ctypes.CDLL(str(d / "libbuilds.so"))
            for variant in prep.sources:
                libs[(cc, variant)] = CLibrary(handle, prep.units[variant], variant)
            for variant in prep.sources:
                res = subprocess.run([str(d / "selftests"), variant.dirname],
                                     capture_output=True, text=True)
                s = Score("(all)", f"test_{unit.name}.c runs, {cc} {variant.label}", 0, 0,
                          samples=1, note=res.stdout.strip(), numeric=False)
                if res.returncode != 0:
                    s.failed_reason = f"exit {res.returncode}: {res.stdout.strip()[-300:]}"
                report.scores.append(s)
        report.lines.append(
            f"compiled with: {' '.join(WARNINGS + FLOAT_WARNINGS)} {opt}; each compiler "
            "builds all variants in one invocation (library) plus one (self-tests)")
        if shutil.which("g++"):
            cpp = root / "header.cpp"
            cpp.write_text(f'#include "{unit.name}.h"\nint main() {{ return 0; }}\n')
            res = subprocess.run(["g++", "-fsyntax-only", "-Wall", "-Wextra", "-Werror",
                                  "-pedantic", "-I", str(root / VARIANTS[0].dirname),
                                  str(cpp)], capture_output=True, text=True)
            s = Score("(all)", f"{unit.name}.h compiles as C++ (g++)", 0, 0, samples=1,
                      numeric=False)
            if res.returncode != 0:
                s.failed_reason = res.stderr.strip().splitlines()[0] if res.stderr else "g++"
            report.scores.append(s)
        usage = _stack_usage(root)
        report.scores += footprint_checks(root, dirs, prep, opt)
        with prog.step(f"comparing at {configs} configurations with every reference"):
            _compare(report, unit, prep.units[VARIANTS[2]], libs, prep.python, prep.model,
                     configs, seed, list(extra_oracles))
        report.scores += nonfinite_checks(unit, libs, prep.python,
                                          np.random.default_rng(seed + 2))
        for provider in providers_for(unit.kind):
            # checks that need several calls per configuration (closed chains: along the
            # constraint manifold, re-solving the passive variables)
            if hasattr(provider, "checks"):
                ref = libs[("gcc", VARIANTS[0])]
                with prog.step(f"checks of {provider.__name__.rsplit('.', 1)[-1]}"):
                    report.scores += provider.checks(
                        prep.model, lambda name, x: ref.call(name, x), prep.python,
                        np.random.default_rng(seed + 1), configs)
        if usage:
            report.lines.append("stack (gcc -fstack-usage, bytes, double build): " + ", ".join(
                f"{k} {v}" for k, v in sorted(usage.items()) if "_verify_" not in k))
    return report


def _compare(report: Report, unit: Unit, rt_unit: Unit, libs: dict, python: dict, model,
             configs: int, seed: int, extra_oracles: list[Oracle]) -> None:
    rng = np.random.default_rng(seed)
    ref_lib = libs[("gcc", VARIANTS[0])]
    scores: dict[tuple[str, str], Score] = {}

    def score(fn: str, check: str, atol: float, rtol: float) -> Score:
        key = (fn, check)
        if key not in scores:
            scores[key] = Score(fn, check, atol, rtol)
        return scores[key]

    symbolic = {f.name: _symbolic(f, unit, False) for f in unit.functions
                if isinstance(f, ExprFunction)}
    # without parameters the runtime-parameter unit is the baked one and its programs are
    # the same: compiled once
    symbolic_rt = symbolic if rt_unit is unit and not unit.parameters else {
        f.name: _symbolic(f, rt_unit, True) for f in rt_unit.functions
        if isinstance(f, ExprFunction)}
    oracles: list[Oracle] = list(extra_oracles)
    for provider in providers_for(unit.kind):
        if hasattr(provider, "oracles"):
            oracles.extend(provider.oracles(model, python))
    names = [f.name for f in unit.functions]
    defaults = {p.name: float(v) for p, v in unit.parameters.items()}

    def caller(name, inputs):
        return ref_lib.call(name, inputs)

    drawn: list[dict[str, np.ndarray]] = []
    attempts = 0
    while len(drawn) < configs and attempts < 50 * configs:
        attempts += 1
        inputs = _draw(unit, rng)
        with np.errstate(all="ignore"):
            vals = [v for f in symbolic.values() for v in f(inputs)]
        if all(np.all(np.isfinite(v)) and np.all(np.abs(v) < MAX_MAGNITUDE) for v in vals):
            drawn.append(inputs)
    if len(drawn) < configs:
        raise VerificationError(f"{unit.name}: could not draw {configs} configurations "
                                "away from singularities")

    for inputs in drawn:
        perturbed = {k: v * (1 + 0.2 * rng.uniform(-1, 1)) for k, v in defaults.items()}
        for name in names:
            fn = next(f for f in unit.functions if f.name == name)
            if name in symbolic:
                want = symbolic[name](inputs)
                want_rt = symbolic_rt[name](inputs, perturbed)
                label = "unsimplified symbolic"
            else:
                want = ref_lib.call(name, inputs)
                want_rt = None
                label = "C gcc double"
            for (cc, variant), lib in libs.items():
                if (cc, variant) == ("gcc", VARIANTS[0]) and label != "unsimplified symbolic":
                    continue
                atol, rtol = TOLERANCE[variant.scalar]
                if variant.scalar == "float" and isinstance(fn, TemplateFunction):
                    # an algorithm may declare its float accuracy (a solve loses cond(A))
                    atol, rtol = fn.context.get("float_tolerance", (atol, rtol))
                if variant.runtime:
                    if want_rt is None:
                        continue
                    got = lib.call(name, inputs, perturbed)
                    score(name, f"C {cc} {variant.label} vs {label} (perturbed geometry)",
                          atol, rtol).add(got, want_rt)
                else:
                    score(name, f"C {cc} {variant.label} vs {label}", atol, rtol).add(
                        lib.call(name, inputs), want)
            res = python[name](*[inputs[a.name] for a in fn.inputs])
            res = res if isinstance(res, tuple) else (res,)
            score(name, f"Python vs {label}", 1e-10, 1e-10).add(
                [np.ravel(r) for r in res], want)
        for o in oracles:
            if o.function not in names:
                continue
            want = o.reference(inputs, caller)
            if want is None:
                continue
            fn = next(f for f in unit.functions if f.name == o.function)
            if fn.returns == "int" and len(want) == len(outputs_of(fn)) - 1:
                want = [*want, np.zeros(1)]     # an oracle of the values expects status OK
            score(o.function, f"C gcc double vs {o.name}", o.atol, o.rtol).add(
                ref_lib.call(o.function, inputs), want)

    # the batched numpy path: every configuration in one call
    for name in names:
        fn = next(f for f in unit.functions if f.name == name)
        batch = [np.stack([d[a.name] for d in drawn]) for a in fn.inputs]
        res = python[name](*batch)
        res = res if isinstance(res, tuple) else (res,)
        s = score(name, "Python batch (numpy) vs Python one at a time (math)", 1e-12, 1e-12)
        for k, d in enumerate(drawn):
            one = python[name](*[d[a.name] for a in fn.inputs])
            one = one if isinstance(one, tuple) else (one,)
            s.add([np.ravel(r[k]) for r in res], [np.ravel(o) for o in one])
    order = {n: i for i, n in enumerate(names)}
    report.scores += sorted(scores.values(), key=lambda s: (order[s.function], s.check))


def nonfinite_checks(unit: Unit, libs: dict, python: dict, rng: np.random.Generator
                     ) -> list[Score]:
    """The status contract on non-finite inputs: every function returning a status gives
    NONFINITE, in every build and in Python, for NaN, +inf and -inf in each input slot (a
    random entry of each array, and each by-value scalar)."""
    out = []
    for fn in unit.functions:
        if fn.returns != "int":
            continue
        s = Score(fn.name, "status NONFINITE for NaN/inf in every input slot (every build, "
                  "Python)", 0, 0, samples=1, numeric=False)
        inputs = _draw(unit, rng)
        for a in fn.inputs:
            if a.by_value == "int":
                continue
            for bad in (np.nan, np.inf, -np.inf):
                x = {k: v.copy() for k, v in inputs.items()}
                x[a.name][rng.integers(a.size)] = bad
                got = {f"C {cc} {v.label}": lib.call(fn.name, x, dict(
                    (p.name, float(val)) for p, val in unit.parameters.items()))[-1][0]
                    if v.runtime else lib.call(fn.name, x)[-1][0]
                    for (cc, v), lib in libs.items()}
                res = python[fn.name](*[x[b.name] for b in fn.inputs])
                got["Python"] = float(np.ravel(res[-1])[0])
                wrong = [k for k, st in got.items() if st != status.NONFINITE]
                if wrong and not s.failed_reason:
                    s.failed_reason = (f"{a.name} = {bad}: status {got[wrong[0]]:g} from "
                                       f"{', '.join(wrong)}")
        out.append(s)
    return out

