"""Printing closed-chain expressions in the seeds' notation (s1 = sin(theta1), c12 = ...).

The short form needs one numbering: it is used when the revolute variables' names end in
distinct numbers (theta1, theta2, theta3 of the 3-RPS). Where two variables share a number
(theta1 and phi1 of the four-bar) sines and cosines print in full, so nothing is ambiguous.
"""
from __future__ import annotations

import re

import sympy as sp

from derive.printing import notation
from derive.spec.closed import ClosedChainSpec

_SUFFIX = re.compile(r"[A-Za-z_]+?(\d+)\Z")


def numbered_angles(spec: ClosedChainSpec) -> list[sp.Symbol]:
    """Symbols at index k - 1 for the revolute variable numbered k, or [] when the numbering
    is ambiguous or absent."""
    numbered: dict[int, sp.Symbol] = {}
    for v in spec.variables:
        if v.type != "revolute":
            continue
        m = _SUFFIX.match(v.name)
        if m is None:
            continue
        k = int(m.group(1))
        if k == 0 or k in numbered:
            return []
        numbered[k] = v.symbol
    if not numbered:
        return []
    top = max(numbered)
    return [numbered.get(k, sp.Dummy()) for k in range(1, top + 1)]


def legend(spec: ClosedChainSpec) -> str:
    angles = [s for s in numbered_angles(spec) if not isinstance(s, sp.Dummy)]
    if not angles:
        return "notation: sines and cosines written in full"
    first = angles[0].name
    k1 = _SUFFIX.match(first).group(1)  # type: ignore[union-attr]
    example = ""
    if len(angles) > 1:
        second = angles[1].name
        k2 = _SUFFIX.match(second).group(1)  # type: ignore[union-attr]
        example = f", c{k1}{k2} = cos({first} + {second})"
    return f"notation: s{k1} = sin({first}){example}"


def text(expr: sp.Expr, spec: ClosedChainSpec) -> str:
    return notation.text(expr, numbered_angles(spec))


def latex(expr: sp.Expr, spec: ClosedChainSpec) -> str:
    return notation.latex(expr, numbered_angles(spec))
