"""Singularity results as people write them: seed notation, positive terms first, the
determinant as a product of its factors."""
from __future__ import annotations

from collections.abc import Callable, Sequence

import sympy as sp

from derive.analysis.singularities.determinant import Determinant
from derive.printing import notation


text = notation.text      # seed notation (s1, c23), signs out of sums
plain = notation.plain    # a string sympy.sympify reads back


def _terms_first_positive(expr: sp.Expr) -> list[sp.Expr]:
    terms = expr.as_ordered_terms() if expr.is_Add else [expr]
    return ([t for t in terms if not t.could_extract_minus_sign()] +
            [t for t in terms if t.could_extract_minus_sign()])


def sum_text(expr: sp.Expr, q: Sequence[sp.Symbol], show: Callable = text) -> str:
    """A sum printed with its positive terms first (c2 + a3*c23 - d4*s23)."""
    out = ""
    for k, t in enumerate(_terms_first_positive(expr)):
        neg = t.could_extract_minus_sign()
        body = show(-t if neg else t, q)
        out += (("-" if neg else "") + body) if k == 0 else ((" - " if neg else " + ") + body)
    return out


def product_text(det: Determinant, q, show: Callable = text, times: str = " * ") -> str:
    parts = []
    number = det.constant
    if number != 1 or not det.factors:
        parts.append(show(number, q) if not number.is_Add else f"({show(number, q)})")
    for f in det.factors:
        body = sum_text(f.expr, q, show)
        if f.expr.is_Add:
            body = f"({body})" if show is text else f"\\left({body}\\right)"
        if f.multiplicity > 1:
            body += f"**{f.multiplicity}" if show is text else f"^{{{f.multiplicity}}}"
        parts.append(body)
    if parts and parts[0] == "-1":
        parts[0:2] = ["-" + parts[1]] if len(parts) > 1 else ["-1"]
    return times.join(parts)
