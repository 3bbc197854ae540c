"""The trig ring for closed chains: s^2 + c^2 = 1 reduction and readable factors.

Loop-closure equations built from distances (|B - A|^2 - L^2) are polynomials in the sines and
cosines of the variables. Expanding and rewriting sin(x)^2 as 1 - cos(x)^2 gives the normal form
in the ring R[s, c]/(s^2 + c^2 - 1) (degree at most one in every sine), which is how the seeds
write them. Factors of determinants get sums of products folded back into sines and cosines of
sums (``s1*c2 + c1*s2`` -> ``sin(theta1 + theta2)``) one small factor at a time.
"""
from __future__ import annotations

import random

import sympy as sp
from sympy.simplify.fu import TR10i

# Factors larger than this (sympy op count) are printed as they are.
FOLD_LIMIT = 400


def reduce_pythagorean(expr: sp.Expr) -> sp.Expr:
    """Expanded ``expr`` with every sin(x)^k, k >= 2, rewritten through 1 - cos(x)^2."""
    e = sp.expand(expr)
    powers = {p for p in e.atoms(sp.Pow)
              if isinstance(p.base, sp.sin) and p.exp.is_Integer and p.exp >= 2}
    if not powers:
        return e
    rep = {p: sp.sin(p.base.args[0]) ** (int(p.exp) % 2)
           * (1 - sp.cos(p.base.args[0]) ** 2) ** (int(p.exp) // 2) for p in powers}
    return sp.expand(e.xreplace(rep))


def ring_normal(expr: sp.Expr) -> sp.Expr:
    """The normal form in R[s_i, c_i]/(s_i^2 + c_i^2 - 1) over the single variables: sines and
    cosines of sums expanded first. Two expressions are equal as functions iff their normal
    forms are (for polynomials in sines and cosines of the variables)."""
    return reduce_pythagorean(sp.expand_trig(expr))


def fold(expr: sp.Expr) -> sp.Expr:
    """A small sum of products of sines and cosines folded into functions of sums."""
    if not expr.has(sp.sin, sp.cos) or sp.count_ops(expr) > FOLD_LIMIT:
        return expr
    folded = TR10i(expr)
    return folded if sp.count_ops(folded) <= sp.count_ops(expr) else expr


def factor_list(expr: sp.Expr) -> tuple[sp.Expr, list[tuple[sp.Expr, int]]]:
    """(constant, [(factor, multiplicity)]) of ``expr`` in the trig ring.

    The multiplicative pieces ``expr`` already has (``l1*l2*(a11*a22 + a12*a21)``, as a sparse
    determinant expansion gives them) are factored one at a time in the ring normal form
    (:func:`ring_normal`, sines and cosines of sums expanded). A
    piece that stays irreducible keeps its own printed shape, so ``a11*a22*a33 + a12*a23*a31``
    is not replaced by its expansion; the other factors are folded (``s1*c2 + c1*s2`` ->
    ``sin(theta1 + theta2)``) when that makes them smaller. Factors without symbols go into
    the constant; a factor and its negative count as one."""
    const: sp.Expr = sp.Integer(1)
    found: list[list] = []                 # [factor f, shown = scale * f, multiplicity, scale]
    for piece in sp.Mul.make_args(sp.factor_terms(expr)):
        base, exp = piece.as_base_exp()
        if not exp.is_Integer or int(exp) < 1:
            base, exp = piece, sp.Integer(1)
        k = int(exp)
        if not base.free_symbols:
            const *= base ** k
            continue
        reduced = ring_normal(base)
        if reduced == 0:
            return sp.Integer(0), []
        c, facs = sp.factor_list(reduced)
        const *= c ** k
        single = len(facs) == 1 and facs[0][1] == 1
        for f, j in facs:
            if not f.free_symbols:
                const *= f ** (j * k)
                continue
            for entry in found:
                rel = sign_relation(entry[0], f)
                if rel:
                    entry[2] += j * k
                    const *= rel ** (j * k)
                    break
            else:
                if single and isinstance(base, sp.Add):
                    found.append([f, fold(base), j * k, c])     # base = c * f
                else:
                    found.append([f, fold(f), j * k, sp.Integer(1)])
    out: list[tuple[sp.Expr, int]] = []
    for _, shown, k, scale in found:
        const = const / scale ** k
        if shown.could_extract_minus_sign():
            shown = -shown
            if k % 2:
                const = -const
        out.append((shown, k))
    out.sort(key=lambda fk: (sp.count_ops(fk[0]), sp.default_sort_key(fk[0])))
    return const, out


def sparse_det(M: sp.Matrix) -> sp.Expr:
    """det M by cofactor expansion along the sparsest row or column, nothing multiplied out:
    the shape a person writes (a11*a22*a33 + a12*a23*a31 for a cyclic 3 x 3)."""
    n = M.rows
    if n == 0:
        return sp.Integer(1)
    if n == 1:
        return M[0, 0]
    lines = [(sum(1 for c in range(n) if M[r, c] == 0), "row", r) for r in range(n)]
    lines += [(sum(1 for r in range(n) if M[r, c] == 0), "col", c) for c in range(n)]
    _, kind, k = max(lines, key=lambda t: (t[0], t[1] == "row", -t[2]))
    terms = []
    for j in range(n):
        r, c = (k, j) if kind == "row" else (j, k)
        if M[r, c] == 0:
            continue
        minor = M.copy()
        minor.row_del(r)
        minor.col_del(c)
        sign = -1 if (r + c) % 2 else 1
        terms.append(sign * M[r, c] * sparse_det(minor))
    return sp.Add(*terms) if terms else sp.Integer(0)


def sparse_adjugate(M: sp.Matrix) -> sp.Matrix:
    """adj M from cofactors, each a :func:`sparse_det`: adj(M) M = det(M) I."""
    n = M.rows

    def cofactor(i: int, j: int) -> sp.Expr:
        minor = M.copy()
        minor.row_del(i)
        minor.col_del(j)
        return (-1) ** (i + j) * sparse_det(minor)
    return sp.Matrix(n, n, lambda r, c: cofactor(c, r))


def factor_det(M: sp.Matrix) -> tuple[sp.Expr, list[tuple[sp.Expr, int]]]:
    """det M factored: entries with their common factors pulled out, expanded along the
    sparsity pattern, then factored piece by piece in the trig ring."""
    return factor_list(sparse_det(M.applyfunc(sp.factor_terms)))


def sign_relation(g: sp.Expr, h: sp.Expr) -> int:
    """1 if g = h, -1 if g = -h (as functions), else 0. A numeric look at two random points
    rules most pairs out before the ring normal forms are compared."""
    if g.free_symbols != h.free_symbols:
        return 0
    rng = random.Random(0)
    symbols = sorted(g.free_symbols, key=sp.default_sort_key)
    for _ in range(2):
        point = {x: sp.Float(rng.uniform(0.3, 1.3)) for x in symbols}
        a, b = complex(g.evalf(subs=point)), complex(h.evalf(subs=point))
        if abs(a - b) > 1e-9 * (1 + abs(a)) and abs(a + b) > 1e-9 * (1 + abs(a)):
            return 0
    if ring_normal(g - h) == 0:
        return 1
    return -1 if ring_normal(g + h) == 0 else 0


def quotient(num: tuple[sp.Expr, list[tuple[sp.Expr, int]]],
             den: tuple[sp.Expr, list[tuple[sp.Expr, int]]]) -> sp.Expr:
    """num / den with the factors they share (up to sign) cancelled."""
    c = num[0] / den[0]
    top = list(num[1])
    bottom = [list(fk) for fk in den[1]]
    kept = []
    for g, k in top:
        for entry in bottom:
            h, j = entry
            if j == 0:
                continue
            rel = sign_relation(g, h)
            if rel:
                used = min(k, j)
                c *= rel ** used
                entry[1] -= used
                k -= used
            if k == 0:
                break
        if k:
            kept.append((g, k))
    return product(c, kept) / product(sp.Integer(1), [(h, j) for h, j in bottom if j])


def product(const: sp.Expr, factors: list[tuple[sp.Expr, int]]) -> sp.Expr:
    out = const
    for f, k in factors:
        out = out * f ** k
    return out
