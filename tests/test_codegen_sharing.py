"""The op-count optimiser (derive/codegen/dag.py, sharing.py): every strategy keeps every
value, its op count is the printed program's, and hash-consing shares what repeats."""
from __future__ import annotations

import copy
import math
import pathlib
import random

import pytest
import sympy as sp

from derive.codegen import sharing
from derive.codegen.build import build_unit
from derive.codegen.dag import Dag
from derive.codegen.opcount import count_ops
from derive.codegen.straightline import TrigTable, fold_numbers
from derive.codegen.unit import ExprFunction
from derive.spec.load import load_spec

ROBOTS = pathlib.Path(__file__).resolve().parents[1] / "robots"


def _evaluate(dag: Dag, roots, values: dict) -> list[float]:
    memo: dict[int, float] = {}

    def ev(n: int) -> float:
        if n not in memo:
            k, d = dag.kind[n], dag.data[n]
            if k == "sym":
                r = values[d]
            elif k == "num":
                r = float(d)
            elif k == "add":
                r = sum(s * ev(c) for c, s in d)
            elif k == "mul":
                r = math.prod(ev(c) ** e for c, e in d)
            elif k == "sqrt":
                r = math.sqrt(ev(d))
            elif k == "neg":
                r = -ev(d)
            else:
                r = abs(ev(d[1]))
            memo[n] = r
        return memo[n]
    return [s * ev(n) for n, s in roots]


def _function_exprs(spec_name: str, fn_name: str) -> list[sp.Expr]:
    """The function's outputs as the optimiser receives them (numbers folded, sin/cos
    named)."""
    unit = build_unit(load_spec(str(ROBOTS / f"{spec_name}.yaml")))
    fn = next(f for f in unit.functions if isinstance(f, ExprFunction) and f.name == fn_name)
    exprs = [fold_numbers(sp.sympify(e)) for _, M in fn.outputs for e in M]
    inputs = [s for arr in fn.inputs for s in arr.symbols]
    return TrigTable(inputs, "identity").replace(exprs)


@pytest.mark.parametrize("spec_name,fn_name", [
    ("puma560", "jacobian"), ("puma560", "analytical_jacobian_zyz"),
    ("planar3r_clik", "joint_torques"), ("spherical_wrist", "analytical_jacobian_zyz")])
def test_every_strategy_keeps_values_and_counts_as_printed(spec_name, fn_name):
    exprs = _function_exprs(spec_name, fn_name)
    dag = Dag()
    start = [dag.from_sympy(e) for e in exprs]
    symbols = sorted(set().union(*[e.free_symbols for e in exprs]), key=str)
    rng = random.Random(7)
    # sines and cosines are independent symbols here: the rewrites are identities in them
    values = {s: rng.uniform(0.2, 1.0) for s in symbols}
    reference = _evaluate(dag, start, values)
    for strategy in sharing.STRATEGIES:
        roots = sharing.optimise(dag, start, strategy)
        got = _evaluate(dag, roots, values)
        assert max(abs(a - b) / (1 + abs(b)) for a, b in zip(got, reference)) < 1e-12, strategy
        names, program = dag.to_sympy(roots, iter(sp.symbols("z0:2000", real=True)))
        printed = sum(count_ops(e).arithmetic for e in program)
        # the DAG's count is the printed one, up to one operation where sympy's evaluation
        # reshapes a product with Abs or a root (the headers quote the printed count)
        assert abs(printed - dag.cost(roots)) <= 1, strategy
        assert dag.cost(roots) <= dag.cost(start), strategy


def test_hash_consing_shares_repeats_and_signs():
    a, b, c = sp.symbols("a b c", real=True)
    dag = Dag()
    x = dag.from_sympy(a * (b - c))
    y = dag.from_sympy(a * (c - b))
    assert x[0] == y[0] and x[1] == -y[1]           # one node, opposite signs
    # a*b*c and a*b*c + a twice: one product node, shared
    r = [dag.from_sympy(a * b * c), dag.from_sympy(a * b * c + a)]
    names, program = dag.to_sympy(r, iter(sp.symbols("t0:9", real=True)))
    assert len(names) == 1 and sum(count_ops(e).arithmetic for e in program) == 3


def test_pairs_and_factors_are_found():
    a, b, c, d, e = sp.symbols("a b c d e", real=True)
    exprs = [a * b * c, a * b * d, a * c + a * d + e]
    dag = Dag()
    start = [dag.from_sympy(x) for x in exprs]
    best = min(dag.cost(sharing.optimise(dag, start, s)) for s in sharing.STRATEGIES)
    # a*b once (1), times c and d (2), a*(c + d) + e (3)
    assert dag.cost(start) == 8 and best == 6


# -- the optimiser's shortcuts give the answers of the plain search ---------------------------
def _random_dag(seed: int) -> tuple[Dag, list]:
    """Sums of products of a few symbols, numbers and nested (some of them shared) products,
    some sums shared between the roots: what factoring and pair sharing work on."""
    rng = random.Random(seed)
    dag = Dag()
    syms = [dag.sym(s) for s in sp.symbols("a:h", real=True)]
    nums = [dag.num(sp.Float(x)) for x in (0.5, 0.081, 0.4)]
    nested = [dag.mul([(rng.choice(syms), 1), (rng.choice(syms), 1)]) for _ in range(4)]

    def product():
        k = rng.randint(1, 4)
        fs = [(rng.choice(syms + nested), rng.choice((1, 1, 1, 2, -1))) for _ in range(k)]
        if rng.random() < 0.4:
            fs.append((rng.choice(nums), 1))
        return dag.mul(fs)

    def total(n):
        return dag.add([(m, s * rng.choice((1, -1))) for m, s in
                        (product() for _ in range(n))])
    common = total(rng.randint(2, 5))
    roots = []
    for _ in range(rng.randint(1, 3)):
        parts = [total(rng.randint(2, 30))]
        if rng.random() < 0.5:
            parts.append(dag.mul([(common, 1), (rng.choice(syms), 1)]))
        roots.append(dag.add(parts))
    return dag, roots


@pytest.mark.parametrize("seed", range(12))
def test_big_sum_bookkeeping_gives_the_plain_search_answers(seed, monkeypatch):
    """Factoring a big sum keeps its terms' trees and earlier extractions, a sum of two
    terms has a path of its own; factoring without them makes every node the same, in the
    same order."""
    got = []
    for big in (10 ** 9, 2, None):
        if big is None:     # two-term sums by the general path too
            monkeypatch.setattr(sharing._Factoring, "_best_pair",
                                sharing._Factoring._best_terms)
        else:
            monkeypatch.setattr(sharing, "BIG_SUM", big)
        dag, roots = _random_dag(seed)
        out = [sharing.factor_sums(dag, roots)]
        for strategy in ("factor-first", "pairs-first+newest", "expanded"):
            out.append(sharing.optimise(dag, roots, strategy))
        got.append((out, dag.kind, dag.data))
    assert got[0] == got[1] == got[2]


def test_pair_sharing_skips_the_other_age_order_only_without_ties():
    """share_pairs answers the other tie order from its memo when no tie was broken by
    age; computing that order afresh gives the same answer either way."""
    served = computed = 0
    for seed in range(30):
        for kind in ("mul", "add"):
            answers = []
            for fresh in (False, True):
                dag, roots = _random_dag(seed)
                roots = sharing.flatten(dag, roots)
                sharing.share_pairs(dag, roots, kind, False)
                key = ("share_pairs", (kind, True), tuple(roots))
                if fresh:
                    dag.memo.pop(key, None)
                else:
                    hit = key in dag.memo
                    served += hit
                    computed += not hit
                answers.append((sharing.share_pairs(dag, roots, kind, True), len(dag)))
            assert answers[0] == answers[1], (seed, kind)
    assert served and computed         # both cases occur


def _plain_divide(f: sharing._Factoring, t: int, g: tuple[int, int], depth: int = 0):
    """The quotient search without its shortcuts (a linear scan of the entries, every
    product factor tried)."""
    dag = f.dag
    node, direction = g
    if t == node and direction > 0:
        return dag.num(1)
    if dag.kind[t] != "mul":
        return None
    entries = dag.data[t]
    for i, (c, e) in enumerate(entries):
        if c == node and e * direction > 0:
            return dag.reduced(t, i, e - direction)
    if depth < sharing.LOOK_THROUGH:
        for i, (c, e) in enumerate(entries):
            if e == 1 and dag.kind[c] == "mul":
                q = _plain_divide(f, c, g, depth + 1)
                if q is not None:
                    rest = [((x, 1), ex) for x, ex in entries]
                    rest[i] = (q, 1)
                    return dag.mul(rest)
    return None


def test_quotients_match_a_plain_search():
    dag, roots = _random_dag(5)
    a, b, c, d = (dag.sym(s) for s in sp.symbols("a:d", real=True))
    deep = dag.mul([(a, 1), (dag.mul([(b, 1), (dag.mul([(c, 1), (d, 2)]), 1)]), 1)])
    f = sharing._Factoring(dag, roots + [deep])
    checked = 0
    for t in range(len(dag)):
        if dag.kind[t] != "mul":
            continue
        for g in sorted(f.factor_set(t)) + [(t, 1), (a[0], 1), (d[0], -1)]:
            want = _plain_divide(f, t, g)
            assert f.divide(t, g) == want, (t, g)
            checked += want is not None
    assert checked > 50


def test_optimising_pauses_the_cyclic_collector_and_restores_it():
    import gc

    from derive.codegen import straightline
    x, y = sp.symbols("x y", real=True)
    for enabled in (True, False):
        (gc.enable if enabled else gc.disable)()
        try:
            k, dag, roots = straightline._optimised([x * y + x], list(sharing.STRATEGIES))
            assert gc.isenabled() == enabled
        finally:
            gc.enable()
    assert dag.cost(roots) == 2          # x*(y + 1)


def test_optimising_keeps_what_the_caller_froze_frozen():
    """The command process freezes its imports; optimising must not thaw them."""
    import gc

    from derive.codegen import straightline
    x, y = sp.symbols("x y", real=True)
    gc.freeze()
    try:
        frozen = gc.get_freeze_count()
        assert frozen > 0
        straightline._optimised([x * y + x], list(sharing.STRATEGIES))
        assert gc.get_freeze_count() >= frozen
    finally:
        gc.unfreeze()


def _plain_pairs(dag: Dag, roots, kind: str, newest_first: bool):
    """Pair sharing as the plain sequential greedy: every step counts every pair afresh and
    takes the best by gain, reuse and age (what share_pairs keeps up to date
    incrementally, with a lazy heap)."""
    work = {n: dict(dag.data[n]) for n in dag.live(roots)[0]
            if dag.kind[n] == kind and len(dag.data[n]) > 2}
    defined = {sharing._pair_key(kind, *dag.data[n])[0] for n in dag.live(roots)[0]
               if dag.kind[n] == kind and len(dag.data[n]) == 2}
    made: dict[int, tuple] = {}
    used: set[tuple] = set()
    flip = -1 if newest_first else 1
    while True:
        where: dict[tuple, set[int]] = {}
        for n, entries in work.items():
            if len(entries) < 3:
                continue
            items = sorted(entries.items())
            for i, x in enumerate(items):
                for y in items[i + 1:]:
                    key = sharing._pair_key(kind, x, y)[0]
                    if key not in used:
                        where.setdefault(key, set()).add(n)
        ranked = [(-(len(h) - (0 if k in defined else 1)), k not in defined,
                   tuple(flip * x for x in sharing._flat(k)), k) for k, h in where.items()]
        ranked = [r for r in ranked if -r[0] >= 1]
        if not ranked:
            break
        key = min(ranked)[-1]
        used.add(key)
        p = sharing._pair_node(dag, key, kind)
        made[p] = key
        defined.add(key)
        a, b = (key[0][0], key[1][0]) if kind == "mul" else key[:2]
        for n in sorted(where[key]):
            entries = work[n]
            if p in entries:
                continue
            value = 1 if kind == "mul" else entries[a]
            del entries[a], entries[b]
            if len(entries) == 1:
                defined.add(sharing._pair_key(kind, (p, value), next(iter(entries.items())))[0])
            entries[p] = value
    if not made:
        return list(roots)

    def build(entries):
        if kind == "mul":
            return dag.mul(entries)
        return dag.add([(sn[0], sn[1] * v) for sn, v in entries])
    new: dict = {}

    def resolve(x):
        if x in new:
            return new[x]
        key = made[x]
        c1, v1, c2, v2 = (*key[0], *key[1]) if kind == "mul" else (key[0], 1, *key[1:])
        new[x] = build([(resolve(c1), v1), (resolve(c2), v2)])
        return new[x]
    for n in dag.live(roots)[0]:
        new[n] = build([(resolve(c), v) for c, v in sorted(work[n].items())]) \
            if n in work else sharing.rebuilt(dag, n, new)
    return [(new[n][0], s * new[n][1]) for n, s in roots]


@pytest.mark.parametrize("seed", range(10))
def test_pair_sharing_is_the_plain_sequential_greedy(seed):
    for kind in ("mul", "add"):
        for newest in (False, True):
            (d1, r1), (d2, r2) = _random_dag(seed), _random_dag(seed)
            r1, r2 = sharing.flatten(d1, r1), sharing.flatten(d2, r2)
            got = sharing._pairs(d1, r1, kind, newest)[0]
            want = _plain_pairs(d2, r2, kind, newest)
            # the same nodes made in the same order, the same roots
            assert (got, d1.kind, d1.data) == (want, d2.kind, d2.data), (seed, kind, newest)


def test_root_factors_are_kept_per_radicand():
    from derive.codegen import dag as dag_module
    x, y = sp.symbols("x y", real=True)
    e = sp.sqrt(x**2 * (y**2 + 1)) + 1 / sp.sqrt(4 * y**2 + 4)
    got = []
    for keep in (False, True):
        if not keep:
            dag_module._ROOT_PARTS.clear()
        d = Dag()
        r = [d.from_sympy(e)]
        got.append((d.kind, d.data, r))
    assert got[0] == got[1]
    assert dag_module._ROOT_PARTS          # the radicands were kept
    d = Dag()
    names, program = d.to_sympy([d.from_sympy(e)], iter(sp.symbols("t0:9")))
    assert "Abs" in str(program)           # |x| came out of the root


@pytest.mark.parametrize("seed", [s for s in range(12) if s != 7])   # 7: nothing to gain
def test_a_wrapped_root_is_answered_as_the_plain_passes_answer_it(seed, monkeypatch):
    """A lone root sqrt(x) or Abs(x) takes every pass's answer from the pass over x (in the
    memo already when x was optimised before, as det_jjt before manipulability); passing
    the wrapper through every pass instead makes every node the same, in the same order."""
    got = []
    for unwrap in (True, False):
        monkeypatch.setattr(sharing, "UNWRAP", unwrap)
        dag, roots = _random_dag(seed)
        x = dag.add(roots) if len(roots) > 1 else roots[0]
        wrapped = [dag.sqrt(x)] if seed % 2 else [dag.fn(sp.Abs, (x[0], -x[1]))]
        out = []
        changed = False
        for first in ([x], wrapped) if seed % 4 < 2 else (wrapped, [x]):
            # every pass, both tie orders, shared reciprocals and multiplied out
            for strategy in ("factor-first", "pairs-first+newest", "expanded+reciprocals",
                             "expanded-pairs-first+newest"):
                out.append(sharing.optimise(dag, first, strategy))
                changed = changed or (first is wrapped and out[-1] != wrapped)
        got.append((out, dag.kind, dag.data))
    assert got[0] == got[1]
    assert changed          # the optimiser rewrote the wrapped root: the check is not vacuous


def _root_parts_by_factoring(b):
    """dag._root_parts without its shortcut: the radicand's common factors out, then the root."""
    got = sp.Mul.make_args(sp.sqrt(sp.factor_terms(b)))
    if all(p.is_Number or (p.is_Pow and p.exp == sp.Rational(1, 2)) for p in got):
        return (sp.sqrt(b),)
    return got


def test_a_radicand_with_nothing_in_common_is_not_factored():
    import random
    from derive.codegen import dag as dag_module
    s1, c1, s2, c2, s3, c3, a = sp.symbols("s1 c1 s2 c2 s3 c3 a", real=True)
    # something comes out: a factor of all terms, at the top or inside each term's sum
    # (the shortcut must see past the first symbol test: s1's terms all have s1)
    for b in (s2**2 * c1**2 + s2**2 * s1**2,
              (s1 * c2 + s1 * s2) ** 2 + (s1 * c3 + s1 * a) ** 2,
              (a * s1 + a * c2) ** 2 + 4 * (a * s3 + a) ** 2 + a**2 * c1**2):
        assert not dag_module._nothing_in_common(b)
        assert _root_parts_by_factoring(b) != (sp.sqrt(b),)
    # nothing does: a term whose factors each miss a symbol of another term
    b = (s1 * c2 + c1) ** 2 + 0.5 * s3**2 * (c3 + a) ** 2 + (s2 * c3 - s3) ** 2
    assert dag_module._nothing_in_common(b)
    assert _root_parts_by_factoring(b) == (sp.sqrt(b),)
    # random sums of squares, some with a factor in common: the shortcut answers only when
    # factoring finds nothing
    atoms = [s1, c1, s2, c2, s3, c3, a]
    rng = random.Random(5)
    answered = 0
    for _ in range(60):
        common = rng.choice([None, None, rng.choice(atoms), s2 + c3])

        def term():
            k = rng.randint(1, 3)
            inner = sp.Add(*[rng.randint(1, 3) * sp.Mul(*rng.sample(atoms, rng.randint(1, 3)))
                             for _ in range(k)])
            if common is not None:
                inner = sp.expand(common * inner) if rng.random() < 0.5 else common * inner
            return sp.Rational(rng.randint(1, 4), rng.randint(1, 3)) * inner ** 2
        b = sp.Add(*[term() for _ in range(rng.randint(2, 4))])
        if dag_module._nothing_in_common(b):
            answered += 1
            assert _root_parts_by_factoring(b) == (sp.sqrt(b),), b
        dag_module._ROOT_PARTS.clear()
        assert dag_module._root_parts(b) == _root_parts_by_factoring(b), b
    assert answered >= 10


# -- the bounded search ------------------------------------------------------------------------
def _shape(dag: Dag, sn, memo=None):
    """A signed node as nested tuples of kinds, children and leaves: equal across DAGs
    exactly when the expressions are written the same way."""
    memo = {} if memo is None else memo
    n, s = sn
    got = memo.get(n)
    if got is None:
        k, d = dag.kind[n], dag.data[n]
        if k in ("sym", "num"):
            got = (k, str(d))
        elif k in ("add", "mul"):
            got = (k, tuple(sorted((_shape(dag, (c, 1), memo), e) for c, e in d)))
        elif k == "fn":
            got = (k, d[0].__name__, _shape(dag, (d[1], 1), memo))
        else:
            got = (k, _shape(dag, (d, 1), memo))
        memo[n] = got
    return s, got


def _plain_one_level(f: sharing._Factoring, sn):
    """One-level-deep factoring without the search's shortcuts: every candidate costed with
    its inner sum as it stands (the whole new sum's tree walked) plus half an operation per
    term of that sum, the winner's inner sum then factored the same way, and the new sum
    looked at again while that gains."""
    dag = f.dag
    n, s = sn
    if dag.kind[n] != "add":
        return sn
    terms = dag.data[n]
    holders: dict = {}
    for i, (t, _) in enumerate(terms):
        for g in f.factor_set(t):
            holders.setdefault(g, []).append(i)
    f.looked.append(set())
    try:
        base = f.tree_cost([(n, 1)])
        best = None
        for g in sorted(g for g, h in holders.items() if len(h) >= 2 and not dag.is_num(g[0], 1)):
            inside = holders[g]
            own = [i for i, (t, _) in enumerate(terms) if t == g[0]]
            if g[1] > 0 and dag.kind[g[0]] == "mul" and own:
                inside = sorted(inside + own)
            raw = dag.add([(f.quotient(terms[i][0], g)[0], terms[i][1] * f.quotient(
                terms[i][0], g)[1]) for i in inside])
            rest = [terms[i] for i in range(len(terms)) if i not in inside]
            new = dag.add([dag.times(g, raw)] + rest)
            gain = base - f.tree_cost([new])
            # the inner sum's terms count half an operation each, equals by gain
            if gain >= 0 and (best is None or (2 * gain + len(inside), gain) > best[4]):
                best = (gain, g, raw, rest, (2 * gain + len(inside), gain))
    finally:
        f.looked.pop()
    if best is None:
        return sn
    gain, g, raw, rest, _ = best
    new = dag.add([dag.times(g, _plain_one_level(f, raw))] + rest)
    if gain > 0:
        new = _plain_one_level(f, new)
    return new[0], s * new[1]


@pytest.mark.parametrize("seed", [s for s in range(11) if s != 7])   # 7: nothing to gain
def test_one_level_factoring_matches_a_plain_search(seed):
    dag, roots = _random_dag(seed)
    sums = [n for n in dag.live(roots)[0] if dag.kind[n] == "add"]
    f = sharing._Factoring(dag, roots)
    got = [f.sum((n, 1), 1) for n in sums]
    plain = sharing._Factoring(dag, roots)
    want = [_plain_one_level(plain, (n, 1)) for n in sums]
    assert got == want
    assert any(g != (n, 1) for g, n in zip(got, sums))     # something was factored


def _factored(monkeypatch, seed: int, work: int, limited_from: int, dag=None):
    """factor_sums over the random DAG of ``seed`` (or over ``dag``, built from it) with
    that budget, and the shapes of its answer."""
    monkeypatch.setattr(sharing, "EXACT_WORK", work)
    monkeypatch.setattr(sharing, "LIMITED_FROM", limited_from)
    built, roots = _random_dag(seed)
    dag = built if dag is None else dag         # built the same way: the same root ids
    return dag, [_shape(dag, r) for r in sharing.factor_sums(dag, roots)]


@pytest.mark.parametrize("seed", range(10))
def test_over_budget_sums_are_factored_one_level_deep_and_exact_answers_stay_exact(
        seed, monkeypatch):
    """A top sum whose exact factoring would need more than its budget is factored as if it
    had gone one level deep at once (the aborted attempt leaves no trace in the answer), and
    the exact answers kept in the memo meanwhile are the plain exact search's."""
    dag, over = _factored(monkeypatch, seed, 0, 10 ** 9)    # over budget at the first sum
    assert dag.memo[("over budget",)]
    assert over == _factored(monkeypatch, seed, 10 ** 9, 0)[1]  # one level deep at once
    # the budget lifted, in this DAG: with the memo's exact answers (the one-level ones
    # beside them) and with none, every sum factored afresh
    answers = []
    for keep in (True, False):
        again = copy.deepcopy(dag)
        again.memo = {k: v for k, v in again.memo.items() if k[0] not in (
            "factor_sums", "over budget") and (keep or k[0] != "factor")}
        answers.append(_factored(monkeypatch, seed, 10 ** 9, 10 ** 9, again)[1])
    assert answers[0] == answers[1]


def test_the_two_modes_differ_somewhere(monkeypatch):
    """Factoring one level deep gives other answers than the exact search on some of these
    DAGs (else the checks above would be vacuous)."""
    differ = sum(_factored(monkeypatch, seed, 10 ** 9, 10 ** 9)[1]
                 != _factored(monkeypatch, seed, 10 ** 9, 0)[1] for seed in range(10))
    assert differ >= 2
