"""Expressions in sines and cosines of joint variables as polynomials modulo s^2 + c^2 = 1.

Each revolute joint variable q_k contributes two ring variables S_k = sin(q_k) and
C_k = cos(q_k); sums of joint angles are expanded first (``expand_trig``). Taking the
remainder by S_k^2 + C_k^2 - 1 with respect to S_k leaves every monomial at most linear in
each S_k: a normal form, so an expression is identically zero exactly when its normal form
expands to 0. Used for Gram matrices J^T J (isotropy, manipulability) and for proving two
symbolic routes equal; never for display simplification of whole matrices.
"""
from __future__ import annotations

import itertools
from collections.abc import Sequence

import sympy as sp


def ring_symbols(q: Sequence[sp.Symbol]) -> tuple[dict[sp.Symbol, sp.Symbol],
                                                  dict[sp.Symbol, sp.Symbol]]:
    """(S, C): q_k -> the symbol standing for sin(q_k), cos(q_k)."""
    S = {qk: sp.Symbol(f"S_{qk.name}", real=True) for qk in q}
    C = {qk: sp.Symbol(f"C_{qk.name}", real=True) for qk in q}
    return S, C


def to_ring(expr: sp.Expr, q: Sequence[sp.Symbol]) -> sp.Expr:
    """``expr`` as a polynomial in S_k, C_k (and whatever else it holds), not yet reduced."""
    S, C = ring_symbols(q)
    e = sp.expand_trig(sp.sympify(expr))
    repl: dict[sp.Expr, sp.Expr] = {}
    for qk in q:
        repl[sp.sin(qk)] = S[qk]
        repl[sp.cos(qk)] = C[qk]
    e = sp.expand(e.xreplace(repl))
    left = [f for f in e.atoms(sp.sin, sp.cos) if f.has(*q)]
    if left:
        raise ValueError(f"cannot write {left[0]} in sines and cosines of single joints")
    return e


def reduce_ring(poly: sp.Expr, q: Sequence[sp.Symbol],
                linear_in: dict[sp.Symbol, str] | None = None) -> sp.Expr:
    """The normal form: remainder by S_k^2 + C_k^2 - 1 in S_k, for every k (or in C_k for the
    joints ``linear_in`` maps to ``"cos"``; either choice is a normal form)."""
    S, C = ring_symbols(q)
    e = sp.expand(poly)
    for qk in q:
        s, c = S[qk], C[qk]
        if linear_in and linear_in.get(qk) == "cos":
            s, c = c, s
        if e.has(s) and sp.degree(e, s) >= 2:
            e = sp.expand(sp.rem(e, s ** 2 + c ** 2 - 1, s))
    return e


def from_ring(poly: sp.Expr, q: Sequence[sp.Symbol]) -> sp.Expr:
    S, C = ring_symbols(q)
    back: dict[sp.Expr, sp.Expr] = {}
    for qk in q:
        back[S[qk]] = sp.sin(qk)
        back[C[qk]] = sp.cos(qk)
    return poly.xreplace(back)


def trig_reduce(expr: sp.Expr, q: Sequence[sp.Symbol]) -> sp.Expr:
    """``expr`` in normal form, written back with sin/cos of single joints."""
    return from_ring(reduce_ring(to_ring(expr, q), q), q)


def is_zero(expr: sp.Expr, q: Sequence[sp.Symbol]) -> bool:
    """True when ``expr`` vanishes identically (given s^2 + c^2 = 1 for every joint)."""
    return reduce_ring(to_ring(expr, q), q) == 0


def trig_factor(expr: sp.Expr, q: Sequence[sp.Symbol], *, max_choices: int = 16) -> sp.Expr:
    """``expr`` factored for a person: sin/cos of single joints, factors like
    ``s3*(a2*c2 + a3*c23)``.

    Which square a normal form keeps decides what factors: s3^2 = 1 - c3^2 can hide a factor
    s3. So every choice of S_k or C_k per joint involved is tried (up to ``max_choices``), the
    result with the fewest operations (then the most factors) wins, and each small factor is
    rewritten with angle sums by ``trigsimp`` (one short scalar at a time, never a matrix)."""
    poly = to_ring(expr, q)
    S, C = ring_symbols(q)
    involved = [qk for qk in q if poly.has(S[qk]) or poly.has(C[qk])]
    best: tuple[tuple[int, int], sp.Expr] | None = None
    for n, choice in enumerate(itertools.product(("sin", "cos"), repeat=len(involved))):
        if n >= max_choices:
            break
        f = sp.factor(reduce_ring(poly, q, dict(zip(involved, choice))))
        readable = sp.Mul(*(_readable_factor(from_ring(a, q)) for a in sp.Mul.make_args(f)))
        key = (sp.count_ops(readable), -len(sp.Mul.make_args(f)))
        if best is None or key < best[0]:
            best = (key, readable)
    assert best is not None
    return best[1]


def _readable_factor(f: sp.Expr) -> sp.Expr:
    base, exp = f.as_base_exp()
    if base.is_Add and sp.count_ops(base) <= 40:
        base = sp.trigsimp(base)
    return base ** exp
