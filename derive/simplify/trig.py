"""The trig ring: polynomials in s_i = sin(x_i), c_i = cos(x_i) modulo s_i^2 + c_i^2 = 1.

Jacobian entries, determinants and loop-closure equations all live here, and all of them are
factored by one algorithm, :meth:`TrigRing.factor`, in one normal form, :meth:`TrigRing.normal`
(degree at most one in every sine). Serial singularities build the ring over the joint angles
(:class:`TrigRing`); closed chains build it over whatever symbols an expression holds
(:meth:`TrigRing.over`, through :func:`factor_list` and :func:`factor_det`): a symbol inside
a sine or cosine is an angle, one outside every sine and cosine (a prismatic length, a
parameter) a plain polynomial variable, one met both ways is both.

Entries are polynomials in the s_i, c_i of the angles, the plain variables, the geometry
parameters and a few opaque constants (such as sqrt(3), or sin of a symbolic twist).
:class:`TrigRing` maps expressions into that polynomial ring over the rationals (floats are
converted exactly, from their shortest decimal form, so factoring is exact) and back.

The ring Q[s, c]/(s^2 + c^2 - 1) is not a unique factorization domain (s^2 = (1 - c)(1 + c)),
so plain polynomial factoring can miss factors that only appear modulo s^2 + c^2 = 1. The
half-angle forms fix that: with u = sin(q/2), v = cos(q/2),

    s = 2 u v,   c = v^2 - u^2,   1 = u^2 + v^2,

a trig polynomial of degree k becomes a form of degree 2k in (u, v), the identity
s^2 + c^2 = 1 holds exactly, and forms factor uniquely. :meth:`TrigRing.factor` factors there,
drops u^2 + v^2 (which is 1), pairs the odd (half-angle) factors back into trig polynomials
(u v -> s/2) and returns each factor in the normal form of the ring (degree <= 1 in each s_i).

The polynomial factoring underneath is FLINT's (:func:`factor_poly`). sympy's own (Wang's
algorithm) draws random evaluation points: its result is unique but its time is not, and a
rare unlucky draw spent over 14 CPU minutes on the 3-RPS det K, which takes 0.3 s otherwise.
FLINT's is deterministic, and it is also much faster (below).

Closed chains keep the printed shape of what they factor: the multiplicative pieces a sparse
determinant expansion already has are factored one at a time, an irreducible piece is printed
as it was written, and the other factors are folded into sines and cosines of sums
(``s1*c2 + c1*s2`` -> ``sin(theta1 + theta2)``) when that makes them smaller.

The ring's heavy arithmetic (multivariate factoring) runs in FLINT
(python-flint's ``fmpz_mpoly``). sympy's own multivariate factoring (Wang's
algorithm over dense recursive lists) spends seconds on one determinant block of a 7-joint arm:
the Panda's largest, 2,212 terms of degree 26 in 14 generators, takes 2.2 s there and 8 ms in
FLINT. :func:`flint_factor_list` returns exactly what :meth:`sympy.Poly.factor_list` returns
(each factor primitive over the integers with a positive leading coefficient in the lex order
of the generators, in sympy's order), so only the time changes. sympy would switch its ground
types to FLINT by itself when python-flint is importable, changing every other sympy computation
in the process; ``derive/__init__.py`` keeps sympy's previous choice.
"""
from __future__ import annotations

import random
from collections.abc import Iterable, Sequence
from functools import lru_cache
from math import comb, gcd, lcm

import flint
import sympy as sp
from sympy.simplify.fu import TR10i



def _power(base: sp.Expr, k: int) -> sp.Expr:
    """``base ** k``, the same expression, without sympy's infinity query on a sum of two
    terms (as :func:`derive.kinematics.chain.power`; this module imports nothing of
    derive): a sum that is not a number keeps its power unevaluated either way."""
    if base.is_Add and k >= 2 and not base.is_number:
        return sp.Pow(base, sp.Integer(k), evaluate=False)
    return base ** k


def exact(value: sp.Float) -> sp.Rational:
    """A float as the rational its shortest decimal form denotes (0.4318 -> 2159/5000)."""
    return sp.Rational(format(float(value), ".15g"))


class NotTrigPolynomial(ValueError):
    """An expression outside the ring (e.g. sin of a prismatic variable)."""


class TrigRing:
    """Q[s_i, c_i (angles), q_i (plain variables), parameters, opaque constants].

    ``q`` are the variables: ``revolute[i]`` makes q_i an angle (generators s_i, c_i), else it
    is a plain polynomial generator; an angle in ``bare`` (indices) is met outside sines and
    cosines too and has both. The trig generators are dummies so that no parameter name can
    clash with them. Convert every expression with :meth:`to_ring` before making polynomials
    with :meth:`poly`, since opaque constants met on the way become generators. ``lenient``:
    a sine or cosine the ring cannot expand (sin(q/2)) becomes an opaque constant instead of
    raising :class:`NotTrigPolynomial`.
    """

    def __init__(self, q: Sequence[sp.Symbol], revolute: Sequence[bool],
                 parameters: Iterable[sp.Symbol] = (), *, bare: Iterable[int] = (),
                 lenient: bool = False) -> None:
        self.q = tuple(q)
        self.revolute = tuple(revolute)
        self.bare = frozenset(bare)
        self.lenient = lenient
        self.index = {qi: i for i, qi in enumerate(self.q)}
        self.s = {i: sp.Dummy(f"s{i + 1}") for i in range(len(q)) if revolute[i]}
        self.c = {i: sp.Dummy(f"c{i + 1}") for i in range(len(q)) if revolute[i]}
        self.parameters = tuple(parameters)
        self.opaque: dict[sp.Expr, sp.Dummy] = {}
        self._own = set(self.s.values()) | set(self.c.values())
        self.saw_float = False
        self._gens: tuple[sp.Symbol, ...] | None = None
        self._constant_gen = sp.Dummy("one")
        self._known: list[sp.Poly] = []           # irreducible factors met so far
        self._rings: dict[sp.Expr, sp.Expr] = {}         # to_ring of compound expressions
        # raw factor -> half-angle factoring (None: irreducible)
        self._halves: dict[sp.Poly, tuple | None] = {}
        # factor_terms' results by (gens, terms): the blocks of the minors of a redundant
        # arm repeat (its result does not depend on the order of calls: see there)
        self._factored: dict[tuple, tuple[sp.Rational, list[tuple[sp.Poly, int]]]] = {}

    @classmethod
    def over(cls, symbols: Sequence[sp.Symbol], exprs: Iterable[sp.Expr]) -> "TrigRing":
        """The ring of ``exprs``, every symbol in them a variable: ``symbols`` first, in their
        order, then the others by name (a canonical order, whatever the hash seed). A symbol
        inside a sine or cosine is an angle, one outside every sine and cosine a plain
        variable, one met both ways both. Lenient (sin(q/2) is an opaque constant)."""
        exprs = [sp.sympify(e) for e in exprs]
        seen: set[sp.Symbol] = set().union(*(e.free_symbols for e in exprs))
        angles: set[sp.Symbol] = set()
        bare: set[sp.Symbol] = set()
        for e in exprs:
            trig = e.atoms(sp.sin, sp.cos)
            for atom in trig:
                angles |= atom.args[0].free_symbols
            bare |= e.xreplace({a: sp.Integer(1) for a in trig}).free_symbols
        first = [x for x in dict.fromkeys(symbols) if x in seen]
        order = first + sorted(seen - set(first), key=sp.default_sort_key)
        return cls(order, [x in angles for x in order],
                   bare=[i for i, x in enumerate(order) if x in angles and x in bare],
                   lenient=True)

    # -- generators ---------------------------------------------------------------------------
    @property
    def gens(self) -> tuple[sp.Symbol, ...]:
        if self._gens is None:
            out: list[sp.Symbol] = []
            for i in range(len(self.q)):
                out += [self.s[i], self.c[i]] if self.revolute[i] else [self.q[i]]
                if i in self.bare:
                    out.append(self.q[i])
            self._gens = tuple(out) + self.parameters + tuple(self.opaque.values())
            if not self._gens:                  # a ring of constants still has polynomials
                self._gens = (self._constant_gen,)
        return self._gens

    def joint_of(self, gen: sp.Symbol) -> int | None:
        """0-based joint index a generator belongs to (None for geometry and constants)."""
        for i in self.s:
            if gen == self.s[i] or gen == self.c[i]:
                return i
        return self.index.get(gen) if gen in self.index else None

    def joints(self, P: sp.Poly) -> tuple[int, ...]:
        """0-based indices of the joints ``P`` depends on."""
        used = set()
        for g in P.gens:
            if P.degree(g) > 0:
                j = self.joint_of(g)
                if j is not None:
                    used.add(j)
        return tuple(sorted(used))

    # -- expressions into the ring ----------------------------------------------------------
    def to_ring(self, expr: sp.Expr) -> sp.Expr:
        """``expr`` as a polynomial expression in the generators (exact rationals)."""
        expr = sp.sympify(expr)
        if expr.is_Rational:
            return expr
        if isinstance(expr, sp.Float):
            self.saw_float = True
            return exact(expr)
        if expr.is_Symbol:
            i = self.index.get(expr)
            if i is not None and self.revolute[i] and i not in self.bare:
                raise NotTrigPolynomial(f"{expr} appears outside sin and cos")
            if i is not None or expr in self.parameters or expr in self._own:
                return expr
            return self._opaque(expr)
        got = self._rings.get(expr)
        if got is None:
            got = self._rings[expr] = self._to_ring(expr)
        return got

    def _to_ring(self, expr: sp.Expr) -> sp.Expr:
        """:meth:`to_ring` of a compound expression (memoised there: the entries of the
        Jacobians an analysis compares share most subexpressions; the memo's side effects,
        opaque generators and ``saw_float``, happened on the first call)."""
        if expr.is_Add:
            return sp.Add(*[self.to_ring(a) for a in expr.args])
        if expr.is_Mul:
            return sp.Mul(*[self.to_ring(a) for a in expr.args])
        if expr.is_Pow and expr.exp.is_Integer and expr.exp >= 0:
            return _power(self.to_ring(expr.base), int(expr.exp))
        if isinstance(expr, (sp.sin, sp.cos)) and expr.args[0].has(*self.q):
            try:
                return self._trig(expr.args[0], isinstance(expr, sp.cos))
            except NotTrigPolynomial:
                if not self.lenient:
                    raise
                return self._opaque(expr)
        if expr.has(*self.q) and not self.lenient:
            raise NotTrigPolynomial(f"{expr} is not a polynomial in sines and cosines of the "
                                    "joint angles")
        if expr.is_number and expr.has(sp.sin, sp.cos):
            # sin(1) of a numeric angle that is not a multiple of pi/12 (those are radicals):
            # as a generator it would forget sin(1)^2 + cos(1)^2 = 1, so it is a decimal, as
            # the chain products make it (derive.kinematics.chain.rotate)
            self.saw_float = True
            return exact(sp.Float(expr.evalf(18), 18))
        return self._opaque(expr)             # sqrt(2), pi, sin(alpha): exact, as a generator

    def _opaque(self, expr: sp.Expr) -> sp.Dummy:
        if expr not in self.opaque:
            self.opaque[expr] = sp.Dummy(f"k{len(self.opaque) + 1}")
            self._own.add(self.opaque[expr])
            self._gens = None
        return self.opaque[expr]

    def _trig(self, arg: sp.Expr, cosine: bool) -> sp.Expr:
        """cos or sin of sum(k_i q_i) + constant, expanded by the addition formulas."""
        arg = sp.expand(arg)
        coeffs: dict[int, int] = {}
        for qi, i in self.index.items():
            k = arg.coeff(qi)
            if k == 0:
                continue
            if not self.revolute[i] or not k.is_Integer:
                raise NotTrigPolynomial(f"{'cos' if cosine else 'sin'}({arg}) is not a trig "
                                        "polynomial in the revolute joint angles")
            coeffs[i] = int(k)
        const = arg - sum(k * self.q[i] for i, k in coeffs.items())
        if const.has(*self.q):
            raise NotTrigPolynomial(f"angle {arg} is not linear in the joint variables")
        cc, ss = self.to_ring(sp.cos(const)), self.to_ring(sp.sin(const))
        for i, k in sorted(coeffs.items()):
            c1, s1 = self.c[i], self.s[i] if k > 0 else -self.s[i]
            ck, sk = sp.Integer(1), sp.Integer(0)
            for _ in range(abs(k)):
                ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
            cc, ss = cc * ck - ss * sk, ss * ck + cc * sk
        return sp.expand(cc if cosine else ss)

    def poly(self, expr: sp.Expr) -> sp.Poly:
        return sp.Poly(sp.expand(self.to_ring(expr)), *self.gens, domain=sp.QQ)

    def normal(self, P: sp.Poly) -> sp.Poly:
        """``P`` in the normal form of the ring: degree at most one in every s_i (s_i^2 is
        1 - c_i^2), and below q in every opaque root k = b^(p/q) of a polynomial b (k^q is
        b^p, so sqrt(3)^2 is 3). Two polynomials are equal as functions iff their normal forms
        are (given that the opaque constants are independent)."""
        P = P.set_domain(sp.QQ)
        rules: list[tuple[sp.Symbol, int, sp.Expr]] = []
        for i in self.s:
            rules.append((self.s[i], 2, 1 - self.c[i] ** 2))
        for e, k in list(self.opaque.items()):
            if (e.is_Pow and e.exp.is_Rational and e.exp.q > 1 and e.exp.p > 0
                    and not e.base.has(*self.q)):
                rules.append((k, int(e.exp.q), sp.expand(self.to_ring(e.base ** e.exp.p))))
        gens = self.gens
        P = sp.Poly(P.as_expr(), *gens, domain=sp.QQ) if P.gens != gens else P
        pos = {g: n for n, g in enumerate(gens)}
        live = [(pos[g], top, sp.Poly(value, *gens, domain=sp.QQ)) for g, top, value in rules
                if P.degree(g) >= top]
        while live:
            powers: dict[tuple[int, int], sp.Poly] = {}
            acc = sp.Poly(0, *gens, domain=sp.QQ)
            plain: dict[tuple[int, ...], sp.Rational] = {}
            for monom, coeff in P.terms():
                monom = list(monom)
                factor = None
                for k, (n, top, value) in enumerate(live):
                    t, monom[n] = divmod(monom[n], top)
                    if t:
                        if (k, t) not in powers:
                            powers[(k, t)] = value ** t
                        factor = powers[(k, t)] if factor is None else factor * powers[(k, t)]
                if factor is None:
                    plain[tuple(monom)] = plain.get(tuple(monom), 0) + coeff
                else:
                    term = sp.Poly.from_dict({tuple(monom): coeff}, *gens, domain=sp.QQ)
                    acc = acc + term * factor
            P = acc + sp.Poly.from_dict(plain, *gens, domain=sp.QQ) if plain else acc
            live = [(n, top, value) for n, top, value in live if P.degree(gens[n]) >= top]
        return P

    # -- back to trigonometric expressions --------------------------------------------------
    def substitution(self) -> dict[sp.Symbol, sp.Expr]:
        subs: dict[sp.Symbol, sp.Expr] = {}
        for i in self.s:
            subs[self.s[i]] = sp.sin(self.q[i])
            subs[self.c[i]] = sp.cos(self.q[i])
        for e, d in self.opaque.items():
            subs[d] = e
        return subs

    def to_expr(self, P: sp.Poly) -> sp.Expr:
        """``P`` with s_i -> sin(q_i), c_i -> cos(q_i): a direct, uncontracted translation."""
        return P.as_expr().xreplace(self.substitution())

    def contracted(self, P: sp.Poly, floats: bool = False) -> sp.Expr:
        """``P`` in trig form with angle sums contracted (c2*c3 - s2*s3 -> cos(q2 + q3)).

        With ``floats`` non-integer rational coefficients print as decimals again."""
        return self.contracted_terms(self.contraction(P), floats)

    def contraction(self, P: sp.Poly) -> dict[tuple, sp.Rational]:
        """The contracted terms :meth:`contracted` prints (those of -P are these negated)."""
        return contract(self._trig_terms(P))

    def contracted_terms(self, terms: dict[tuple, sp.Rational], floats: bool = False
                         ) -> sp.Expr:
        """:meth:`contracted` from a :meth:`contraction`."""
        subs = {d: e for e, d in self.opaque.items()}
        rest_gens = self._rest_gens
        rests: dict[tuple, sp.Expr] = {}            # each piece built once per call
        trig: dict[tuple, sp.Expr] = {}
        out = []
        for (rest, atoms), coeff in sorted(terms.items(), key=lambda t: _term_key(t[0])):
            value = sp.Float(coeff, 15) if floats and not coeff.is_Integer else coeff
            factor = rests.get(rest)
            if factor is None:
                factor = rests[rest] = sp.Mul(*[g ** e for g, e in zip(rest_gens, rest)]
                                              ).xreplace(subs)
            for atom in atoms:
                f = trig.get(atom)
                if f is None:
                    kind, joints = atom
                    angle = sp.Add(*[self.q[j] for j in sorted(joints)])
                    f = trig[atom] = sp.sin(angle) if kind == "s" else sp.cos(angle)
                factor *= f
            out.append(value * factor)
        return sp.Add(*out)

    @property
    def _rest_gens(self) -> tuple[sp.Symbol, ...]:
        trig = set(self.s.values()) | set(self.c.values())
        return tuple(g for g in self.gens if g not in trig)

    def _trig_terms(self, P: sp.Poly) -> dict[tuple, sp.Rational]:
        """Terms keyed by (exponents of the non-trig generators, sorted trig atoms)."""
        pos = {g: k for k, g in enumerate(P.gens)}
        rest_pos = [pos[g] for g in self._rest_gens]
        out: dict[tuple, sp.Rational] = {}
        for monom, coeff in P.terms():
            atoms: list[tuple[str, frozenset[int]]] = []
            for i in self.s:
                atoms += [("s", frozenset({i}))] * monom[pos[self.s[i]]]
                atoms += [("c", frozenset({i}))] * monom[pos[self.c[i]]]
            key = (tuple(monom[k] for k in rest_pos), tuple(sorted(atoms, key=_atom_key)))
            out[key] = out.get(key, 0) + sp.Rational(coeff)
        return out

    # -- determinants ----------------------------------------------------------------------
    def det_terms(self, M: sp.Matrix) -> tuple[tuple[sp.Symbol, ...], dict]:
        """det M for a square matrix of expressions in the ring, as (generators, terms):
        monomial -> rational, the form :meth:`factor_terms` takes. The entries go into
        the ring, the determinant is expanded in minors of the leading rows (each computed
        once, 2^n of them) with FLINT's polynomial arithmetic."""
        entries = [[self.to_ring(M[i, j]) for j in range(M.cols)] for i in range(M.rows)]
        gens = self.gens                  # after to_ring: the opaque constants it met
        ctx = flint.fmpq_mpoly_ctx.get(tuple(f"x{i}" for i in range(len(gens))), "lex")
        gen, memo = dict(zip(gens, ctx.gens())), {}
        A = [[_into_flint(e, gen, ctx, memo) for e in row] for row in entries]
        n = M.rows
        minors = {(): ctx.from_dict({(0,) * len(gens): 1})}
        for k in range(n):               # minors of rows 0..k over every set of k+1 columns
            row = A[k]
            nxt = {}
            for cols, D in minors.items():
                if D == 0:
                    continue
                for j in range(n):
                    if j in cols or row[j] == 0:
                        continue
                    key = tuple(sorted(cols + (j,)))
                    sign = -1 if (k + key.index(j)) % 2 else 1
                    term = row[j] * D
                    nxt[key] = nxt[key] + sign * term if key in nxt else sign * term
            minors = nxt
        det = minors.get(tuple(range(n)))
        if det is None:
            return gens, {}
        return gens, {tuple(map(int, m)): sp.QQ(int(c.p), int(c.q))
                      for m, c in det.to_dict().items() if c}

    # -- factoring -------------------------------------------------------------------------
    def factor(self, P: sp.Poly) -> tuple[sp.Rational, list[tuple[sp.Poly, int]]]:
        """P = constant * prod(f^m) modulo s_i^2 + c_i^2 = 1, each f primitive over the
        integers with a positive leading coefficient, irreducible as a trig polynomial and in
        normal form (degree <= 1 in each s_i)."""
        if P.is_zero:
            return sp.Integer(0), []
        if P.domain != sp.QQ:
            P = P.set_domain(sp.QQ)
        return self.factor_terms(P.gens, P.rep.to_dict())

    def factor_terms(self, gens: tuple[sp.Symbol, ...], terms: dict
                     ) -> tuple[sp.Rational, list[tuple[sp.Poly, int]]]:
        """:meth:`factor` of the polynomial with ``terms`` (monomial -> rational) over
        ``gens``. The work runs on term dicts and FLINT polynomials (:class:`_Sparse`): a
        sympy Poly in twenty generators is a dense recursive list, and walking it was most
        of the time. Only the factors returned are sympy Polys.

        Memoised by (gens, terms): the result is a function of them alone. Earlier calls
        only decide which factors are found by division instead of factoring
        (:meth:`_factor_list`), and every later step orders what it meets canonically
        (odd half-angle forms are paired in :class:`_SortKey` order, the factors are returned
        in it)."""
        terms = {m: c for m, c in terms.items() if c}
        if not terms:
            return sp.Integer(0), []
        key = (tuple(gens), frozenset(terms.items()))
        got = self._factored.get(key)
        if got is None:
            got = self._factored[key] = self._factor_terms(gens, terms)
        return got[0], list(got[1])

    def _factor_terms(self, gens: tuple[sp.Symbol, ...], terms: dict
                      ) -> tuple[sp.Rational, list[tuple[sp.Poly, int]]]:
        constant, raw = self._factor_list(_Sparse(gens, terms))
        constant = sp.Rational(constant)
        forms: list[tuple[_Sparse, int, bool]] = []  # (factor, multiplicity, half-angle form?)
        for R, m in raw:
            joints = self._trig_joints(R)
            if self._multilinear(R) and len(joints) != 1:
                # degree <= 1 in each of several joints: R is in normal form, and a
                # factorization in the ring would split its joints between the factors,
                # which polynomial factoring already sees. Its half-angle pieces could only
                # regroup with others' into another, equally valid product; one-joint
                # factors do go through, so that (1 - c)(1 + c) becomes s^2.
                forms.append((R, m, False))
                continue
            if R.key not in self._halves:
                # only the joints where R has degree 2 or more go to half angles: in a joint
                # of degree 1 a ring factorization leaves the joint to one factor, linear in
                # (s, c), whose product with the others needs no s^2 + c^2 = 1 in that joint
                # (degrees in a joint add up), so polynomial factoring sees it there
                if len(joints) > 1:
                    joints = [i for i in joints if self._degree(R, i) >= 2]
                H = self._homogenize(R, joints)
                if not H.terms:
                    self._halves[R.key] = (sp.Integer(0), [])
                elif self._stays_irreducible(R, H, joints):
                    self._halves[R.key] = None
                else:
                    self._halves[R.key] = _factor_sparse(H)
            if self._halves[R.key] is None:
                forms.append((R, m, False))
                continue
            content, parts = self._halves[R.key]
            if content == 0:
                return sp.Integer(0), []
            constant *= sp.Rational(content) ** m
            forms += [(F, e * m, True) for F, e in parts]
        out: dict[_Sparse, int] = {}
        for F, m in self._full_angle(forms):
            k, G = _primitive(F)
            constant *= k ** m
            if G.total_degree() == 0:
                constant *= sp.Rational(_rational(G.terms[(0,) * len(G.gens)])) ** m
            else:
                out[G] = out.get(G, 0) + m
        return constant, [(G.poly(), m) for G, m in sorted(out.items(),
                                                             key=lambda t: _SortKey(t[0]))]

    def _factor_list(self, P: "_Sparse") -> tuple[sp.Expr, list[tuple["_Sparse", int]]]:
        """P's factor list, with the irreducible factors of earlier calls divided out first.

        The minors of a redundant arm, and the blocks of one determinant, share most of their
        factors (s2, c5, an elbow factor): exact division by a known factor is cheap next to
        multivariate factoring, and what is left to factor is smaller."""
        found: list[tuple[_Sparse, int]] = []
        rest = P.flint()
        degrees = rest.degrees()
        for K in self._known:
            if K.gens != P.gens:
                continue
            m = 0
            Kf = K.flint()
            while rest.total_degree() >= Kf.total_degree() and all(
                    a >= b for a, b in zip(degrees, Kf.degrees())):
                quotient, remainder = divmod(rest, Kf)
                if remainder != 0:
                    break
                rest, m = quotient, m + 1
                degrees = rest.degrees()
            if m:
                found.append((K, m))
        constant, raw = _factor_sparse(_Sparse.of_flint(P.gens, rest))
        for R, _ in raw:
            if R not in self._known:
                self._known.append(R)
        return constant, found + raw

    def _multilinear(self, R: "_Sparse") -> bool:
        pos = R.pos
        return all(m[pos[self.s[i]]] + m[pos[self.c[i]]] <= 1
                   for i in self.s if self.s[i] in pos for m in R.terms)

    def _trig_joints(self, R: "_Sparse") -> list[int]:
        return [i for i in self.s
                if self.s[i] in R.pos and (R.degree(self.s[i]) > 0 or R.degree(self.c[i]) > 0)]

    @property
    def half(self) -> dict[int, tuple[sp.Dummy, sp.Dummy]]:
        """u_i = sin(q_i/2), v_i = cos(q_i/2) for every revolute joint."""
        if not hasattr(self, "_half"):
            self._half = {i: (sp.Dummy(f"u{i + 1}"), sp.Dummy(f"v{i + 1}")) for i in self.s}
        return self._half

    def _stays_irreducible(self, R: "_Sparse", H: "_Sparse", joints: list[int]) -> bool:
        """True when the half-angle form ``H`` of ``R`` is shown irreducible cheaply, so that
        R (irreducible as a polynomial, degree <= 1 in the sines of ``joints``) is its own
        factorization in the ring: the half-angle factoring would give back exactly R.

        H with v_i = 1 (u_i = tan(q_i/2)) and every other generator at a fixed random integer
        is a polynomial in a few variables only. A factorization H = A B would survive that
        (each of A, B has positive degree in some (u_i, v_i), and while the degree of H in each
        u_i is kept, no v_i divides H and no degree drops), so if the specialization is
        irreducible, H is. Otherwise nothing is decided and H is factored in full."""
        pos = R.pos
        if any(m[pos[self.s[i]]] > 1 for i in joints for m in R.terms):
            return False
        hpos = H.pos
        t = [hpos[self.half[i][0]] for i in joints]
        skip = set(t) | {hpos[self.half[i][1]] for i in joints}
        rng = random.Random(0)
        value = {k: rng.randrange(2, 2 ** 20) for k in range(len(H.gens)) if k not in skip}
        special: dict[tuple[int, ...], object] = {}
        for monom, coeff in H.terms.items():
            key = tuple(monom[k] for k in t)
            x = coeff
            for k, e in enumerate(monom):
                if e and k in value:
                    x *= value[k] ** e
            special[key] = special.get(key, 0) + x
        special = {k: v for k, v in special.items() if v}
        if not special:
            return False
        for n, i in enumerate(joints):
            if max(k[n] for k in special) != H.form_degree(*self.half[i]):
                return False
        gens = tuple(self.half[i][0] for i in joints)
        _, parts = _factor_sparse(_Sparse(gens, special))
        return len(parts) == 1 and parts[0][1] == 1

    def _degree(self, R: "_Sparse", i: int) -> int:
        """The degree of ``R`` in joint i's (s_i, c_i) together."""
        return R.form_degree(self.s[i], self.c[i])

    def _full_angle(self, forms: list[tuple["_Sparse", int, bool]]
                    ) -> list[tuple["_Sparse", int]]:
        """Half-angle forms back to trig polynomials: u^2 + v^2 (= 1) dropped, odd forms
        multiplied in pairs (u v -> s/2 before u u -> (1 - c)/2), then u, v eliminated."""
        plain: list[tuple[_Sparse, int]] = []
        even: list[_Sparse] = []
        odd: list[tuple[_Sparse, tuple[int, ...]]] = []
        joints = sorted(self.half)
        for F, m, form in forms:
            if not form:
                plain.append((F, m))
                continue
            if self._is_unit(F):
                continue
            parity = tuple(F.form_degree(*self.half[i]) % 2 for i in joints)
            for _ in range(m):
                (odd.append((F, parity)) if any(parity) else even.append(F))
        even += _pair(odd, lambda F: len(self._from_half(F).terms))
        counted: dict[_Sparse, int] = {}
        for F in even:
            counted[F] = counted.get(F, 0) + 1
        return plain + [(self._from_half(F), m) for F, m in counted.items()]

    def _is_unit(self, F: "_Sparse") -> bool:
        """F is u_i^2 + v_i^2 for some joint i (which is 1)."""
        if len(F.terms) != 2 or any(c != 1 for c in F.terms.values()):
            return False
        pos = F.pos
        for u, v in self.half.values():
            if u in pos and v in pos:
                square = [0] * len(F.gens)
                square[pos[u]] = 2
                other = list(square)
                other[pos[u]], other[pos[v]] = 0, 2
                if set(F.terms) == {tuple(square), tuple(other)}:
                    return True
        return False

    def _homogenize(self, R: "_Sparse", joints: list[int]) -> "_Sparse":
        """R as a form in the half angles of ``joints``: each joint's (s, c) degree made
        uniform with 1 = u^2 + v^2, then s = 2uv, c = v^2 - u^2. Over the ring's generators
        and every u_i, v_i; the s_i, c_i of the other joints stay as they are."""
        gens = self.gens + tuple(g for i in sorted(self.half) for g in self.half[i])
        gpos = {g: k for k, g in enumerate(gens)}
        move = [gpos[g] for g in R.gens]
        rpos = R.pos
        sites = []
        for i in joints:
            ks, kc = rpos[self.s[i]], rpos[self.c[i]]
            top = R.form_degree(self.s[i], self.c[i])
            u, v = self.half[i]
            sites.append((ks, kc, top, gpos[u], gpos[v]))
        out: dict[tuple[int, ...], object] = {}
        for monom, coeff in R.terms.items():
            base = [0] * len(gens)
            for k, e in enumerate(monom):
                base[move[k]] = e
            parts = []
            for ks, kc, top, pu, pv in sites:
                es, ec = monom[ks], monom[kc]
                base[move[ks]] = base[move[kc]] = 0
                parts.append((pu, pv, _fmpq_terms(_half_expansion(es, ec, top))))
            _accumulate(out, base, _to_fmpq(coeff), parts)
        return _Sparse(gens, _from_fmpq(out))

    def _from_half(self, F: "_Sparse") -> "_Sparse":
        """An even form back in the ring: u^2 -> (1 - c)/2, v^2 -> (1 + c)/2, u v -> s/2."""
        gens = self.gens
        gpos = {g: k for k, g in enumerate(gens)}
        fpos = F.pos
        move = [(k, gpos[g]) for k, g in enumerate(F.gens) if g in gpos]
        sites = [(fpos[u], fpos[v], gpos[self.s[i]], gpos[self.c[i]])
                 for i, (u, v) in self.half.items() if u in fpos]
        out: dict[tuple[int, ...], object] = {}
        for monom, coeff in F.terms.items():
            base = [0] * len(gens)
            for k, n in move:
                base[n] = monom[k]
            parts = []
            for ku, kv, ps, pc in sites:
                a, b = monom[ku], monom[kv]
                if a == b == 0:
                    continue
                parts.append((ps, pc, _fmpq_terms(_full_expansion(a, b))))
            _accumulate(out, base, _to_fmpq(coeff), parts)
        return _Sparse(gens, _from_fmpq(out))

# -- FLINT ---------------------------------------------------------------------------------
def _context(n: int) -> flint.fmpz_mpoly_ctx:
    return flint.fmpz_mpoly_ctx.get(tuple(f"x{i}" for i in range(n)), "lex")


def flint_factor_list(P: sp.Poly) -> tuple[sp.Rational, list[tuple[sp.Poly, int]]]:
    """``P.factor_list()`` for a polynomial over QQ or ZZ, computed by FLINT."""
    terms = P.terms()
    if not terms:
        return sp.Integer(0), []
    gens = P.gens
    coeffs = [sp.Rational(c) for _, c in terms]
    den = lcm(*(int(c.q) for c in coeffs))
    ctx = _context(len(gens))
    F = ctx.from_dict({m: int(c.p) * (den // int(c.q)) for (m, _), c in zip(terms, coeffs)})
    content, parts = F.factor()
    constant = sp.Rational(int(content), den)
    out: list[tuple[sp.Poly, int]] = []
    for G, m in parts:
        poly = sp.Poly.from_dict({k: int(v) for k, v in G.to_dict().items()}, *gens,
                                 domain=P.domain)
        if poly.LC() < 0:
            poly = -poly
            constant *= (-1) ** int(m)
        out.append((poly, int(m)))
    out.sort(key=lambda t: (len(t[0].rep.to_list()), t[1], t[0].rep.to_list()))
    return constant, out


# -- helpers ---------------------------------------------------------------------------------
def factor_poly(P: sp.Poly) -> tuple[sp.Expr, list[tuple[sp.Poly, int]]]:
    """``P.factor_list()``, computed by FLINT: deterministic (no random draws, so the same in
    every process) and fast (module docstring). The generators ``P`` does not use are left
    out while it is factored (the factors come back over all of them)."""
    if P.is_ground:
        return P.LC(), []
    used = P.exclude() if len(P.gens) > 1 else P
    constant, raw = flint_factor_list(used)
    if used.gens == P.gens:
        return constant, raw
    pos = [P.gens.index(g) for g in used.gens]
    out = []
    for F, m in raw:
        terms = {}
        for monom, coeff in F.terms():
            full = [0] * len(P.gens)
            for n, e in zip(pos, monom):
                full[n] = e
            terms[tuple(full)] = coeff
        out.append((sp.Poly.from_dict(terms, *P.gens, domain=F.domain), m))
    return constant, out


# -- term dicts ----------------------------------------------------------------------------
_QQ = sp.QQ


def _rational(c) -> sp.Rational:
    """A QQ domain element (or int) as a sympy Rational."""
    return sp.Rational(int(_QQ.numer(_QQ.convert(c))), int(_QQ.denom(_QQ.convert(c))))


class _Sparse:
    """A polynomial as a dict monomial -> nonzero QQ coefficient over ``gens``: what the trig
    ring's factoring works on (a sympy Poly is dense and recursive, so walking its terms
    costs as much as the arithmetic). Equal polynomials over the same generators are equal
    (and hash alike); :meth:`poly` is the sympy Poly."""

    __slots__ = ("gens", "terms", "_key", "_pos", "_flint")

    def __init__(self, gens: tuple[sp.Symbol, ...], terms: dict) -> None:
        self.gens = tuple(gens)
        self.terms = terms
        self._key = self._pos = self._flint = None

    @classmethod
    def of_flint(cls, gens: tuple[sp.Symbol, ...], F) -> "_Sparse":
        out = cls(gens, {tuple(map(int, m)): _QQ(int(c.p), int(c.q))
                         for m, c in F.to_dict().items() if c})
        out._flint = F
        return out

    @property
    def key(self) -> tuple:
        if self._key is None:
            self._key = (self.gens, frozenset(self.terms.items()))
        return self._key

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other) -> bool:
        return isinstance(other, _Sparse) and self.gens == other.gens and \
            self.terms == other.terms

    @property
    def pos(self) -> dict[sp.Symbol, int]:
        if self._pos is None:
            self._pos = {g: k for k, g in enumerate(self.gens)}
        return self._pos

    def degree(self, g: sp.Symbol) -> int:
        k = self.pos[g]
        return max((m[k] for m in self.terms), default=0)

    def form_degree(self, a: sp.Symbol, b: sp.Symbol) -> int:
        """Degree in the two generators together (0 when absent)."""
        pos = self.pos
        if a not in pos or b not in pos:
            return 0
        i, j = pos[a], pos[b]
        return max(m[i] + m[j] for m in self.terms)

    def total_degree(self) -> int:
        return max((sum(m) for m in self.terms), default=0)

    def flint(self):
        """The same polynomial in FLINT (fmpq_mpoly, lex order of ``gens``)."""
        if self._flint is None:
            ctx = flint.fmpq_mpoly_ctx.get(tuple(f"x{i}" for i in range(len(self.gens))),
                                           "lex")
            self._flint = ctx.from_dict({m: flint.fmpq(int(_QQ.numer(c)), int(_QQ.denom(c)))
                                         for m, c in self.terms.items()})
        return self._flint

    def __mul__(self, other: "_Sparse") -> "_Sparse":
        assert self.gens == other.gens
        return _Sparse.of_flint(self.gens, self.flint() * other.flint())

    def poly(self) -> sp.Poly:
        return sp.Poly.from_dict(self.terms or {(0,) * len(self.gens): 0}, *self.gens,
                                 domain=sp.QQ)

    def text(self) -> str:
        return str(self.poly().as_expr())


class _SortKey:
    """The order of factors: total degree, then term count, then printed form (made only
    to break a tie)."""

    __slots__ = ("F", "head", "_text")

    def __init__(self, F: _Sparse) -> None:
        self.F, self.head, self._text = F, (F.total_degree(), len(F.terms)), None

    @property
    def text(self) -> str:
        if self._text is None:
            self._text = self.F.text()
        return self._text

    def __lt__(self, other: "_SortKey") -> bool:
        if self.head != other.head:
            return self.head < other.head
        return self.text < other.text


def _factor_sparse(P: _Sparse) -> tuple[sp.Rational, list[tuple[_Sparse, int]]]:
    """:func:`factor_poly` on a term dict: FLINT's factoring (deterministic and fast) of P
    over the generators it uses, each factor primitive over the integers with a positive
    leading coefficient in the lex order of the generators, over all of P's generators."""
    terms = P.terms
    if not terms:
        return sp.Integer(0), []
    n = len(P.gens)
    used = [k for k in range(n) if any(m[k] for m in terms)]
    if not used:
        return _rational(terms[(0,) * n]), []
    den = lcm(*(int(_QQ.denom(c)) for c in terms.values()))
    ctx = _context(len(used))
    F = ctx.from_dict({tuple(m[k] for k in used): int(_QQ.numer(c)) * (den // int(_QQ.denom(c)))
                       for m, c in terms.items()})
    content, parts = F.factor()
    constant = sp.Rational(int(content), den)
    out: list[tuple[_Sparse, int]] = []
    for G, m in parts:
        d = {}
        for monom, c in G.to_dict().items():
            full = [0] * n
            for k, e in zip(used, monom):
                full[k] = int(e)
            d[tuple(full)] = _QQ(int(c))
        if d[max(d)] < 0:                   # the leading coefficient in lex order
            d = {k: -c for k, c in d.items()}
            constant *= (-1) ** int(m)
        out.append((_Sparse(P.gens, d), int(m)))
    return constant, out


def _binomial_terms(a: tuple, b: tuple, n: int) -> dict[tuple[int, int], object]:
    """(a0 x^a1 y^a2 + b0 x^b1 y^b2)^n as {(x exponent, y exponent): coefficient}."""
    out: dict[tuple[int, int], object] = {}
    a0, b0 = _QQ.convert(a[0]), _QQ.convert(b[0])
    for k in range(n + 1):
        key = (a[1] * (n - k) + b[1] * k, a[2] * (n - k) + b[2] * k)
        out[key] = out.get(key, _QQ(0)) + _QQ(comb(n, k)) * a0 ** (n - k) * b0 ** k
    return out


def _times(p: dict[tuple[int, int], object], q: dict[tuple[int, int], object]
           ) -> dict[tuple[int, int], object]:
    out: dict[tuple[int, int], object] = {}
    for (a, b), x in p.items():
        for (c, d), y in q.items():
            out[(a + c, b + d)] = out.get((a + c, b + d), 0) + x * y
    return {k: v for k, v in out.items() if v}


@lru_cache(maxsize=None)
def _half_expansion(es: int, ec: int, top: int) -> dict[tuple[int, int], object]:
    """s^es c^ec (s^2 + c^2)^(top - es - ec) with s = 2uv, c = v^2 - u^2, as {(u, v): coeff}
    (memoised: callers only read it)."""
    out = {(es, es): _QQ(2) ** es}
    out = _times(out, _binomial_terms((1, 0, 2), (-1, 2, 0), ec))
    return _times(out, _binomial_terms((1, 2, 0), (1, 0, 2), top - es - ec))


@lru_cache(maxsize=None)
def _full_expansion(a: int, b: int) -> dict[tuple[int, int], object]:
    """u^a v^b (a + b even) with u v -> s/2, then u^2 -> (1 - c)/2, v^2 -> (1 + c)/2, as
    {(s, c): coeff} (memoised: callers only read it)."""
    half = _QQ(1, 2)
    out = {(0, 0): _QQ(1)}
    if a % 2:
        out, a, b = {(1, 0): half}, a - 1, b - 1
    out = _times(out, _binomial_terms((half, 0, 0), (-half, 0, 1), a // 2))
    return _times(out, _binomial_terms((half, 0, 0), (half, 0, 1), b // 2))


def _to_fmpq(c) -> flint.fmpq:
    return flint.fmpq(int(c.numerator), int(c.denominator))


_FMPQ_TERMS: dict[int, tuple[dict, dict]] = {}   # id of a memoised expansion -> (it, in fmpq)


def _fmpq_terms(expansion: dict) -> dict:
    """A memoised expansion's coefficients as FLINT rationals (kept with it): the sums of
    :func:`_accumulate` run in C, exact as the rationals they replace."""
    got = _FMPQ_TERMS.get(id(expansion))
    if got is None or got[0] is not expansion:
        got = _FMPQ_TERMS[id(expansion)] = (expansion, {k: _to_fmpq(v)
                                                        for k, v in expansion.items()})
    return got[1]


def _from_fmpq(out: dict) -> dict:
    """:func:`_accumulate`'s sums back as the ring's rationals, zeros dropped."""
    return {m: _QQ(int(c.p), int(c.q)) for m, c in out.items() if c != 0}


def _accumulate(out: dict[tuple[int, ...], object], base: list[int], coeff,
                parts: list[tuple[int, int, dict[tuple[int, int], object]]]) -> None:
    """out += coeff * x^base * prod(expansion at its two generator positions)."""
    terms = [(tuple(base), coeff)]
    for p1, p2, expansion in parts:
        nxt = []
        for monom, c in terms:
            for (e1, e2), x in expansion.items():
                m = list(monom)
                m[p1] += e1
                m[p2] += e2
                nxt.append((tuple(m), c * x))
        terms = nxt
    for monom, c in terms:
        out[monom] = out.get(monom, 0) + c


def _pair(odd: list[tuple[_Sparse, tuple[int, ...]]], size) -> list[_Sparse]:
    """Multiply half-angle factors into even forms, cheapest products first (u*v -> s)."""
    out: list[_Sparse] = []
    pending = sorted(odd, key=lambda t: _SortKey(t[0]))
    while pending:
        F, p = pending.pop(0)
        best = None
        for k, (G, r) in enumerate(pending):
            q = tuple(a ^ b for a, b in zip(p, r))
            score = (sum(q), size(F * G) if not any(q) else 0, k)
            if best is None or score < best[0]:
                best = (score, k, q)
        if best is None:
            raise ArithmeticError("unpaired half-angle factor: not a trig polynomial")
        _, k, q = best
        G, _ = pending.pop(k)
        if any(q):
            pending.insert(0, (F * G, q))
        else:
            out.append(F * G)
    return out


def _primitive(F: _Sparse) -> tuple[sp.Rational, _Sparse]:
    """F = k * G with G having coprime integer coefficients and a positive leading
    coefficient (lex order)."""
    terms = F.terms
    den = lcm(*(int(_QQ.denom(c)) for c in terms.values()))
    nums = {m: int(_QQ.numer(c)) * (den // int(_QQ.denom(c))) for m, c in terms.items()}
    content = gcd(*nums.values())
    k = sp.Rational(content, den)
    if nums[max(nums)] < 0:
        k, content = -k, -content
    return k, _Sparse(F.gens, {m: _QQ(c // content) for m, c in nums.items()})


def _atom_key(atom: tuple[str, frozenset[int]]) -> tuple:
    return (tuple(sorted(atom[1])), atom[0])


def _term_key(key: tuple) -> tuple:
    rest, atoms = key
    return (tuple(-e for e in rest), tuple(_atom_key(a) for a in atoms))


def contract(terms: dict[tuple, sp.Rational]) -> dict[tuple, sp.Rational]:
    """Merge c_A c_B - s_A s_B -> c_{A+B} and s_A c_B + c_A s_B -> s_{A+B} (disjoint joint
    sets A, B, equal coefficients, the rest of the term equal) until nothing merges."""
    terms = {k: v for k, v in terms.items() if v != 0}
    changed = True
    while changed:
        changed = False
        for key in sorted(terms, key=_term_key):
            if key not in terms:
                continue
            rest, atoms = key
            coeff = terms[key]
            merged = _merge_one(terms, rest, atoms, coeff)
            if merged:
                changed = True
    return terms


def _merge_one(terms: dict, rest: tuple, atoms: tuple, coeff: sp.Rational) -> bool:
    for i in range(len(atoms)):
        for k in range(len(atoms)):
            if i == k:
                continue
            (ka, A), (kb, B) = atoms[i], atoms[k]
            if A & B:
                continue
            others = [a for n, a in enumerate(atoms) if n not in (i, k)]
            if ka == "c" and kb == "c" and i < k:
                partner, sign, result = [("s", A), ("s", B)], -1, ("c", A | B)
            elif ka == "s" and kb == "c":
                partner, sign, result = [("c", A), ("s", B)], 1, ("s", A | B)
            else:
                continue
            pkey = (rest, tuple(sorted(others + partner, key=_atom_key)))
            if terms.get(pkey) != sign * coeff:
                continue
            del terms[(rest, atoms)]
            del terms[pkey]
            nkey = (rest, tuple(sorted(others + [result], key=_atom_key)))
            value = terms.get(nkey, 0) + coeff
            if value == 0:
                terms.pop(nkey, None)
            else:
                terms[nkey] = value
            return True
    return False


# -- the expression view (closed chains) ----------------------------------------------------
# Factors larger than this (sympy op count) are printed as they are.
FOLD_LIMIT = 400


def reduce_pythagorean(expr: sp.Expr) -> sp.Expr:
    """Expanded ``expr`` with every sin(x)^k, k >= 2, rewritten through 1 - cos(x)^2: how the
    seeds print a loop-closure equation (its sines and cosines of sums left as they are; the
    normal form of the ring, :func:`ring_normal`, expands those too)."""
    e = sp.expand(expr)
    powers = {p for p in e.atoms(sp.Pow)
              if isinstance(p.base, sp.sin) and p.exp.is_Integer and p.exp >= 2}
    if not powers:
        return e
    rep = {p: sp.sin(p.base.args[0]) ** (int(p.exp) % 2)
           * (1 - sp.cos(p.base.args[0]) ** 2) ** (int(p.exp) // 2) for p in powers}
    return sp.expand(e.xreplace(rep))


def ring_normal(expr: sp.Expr) -> sp.Expr:
    """``expr`` in the normal form of its ring (:meth:`TrigRing.over`,
    :meth:`TrigRing.normal`), as an expression: sines and cosines of sums expanded, degree at
    most one in every sine. Two expressions are equal as functions iff their normal forms are
    (for polynomials in sines and cosines of the variables)."""
    ring = TrigRing.over((), [expr])
    return ring.to_expr(ring.normal(ring.poly(expr)))


def normal_sizes(expr: sp.Expr) -> tuple[int, int] | None:
    """The number of terms of :func:`ring_normal` of ``expr`` (degree at most one in every
    sine) and of its other normal form (degree at most one in every cosine), found with
    FLINT: ``expr`` goes into the ring unexpanded and is reduced modulo s_i^2 + c_i^2 - 1 by
    division, with s_i (then c_i) leading. Much cheaper than expanding a large ``expr`` in
    sympy, for callers that only need to know whether a normal form is a single term. Opaque
    roots of numbers (sqrt(3)^2 = 3) are reduced as :meth:`TrigRing.normal` does; None when
    the ring meets another kind (a root of a parameter), which only that method reduces."""
    ring = TrigRing.over((), [expr])
    e = ring.to_ring(expr)
    roots = []                            # opaque k = b^(p/q) with b^p a number: k^q = b^p
    for x, k in ring.opaque.items():
        if x.is_Pow and x.exp.is_Rational and x.exp.q > 1:
            value = x.base ** x.exp.p
            if not value.is_Rational:
                return None
            roots.append((k, int(x.exp.q), value))
    gens = ring.gens
    n = len(gens)
    names = tuple(f"x{i}" for i in range(n))
    ctx = flint.fmpq_mpoly_ctx.get(names, "lex")
    P = _into_flint(e, dict(zip(gens, ctx.gens())), ctx, {})
    pairs = [(gens.index(ring.s[i]), gens.index(ring.c[i])) for i in ring.s]
    for ks, kc in pairs:                  # s_i before c_i: s_i^2 leads s_i^2 + c_i^2 - 1
        s_, c_ = ctx.gens()[ks], ctx.gens()[kc]
        P = divmod(P, s_ ** 2 + c_ ** 2 - 1)[1]
    for k, q, value in roots:             # k^q leads k^q - b^p
        P = divmod(P, ctx.gens()[gens.index(k)] ** q - flint.fmpq(int(value.p), int(value.q)))[1]
    sines = len(P)
    swap = list(range(n))                 # the same with c_i before s_i
    for ks, kc in pairs:
        swap[ks], swap[kc] = kc, ks
    Q = ctx.from_dict({tuple(m[swap[k]] for k in range(n)): c for m, c in P.to_dict().items()})
    for ks, kc in pairs:
        c_, s_ = ctx.gens()[ks], ctx.gens()[kc]
        Q = divmod(Q, c_ ** 2 + s_ ** 2 - 1)[1]
    return sines, len(Q)


def _into_flint(e: sp.Expr, gen: dict, ctx, memo: dict):
    """A polynomial expression in the ring's generators (:meth:`TrigRing.to_ring`) as a
    FLINT polynomial, shared subexpressions converted once."""
    got = memo.get(e)
    if got is not None:
        return got
    if e.is_Rational:
        out = ctx.from_dict({(0,) * ctx.nvars(): flint.fmpq(int(e.p), int(e.q))}) if e \
            else ctx.from_dict({})
    elif e.is_Symbol:
        out = gen[e]
    elif e.is_Add:
        out = ctx.from_dict({})
        for a in e.args:
            out += _into_flint(a, gen, ctx, memo)
    elif e.is_Mul:
        out = ctx.from_dict({(0,) * ctx.nvars(): 1})
        for a in e.args:
            out *= _into_flint(a, gen, ctx, memo)
    elif e.is_Pow and e.exp.is_Integer and e.exp >= 0:
        out = _into_flint(e.base, gen, ctx, memo) ** int(e.exp)
    else:
        raise NotTrigPolynomial(f"{e} is not a polynomial in the ring's generators")
    memo[e] = out
    return out


def fold(expr: sp.Expr) -> sp.Expr:
    """A small sum of products of sines and cosines folded into functions of sums."""
    if not expr.has(sp.sin, sp.cos) or sp.count_ops(expr) > FOLD_LIMIT:
        return expr
    folded = TR10i(expr)
    return folded if sp.count_ops(folded) <= sp.count_ops(expr) else expr


def factor_list(expr: sp.Expr, symbols: Sequence[sp.Symbol] = ()
                ) -> tuple[sp.Expr, list[tuple[sp.Expr, int]]]:
    """(constant, [(factor, multiplicity)]) of ``expr`` in the trig ring.

    The ring is :meth:`TrigRing.over` the symbols of ``expr`` (``symbols`` first, then the rest
    by name). The multiplicative pieces ``expr`` already has (``l1*l2*(a11*a22 + a12*a21)``, as
    a sparse determinant expansion gives them) are factored one at a time by
    :meth:`TrigRing.factor`, in the ring's normal form. A piece that stays irreducible keeps its
    own printed shape, so ``a11*a22*a33 + a12*a23*a31`` is not replaced by its expansion; the
    other factors are folded (``s1*c2 + c1*s2`` -> ``sin(theta1 + theta2)``) when that makes
    them smaller. Factors without symbols go into the constant; a factor and its negative
    count as one."""
    ring = TrigRing.over(symbols, [expr])
    const: sp.Expr = sp.Integer(1)
    found: list[list] = []                 # [factor key, shown = scale * f, multiplicity, scale]
    for piece in sp.Mul.make_args(sp.factor_terms(expr)):
        base, exp = piece.as_base_exp()
        if not exp.is_Integer or int(exp) < 1:
            base, exp = piece, sp.Integer(1)
        k = int(exp)
        if not base.free_symbols:
            const *= base ** k
            continue
        P = ring.normal(ring.poly(base))
        if P.is_zero:
            return sp.Integer(0), []
        c, facs = ring.factor(P)
        const *= c ** k
        single = len(facs) == 1 and facs[0][1] == 1
        for F, j in facs:
            f = ring.to_expr(F)
            if not f.free_symbols:
                const *= f ** (j * k)
                continue
            key = F.as_expr()          # primitive, positive leading coefficient: f and -f meet
            for entry in found:
                if entry[0] == key:
                    entry[2] += j * k
                    break
            else:
                if single and isinstance(base, sp.Add):
                    found.append([key, fold(base), j * k, c])     # base = c * f
                else:
                    found.append([key, fold(f), j * k, sp.Integer(1)])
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
    ring = TrigRing.over(symbols, [g, h])
    a, b = ring.to_ring(g), ring.to_ring(h)
    if ring.normal(ring.poly(a - b)).is_zero:
        return 1
    return -1 if ring.normal(ring.poly(a + b)).is_zero else 0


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
