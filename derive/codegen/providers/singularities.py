"""Singularity functions for generated code (a codegen provider, see derive.codegen.unit).

For a square task: ``det_jacobian``, ``manipulability`` (= |det J|) and one
``singularity_<kind>`` per factor, so firmware can watch how far it is from each singular
configuration. For a redundant arm: ``det_jjt`` (det(J J^T), the sum of squared maximal
minors), ``maximal_minors``, ``manipulability`` (= sqrt(det(J J^T))) and one function per
factor common to all minors. Every expression is the factored form, which is also the
cheap one to evaluate.
"""
from __future__ import annotations

import mpmath
import sympy as sp

from derive.analysis.singularities.conditions import Condition, explain
from derive.analysis.singularities.determinant import Singularities, analyse
from derive.codegen.unit import Array, ExprFunction, SpecialCase
from derive.kinematics.serial import SerialModel
from derive.printing.factors import product_text, sum_text

KINDS = ("serial",)          # spec kinds served (read by the codegen provider registry)


_LAST: list = [None, None]          # [model, its analysis]: the build in progress


def analysed(model: SerialModel) -> Singularities:
    """``analyse(model)`` for the default task rows, once per build: the functions and the
    self-test cases both need it, and the minors of a 7-joint arm take seconds. Only the
    last model is kept (a build asks about one model at a time)."""
    if _LAST[0] is not model:
        _LAST[:] = [model, analyse(model)]
    return _LAST[1]


_EXPLAINED: list = [None, None]     # [analysis, its conditions]


def conditions_of(result: Singularities) -> list[Condition]:
    """``explain(result, verify=False)`` once per analysis (solving each factor takes a
    while, and the functions and the cases both need them); a fresh list each time."""
    if _EXPLAINED[0] is not result:
        _EXPLAINED[:] = [result, explain(result, verify=False)]
    return list(_EXPLAINED[1])


def functions(model: SerialModel) -> list[ExprFunction]:
    """The provider: singularity functions of ``model`` for its default task rows."""
    return functions_of(analysed(model))


def functions_of(result: Singularities) -> list[ExprFunction]:
    model = result.model
    q = Array("q", (model.n,), f"joint positions q1..q{model.n} (rad for revolute joints, "
              "m for prismatic)", tuple(model.q))
    rows = " ".join(result.rows)
    det = result.determinant
    shape = f"{len(result.rows)}x{model.n}"
    where = ("geometric Jacobian, twist [v; w], base frame, tool point; the value does not "
             "depend on the frame" + (" or the point" if len(result.rows) == 6 else ""))
    out: list[ExprFunction] = []

    # the determinant, the minors and the manipulability are built on one another: lowered
    # in one DAG (ExprFunction.family), the minors' optimisation is done once for all three
    family = "singularities"

    def scalar(name: str, doc: str, expr: sp.Expr, family: str = "") -> ExprFunction:
        return ExprFunction(name, doc, (q,), ((Array(name, (1,), doc), sp.Matrix([[expr]])),),
                            returns_scalar=True, family=family)

    conditions = conditions_of(result)
    if not result.redundant:
        out.append(scalar("det_jacobian",
                          f"det of the {shape} Jacobian rows {rows} ({where}) = "
                          f"{product_text(det, model.q)}", det.expr, family))
        out.append(scalar("manipulability", f"Yoshikawa manipulability |det J| of rows {rows}",
                          sp.Abs(det.expr), family))
    elif result.tall:
        live = [m for m in result.minors if not m.is_zero]
        at = _point_text(live[0]) if live else "the tool point"
        where = (f"geometric Jacobian, twist [v; w], v of {at}; the rank, and so where this "
                 "vanishes, does not depend on the frame or the point")
        out.append(scalar("det_jtj", f"det(J^T J) of the {shape} Jacobian rows {rows} "
                          f"({where}): the sum of the squared {model.n}x{model.n} minors",
                          det.expr, family))
        names = ", ".join(f"without {_dropped_rows(result.rows, m.rows)}" for m in live)
        doc = (f"the {len(live)} {model.n}x{model.n} minors of rows {rows} that are not "
               f"identically zero ({names}; each in the frame and at the point it was "
               "computed in, so only their common zeros mean anything); the rank drops where "
               "all vanish")
        out.append(ExprFunction("maximal_minors", doc, (q,),
                                ((Array("minors", (len(live),), doc),
                                  sp.Matrix([m.expr for m in live])),), family=family))
        out.append(scalar("manipulability", f"Yoshikawa manipulability sqrt(det(J^T J)) of rows "
                          f"{rows}", result.manipulability, family))
        conditions = [c for c in conditions if c.factor.poly is not None]
    else:
        live = [m for m in result.minors if not m.is_zero]
        out.append(scalar("det_jjt", f"det(J J^T) of the {shape} Jacobian rows {rows} "
                          f"({where}): the sum of the squared maximal minors", det.expr, family))
        names = ", ".join(f"without q{_dropped(model.n, m.columns)}" for m in live)
        doc = (f"the {len(live)} maximal minors of rows {rows} that are not identically zero "
               f"({names}); the arm is singular where all vanish")
        out.append(ExprFunction("maximal_minors", doc, (q,),
                                ((Array("minors", (len(live),), doc),
                                  sp.Matrix([m.expr for m in live])),), family=family))
        out.append(scalar("manipulability", f"Yoshikawa manipulability sqrt(det(J J^T)) of rows "
                          f"{rows}", result.manipulability, family))
        conditions = [c for c in conditions if c.factor.poly is not None]
    used: dict[str, int] = {}
    for k, c in enumerate(conditions):
        tag = _tag(c, k)
        used[tag] = used.get(tag, 0) + 1
        name = f"singularity_{tag}" if used[tag] == 1 else f"singularity_{tag}_{used[tag]}"
        joints = " ".join(f"q{j + 1}" for j in c.joints)
        doc = (f"{sum_text(c.factor.expr, model.q)} = 0 ({joints})"
               f"{': ' + c.label if c.label else ''}. Returns the factor: zero on that "
               "singularity, its magnitude a measure of the distance from it")
        out.append(scalar(name, doc, c.factor.expr))
    return out


def _tag(c: Condition, k: int) -> str:
    head = c.label.split(":")[0] if ":" in c.label else ""
    return head if head in ("wrist", "elbow", "shoulder") else f"factor{k + 1}"


def _point_text(det) -> str:
    point = {"wrist": "the wrist centre", "tool": "the tool point"}.get(
        det.point, f"the origin of frame {det.point}")
    frame = det.blocks[0].frame if det.blocks else "base"
    return f"{point}, in frame {frame}"


def _dropped_rows(rows: tuple[str, ...], kept: tuple[str, ...]) -> str:
    return " ".join(r for r in rows if r not in kept)


def _dropped(n: int, columns: tuple[int, ...]) -> str:
    return ",".join(str(j + 1) for j in range(n) if j not in columns)


def cases(model: SerialModel) -> list[SpecialCase]:
    """Self-test configurations on the printed singularities: for each condition in one
    joint with a closed-form solution, that joint at its first solution (refined to 30
    digits by mpmath, then rounded to a double: the same on every machine), the others
    drawn. The rank-deciding functions must return SINGULAR there."""
    result = analysed(model)
    values = {s: v for s, v in model.spec.parameter_values().items()}
    out = []
    for c in conditions_of(result):
        if len(c.joints) != 1 or not c.solutions:
            continue
        j = c.joints[0]
        x = model.q[j]
        expr = sp.sympify(c.factor.expr).xreplace(values)
        if expr.free_symbols - {x}:
            continue
        f = sp.lambdify(x, expr, modules="mpmath")
        with mpmath.workdps(30):
            root = mpmath.findroot(f, mpmath.mpf(float(sp.sympify(c.solutions[0])
                                                       .xreplace(values))))
            if abs(f(root)) > mpmath.mpf(10) ** -25:
                continue
        out.append(SpecialCase(f"{sum_text(c.factor.expr, model.q)} = 0 at q{j + 1} = "
                               f"{float(root)!r}", {"q": ((j, float(root)),)},
                               rank_singular=True))
    return out
