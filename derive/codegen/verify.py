"""``derive verify SPEC``: compile the emitted C, load it, and prove it numerically.

For each C build (double, float, double with runtime parameters) and each compiler present
(gcc, and clang where installed), the source is compiled once into a shared library with
``-std=c99 -Wall -Wextra -Werror -pedantic -Wvla`` (``-Wdouble-promotion`` for float) and the
self-test ``test_<name>.c`` is built against it and run. At random configurations every
function is then compared with

* a direct numpy evaluation of its unsimplified symbolic outputs (each build, each compiler;
  the runtime-parameter build at randomly perturbed geometry);
* the emitted Python, one configuration at a time and as one batch;
* the oracles its provider returns (:mod:`.checks`), e.g. casadi AD and finite differences.

The table lists the worst absolute and relative error of each comparison; any failure
raises :class:`~derive.errors.VerificationError` (exit 1).
"""
from __future__ import annotations

import argparse
import ctypes
import os
import pathlib
import re
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..errors import SpecError, VerificationError
from .build import build_unit, model_for, providers_for
from .checks import Oracle, Report, Score
from .emit import emit
from .options import Options
from .straightline import CodegenError
from .unit import Array, ExprFunction, TemplateFunction, Unit

WARNINGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wvla"]
FLOAT_WARNINGS = ["-Wdouble-promotion"]
COMPILERS = ("gcc", "clang")
MAX_MAGNITUDE = 1e2          # configurations where any output exceeds this are redrawn
TOLERANCE = {"double": (1e-10, 1e-10), "float": (2e-5, 2e-5)}


@dataclass(frozen=True)
class Variant:
    scalar: str
    runtime: bool

    @property
    def label(self) -> str:
        return self.scalar + (" runtime-params" if self.runtime else "")

    @property
    def dirname(self) -> str:
        return self.scalar + ("_rt" if self.runtime else "")


VARIANTS = (Variant("double", False), Variant("float", False), Variant("double", True))


def available_compilers() -> list[str]:
    return [c for c in COMPILERS if shutil.which(c)]


def outputs_of(fn: ExprFunction | TemplateFunction) -> tuple[Array, ...]:
    return tuple(a for a, _ in fn.outputs) if isinstance(fn, ExprFunction) else fn.outputs


class CLibrary:
    """ctypes access to one compiled build: ``call(name, inputs, params)`` -> outputs."""

    def __init__(self, path: pathlib.Path, unit: Unit, scalar: str) -> None:
        self.lib = ctypes.CDLL(str(path))
        self.unit = unit
        self.ctype = ctypes.c_float if scalar == "float" else ctypes.c_double
        self.dtype = np.float32 if scalar == "float" else np.float64
        self.functions = {f.name: f for f in unit.functions}
        self.params_type = None
        if unit.runtime_params:
            fields = [(p.name, self.ctype) for p in unit.parameters]
            self.params_type = type("Params", (ctypes.Structure,), {"_fields_": fields})

    def call(self, name: str, inputs: dict[str, np.ndarray],
             params: dict[str, float] | None = None) -> list[np.ndarray]:
        fn = self.functions[name]
        f = getattr(self.lib, f"{self.unit.name}_{name}")
        ptr = ctypes.POINTER(self.ctype)
        keep = []
        args: list = []
        if self.params_type is not None:
            values = params or {p.name: float(v) for p, v in self.unit.parameters.items()}
            args.append(ctypes.byref(self.params_type(*[values[p.name]
                                                        for p in self.unit.parameters])))
        for a in fn.inputs:
            x = np.ascontiguousarray(inputs[a.name], dtype=self.dtype)
            keep.append(x)
            args.append(x.ctypes.data_as(ptr))
        outs = outputs_of(fn)
        if isinstance(fn, ExprFunction) and fn.returns_scalar:
            f.restype = self.ctype
            return [np.array([f(*args)], dtype=float)]
        f.restype = None
        bufs = [np.zeros(a.size, dtype=self.dtype) for a in outs]
        f(*args, *[b.ctypes.data_as(ptr) for b in bufs])
        return [b.astype(float) for b in bufs]


def _run(cmd: list[str], cwd: pathlib.Path) -> None:
    res = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if res.returncode != 0:
        raise VerificationError(f"compile failed: {' '.join(cmd)}\n{res.stdout}{res.stderr}")


def compile_builds(unit_name: str, sources: dict[Variant, dict[str, str]],
                   root: pathlib.Path, compilers: list[str], opt: str = "-O2"
                   ) -> dict[tuple[str, Variant], pathlib.Path]:
    """Write each variant's files and build, per compiler, lib<name>.so and the self-test."""
    jobs = []
    libs: dict[tuple[str, Variant], pathlib.Path] = {}
    for variant, files in sources.items():
        for cc in compilers:
            d = root / f"{variant.dirname}_{cc}"
            d.mkdir(parents=True)
            for fname, text in files.items():
                (d / fname).write_text(text, encoding="utf-8")
            flags = WARNINGS + (FLOAT_WARNINGS if variant.scalar == "float" else [])
            su = ["-fstack-usage"] if cc == "gcc" else []
            lib = d / f"lib{unit_name}.so"
            libs[(cc, variant)] = lib
            jobs.append((d, [
                [cc, *flags, opt, "-fPIC", *su, "-c", f"{unit_name}.c", "-o", f"{unit_name}.o"],
                [cc, "-shared", f"{unit_name}.o", "-o", lib.name, "-lm"],
                [cc, *flags, "-O1", f"test_{unit_name}.c", f"{unit_name}.o", "-o",
                 f"test_{unit_name}", "-lm"],
            ]))

    def build(job) -> None:
        d, cmds = job
        for cmd in cmds:
            _run(cmd, d)

    with ThreadPoolExecutor(max_workers=max(1, min(len(jobs), os.cpu_count() or 1))) as ex:
        list(ex.map(build, jobs))
    return libs


def _symbolic(fn: ExprFunction, unit: Unit, runtime: bool):
    """numpy evaluation of the unsimplified outputs: f(inputs, params) -> flat arrays."""
    args = [s for a in fn.inputs for s in a.symbols]
    params = list(unit.parameters)
    flat = [sp.sympify(e) for _, M in fn.outputs for e in M]
    if not runtime:
        flat = [e.xreplace(unit.parameters) for e in flat]
        params = []
    f = sp.lambdify(args + params, flat, modules="numpy")
    sizes = [a.size for a, _ in fn.outputs]

    def call(inputs: dict[str, np.ndarray], values: dict[str, float] | None = None):
        xs = [x for a in fn.inputs for x in inputs[a.name]]
        ps = [values[p.name] for p in params] if params else []
        vals = np.array([np.broadcast_to(v, ()) for v in f(*xs, *ps)], dtype=float)
        out, k = [], 0
        for n in sizes:
            out.append(vals[k:k + n])
            k += n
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
        out[name] = np.array([rng.uniform(lo, hi) for lo, hi in ranges])
    return out


def _stack_usage(root: pathlib.Path) -> dict[str, int]:
    usage: dict[str, int] = {}
    for su in root.glob("*/*.su"):
        for line in su.read_text().splitlines():
            m = re.match(r".*:(\w+)\t(\d+)\t", line)
            if m:
                usage[m.group(1)] = max(usage.get(m.group(1), 0), int(m.group(2)))
    return usage


def verify_spec(path: str, *, configs: int = 8, seed: int = 0,
                compilers: list[str] | None = None, template_dirs=(),
                extra_functions=()) -> Report:
    """Compile, load and compare; the report's ``ok`` is False on any failure."""
    from ..spec import load_spec
    spec = load_spec(path)
    compilers = available_compilers() if compilers is None else compilers
    if "gcc" not in compilers:
        raise SpecError("derive verify needs gcc on PATH")
    model = model_for(spec)
    try:
        units = {False: build_unit(spec, model=model),
                 True: build_unit(spec, runtime_params=True)}
        for u in units.values():
            u.functions.extend(extra_functions)
        cache: dict = {}
        main = emit(units[False], Options(), ("c", "python"), template_dirs, cache=cache)
        sources = {VARIANTS[0]: {k: v for k, v in main.items() if not k.endswith(".py")},
                   VARIANTS[1]: emit(units[False], Options(scalar="float"), ("c",),
                                     template_dirs, cache=cache),
                   VARIANTS[2]: emit(units[True], Options(runtime_params=True), ("c",),
                                     template_dirs)}
    except CodegenError as exc:
        raise SpecError(f"cannot generate code: {exc}", file=path) from None
    unit = units[False]
    python: dict = {}
    exec(compile(main[f"{unit.name}.py"], f"<{unit.name}.py>", "exec"), python)

    report = Report()
    with tempfile.TemporaryDirectory(prefix="derive-verify-") as tmp:
        root = pathlib.Path(tmp)
        libs_paths = compile_builds(unit.name, sources, root, compilers)
        libs = {key: CLibrary(p, units[key[1].runtime], key[1].scalar)
                for key, p in libs_paths.items()}
        for (cc, variant), p in libs_paths.items():
            res = subprocess.run([str(p.parent / f"test_{unit.name}")], capture_output=True,
                                 text=True)
            s = Score("(all)", f"test_{unit.name}.c runs, {cc} {variant.label}", 0, 0,
                      samples=1, note=res.stdout.strip(), numeric=False)
            if res.returncode != 0:
                s.failed_reason = f"exit {res.returncode}: {res.stdout.strip()[-200:]}"
            report.scores.append(s)
        report.lines.append("compiled with: " + " ".join(WARNINGS) + " -O2 (float: + "
                            + " ".join(FLOAT_WARNINGS) + ")")
        if shutil.which("g++"):
            cpp = root / "header.cpp"
            cpp.write_text(f'#include "{unit.name}.h"\nint main() {{ return 0; }}\n')
            d = root / f"double_{compilers[0]}"
            res = subprocess.run(["g++", "-fsyntax-only", "-Wall", "-Wextra", "-Werror",
                                  "-pedantic", "-I", str(d), str(cpp)], capture_output=True,
                                 text=True)
            s = Score("(all)", f"{unit.name}.h compiles as C++ (g++)", 0, 0, samples=1,
                      numeric=False)
            if res.returncode != 0:
                s.failed_reason = res.stderr.strip().splitlines()[0] if res.stderr else "g++"
            report.scores.append(s)
        usage = _stack_usage(root)
        _compare(report, unit, units[True], libs, python, model, configs, seed)
        if usage:
            report.lines.append("stack (gcc -fstack-usage, bytes): " + ", ".join(
                f"{k} {v}" for k, v in sorted(usage.items())))
    return report


def _compare(report: Report, unit: Unit, rt_unit: Unit, libs: dict, python: dict, model,
             configs: int, seed: int) -> None:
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
    symbolic_rt = {f.name: _symbolic(f, rt_unit, True) for f in rt_unit.functions
                   if isinstance(f, ExprFunction)}
    oracles: list[Oracle] = []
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
            score(o.function, f"C gcc double vs {o.name}", o.atol, o.rtol).add(
                ref_lib.call(o.function, inputs), want)

    # the batched numpy path: every configuration in one call
    for name in names:
        fn = next(f for f in unit.functions if f.name == name)
        batch = [np.stack([d[a.name] for d in drawn]) for a in fn.inputs]
        res = python[name](*batch)
        res = res if isinstance(res, tuple) else (res,)
        s = score(name, "Python batch vs Python one at a time", 1e-13, 1e-13)
        for k, d in enumerate(drawn):
            one = python[name](*[d[a.name] for a in fn.inputs])
            one = one if isinstance(one, tuple) else (one,)
            s.add([np.ravel(r[k]) for r in res], [np.ravel(o) for o in one])
    order = {n: i for i, n in enumerate(names)}
    report.scores += sorted(scores.values(), key=lambda s: (order[s.function], s.check))


def cmd_verify(args: argparse.Namespace) -> int:
    report = verify_spec(args.spec, configs=args.configs, seed=args.seed)
    print(f"derive verify {args.spec}: compilers {', '.join(available_compilers())}; "
          f"{args.configs} random configurations (seed {args.seed})\n")
    print(report.table())
    for line in report.lines:
        print(line)
    failed = [s for s in report.scores if not s.ok]
    if failed:
        raise VerificationError(f"{len(failed)} of {len(report.scores)} checks failed "
                                f"(first: {failed[0].function}: {failed[0].check})")
    print(f"\nall {len(report.scores)} checks passed")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("verify", help="compile the generated C and prove it numerically",
                       description=__doc__.split("\n\n")[0] if __doc__ else None)
    p.add_argument("spec", help="robot spec file (robots/<name>.yaml)")
    p.add_argument("--configs", type=int, default=8, help="random configurations (default 8)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.set_defaults(handler=cmd_verify)
