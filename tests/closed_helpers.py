"""Shared helpers of the closed-chain tests: cached models and finite differences."""
from __future__ import annotations

import functools
import pathlib

import numpy as np

from derive.kinematics.closed import ClosedChainModel
from derive.spec.load import load_spec

ROOT = pathlib.Path(__file__).resolve().parent.parent
ROBOTS = ROOT / "robots"


@functools.lru_cache(maxsize=None)
def model(name: str, numeric: bool = False) -> ClosedChainModel:
    return ClosedChainModel(load_spec(str(ROBOTS / f"{name}.yaml")), numeric_geometry=numeric)


def central_difference(f, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Columns d f / d x_k by central differences, step scaled by max(1, |x_k|)."""
    x = np.asarray(x, dtype=float)
    cols = []
    for k in range(len(x)):
        step = h * max(1.0, abs(x[k]))
        e = np.zeros_like(x)
        e[k] = step
        cols.append((np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * step))
    return np.array(cols).T


def close(a: np.ndarray, b: np.ndarray, rtol: float = 1e-6, atol: float = 1e-7) -> bool:
    """Mixed tolerance against the larger of the two scales."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    scale = max(1.0, float(np.max(np.abs(b))) if b.size else 1.0)
    return bool(np.all(np.abs(a - b) <= atol + rtol * scale))
