"""The knobs of code generation, each documented where it is declared."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Scalar = Literal["double", "float"]
TrigSums = Literal["identity", "call"]
Trig = Literal["libm", "poly"]
TRIG = ("libm", "poly")
LANGUAGES = ("c", "python")
BUILDS = ("cmake", "pkgconfig")   # build-system files `--build` can add
DEFAULT_OUT = "generated"


@dataclass(frozen=True)
class Options:
    scalar: Scalar = "double"
    """C scalar type. ``float`` prints ``float`` everywhere, ``sinf``/``cosf``/``sqrtf`` and
    ``F``-suffixed literals, so the code is clean under ``-Wdouble-promotion``. Python output
    always computes in the input's dtype (float64 or complex128)."""

    runtime_params: bool = False
    """False: geometry parameters are baked in as literals. True: they come in through a
    ``const <name>_params *p`` argument (C) or a ``params`` argument (Python), for calibrated
    robots."""

    trig_sums: TrigSums = "identity"
    """How sin/cos of joint sums (q2 + q3) are computed from each joint's own sin and cos:
    ``identity`` by the angle-addition formulas (a few multiplies), ``call`` by one libm call
    per sum. ``make bench`` measures both; identity is the faster on this machine."""

    trig: Trig = "libm"
    """How C computes each angle's sine and cosine: ``libm`` calls ``sin`` and ``cos`` (the
    default); ``poly`` calls one inline ``<name>_sincos`` of our own per angle (Cody-Waite
    reduction and minimax polynomials, :mod:`.trig_poly`; within 2 ulp for |q| <= 1e4 rad,
    libm beyond). The Python output ignores it and always uses numpy's sin and cos."""

    cse: bool = True
    """Eliminate common subexpressions across all outputs of a function. Off only for the
    benchmark's comparison."""

    share: bool = True
    """After sympy's CSE, share partial products and sums (:mod:`.sharing`): the pair of
    factors or terms found in the most products or sums becomes a temporary, repeatedly."""
