"""derive.codegen.schedule: the emitted body's order keeps every dependency and few live values."""
from __future__ import annotations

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
