"""Frames, joint axes and Jacobians of a serial model evaluated with numpy.

The symbolic side decides what to factor; this numeric side answers the questions that are
cheaper to ask with numbers: which frames and reference points leave a determinant unchanged,
the generic rank of a row subset, where a factor's zero set is, which axes line up there, and
the rank and lost directions at a configuration. It walks the model's elementary motions, so
it needs one small lambdify (the motions' values), not one per Jacobian.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import sympy as sp

from derive.kinematics.numeric import Program
from derive.kinematics.serial import ROWS, SerialModel


def _elementary(kind: str, axis: str, value: float) -> np.ndarray:
    T = np.eye(4)
    k = "xyz".index(axis)
    if kind == "trans":
        T[k, 3] = value
        return T
    c, s = np.cos(value), np.sin(value)
    i, j = [(1, 2), (2, 0), (0, 1)][k]
    T[i, i], T[i, j], T[j, i], T[j, j] = c, -s, s, c
    return T


class NumericChain:
    """The model's frames as numbers, geometry fixed to ``values`` (symbol -> number)."""

    def __init__(self, model: SerialModel, values: Mapping[sp.Symbol, float]) -> None:
        self.model = model
        subs = {k: sp.Float(v) for k, v in values.items()}
        exprs = [sp.sympify(m.value).xreplace(subs) for m in model.motions]
        left = set().union(*(e.free_symbols for e in exprs)) - set(model.q) if exprs else set()
        if left:
            raise ValueError(f"no value for {', '.join(sorted(map(str, left)))}")
        self._values = Program(exprs, model.q) if exprs else None

    def transforms(self, q: Sequence[float]) -> list[np.ndarray]:
        """World pose of the frame at every motion position 0..len(motions)."""
        values = self._values.run(list(q)) if self._values else []
        T = np.eye(4)
        out = [T]
        for m, v in zip(self.model.motions, values):
            T = T @ _elementary(m.kind, m.axis, float(v))
            out.append(T)
        return out

    def axes(self, q: Sequence[float], Ts: list[np.ndarray] | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
        """Joint axis directions (N x 3, flipped joints negated) and a point on each axis."""
        Ts = Ts if Ts is not None else self.transforms(q)
        # a joint acts along one coordinate axis of its frame (z for DH rows)
        dirs = np.array([ax.sign * Ts[ax.position][:3, "xyz".index(getattr(ax, "axis", "z"))]
                         for ax in self.model.axes])
        points = np.array([Ts[ax.position][:3, 3] for ax in self.model.axes])
        return dirs, points

    def jacobian(self, q: Sequence[float], frame: int = 0, point: int | None = None,
                 Ts: list[np.ndarray] | None = None) -> np.ndarray:
        """Geometric Jacobian [v; w] (6 x N) at the origin of motion position ``point`` (the
        tool when None), both parts in the frame at motion position ``frame``."""
        Ts = Ts if Ts is not None else self.transforms(q)
        p = Ts[self.model.position_of("tool") if point is None else point][:3, 3]
        dirs, origins = self.axes(q, Ts)
        J = np.zeros((6, self.model.n))
        revolute = np.array([ax.type == "revolute" for ax in self.model.axes])
        J[:3] = np.where(revolute, np.cross(dirs, p - origins).T, dirs.T)   # one cross for all
        J[3:] = np.where(revolute, dirs.T, 0.0)
        R = Ts[frame][:3, :3]
        return np.vstack([R.T @ J[:3], R.T @ J[3:]])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors with the products and differences np.cross forms (the same
    numbers), without its broadcasting set-up: the labels take thousands."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def row_indices(rows: Sequence[str]) -> list[int]:
    return [ROWS.index(r) for r in rows]


def maximal_minors(M: np.ndarray) -> np.ndarray:
    """All r x r minors of an r x N matrix, columns in lexicographic order."""
    from itertools import combinations
    r, n = M.shape
    return np.array([np.linalg.det(M[:, list(c)]) for c in combinations(range(n), r)])


def numeric_rank(M: np.ndarray, rtol: float = 1e-9) -> int:
    if M.size == 0:
        return 0
    sv = np.linalg.svd(M, compute_uv=False)
    return int(np.sum(sv > rtol * max(sv[0], 1e-300))) if sv[0] > 0 else 0
