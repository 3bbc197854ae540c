"""From an :class:`~derive.codegen.unit.ExprFunction` to straight-line code, language-neutral.

The lowering, in order:

1. numeric subexpressions (``sqrt(2)/2``, ``pi/4``) fold to literals;
2. every sin/cos of a linear combination of inputs becomes a named temporary: each joint's
   sine and cosine once (``s1``, ``c1``), sums (``s23``, ``c23``) by the angle-addition
   identities from the parts or, with ``trig_sums="call"``, by one libm call per sum;
3. common subexpressions are eliminated across *all* outputs of the function at once
   (``sympy.cse``), then partial products and sums are shared and common factors pulled out
   of sums (:mod:`.sharing`) until a round saves nothing;
4. the base of every integer power becomes a temporary, so printers write ``t*t``, never
   ``pow``.

The result, a :class:`Program`, is what both printers (C and Python) walk. Its op count is
the one the generated headers quote.
"""
from __future__ import annotations

import dataclasses
import functools
import gc
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import sympy as sp

from derive.codegen import sharing
from derive.codegen.dag import Dag
from derive.codegen.opcount import OpCount, count_ops
from derive.codegen.options import Options
from derive.codegen.unit import ExprFunction
from derive.errors import CodegenError

# libm's sin, cos, sqrt; Abs prints as fabs (a sign-bit operation, no call), which
# |det J| manipulability needs
ALLOWED_FUNCTIONS = ("sin", "cos", "sqrt", "Abs")


@dataclass(frozen=True)
class Assignment:
    symbol: sp.Symbol
    expr: sp.Expr


@dataclass(frozen=True)
class OutputEntry:
    array: str
    index: int           # flat, row-major
    expr: sp.Expr


@dataclass(frozen=True)
class Program:
    """Straight-line code: temporaries in evaluation order, then every output entry."""

    name: str
    inputs: dict[sp.Symbol, tuple[str, int]]   # symbol -> (array, flat index)
    parameters: tuple[sp.Symbol, ...]           # runtime geometry the code reads
    temps: tuple[Assignment, ...]
    outputs: tuple[OutputEntry, ...]
    ops: OpCount

    @property
    def functions_used(self) -> tuple[str, ...]:
        return tuple(sorted(self.ops.calls))


# -- 1. numbers --------------------------------------------------------------------------------
def fold_numbers(expr: sp.Expr, memo: dict | None = None) -> sp.Expr:
    """Replace maximal numeric subtrees that are not rationals by 30-digit Floats.

    ``memo`` (shared across the outputs of one function) visits each distinct subtree once:
    kinematic expressions repeat subtrees many times over. The result is hash-consed: equal
    subtrees are one object (:func:`_fold`), so the passes after this one, which memoise by
    subtree, find each repeat by identity instead of comparing two equal trees node by
    node."""
    memo = {} if memo is None else memo
    return _fold(expr, memo)[0]


def _fold(e: sp.Expr, memo: dict) -> tuple[sp.Expr, bool, bool]:
    """(the folded ``e``, whether folding changed its value, whether it is a number).

    ``memo`` holds ``id(e) -> (e, answer)`` for every subtree visited (the object is kept,
    so its id is never reused) and one canonical object per structure: an atom by its type
    and content, a compound node by its type and its folded arguments' identities. An equal
    copy of a subtree seen before comes back as that subtree's object."""
    hit = memo.get(id(e))
    if hit is not None and hit[0] is e:
        return hit[1]
    if e.is_Atom:
        number = bool(e.is_number)
        changed = number and not e.is_Rational and not e.is_Float
        out = _canonical_atom(sp.Float(e.evalf(30), 30) if changed else e, memo)
    else:
        kids = [_fold(a, memo) for a in e.args]
        if isinstance(e, (sp.Add, sp.Mul, sp.Pow)):
            number = all(k[2] for k in kids)
        else:
            number = bool(e.is_number)
        if number and not e.is_Rational:
            value = e.evalf(30)
            if not value.is_real:
                raise CodegenError(f"constant {e} is not real")
            out, changed = _canonical_atom(sp.Float(value, 30), memo), True
        else:
            changed = any(k[1] for k in kids)
            key = (type(e), tuple([id(k[0]) for k in kids]))
            out = memo.get(key)
            if out is None:
                args = [k[0] for k in kids]
                if all(a is b for a, b in zip(args, e.args)):
                    out = e
                elif not changed and isinstance(e, (sp.Add, sp.Mul)):
                    # equal arguments in the same (canonical) order: no flattening to redo
                    out = type(e)._from_args(args, e.is_commutative)
                else:
                    out = e.func(*args)
                memo[key] = out
    got = (out, changed, number)
    memo[id(e)] = (e, got)
    return got


def _canonical_atom(a: sp.Expr, memo: dict) -> sp.Expr:
    return memo.setdefault(("atom", type(a), a._hashable_content()), a)


# -- 2. sines and cosines -------------------------------------------------------------------
Term = tuple[sp.Expr, int]          # (base angle, +1 | -1); base is a Symbol, a k*Symbol or a
Key = tuple[Term, ...]              # Float constant; a sum of terms is a sorted tuple


class TrigTable:
    """Names for sin/cos of every linear angle, defined once each, in dependency order."""

    def __init__(self, inputs: Sequence[sp.Symbol], mode: str) -> None:
        self.index = {s: i + 1 for i, s in enumerate(inputs)}
        self.mode = mode
        self.defs: list[Assignment] = []
        self.sin_memo: dict[Key, sp.Expr] = {}
        self.cos_memo: dict[Key, sp.Expr] = {}
        self.names: set[str] = set()
        self.constants = 0
        self._keys: dict[sp.Symbol, Key] = {}

    # keys ----------------------------------------------------------------------------------
    def key_of(self, arg: sp.Expr) -> Key | None:
        """The angle as a sum of unit terms, or None when it is not linear in symbols."""
        terms: list[Term] = []
        for t, coeff in arg.as_coefficients_dict().items():
            if t == 1:
                if coeff != 0:
                    terms.append((sp.Float(coeff, 30), 1))
                continue
            if not isinstance(t, sp.Symbol) or not coeff.is_Integer:
                return None
            c = int(coeff)
            base = t if abs(c) == 1 else sp.Integer(abs(c)) * t
            terms.append((base, 1 if c > 0 else -1))
        terms.sort(key=lambda term: (self._order(term[0]), term[1]))
        return tuple(terms)

    def _order(self, base: sp.Expr) -> tuple:
        if base.is_Float:
            return (2, 0, str(base))
        sym = base if isinstance(base, sp.Symbol) else base.args[1]
        return (0 if sym in self.index else 1, self.index.get(sym, 0), str(base))

    def _part(self, term: Term) -> str:
        base, sign = term
        if base.is_Float:
            self.constants += 1
            return f"k{self.constants}"
        if isinstance(base, sp.Symbol):
            text = str(self.index[base]) if base in self.index else base.name
        else:
            k, sym = base.args
            text = f"{k}x{self.index.get(sym, sym)}"
        return ("m" if sign < 0 else "") + text

    def _name(self, letter: str, key: Key) -> sp.Symbol:
        parts = [self._part(t) for t in key]
        joined = ("".join(parts) if all(len(p) == 1 for p in parts) else "_".join(parts))
        name = f"{letter}{joined}"
        while name in self.names:
            name += "_"
        self.names.add(name)
        return sp.Symbol(name, real=True)

    @staticmethod
    def _angle(key: Key) -> sp.Expr:
        return sp.Add(*[sign * base for base, sign in key])

    # values ---------------------------------------------------------------------------------
    def _define(self, letter: str, key: Key, expr: sp.Expr) -> sp.Symbol:
        sym = self._name(letter, key)
        self._keys[sym] = key
        self.defs.append(Assignment(sym, expr))
        return sym

    def sin(self, key: Key) -> sp.Expr:
        if key not in self.sin_memo:
            self.sin_memo[key] = self._value("s", key)
        return self.sin_memo[key]

    def cos(self, key: Key) -> sp.Expr:
        if key not in self.cos_memo:
            self.cos_memo[key] = self._value("c", key)
        return self.cos_memo[key]

    def _value(self, letter: str, key: Key) -> sp.Expr:
        fn = sp.sin if letter == "s" else sp.cos
        if len(key) == 1:
            base, sign = key[0]
            if base.is_Float:
                return sp.Float(fn(base).evalf(30), 30) if sign > 0 else \
                    sp.Float(fn(-base).evalf(30), 30)
            if sign < 0:   # sin(-x) = -sin(x), cos(-x) = cos(x)
                positive = ((base, 1),)
                return -self.sin(positive) if letter == "s" else self.cos(positive)
            return self._define(letter, key, fn(base))
        if self.mode == "call":
            return self._define(letter, key, fn(self._angle(key)))
        a, b = self._split(key)
        if letter == "s":   # sin(a + b) = sin a cos b + cos a sin b
            expr = self.sin(a) * self.cos(b) + self.cos(a) * self.sin(b)
        else:               # cos(a + b) = cos a cos b - sin a sin b
            expr = self.cos(a) * self.cos(b) - self.sin(a) * self.sin(b)
        return self._define(letter, key, expr)

    def _split(self, key: Key) -> tuple[Key, Key]:
        """The largest sub-sum already named, and the rest; else all but the last term."""
        known = sorted(set(self.sin_memo) | set(self.cos_memo),      # fixed order: ties
                       key=lambda k: [(self._order(b), sg) for b, sg in k])  # break alike
        best: Key | None = None
        for k in known:
            if 1 < len(k) < len(key) and set(k) <= set(key):
                rest = tuple(t for t in key if t not in k)
                if best is None or len(k) > len(best):
                    best = k
                    best_rest = rest
        if best is not None:
            return best, best_rest
        return key[:-1], key[-1:]

    def replace(self, exprs: list[sp.Expr]) -> list[sp.Expr]:
        atoms = atoms_of(exprs, sp.sin, sp.cos)
        # deterministic order: fewest terms first so sums can reuse named parts
        ordered = sorted(atoms, key=lambda a: (len(sp.Add.make_args(a.args[0])),
                                              sp.default_sort_key(a)))
        mapping: dict[sp.Expr, sp.Expr] = {}
        for atom in ordered:
            arg = atom.args[0]
            key = self.key_of(arg) if not arg.atoms(sp.sin, sp.cos) else None
            if key is None:
                raise CodegenError(f"sin/cos of a non-linear angle {arg} is not supported")
            mapping[atom] = self.sin(key) if isinstance(atom, sp.sin) else self.cos(key)
        # each joint's sin and cos side by side, then sums by size
        self.defs.sort(key=self._def_order)
        return replaced(exprs, mapping)

    def call_lone_parts(self, exprs: list[sp.Expr]) -> None:
        """A joint angle whose sine and cosine feed nothing but one sum (q3 in q2 + q3 on the
        PUMA, where J needs s23 and c23 but never s3 or c3): the sum's sine and cosine come
        from one call of its own instead, and the part's from none. As many sin/cos
        evaluations as before (one angle's for another's), none of the angle-addition
        products. A part that then feeds nothing (q2 if it too fed only that sum) is
        dropped."""
        if self.mode != "identity":
            return
        # the symbols the outputs read (each distinct subtree visited once: free_symbols
        # would walk a shared subtree once per use)
        outside: set[sp.Symbol] = atoms_of(exprs, sp.Symbol)
        changed = True
        while changed:
            changed = False
            by_key: dict[Key, list[Assignment]] = {}
            for a in self.defs:
                by_key.setdefault(self._keys[a.symbol], []).append(a)
            for key, defs in by_key.items():
                if len(key) != 1 or any(a.symbol in outside for a in defs):
                    continue
                names = {a.symbol for a in defs}
                users = {self._keys[d.symbol] for d in self.defs
                         if d.symbol not in names and d.expr.free_symbols & names}
                if len(users) != 1:
                    continue
                (user,) = users
                fns = {"s": sp.sin, "c": sp.cos}
                self.defs = [
                    Assignment(d.symbol, fns[d.symbol.name[0]](self._angle(user)))
                    if self._keys[d.symbol] == user else d
                    for d in self.defs if d.symbol not in names]
                changed = True
                break
        live = set(outside)
        for a in reversed(self.defs):
            if a.symbol in live:
                live |= a.expr.free_symbols
        self.defs = [a for a in self.defs if a.symbol in live]

    def _def_order(self, a: Assignment) -> tuple:
        key = self._keys[a.symbol]
        return (len(key), [self._order(t[0]) for t in key], a.symbol.name[0] == "c")


# -- 3./4. CSE and powers --------------------------------------------------------------------
def _numbered(prefix: str, taken: set[str]):
    i = 0
    while True:
        name = f"{prefix}{i}"
        i += 1
        if name not in taken:
            yield sp.Symbol(name, real=True)


def _hoist_power_bases(temps: list[Assignment], exprs: list[sp.Expr], fresh
                       ) -> tuple[list[Assignment], list[sp.Expr]]:
    """Give every non-symbol base of an integer power its own temporary."""
    out: list[Assignment] = []
    memo: dict[sp.Expr, sp.Symbol] = {}

    def visit(e: sp.Expr) -> sp.Expr:
        if e.is_Atom:
            return e
        args = [visit(a) for a in e.args]
        e = e.func(*args) if args != list(e.args) else e
        if isinstance(e, sp.Pow) and e.exp.is_Integer and abs(int(e.exp)) >= 2 \
                and not isinstance(e.base, sp.Symbol):
            if e.base not in memo:
                memo[e.base] = next(fresh)
                out.append(Assignment(memo[e.base], e.base))
            return sp.Pow(memo[e.base], e.exp)
        return e

    new_temps = []
    for a in temps:
        expr = visit(a.expr)
        new_temps.extend(out)
        out.clear()
        new_temps.append(Assignment(a.symbol, expr))
    new_exprs = []
    for e in exprs:
        new_exprs.append(visit(e))
    new_temps.extend(out)
    return new_temps, new_exprs


def check_allowed(expr: sp.Expr, known: set[sp.Symbol],
                  functions: Iterable[str] = ALLOWED_FUNCTIONS,
                  seen: set | None = None) -> None:
    """Fail generation on anything outside the arithmetic + allow-list subset. ``seen``
    (shared across a function's outputs) skips the subtrees already checked."""
    allowed = set(functions)
    seen = set() if seen is None else seen
    stack = [expr]
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        stack.extend(reversed(node.args))      # preorder: the first offence is reported
        if isinstance(node, sp.Symbol):
            if node not in known:
                raise CodegenError(f"free symbol {node} is neither an input nor a parameter")
        elif isinstance(node, (sp.Add, sp.Mul, sp.Integer, sp.Rational, sp.Float)):
            continue
        elif isinstance(node, sp.Pow):
            if not (node.exp.is_Integer or node.exp in (sp.Rational(1, 2), -sp.Rational(1, 2))):
                raise CodegenError(f"power {node} is neither an integer power nor a sqrt")
            if "sqrt" not in allowed and not node.exp.is_Integer:
                raise CodegenError("sqrt is not in the allow-list")
        elif isinstance(node, sp.Function):
            name = type(node).__name__
            if name not in allowed:
                raise CodegenError(f"function {name} is not in the allow-list "
                                   f"({', '.join(sorted(allowed))})")
        else:
            raise CodegenError(f"cannot emit {type(node).__name__} ({node})")


def replaced(exprs: Sequence[sp.Expr], mapping: dict[sp.Expr, sp.Expr]) -> list[sp.Expr]:
    """``[e.xreplace(mapping) for e in exprs]``, each distinct subtree rewritten once.

    A sum or product whose new arguments can only be sorted again by sympy's constructor is
    sorted here instead (:func:`_resorted`): renaming the sines and cosines to their
    temporaries was two thirds of the lowering outside the optimiser on a 7-joint arm,
    nearly all of it in sympy's constructors looking for terms and factors to combine where
    there were none."""
    memo: dict[sp.Expr, sp.Expr] = {}
    same = object()

    def visit(e: sp.Expr) -> sp.Expr:
        got = memo.get(e)
        if got is None:
            if e in mapping:
                got = mapping[e]
            elif not e.args:
                got = e
            else:
                args = [visit(a) for a in e.args]
                if all(a is b for a, b in zip(args, e.args)):
                    got = e
                else:
                    got = _resorted(e, args)
                    if got is None:
                        got = e.func(*args)
            # an equal copy of an unchanged subtree comes back as itself
            memo[e] = same if got is e else got
        return e if got is same else got
    return [visit(e) for e in exprs]


# sympy's canonical order of a sum's terms and a product's factors (what its constructors
# sort them by)
_CANONICAL = functools.cmp_to_key(sp.Basic.compare)


def _resorted(e: sp.Expr, args: list[sp.Expr]) -> sp.Expr | None:
    """``e.func(*args)`` for a sum or product ``e`` of commutative terms or factors
    ``args`` of which the constructor would change nothing but the order: nothing to merge
    (a nested sum or product), to fold (a second number, a zero or unit coefficient, a
    power of a number), to collect (two terms alike but for their coefficients, two
    factors with one base) or to distribute (a number times a sum). It would sort them (by
    ``Basic.compare``) behind the numeric coefficient, and so does this. None otherwise,
    and for anything but a sum or product."""
    t = type(e)
    if (t is not sp.Add and t is not sp.Mul) or not e.is_commutative:
        return None
    head = args[0]
    number = head.is_Number
    if number and (head.is_zero or t is sp.Mul and head == 1
                   or not (head.is_Rational or head.is_Float and head.is_finite)):
        return None
    rest = args[1:] if number else list(args)
    keys = []
    for a in rest:
        if type(a) is t or a.is_Number or not a.is_commutative \
                or type(a) is sp.Pow and a.base.is_Number:
            return None
        if t is sp.Mul:
            keys.append(a.as_base_exp()[0])
        elif type(a) is sp.Mul:
            c = a.args[0]
            if c.is_Number and c.is_zero:
                return None
            keys.append(a.args[1:] if c.is_Number else a.args)
        else:
            keys.append((a,))
    if len(set(keys)) != len(keys):
        return None
    if t is sp.Mul and number and len(rest) == 1 and rest[0].is_Add:
        return None
    rest.sort(key=_CANONICAL)
    return t._from_args([head, *rest] if number else rest, True)


def atoms_of(exprs: Sequence[sp.Expr], *types: type) -> set[sp.Expr]:
    """The subexpressions of ``exprs`` of the given types, each distinct subtree visited
    once."""
    seen: set[sp.Expr] = set()
    out: set[sp.Expr] = set()
    stack = list(exprs)
    while stack:
        e = stack.pop()
        if e in seen:
            continue
        seen.add(e)
        if isinstance(e, types):
            out.add(e)
        stack.extend(e.args)
    return out


def _optimised(exprs: list[sp.Expr], strategies: Sequence[str | None], dag: Dag | None = None
               ) -> tuple[int, Dag, list]:
    """(index of the winning strategy, the DAG, its roots): common subexpressions shared
    through the hash-consed DAG and, for a strategy other than None, optimised by
    :func:`.sharing.optimise`; the DAG's op count is the printed program's. ``dag``: an
    earlier function's DAG to work in (its passes' memo answers for the parts they share)."""
    dag = Dag() if dag is None else dag
    # the DAG is hundreds of thousands of tuples that form no reference cycles: the cyclic
    # collector's passes over them were a sixth of the optimiser's time, so it is paused
    # here (what little cyclic garbage the passes make is collected afterwards)
    paused = gc.isenabled()
    # freezing and unfreezing ages what was made here at once, but unfreezing would also
    # thaw what the caller froze (the command process freezes its imports)
    age = paused and gc.get_freeze_count() == 0
    gc.disable()
    try:
        start = [dag.from_sympy(e) for e in exprs]
        best = None
        for k, strategy in enumerate(strategies):
            roots = start if strategy is None else sharing.optimise(dag, start, strategy)
            cost = dag.cost(roots)
            if best is None or cost < best[0]:
                best = (cost, k, roots)
    finally:
        if age:
            gc.freeze()     # what was made here is old now: no young pass over it
            gc.unfreeze()
        if paused:
            gc.enable()
    assert best is not None
    return best[1], dag, best[2]


def lower(fn: ExprFunction, parameters: Sequence[sp.Symbol] = (),
          options: Options = Options(), choice: dict | None = None,
          dags: dict[str, Dag] | None = None) -> Program:
    """The straight-line program computing all outputs of ``fn``: of its ``outputs`` and
    of each of its ``alternatives`` (the same values written another way), the one with the
    fewest operations after optimisation, the first of equals.

    ``choice`` (function name -> which CSE variant won; name + ``"/form"`` -> which form)
    lets a second lowering of the same function, e.g. with runtime parameters, skip the
    variants and forms that lost the first time. ``dags`` (family -> DAG, one dict per unit
    and lowering mode) keeps the DAG of each :attr:`~.unit.ExprFunction.family`: a function
    of a family is optimised in the DAG of the family's functions lowered before it (its
    alternatives in DAGs of their own)."""
    if not fn.alternatives:
        return _lower_form(fn, parameters, options, choice, dags)
    forms = [tuple(M for _, M in fn.outputs), *fn.alternatives]
    key = fn.name + "/form"
    picked = [choice[key]] if choice is not None and key in choice else range(len(forms))
    best: tuple[int, int, Program] | None = None
    for i in picked:
        form = dataclasses.replace(fn, name=fn.name if i == 0 else f"{fn.name}/{i}",
                                   outputs=tuple((arr, M) for (arr, _), M in
                                                 zip(fn.outputs, forms[i])),
                                   alternatives=())
        prog = _lower_form(form, parameters, options, choice, dags if i == 0 else None)
        if best is None or prog.ops.arithmetic < best[0]:
            best = (prog.ops.arithmetic, i, prog)
    assert best is not None
    if choice is not None:
        choice[key] = best[1]
    return dataclasses.replace(best[2], name=fn.name)


def _lower_form(fn: ExprFunction, parameters: Sequence[sp.Symbol],
                options: Options, choice: dict | None, dags: dict[str, Dag] | None
                ) -> Program:
    """The straight-line program of ``fn.outputs`` (one form)."""
    inputs: dict[sp.Symbol, tuple[str, int]] = {}
    for arr in fn.inputs:
        for i, s in enumerate(arr.symbols):
            inputs[s] = (arr.name, i)
    params = tuple(parameters)
    known = set(inputs) | set(params)
    exprs: list[sp.Expr] = []
    slots: list[tuple[str, int]] = []
    folded: dict = {}
    for arr, M in fn.outputs:
        if len(M) != arr.size:
            raise CodegenError(f"{fn.name}: output {arr.name} has {len(M)} entries, "
                               f"expected {arr.size}")
        for i, e in enumerate(M):
            exprs.append(fold_numbers(sp.sympify(e), folded))
            slots.append((arr.name, i))
    checked: set = set()
    for e in exprs:
        check_allowed(e, known, seen=checked)

    angles = list(inputs) + [p for p in params if p not in inputs]
    trig = TrigTable(angles, options.trig_sums)
    exprs = trig.replace(exprs)
    trig.call_lone_parts(exprs)
    temps = list(trig.defs)
    taken = {a.symbol.name for a in temps} | {s.name for s in known}
    fresh = _numbered("t", taken)
    if options.cse:
        # the optimiser's strategies (none wins on every function) all run, linear in the
        # DAG each, and the cheapest program is kept; a second lowering of the same function
        # (runtime parameters) takes the strategy that won the first
        variants: list[str | None] = list(sharing.STRATEGIES) if options.share else [None]
        if choice is not None and fn.name in choice:     # decided by an earlier lowering
            variants = [variants[choice[fn.name]]]
        family = dags.get(fn.family) if dags is not None and fn.family else None
        k, dag, roots = _optimised(exprs, variants, family)
        if dags is not None and fn.family:
            dags[fn.family] = dag
        if choice is not None and len(variants) > 1:
            choice[fn.name] = k
        # temporaries t0, t1, ... in evaluation order: to_sympy names them in that order
        names, program = dag.to_sympy(roots, fresh)
        n = len(names)
        temps += [Assignment(s, e) for s, e in zip(names, program[:n])]
        exprs = program[n:]
        fresh = _numbered("u", taken | {s.name for s in names})
    temps, exprs = _hoist_power_bases(temps, exprs, fresh)

    ops = OpCount()
    for a in temps:
        ops += count_ops(a.expr)
    for e in exprs:
        ops += count_ops(e)
    used = set()
    for a in temps:
        used |= a.expr.free_symbols
    for e in exprs:
        used |= e.free_symbols
    return Program(
        name=fn.name, inputs=inputs,
        parameters=tuple(p for p in params if p in used),
        temps=tuple(temps),
        outputs=tuple(OutputEntry(arr, i, e) for (arr, i), e in zip(slots, exprs)),
        ops=ops)
