"""What ``derive singularities`` prints for a closed chain: its conditions (gain, loss,
constraint, det K) and the classification of one configuration, as text and as JSON."""
from __future__ import annotations

import numpy as np
import sympy as sp

from derive.analysis.singularities.closed import TEXT_LIMIT, Classification, Condition
from derive.kinematics.closed import ClosedChainModel
from derive.printing import closed as printing
from derive.spec.closed import ClosedChainSpec


def _expr_json(e: sp.Expr | None) -> str | None:
    return None if e is None else sp.sstr(e, order=None)


def condition_json(c: Condition | None) -> dict | None:
    if c is None:
        return None
    out: dict = {"matrix": c.matrix, "available": c.available, "note": c.note}
    if c.rows:
        out["rows"] = c.rows
    if c.constant is not None:
        out.update({"determinant": _expr_json(c.determinant), "constant": _expr_json(c.constant),
                    "factors": [{"expression": _expr_json(f.expression),
                                 "multiplicity": f.multiplicity, "variables": f.variables,
                                 "label": f.label} for f in c.factors]})
    if c.minors:
        out["minors"] = [condition_json(m) for m in c.minors]
    return out


TITLES = {
    "gain": "gain singularities: det K* = 0 (actuators locked, the passive joints still move)",
    "loss": "loss singularities: rank J_eq drops while det K* != 0",
    "constraint": "constraint singularities: rank [K K*] < m (the loop-closure equations "
                  "become dependent)",
    "det_K": "det K (actuated Jacobian of the constraints)",
}


def condition_text(c: Condition | None, spec: ClosedChainSpec) -> list[str]:
    if c is None:
        return []
    lines = [TITLES[c.kind], f"  of {c.matrix}" + (f", rows {', '.join(c.rows)}" if c.rows
                                                    else "")]
    if c.note:
        lines.append(f"  {c.note}")
    if not c.available or c.constant is None:
        return lines
    if c.constant != 1 and c.factors:
        lines.append(f"  constant {printing.text(c.constant, spec)}")
    for f in c.factors:
        ops = sp.count_ops(f.expression)
        shown = (printing.text(f.expression, spec) if ops <= TEXT_LIMIT else
                 f"<a factor of {ops} operations in {', '.join(f.variables)}: printed with "
                 "--format latex or json>")
        power = f"^{f.multiplicity}" if f.multiplicity > 1 else ""
        lines.append(f"  ({shown}){power} = 0" if power else f"  {shown} = 0")
        detail = ", ".join(x for x in (f"involves {', '.join(f.variables)}" if f.variables
                                       else "", f.label) if x)
        if detail:
            lines.append(f"      {detail}")
    return lines


def _vec(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4f}" for x in v) + ")"


def classification_text(c: Classification, model: ClosedChainModel) -> list[str]:
    spec = model.spec
    lines = ["at " + ", ".join(f"{k} = {v:g}" for k, v in c.values.items())]
    if c.solved_passive:
        lines.append("  passive variables solved by Newton from home: " + ", ".join(
            f"{v.name} = {x:.6g}" for v, x in zip(spec.passive, _phi_of(c, model))))
    lines.append(f"  max |eta| = {c.residual:.2e}" + ("" if c.residual < 1e-9 else
                                                     "  (off the constraint manifold)"))
    lines.append(f"  K*: singular values {_vec(c.kstar_sv)}, smallest/largest "
                 f"{c.kstar_ratio:.2e}")
    lines.append(f"  [K K*]: rank {c.constraint_rank} of {spec.m}")
    for v, g in zip(c.null_passive, c.gained_velocity):
        lines.append(f"  gained passive motion (null vector of K*): {_vec(v)}")
        lines.append(f"    gained output twist J* phi' [v; w]: {_vec(g)}")
    if c.jeq_sv is not None:
        lines.append(f"  J_eq rows {', '.join(c.rows)}: singular values {_vec(c.jeq_sv)}")
    for d in c.lost_directions:
        lines.append(f"  lost output direction ({', '.join(c.rows)}): {_vec(d)}")
    for v in c.lost_motions:
        lines.append(f"  actuated motion with no output ({', '.join(x.name for x in spec.actuated)}"
                     f"): {_vec(v)}")
    lines.append(f"  classification: {c.label} (rank tolerance {c.tol:g} relative)")
    return lines


def _phi_of(c: Classification, model: ClosedChainModel) -> list[float]:
    return [c.values.get(v.name, float("nan")) for v in model.spec.passive]


def classification_json(c: Classification) -> dict:
    return {"values": c.values, "residual": c.residual, "tolerance": c.tol,
            "kstar_singular_values": c.kstar_sv.tolist(), "constraint_rank": c.constraint_rank,
            "rows": c.rows, "jeq_singular_values": None if c.jeq_sv is None else
            c.jeq_sv.tolist(),
            "gained_passive_motions": [v.tolist() for v in c.null_passive],
            "gained_output_twists": [g.tolist() for g in c.gained_velocity],
            "lost_output_directions": [d.tolist() for d in c.lost_directions],
            "lost_actuated_motions": [v.tolist() for v in c.lost_motions],
            "classification": c.kinds or ["regular"]}


def conditions_text(model: ClosedChainModel, rows: list[str],
                    conditions: list[Condition | None]) -> str:
    """What ``derive singularities`` prints for a closed chain: the variables, the legend, the
    output rows and each condition."""
    spec = model.spec
    kinds = lambda vs: ", ".join(f"{v.name} ({v.type})" for v in vs)  # noqa: E731
    lines = [f"{spec.name}: singularities of a closed chain, n = {spec.n} actuated, "
             f"m = {spec.m} passive",
             f"actuated theta: {kinds(spec.actuated)}",
             f"passive phi: {kinds(spec.passive)}",
             printing.legend(spec),
             f"output rows R: {', '.join(rows)} ({model.angular_note})"]
    for c in conditions:
        if c is not None:
            lines += ["", *condition_text(c, spec)]
    return "\n".join(lines)


def conditions_latex(spec: ClosedChainSpec, conditions: list[Condition | None]) -> str:
    """Each condition's factors as ``f = 0 \\\\`` lines under a ``%`` title."""
    lines = []
    for c in conditions:
        if c is None or c.constant is None:
            continue
        lines.append(f"% {TITLES[c.kind]}")
        lines += [printing.latex(f.expression, spec) + " = 0 \\\\" for f in c.factors]
    return "\n".join(lines)
