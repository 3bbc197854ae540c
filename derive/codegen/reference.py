"""Reference values for the target self-test (``test_<name>.c``), computed at generation time.

Inputs come from a fixed-seed :class:`random.Random` (the same on every platform) and are
rounded to 6 decimals; expression functions are evaluated from their *unsimplified*
symbolic outputs with mpmath at 30 digits, so the printed values are correctly rounded
doubles, byte-identical on any machine. Template functions have no expression: they are
evaluated by the emitted Python module, executed in memory.
"""
from __future__ import annotations

import math
import random
from dataclasses import dataclass

import mpmath
import sympy as sp
from sympy.printing.pycode import MpmathPrinter as _MpmathPrinter

from derive.codegen.unit import Array, ExprFunction, TemplateFunction, Unit

SEED = 20261213
CASES = 3
MAX_MAGNITUDE = 1e3     # skip draws near a singularity (analytical Jacobians blow up there)


@dataclass(frozen=True)
class Case:
    inputs: dict[str, list[float]]
    expected: dict[str, list[list[float]]]     # function -> one flat list per output


def input_arrays(unit: Unit) -> dict[str, Array]:
    arrays: dict[str, Array] = {}
    for fn in unit.functions:
        for a in fn.inputs:
            if a.name in arrays and arrays[a.name].size != a.size:
                raise ValueError(f"input {a.name} has two sizes in one unit")
            arrays.setdefault(a.name, a)
    return arrays


def draw(arrays: dict[str, Array], rnd: random.Random) -> dict[str, list[float]]:
    out = {}
    for name, a in arrays.items():
        ranges = a.sample or ((-1.0, 1.0),) * a.size
        if a.by_value == "int":
            out[name] = [float(min(int(hi), math.floor(rnd.uniform(lo, hi + 1))))
                         for lo, hi in ranges]
        else:
            out[name] = [round(rnd.uniform(lo, hi), 6) for lo, hi in ranges]
    return out


def _mp_evaluator(fn: ExprFunction, unit: Unit):
    args = [s for a in fn.inputs for s in a.symbols]
    values = {p: v for p, v in unit.parameters.items()}
    flat = [sp.sympify(e).xreplace(values) for _, M in fn.outputs for e in M]
    # cse=True shares repeated subtrees while evaluating; nothing is simplified
    f = sp.lambdify(args, flat, modules="mpmath", cse=True, printer=_MpmathPrinter(
        {"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": False,
         "user_functions": {}, "order": "none"}))
    sizes = [a.size for a, _ in fn.outputs]

    def call(inputs: dict[str, list[float]]) -> list[list[float]]:
        xs = [mpmath.mpf(x) for a in fn.inputs for x in inputs[a.name]]
        with mpmath.workdps(30):
            vals = [float(mpmath.mpf(v)) for v in f(*xs)]
        out, k = [], 0
        for n in sizes:
            out.append(vals[k:k + n])
            k += n
        return out
    return call


def _py_evaluator(fn: TemplateFunction, module: dict):
    import numpy as np

    def call(inputs: dict[str, list[float]]) -> list[list[float]]:
        res = module[fn.name](*[np.array(inputs[a.name]) for a in fn.inputs])
        res = res if isinstance(res, tuple) else (res,)
        return [[float(x) for x in np.asarray(r).ravel()] for r in res]
    return call


def reference_cases(unit: Unit, python_source: str | None) -> list[Case]:
    module: dict = {}
    if any(isinstance(f, TemplateFunction) for f in unit.functions):
        if python_source is None:
            raise ValueError("template functions need the Python module for references")
        exec(compile(python_source, f"<{unit.name}.py>", "exec"), module)
    evaluators = {f.name: (_mp_evaluator(f, unit) if isinstance(f, ExprFunction)
                           else _py_evaluator(f, module)) for f in unit.functions}
    arrays = input_arrays(unit)
    rnd = random.Random(SEED)
    cases: list[Case] = []
    for _ in range(50 * CASES):
        inputs = draw(arrays, rnd)
        try:
            expected = {name: ev(inputs) for name, ev in evaluators.items()}
        except (ZeroDivisionError, ValueError):
            continue
        flat = [x for outs in expected.values() for o in outs for x in o]
        if all(math.isfinite(x) and abs(x) < MAX_MAGNITUDE for x in flat):
            cases.append(Case(inputs, expected))
        if len(cases) == CASES:
            return cases
    raise ValueError(f"{unit.name}: no configuration away from singularities for the "
                     "self-test")
