"""The ring of sines and cosines of joint angles, where Jacobian determinants are factored.

Entries of a serial Jacobian are polynomials in s_i = sin(q_i), c_i = cos(q_i) (revolute
joints), the prismatic variables, the geometry parameters and a few opaque constants (such as
sin of a symbolic twist). :class:`TrigRing` maps expressions into that polynomial ring over
the rationals (floats are converted exactly, from their shortest decimal form, so factoring is
exact) and back.

The ring Q[s, c]/(s^2 + c^2 - 1) is not a unique factorization domain (s^2 = (1 - c)(1 + c)),
so plain polynomial factoring can miss factors that only appear modulo s^2 + c^2 = 1. The
half-angle forms fix that: with u = sin(q/2), v = cos(q/2),

    s = 2 u v,   c = v^2 - u^2,   1 = u^2 + v^2,

a trig polynomial of degree k becomes a form of degree 2k in (u, v), the identity
s^2 + c^2 = 1 holds exactly, and forms factor uniquely. :meth:`TrigRing.factor` factors there,
drops u^2 + v^2 (which is 1), pairs the odd (half-angle) factors back into trig polynomials
(u v -> s/2) and returns each factor in the normal form of the ring (degree <= 1 in each s_i).
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence

import sympy as sp

def exact(value: sp.Float) -> sp.Rational:
    """A float as the rational its shortest decimal form denotes (0.4318 -> 2159/5000)."""
    return sp.Rational(format(float(value), ".15g"))


class NotTrigPolynomial(ValueError):
    """An expression outside the ring (e.g. sin of a prismatic variable)."""


class TrigRing:
    """Q[s_i, c_i (revolute joints), q_i (prismatic joints), parameters, opaque constants].

    Generators are dummies so that no parameter name can clash with them. Convert every
    expression with :meth:`to_ring` before making polynomials with :meth:`poly`, since opaque
    constants met on the way become generators.
    """

    def __init__(self, q: Sequence[sp.Symbol], revolute: Sequence[bool],
                 parameters: Iterable[sp.Symbol] = ()) -> None:
        self.q = tuple(q)
        self.revolute = tuple(revolute)
        self.index = {qi: i for i, qi in enumerate(self.q)}
        self.s = {i: sp.Dummy(f"s{i + 1}") for i in range(len(q)) if revolute[i]}
        self.c = {i: sp.Dummy(f"c{i + 1}") for i in range(len(q)) if revolute[i]}
        self.parameters = tuple(parameters)
        self.opaque: dict[sp.Expr, sp.Dummy] = {}
        self._own = set(self.s.values()) | set(self.c.values())
        self.saw_float = False
        self._gens: tuple[sp.Symbol, ...] | None = None

    # -- generators ---------------------------------------------------------------------------
    @property
    def gens(self) -> tuple[sp.Symbol, ...]:
        if self._gens is None:
            out: list[sp.Symbol] = []
            for i in range(len(self.q)):
                out += [self.s[i], self.c[i]] if self.revolute[i] else [self.q[i]]
            self._gens = tuple(out) + self.parameters + tuple(self.opaque.values())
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
            if expr in self.index or expr in self.parameters or expr in self._own:
                return expr
            return self._opaque(expr)
        if expr.is_Add:
            return sp.Add(*[self.to_ring(a) for a in expr.args])
        if expr.is_Mul:
            return sp.Mul(*[self.to_ring(a) for a in expr.args])
        if expr.is_Pow and expr.exp.is_Integer and expr.exp >= 0:
            return self.to_ring(expr.base) ** int(expr.exp)
        if isinstance(expr, (sp.sin, sp.cos)) and expr.args[0].has(*self.q):
            return self._trig(expr.args[0], isinstance(expr, sp.cos))
        if expr.has(*self.q):
            raise NotTrigPolynomial(f"{expr} is not a polynomial in sines and cosines of the "
                                    "joint angles")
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
        terms = contract(self._trig_terms(P))
        subs = {d: e for e, d in self.opaque.items()}
        out = []
        for (rest, atoms), coeff in sorted(terms.items(), key=lambda t: _term_key(t[0])):
            value = sp.Float(coeff, 15) if floats and not coeff.is_Integer else coeff
            factor = sp.Mul(*[g ** e for g, e in zip(self._rest_gens, rest)]).xreplace(subs)
            for kind, joints in atoms:
                angle = sp.Add(*[self.q[j] for j in sorted(joints)])
                factor *= sp.sin(angle) if kind == "s" else sp.cos(angle)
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

    # -- factoring -------------------------------------------------------------------------
    def factor(self, P: sp.Poly) -> tuple[sp.Rational, list[tuple[sp.Poly, int]]]:
        """P = constant * prod(f^m) modulo s_i^2 + c_i^2 = 1, each f primitive over the
        integers with a positive leading coefficient, irreducible as a trig polynomial and in
        normal form (degree <= 1 in each s_i)."""
        if P.is_zero:
            return sp.Integer(0), []
        constant, raw = P.factor_list()
        constant = sp.Rational(constant)
        forms: list[tuple[sp.Poly, int]] = []        # (half-angle form or plain factor, mult)
        for R, m in raw:
            if self._multilinear(R) and len(self._trig_joints(R)) != 1:
                # degree <= 1 in each of several joints: R is in normal form, and a
                # factorization in the ring would split its joints between the factors,
                # which polynomial factoring already sees. Its half-angle pieces could only
                # regroup with others' into another, equally valid product; one-joint
                # factors do go through, so that (1 - c)(1 + c) becomes s^2.
                forms.append((R, m))
                continue
            H = self._homogenize(R)
            if H.is_zero:
                return sp.Integer(0), []
            content, parts = H.factor_list()
            constant *= sp.Rational(content) ** m
            forms += [(F, e * m) for F, e in parts]
        out: dict[sp.Poly, int] = {}
        for F, m in self._full_angle(forms):
            k, G = _primitive(F)
            constant *= k ** m
            if G.total_degree() == 0:
                constant *= sp.Rational(G.as_expr()) ** m
            else:
                out[G] = out.get(G, 0) + m
        return constant, sorted(out.items(), key=lambda t: _poly_key(t[0]))

    def _multilinear(self, R: sp.Poly) -> bool:
        pos = {g: k for k, g in enumerate(R.gens)}
        return all(m[pos[self.s[i]]] + m[pos[self.c[i]]] <= 1
                   for i in self.s if self.s[i] in pos for m in R.monoms())

    def _trig_joints(self, R: sp.Poly) -> list[int]:
        return [i for i in self.s
                if self.s[i] in R.gens and (R.degree(self.s[i]) > 0 or R.degree(self.c[i]) > 0)]

    @property
    def half(self) -> dict[int, tuple[sp.Dummy, sp.Dummy]]:
        """u_i = sin(q_i/2), v_i = cos(q_i/2) for every revolute joint."""
        if not hasattr(self, "_half"):
            self._half = {i: (sp.Dummy(f"u{i + 1}"), sp.Dummy(f"v{i + 1}")) for i in self.s}
        return self._half

    @property
    def half_gens(self) -> tuple[sp.Symbol, ...]:
        trig = set(self.s.values()) | set(self.c.values())
        return (tuple(g for g in self.gens if g not in trig) +
                tuple(g for i in sorted(self.half) for g in self.half[i]))

    def _full_angle(self, forms: list[tuple[sp.Poly, int]]) -> list[tuple[sp.Poly, int]]:
        """Half-angle forms back to trig polynomials: u^2 + v^2 (= 1) dropped, odd forms
        multiplied in pairs (u v -> s/2 before u u -> (1 - c)/2), then u, v eliminated."""
        plain: list[tuple[sp.Poly, int]] = []
        even: list[sp.Poly] = []
        odd: list[tuple[sp.Poly, tuple[int, ...]]] = []
        units = {(u ** 2 + v ** 2) for u, v in self.half.values()}
        joints = sorted(self.half)
        for F, m in forms:
            if F.gens != self.half_gens:
                plain.append((F, m))
                continue
            if F.as_expr() in units:
                continue
            parity = tuple(_form_degree(F, *self.half[i]) % 2 for i in joints)
            for _ in range(m):
                (odd.append((F, parity)) if any(parity) else even.append(F))
        even += _pair(odd, lambda F: len(self._from_half(F).terms()))
        counted: dict[sp.Poly, int] = {}
        for F in even:
            counted[F] = counted.get(F, 0) + 1
        return plain + [(self._from_half(F), m) for F, m in counted.items()]

    def _homogenize(self, R: sp.Poly) -> sp.Poly:
        """R as a form in the half angles: each joint's (s, c) degree made uniform with
        1 = u^2 + v^2, then s = 2uv, c = v^2 - u^2."""
        gens = self.half_gens
        gpos = {g: k for k, g in enumerate(gens)}
        pos = {g: k for k, g in enumerate(R.gens)}
        joints = self._trig_joints(R)
        top = {i: max(m[pos[self.s[i]]] + m[pos[self.c[i]]] for m in R.monoms()) for i in joints}
        acc = sp.Poly(0, *gens, domain=sp.QQ)
        cache: dict[tuple, sp.Poly] = {}
        for monom, coeff in R.terms():
            base = [0] * len(gens)
            for g, k in pos.items():
                if g in gpos:
                    base[gpos[g]] = monom[k]
            term = sp.Poly.from_dict({tuple(base): coeff}, *gens, domain=sp.QQ)
            for i in joints:
                es, ec = monom[pos[self.s[i]]], monom[pos[self.c[i]]]
                key = (i, es, ec, top[i])
                if key not in cache:
                    u, v = self.half[i]
                    cache[key] = sp.Poly((2 * u * v) ** es * (v ** 2 - u ** 2) ** ec *
                                         (u ** 2 + v ** 2) ** (top[i] - es - ec), *gens,
                                         domain=sp.QQ)
                term = term * cache[key]
            acc = acc + term
        return acc

    def _from_half(self, F: sp.Poly) -> sp.Poly:
        """An even form back in the ring: u^2 -> (1 - c)/2, v^2 -> (1 + c)/2, u v -> s/2."""
        pos = {g: k for k, g in enumerate(F.gens)}
        gens = self.gens
        gpos = {g: k for k, g in enumerate(gens)}
        acc = sp.Poly(0, *gens, domain=sp.QQ)
        for monom, coeff in F.terms():
            base = [0] * len(gens)
            for g, k in pos.items():
                if g in gpos:
                    base[gpos[g]] = monom[k]
            term = sp.Poly.from_dict({tuple(base): coeff}, *gens, domain=sp.QQ)
            for i, (u, v) in self.half.items():
                a, b = monom[pos[u]], monom[pos[v]]
                if a == b == 0:
                    continue
                s, c = self.s[i], self.c[i]
                extra = s / 2 if a % 2 else sp.Integer(1)
                a, b = (a - 1, b - 1) if a % 2 else (a, b)
                term = term * sp.Poly(extra * ((1 - c) / 2) ** (a // 2) * ((1 + c) / 2) ** (b // 2),
                                      *gens, domain=sp.QQ)
            acc = acc + term
        return acc


# -- helpers ---------------------------------------------------------------------------------
def _form_degree(F: sp.Poly, u: sp.Symbol, v: sp.Symbol) -> int:
    """Degree of the homogeneous form F in (u, v)."""
    iu, iv = F.gens.index(u), F.gens.index(v)
    return max(m[iu] + m[iv] for m in F.monoms())


def _pair(odd: list[tuple[sp.Poly, tuple[int, ...]]], size) -> list[sp.Poly]:
    """Multiply half-angle factors into even forms, cheapest products first (u*v -> s)."""
    out: list[sp.Poly] = []
    pending = sorted(odd, key=lambda t: _poly_key(t[0]))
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


def _primitive(F: sp.Poly) -> tuple[sp.Rational, sp.Poly]:
    """F = k * G with G having coprime integer coefficients (sign fixed later by callers)."""
    den, G = F.clear_denoms()
    content, G = G.primitive()
    k = sp.Rational(content) / sp.Rational(den)
    if G.LC() < 0:
        k, G = -k, -G
    return k, G.set_domain(sp.QQ)


def _poly_key(P: sp.Poly) -> tuple:
    return (P.total_degree(), len(P.terms()), str(P.as_expr()))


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
