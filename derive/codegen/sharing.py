"""Operation sharing after sympy's CSE: what ``sympy.cse`` leaves on the table.

``sympy.cse`` shares whole repeated subtrees. Straight-line kinematics code also repeats
*parts* of products and sums: ``0.05*s5`` inside ``0.05*s23*s5``, ``c23*t10 - t9`` inside
``c23*t10 - 0.4318*s2 - t9``. These passes, applied to the whole program of one function,
remove them greedily:

* :func:`inline_negations`: a temporary ``t = -x`` is replaced by ``-x`` at its uses, where
  the sign folds into a subtraction;
* :func:`share_pairs`: the pair of factors (or of signed terms) occurring in the most
  products (sums) becomes one temporary, repeated until no pair occurs twice; a numeric
  coefficient is a factor like any other;
* :func:`factor_sums`: ``a*f + b*f`` becomes ``f*(a + b)`` inside one sum, looking through
  temporaries that are plain products.

Each pass keeps the program's value exactly (same operations up to association; the
numeric checks in ``derive verify`` measure the rounding). Evaluation order is restored by
:func:`ordered`.
"""
from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Iterator

import sympy as sp

from derive.codegen.opcount import count_ops

Slots = list[sp.Expr]          # temps' expressions followed by the outputs'


def _split_mul(m: sp.Expr) -> tuple[int, list[sp.Expr]]:
    """sign and factors of a product; a numeric coefficient other than +-1 is a factor."""
    coeff, rest = m.as_coeff_mul()
    sign = -1 if coeff < 0 else 1
    factors = list(rest)
    if abs(coeff) != 1:
        factors.append(abs(coeff))
    return sign, factors


def _split_term(t: sp.Expr) -> tuple[int, sp.Expr]:
    coeff, _ = t.as_coeff_Mul()
    return (-1, -t) if coeff < 0 else (1, t)


def _key(e: sp.Expr):
    return sp.default_sort_key(e)


def inline_negations(names: list[sp.Symbol], slots: Slots) -> tuple[list[sp.Symbol], Slots]:
    """Drop temporaries that only negate another value."""
    n = len(names)
    keep_names, keep_slots = [], []
    mapping: dict[sp.Symbol, sp.Expr] = {}
    for i, e in enumerate(slots):
        e = e.xreplace(mapping) if mapping else e
        if i < n:
            coeff, rest = e.as_coeff_Mul()
            if coeff == -1 and (rest.is_Symbol or rest.is_Number):
                mapping[names[i]] = e
                continue
            keep_names.append(names[i])
        keep_slots.append(e)
    return keep_names, keep_slots


def _muls(e: sp.Expr) -> Iterator[sp.Expr]:
    for node in sp.preorder_traversal(e):
        if node.is_Mul:
            yield node


def _adds(e: sp.Expr) -> Iterator[sp.Expr]:
    for node in sp.preorder_traversal(e):
        if node.is_Add:
            yield node


def _mul_pairs(m: sp.Expr):
    """((x, y), sign): x*y occurs in m, and m = sign*|...|."""
    sign, factors = _split_mul(m)
    uniq = sorted(set(factors), key=_key)
    for pair in itertools.combinations(uniq, 2):
        yield pair, sign


def _add_pairs(a: sp.Expr):
    """((a, b, rel), sa): sa*(a + rel*b) occurs in the sum."""
    terms = sorted((_split_term(t) for t in a.args), key=lambda st: _key(st[1]))
    for (sa, ca), (sb, cb) in itertools.combinations(terms, 2):
        yield (ca, cb, sa * sb), sa


def share_pairs(names: list[sp.Symbol], slots: Slots, fresh, kind: str
                ) -> tuple[list[sp.Symbol], Slots]:
    """Greedy pair extraction for products (``kind="mul"``) or sums (``"add"``)."""
    names, slots = list(names), list(slots)
    while True:
        counts: Counter = Counter()
        signs: Counter = Counter()          # occurrences whose pair enters negated
        defined: dict[tuple, tuple[sp.Symbol, int]] = {}
        for i, e in enumerate(slots):
            top = i < len(names)
            nodes = _muls(e) if kind == "mul" else _adds(e)
            for node in nodes:
                pairs = list(_mul_pairs(node) if kind == "mul" else _add_pairs(node))
                if top and node is e and len(pairs) == 1:
                    # t = sign*(pair) already exists
                    defined[pairs[0][0]] = (names[i], pairs[0][1])
                    continue
                counts.update(p for p, _ in pairs)
                signs.update(p for p, sg in pairs if sg < 0)
        # reusing an existing temporary gains every occurrence, a new one all but one
        ranked = [(c - (0 if p in defined else 1), p) for p, c in counts.items()]
        ranked = [(g, p) for g, p in ranked if g >= 1]
        if not ranked:
            return names, slots
        ranked.sort(key=lambda gp: (-gp[0], [_key(x) for x in gp[1][:2]], gp[1][2:]))
        # one round applies every pair that shares no element with a better one, so the
        # counts of all of them are still exact
        chosen, used = [], set()
        for _, pair in ranked:
            elems = set(pair[:2])
            if elems & used:
                continue
            used |= elems
            if pair in defined:
                sym, sign = defined[pair]
                new = None
            else:
                sym, sign = next(fresh), 1
                new = (pair[0] * pair[1]) if kind == "mul" else (pair[0] + pair[2] * pair[1])
                if kind == "add" and 2 * signs[pair] > counts[pair]:
                    sign, new = -1, -new     # most uses subtract it: store the negation
            chosen.append((pair, sym, sign, new))
        rewriters = [(_mul_rewriter(pair, sign * sym) if kind == "mul"
                      else _add_rewriter(pair, sign * sym), sym)
                     for pair, sym, sign, _ in chosen]
        changed = False
        for i, e in enumerate(slots):
            own = names[i] if i < len(names) else None
            fs = [f for f, sym in rewriters if sym != own]
            new_e = _rewrite(e, lambda x: _apply_all(x, fs))
            changed |= new_e != e
            slots[i] = new_e
        for pair, sym, sign, new in chosen:
            if new is not None:
                names.append(sym)
                slots.insert(len(names) - 1, new)
        if not changed:          # nothing to gain (should not happen); avoid looping
            return names, slots


def _apply_all(e: sp.Expr, fs) -> sp.Expr:
    for f in fs:
        e = f(e)
    return e


def _rewrite(e: sp.Expr, f) -> sp.Expr:
    if e.is_Atom:
        return e
    args = [_rewrite(a, f) for a in e.args]
    if any(a is not b for a, b in zip(args, e.args)):
        e = e.func(*args)
    return f(e)


def _mul_rewriter(pair, sym):
    x, y = pair

    def f(e: sp.Expr) -> sp.Expr:
        if not e.is_Mul:
            return e
        sign, factors = _split_mul(e)
        if x not in factors or y not in factors:
            return e
        factors.remove(x)
        factors.remove(y)
        return sign * sp.Mul(sym, *factors)
    return f


def _add_rewriter(pair, sym):
    a, b, rel = pair

    def f(e: sp.Expr) -> sp.Expr:
        if not e.is_Add:
            return e
        terms = [_split_term(t) for t in e.args]
        ia = next((k for k, (s, c) in enumerate(terms) if c == a), None)
        ib = next((k for k, (s, c) in enumerate(terms) if c == b), None)
        if ia is None or ib is None or terms[ia][0] * terms[ib][0] != rel:
            return e
        sign = terms[ia][0]
        rest = [s * c for k, (s, c) in enumerate(terms) if k not in (ia, ib)]
        return sp.Add(sign * sym, *rest)
    return f


def factor_sums(names: list[sp.Symbol], slots: Slots) -> Slots:
    """Inside each sum, pull out the factor shared by several terms that saves the most
    operations, counted exactly; a factor may sit inside a temporary that is a product
    (``t1 = s4*t0`` lets ``t0`` be pulled out of ``c1*t1``)."""
    products = {s: e for s, e in zip(names, slots) if e.is_Mul}

    def visit(e: sp.Expr) -> sp.Expr:
        if e.is_Atom:
            return e
        args = [visit(a) for a in e.args]
        if any(a is not b for a, b in zip(args, e.args)):
            e = e.func(*args)
        return _factor_add(e, products) if e.is_Add else e

    return [visit(e) for e in slots]


def _cost(e: sp.Expr) -> int:
    return count_ops(e).arithmetic


def _direct_factors(t: sp.Expr) -> tuple[int, list[sp.Expr]]:
    return _split_mul(t) if t.is_Mul else (1, [t])


def _all_factors(t: sp.Expr, products: dict, depth: int = 0) -> set[sp.Expr]:
    _, fs = _direct_factors(t)
    out = set(fs)
    if depth < 4:
        for f in fs:
            if f in products:
                out |= _all_factors(products[f], products, depth + 1)
    return out


def _divide(t: sp.Expr, f: sp.Expr, products: dict, depth: int = 0) -> sp.Expr | None:
    """t / f when f is a factor of t or of a product temporary in t, else None."""
    sign, fs = _direct_factors(t)
    if f in fs:
        fs.remove(f)
        return sign * sp.Mul(*fs)
    if depth < 4:
        for i, g in enumerate(fs):
            if g in products:
                q = _divide(products[g], f, products, depth + 1)
                if q is not None:
                    fs[i] = q
                    return sign * sp.Mul(*fs)
    return None


def _factor_add(e: sp.Expr, products: dict) -> sp.Expr:
    terms = list(e.args)
    if len(terms) < 2:
        return e
    counts: Counter = Counter()
    for t in terms:
        counts.update(_all_factors(t, products))
    candidates = sorted((f for f, c in counts.items() if c >= 2 and not f == 1), key=_key)
    if not candidates:
        return e
    base = _cost(e)
    best: tuple[int, sp.Expr] | None = None
    for f in candidates:
        inner, rest = [], []
        for t in terms:
            q = _divide(t, f, products)
            if q is None:
                rest.append(t)
            else:
                inner.append(q)
        if len(inner) < 2:
            continue
        inner_sum = _factor_add(sp.Add(*inner), products)
        new = sp.Add(f * inner_sum, *rest)
        gain = base - _cost(new)
        if gain >= 0 and (best is None or gain > best[0]):
            best = (gain, new)
    return best[1] if best else e


def ordered(names: list[sp.Symbol], slots: Slots) -> tuple[list[sp.Symbol], Slots]:
    """Temporaries in an order where each is defined before use (stable otherwise)."""
    n = len(names)
    index = {s: i for i, s in enumerate(names)}
    deps = [[index[x] for x in slots[i].free_symbols if x in index] for i in range(n)]
    done: list[int] = []
    seen = set()

    def visit(i: int) -> None:
        if i in seen:
            return
        seen.add(i)
        for d in sorted(deps[i]):
            visit(d)
        done.append(i)

    for i in range(n):
        visit(i)
    return [names[i] for i in done], [slots[i] for i in done] + slots[n:]


def drop_unused(names: list[sp.Symbol], slots: Slots) -> tuple[list[sp.Symbol], Slots]:
    n = len(names)
    used: set[sp.Symbol] = set()
    for e in slots[n:]:
        used |= e.free_symbols
    keep = [False] * n
    for i in range(n - 1, -1, -1):
        if names[i] in used:
            keep[i] = True
            used |= slots[i].free_symbols
    return ([s for s, k in zip(names, keep) if k],
            [e for e, k in zip(slots[:n], keep) if k] + slots[n:])
