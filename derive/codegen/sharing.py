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
    """Inside each sum, pull a factor shared by several terms out of them (greedy)."""
    products = {}
    for s, e in zip(names, slots):
        if e.is_Mul:
            products[s] = e

    def factors_of(term: sp.Expr) -> list[sp.Expr]:
        _, fs = _split_mul(term) if term.is_Mul else (1, [term])
        out = []
        for f in fs:
            out.extend(factors_of(products[f]) if f in products else [f])
        return out

    def visit(e: sp.Expr) -> sp.Expr:
        if e.is_Atom:
            return e
        args = [visit(a) for a in e.args]
        if any(a is not b for a, b in zip(args, e.args)):
            e = e.func(*args)
        if not e.is_Add:
            return e
        return _factor_add(e, factors_of)

    return [visit(e) for e in slots]


def _factor_add(e: sp.Expr, factors_of) -> sp.Expr:
    terms = list(e.args)
    split = []
    for t in terms:
        sign, _ = _split_mul(t) if t.is_Mul else (1, [t])
        split.append((sign, factors_of(t)))
    counts: Counter = Counter()
    for _, fs in split:
        counts.update(set(fs))
    best = [(c, f) for f, c in counts.items() if c >= 2]
    if not best:
        return e
    best.sort(key=lambda cf: (-cf[0], _key(cf[1])))
    f = best[0][1]
    inner, rest = [], []
    for (sign, fs), t in zip(split, terms):
        if f in fs:
            fs = list(fs)
            fs.remove(f)
            inner.append(sign * sp.Mul(*fs))
        else:
            rest.append(t)
    # the factored form costs fewer multiplications only if the inner terms do not
    # grow: count the products before and after
    before = sum(max(len(fs) - 1, 0) for _, fs in split if f in fs)
    after = 1 + sum(max(len(fs) - 2, 0) for _, fs in split if f in fs)
    own = sum(max(len(_split_mul(t)[1]) - 1, 0) if t.is_Mul else 0
              for t in terms if f in factors_of(t))
    if after >= min(before, own):
        return e
    inner_sum = _factor_add(sp.Add(*inner), factors_of) if len(inner) > 1 else inner[0]
    return sp.Add(f * inner_sum, *rest)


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
