"""derive: symbolic velocity kinematics and code generation for robot manipulators.

``derive.load(path)`` returns a :class:`derive.api.Model` (see the README, "Python API").
The API is imported on first use, so ``import derive`` stays cheap.
"""
from __future__ import annotations

from derive.version import VERSION as __version__

__all__ = ["load", "Model", "Matrix", "__version__"]


def __getattr__(name: str):
    if name in ("load", "Model", "Matrix", "Singularities", "ClosedSingularities"):
        from derive import api
        return getattr(api, name)
    raise AttributeError(f"module 'derive' has no attribute {name!r}")
