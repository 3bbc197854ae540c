"""derive: symbolic velocity kinematics and code generation for robot manipulators.

``derive.load(path)`` returns a :class:`derive.api.Model` (see the README, "Python API").
The API is imported on first use, so ``import derive`` stays cheap.
"""
from __future__ import annotations

import importlib.util
import os
import sys


def keep_sympy_ground_types() -> None:
    """Keep sympy's ground types what they were before python-flint became a dependency.

    sympy switches to FLINT ground types by itself when python-flint is importable. derive
    uses FLINT for one job, multivariate factoring (:mod:`derive.simplify.trig`); the
    switch would change every other sympy computation in the process, and sympy's own
    factoring of our determinants runs 2-20x slower under it. So, unless the user chose
    (SYMPY_GROUND_TYPES set) or sympy is already imported: gmpy2 when installed, else Python.
    """
    if "SYMPY_GROUND_TYPES" not in os.environ and "sympy" not in sys.modules:
        os.environ["SYMPY_GROUND_TYPES"] = (
            "gmpy" if importlib.util.find_spec("gmpy2") is not None else "python")


keep_sympy_ground_types()

__all__ = ["load", "Model", "Matrix", "__version__"]


def __getattr__(name: str):
    if name == "__version__":
        # importlib.metadata costs more than the rest of the command line's start-up
        from derive.version import VERSION
        return VERSION
    if name in ("load", "Model", "Matrix", "Singularities", "ClosedSingularities"):
        from derive import api
        return getattr(api, name)
    raise AttributeError(f"module 'derive' has no attribute {name!r}")
