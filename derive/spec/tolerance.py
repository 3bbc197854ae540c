"""The tolerances of URDF geometry recognition (:mod:`derive.spec.snap`) and their
command-line form. Kept apart from the recognition itself so that building the command line
imports neither numpy nor sympy; why these defaults is explained in :mod:`derive.spec.snap`."""
from __future__ import annotations

import math
from dataclasses import dataclass

SPEC_SNAP = "spec"       # load_spec's snap: as the spec says (else the default tolerances)
DEFAULT_ANGLE = 5e-5     # rad; also the tolerance on unit-axis components
DEFAULT_LENGTH = 1e-6    # m


@dataclass(frozen=True)
class Tolerance:
    """How near a written value must be to the exact one it is taken for."""

    angle: float = DEFAULT_ANGLE
    length: float = DEFAULT_LENGTH

    def describe(self) -> str:
        return f"angles {self.angle:g} rad, lengths {self.length:g} m"


def parse_tolerance(text: str) -> Tolerance:
    """``--snap ANGLE`` or ``--snap ANGLE,LENGTH`` (rad, m); ValueError on anything else."""
    parts = text.split(",")
    if len(parts) not in (1, 2):
        raise ValueError(f"expected ANGLE or ANGLE,LENGTH, got {text!r}")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"expected ANGLE or ANGLE,LENGTH (numbers), got {text!r}") from None
    if any(not math.isfinite(v) or v < 0 for v in values):
        raise ValueError(f"tolerances must be finite and non-negative, got {text!r}")
    if values[0] >= 0.1:
        raise ValueError(f"an angle tolerance of {values[0]} rad would merge distinct "
                         "multiples of pi/12 (they are 0.26 rad apart); use less than 0.1")
    return Tolerance(values[0], values[1] if len(values) == 2 else DEFAULT_LENGTH)
