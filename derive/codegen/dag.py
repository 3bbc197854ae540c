"""A hash-consed expression DAG: the compact representation the op-count optimiser works on.

Every node is a small tuple interned in one table and named by an integer, so structural
equality is an integer comparison and common subexpressions are shared by construction.
Signs live on edges, not in nodes: ``a - b`` and ``b - a`` are one node reached with
opposite signs, so a subtraction and its negation share their work.

Node kinds (``Dag.kind[n]``, ``Dag.data[n]``):

* ``sym``: a sympy Symbol; ``num``: a positive sympy Number (zero only as a whole value);
* ``add``: ``((child, sign), ...)``, two or more terms, sorted by child, first sign ``+1``;
* ``mul``: ``((child, exp), ...)`` with non-zero integer exponents, sorted by child, at most
  one ``num`` child; a numeric coefficient is a factor like any other;
* ``sqrt``: ``child``; ``fn``: ``(sympy function class, child)`` (Abs; sin and cos are named
  before this stage); ``neg``: ``child``, a negation that no edge can carry (a function's
  argument).

A *signed node* is ``(node, sign)``. Node ids grow in creation order and a node's children
are always older, so sorting by id is a topological order, and every order used here is
independent of Python's hash seed.

Op counts follow :func:`~derive.codegen.straightline.count_ops` on the printed program: a sum
of k terms costs k - 1 adds whatever its signs, a product of P numerator and D denominator
factors P - 1 + D - 1 muls (plus |e| - 1 per power) and one div when D > 0, a negation one
neg unless it folds into a sum. Each live node is paid for once: shared ones become
temporaries, the others are printed inline where their single use is.
"""
from __future__ import annotations

from bisect import insort
from collections.abc import Iterable, Sequence

import sympy as sp

Signed = tuple[int, int]


def _num_key(x: sp.Number) -> tuple:
    if x.is_Float:
        return ("f", x._mpf_)
    return ("q", int(x.p), int(x.q))


_ROOT_PARTS: dict[sp.Expr, tuple[sp.Expr, ...]] = {}


def _root_parts(b: sp.Expr) -> tuple[sp.Expr, ...]:
    """The factors of sqrt(b) as sympy writes them once the radicand's common factors are
    out (kept per process: the functions of a unit repeat their radicands)."""
    got = _ROOT_PARTS.get(b)
    if got is None:
        # common factors out of the radicand first, so that sympy takes the square ones out
        # of the root: sqrt(s2**2*(c1**2 + s1**2)) is Abs(s2)*sqrt(c1**2 + s1**2)
        got = () if _nothing_in_common(b) else sp.Mul.make_args(sp.sqrt(sp.factor_terms(b)))
        if all(p.is_Number or (p.is_Pow and p.exp == sp.Rational(1, 2))
               for p in got):          # nothing came out of the root
            got = (sp.sqrt(b),)
        if len(_ROOT_PARTS) > 4096:
            _ROOT_PARTS.clear()
        _ROOT_PARTS[b] = got
    return got


# a witness term is factored only when it is this small (in tree nodes): the point is to
# skip factoring the whole radicand
_WITNESS_NODES = 400


def _nothing_in_common(b: sp.Expr) -> bool:
    """True when ``factor_terms(b)`` provably has no factor but a positive number and one sum
    (so :func:`_root_parts` would find nothing out of the root), decided without it: it
    rewrites every subtree of a long radicand (0.12 s of a 7-joint arm's manipulability,
    whose det(J J^T) has nothing in common to take out).

    ``b`` must be a sum of terms that are each a positive number times even powers of
    symbols and sums (a sum of squares: det(J J^T), |r|**2). ``factor_terms`` takes out of a
    sum what all its terms have, after doing the same inside each term; inside a term an
    even power of a sum B is one of what it makes of B, raised to that power. One term,
    the witness, is so treated here alone: only the bases of what comes of
    it can be common to all terms (the rest are numbers, and even powers leave them
    positive: no sign comes out either). A base none of whose symbols are all in some
    other term is in no factor of that term, so no base is common to every term when each
    of the witness's has a term lacking one of its symbols (any term will do as the
    witness: the small ones are tried, smallest first). Anything else is left to
    ``factor_terms`` itself."""
    if not b.is_Add:
        return False
    terms = b.args
    shapes = [_even_powers(t) for t in terms]
    if any(sh is None for sh in shapes):
        return False
    sizes = [_nodes(t, _WITNESS_NODES) for t in terms]
    symbols = [t.free_symbols for t in terms]
    for j in sorted(range(len(terms)), key=sizes.__getitem__):
        if sizes[j] > _WITNESS_NODES:
            break
        others = symbols[:j] + symbols[j + 1:]
        if _witness(shapes[j], others):
            return True
    return False


def _witness(bases: list[sp.Expr], others: list[set]) -> bool:
    """Every factor of what ``factor_terms`` makes of a term with these ``bases`` misses
    a symbol of some other term (whose ``others`` are its free symbols)."""
    def excluded(base: sp.Expr) -> bool:
        fs = base.free_symbols
        return any(not fs <= f for f in others)

    if not all(excluded(base) for base in bases):     # their factors' symbols are theirs
        return False
    for base in bases:
        if base.is_Symbol:
            continue
        for part in sp.Mul.make_args(sp.factor_terms(base)):
            if part.is_Number:
                continue
            inner, exp = part.as_base_exp()
            if not (exp.is_Integer and exp > 0 and (inner.is_Symbol or inner.is_Add)) \
                    or not excluded(inner):
                return False
    return True


def _even_powers(term: sp.Expr) -> list[sp.Expr] | None:
    """The bases of ``term`` when it is a positive number times positive even powers of
    symbols and sums, else None."""
    bases = []
    for part in sp.Mul.make_args(term):
        if part.is_Number:
            if part.is_positive is not True:
                return None
            continue
        if not (part.is_Pow and part.exp.is_Integer and part.exp > 0 and part.exp % 2 == 0
                and (part.base.is_Symbol or part.base.is_Add)):
            return None
        bases.append(part.base)
    return bases


def _nodes(e: sp.Expr, limit: int) -> int:
    """Tree nodes of ``e``, counted up to just past ``limit``."""
    count, stack = 0, [e]
    while stack and count <= limit:
        a = stack.pop()
        count += 1
        stack.extend(a.args)
    return count


class Dag:
    """The table of interned nodes; constructors return signed nodes."""

    def __init__(self) -> None:
        self.kind: list[str] = []
        self.data: list = []
        self.kids: list[tuple[int, ...]] = []     # children, by node
        self.branches: list[tuple[int, ...]] = []  # children that are not leaves, by node
        self._leaf: list[bool] = []               # sym or num, by node
        self.ops: list[int] = []                  # own_cost, by node
        self._ids: dict[tuple, int] = {}
        self._from: dict[sp.Expr, Signed] = {}
        self._roots: dict[sp.Expr, list] = {}     # sqrt(b) and 1/sqrt(b): their factors
        # results of whole passes and costs, by (pass, arguments, roots): the DAG only ever
        # grows, so a pass given the same roots again (another strategy reaching a state
        # seen before) has its answer already
        self.memo: dict[tuple, object] = {}
        self._ints: dict[int, Signed] = {}        # num(k) of a Python int, once made
        self._unit: dict[int, bool] = {}          # num node -> it is 1 or 1.0
        self._zero: set[int] = set()              # num nodes equal to 0
        self._last_live: tuple[tuple, tuple[list[int], dict[int, int]]] | None = None

    def __len__(self) -> int:
        return len(self.kind)

    def _intern(self, kind: str, data, key=None) -> int:
        k = (kind, data if key is None else key)
        n = self._ids.get(k)
        if n is None:
            n = self._made(k, kind, data, self._children(kind, data),
                           self._own_cost(kind, data))
        return n

    def _made(self, k: tuple, kind: str, data, kids: tuple[int, ...], ops: int) -> int:
        """A new node under key k, its children and own cost given."""
        n = len(self.kind)
        self._ids[k] = n
        self.kind.append(kind)
        self.data.append(data)
        self.kids.append(kids)
        leaf = self._leaf
        self.branches.append(tuple([c for c in kids if not leaf[c]]))
        leaf.append(kind in ("sym", "num"))
        self.ops.append(ops)
        return n

    def _sum_node(self, terms: tuple[Signed, ...]) -> int:
        """_intern("add", terms) for canonical terms."""
        k = ("add", terms)
        n = self._ids.get(k)
        if n is None:
            n = self._made(k, "add", terms, tuple([c for c, _ in terms]), len(terms) - 1)
        return n

    # leaves ---------------------------------------------------------------------------------
    def sym(self, s: sp.Symbol) -> Signed:
        return self._intern("sym", s, ("s", s.name, tuple(sorted(s.assumptions0.items())))), 1

    def num(self, x) -> Signed:
        if type(x) is int:
            got = self._ints.get(x)
            if got is None:
                got = self._ints[x] = self._num(sp.Integer(x))
            return got
        return self._num(sp.sympify(x))

    def _num(self, x: sp.Number) -> Signed:
        sign = -1 if x < 0 else 1
        x = -x if sign < 0 else x
        n = self._intern("num", x, _num_key(x))
        if n not in self._unit:
            self._unit[n] = x._mpf_ == (0, 1, 0, 1) if x.is_Float else x == 1
            if x == 0:
                self._zero.add(n)
        return n, sign

    def is_leaf(self, n: int) -> bool:
        return self.kind[n] in ("sym", "num")

    def is_num(self, n: int, value=None) -> bool:
        if self.kind[n] != "num":
            return False
        if value is None:
            return True
        if value == 1 and type(value) is int:
            return self.data[n] == 1 if self._unit[n] else False
        if value == 0 and type(value) is int:
            return n in self._zero
        return self.data[n] == value

    def is_one(self, n: int) -> bool:
        """1 or 1.0: a factor that multiplies by nothing (x*1.0 == x exactly)."""
        return self._unit.get(n, False)

    # compound nodes ------------------------------------------------------------------------
    def add(self, terms: Iterable[Signed]) -> Signed:
        terms = self._cancel_through(list(terms))
        coeff: dict[int, int] = {}
        nums: list[Signed] = []
        kind = self.kind
        for n, s in terms:
            if kind[n] == "neg":
                n, s = self.data[n], -s
            if kind[n] == "num":
                nums.append((n, s))
                continue
            coeff[n] = coeff.get(n, 0) + s
        out: list[Signed] = []
        for n, c in coeff.items():
            if c == 0:
                continue
            if c == 1 or c == -1:
                out.append((n, c))
            else:
                m, _ = self.mul([(self.num(abs(c)), 1), ((n, 1), 1)])
                out.append((m, 1 if c > 0 else -1))
        if len(nums) == 1:
            if not self.is_num(nums[0][0], 0):
                out.append(nums[0])
        elif nums:
            const = sum((s * self.data[n] for n, s in nums), sp.Integer(0))
            if const != 0:
                out.append(self.num(const))
        if not out:
            return self.num(0)
        if len(out) == 1:
            return out[0]
        out.sort()
        sign = out[0][1]
        if sign < 0:
            out = [(n, -s) for n, s in out]
        return self._sum_node(tuple(out)), sign

    def joined(self, terms: list[Signed], extra: Signed) -> Signed:
        """``add(terms + [extra])`` where ``terms`` are some of one sum's terms, in its order,
        none of them a sum, and ``extra`` is no number, sum or negation and none of
        ``terms``: nothing merges, so the node is built without add's general pass."""
        out = terms[:]
        insort(out, extra)          # by child: extra's child is none of the terms'
        sign = out[0][1]
        if sign < 0:
            out = [(m, -s) for m, s in out]
        return self._sum_node(tuple(out)), sign

    def _cancel_through(self, terms: list[Signed]) -> list[Signed]:
        """A sum term that is itself a sum is opened when its terms cancel enough of their
        siblings to save operations: (q3 + t0) - t0 is q3."""
        kind = self.kind
        for n, _ in terms:
            if kind[n] == "add":
                break
        else:
            return terms
        # a term's own terms are younger than it, so its siblings are every other term
        present = set(terms)
        for i, (n, s) in enumerate(terms):
            if kind[n] != "add":
                continue
            inner = self.data[n]
            cancelled = 0
            for c, sc in inner:
                if (c, -s * sc) in present:
                    cancelled += 1
            if len(inner) - 2 * cancelled - 1 < 0:
                return self._cancel_through(
                    terms[:i] + terms[i + 1:] + [(c, s * sc) for c, sc in inner])
        return terms

    def mul(self, factors: Iterable[tuple[Signed, int]]) -> Signed:
        sign = 1
        exps: dict[int, int] = {}
        nums: list[tuple[int, int]] | None = None
        kind = self.kind
        roots = False
        for (n, s), e in factors:
            if s < 0 and e & 1:
                sign = -sign
            k = kind[n]
            if k == "num":
                if n in self._zero:
                    if e < 0:
                        raise ZeroDivisionError("division by zero in generated code")
                    return self.num(0)
                if nums is None:
                    nums = []
                nums.append((n, e))
                continue
            if k == "sqrt":
                roots = True
            exps[n] = exps.get(n, 0) + e
        if roots:
            for n in [n for n in exps if kind[n] == "sqrt" and self.data[n] in exps]:
                # x**a * sqrt(x)**b = x**q * sqrt(x)**r with 2q + r = 2a + b, r in {0, 1}
                x = self.data[n]
                q, r = divmod(2 * exps[x] + exps[n], 2)
                exps[x], exps[n] = q, r
        out = sorted([(n, e) for n, e in exps.items() if e != 0])
        if nums is not None:
            unit = self._unit
            nums = [(n, e) for n, e in nums if not unit[n]]
            if len(nums) == 1 and nums[0][1] == 1:
                out.append((nums[0][0], 1))
                out.sort()
            elif nums:
                coeff = sp.Integer(1)
                for n, e in nums:
                    coeff *= self.data[n] ** e
                if coeff != 1:
                    out.append((self.num(coeff)[0], 1))
                    out.sort()
        if not out:
            return self.num(1)[0], sign
        if len(out) == 1 and out[0][1] == 1:
            return out[0][0], sign
        return self._intern("mul", tuple(out)), sign

    def times(self, f: tuple[int, int], sn: Signed) -> Signed:
        """``mul([((f[0], 1), f[1]), (sn, 1)])``: a factor (or divisor, f[1] = -1) times a
        signed node, the common case of two plain distinct entries built directly."""
        n, s = sn
        c, e = f
        kind = self.kind
        if n == c or kind[n] in ("num", "sqrt") or kind[c] in ("num", "sqrt"):
            return self.mul([((c, 1), e), (sn, 1)])
        data = ((c, e), (n, 1)) if c < n else ((n, 1), (c, e))
        k = ("mul", data)
        m = self._ids.get(k)
        if m is None:               # one factor and one factor or divisor: one operation
            m = self._made(k, "mul", data, (data[0][0], data[1][0]), 1)
        return m, s

    def reduced(self, n: int, i: int, e: int) -> Signed:
        """The product n with its i-th entry's exponent set to e, of the same sign and
        between 0 and that exponent (a factor divided out): what :meth:`mul` makes of those
        entries, built without it. The entries stay sorted and no coefficient merges; a
        square root's exponent only moves towards 0, so ``x**q * sqrt(x)**r`` keeps r in
        {0, 1}."""
        entries = self.data[n]
        if e:
            out = entries[:i] + ((entries[i][0], e),) + entries[i + 1:]
        else:
            out = entries[:i] + entries[i + 1:]
        if not out:
            return self.num(1)
        if len(out) == 1 and out[0][1] == 1:
            return out[0][0], 1
        return self._intern("mul", out), 1

    def replaced(self, n: int, i: int, sn: Signed) -> Signed:
        """The product n with its i-th entry, of exponent 1, replaced by the signed node sn:
        ``mul`` of those entries, built directly when nothing can merge (sn is no number or
        root and none of n's entries, n has no root and no power of a number)."""
        entries = self.data[n]
        m, s = sn
        kind = self.kind
        if kind[m] in ("num", "sqrt") or m in self.kids[n] or any(
                kind[c] == "sqrt" or (e != 1 and kind[c] == "num") for c, e in entries):
            rest = [((x, 1), ex) for x, ex in entries]
            rest[i] = (sn, 1)
            return self.mul(rest)
        out = sorted(entries[:i] + entries[i + 1:] + ((m, 1),))
        return self._intern("mul", tuple(out)), s

    def unsigned(self, sn: Signed) -> int:
        n, s = sn
        if s > 0:
            return n
        if self.kind[n] == "neg":
            return self.data[n]
        return self._intern("neg", n)

    def sqrt(self, sn: Signed) -> Signed:
        return self._intern("sqrt", self.unsigned(sn)), 1

    def fn(self, func, sn: Signed) -> Signed:
        if func is sp.Abs:
            sn = (sn[0], 1)
        return self._intern("fn", (func, self.unsigned(sn)), (func.__name__, self.unsigned(sn))), 1

    # sympy in and out -----------------------------------------------------------------------
    def from_sympy(self, e: sp.Expr) -> Signed:
        got = self._from.get(e)
        if got is not None:
            return got
        if e.is_Symbol:
            out = self.sym(e)
        elif e.is_Number:
            out = self.num(e)
        elif e.is_Add:
            out = self.add([self.from_sympy(a) for a in e.args])
        elif e.is_Mul:
            out = self.mul([f for a in e.args for f in self._factor(a)])
        elif e.is_Pow:
            out = self.mul(self._factor(e))
        elif isinstance(e, sp.Function) and len(e.args) == 1:
            out = self.fn(type(e), self.from_sympy(e.args[0]))
        else:
            raise ValueError(f"cannot represent {type(e).__name__} ({e})")
        self._from[e] = out
        return out

    def _factor(self, e: sp.Expr) -> list[tuple[Signed, int]]:
        """The factors (signed node, exponent) that ``e`` contributes to a product."""
        if e.is_Pow:
            b, x = e.args
            if x.is_Integer:
                return [(self.from_sympy(b), int(x))]
            if abs(x) == sp.Rational(1, 2):
                got = self._roots.get(e)
                if got is None:
                    got = self._roots[e] = self._root_factors(b, 1 if x > 0 else -1)
                return got
            raise ValueError(f"power {e} is not an integer power or a square root")
        return [(self.from_sympy(e), 1)]

    def _root_factors(self, b: sp.Expr, sign: int) -> list[tuple[Signed, int]]:
        """The factors of sqrt(b) (sign 1) or 1/sqrt(b) (sign -1), once per radicand: a
        function's entries repeat one root many times."""
        parts = _root_parts(b)
        out = []
        for p in parts:
            if p.is_Pow and p.exp == sp.Rational(1, 2):
                out.append((self.sqrt(self.from_sympy(p.base)), sign))
            else:
                out.extend((sn, k * sign) for sn, k in self._factor(p))
        return out

    def children(self, n: int) -> tuple[int, ...]:
        return self.kids[n]

    @staticmethod
    def _children(k: str, d) -> tuple[int, ...]:
        if k in ("add", "mul"):
            return tuple([c for c, _ in d])
        if k in ("sqrt", "neg"):
            return (d,)
        if k == "fn":
            return (d[1],)
        return ()

    def live(self, roots: Sequence[Signed]) -> tuple[list[int], dict[int, int]]:
        """Nodes reachable from ``roots`` in topological order (by id) and their use counts
        (edges from live parents plus root references). The last answer is kept: passes
        often ask twice for the same roots (treat it as read-only)."""
        key = tuple(roots)
        if self._last_live is not None and self._last_live[0] == key:
            return self._last_live[1]
        got = self._live(roots)
        self._last_live = (key, got)
        return got

    def _live(self, roots: Sequence[Signed]) -> tuple[list[int], dict[int, int]]:
        refs: dict[int, int] = {}
        stack = []
        for n, _ in roots:
            if n not in refs:
                stack.append(n)
                refs[n] = 0
            refs[n] += 1
        kids = self.kids
        while stack:
            n = stack.pop()
            for c in kids[n]:
                if c in refs:
                    refs[c] += 1
                else:
                    refs[c] = 1
                    stack.append(c)
        return sorted(refs), refs

    def own_cost(self, n: int) -> int:
        """Arithmetic ops of node ``n`` itself, its children taken as computed."""
        return self.ops[n]

    @staticmethod
    def _own_cost(k: str, d) -> int:
        if k == "add":
            return len(d) - 1
        if k == "mul":
            num = den = powers = 0
            for _, e in d:
                if e > 0:
                    num += 1
                else:
                    den += 1
                powers += abs(e) - 1
            return max(num - 1, 0) + max(den - 1, 0) + powers + (1 if den else 0)
        if k == "neg":
            return 1
        return 0

    def temporaries(self, nodes: Sequence[int], refs: dict[int, int]) -> set[int]:
        """The live nodes printed as temporaries: every shared one, and those sympy would
        otherwise reshape (it distributes a number over a sum and a power over a product),
        so the printed program keeps the shape the op count assumes."""
        temp = {n for n in nodes if refs[n] >= 2 and not self.is_leaf(n)}
        for n in nodes:
            if self.kind[n] != "mul":
                continue
            entries = self.data[n]
            for c, e in entries:
                if self.is_leaf(c):
                    continue
                if abs(e) != 1 or (self.kind[c] == "mul" and e < 0):
                    temp.add(c)
                elif self.kind[c] == "add" and len(entries) == 2 and any(
                        self.is_num(o) for o, _ in entries):
                    temp.add(c)
        return temp

    def _sign_support(self, n: int, temp: set[int]) -> list[int]:
        """The nodes whose orientation sets the sign node n is printed with: sums, and
        temporaries that are products (each prints either way round, ``t = s5*s6`` or
        ``t = -s5*s6``); an inline product passes on its factors' signs."""
        k = self.kind[n]
        if k == "add" or (k == "mul" and n in temp):
            return [n]
        return self._factor_support(n, temp) if k == "mul" else []

    def _factor_support(self, n: int, temp: set[int]) -> list[int]:
        out: list[int] = []
        for c, e in self.data[n]:
            if e % 2:
                out.extend(self._sign_support(c, temp))
        return out

    def _has_coefficient(self, n: int) -> bool:
        return any(self.is_num(c) for c, _ in self.data[n])

    def _root_neg(self, n: int, sign: int, temp: set[int]) -> int:
        """1 when a root printed with ``sign`` costs a negation."""
        if sign > 0 or self.kind[n] == "num":
            return 0            # a negative literal costs nothing
        if n not in temp and self.kind[n] == "add":
            return 0            # -(a - b) prints as b - a
        if self.kind[n] == "mul" and self._has_coefficient(n):
            return 0            # the sign goes into the coefficient
        return 1

    def orientation(self, roots: Sequence[Signed], temp: set[int]
                    ) -> tuple[set[int], int]:
        """Which sums and product temporaries to print negated (``b - a`` for ``a - b``,
        ``-s5*s6`` for ``s5*s6``, the sign moving to every use) so that the fewest
        negations are printed, and that number. Signs fold for free into sums, so only the
        roots' signs cost, and a product temporary's own definition when its sign does not
        fold into a coefficient; a greedy sweep flips a node whenever that removes more
        negations than it adds."""
        # sign constraints: (boundary nodes, base sign, node whose rule prices a minus);
        # a product temporary's definition is one, priced like a root of its own
        checks: list[tuple[list[int], int, int]] = [
            (self._sign_support(n, temp), s, n) for n, s in roots]
        for n in sorted(temp):
            if self.kind[n] == "mul":
                checks.append(([n] + self._factor_support(n, temp), 1, -1 - n))
        by_node: dict[int, list[int]] = {}
        for i, (sup, _, _) in enumerate(checks):
            for a in sup:
                by_node.setdefault(a, []).append(i)
        flipped: set[int] = set()

        def cost_of(i: int) -> int:
            sup, s, who = checks[i]
            for a in sup:
                if a in flipped:
                    s = -s
            if who >= 0:
                return self._root_neg(who, s, temp)
            m = -1 - who
            return 0 if s > 0 or self._has_coefficient(m) else 1

        for _ in range(4):
            changed = False
            for a in sorted(by_node):
                affected = sorted(set(by_node[a]))
                before = sum(cost_of(i) for i in affected)
                flipped.symmetric_difference_update({a})
                after = sum(cost_of(i) for i in affected)
                if after < before:
                    changed = True
                else:
                    flipped.symmetric_difference_update({a})
            if not changed:
                break
        return flipped, sum(cost_of(i) for i in range(len(checks)))

    def cost(self, roots: Sequence[Signed]) -> int:
        key = ("cost", tuple(roots))
        got = self.memo.get(key)
        if got is None:
            got = self.memo[key] = self._cost(roots)
        return got

    def _cost(self, roots: Sequence[Signed]) -> int:
        nodes, refs = self.live(roots)
        temp = self.temporaries(nodes, refs)
        _, negs = self.orientation(roots, temp)
        return sum(self.own_cost(n) for n in nodes) + negs

    def to_sympy(self, roots: Sequence[Signed], fresh
                 ) -> tuple[list[sp.Symbol], list[sp.Expr]]:
        """(temporary names, their expressions followed by the roots'): temporaries in id
        order (children first), the rest written inline."""
        nodes, refs = self.live(roots)
        temp = self.temporaries(nodes, refs)
        flipped, _ = self.orientation(roots, temp)
        names: list[sp.Symbol] = []
        values: list[sp.Expr] = []
        expr: dict[int, sp.Expr] = {}
        sigma: dict[int, int] = {}      # node n prints as sigma[n] * its value
        for n in nodes:
            e, sigma[n] = self._build(n, expr, sigma, n in flipped, n in temp)
            if n in temp:
                s = next(fresh)
                names.append(s)
                values.append(e)
                expr[n] = s
            else:
                expr[n] = e
        outs = [expr[n] if s * sigma[n] > 0 else -expr[n] for n, s in roots]
        return names, values + outs

    def _build(self, n: int, expr: dict[int, sp.Expr], sigma: dict[int, int],
               flip: bool, is_temp: bool) -> tuple[sp.Expr, int]:
        k, d = self.kind[n], self.data[n]
        if k in ("sym", "num"):
            return d, 1
        if k == "add":
            f = -1 if flip else 1
            return sp.Add(*[expr[c] if s * sigma[c] * f > 0 else -expr[c]
                            for c, s in d]), f
        if k == "mul":
            sign = 1
            for c, e in d:
                if e % 2 and sigma[c] < 0:
                    sign = -sign
            product = sp.Mul(*[expr[c] if e == 1 else sp.Pow(expr[c], e) for c, e in d])
            if is_temp:         # a temporary prints with the orientation chosen for it
                want = -1 if flip else 1
                return (product if sign == want else -product), want
            return product, sign

        def exact(c: int) -> sp.Expr:
            return expr[c] if sigma[c] > 0 else -expr[c]
        if k == "sqrt":
            return sp.sqrt(exact(d)), 1
        if k == "neg":
            return -exact(d), 1
        func, c = d
        return func(exact(c)), 1
