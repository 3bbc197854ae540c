"""Block-triangular structure of a square matrix from its zero pattern.

A row-to-column matching puts nonzero entries on the diagonal; the strongly connected
components of the resulting graph are the diagonal blocks of the finest block-triangular form
(Dulmage-Mendelsohn), so det M = sign * prod(det(block)). For a 6x6 Jacobian at the wrist
centre this finds det J = det J11 * det J22 without being told where the wrist is.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

Pattern = Sequence[Sequence[bool]]   # pattern[i][j]: entry (i, j) may be nonzero


@dataclass(frozen=True)
class Split:
    """det M = sign * prod(det M[rows_k, cols_k]) over the blocks."""

    sign: int
    blocks: tuple[tuple[tuple[int, ...], tuple[int, ...]], ...]   # (rows, cols) per block


def matching(pattern: Pattern) -> list[int] | None:
    """col_of[row] for a perfect matching of the nonzero pattern, or None (det is 0)."""
    n = len(pattern)
    row_of: list[int | None] = [None] * n

    def augment(i: int, seen: set[int]) -> bool:
        for j in range(n):
            if pattern[i][j] and j not in seen:
                seen.add(j)
                if row_of[j] is None or augment(row_of[j], seen):  # type: ignore[arg-type]
                    row_of[j] = i
                    return True
        return False

    for i in range(n):
        if not augment(i, set()):
            return None
    col_of = [0] * n
    for j, i in enumerate(row_of):
        col_of[i] = j  # type: ignore[index]
    return col_of


def split(pattern: Pattern) -> Split | None:
    """The finest block-triangular split of a square pattern (None if structurally 0).
    Memoised by the pattern (the analysis of a redundant arm splits the same patterns of
    its frames and points for every minor)."""
    return _split(tuple(tuple(bool(x) for x in row) for row in pattern))


@lru_cache(maxsize=1 << 12)
def _split(pattern: tuple[tuple[bool, ...], ...]) -> Split | None:
    n = len(pattern)
    col_of = matching(pattern)
    if col_of is None:
        return None
    # edge i -> k when row i has a nonzero in the column matched to row k
    row_of_col = {c: r for r, c in enumerate(col_of)}
    succ = [[row_of_col[j] for j in range(n) if pattern[i][j] and row_of_col[j] != i]
            for i in range(n)]
    comps = _tarjan(succ)
    blocks = tuple(sorted((tuple(sorted(c)), tuple(sorted(col_of[i] for i in c)))
                          for c in comps))
    return Split(sign=_block_sign(blocks), blocks=blocks)


def _block_sign(blocks) -> int:
    """det M / prod(det block) with each block's rows and columns in increasing order: the
    sign of the permutation pairing the concatenated block rows with the block columns (the
    order of the blocks themselves does not matter: it permutes rows and columns alike)."""
    rows = [r for b in blocks for r in b[0]]
    cols = [c for b in blocks for c in b[1]]
    perm = [0] * len(rows)
    for r, c in zip(rows, cols):
        perm[r] = c
    return _sign(perm)


def _sign(perm: Sequence[int]) -> int:
    seen = [False] * len(perm)
    sign = 1
    for i in range(len(perm)):
        if seen[i]:
            continue
        j, length = i, 0
        while not seen[j]:
            seen[j] = True
            j = perm[j]
            length += 1
        if length % 2 == 0:
            sign = -sign
    return sign


def _tarjan(succ: list[list[int]]) -> list[list[int]]:
    index: dict[int, int] = {}
    low: dict[int, int] = {}
    stack: list[int] = []
    on: set[int] = set()
    out: list[list[int]] = []
    counter = [0]

    def visit(v: int) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in succ[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            out.append(comp)

    for v in range(len(succ)):
        if v not in index:
            visit(v)
    return out


def permanent(cost: Sequence[Sequence[int]]) -> int:
    """Sum over permutations of the product of entries: the number of terms a cofactor
    expansion multiplies out before anything cancels. By rows over the sets of columns
    already used (2^n partial sums, not n! products), zero entries skipped. Memoised by the
    entries (the frames and points compared for each minor repeat many)."""
    return _permanent(tuple(tuple(row) for row in cost))


@lru_cache(maxsize=1 << 12)
def _permanent(cost: tuple[tuple[int, ...], ...]) -> int:
    n = len(cost)
    partial = {0: 1}                      # columns used by rows 0..k-1 (bit mask) -> sum
    for row in cost:
        nxt: dict[int, int] = {}
        for used, value in partial.items():
            for j in range(n):
                c = row[j]
                if c and not used >> j & 1:
                    key = used | 1 << j
                    nxt[key] = nxt.get(key, 0) + value * c
        partial = nxt
    return sum(partial.values())
