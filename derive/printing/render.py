"""Symbolic matrices as text, LaTeX or JSON for the command line."""
from __future__ import annotations

import json
from collections.abc import Sequence

import sympy as sp

from derive.printing import notation


def parameters_json(values: dict[str, sp.Expr]) -> dict[str, float]:
    return {k: float(v) for k, v in values.items()}


def matrix_json(M: sp.Matrix) -> list[list[str]]:
    return [[notation.plain(M[r, c]) for c in range(M.cols)] for r in range(M.rows)]


def matrix_text(M: sp.Matrix, joints: Sequence[sp.Symbol], row_names: Sequence[str],
                col_names: Sequence[str], *, by: str = "column") -> str:
    """One ``name = entry`` line per entry, grouped by column (joint) or by row."""
    lines: list[str] = []
    width = max(len(n) for n in row_names)
    if by == "column":
        for c, cname in enumerate(col_names):
            lines.append(cname)
            for r, rname in enumerate(row_names):
                lines.append(f"  {rname:<{width}} = {notation.text(M[r, c], joints)}")
    else:
        for r, rname in enumerate(row_names):
            lines.append(rname)
            for c, cname in enumerate(col_names):
                lines.append(f"  {cname:<{width}} = {notation.text(M[r, c], joints)}")
    return "\n".join(lines)


def matrix_latex(M: sp.Matrix, joints: Sequence[sp.Symbol], name: str) -> str:
    rows = [" & ".join(notation.latex(M[r, c], joints) for c in range(M.cols))
            for r in range(M.rows)]
    body = " \\\\\n  ".join(rows)
    return f"{name} = \\begin{{bmatrix}}\n  {body}\n\\end{{bmatrix}}"


def dumps(obj: object) -> str:
    return json.dumps(obj, indent=2)
