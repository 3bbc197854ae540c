"""The joint sincos of ``derive generate --trig poly``: its constants, and how they are derived.

The emitted function (``templates/c/sincos.jinja``) computes sin and cos of one angle ``x``:

1. ``k = round(x * 2/pi)`` and ``r = x - k*pi/2`` by Cody-Waite reduction: pi/2 is split
   into parts whose leading ones have so few significant bits that ``k * part`` is exact for
   every ``|k| <= K_MAX``, so ``x - k*P1`` (and the next parts) lose nothing; ``|r| <=
   R_MAX``;
2. a minimax polynomial on ``|r| <= R_MAX``, in ``z = r*r``: ``sin r = r + r*z*S(z)``;
   in float also ``cos r = 1 - z/2 + z*z*C(z)``, in double ``cos r = sqrt(1 - sin^2 r)``
   instead (cos r >= 0.70 there, so the root is well conditioned: one multiply, one
   subtraction and one square root in place of 17 operations, within the same 2 ulp; in
   float the Cortex-M4F's 14-cycle ``vsqrt.f32`` would cost more than the 3-term C);
3. the quadrant ``k mod 4`` swaps and negates the pair.

Outside ``|x| <= X_MAX`` (and for NaN) it calls libm's sin and cos.

Run ``python -m derive.codegen.trig_poly`` to derive every constant again (mpmath, a Remez
exchange of our own, about a second) and print it as :data:`CONSTANTS` is written below;
``tests/test_trig_poly.py`` checks that the output matches, and measures the emitted C's
error against mpmath.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

X_MAX = 1.0e4            # valid input range |x| <= X_MAX, beyond it libm
R_MAX = 0.787            # |r| after reduction (pi/4 = 0.7854, plus rounding of k in float)
PRECISION = {"double": 53, "float": 24}
# coefficients per format: terms of S and of C, the fewest whose rounded minimax error
# leaves room for the evaluation's roundings within ERROR_ULP; no C: cos r = sqrt(1 - sin^2 r)
TERMS = {"double": (6, 0), "float": (3, 3)}
SPLIT_PARTS = {"double": 3, "float": 4}
ERROR_ULP = 2.0          # the bound the header states; the tests measure below it


@dataclass(frozen=True)
class Constants:
    """What the emitted sincos needs for one scalar type (each value exactly representable
    in that type, written as the shortest decimal that reads back to it)."""

    two_over_pi: str
    split: tuple[str, ...]          # pi/2 = sum(split) to within 2^-(p*parts) or so
    sin: tuple[str, ...]            # S(z) = sin[0] + sin[1]*z + ...
    cos: tuple[str, ...]            # C(z) = cos[0] + cos[1]*z + ...; () for sqrt(1 - sin^2)
    sin_error: float                # max relative error of the rounded polynomial on |r| <= R_MAX
    cos_error: float                # the same for C (0.0 without C)


# -- derivation (mpmath) ---------------------------------------------------------------------
def _round(x, scalar: str) -> float:
    """x rounded to the nearest double or float, as a Python float."""
    value = float(x)
    if scalar == "float":
        value = struct.unpack("f", struct.pack("f", value))[0]
    return value


def _text(value: float, scalar: str) -> str:
    import numpy as np
    if scalar == "float":
        return np.format_float_scientific(np.float32(value), unique=True, trim="-")
    return repr(value)


def _split(scalar: str, parts: int) -> tuple[float, ...]:
    """pi/2 as ``parts`` numbers; all but the last carry ``p - bits(K_MAX)`` significant bits,
    so their products with any |k| <= K_MAX are exact."""
    import mpmath as mp
    p = PRECISION[scalar]
    k_bits = k_max().bit_length()
    rest = mp.pi / 2
    out = []
    for i in range(parts):
        if i == parts - 1:
            v = _round(rest, scalar)
        else:
            e = mp.floor(mp.log(abs(rest), 2))          # leading bit 2^e
            quantum = mp.mpf(2) ** (e + 1 - (p - k_bits))
            v = float(mp.nint(rest / quantum) * quantum)
        out.append(v)
        rest -= mp.mpf(v)
    return tuple(out)


def k_max() -> int:
    """The largest |k| the reduction meets on |x| <= X_MAX."""
    import mpmath as mp
    return int(mp.nint(X_MAX / (mp.pi / 2))) + 1


def _remez(f, weight, lo, hi, n: int, iterations: int = 30, grid: int = 1500):
    """Coefficients c[0..n-1] of the polynomial minimising max |weight(z) (sum c_j z^j - f(z))|
    on [lo, hi]: the Remez exchange, extrema located on a grid and refined by golden search."""
    import mpmath as mp
    # Chebyshev extrema, without lo itself (where the weights here vanish)
    nodes = [lo + (hi - lo) * (1 - mp.cos(mp.pi * i / (n + 1))) / 2 for i in range(1, n + 2)]
    coeffs = None
    for _ in range(iterations):
        rows = [[z ** j for j in range(n)] + [(-1) ** i / weight(z)]
                for i, z in enumerate(nodes)]
        sol = mp.lu_solve(mp.matrix(rows), mp.matrix([f(z) for z in nodes]))
        coeffs = [sol[j] for j in range(n)]

        def err(z):
            return weight(z) * (mp.polyval(coeffs[::-1], z) - f(z))
        zs = [lo + (hi - lo) * mp.mpf(i) / grid for i in range(grid + 1)]
        es = [err(z) for z in zs]
        extrema = []
        for i in range(grid + 1):
            left = es[i - 1] if i > 0 else None
            right = es[i + 1] if i < grid else None
            e = es[i]
            if (left is None or abs(e) >= abs(left)) and (right is None or abs(e) >= abs(right)) \
                    and e != 0:
                a = zs[max(i - 1, 0)]
                b = zs[min(i + 1, grid)]
                extrema.append(_golden(lambda z: -abs(err(z)), a, b))
        # keep alternating signs, the largest of each run of equal sign
        alt: list = []
        for z in extrema:
            if alt and mp.sign(err(z)) == mp.sign(err(alt[-1])):
                if abs(err(z)) > abs(err(alt[-1])):
                    alt[-1] = z
            else:
                alt.append(z)
        while len(alt) > n + 1:
            alt.pop(0 if abs(err(alt[0])) < abs(err(alt[-1])) else -1)
        if len(alt) < n + 1:
            break
        if max(abs(a - b) for a, b in zip(alt, nodes)) < mp.mpf(10) ** (-mp.mp.dps + 10):
            nodes = alt
            break
        nodes = alt
    return coeffs


def _golden(f, a, b, steps: int = 60):
    import mpmath as mp
    g = (mp.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    for _ in range(steps):
        if f(c) < f(d):
            b = d
        else:
            a = c
        c, d = b - g * (b - a), a + g * (b - a)
    return (a + b) / 2


def _sin_target(z):
    import mpmath as mp
    r = mp.sqrt(z)
    return (mp.sin(r) / r - 1) / z if z else -mp.mpf(1) / 6


def _cos_target(z):
    import mpmath as mp
    r = mp.sqrt(z)
    return (mp.cos(r) - 1 + z / 2) / (z * z) if z else mp.mpf(1) / 24


def _sin_weight(z):
    """Relative error of sin r per unit error in S: r*z / sin r."""
    import mpmath as mp
    r = mp.sqrt(z)
    return z * r / mp.sin(r) if z else mp.mpf(0)


def _cos_weight(z):
    import mpmath as mp
    return z * z / mp.cos(mp.sqrt(z))


def _max_relative_error(coeffs: list[float], sin: bool, samples: int = 3000) -> float:
    """max over |r| <= R_MAX of |poly(r) - f(r)| / |f(r)| with the rounded coefficients,
    in exact arithmetic (the roundings of the evaluation come on top: measured in the tests)."""
    import mpmath as mp
    worst = mp.mpf(0)
    for i in range(1, samples + 1):
        r = mp.mpf(R_MAX) * i / samples
        z = r * r
        p = mp.polyval([mp.mpf(c) for c in coeffs[::-1]], z)
        if sin:
            approx, exact = r + r * z * p, mp.sin(r)
        else:
            approx, exact = 1 - z / 2 + z * z * p, mp.cos(r)
        worst = max(worst, abs(approx - exact) / abs(exact))
    return float(worst)


def derive_constants(scalar: str) -> Constants:
    import mpmath as mp
    with mp.workdps(50):
        hi = mp.mpf(R_MAX) ** 2
        n_sin, n_cos = TERMS[scalar]
        s = [_round(c, scalar) for c in _remez(_sin_target, _sin_weight, mp.mpf(0), hi, n_sin)]
        c = [_round(x, scalar) for x in _remez(_cos_target, _cos_weight, mp.mpf(0), hi, n_cos)
             ] if n_cos else []
        split = _split(scalar, SPLIT_PARTS[scalar])
        return Constants(
            two_over_pi=_text(_round(2 / mp.pi, scalar), scalar),
            split=tuple(_text(v, scalar) for v in split),
            sin=tuple(_text(v, scalar) for v in s), cos=tuple(_text(v, scalar) for v in c),
            sin_error=float(f"{_max_relative_error(s, True):.3g}"),
            cos_error=float(f"{_max_relative_error(c, False):.3g}") if c else 0.0)


# -- the committed constants (python -m derive.codegen.trig_poly prints them) ----------------
CONSTANTS: dict[str, Constants] = {
    'double': Constants(
        two_over_pi='0.6366197723675814',
        split=(
            '1.5707963267941523',
            '7.443547480488527e-13',
            '-1.9034889620193266e-25',
        ),
        sin=(
            '-0.1666666666666663',
            '0.008333333333321888',
            '-0.0001984126982939701',
            '2.7557313552333348e-06',
            '-2.50507366194052e-08',
            '1.589556609656913e-10',
        ),
        cos=(),
        sin_error=5.23e-18, cos_error=0.0),
    'float': Constants(
        two_over_pi='6.3661975e-01',
        split=(
            '1.5703125e+00',
            '4.837513e-04',
            '7.5495336e-08',
            '2.563344e-12',
        ),
        sin=(
            '-1.6666654e-01',
            '8.332151e-03',
            '-1.9513954e-04',
        ),
        cos=(
            '4.1666646e-02',
            '-1.3887304e-03',
            '2.4431638e-05',
        ),
        sin_error=7.92e-09, cos_error=1.77e-10),
}


def constants_source(constants: dict[str, Constants]) -> str:
    """:data:`CONSTANTS` as Python source, the way it is written in this file."""
    lines = ["CONSTANTS: dict[str, Constants] = {"]
    for scalar, c in constants.items():
        lines.append(f"    {scalar!r}: Constants(")
        lines.append(f"        two_over_pi={c.two_over_pi!r},")
        for name in ("split", "sin", "cos"):
            values = getattr(c, name)
            if not values:
                lines.append(f"        {name}=(),")
                continue
            lines.append(f"        {name}=(")
            lines += [f"            {v!r}," for v in values]
            lines.append("        ),")
        lines.append(f"        sin_error={c.sin_error!r}, cos_error={c.cos_error!r}),")
    lines.append("}")
    return "\n".join(lines)


def main() -> None:
    print(constants_source({s: derive_constants(s) for s in ("double", "float")}))


if __name__ == "__main__":
    main()
