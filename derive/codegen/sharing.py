"""The op-count optimiser: common subexpressions, common factors and shared parts of sums and
products, over the hash-consed :class:`~derive.codegen.dag.Dag`.

Hash-consing alone eliminates every repeated subtree (CSE across all outputs of a
function). Straight-line kinematics code also repeats *parts* of products and sums
(``0.05*s5`` inside ``0.05*s23*s5``, ``c23*t10 - t9`` inside ``c23*t10 - 0.4318*s2 - t9``)
and sums whose terms share a factor. Three passes rewrite the DAG bottom-up, each in one
sweep over its live nodes:

* :func:`factor_sums`: inside each sum, the factor shared by several terms whose extraction
  saves the most operations (counted exactly on the sum's inline tree, shared nodes free) is
  pulled out, ``a*f + b*f -> f*(a + b)``, recursively inside the new inner sum, within a
  work budget per sum (:class:`_Factoring`); a factor may sit inside a factor that is itself
  a product;
* :func:`share_pairs` (``"mul"``): the pair of factors occurring in the most products
  becomes one node, every non-overlapping best pair per round, until no pair occurs twice;
  a numeric coefficient is a factor like any other;
* :func:`share_pairs` (``"add"``): the same for pairs of signed terms in sums.

:func:`optimise` alternates them until a round saves nothing and keeps the cheapest DAG seen.
Every rewrite keeps the value exactly (same operations up to association and distribution;
``derive verify`` measures the rounding). Pair sharing, flattening, powers and
distribution are one sweep over the live DAG each; the factoring search's work is bounded
per sum (``benchmarks/bench_optimiser.py`` measures it against the DAG); nothing rebuilds
sympy trees until the final program is printed.
"""
from __future__ import annotations

import heapq
from bisect import bisect_left
from collections.abc import Callable, Sequence

from derive.codegen.dag import Dag, Signed

Roots = list[Signed]
LOOK_THROUGH = 4          # how deep a factor is looked for inside product factors
BIG_SUM = 8               # terms from which factoring a sum keeps per-term trees and extractions
EXACT_WORK = 64           # terms of the sums the exact search may factor per term of a top sum
LIMITED_FROM = 40         # terms from which a top sum is factored one level deep at once
WORK: dict[str, int] = {"exact": 0, "limited": 0}   # terms of the sums factored, by mode
# (benchmarks/bench_optimiser.py)


def memoised(fn: Callable[..., Roots]) -> Callable[..., Roots]:
    """A pass remembered in ``dag.memo`` by its arguments and the roots it was given.
    Strategies often reach the same state (a variant that changes nothing on this function,
    two greedy tie orders that agree), and a pass is a function of the DAG and its roots;
    the DAG only grows, so an answer stays valid. The caller gets a copy. A lone root that
    is a square root or a function is answered from the pass over its argument
    (:func:`_unwrapped`)."""
    name = fn.__name__

    def wrapper(dag: Dag, roots: Sequence[Signed], *args) -> Roots:
        key = (name, args, tuple(roots))
        got = dag.memo.get(key)
        if got is None:
            inner = _unwrapped(dag, roots)
            got = dag.memo[key] = tuple(
                fn(dag, roots, *args) if inner is None else
                _wrapped(dag, roots[0], wrapper(dag, [(inner, 1)], *args)[0]))
        return list(got)
    wrapper.__name__ = name
    wrapper.__doc__ = fn.__doc__
    wrapper.__wrapped__ = fn
    return wrapper


UNWRAP = True             # off only to test the plain computation


def _unwrapped(dag: Dag, roots: Sequence[Signed]) -> int | None:
    """The argument of ``roots``' only node when that node is a square root or a function
    (Abs). Every pass rewrites such an argument exactly as it would as a root of its own:
    the argument has one use either way (so no node's sharing changes), the wrapper is the
    newest live node (so it is rebuilt last, after every node the argument's pass makes)
    and no pass rewrites the wrapper itself. So the pass over the argument, often in the
    memo already, answers for the wrapper: ``manipulability`` is ``sqrt(det_jjt)``,
    optimised in det_jjt's DAG after it."""
    if len(roots) != 1 or not UNWRAP:
        return None
    n = roots[0][0]
    k = dag.kind[n]
    if k == "sqrt":
        return dag.data[n]
    if k == "fn":
        return dag.data[n][1]
    return None


def _wrapped(dag: Dag, root: Signed, inner: Signed) -> Roots:
    """``root`` rebuilt around its argument as rewritten to ``inner`` (:func:`rebuilt`)."""
    n, s = root
    m, ms = rebuilt(dag, n, {dag.kids[n][0]: inner})
    return [(m, s * ms)]


def rebuilt(dag: Dag, n: int, new: dict[int, Signed]) -> Signed:
    """Node n built again from its children as rewritten in ``new``: n itself when no child
    changed (every node is interned in canonical form), except a negation, which becomes a
    sign on its edge."""
    k = dag.kind[n]
    if k != "neg":
        for c in dag.kids[n]:
            m, s = new[c]
            if m != c or s != 1:
                break
        else:
            return n, 1
    d = dag.data[n]
    if k == "add":
        return dag.add([(new[c][0], s * new[c][1]) for c, s in d])
    if k == "mul":
        return dag.mul([(new[c], e) for c, e in d])
    if k == "sqrt":
        return dag.sqrt(new[d])
    if k == "neg":
        return new[d][0], -new[d][1]
    if k == "fn":
        return dag.fn(d[0], new[d[1]])
    return n, 1


def rebuild(dag: Dag, roots: Sequence[Signed],
            transform: Callable[[Signed], Signed]) -> Roots:
    """Every live node rebuilt from its rewritten children, children first, then passed
    through ``transform``; the roots as rewritten."""
    new: dict[int, Signed] = {}
    for n in dag.live(roots)[0]:
        n2, s2 = rebuilt(dag, n, new)
        t2, ts = transform((n2, 1))
        new[n] = (t2, ts * s2)
    return [(new[n][0], s * new[n][1]) for n, s in roots]


@memoised
def flatten(dag: Dag, roots: Sequence[Signed]) -> Roots:
    """Products inside products and sums inside sums merged where the inner one has no
    other use (as the printed code would write them), so every pass sees all of a node's
    factors or terms at once."""
    nodes, refs = dag.live(roots)
    new: dict[int, Signed] = {}
    for n in nodes:
        k = dag.kind[n]
        if k == "mul":
            entries: list[tuple[Signed, int]] = []
            sign = 1
            for c, e in dag.data[n]:
                m, ms = new[c]
                if e == 1 and refs[c] == 1 and dag.kind[c] == "mul" and dag.kind[m] == "mul":
                    sign *= ms
                    entries.extend(((x, 1), ex) for x, ex in dag.data[m])
                else:
                    entries.append(((m, ms), e))
            m, ms = dag.mul(entries)
            new[n] = (m, ms * sign)
        elif k == "add":
            terms: list[Signed] = []
            for c, sg in dag.data[n]:
                m, ms = new[c]
                if refs[c] == 1 and dag.kind[c] == "add" and dag.kind[m] == "add":
                    terms.extend((x, sg * ms * sx) for x, sx in dag.data[m])
                else:
                    terms.append((m, sg * ms))
            new[n] = dag.add(terms)
        else:
            new[n] = rebuilt(dag, n, new)
    return [(new[n][0], s * new[n][1]) for n, s in roots]


EXPAND_LIMIT = 64         # most terms a sum may grow to when products are distributed


@memoised
def distribute(dag: Dag, roots: Sequence[Signed], limit: int = EXPAND_LIMIT) -> Roots:
    """Products of unshared sums multiplied out (``a*(b + c) -> a*b + a*c``) while the sum
    stays within ``limit`` terms, so that factoring starts again from the flat polynomial
    and may choose other factors than the derivation's nesting did."""
    nodes, refs = dag.live(roots)
    new: dict[int, Signed] = {}
    fresh = set()                                  # nodes made here, unshared

    def inline(m: int, c: int | None) -> bool:
        return m in fresh or (c is not None and refs.get(c, 0) == 1)

    for n in nodes:
        k = dag.kind[n]
        if k == "add":
            terms: list[Signed] = []
            for c, sg in dag.data[n]:
                m, ms = new[c]
                if dag.kind[m] == "add" and inline(m, c):
                    terms.extend((x, sg * ms * sx) for x, sx in dag.data[m])
                else:
                    terms.append((m, sg * ms))
            out = dag.add(terms)
        elif k == "mul":
            sign, plain, sums = 1, [], []
            for c, e in dag.data[n]:
                m, ms = new[c]
                sign *= ms if e % 2 else 1
                if e == 1 and dag.kind[m] == "add" and inline(m, c):
                    sums.append(list(dag.data[m]))
                elif e == 1 and dag.kind[m] == "mul" and inline(m, c):
                    plain.extend(dag.data[m])
                else:
                    plain.append((m, e))
            size = 1
            for t in sums:
                size *= len(t)
            if not sums or size > limit:
                out = dag.mul([((m, 1), e) for m, e in plain]
                              + [(dag.add(t), 1) for t in sums])
            else:
                combos: list[tuple[list[tuple[int, int]], int]] = [(plain, 1)]
                for t in sums:
                    combos = [(es + _entries(dag, x, inline(x, x)), cs * sx)
                              for es, cs in combos for x, sx in t]
                parts = []
                for es, cs in combos:
                    m, ms = dag.mul([((x, 1), e) for x, e in es])
                    fresh.add(m)
                    parts.append((m, cs * ms))
                out = dag.add(parts)
            out = (out[0], out[1] * sign)
        else:
            out = rebuilt(dag, n, new)
        if out[0] not in refs:
            fresh.add(out[0])
        new[n] = out
    return [(new[n][0], s * new[n][1]) for n, s in roots]


def _entries(dag: Dag, x: int, unshared: bool) -> list[tuple[int, int]]:
    """x as the entries it contributes to a product: its own factors when it is an
    unshared product."""
    return list(dag.data[x]) if unshared and dag.kind[x] == "mul" else [(x, 1)]


# -- factoring sums ----------------------------------------------------------------------------
class _OverBudget(Exception):
    """The exact factoring of a top sum needs more work than its budget."""


class _Factoring:
    """One factoring pass. How a sum is factored depends on the DAG and on which nodes are
    shared in the pass's roots (they are paid for elsewhere, so :meth:`tree_cost` counts them
    as free), and only on whether the nodes that cost looked at are shared. So each answer
    is kept in the DAG's memo with those nodes and the ones among them that were shared:
    a later pass (another round, another strategy) where the same nodes are shared reuses
    it instead of trying every candidate factor again.

    The exact search costs every candidate factor by factoring its inner sum the same way,
    recursively, and that grows faster than the sum: a top sum (one the pass meets, not an
    inner sum) gets :data:`EXACT_WORK` times its terms of work (terms of the sums it
    factors, memo answers free). Beyond that, or from :data:`LIMITED_FROM` terms on, it is
    factored *one level deep*: each candidate is costed with its inner sum as it stands
    (whose terms count half an operation each that they may still save), the winner's inner
    sum is then factored the same way. Answers are kept by mode."""

    def __init__(self, dag: Dag, roots: Sequence[Signed]) -> None:
        self.dag = dag
        _, refs = dag.live(roots)
        self.shared = {n for n, r in refs.items() if r >= 2}
        self.memo: dict = {}      # sum -> exact answer, (sum, depth) -> one of that depth
        self.budget: int | None = None    # work the top sum in progress may still do
        self.looked: list[set[int]] = []      # per _factor call in progress: nodes looked at
        # (factor, the terms holding it) -> (the factor times their factored quotients,
        # the nodes that factoring looked at): a big sum factored again after an extraction
        # meets most of its candidates again
        self.extracted: dict[tuple, tuple[Signed, frozenset[int]]] = {}
        self._factor_sets: dict[int, frozenset[tuple[int, int]]] = \
            dag.memo.setdefault(("factor sets",), {})
        self._quotients: dict[tuple[int, tuple[int, int]], Signed] = \
            dag.memo.setdefault(("quotients",), {})

    def tree_cost(self, roots: Sequence[Signed]) -> int:
        """Ops of the inline trees under ``roots``; nodes shared before the pass are paid.
        Leaves cost nothing and have no children, so whether one is shared changes no cost:
        only the other children are walked and looked at."""
        ops, branches, shared = self.dag.ops, self.dag.branches, self.shared
        stack = [n for n, _ in roots]
        seen = set(stack)
        looked = self.looked[-1]
        total = 0
        while stack:
            n = stack.pop()
            total += ops[n]
            ks = branches[n]
            if ks:
                looked.update(ks)        # every such child is looked at (shared or not)
                for c in ks:
                    if c not in seen and c not in shared:
                        seen.add(c)
                        stack.append(c)
        return total

    def factors(self, t: int, depth: int = 0) -> list[tuple[int, int]]:
        """(node, +1) for every factor of t, (node, -1) for every divisor, looking into
        product factors."""
        dag = self.dag
        if dag.kind[t] != "mul":
            return [(t, 1)]
        out = []
        for c, e in dag.data[t]:
            out.append((c, 1 if e > 0 else -1))
            if depth < LOOK_THROUGH and e == 1 and dag.kind[c] == "mul":
                out.extend(self.factors(c, depth + 1))
        return out

    def factor_set(self, t: int) -> frozenset[tuple[int, int]]:
        """The distinct :meth:`factors` of t (memoised in the DAG)."""
        got = self._factor_sets.get(t)
        if got is None:
            got = self._factor_sets[t] = frozenset(self.factors(t))
        return got

    def quotient(self, t: int, f: tuple[int, int]) -> Signed:
        """t / f for a factor f of t, or for f = t (memoised in the DAG: a term is divided
        the same way wherever it occurs)."""
        key = (t, f)
        got = self._quotients.get(key)
        if got is None:
            got = self.divide(t, f)
            assert got is not None
            self._quotients[key] = got
        return got

    def divide(self, t: int, f: tuple[int, int], depth: int = 0) -> Signed | None:
        """t / f (t * c for a divisor f = (c, -1)) when f is a factor of t or of a product
        factor of t, else None."""
        dag = self.dag
        node, direction = f
        if t == node and direction > 0:
            return dag.num(1)
        if dag.kind[t] != "mul":
            return None
        entries = dag.data[t]
        i = bisect_left(dag.kids[t], node)      # entries are sorted by child
        if i < len(entries) and entries[i][0] == node and entries[i][1] * direction > 0:
            return dag.reduced(t, i, entries[i][1] - direction)
        if depth < LOOK_THROUGH:
            for i, (c, e) in enumerate(entries):
                # a product factor without f anywhere within reach cannot give it
                if e == 1 and dag.kind[c] == "mul" and f in self.factor_set(c):
                    q = self.divide(c, f, depth + 1)
                    if q is not None:
                        return dag.replaced(t, i, q)
        return None

    def sum(self, sn: Signed, depth: int | None = None) -> Signed:
        """Sum sn factored: exactly (``depth`` None) or with every candidate's inner sum
        factored ``depth - 1`` levels deep (0: as it stands)."""
        if depth is None and not self.looked and self.budget is None:
            return self._top(sn)
        got, looked = self._sum(sn, depth)
        if self.looked:
            self.looked[-1].update(looked)
        return got

    def _top(self, sn: Signed) -> Signed:
        """A sum the pass meets: exactly within its budget, else one level deep. A sum
        once over budget is factored one level deep at once in every later pass."""
        n = sn[0]
        dag = self.dag
        if dag.kind[n] != "add" or n in self.memo:
            return self._sum(sn)[0]
        over = dag.memo.setdefault(("over budget",), set())
        size = len(dag.data[n])
        if n not in over and size < LIMITED_FROM:
            self.budget = EXACT_WORK * size
            try:
                return self._sum(sn)[0]
            except _OverBudget:
                over.add(n)
            finally:
                self.budget = None
        return self._sum(sn, 1)[0]

    def _sum(self, sn: Signed, depth: int | None = None) -> tuple[Signed, frozenset[int]]:
        """The factored sum and the nodes its factoring looked at. A sum factored ``depth``
        levels deep takes the exact answer where there is one."""
        n, s = sn
        if self.dag.kind[n] != "add" or depth == 0:
            return sn, frozenset()
        got = self.memo.get(n)
        if got is None:
            if depth is None:
                got = self.memo[n] = self._recalled(n, None) or self._factored(n, None)
            else:
                got = self.memo.get((n, depth))
                if got is None:
                    got = self._recalled(n, None)
                    if got is not None:
                        self.memo[n] = got
                    else:
                        got = self.memo[(n, depth)] = self._recalled(n, depth) or \
                            self._factored(n, depth)
        return (got[0][0], s * got[0][1]), got[1]

    def _recalled(self, a: int, depth: int | None) -> tuple[Signed, frozenset[int]] | None:
        """An earlier pass's answer for sum ``a`` (of that depth), when the nodes it looked
        at are shared here exactly as they were there."""
        shared = self.shared
        key = ("factor", a) if depth is None else ("factor", a, depth)
        for looked, was_shared, result in self.dag.memo.get(key, ()):
            if was_shared == looked & shared:
                return result, looked
        return None

    def _factored(self, a: int, depth: int | None) -> tuple[Signed, frozenset[int]]:
        size = len(self.dag.data[a])
        WORK["exact" if depth is None else "limited"] += size
        if self.budget is not None:
            self.budget -= size
            if self.budget < 0:
                raise _OverBudget
        self.looked.append(set())
        try:
            result = self._factor(a, depth)
        finally:
            looked = frozenset(self.looked.pop())
        entry = (looked, looked & self.shared, result)
        key = ("factor", a) if depth is None else ("factor", a, depth)
        self.dag.memo.setdefault(key, []).append(entry)
        return result, looked

    def _factor(self, a: int, depth: int | None) -> Signed:
        """Sum a with the factor whose extraction saves the most pulled out (the first in
        sorted order among equals), recursively."""
        inner = None if depth is None else depth - 1
        best = self._best_pair(a, inner) if len(self.dag.data[a]) == 2 \
            else self._best_terms(a, inner)
        if best is None:
            return a, 1
        gain, new, (f, raw, rest) = best
        if depth is not None:       # the winner's inner sum factored as deep as this sum
            dag = self.dag
            new = dag.times(f, self.sum(raw, depth))
            if rest:
                new = dag.add([new] + rest)
            elif dag.kind[new[0]] in ("num", "neg"):
                new = dag.add([new])
        if gain > 0:            # the extracted product is one term now: look again
            new = self.sum(new, depth)
        return new

    def _best_terms(self, a: int, depth: int | None = None
                    ) -> tuple[int, Signed, tuple] | None:
        """(gain, new sum, (factor, its inner sum as it stands, the other terms)) of the
        best extraction from sum a, or None; inner sums factored ``depth`` levels deep."""
        dag = self.dag
        terms = dag.data[a]
        kind = dag.kind
        holders: dict[tuple[int, int], list[int]] = {}
        for i, (t, _) in enumerate(terms):
            for f in self.factor_set(t):
                got = holders.get(f)
                if got is None:
                    holders[f] = [i]
                else:
                    got.append(i)
        candidates = sorted(f for f, h in holders.items()
                            if len(h) >= 2 and not dag.is_num(f[0], 1))
        if not candidates:
            return None
        big = len(terms) >= BIG_SUM
        if big:
            trees, count, base = self._trees(a)
            below = base - dag.ops[a]
        else:
            base = self.tree_cost([(a, 1)])
        position = {t: i for i, (t, _) in enumerate(terms)}
        # the new sum is the rest of the terms and one product: Dag.add's merging can only
        # apply when a term is a sum or the product is a number, a sum or a rest term
        plain = all(kind[t] != "add" for t, _ in terms)
        quotients = self._quotients
        extracted = self.extracted
        looked = self.looked[-1]
        best: tuple[int, Signed, tuple] | None = None
        top = (0, 0)
        for f in candidates:
            inside = holders[f]
            if f[1] > 0 and kind[f[0]] == "mul":
                own = position.get(f[0])
                if own is not None:           # the term that is f itself
                    inside = sorted(inside + [own])
            key = (f, depth, tuple([terms[i] for i in inside])) if big else None
            got = extracted.get(key) if big else None
            if got is None:
                inner = []
                for i in inside:
                    t, s = terms[i]
                    q = quotients.get((t, f))
                    if q is None:
                        q = self.quotient(t, f)
                    inner.append((q[0], s * q[1]))
                raw = dag.add(inner)
                inner_sum, seen = self._sum(raw, depth)
                looked.update(seen)
                prod = dag.times(f, inner_sum)
                if big:
                    extracted[key] = prod, seen, raw
            else:
                prod, seen, raw = got
                looked.update(seen)
            rest = [terms[i] for i in range(len(terms)) if i not in inside] \
                if len(inside) < 3 else [terms[i] for i in _others(len(terms), inside)]
            at = position.get(prod[0])
            if plain and rest and kind[prod[0]] not in ("num", "neg", "add") and (
                    at is None or at in inside):
                new = dag.joined(rest, prod)
                cost = self._joined_cost(len(rest), inside, prod, trees, count, below) \
                    if big else self.tree_cost([new])
            else:
                new = dag.add([prod] + rest)
                cost = self.tree_cost([new])
            gain = base - cost
            if gain < 0:
                continue
            # one level deep, an inner sum as it stands is not yet factored: each of its
            # terms is counted half an operation it may still save, equals by gain
            score = (gain, 0) if depth != 0 else (2 * gain + len(inside), gain)
            if best is None or score > top:
                best, top = (gain, new, (f, raw, rest)), score
        return best

    def _best_pair(self, a: int, depth: int | None = None
                   ) -> tuple[int, Signed, tuple] | None:
        """:meth:`_best_terms` of a sum of two terms: every candidate is a factor of both,
        the new sum is the product alone."""
        dag = self.dag
        (t1, s1), (t2, s2) = dag.data[a]
        fs1, fs2 = self.factor_set(t1), self.factor_set(t2)
        if len(fs2) < len(fs1):
            fs1, fs2 = fs2, fs1
        candidates = sorted(f for f in fs1 if f in fs2 and not dag.is_num(f[0], 1))
        if not candidates:
            return None
        base = self.tree_cost([(a, 1)])
        quotients = self._quotients
        kind = dag.kind
        best: tuple[int, Signed, tuple] | None = None
        for f in candidates:
            q1 = quotients.get((t1, f))
            if q1 is None:
                q1 = self.quotient(t1, f)
            q2 = quotients.get((t2, f))
            if q2 is None:
                q2 = self.quotient(t2, f)
            raw = dag.add([(q1[0], s1 * q1[1]), (q2[0], s2 * q2[1])])
            new = dag.times(f, self.sum(raw, depth))
            if kind[new[0]] in ("num", "neg"):
                new = dag.add([new])
            gain = base - self.tree_cost([new])
            if gain >= 0 and (best is None or gain > best[0]):
                best = (gain, new, (f, raw, None))
        return best

    def _trees(self, a: int) -> tuple[list[list[int]], dict[int, int], int]:
        """Sum a's inline tree term by term: the nodes under each term (the term itself
        included, each once; none for a leaf or a shared term), how many terms each node
        is under, and :meth:`tree_cost` of a (with the same nodes looked at)."""
        dag = self.dag
        branches, shared, ops = dag.branches, self.shared, dag.ops
        looked = self.looked[-1]
        looked.update(branches[a])
        trees: list[list[int]] = []
        count: dict[int, int] = {}
        for c in dag.kids[a]:
            if c in shared or dag.is_leaf(c):
                trees.append([])
                continue
            tree = [c]
            seen = {c}
            i = 0
            while i < len(tree):
                ks = branches[tree[i]]
                i += 1
                if ks:
                    looked.update(ks)
                    for k in ks:
                        if k not in seen and k not in shared:
                            seen.add(k)
                            tree.append(k)
            trees.append(tree)
            for n in tree:
                count[n] = count.get(n, 0) + 1
        return trees, count, ops[a] + sum(ops[n] for n in count)

    def _joined_cost(self, n_rest: int, inside: list[int], prod: Signed,
                     trees: list[list[int]], count: dict[int, int], below: int) -> int:
        """:meth:`tree_cost` of the sum of ``prod`` and the terms not in ``inside`` when
        nothing merges (:meth:`Dag.joined`): its own n_rest ops, the rest terms' trees (all
        the terms' trees less the nodes found only under terms in ``inside``) and the
        product's tree outside them, with the same nodes looked at."""
        dag = self.dag
        ops = dag.ops
        only: dict[int, int] = {}
        for i in inside:
            for n in trees[i]:
                only[n] = only.get(n, 0) + 1
        total = n_rest + below
        for n, k in only.items():
            if count[n] == k:
                total -= ops[n]
        p = prod[0]
        if dag.is_leaf(p):
            return total
        looked = self.looked[-1]
        looked.add(p)
        shared = self.shared
        if p in shared or count.get(p, 0) > only.get(p, 0):
            return total
        branches = dag.branches
        stack = [p]
        seen = {p}
        while stack:
            n = stack.pop()
            total += ops[n]
            ks = branches[n]
            if ks:
                looked.update(ks)
                for c in ks:
                    if c not in seen and c not in shared and \
                            count.get(c, 0) <= only.get(c, 0):
                        seen.add(c)
                        stack.append(c)
        return total


def _others(n: int, inside: list[int]) -> list[int]:
    """0 .. n - 1 without the sorted indices ``inside``."""
    out: list[int] = []
    start = 0
    for i in inside:
        out.extend(range(start, i))
        start = i + 1
    out.extend(range(start, n))
    return out


@memoised
def factor_sums(dag: Dag, roots: Sequence[Signed]) -> Roots:
    """Common factors pulled out of every sum (see the module docstring)."""
    f = _Factoring(dag, roots)
    return rebuild(dag, roots, f.sum)


# -- sharing pairs ----------------------------------------------------------------------------
def _pair_key(kind: str, x: tuple[int, int], y: tuple[int, int]) -> tuple[tuple, int]:
    """The pair of entries x, y of one node as (key, sign of its occurrence)."""
    if x[0] > y[0]:
        x, y = y, x
    if kind == "mul":
        return (x, y), 1
    return (x[0], y[0], x[1] * y[1]), x[1]


def _pair_node(dag: Dag, key, kind: str) -> int:
    if kind == "mul":
        (a, ea), (b, eb) = key
        return dag.mul([((a, 1), ea), ((b, 1), eb)])[0]
    a, b, rel = key
    return dag.add([(a, 1), (b, rel)])[0]


def share_pairs(dag: Dag, roots: Sequence[Signed], kind: str, newest_first: bool = False
                ) -> Roots:
    """Greedy pair extraction for products (``kind="mul"``) or sums (``"add"``), one pair
    at a time as a sequential greedy would, with occurrence counts kept up to date
    incrementally (the Re-Pair scheme): the pair found in the most nodes becomes one node
    and replaces both elements wherever it occurs. A pair that already is a node of its
    own gains every occurrence, a new one all but one; among equal gains reuse goes
    first, then the pair of the oldest nodes (or of the newest)."""
    key = ("share_pairs", (kind, newest_first), tuple(roots))
    got = dag.memo.get(key)
    if got is None:
        inner = _unwrapped(dag, roots)
        if inner is not None:
            got = dag.memo[key] = tuple(_wrapped(
                dag, roots[0], share_pairs(dag, [(inner, 1)], kind, newest_first)[0]))
            return list(got)
        result, tied = _pairs(dag, roots, kind, newest_first)
        got = dag.memo[key] = tuple(result)
        if not tied:        # no tie was broken by age: the other order picks the same pairs
            dag.memo.setdefault(("share_pairs", (kind, not newest_first), tuple(roots)), got)
    return list(got)


def _pairs(dag: Dag, roots: Sequence[Signed], kind: str, newest_first: bool
           ) -> tuple[Roots, bool]:
    """:func:`share_pairs`, and whether a tie between pairs of equal gain was broken by
    their age at any step (else ``newest_first`` made no difference)."""
    nodes, _ = dag.live(roots)
    work: dict[int, dict[int, int]] = {}        # node -> {child: exp or sign}
    where: dict[tuple, set[int]] = {}           # pair key -> nodes holding it
    defined: set[tuple] = set()
    for n in nodes:
        if dag.kind[n] != kind:
            continue
        entries = dict(dag.data[n])
        if len(entries) == 2:
            defined.add(_pair_key(kind, *dag.data[n])[0])
            continue
        work[n] = entries
        items = dag.data[n]             # sorted by child: each pair comes in key order
        for i, x in enumerate(items):
            for y in items[i + 1:]:
                k2 = (x, y) if kind == "mul" else (x[0], y[0], x[1] * y[1])
                got = where.get(k2)
                if got is None:
                    where[k2] = {n}
                else:
                    got.add(n)
    flip = -1 if newest_first else 1

    order: dict[tuple, tuple[int, ...]] = {}    # pair key -> its age order

    def rank(key) -> tuple:
        d = key in defined
        gain = len(where.get(key, ())) - (0 if d else 1)
        got = order.get(key)
        if got is None:
            got = order[key] = tuple([flip * x for x in _flat(key)])
        return (-gain, not d, got, key)

    # a pair that gains nothing yet enters the heap when it does (its count or reuse
    # grows only where it is pushed)
    heap = [rank(key) for key, holders in where.items()
            if len(holders) >= (1 if key in defined else 2)]
    heapq.heapify(heap)
    tied = False
    made: dict[int, tuple] = {}                 # pair node -> its key
    while heap:
        entry = heapq.heappop(heap)
        key = entry[-1]
        current = rank(key)
        if current != entry:
            if -current[0] >= 1:
                heapq.heappush(heap, current)
            continue
        if -entry[0] < 1:
            break
        if not tied:
            tied = _tie(heap, entry, rank)
        p = _pair_node(dag, key, kind)
        made[p] = key
        defined.add(key)
        if kind == "mul":
            (a, _), (b, _) = key
        else:
            a, b, _ = key
        for n in sorted(where.pop(key)):
            entries = work[n]
            if p in entries:        # the pair is already a term (factor) here: leave it
                continue
            sign = entries[a] if kind == "add" else 1
            others = [(c, v) for c, v in entries.items() if c != a and c != b]
            for c, v in others:
                for gone in (a, b):
                    k2 = _pair_key(kind, (gone, entries[gone]), (c, v))[0]
                    holders = where.get(k2)
                    if holders is not None:
                        holders.discard(n)
            del entries[a], entries[b]
            value = 1 if kind == "mul" else sign
            if len(others) == 1:        # the node is now a definition of its own pair
                k2 = _pair_key(kind, (p, value), others[0])[0]
                defined.add(k2)
                heapq.heappush(heap, rank(k2))
            elif others:
                for c, v in others:
                    k2 = _pair_key(kind, (p, value), (c, v))[0]
                    where.setdefault(k2, set()).add(n)
                    heapq.heappush(heap, rank(k2))
            entries[p] = value
    if not made:
        return list(roots), tied

    def build(entries: list[tuple[Signed, int]]) -> Signed:
        if kind == "mul":
            return dag.mul(entries)
        return dag.add([(sn[0], sn[1] * v) for sn, v in entries])

    new: dict[int, Signed] = {}
    resolved: dict[int, Signed] = {}

    def resolve(x: int) -> Signed:
        """x rewritten: an old node as rebuilt, a pair node from its rewritten parts."""
        if x in new:
            return new[x]
        got = resolved.get(x)
        if got is None:
            key = made[x]
            if kind == "mul":
                (c1, v1), (c2, v2) = key
            else:
                c1, v1, c2, v2 = key[0], 1, key[1], key[2]
            got = build([(resolve(c1), v1), (resolve(c2), v2)])
            resolved[x] = got
        return got

    for n in dag.live(roots)[0]:
        if n in work:
            new[n] = build([(resolve(c), v) for c, v in sorted(work[n].items())])
        else:
            new[n] = rebuilt(dag, n, new)
    return [(new[n][0], s * new[n][1]) for n, s in roots], tied


def _tie(heap: list, entry: tuple, rank: Callable[[tuple], tuple]) -> bool:
    """Whether another pair ties with the one just chosen (``entry``) on gain and reuse,
    so that the age order decided. The pair chosen is the one of least current rank (an
    entry goes stale when its pair's count changes and is pushed again as it is when
    popped), so stale entries on top are brought up to date first, and copies of the
    chosen entry are dropped (its pair is used up)."""
    key = entry[-1]
    while heap:
        top = heap[0]
        if top[-1] == key:
            heapq.heappop(heap)
            continue
        current = rank(top[-1])
        if current != top:
            heapq.heappop(heap)
            if -current[0] >= 1:
                heapq.heappush(heap, current)
            continue
        return top[0] == entry[0] and top[1] == entry[1]
    return False


def _flat(key) -> tuple[int, ...]:
    out: list[int] = []
    for x in key:
        out.extend(x if isinstance(x, tuple) else (x,))
    return tuple(out)


@memoised
def share_powers(dag: Dag, roots: Sequence[Signed], reciprocals: bool = False) -> Roots:
    """A power (``x**2``) used by several products becomes one node, computed once; with
    ``reciprocals`` so does a divisor (``t = 1/x``), which costs a division before factoring
    and pair sharing can treat it as a factor like any other."""
    nodes, _ = dag.live(roots)
    uses: dict[tuple[int, int], int] = {}
    for n in nodes:
        if dag.kind[n] == "mul":
            for c, e in dag.data[n]:
                if e >= 2 or (reciprocals and e < 0):
                    uses[(c, e)] = uses.get((c, e), 0) + 1
    shared = {ce: dag.mul([((ce[0], 1), ce[1])])[0]
              for ce, k in sorted(uses.items()) if k >= 2}
    if not shared:
        return list(roots)

    def apply(sn: Signed) -> Signed:
        n, s = sn
        if dag.kind[n] != "mul" or len(dag.data[n]) < 2:
            return sn
        entries = [((shared[(c, e)], 1), 1) if (c, e) in shared else ((c, 1), e)
                   for c, e in dag.data[n]]
        n2, s2 = dag.mul(entries)
        return n2, s * s2
    return rebuild(dag, roots, apply)


# -- the whole optimiser ----------------------------------------------------------------------
STRATEGIES = tuple(f"{order}{recip}{ties}"
                   for order in ("factor-first", "pairs-first", "pairs-only", "expanded",
                                 "expanded-pairs-first")
                   for recip in ("", "+reciprocals")
                   for ties in ("", "+newest"))
"""The variants :func:`optimise` tries, the cheapest result kept: none wins everywhere
(factoring first loses on J-dot q-dot, pairs first on analytical Jacobians; shared
reciprocals cost a division before they pay; greedy ties decide the rest)."""

MAX_ROUNDS = 8


def optimise(dag: Dag, roots: Sequence[Signed], strategy: str) -> Roots:
    """The cheapest DAG found by alternating the passes in ``strategy``'s order."""
    order = strategy.split("+")[0]
    newest = "+newest" in strategy

    def one_round(r: Roots) -> Roots:
        if order in ("factor-first", "expanded"):
            r = factor_sums(dag, r)
        r = flatten(dag, r)
        r = share_powers(dag, r)
        r = share_pairs(dag, r, "mul", newest)
        r = share_pairs(dag, r, "add", newest)
        if order in ("pairs-first", "expanded-pairs-first"):
            r = factor_sums(dag, r)
        return r

    best_roots, best = list(roots), dag.cost(roots)
    current = distribute(dag, roots) if order.startswith("expanded") else list(roots)
    if "+reciprocals" in strategy:
        current = share_powers(dag, current, True)
    for _ in range(MAX_ROUNDS):
        current = one_round(current)
        cost = dag.cost(current)
        if cost >= best:
            break
        best_roots, best = current, cost
    return best_roots
