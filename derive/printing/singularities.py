"""What ``derive singularities`` prints: text, LaTeX and JSON, and the ``--at`` parser."""
from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np
import sympy as sp

from derive.analysis.singularities.conditions import Condition, Local
from derive.analysis.singularities.determinant import Determinant, Singularities
from derive.errors import SpecError
from derive.kinematics.serial import SerialModel
from derive.printing import notation, render
from derive.printing.factors import plain, product_text, sum_text, text
from derive.spec.expr import parse_expression

def recognition_lines(spec) -> list[str]:
    """:func:`derive.spec.urdf.recognition_lines`, whose module (a fifth of what this command
    imports of derive) is imported only for a URDF chain: a DH table has no recognition."""
    if getattr(spec, "convention", None) != "urdf":
        return []
    from derive.spec.urdf import recognition_lines as lines
    return lines(spec)


def recognition_json(spec) -> dict:
    """:func:`derive.spec.urdf.recognition_json`, imported as :func:`recognition_lines`."""
    if getattr(spec, "convention", None) != "urdf":
        return {}
    from derive.spec.urdf import recognition_json as json_of
    return json_of(spec)


def parse_configuration(text: str, model: SerialModel) -> np.ndarray:
    """``q1=0,q2=pi/2,...`` (every joint once), values through the whitelist parser."""
    names = [str(q) for q in model.q]
    values: dict[str, float] = {}
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        if "=" not in item:
            raise SpecError(f"expected name=value, got {item!r}", field="--at")
        name, value = (s.strip() for s in item.split("=", 1))
        if name not in names:
            raise SpecError(f"unknown joint {name!r} (joints: {' '.join(names)})", field="--at")
        if name in values:
            raise SpecError(f"{name} given twice", field="--at")
        try:
            v = parse_expression(value, {})
        except SpecError as exc:
            raise exc.located(field="--at") from None
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise SpecError(f"{name}={value!r} is not a number", field="--at") from None
        if not np.isfinite(x):
            raise SpecError(f"{name}={value!r} is not finite", field="--at")
        values[name] = x
    missing = [n for n in names if n not in values]
    if missing:
        raise SpecError(f"missing {' '.join(missing)} (give every joint)", field="--at")
    return np.array([values[n] for n in names])


# -- printing ---------------------------------------------------------------------------------
def _joint_names(joints: Sequence[int]) -> str:
    return " ".join(f"q{j + 1}" for j in joints)


def _solutions_text(c: Condition) -> str:
    if not c.solutions:
        return ""
    j = c.joints[0]
    text = f"q{j + 1} = " + " or ".join(sp.sstr(v) for v in c.solutions)
    return text + (f" ({c.note})" if c.note else "")


def _title(result: Singularities) -> str:
    model = result.model
    spec = model.spec
    rows = " ".join(result.rows)
    kind = "numeric" if model.numeric_geometry else "symbolic"
    shape = f"{len(result.rows)}x{model.n}"
    convention = getattr(spec, "convention", None)
    source = f"{convention} DH" if convention in ("standard", "modified") else "URDF chain"
    return (f"{spec.name}: singularities of the geometric Jacobian rows {rows} ({shape}), "
            f"{source}, {kind} geometry")


def _where(det: Determinant) -> list[str]:
    if det.point is None:
        return []
    point = {"wrist": "the wrist centre", "tool": "the tool point"}.get(
        det.point, f"the origin of frame {det.point}")
    if len(det.blocks) == 1:
        b = det.blocks[0]
        return [f"computed at {point}, in frame {b.frame}"]
    names = [f"J{k + 1}{k + 1}" for k in range(len(det.blocks))]
    sign = "-" if det.block_sign < 0 else ""
    lines = [f"computed at {point}: det = {sign}" + " * ".join(f"det {n}" for n in names)]
    for n, b in zip(names, det.blocks):
        lines.append(f"  {n}: rows {' '.join(b.rows)}, joints {_joint_names(b.joints)}, "
                     f"in frame {b.frame}")
    return lines


def _condition_lines(conditions: Sequence[Condition], q) -> list[str]:
    rows = []
    for c in conditions:
        rows.append((f"{sum_text(c.factor.expr, q)} = 0", _joint_names(c.joints),
                     _solutions_text(c), c.label))
    if not rows:
        return ["  none: the determinant never vanishes"]
    w0 = max(len(r[0]) for r in rows)
    w1 = max(len(r[1]) for r in rows)
    w2 = max(len(r[2]) for r in rows)
    out = []
    for cond, joints, sols, lab in rows:
        line = f"  {cond:<{w0}}   [{joints}]{' ' * (w1 - len(joints))}"
        if w2:
            line += f"   {sols:<{w2}}"
        if lab:
            line += f"   {lab}"
        out.append(line.rstrip())
    return out


def _architecture(det: Determinant, q) -> list[str]:
    if not det.architecture:
        return []
    return (["", "architecture conditions (singular at every configuration):"] +
            [f"  {text(e, q)} = 0" for e, _ in det.architecture])


def _local_lines(result: Singularities, loc: Local, conditions: Sequence[Condition]) -> list[str]:
    q = result.model.q
    rows = " ".join(result.rows)
    at = ", ".join(f"q{k + 1}={x:.6g}" for k, x in enumerate(loc.q))
    out = ["", f"at {at}:",
           f"  rank {loc.rank} of {len(result.rows)}, smallest singular value "
           f"{loc.singular_values[-1]:.6g} (largest {loc.singular_values[0]:.6g})"]
    if loc.lost.size:
        out.append(f"  lost directions (unit twists over {rows} that no joint rates give, at "
                   "the tool point, base frame):")
        for v in loc.lost.T:
            out.append("    (" + ", ".join(f"{x:.6g}" for x in _clean(v)) + ")")
    else:
        out.append("  full rank: no direction of motion is lost")
    for c, value in zip(conditions, loc.factor_values):
        if c.factor.poly is not None:
            out.append(f"  {sum_text(c.factor.expr, q)} = {value:.6g}")
    return out


def _clean(v: np.ndarray) -> np.ndarray:
    return np.where(np.abs(v) < 1e-12, 0.0, v)


def to_text(result: Singularities, conditions, minors, loc: Local | None) -> str:
    model = result.model
    q = model.q
    det = result.determinant
    lines = [_title(result)] + recognition_lines(model.spec)
    if not result.redundant:
        lines += _where(det)
    lines += ["notation: s1 = sin(q1), c23 = cos(q2 + q3)", ""]
    if result.tall:
        n = model.n
        lines.append(f"{n} joints, {len(result.rows)} rows: the rank drops below {n} where "
                     f"every {n}x{n} minor (one per choice of {n} rows) vanishes; "
                     "det(J^T J) = sum of squared minors")
        live = [m for m in result.minors if not m.is_zero and m.point is not None]
        if live:
            point = {"wrist": "the wrist centre", "tool": "the tool point"}.get(
                live[0].point, f"the origin of frame {live[0].point}")
            lines.append(f"(v of {point}, in frame {live[0].blocks[0].frame}: the rank, and "
                         "so every condition, is the same at every point and in every frame)")
    elif result.redundant:
        lines.append(f"{model.n} joints, {len(result.rows)} independent rows: singular where "
                     f"every maximal minor vanishes, det(J J^T) = sum of squared minors")
    if result.redundant:
        for m, conds in minors:
            cols = _joint_names(m.columns)
            if m.rows:
                dropped = " ".join(r for r in result.rows if r not in m.rows)
                lines += ["", f"minor without row{'s' if ' ' in dropped else ''} {dropped} "
                          f"(rows {' '.join(m.rows)}):"]
            else:
                lines += ["", f"minor without "
                          f"{_joint_names(sorted(set(range(model.n)) - set(m.columns)))}"
                          f" (joints {cols}):"]
            if m.is_zero:
                lines.append("  identically zero")
                continue
            lines.append(f"  det = {product_text(m, q)}")
            lines += ["  " + s for s in _where(m)]
            lines += ["  " + s for s in _condition_lines(conds, q)]
        lines += ["", "common to all minors (singular when):"]
        common = [c for c in conditions if c.factor.poly is not None]
        lines += _condition_lines(common, q) if common else ["  none"]
        if any(c.factor.poly is None for c in conditions):
            lines += ["  and where the minors divided by these factors all vanish together "
                      "(a locus of lower dimension: the sum of their squares below is zero)"]
        lines += _architecture(det, q)
        gram = "det(J^T J)" if result.tall else "det(J J^T)"
        lines += ["", f"manipulability: w = sqrt({gram}) = sqrt(sum of squared minors)",
                  f"  = sqrt({product_text(det, q)})"]
    else:
        lines.append(f"det J = {product_text(det, q)}")
        lines += ["", "singular when:"] + _condition_lines(conditions, q)
        lines += _architecture(det, q)
        lines += ["", f"manipulability: w = |det J| = |{product_text(det, q)}|"]
    if loc is not None:
        lines += _local_lines(result, loc, conditions)
    return "\n".join(lines)


def _latex_sum(expr, q) -> str:
    return sum_text(expr, q, notation.latex)


def to_latex(result: Singularities, conditions, minors, loc: Local | None) -> str:
    q = result.model.q

    def block(det: Determinant, conds, name: str) -> list[str]:
        out = [f"{name} = {product_text(det, q, notation.latex, times=' ')}"]
        lines = [f"  {_latex_sum(c.factor.expr, q)} &= 0 && \\text{{{_latex_label(c)}}}"
                 for c in conds if c.factor.poly is not None]
        lines += [f"  {notation.latex(e, q)} &= 0 && \\text{{architecture}}"
                  for e, _ in det.architecture]
        if lines:
            out += ["\\begin{aligned}", " \\\\\n".join(lines), "\\end{aligned}"]
        return out
    comments = [f"% {line}" for line in recognition_lines(result.model.spec)]
    if not result.redundant:
        return "\n".join(comments + block(result.determinant, conditions, "\\det J"))
    out = comments
    for m, conds in minors:
        if m.is_zero:
            continue
        out += block(m, conds, f"\\det J_{{{','.join(str(j + 1) for j in m.columns)}}}")
    common = [c for c in conditions if c.factor.poly is not None]
    if common:
        out.append("% common to all maximal minors")
        out += ["\\begin{aligned}", " \\\\\n".join(
            f"  {_latex_sum(c.factor.expr, q)} &= 0 && \\text{{{_latex_label(c)}}}"
            for c in common), "\\end{aligned}"]
    return "\n".join(out)


def _latex_label(c: Condition) -> str:
    joints = ", ".join(f"$q_{{{j + 1}}}$" for j in c.joints)
    text = re.sub(r"\bq(\d+)\b", r"$q_{\1}$", f"{c.label}; ") if c.label else ""
    return f"{text}joints {joints}"


def _det_json(det: Determinant, conditions: Sequence[Condition]) -> dict:
    return {
        "determinant": plain(det.expr),
        "constant": plain(det.constant),
        "factors": [{"expression": plain(c.factor.expr),
                     "multiplicity": c.factor.multiplicity,
                     "joints": [f"q{j + 1}" for j in c.joints],
                     "label": c.label} for c in conditions]}


def to_json(result: Singularities, conditions, minors, loc: Local | None) -> str:
    spec = result.model.spec
    out: dict = {"name": spec.name, "joints": [str(q) for q in result.model.q],
                 "parameters": render.parameters_json(spec.parameters)}
    out.update(_det_json(result.determinant, conditions))
    out.update(recognition_json(spec))
    if result.redundant:
        out["minors"] = [{"joints": [f"q{j + 1}" for j in m.columns],
                          **({"rows": list(m.rows)} if m.rows else {}), **_det_json(m, conds)}
                         for m, conds in minors]
    if loc is not None:
        out["at"] = {"q": loc.q.tolist(), "rank": loc.rank,
                     "smallest_singular_value": float(loc.singular_values[-1]),
                     "lost_directions": [_clean(v).tolist() for v in loc.lost.T]}
    return render.dumps(out)
