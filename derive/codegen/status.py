"""The status contract of emitted code: one set of codes and one rank criterion.

Every emitted function that can fail returns ``int`` in C (and a status last in Python):

* ``OK`` (0): the outputs hold the promised result, every entry finite;
* ``SINGULAR`` (1): a matrix it must invert is rank-deficient by :func:`rank_tolerance`
  (or an Euler-angle rate map is at its representation singularity);
* ``NOT_CONVERGED`` (2): an iteration stopped without meeting its tolerance;
* ``NONFINITE`` (3): an input is NaN or infinite, or the result overflowed;
* ``BAD_ARGUMENT`` (4): an enumeration out of range or a zero quaternion.

On a non-zero status the array outputs are zero (an in/out guess keeps the value passed in;
``clik_step`` keeps ``q_next = q``). Functions that cannot fail (expression functions, whose
outputs are polynomials in sines and cosines of the inputs) return ``void`` or a value: finite
inputs give finite outputs, and a non-finite input propagates.

Rank decisions: Householder QR with column pivoting, A P = Q R, of the matrix whose
transpose is solved (A = J_t^T, with [J_t^T; lambda I] for damped least squares; closed
chains A = K*^T, M x M, for jacobian_eq, solve_passive and kstar_rcond). The matrix
is rank-deficient when some |R_kk| <= tol |R_00|; |R_00| is within sqrt(cols) of sigma_max
and the smallest |R_kk| tracks sigma_min, so this is the scale-aware test
sigma_min <= tol sigma_max. The default ``tol`` is RANK_FACTOR * max(rows, cols) * eps of
the build's scalar type; the Python module uses the same algorithm and tolerance.
"""
from __future__ import annotations

OK = 0
SINGULAR = 1
NOT_CONVERGED = 2
NONFINITE = 3
BAD_ARGUMENT = 4

# (name, value, meaning), the order of the header's #defines and the Python constants
CODES: tuple[tuple[str, int, str], ...] = (
    ("OK", OK, "ok: every output finite and as documented"),
    ("SINGULAR", SINGULAR, "singular: rank-deficient matrix or representation singularity"),
    ("NOT_CONVERGED", NOT_CONVERGED, "an iteration did not converge"),
    ("NONFINITE", NONFINITE, "a NaN or infinite input, or a result that overflowed"),
    ("BAD_ARGUMENT", BAD_ARGUMENT, "an enumeration out of range or a zero quaternion"),
)

EPS = {"double": 2.0 ** -52, "float": 2.0 ** -23}
# measured at every exact singularity `derive singularities` prints, float and double: the
# smallest |R_kk| / |R_00| is below 1e-16 (double) and 3e-7 (float); 8 leaves a margin for
# rounding in the Jacobian's entries without flagging configurations a solve handles
RANK_FACTOR = 8


def rank_tolerance(scalar: str, rows: int, cols: int) -> float:
    """Default relative tolerance of the pivoted-QR rank test for a rows x cols matrix."""
    return RANK_FACTOR * max(rows, cols) * EPS[scalar]


def contract_notes(prefix: str) -> list[str]:
    """Header lines stating the contract (the same text in every generated header);
    ``prefix`` is the C macro prefix (``PUMA560_``) or empty for Python."""
    codes = ", ".join(f"{prefix}{name} {value}" for name, value, _ in CODES)
    return [
        f"status: every function that can fail returns int: {codes}; on a non-zero status "
        "array outputs are zero (in/out guesses keep their value, clik_step keeps q_next = "
        "q); status 0 means every output is finite. Non-finite inputs (every slot, by-value "
        f"ones included) give {prefix}NONFINITE. void and value functions cannot fail: "
        "finite inputs give finite outputs",
    ]
