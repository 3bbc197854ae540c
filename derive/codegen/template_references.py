"""High-precision references for the template algorithms, one per macro of ``templates/``.

The self-test ``test_<name>.c`` compares each template function with values computed here at
generation time: the algorithm the emitted code runs (pivoted Householder QR, one CLIK step,
damped Newton), written again in mpmath at :data:`DPS` digits and
applied to the unit's expression functions evaluated from their unsimplified symbolic outputs
at the same precision. Nothing here runs emitted code, numpy or libm, so every value is
rounded once (by :mod:`.reference`) and the printed digits are the same on every machine.

Same contract as the emitted code: the same status codes (:mod:`.status`), the same rank
tests with the same tolerances, the same outputs on failure (zeros; ``q_next = q`` for
``clik_step``; the guess for ``solve_passive``), the same damping and the same Newton path.
Where the emitted code decides something by comparing a computed number with a threshold (a
rank test, a branch of the quaternion or ZYZ formulas, a line-search acceptance, Newton's
stopping test), the C result on a target depends on that comparison coming out as it does
here in exact arithmetic. A reference therefore checks that every such number is at least
:data:`MARGIN` times away from its threshold (in the direction of both builds' thresholds:
the references serve float builds too) and raises :class:`NoReference` otherwise, and the
self-test draws another configuration.

A reference is ``ref(f, call, x) -> list of outputs`` (each a flat list of mpf, ``f.outputs``
order): ``x`` maps every input name to a flat list of mpf (by-value inputs have one entry) and
``call(name, x)`` returns the outputs of another function of the unit as lists of mpf. Call it
inside ``mpmath.workdps(DPS)``. Templates outside ``templates/`` (tests, extensions) add
theirs with :func:`register`.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mpmath
from mpmath import mp

from derive.codegen import status
from derive.codegen.unit import TemplateFunction

DPS = 30
# a decision's quantity must be this factor away from its threshold (rank ratios,
# the ZYZ sin(beta), guards): a target computes it with an error of a few eps times its
# scale, far below a tenth of any threshold here (the rank tolerance is 8 max(rows, cols) eps)
MARGIN = 10
# relative closeness below which two numbers an algorithm compares count as tied (the sign
# of a singular vector, a line-search acceptance, the sign of Q . Q_d)
TIE = 1e-6
ZYZ_MARGIN = 1e-6      # no ZYZ reference this close to sin(beta) = 0
WRAP_MARGIN = 1e-6     # nor an angle error this close to the +-pi of its wrap

Caller = Callable[[str, dict], list]
Reference = Callable[[TemplateFunction, Caller, dict], list]


class NoReference(ValueError):
    """This configuration has no well-conditioned value: draw another."""


REFERENCES: dict[str, Reference] = {}


def register(macro: str) -> Callable[[Reference], Reference]:
    def add(ref: Reference) -> Reference:
        REFERENCES[macro] = ref
        return ref
    return add


def reference_of(f: TemplateFunction) -> Reference:
    try:
        return REFERENCES[f.macro]
    except KeyError:
        raise ValueError(f"template function {f.name}: macro {f.macro!r} has no "
                         "high-precision reference (derive.codegen.template_references)"
                         ) from None


def decide(value, threshold: dict[str, float], what: str) -> bool:
    """``value <= threshold`` (the emitted code's failure test, e.g. a rank ratio against its
    tolerance) when that holds with :data:`MARGIN` for the double threshold, False when
    ``value`` exceeds the float threshold by the margin; NoReference in between."""
    if value * MARGIN <= threshold["double"]:
        return True
    if value >= MARGIN * threshold["float"]:
        return False
    raise NoReference(f"{what} {mpmath.nstr(value, 3)} within {MARGIN}x of its threshold")


# -- small dense linear algebra on lists (rows) of mpf ---------------------------------------
def zeros(n: int) -> list:
    return [mp.mpf(0)] * n


def rows_of(flat: list, cols: int) -> list[list]:
    return [list(flat[r * cols:(r + 1) * cols]) for r in range(len(flat) // cols)]


def transpose(A: list[list]) -> list[list]:
    return [list(r) for r in zip(*A)]


def matmul(A: list[list], B: list[list]) -> list[list]:
    Bt = transpose(B)
    return [[mp.fsum(a * b for a, b in zip(r, c)) for c in Bt] for r in A]


def matvec(A: list[list], x: list) -> list:
    return [mp.fsum(a * b for a, b in zip(r, x)) for r in A]


def cross(a: list, b: list) -> list:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


_FACTORED: dict[tuple, "QR"] = {}      # QR.of's memo


@dataclass
class QR:
    """Householder QR with column pivoting, A P = Q R, as ``qr()`` in
    templates/c/ik_linalg.jinja: reflectors below the diagonal of ``a``, R's diagonal in
    ``r``, R's strict upper triangle in ``a``, P in ``perm``."""

    a: list[list]
    beta: list
    r: list
    perm: list[int]

    @classmethod
    def of(cls, A: list[list]) -> QR:
        """The factorization of ``A`` at the working precision. Memoised by the entries'
        values and the precision (the rates, null-space, manipulability and CLIK references
        of one configuration all factor the same J_t^T, and each *_tol twin again); a QR is
        only read after it is made."""
        key = (mp.prec, tuple(tuple(row) for row in A))
        got = _FACTORED.get(key)
        if got is None:
            if len(_FACTORED) >= 256:
                _FACTORED.clear()
            got = _FACTORED[key] = cls._of(A)
        return got

    @classmethod
    def _of(cls, A: list[list]) -> QR:
        a = [list(row) for row in A]
        rows, cols = len(a), len(a[0])
        perm = list(range(cols))
        beta, r = zeros(cols), zeros(cols)
        for k in range(cols):
            norms = [mp.fsum(a[i][j] ** 2 for i in range(k, rows)) for j in range(k, cols)]
            best = k + max(range(len(norms)), key=lambda j: (norms[j], -j))
            if best != k:
                perm[k], perm[best] = perm[best], perm[k]
                for row in a:
                    row[k], row[best] = row[best], row[k]
            alpha = mp.sqrt(norms[best - k])
            if a[k][k] > 0:
                alpha = -alpha
            r[k] = alpha
            a[k][k] -= alpha
            vv = mp.fsum(a[i][k] ** 2 for i in range(k, rows))
            beta[k] = 2 / vv if vv > 0 else mp.mpf(0)
            for j in range(k + 1, cols):
                acc = beta[k] * mp.fsum(a[i][k] * a[i][j] for i in range(k, rows))
                for i in range(k, rows):
                    a[i][j] -= acc * a[i][k]
        return cls(a, beta, r, perm)

    def ratio(self):
        """min_k |R_kk| / |R_00|, the quantity the rank test compares with tol (0 for a
        zero matrix, which the test calls singular)."""
        top = abs(self.r[0])
        return min(abs(x) for x in self.r) / top if top else mp.mpf(0)

    def singular(self, tol: dict[str, float]) -> bool:
        return decide(self.ratio(), tol, "rank ratio |R_kk|/|R_00|")

    def solve(self, v: list) -> list:
        """The least-norm w with A^T w = v (``qr_solve()``)."""
        a, rows, cols = self.a, len(self.a), len(self.r)
        w = zeros(rows)
        for k in range(cols):
            w[k] = (v[self.perm[k]] - mp.fsum(a[i][k] * w[i] for i in range(k))) / self.r[k]
        for k in range(cols - 1, -1, -1):
            acc = self.beta[k] * mp.fsum(a[i][k] * w[i] for i in range(k, rows))
            for i in range(k, rows):
                w[i] -= acc * a[i][k]
        return w


def least_norm(A: list[list], b: list, tol: dict[str, float]) -> list | None:
    """The least-norm x with A x = b by the pivoted QR of A^T, None when A fails the rank
    test: the emitted ``solve`` of the IK templates."""
    F = QR.of(transpose(A))
    return None if F.singular(tol) else F.solve(b)


def code(name: str) -> list:
    return [mp.mpf(getattr(status, name))]


# -- statics: velocity ellipsoids -------------------------------------------------------------
@register("velocity_ellipsoid")
def velocity_ellipsoid(f: TemplateFunction, call: Caller, x: dict) -> list:
    """Singular values of the rows of J, descending, and the left singular vectors, each
    column's largest-magnitude entry positive. Directions are only defined (and the C's
    Jacobi rotations only agree with them) where the singular values are apart and the
    largest entry of each direction is not tied in magnitude with one of the other sign."""
    n, rows = f.context["n"], f.context["rows"]
    J = rows_of(call(f.context["jacobian"], x)[0], n)
    A = mpmath.matrix([J[r] for r in rows])
    m = A.rows
    U, s, _ = mp.svd_r(A, full_matrices=True, compute_uv=True)
    sigma = [s[i] if i < len(s) else mp.mpf(0) for i in range(m)]
    order = sorted(range(m), key=lambda i: -sigma[i])
    axes = [sigma[i] for i in order]
    scale = max(axes[0], 1)
    if any(axes[i] - axes[i + 1] < 1e-3 * scale for i in range(m - 1)):
        raise NoReference("two semi-axes nearly equal: directions ill-conditioned")
    cols = []
    for i in order:
        c = [U[r, i] for r in range(m)]
        big = max(abs(v) for v in c)
        signs = {v > 0 for v in c if abs(v) >= (1 - TIE) * big}
        if len(signs) > 1:
            raise NoReference("a direction's largest entries tie with opposite signs")
        cols.append([-v for v in c] if signs == {False} else c)
    return [axes, [cols[j][r] for r in range(m) for j in range(m)]]


# -- inverse differential kinematics ---------------------------------------------------------
def _task(f: TemplateFunction, call: Caller, x: dict) -> list[list]:
    J = rows_of(call(f.context["jacobian"], x)[0], len(x["q"]))
    return [J[r] for r in f.context["rows"]]


@register("ik_rates")
def ik_rates(f: TemplateFunction, call: Caller, x: dict) -> list:
    """templates/<lang>/ik_rates.jinja: the least-norm solution of J_t qdot = v_t by the
    pivoted QR of J_t^T, or of [J_t^T; lambda I] for damped least squares."""
    kind, M = f.context["kind"], f.context["M"]
    Jt = _task(f, call, x)
    n = len(Jt[0])
    y = [x["twist"][r] for r in f.context["rows"]]
    if kind == "nullspace":
        y = [a - b for a, b in zip(y, matvec(Jt, x["qdot_a"]))]
    A = transpose(Jt)
    if kind == "dls":
        lam = x["lambda"][0]
        A += [[lam if i == j else mp.mpf(0) for j in range(M)] for i in range(M)]
    F = QR.of(A)
    if F.singular(_rank_tol(f, x)):
        return [zeros(n), code("SINGULAR")]
    qdot = F.solve(y)[:n]
    if kind == "nullspace":
        qdot = [a + b for a, b in zip(qdot, x["qdot_a"])]
    return [qdot, code("OK")]


def _rank_tol(f: TemplateFunction, x: dict) -> dict[str, float]:
    """The rank tolerance per scalar type: the caller's tol in the *_tol twins (a negative
    one is BAD_ARGUMENT before any test; the self-test draws it positive), else the default."""
    if not f.context.get("user_tol"):
        return f.context["tol"]
    tol = float(x["tol"][0])
    return {"double": tol, "float": tol}


@register("ik_manipulability")
def ik_manipulability(f: TemplateFunction, call: Caller, x: dict) -> list:
    """dw/dq_k = w sum_ic Y_ic dJ_t/dq_k,ic, w = prod |R_kk|, row i of Y = (J_t^+ e_i)^T, by
    the pivoted QR of J_t^T (templates/<lang>/ik_manipulability.jinja)."""
    rows, M = f.context["rows"], f.context["M"]
    Jt = _task(f, call, x)
    n = len(Jt[0])
    F = QR.of(transpose(Jt))
    if F.singular(_rank_tol(f, x)):
        return [zeros(n), code("SINGULAR")]
    w = mp.fprod(abs(v) for v in F.r)
    Y = [F.solve([mp.mpf(int(i == k)) for k in range(M)]) for i in range(M)]
    grad = []
    for k in range(n):
        e = [mp.mpf(int(i == k)) for i in range(n)]
        Jd = rows_of(call(f.context["jacobian_dot"], {**x, "qd": e})[0], n)
        grad.append(w * mp.fsum(Y[i][c] * Jd[r][c] for i, r in enumerate(rows)
                                for c in range(n)))
    return [grad, code("OK")]


def quaternion(R: list[list]) -> list:
    """Unit quaternion (eta, eps) of R by the largest-pivot branch, as the templates: the
    branches agree in exact arithmetic wherever their pivot is not zero, so the branch a
    target picks by its rounding does not matter."""
    t = R[0][0] + R[1][1] + R[2][2]
    if t >= R[0][0] and t >= R[1][1] and t >= R[2][2]:
        eta = mp.sqrt(1 + t) / 2
        return [eta, (R[2][1] - R[1][2]) / (4 * eta), (R[0][2] - R[2][0]) / (4 * eta),
                (R[1][0] - R[0][1]) / (4 * eta)]
    if R[0][0] >= R[1][1] and R[0][0] >= R[2][2]:
        v = mp.sqrt(1 + R[0][0] - R[1][1] - R[2][2]) / 2
        return [(R[2][1] - R[1][2]) / (4 * v), v, (R[0][1] + R[1][0]) / (4 * v),
                (R[0][2] + R[2][0]) / (4 * v)]
    if R[1][1] >= R[2][2]:
        v = mp.sqrt(1 - R[0][0] + R[1][1] - R[2][2]) / 2
        return [(R[0][2] - R[2][0]) / (4 * v), (R[0][1] + R[1][0]) / (4 * v), v,
                (R[1][2] + R[2][1]) / (4 * v)]
    v = mp.sqrt(1 - R[0][0] - R[1][1] + R[2][2]) / 2
    return [(R[1][0] - R[0][1]) / (4 * v), (R[0][2] + R[2][0]) / (4 * v),
            (R[1][2] + R[2][1]) / (4 * v), v]


def zyz(M: list[list]) -> list:
    return [mp.atan2(M[1][2], M[0][2]), mp.atan2(mp.sqrt(M[0][2] ** 2 + M[1][2] ** 2), M[2][2]),
            mp.atan2(M[2][1], -M[2][0])]


def wrapped(d) -> object:
    """atan2(sin d, cos d), refused near the +-pi where the wrap jumps."""
    v = mp.atan2(mp.sin(d), mp.cos(d))
    if mp.pi - abs(v) < WRAP_MARGIN:
        raise NoReference("a ZYZ angle error at the +-pi of its wrap")
    return v


@register("ik_clik")
def ik_clik(f: TemplateFunction, call: Caller, x: dict) -> list:
    """One Euler step of CLIK, as templates/<lang>/ik_clik.jinja and the contract of
    :func:`derive.codegen.providers.ik.clik_function`."""
    ctx = f.context
    tol, tol3, rows = ctx["tol"], ctx["tol3"], ctx["rows"]
    q, qd = x["q"], x["qd"]
    n = len(q)
    scheme, orientation = int(x["scheme"][0]), int(x["orientation"][0])
    e = zeros(6)

    def stay(name: str) -> list:
        return [list(q), zeros(n), e, code(name)]
    if scheme not in (0, 1, 2) or orientation not in (0, 1, 2):
        return stay("BAD_ARGUMENT")
    pose_d = x["pose_d"]
    nq = mp.sqrt(mp.fsum(v * v for v in pose_d[3:7]))
    if not nq > 0:
        return stay("BAD_ARGUMENT")
    Qd = [v / nq for v in pose_d[3:7]]
    eta_d, ex, ey, ez = Qd
    eps_d = Qd[1:]
    Rd = [[1 - 2 * (ey * ey + ez * ez), 2 * (ex * ey - eta_d * ez), 2 * (ex * ez + eta_d * ey)],
          [2 * (ex * ey + eta_d * ez), 1 - 2 * (ex * ex + ez * ez), 2 * (ey * ez - eta_d * ex)],
          [2 * (ex * ez - eta_d * ey), 2 * (ey * ez + eta_d * ex), 1 - 2 * (ex * ex + ey * ey)]]
    T = rows_of(call(ctx["fk"], x)[0], 4)
    R = [row[:3] for row in T[:3]]
    J = rows_of(call(ctx["jacobian"], x)[0], n)
    Jt = [J[r] for r in rows]
    W = matvec(J, qd)
    for i in range(3):
        e[i] = pose_d[i] - T[i][3]
    K, KD, v_d, a_d = x["K"], x["KD"], x["v_d"], x["a_d"]
    target = zeros(6)
    for i in range(3):
        if scheme == 0:
            target[i] = v_d[i] + K[i] * e[i]
        elif scheme == 1:
            target[i] = K[i] * e[i]
        else:
            target[i] = a_d[i] + KD[i] * (v_d[i] - W[i]) + K[i] * e[i]
    if orientation == 0:
        c = [cross([R[r][k] for r in range(3)], [Rd[r][k] for r in range(3)])
             for k in range(3)]
        e[3:] = [(c[0][i] + c[1][i] + c[2][i]) / 2 for i in range(3)]
        tr = mp.fsum(a * b for ra, rb in zip(R, Rd) for a, b in zip(ra, rb))
        RRd = matmul(R, transpose(Rd))
        L = [[(tr * (i == j) - RRd[i][j]) / 2 for j in range(3)] for i in range(3)]
        if scheme == 0:
            rhs = [a + K[3 + i] * e[3 + i] for i, a in enumerate(matvec(transpose(L), v_d[3:]))]
            w = least_norm(L, rhs, tol3)
            if w is None:
                return stay("SINGULAR")
            target[3:] = w
    elif orientation == 1:
        Q = quaternion(R)
        dot = mp.fsum(a * b for a, b in zip(Q, Qd))
        if abs(dot) < TIE:
            raise NoReference("Q . Q_d near 0: the quaternion's sign is a tie")
        if dot < 0:
            Q = [-v for v in Q]
        c = cross(eps_d, Q[1:])
        e[3:] = [Q[0] * eps_d[i] - eta_d * Q[1 + i] - c[i] for i in range(3)]
        if scheme == 0:
            target[3:] = [v_d[3 + i] + K[3 + i] * e[3 + i] for i in range(3)]
    else:
        phi = zyz(R)
        sb = mp.sin(phi[1])
        if sb < ZYZ_MARGIN:
            # at sin(beta) = 0 (every planar arm) the first and last angles are undefined:
            # a target's signed zeros in atan2 pick them, and e_O with them
            raise NoReference("ZYZ angles undefined at sin(beta) = 0")
        phi_d = zyz(Rd)
        if mp.sin(phi_d[1]) < ZYZ_MARGIN:
            raise NoReference("desired ZYZ angles undefined at sin(beta_d) = 0")
        e[3:] = [wrapped(a - b) for a, b in zip(phi_d, phi)]
        if decide(sb, tol3, "sin(beta)"):
            return stay("SINGULAR")
        sa, ca, cb = mp.sin(phi[0]), mp.cos(phi[0]), mp.cos(phi[1])
        Tphi = [[0, -sa, ca * sb], [0, ca, sa * sb], [1, 0, cb]]
        Ke = [K[3 + i] * e[3 + i] for i in range(3)]
        if scheme == 0:
            target[3:] = matvec(Tphi, [v_d[3 + i] + Ke[i] for i in range(3)])
        elif scheme == 1:
            b = least_norm(transpose(Tphi), Ke, tol3)
            if b is None:
                return stay("SINGULAR")
            target[3:] = b
        else:
            phid = least_norm(Tphi, W[3:], tol3)
            if phid is None:
                return stay("SINGULAR")
            Tdot = [[0, -ca * phid[0], -sa * phid[0] * sb + ca * cb * phid[1]],
                    [0, -sa * phid[0], ca * phid[0] * sb + sa * cb * phid[1]],
                    [0, 0, -sb * phid[1]]]
            inner = [a_d[3 + i] + KD[3 + i] * (v_d[3 + i] - phid[i]) + Ke[i] for i in range(3)]
            target[3:] = [a + b for a, b in zip(matvec(Tphi, inner), matvec(Tdot, phid))]
    if orientation != 2:
        for i in range(3, 6):
            if scheme == 1:
                target[i] = K[i] * e[i]
            elif scheme == 2:
                target[i] = a_d[i] + KD[i] * (v_d[i] - W[i]) + K[i] * e[i]
    if scheme == 1:
        qdot = matvec(transpose(Jt), [target[r] for r in rows])
    else:
        Jdqd = call(ctx["jacobian_dot_qdot"], x)[0] if scheme == 2 else zeros(6)
        y = [target[r] - Jdqd[r] for r in rows]
        if len(rows) < n:
            y = [a - b for a, b in zip(y, matvec(Jt, x["qdot_a"]))]
        qdot = least_norm(Jt, y, tol)
        if qdot is None:
            return stay("SINGULAR")
        if len(rows) < n:
            qdot = [a + b for a, b in zip(qdot, x["qdot_a"])]
    dt = x["dt"][0]
    if scheme == 2:
        return [[a + b * dt for a, b in zip(q, qd)], [a + b * dt for a, b in zip(qd, qdot)], e,
                code("OK")]
    return [[a + b * dt for a, b in zip(q, qdot)], qdot, e, code("OK")]


# -- closed chains ----------------------------------------------------------------------------
def _square(call: Caller, name: str, x: dict, cols: int) -> list[list]:
    return rows_of(call(name, x)[0], cols)


def kstar_qr(kstar: list[list]) -> QR:
    """The pivoted QR of K*^T that decides the rank of K* and solves with it
    (templates/c/closed_qr.jinja): ``.solve(b)`` is K*^-1 b."""
    return QR.of(transpose(kstar))


@register("closed_kstar_rcond")
def closed_kstar_rcond(f: TemplateFunction, call: Caller, x: dict) -> list:
    """1 / (|K*|_1 |K*^-1|_1), 0 when K* fails the rank test of the pivoted QR of K*^T."""
    m = len(x["phi"])
    A = _square(call, f.context["kstar"], x, m)
    F = kstar_qr(A)
    if F.singular(_rank_tol(f, x)):
        return [[mp.mpf(0)]]
    inverse = transpose([F.solve([mp.mpf(int(i == c)) for i in range(m)]) for c in range(m)])

    def norm1(M):
        return max(mp.fsum(abs(M[i][j]) for i in range(m)) for j in range(m))
    return [[1 / (norm1(A) * norm1(inverse))]]


@register("closed_jacobian_eq")
def closed_jacobian_eq(f: TemplateFunction, call: Caller, x: dict) -> list:
    """J - J* K*^-1 K and OK; zeros and SINGULAR where K* fails the rank test (the caller's
    tol in jacobian_eq_tol)."""
    ctx = f.context
    n, m = len(x["theta"]), len(x["phi"])
    F = kstar_qr(_square(call, ctx["kstar"], x, m))
    if F.singular(_rank_tol(f, x)):
        return [zeros(6 * n), code("SINGULAR")]
    X = transpose([F.solve(col) for col in transpose(_square(call, ctx["K"], x, n))])
    J = _square(call, ctx["jacobian"], x, n)
    JpX = matmul(_square(call, ctx["jacobian_passive"], x, m), X)
    return [[a - b for ra, rb in zip(J, JpX) for a, b in zip(ra, rb)], code("OK")]


def _far(value, threshold: float, what: str) -> None:
    """A Newton norm or step compared with its stopping threshold must be clear of it: the
    target's iterates differ from these by rounding."""
    if threshold / 4 < value < 4 * threshold:
        raise NoReference(f"{what} {mpmath.nstr(value, 3)} near its threshold {threshold:g}")


def newton(ctx: dict, eta: Callable[[list], list], kstar: Callable[[list], list[list]],
           guess: list, rank_tol: dict[str, float] | None = None) -> tuple[list, str]:
    """(phi, status) of templates/<lang>/closed_solve_passive.jinja from ``guess``: Newton
    steps by the pivoted QR of K*^T (its rank test with ``rank_tol``, default ``ctx["tol"]``),
    halved until max |eta| decreases (up to 30 times); OK when max |eta| <= newton_tol
    or a full step is below step_tol (1 + max |phi|), then phi is polished to working
    precision (the target's last iterate is within tol |K*^-1| of it); NOT_CONVERGED after
    max_iter iterations or at a later iterate whose K* fails the rank test, SINGULAR when the
    guess's K* fails it, with phi the guess.

    The path is followed step by step, and every comparison on it must be clear of its
    threshold. A run that does not converge is a reference only when max |eta| stays above
    1e6 tol all along (the mechanism does not assemble near the guess: Newton stalls at a
    local minimum of max |eta|, where a target's rounding moves the iterates about but cannot
    bring the norm down by six orders)."""
    tol = ctx["newton_tol"]
    rank_tol = ctx["tol"] if rank_tol is None else rank_tol

    def norm(phi):
        return max(abs(v) for v in eta(phi))
    phi = list(guess)
    r = norm(phi)
    lowest, tie = r, False
    for it in range(ctx["max_iter"] + 1):
        _far(r, tol, "max |eta|")
        if r <= tol:
            if tie:
                raise NoReference("a line-search comparison on the Newton path ties")
            return polish(eta, kstar, phi), "OK"
        if it == ctx["max_iter"]:
            break
        F = kstar_qr(kstar(phi))
        if F.singular(rank_tol):
            if not it:
                return list(guess), "SINGULAR"
            break
        step = F.solve([-v for v in eta(phi)])
        big_step, big_phi = max(abs(s) for s in step), max(abs(p) for p in phi)
        _far(big_step, ctx["step_tol"] * (1 + big_phi), "Newton step")
        if big_step <= ctx["step_tol"] * (1 + big_phi):
            if tie:
                raise NoReference("a line-search comparison on the Newton path ties")
            return polish(eta, kstar, [p + s for p, s in zip(phi, step)]), "OK"
        t = mp.mpf(1)
        for _ in range(31):
            trial = [p + t * s for p, s in zip(phi, step)]
            rt = norm(trial)
            # the target's norms carry rounding of about 1e-16 absolute
            tie = tie or abs(rt - r) <= max(TIE * r, mp.mpf(1e-13))
            if rt < r or t < 1e-9:
                break
            t /= 2
        phi, r = trial, rt
        lowest = min(lowest, r)
    if lowest < 1e6 * tol:
        raise NoReference("Newton does not converge but comes near a root")
    return list(guess), "NOT_CONVERGED"


def polish(eta, kstar, phi: list) -> list:
    """Newton from an iterate within tol of a root, to working precision."""
    floor = mp.mpf(10) ** (-(mp.dps - 5))
    for _ in range(20):
        step = kstar_qr(kstar(phi)).solve([-v for v in eta(phi)])
        phi = [p + s for p, s in zip(phi, step)]
        if max(abs(s) for s in step) <= floor * (1 + max(abs(p) for p in phi)):
            return phi
    raise NoReference("Newton polish does not converge")


@register("closed_solve_passive")
def closed_solve_passive(f: TemplateFunction, call: Caller, x: dict) -> list:
    """Newton's (phi, status) from the guess x["phi"] (:func:`newton`); the caller's rank
    tol in solve_passive_tol."""
    ctx = f.context
    m = len(x["phi"])

    def eta(phi):
        return call(ctx["constraints"], {**x, "phi": phi})[0]

    def kstar(phi):
        return _square(call, ctx["kstar"], {**x, "phi": phi}, m)
    phi, name = newton(ctx, eta, kstar, x["phi"], _rank_tol(f, x))
    return [phi, code(name)]
