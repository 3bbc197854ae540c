"""The order of an emitted C body: which temporary and which output store comes when.

:func:`~derive.codegen.straightline.lower` lists every temporary in evaluation order and
then every output entry. Printed that way, each temporary lives from its definition to the
last store that reads it, so all of them are live at once before the first store; gcc at
-O2 (x86-64 and Arm) allocates registers close to source order and spills the excess (on
the PUMA 560's J, 9 spills and 12 reloads of 206 instructions).

:func:`schedule` keeps the values computed and reorders the statements only: the pinned
temporaries (the sine and cosine calls, which clobber every floating-point register on
x86-64 and so come first) in their order, then one output store after another, each
preceded by the temporaries it needs that are not yet printed (in their order), choosing
each time the store that leaves the fewest values live: the fewest new temporaries minus
the values whose last reader it is, ties to the store that frees more, then to the lower
output index. The result is deterministic and every temporary still comes after the ones it reads.
"""
from __future__ import annotations

from collections.abc import Collection, Sequence

import sympy as sp

from derive.codegen.straightline import Assignment, OutputEntry

# beyond this many output entries the greedy choice (quadratic in them) looks at the next
# WINDOW stores in index order only
WINDOW = 48


def schedule(temps: Sequence[Assignment], outputs: Sequence[OutputEntry],
             pinned: Collection[sp.Symbol] = ()) -> list[Assignment | OutputEntry]:
    """Every temporary and output entry once, in an order that keeps few values live."""
    index = {a.symbol: k for k, a in enumerate(temps)}
    deps = [sorted({index[s] for s in a.expr.free_symbols if s in index}) for a in temps]
    out_deps = [sorted({index[s] for s in o.expr.free_symbols if s in index})
                for o in outputs]
    remaining = [0] * len(temps)           # readers (temporaries and stores) not yet printed
    for ds in (*deps, *out_deps):
        for d in ds:
            remaining[d] += 1
    done = [False] * len(temps)
    order: list[Assignment | OutputEntry] = []

    def pending(roots: Sequence[int]) -> list[int]:
        """The unprinted temporaries ``roots`` need, transitively, in printing order."""
        seen: set[int] = set()
        out: list[int] = []
        stack = [(d, False) for d in reversed(roots)]
        while stack:
            k, expanded = stack.pop()
            if expanded:
                out.append(k)
                continue
            if done[k] or k in seen:
                continue
            seen.add(k)
            stack.append((k, True))
            stack.extend((d, False) for d in reversed(deps[k]) if not done[d] and d not in seen)
        return out

    def emit_temps(ks: Sequence[int]) -> None:
        for k in ks:
            done[k] = True
            for d in deps[k]:
                remaining[d] -= 1
            order.append(temps[k])

    for k, a in enumerate(temps):
        if a.symbol in pinned and not done[k]:
            emit_temps(pending([k]))

    # pending(out_deps[j]) of each store, as last computed: a temporary is printed only
    # after all it needs, so what a store needs later is what it needed then that is still
    # unprinted, in the same order (printed temporaries only drop out of the search)
    needs: dict[int, list[int]] = {}

    def store_pending(j: int) -> list[int]:
        got = needs.get(j)
        got = pending(out_deps[j]) if got is None else [k for k in got if not done[k]]
        needs[j] = got
        return got

    def score(j: int) -> tuple[int, int, int]:
        new = store_pending(j)
        reads: dict[int, int] = {}
        for k in new:
            for d in deps[k]:
                reads[d] = reads.get(d, 0) + 1
        for d in out_deps[j]:
            reads[d] = reads.get(d, 0) + 1
        freed = sum(1 for d, n in reads.items() if remaining[d] == n)
        return len(new) - freed, -freed, j

    left = list(range(len(outputs)))
    while left:
        best = min(left[:WINDOW] if len(outputs) > WINDOW else left, key=score)
        emit_temps(store_pending(best))
        for d in out_deps[best]:
            remaining[d] -= 1
        order.append(outputs[best])
        left.remove(best)
    emit_temps([k for k in range(len(temps)) if not done[k]])   # read by no output
    return order
