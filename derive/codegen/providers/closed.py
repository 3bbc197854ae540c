"""Code-generation provider for closed chains (see :mod:`derive.codegen.build`).

Expression functions (straight-line code from the symbolic model): ``constraints`` (eta),
``K``, ``Kstar``, ``jacobian`` (J), ``jacobian_passive`` (J*), ``output_point`` and, where the
output body is defined, ``output_rotation``. Template functions (``templates/<lang>/closed_*``):

* ``jacobian_eq``: J_eq = J - J* K*^-1 K by the pivoted QR of K*^T (no inverse); status 0,
  SINGULAR (1) when K* fails the rank test, NONFINITE (3);
* ``kstar_rcond``: the reciprocal 1-norm condition number of K*, 0 when singular;
* ``solve_passive``: the direct kinematics, Newton from the guess in phi with step halving;
  status 0 (max |eta| <= 1e-12, float 1e-6, or a full step below working precision),
  SINGULAR (1, K* singular at the guess), NOT_CONVERGED (2, after 50 iterations or at a
  later iterate with a singular K*), NONFINITE (3);
* ``jacobian_eq_tol``, ``solve_passive_tol``: the same with the caller's rank tolerance
  (last input), BAD_ARGUMENT (4) for tol < 0.

The rank test is the serial one (:mod:`derive.codegen.status`): Householder QR with column
pivoting of A = K*^T (the templates' ``qr()``), K* singular when some |R_kk| <= tol |R_00|,
tol = 8 M eps of the build's scalar by default, and every solve with K* uses that
factorization. It replaced an LU pivot test (pivot <= 1e-12 of the largest |K*| entry),
which is not a test of sigma_min against sigma_max: K* = [[t, 1], [0, t]] at t = 1e-8 has
pivots 1e-8 and sigma_min / sigma_max = 1e-16 (tests/test_closed_rank.py).

Test inputs are drawn near the spec's ``home`` configuration (:func:`home`, polished in
mpmath), so phi is a guess in home's assembly mode; the self-test's expected values are
computed by :mod:`derive.codegen.template_references`. :func:`oracles` and :func:`checks` are what ``derive verify`` adds for closed
chains: finite differences of eta and of the output, J_eq from numpy and from the adjugate,
Newton from numpy, and checks along the constraint manifold.
"""
from __future__ import annotations

import dataclasses

import mpmath
import numpy as np
import sympy as sp

from derive.analysis.singularities.closed import gain_condition
from derive.codegen.checks import Caller, Inputs, Oracle, Score
from derive.codegen.status import CODES, rank_tolerance
from derive.codegen.template_references import DPS, MARGIN, QR, polish, transpose
from derive.codegen.unit import Array, ExprFunction, SpecialCase, TemplateFunction
from derive.kinematics import closed_solve as solve
from derive.kinematics.closed import ClosedChainModel
from derive.kinematics.numeric import Program

KINDS = ("closed_chain",)

THETA_SPREAD = 0.05        # rad, or relative for lengths: test inputs around home
PHI_SPREAD = 0.02          # the passive guess around home's passive values
TOL_FLOAT = 1e-6
STEP_TOL = 8 * 2.0 ** -52      # a full Newton step below this (1 + max |phi|): converged
STEP_TOL_FLOAT = 8 * 2.0 ** -23
FD_STEP = 1e-6
# the tol input of the *_tol twins in verify's and the self-test's draws (near home, where
# K* is far from singular), as the serial twins (derive.codegen.providers.ik.TOL_SAMPLE)
TOL_SAMPLE = (1e-6, 1e-5)


def _ranges(values: np.ndarray, variables, spread: float) -> tuple[tuple[float, float], ...]:
    out = []
    for x, v in zip(values, variables):
        d = spread if v.type == "revolute" else spread * max(abs(float(x)), 0.1)
        out.append((float(x) - d, float(x) + d))
    return tuple(out)


def _names(variables) -> str:
    return ", ".join(f"{v.name} ({'rad' if v.type == 'revolute' else 'm'})" for v in variables)


def home(model: ClosedChainModel) -> tuple[list[float], list[float]]:
    """(theta, phi) of :func:`~derive.kinematics.closed_solve.home_configuration`, with phi
    polished by Newton in mpmath and rounded once: self-test inputs are drawn around it, so
    it must not carry the last bits of numpy's solve (BLAS and SIMD kernels differ by CPU)."""
    theta0, phi0 = solve.home_configuration(model)
    values = model.parameter_values()
    args = [*model.theta, *model.phi]
    m = model.m
    eta = Program([sp.sympify(e).xreplace(values) for e in model.eta], args)
    kstar = Program([sp.sympify(e).xreplace(values) for e in model.Kstar], args)
    theta = [float(x) for x in theta0]
    with mpmath.workdps(DPS):
        th = [mpmath.mpf(x) for x in theta]

        def rows(p):
            flat = kstar.run([*th, *p], precision="mpmath")
            return [flat[r * m:(r + 1) * m] for r in range(m)]
        phi = polish(lambda p: eta.run([*th, *p], precision="mpmath"), rows,
                     [mpmath.mpf(float(x)) for x in phi0])
        return theta, [float(x) for x in phi]


def arrays(model: ClosedChainModel) -> tuple[Array, Array]:
    theta0, phi0 = home(model)
    spec = model.spec
    theta = Array("theta", (model.n,), f"actuated variables {_names(spec.actuated)}",
                  tuple(model.theta), extent="N",
                  sample=_ranges(theta0, spec.actuated, THETA_SPREAD))
    phi = Array("phi", (model.m,), f"passive variables {_names(spec.passive)}",
                tuple(model.phi), extent="M", sample=_ranges(phi0, spec.passive, PHI_SPREAD))
    return theta, phi


def output_rotation(model: ClosedChainModel) -> sp.Matrix | None:
    """Orientation of the output body in the base frame, columns its axes."""
    body = model.spec.output.body
    if body is None:
        return None
    if not isinstance(body, tuple):
        return model.orientation(body)
    p1, p2, p3 = (sp.Matrix(model.points[p]) for p in body)
    u, v = p2 - p1, p3 - p1
    n = u.cross(v)
    x = u / sp.sqrt(u.dot(u))
    z = n / sp.sqrt(n.dot(n))
    return x.row_join(z.cross(x)).row_join(z)


def functions(model: ClosedChainModel) -> list[ExprFunction | TemplateFunction]:
    n, m = model.n, model.m
    theta, phi = arrays(model)
    ins = (theta, phi)
    rows = ", ".join(model.eta_labels)
    out: list[ExprFunction | TemplateFunction] = [
        ExprFunction("constraints", f"Loop-closure equations eta(theta, phi) ({m}), zero on the "
                     f"constraint manifold; rows: {rows}.", ins,
                     ((Array("eta", (m,), "eta(theta, phi)", extent="M"), model.eta),)),
        ExprFunction("K", f"K = d eta / d theta ({m}x{n}, row-major).", ins,
                     ((Array("K", (m, n), "row-major MxN", extent="M*N"), model.K),)),
        ExprFunction("Kstar", f"K* = d eta / d phi ({m}x{m}, row-major); singular at a gain "
                     "singularity.", ins,
                     ((Array("Kstar", (m, m), "row-major MxM", extent="M*M"), model.Kstar),)),
        ExprFunction("jacobian", "J (6xN, row-major): output twist [v; w] per actuated rate "
                     f"with the passive rates held, base frame; v of point "
                     f"{model.spec.output.point}; {model.angular_note}.", ins,
                     ((Array("J", (6, n), "row-major 6xN, twist [v; w]", extent="6*N"),
                       model.J),)),
        ExprFunction("jacobian_passive", "J* (6xM, row-major): output twist [v; w] per passive "
                     "rate with the actuated rates held, base frame.", ins,
                     ((Array("Jp", (6, m), "row-major 6xM, twist [v; w]", extent="6*M"),
                       model.Jstar),)),
        ExprFunction("output_point", f"Position of the output point {model.spec.output.point} "
                     "in the base frame (m).", ins,
                     ((Array("point", (3,), "x, y, z"), sp.Matrix(model.output_position)),)),
    ]
    R = output_rotation(model)
    needs = ("K", "Kstar", "jacobian", "jacobian_passive")
    if R is not None:
        out.append(ExprFunction("output_rotation", "Orientation of the output body in the base "
                                "frame (3x3, row-major, columns its axes).", ins,
                                ((Array("R", (3, 3), "row-major 3x3 rotation"), R),)))
    tol = {s: rank_tolerance(s, m, m) for s in ("double", "float")}
    test = (f"rank test: pivoted QR of K*^T, K* singular when some |R_kk| <= tol |R_00| "
            f"(sigma_min <= tol sigma_max; tol = {tol['double']:.3g}, float builds "
            f"{tol['float']:.3g})")
    context = {"K": "K", "kstar": "Kstar", "jacobian": "jacobian",
               "jacobian_passive": "jacobian_passive", "constraints": "constraints",
               "tol": tol, "user_tol": False, "rank": "kstar", "singular": solve.SINGULAR,
               "no_convergence": solve.NO_CONVERGENCE, "newton_tol": solve.TOLERANCE,
               "newton_tol_float": TOL_FLOAT, "max_iter": solve.MAX_ITERATIONS,
               "step_tol": STEP_TOL, "step_tol_float": STEP_TOL_FLOAT}
    jeq = TemplateFunction(
        "jacobian_eq", "Equivalent Jacobian J_eq = J - J* K*^-1 K (6xN, row-major): output "
        "twist [v; w] per actuated rate on the constraint manifold, base frame. K*^-1 K by "
        "the pivoted QR of K*^T (no inverse). Returns 0, SINGULAR when K* is rank-deficient, "
        "NONFINITE for a non-finite input or result, with Jeq = 0 on either; Python returns "
        f"(Jeq, status); {test}.",
        "closed_jacobian_eq", inputs=ins,
        outputs=(Array("Jeq", (6, n), "row-major 6xN, twist [v; w]", extent="6*N"),
                 _status("SINGULAR NONFINITE")),
        context=context, requires=needs, returns="int")
    newton = TemplateFunction(
        "solve_passive", "Direct kinematics: the passive variables with eta(theta, phi) = 0, "
        "by Newton from the guess in phi (C overwrites phi with the solution; Python returns "
        "(phi, status)). Each step solves "
        f"K* dphi = -eta by the pivoted QR of K*^T and is halved until max |eta| decreases. "
        f"Returns 0 when max |eta| <= {solve.TOLERANCE:g} (float builds {TOL_FLOAT:g}) or a "
        f"full step is below working precision (8 eps (1 + max |phi|)), NOT_CONVERGED after "
        f"{solve.MAX_ITERATIONS} iterations without that or at an iterate whose K* is "
        "rank-deficient, SINGULAR when K* is rank-deficient at the guess, NONFINITE for a "
        f"non-finite input or solution; on failure phi keeps the guess; {test}.",
        "closed_solve_passive", inputs=ins,
        outputs=(Array("phi", (m,), "the solution", extent="M"),
                 _status("SINGULAR NOT_CONVERGED NONFINITE")),
        context=context, requires=("constraints", "Kstar"), returns="int", inout=("phi",))
    out += [
        TemplateFunction(
            "kstar_rcond", "Reciprocal condition number of K* in the 1-norm, "
            "1 / (|K*|_1 |K*^-1|_1), from the pivoted QR of K*^T and M solves; 0 when K* "
            f"is rank-deficient ({test}). Small values warn of a gain singularity.",
            "closed_kstar_rcond",
            inputs=ins, outputs=(Array("rcond", (1,), "reciprocal condition number"),),
            context=context, requires=("Kstar",), returns="scalar"),
        jeq, _with_tol(jeq, tol, "SINGULAR NONFINITE"), newton,
        _with_tol(newton, tol, "SINGULAR NOT_CONVERGED NONFINITE"),
    ]
    return out


def _status(codes: str) -> Array:
    names = ", ".join(f"{v} {name}" for name, v, _ in CODES if v == 0 or name in codes)
    return Array("status", (1,), f"status ({names}; derive.codegen.status)")


def _with_tol(f: TemplateFunction, default: dict[str, float], codes: str
              ) -> TemplateFunction:
    """``f``'s twin ``<f.name>_tol``: the caller's rank tolerance for K* (last input) in
    place of the default, BAD_ARGUMENT for tol < 0; the same algorithm otherwise."""
    doc = (f.doc.split("; rank test")[0] + f". As {f.name} with the caller's rank "
           f"tolerance: SINGULAR when some |R_kk| <= tol |R_00| of the pivoted QR of K*^T "
           f"({f.name} uses tol = {default['double']:.3g}, float {default['float']:.3g}); "
           "BAD_ARGUMENT for tol < 0.")
    *outs, _ = f.outputs
    tol = Array("tol", (1,), "relative rank tolerance (>= 0): K* is rank-deficient when some "
                "|R_kk| <= tol |R_00| of the pivoted QR of K*^T", by_value="scalar",
                sample=(TOL_SAMPLE,))
    return dataclasses.replace(
        f, name=f.name + "_tol", doc=doc, inputs=(*f.inputs, tol),
        outputs=(*outs, _status(codes + " BAD_ARGUMENT")),
        context={**f.context, "user_tol": True})


def notes(model: ClosedChainModel) -> list[str]:
    spec = model.spec
    return [
        f"closed chain: n = {model.n} actuated theta ({', '.join(v.name for v in spec.actuated)})"
        f", m = {model.m} passive phi ({', '.join(v.name for v in spec.passive)}); "
        f"loop closure eta(theta, phi) = 0 ({', '.join(model.eta_labels)})",
        "twist order [v; w]: rows 0-2 velocity of the output point "
        f"{spec.output.point}, rows 3-5 angular velocity; {model.angular_note}",
        "J_eq = J - J* K*^-1 K holds on the constraint manifold (solve_passive puts phi there)",
        "layout: matrices are row-major, entry (r, c) of an R x C matrix at [r*C + c]",
        "units: metres and radians",
    ]


def sizes(model: ClosedChainModel) -> dict[str, int]:
    return {"N": model.n, "M": model.m}


# -- verification ---------------------------------------------------------------------------
def _fd(call: Caller, name: str, inputs: Inputs, wrt: str, h: float = FD_STEP
        ) -> np.ndarray:
    """Columns d out / d inputs[wrt] of the compiled ``name`` (first output), central."""
    x0 = inputs[wrt]
    cols = []
    for k in range(len(x0)):
        step = h * max(1.0, abs(x0[k]))
        plus, minus = dict(inputs), dict(inputs)
        plus[wrt] = x0.copy()
        minus[wrt] = x0.copy()
        plus[wrt][k] += step
        minus[wrt][k] -= step
        cols.append((call(name, plus)[0] - call(name, minus)[0]) / (2 * step))
    return np.array(cols).T


def _angular_fd(call: Caller, inputs: Inputs, wrt: str) -> np.ndarray:
    R = call("output_rotation", inputs)[0].reshape(3, 3)
    cols = []
    x0 = inputs[wrt]
    for k in range(len(x0)):
        step = FD_STEP * max(1.0, abs(x0[k]))
        plus, minus = dict(inputs), dict(inputs)
        plus[wrt] = x0.copy()
        minus[wrt] = x0.copy()
        plus[wrt][k] += step
        minus[wrt][k] -= step
        dR = (call("output_rotation", plus)[0] - call("output_rotation", minus)[0]).reshape(3, 3)
        W = dR / (2 * step) @ R.T
        cols.append([(W[2, 1] - W[1, 2]) / 2, (W[0, 2] - W[2, 0]) / 2, (W[1, 0] - W[0, 1]) / 2])
    return np.array(cols).T


def oracles(model: ClosedChainModel, python: dict) -> list[Oracle]:
    body = model.spec.output.body is not None

    def K_fd(x, call):
        return [_fd(call, "constraints", x, "theta").ravel()]

    def Kstar_fd(x, call):
        return [_fd(call, "constraints", x, "phi").ravel()]

    def twist_fd(wrt):
        def ref(x, call):
            lin = _fd(call, "output_point", x, wrt)
            ang = _angular_fd(call, x, wrt) if body else np.zeros_like(lin)
            return [np.vstack([lin, ang]).ravel()]
        return ref

    def numpy_jeq(x, call):
        K = model.numeric("K", x["theta"], x["phi"])
        Ks = model.numeric("Kstar", x["theta"], x["phi"])
        J = model.numeric("J", x["theta"], x["phi"])
        Jp = model.numeric("Jstar", x["theta"], x["phi"])
        return [(J - Jp @ np.linalg.solve(Ks, K)).ravel(), np.zeros(1)]

    adjugate = None
    if model.Jeq_symbolic is not None:
        N, d = model.Jeq_symbolic
        adjugate = sp.lambdify(list(model.variables),
                               [e.xreplace(model.parameter_values()) for e in N / d], "numpy")

    def adjugate_jeq(x, call):
        vals = adjugate(*x["theta"], *x["phi"])
        return [np.array([np.broadcast_to(v, ()) for v in vals], dtype=float), np.zeros(1)]

    def numpy_newton(x, call):
        sol = solve.solve_passive(model, x["theta"], x["phi"])
        if sol.status != solve.OK:
            return None
        return [sol.phi, np.zeros(1)]

    def numpy_rcond(x, call):
        return [np.array([solve.kstar_rcond(model, x["theta"], x["phi"])])]

    out = [
        Oracle("K", "central differences of the compiled constraints", K_fd, 1e-7, 1e-7),
        Oracle("Kstar", "central differences of the compiled constraints", Kstar_fd, 1e-7,
               1e-7),
        Oracle("jacobian", "central differences of the compiled output point"
               + (" and rotation" if body else ""), twist_fd("theta"), 1e-7, 1e-7),
        Oracle("jacobian_passive", "central differences of the compiled output point"
               + (" and rotation" if body else ""), twist_fd("phi"), 1e-7, 1e-7),
        Oracle("jacobian_eq", "numpy J - J* solve(K*, K) from the symbolic model", numpy_jeq,
               1e-10, 1e-10),
        Oracle("solve_passive", "numpy Newton (LAPACK solves) from the same guess",
               numpy_newton, 1e-10, 1e-10),
        Oracle("kstar_rcond", "1 / numpy.linalg.cond(K*, 1)", numpy_rcond, 1e-9, 1e-9),
    ]
    if adjugate is not None:
        out.append(Oracle("jacobian_eq", "adjugate over det K*, symbolic", adjugate_jeq, 1e-9,
                          1e-9))
    return out


def checks(model: ClosedChainModel, call: Caller, python: dict, rng: np.random.Generator,
           configs: int) -> list[Score]:
    """Checks on the constraint manifold: the compiled solve_passive puts phi there, then
    * max |eta| at the solution;
    * the output moves along the manifold's tangent (theta' = e_k, phi' = -K*^-1 K e_k, from
      the compiled K and K*) as the compiled J_eq says, and eta stays zero to second order;
    * J_eq against central differences along a path that re-solves phi at every step."""
    theta_a, phi_a = arrays(model)
    body = model.spec.output.body is not None
    scores = {key: Score("jacobian_eq", label, atol, rtol) for key, label, atol, rtol in (
        ("eta", "solve_passive: max |eta| at the solution (compiled constraints)", 1e-11, 0),
        ("drift", "compiled constraints along the tangent, / h^2 (h = 1e-5)", 50.0, 0),
        ("tangent", "central differences of the compiled output along the manifold tangent",
         1e-7, 1e-7),
        ("path", "central differences along a path re-solving phi (compiled solve_passive)",
         1e-6, 1e-6))}
    scores["eta"].function = "solve_passive"
    done = 0
    for _ in range(20 * configs):
        if done == configs:
            break
        x = {"theta": np.array([rng.uniform(lo, hi) for lo, hi in theta_a.sample]),
             "phi": np.array([rng.uniform(lo, hi) for lo, hi in phi_a.sample])}
        phi, status = call("solve_passive", x)
        if status[0] != 0:
            continue
        q = {"theta": x["theta"], "phi": phi}
        if call("kstar_rcond", q)[0][0] < 1e-4:
            continue
        done += 1
        scores["eta"].add([call("constraints", q)[0]], [np.zeros(model.m)])
        Jeq, st = call("jacobian_eq", q)
        Jeq = Jeq.reshape(6, model.n)
        K = call("K", q)[0].reshape(model.m, model.n)
        Ks = call("Kstar", q)[0].reshape(model.m, model.m)
        rates = -np.linalg.solve(Ks, K)
        h = 1e-5
        tangent_cols, path_cols, drift = [], [], []
        for k in range(model.n):
            dt = np.zeros(model.n)
            dt[k] = 1.0
            dp = rates @ dt
            plus = {"theta": q["theta"] + h * dt, "phi": phi + h * dp}
            minus = {"theta": q["theta"] - h * dt, "phi": phi - h * dp}
            drift.append(max(np.abs(call("constraints", plus)[0]).max(),
                             np.abs(call("constraints", minus)[0]).max()) / h ** 2)
            tangent_cols.append(_twist(call, plus, minus, 2 * h, body))
            resolved = []
            for state in (plus, minus):
                p_new, s = call("solve_passive", {"theta": state["theta"], "phi": phi})
                resolved.append({"theta": state["theta"], "phi": p_new})
            path_cols.append(_twist(call, resolved[0], resolved[1], 2 * h, body))
        scores["drift"].add([np.array(drift)], [np.zeros(model.n)])
        scores["tangent"].add([Jeq], [np.array(tangent_cols).T])
        scores["path"].add([Jeq], [np.array(path_cols).T])
    return list(scores.values())


def _twist(call: Caller, plus: Inputs, minus: Inputs, span: float, body: bool) -> np.ndarray:
    v = (call("output_point", plus)[0] - call("output_point", minus)[0]) / span
    w = np.zeros(3)
    if body:
        Rp = call("output_rotation", plus)[0].reshape(3, 3)
        Rm = call("output_rotation", minus)[0].reshape(3, 3)
        R = (Rp + Rm) / 2
        W = (Rp - Rm) / span @ R.T
        w = np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2
    return np.concatenate([v, w])


__all__ = ["KINDS", "functions", "notes", "sizes", "oracles", "checks"]


def cases(model: ClosedChainModel) -> list[SpecialCase]:
    """Self-test cases: one that must converge (theta at home, the phi guess 0.01 from home's
    solution, both rounded to 6 decimals, so the target build proves a converged solve and
    J_eq with status 0; random draws near home may leave the workspace), and one exact gain
    singularity per factor of det K* that `derive singularities` prints
    (:func:`singular_cases`), where every function deciding the rank of K* must fail."""
    theta0, phi0 = home(model)
    theta = tuple((i, round(float(x), 6)) for i, x in enumerate(theta0))
    phi = tuple((i, round(float(x) + 0.01, 6)) for i, x in enumerate(phi0))
    return [SpecialCase("home, phi guess 0.01 from the solution", {"theta": theta, "phi": phi},
                        converges=("solve_passive", "solve_passive_tol")),
            *singular_cases(model)]


# base points for the gain-singularity search: home moved by these multiples of the spread
SEARCH_SHIFTS = (0.0, 1.0, -1.0, 2.0, -2.0, 4.0, -4.0)


def singular_points(model: ClosedChainModel) -> list[tuple[str, list[float], list[float]]]:
    """(factor text, theta, phi) on each printed gain factor of det K* in the variables:
    every variable but one near home (rounded to 6 decimals), the last one solved for in
    mpmath at 30 digits and rounded once, kept when the pivoted QR of K*^T at the rounded
    point finds a rank ratio MARGIN times below the double build's tolerance (so the emitted
    rank test must fail in every build, and the references can say so). Passive variables
    are solved for first. Factors without a root near home give no point."""
    cond = gain_condition(model)
    if not cond.available:
        return []
    theta0, phi0 = home(model)
    values = model.parameter_values()
    variables = [*model.theta, *model.phi]
    start = [*theta0, *phi0]
    m = model.m
    spreads = [THETA_SPREAD if v.type == "revolute" else THETA_SPREAD * max(abs(x), 0.1)
               for v, x in zip(model.spec.actuated, theta0)]
    spreads += [PHI_SPREAD if v.type == "revolute" else PHI_SPREAD * max(abs(x), 0.1)
                for v, x in zip(model.spec.passive, phi0)]
    kstar = Program([sp.sympify(e).xreplace(values) for e in model.Kstar], variables)
    tol = rank_tolerance("double", m, m)
    out = []
    for number, factor in enumerate(cond.factors, 1):
        expr = sp.sympify(factor.expression).xreplace(values)
        free = [k for k, v in enumerate(variables) if v in expr.free_symbols]
        if not free:
            continue
        f = Program([expr], variables)
        point = None
        for idx in sorted(free, key=lambda k: (k < model.n, k)):
            for shift in SEARCH_SHIFTS:
                base = [round(x + shift * d * (1 if k % 2 else -1), 6)
                        for k, (x, d) in enumerate(zip(start, spreads))]
                with mpmath.workdps(DPS):
                    args = [mpmath.mpf(x) for x in base]

                    def g(v, args=args, idx=idx):
                        args = list(args)
                        args[idx] = v
                        return f.run(args, precision="mpmath")[0]
                    try:
                        root = mpmath.findroot(g, args[idx])
                    except (ValueError, ZeroDivisionError, TypeError):
                        continue
                    if not isinstance(root, mpmath.mpf) or abs(g(root)) > mpmath.mpf(10) ** -25 \
                            or abs(root - args[idx]) > 1:
                        continue
                    base[idx] = float(root)
                    rounded = [mpmath.mpf(x) for x in base]
                    flat = kstar.run(rounded, precision="mpmath")
                    F = QR.of(transpose([list(flat[r * m:(r + 1) * m]) for r in range(m)]))
                    if F.ratio() * MARGIN <= tol:
                        point = base
                        break
            if point is not None:
                break
        if point is not None:
            text = sp.sstr(factor.expression)
            if len(text) > 60:
                text = f"factor {number} of det K* (in {', '.join(factor.variables)})"
            out.append((text, point[:model.n], point[model.n:]))
    return out


def singular_cases(model: ClosedChainModel) -> list[SpecialCase]:
    """:func:`singular_points` as rank-singular self-test cases (every entry of theta and phi
    fixed); the label carries the configuration, which ``make test-hostile`` reads."""
    out = []
    for text, theta, phi in singular_points(model):
        where = (f"theta = ({', '.join(repr(x) for x in theta)}), "
                 f"phi = ({', '.join(repr(x) for x in phi)})")
        out.append(SpecialCase(f"gain singularity {text} = 0 at {where}",
                               {"theta": tuple(enumerate(theta)), "phi": tuple(enumerate(phi))},
                               rank_singular=True))
    return out
