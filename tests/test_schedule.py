"""derive.codegen.schedule: the emitted body's order keeps every dependency and few live values."""
from __future__ import annotations

from collections import Counter

import sympy as sp

from derive.codegen.schedule import schedule
from derive.codegen.straightline import Assignment, OutputEntry


def _live_peak(order, temps) -> int:
    """Most temporaries defined and still to be read at once, along ``order``."""
    names = {a.symbol for a in temps}
    readers: dict[sp.Symbol, int] = {}
    for item in order:
        for s in item.expr.free_symbols & names:
            readers[s] = readers.get(s, 0) + 1
    live, peak = set(), 0
    for item in order:
        for s in item.expr.free_symbols & names:
            readers[s] -= 1
            if not readers[s]:
                live.discard(s)
        if isinstance(item, Assignment):
            live.add(item.symbol)
        peak = max(peak, len(live))
    return peak


def _program():
    q = sp.symbols("q0:4")
    s = sp.symbols("s0:4")
    a, b, c = sp.symbols("a0:4"), sp.symbols("b0:4"), sp.symbols("c0:4")
    # four chains a -> b -> c, every link read by a store; listed as lower lists them, each
    # level of every chain before the next level
    temps = [Assignment(s[i], sp.sin(q[i])) for i in range(4)]
    temps += [Assignment(a[i], 2 * s[i]) for i in range(4)]
    temps += [Assignment(b[i], a[i] + 1) for i in range(4)]
    temps += [Assignment(c[i], b[i] * s[i]) for i in range(4)]
    outputs = [OutputEntry("J", 3 * i, a[i] + c[i]) for i in range(4)]
    outputs += [OutputEntry("J", 3 * i + 1, b[i]) for i in range(4)]
    outputs.append(OutputEntry("J", 2, sp.Integer(0)))
    return temps, outputs


def test_every_statement_once_after_what_it_reads():
    temps, outputs = _program()
    order = schedule(temps, outputs, pinned={a.symbol for a in temps[:4]})
    assert sorted(map(id, order)) == sorted(map(id, [*temps, *outputs]))
    seen: set[sp.Symbol] = set()
    names = {a.symbol for a in temps}
    for item in order:
        assert item.expr.free_symbols & names <= seen, item
        if isinstance(item, Assignment):
            seen.add(item.symbol)
    # the pinned calls first, in their order
    assert order[:4] == temps[:4]


def test_fewer_live_values_than_temps_then_outputs():
    temps, outputs = _program()
    order = schedule(temps, outputs, pinned={a.symbol for a in temps[:4]})
    before = _live_peak([*temps, *outputs], temps)
    after = _live_peak(order, temps)
    assert (before, after) == (12, 6)


def test_deterministic():
    temps, outputs = _program()
    first = schedule(temps, outputs)
    assert all(schedule(temps, outputs) == first for _ in range(3))


def _plain_schedule(temps, outputs, pinned=()):
    """The schedule's rule, spelled out with nothing remembered between choices: the
    pinned temporaries first, then each time the store (among the first WINDOW left) that
    leaves the fewest values live, ties to the one that frees more, then the lower index."""
    from derive.codegen.schedule import WINDOW
    index = {a.symbol: k for k, a in enumerate(temps)}

    def deps_of(e):
        return sorted({index[s] for s in e.free_symbols if s in index})
    deps = [deps_of(a.expr) for a in temps]
    out_deps = [deps_of(o.expr) for o in outputs]
    done: list[int] = []

    def needed(roots):
        out: list[int] = []

        def visit(k):
            if k in done or k in out:
                return
            for d in deps[k]:
                visit(d)
            out.append(k)
        for r in roots:
            visit(r)
        return out

    def readers_left(k):
        users = [j for j in range(len(temps)) if j not in done and k in deps[j]]
        return len(users) + sum(1 for j in left if k in out_deps[j])
    order = []
    for k, a in enumerate(temps):
        if a.symbol in pinned:
            for m in needed([k]):
                done.append(m)
                order.append(temps[m])
    left = list(range(len(outputs)))
    while left:
        def score(j):
            new = needed(out_deps[j])
            # a value is freed when this store and what it prints are all its readers left
            reads = Counter(d for k in new for d in deps[k]) + Counter(out_deps[j])
            freed = sum(1 for d, n in reads.items() if readers_left(d) == n)
            return len(new) - freed, -freed, j
        best = min(left[:WINDOW] if len(outputs) > WINDOW else left, key=score)
        for m in needed(out_deps[best]):
            done.append(m)
            order.append(temps[m])
        order.append(outputs[best])
        left.remove(best)
    order += [temps[k] for k in range(len(temps)) if k not in done]
    return order


def test_the_order_is_the_rules_order(rng):
    """schedule remembers what each store needed at its last score (printed temporaries
    drop out of it); the order is the one the rule gives when everything is searched
    again each time, on random programs with shared temporaries, pinned calls and more
    stores than the window."""
    for n_temps, n_out in ((30, 12), (60, 70)):
        for _ in range(3):
            syms = sp.symbols(f"t0:{n_temps}")
            temps = []
            for k in range(n_temps):
                reads = [syms[int(i)] for i in rng.integers(0, k, size=min(k, 3))] if k else []
                temps.append(Assignment(syms[k], sp.Add(sp.Symbol(f"x{k}"), *reads)))
            outputs = [OutputEntry("J", j, sp.Add(*[syms[int(i)] for i in rng.integers(
                0, n_temps, size=int(rng.integers(1, 4)))])) for j in range(n_out)]
            pinned = {syms[int(i)] for i in rng.integers(0, n_temps, size=3)}
            assert schedule(temps, outputs, pinned) == _plain_schedule(temps, outputs, pinned)
