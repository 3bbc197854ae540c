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

from derive.codegen import status
from derive.codegen.unit import Array, ExprFunction, TemplateFunction, Unit

SEED = 20261213
CASES = 3
MAX_MAGNITUDE = 1e3     # skip draws near a singularity (analytical Jacobians blow up there)


@dataclass(frozen=True)
class Case:
    inputs: dict[str, list[float]]
    expected: dict[str, list[list[float]]]     # function -> one flat list per output
    label: str = ""                            # a special case: what it exercises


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
    if fn.guard is not None:
        flat.append(sp.sympify(fn.guard).xreplace(values))
    guard_tol = dict(fn.guard_tol).get("double", 0.0)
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
        if fn.guard is not None:
            if vals[-1] > guard_tol:
                out.append([float(status.OK)])
            else:
                out = [[0.0] * n for n in sizes] + [[float(status.SINGULAR)]]
        return out
    return call


def _py_evaluator(fn: TemplateFunction, module: dict):
    import numpy as np

    def call(inputs: dict[str, list[float]]) -> list[list[float]]:
        res = module[fn.name](*[np.array(inputs[a.name]) for a in fn.inputs])
        res = res if isinstance(res, tuple) else (res,)
        return [[float(x) for x in np.asarray(r).ravel()] for r in res]
    return call


# template-function kinds whose status is a rank decision on the task Jacobian J_t (with
# lambda = 0 for dls, scheme 0 and the quaternion error for clik)
RANK_KINDS = ("inverse", "pinv", "nullspace", "dls", "manipulability", "clik")
SINGULAR_RATIO = 1e-12     # sigma_min / sigma_max of J_t (30 digits) at an exact singularity
RANK_BY_VALUE = {"lambda": 0.0, "scheme": 0.0, "orientation": 1.0}


def _sigma_ratio(jacobian: ExprFunction, unit: Unit, q: list[float], rows) -> float:
    values = dict(unit.parameters)
    J = jacobian.outputs[0][1].xreplace(values)
    if len(rows) > J.shape[1]:          # more task rows than joints: J_t J_t^T is singular
        return 0.0
    f = sp.lambdify(list(jacobian.inputs[0].symbols), [J[r, c] for r in rows
                                                       for c in range(J.shape[1])],
                    modules="mpmath")
    with mpmath.workdps(30):
        vals = f(*[mpmath.mpf(x) for x in q])
        A = mpmath.matrix(len(rows), J.shape[1])
        for k, v in enumerate(vals):
            A[k // J.shape[1], k % J.shape[1]] = v
        sv = mpmath.svd_r(A.T if A.rows > A.cols else A, compute_uv=False)
        big = max(abs(x) for x in sv)
        return float(min(abs(x) for x in sv) / big) if big else 0.0


def special_cases(unit: Unit, evaluators: dict, rnd: random.Random) -> list[Case]:
    """The unit's :class:`SpecialCase` configurations with the functions they exercise:
    at an exact singularity every rank-deciding function whose task Jacobian is
    rank-deficient there must return SINGULAR, and a ``converges`` function OK; anything
    else is a defect of the emitted code, so generation fails."""
    arrays = input_arrays(unit)
    by_name = {f.name: f for f in unit.functions}
    out = []
    for sc in unit.cases:
        inputs = draw(arrays, rnd)
        for name, entries in sc.inputs.items():
            for i, x in entries:
                inputs[name][i] = x
        expected = {}
        if sc.rank_singular:
            for name, x in RANK_BY_VALUE.items():
                if name in inputs:
                    inputs[name] = [x]
            for f in unit.functions:
                if not (isinstance(f, TemplateFunction) and f.returns == "int"
                        and f.context.get("kind") in RANK_KINDS):
                    continue
                jac = by_name[f.context["jacobian"]]
                if _sigma_ratio(jac, unit, inputs["q"], f.context["rows"]) > SINGULAR_RATIO:
                    continue
                got = evaluators[f.name](inputs)
                if got[-1] != [float(status.SINGULAR)]:
                    raise ValueError(f"{unit.name}: {f.name} returns status {got[-1][0]:g}, "
                                     f"not SINGULAR, at the exact singularity {sc.label}")
                expected[f.name] = got
        for name in sc.converges:
            got = evaluators[name](inputs)
            if got[-1] != [float(status.OK)]:
                raise ValueError(f"{unit.name}: {name} returns status {got[-1][0]:g}, not OK, "
                                 f"at {sc.label}")
            expected[name] = got
        if expected:
            used = {a.name for name in expected for a in by_name[name].inputs}
            out.append(Case({k: v for k, v in inputs.items() if k in used}, expected,
                            sc.label))
    return out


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
            return cases + special_cases(unit, evaluators, rnd)
    raise ValueError(f"{unit.name}: no configuration away from singularities for the "
                     "self-test")
