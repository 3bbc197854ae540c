"""Numeric evaluation of symbolic results (numpy via lambdify), for checks and `--at`."""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
import sympy as sp


def evaluator(exprs: sp.Matrix | sp.Expr, args: Sequence[sp.Symbol],
              values: Mapping[sp.Symbol, sp.Expr] | None = None) -> Callable[..., np.ndarray]:
    """f(*arg_values) -> ndarray of the matrix's shape (plus the arguments' broadcast shape),
    with geometry substituted from ``values``."""
    M = sp.Matrix(exprs) if not isinstance(exprs, sp.MatrixBase) else exprs
    if values:
        M = M.xreplace(dict(values))
    shape = M.shape
    f = sp.lambdify(list(args), list(M), modules="numpy", cse=True)

    def call(*xs: object) -> np.ndarray:
        batch = np.broadcast(*xs).shape if xs else ()
        dtype = np.result_type(*xs, float) if xs else float
        flat = [np.broadcast_to(np.asarray(v, dtype=dtype), batch) for v in f(*xs)]
        return np.stack(flat).reshape(shape + batch) if flat else np.zeros(shape, dtype)
    return call
