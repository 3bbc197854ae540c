"""Code-generation provider: inverse differential kinematics (seed 004, seed 001).

Per task (:mod:`derive.spec.tasks`) with M rows of the twist and N joints:

* ``rates_inverse`` (M = N) and ``rates_pinv`` (M <= N): the least-norm solution of
  J_t qdot = v_t, qdot = Q [R^-T P^T v_t; 0] from Householder QR with column pivoting of
  J_t^T (A P = Q R); status SINGULAR (qdot = 0) when some |R_kk| <= tol |R_00|, the rank
  test of :mod:`derive.codegen.status` (tol = 8 max(M, N) eps).
* ``rates_dls`` (any M): qdot = J_t^T (J_t J_t^T + lambda^2 I)^-1 v_t, the same QR of the
  stacked [J_t^T; lambda I] (R^T R = J_t J_t^T + lambda^2 I); SINGULAR only when lambda is
  too small for the rank of J_t.
* ``rates_nullspace`` (M <= N): qdot = J_t^+ v_t + (I - J_t^+ J_t) qdot_a, computed as
  qdot_a + J_t^+ (v_t - J_t qdot_a) (one solve).
* ``manipulability_gradient`` (M <= N): d/dq sqrt(det(J_t J_t^T)).
* ``clik_step`` (M <= N): one Euler step of closed-loop inverse kinematics.

Why pivoted QR: it reveals rank (the Cholesky pivots of J_t J_t^T did not: a PUMA elbow
singularity with sigma_min = 2e-17 passed a 1e-13 pivot test), it works on J_t itself, so a
solve costs cond(J_t) and not its square, and it has no iteration count to bound, unlike a
Jacobi SVD; it gives sqrt(det(J_t J_t^T)) = prod |R_kk| for free. About 2 M^2 N flops. Task-independent: ``jacobian_dot`` (J-dot at q, qd, used for the
manipulability gradient through dJ/dq_i = J-dot(q, e_i)) and ``joint_limits_gradient``
(when every joint has ``qlim``).
"""
from __future__ import annotations

import dataclasses

import sympy as sp

from derive.analysis.ik import joint_limits_objective, model_tasks
from derive.codegen.providers.serial_kinematics import q_array, qd_array
from derive.codegen.status import CODES, rank_tolerance
from derive.codegen.unit import Array, ExprFunction, TemplateFunction
from derive.kinematics.serial import SerialModel
from derive.spec.tasks import row_names

KINDS = ("serial",)
# float builds against double (derive verify): a QR solve loses about cond(J_t) * 6e-8 and
# the manipulability gradient, through J-dot, twice that; verify's random configurations
# reach cond(J_t) ~ 1e3
FLOAT_TOLERANCE_LU = (1e-4, 1e-3)
FLOAT_TOLERANCE_CHOL = (1e-3, 1e-1)
SCHEMES = ("inverse", "transpose", "second_order")
ORIENTATIONS = ("angle_axis", "quaternion", "zyz")


def status_array(doc: str) -> Array:
    codes = ", ".join(f"{v} {name}" for name, v, _ in CODES if v == 0 or name in doc)
    return Array("status", (1,), f"status ({codes}; derive.codegen.status)")


def tolerances(rows: int, cols: int) -> dict[str, float]:
    return {s: rank_tolerance(s, rows, cols) for s in ("double", "float")}


# the tol input of the *_tol functions in verify's and the self-test's draws: above the
# rounding of an exact singularity in float (|R_kk|/|R_00| < 3e-7), below the rank ratio of
# any configuration verify compares (cond(J_t) < 1e4)
TOL_SAMPLE = (1e-6, 1e-5)
# the functions that take a user tolerance in a *_tol twin
TOL_KINDS = ("inverse", "pinv", "dls", "nullspace", "manipulability")


def tol_array() -> Array:
    return Array("tol", (1,), "relative rank tolerance (>= 0): J_t is rank-deficient when "
                 "some |R_kk| <= tol |R_00|", by_value="scalar", sample=(TOL_SAMPLE,))


def with_tol(f: TemplateFunction, default: dict[str, float]) -> TemplateFunction:
    """``f``'s twin ``<f.name>_tol`` with the rank tolerance as its last input (before the
    outputs); the same algorithm, ``f``'s tolerance replaced by the caller's, and tol < 0 a
    BAD_ARGUMENT."""
    doc = (f.doc.split(" On the ", 1)[0] + f" As {f.name} with the caller's tolerance: "
           f"SINGULAR when some |R_kk| <= tol |R_00| ({f.name} uses tol = "
           f"{default['double']:.3g}, float {default['float']:.3g}); BAD_ARGUMENT for tol < 0. "
           "On the " + f.doc.split(" On the ", 1)[1].split("; rank test")[0] + ".")
    *outs, st = f.outputs
    return dataclasses.replace(
        f, name=f.name + "_tol", doc=doc, inputs=(*f.inputs, tol_array()),
        outputs=(*outs, status_array("SINGULAR NONFINITE BAD_ARGUMENT")),
        context={**f.context, "user_tol": True})


def twist_array() -> Array:
    return Array("twist", (6,), "desired twist [v; w] in the base frame (m/s, rad/s); rows "
                 "outside the task are ignored")


def functions(model: SerialModel) -> list[ExprFunction | TemplateFunction]:
    n = model.n
    q = q_array(model)
    qdot = Array("qdot", (n,), "joint rates (rad/s, m/s)", extent="N")
    out: list[ExprFunction | TemplateFunction] = [ExprFunction(
        "jacobian_dot", "Time derivative of the base-frame Jacobian at the tool origin, "
        "J-dot (6xN, row-major) at (q, qd); with qd = e_i it is dJ/dq_i.",
        (q, qd_array(model)),
        ((Array("Jd", (6, n), "row-major 6xN, twist [v; w]", extent="6*N"),
          model.jacobian_dot()),))]
    w = joint_limits_objective(model)
    if w is not None:
        grad = sp.Matrix([[sp.diff(w, x)] for x in model.q])
        out.append(ExprFunction(
            "joint_limits_gradient", "Gradient (N) of the distance from the joint limits "
            "(seed 004) w(q) = -1/(2N) sum_i ((q_i - qbar_i)/(q_iM - q_im))^2, qbar the "
            "middle of qlim; secondary task qdot_a = k_a * grad.",
            (q,), ((Array("grad", (n,), "dw/dq", extent="N"), grad),)))
    for k, (name, rows, explicit) in enumerate(model_tasks(model)):
        suffix = "" if k == 0 else f"_{name}"
        m = len(rows)
        where = (f"task rows {row_names(rows)} "
                 + (f"(spec task {name!r})" if explicit else
                    "(default: the rows of J not identically zero)"))
        ctx = {"rows": rows, "M": m, "jacobian": "jacobian", "tol": tolerances(m, n),
               "tol3": tolerances(3, 3), "float_tolerance": FLOAT_TOLERANCE_CHOL,
               "user_tol": False}
        test = (f"rank test: pivoted QR of J_t^T, |R_kk| <= {ctx['tol']['double']:.3g} "
                f"|R_00| (float {ctx['tol']['float']:.3g})")

        def fn(base: str, doc: str, macro: str, inputs, outputs, kind: str, extra=(),
               codes: str = "SINGULAR NONFINITE", **more):
            return TemplateFunction(base + suffix, f"{doc} On the {where}; {test}.", macro,
                                    inputs=inputs, outputs=(*outputs, status_array(codes)),
                                    context={**ctx, "kind": kind, **more},
                                    requires=("jacobian", *extra), returns="int")
        if m == n:
            out.append(fn("rates_inverse", "Joint rates qdot = J_t^-1 v_t (pivoted QR of "
                          "J_t^T). Returns 0, or SINGULAR with qdot = 0 when J_t is "
                          "rank-deficient, NONFINITE for a NaN or infinite input.", "ik_rates",
                          (q, twist_array()), (qdot,), "inverse",
                          float_tolerance=FLOAT_TOLERANCE_LU))
        if m <= n:
            out.append(fn("rates_pinv", "Joint rates qdot = J_t^+ v_t = J_t^T (J_t J_t^T)^-1 "
                          "v_t, the least-norm solution (pivoted QR of J_t^T). Returns 0, "
                          "or SINGULAR with qdot = 0 when J_t is rank-deficient, NONFINITE "
                          "for a NaN or infinite input.",
                          "ik_rates", (q, twist_array()), (qdot,), "pinv"))
        out.append(fn("rates_dls", "Damped least squares qdot = J_t^T (J_t J_t^T + lambda^2 "
                      "I)^-1 v_t, the minimiser of |v_t - J_t qdot|^2 + lambda^2 |qdot|^2 "
                      "(pivoted QR of [J_t^T; lambda I]). lambda > 0 keeps it defined at "
                      "singularities; returns SINGULAR (qdot = 0) when [J_t^T; lambda I] fails "
                      "the rank test (lambda = 0 at a singularity), NONFINITE for a NaN or "
                      "infinite input.", "ik_rates",
                      (q, twist_array(),
                       Array("lambda", (1,), "damping factor (>= 0)", by_value="scalar",
                             sample=((0.05, 0.5),))),
                      (qdot,), "dls", float_tolerance=FLOAT_TOLERANCE_LU))
        if m <= n:
            out.append(fn("rates_nullspace", "Joint rates qdot = J_t^+ v_t + (I - J_t^+ J_t) "
                          "qdot_a: the task rates plus the secondary velocity qdot_a "
                          "projected into the null space of J_t (e.g. qdot_a = k_a * a "
                          "gradient below). Returns 0, SINGULAR or NONFINITE as rates_pinv, "
                          "with qdot = 0.",
                          "ik_rates",
                          (q, twist_array(), Array("qdot_a", (n,), "secondary joint "
                                                   "velocity (rad/s, m/s)", extent="N")),
                          (qdot,), "nullspace"))
            out.append(fn("manipulability_gradient", "Gradient (N) of the manipulability "
                          "measure w(q) = sqrt(det(J_t J_t^T)) (seed 004), from "
                          "dw/dq_i = w tr((J_t J_t^T)^-1 J_t dJ_t/dq_i^T) with dJ/dq_i = "
                          "J-dot(q, e_i), w = prod |R_kk| of the pivoted QR of J_t^T. Returns "
                          "0, or SINGULAR (grad = 0) where J_t is rank-deficient (w is not "
                          "differentiable there), NONFINITE for a NaN or infinite input.",
                          "ik_manipulability", (q,),
                          (Array("grad", (n,), "dw/dq", extent="N"),), "manipulability",
                          extra=("jacobian_dot",), jacobian_dot="jacobian_dot"))
            out.append(clik_function(model, fn))
    # each rank-deciding solve's *_tol twin right after it
    ordered: list[ExprFunction | TemplateFunction] = []
    for f in out:
        ordered.append(f)
        if isinstance(f, TemplateFunction) and f.context.get("kind") in TOL_KINDS:
            ordered.append(with_tol(f, f.context["tol"]))
    return ordered


def clik_function(model: SerialModel, fn) -> TemplateFunction:
    n = model.n
    arr = Array
    inputs = (
        q_array(model),
        arr("qd", (n,), "joint velocities (rad/s, m/s); second_order only", extent="N",
            sample=((-1.0, 1.0),) * n),
        arr("pose_d", (7,), "desired pose: position p_d (m), then unit quaternion (eta, "
            "eps_x, eps_y, eps_z) of R_d (normalised here)"),
        arr("v_d", (6,), "desired velocity: pdot_d (m/s), then w_d (rad/s; zyz: the ZYZ "
            "angle rates phidot_d)"),
        arr("a_d", (6,), "desired acceleration pddot_d, wdot_d (zyz: phiddot_d); "
            "second_order only"),
        arr("K", (6,), "proportional gains, diagonal, per twist row (K_P; K_O)",
            sample=((0.0, 10.0),) * 6),
        arr("KD", (6,), "derivative gains per twist row; second_order only",
            sample=((0.0, 10.0),) * 6),
        arr("qdot_a", (n,), "secondary joint velocity (acceleration for second_order) "
            "projected into the null space of J_t when M < N", extent="N"),
        arr("dt", (1,), "time step (s)", by_value="scalar", sample=((1e-3, 1e-2),)),
        arr("scheme", (1,), "0 Jacobian (pseudo-)inverse, 1 Jacobian transpose, 2 "
            "second order", by_value="int", sample=((0, 2),)),
        arr("orientation", (1,), "orientation error: 0 angle-axis, 1 unit quaternion, 2 "
            "ZYZ Euler angles", by_value="int", sample=((0, 2),)),
    )
    outputs = (
        arr("q_next", (n,), "q + qdot dt (second_order: q + qd dt)", extent="N"),
        arr("qd_next", (n,), "the rates used, qdot (second_order: qd + qddot dt)",
            extent="N"),
        arr("e", (6,), "error [e_P; e_O] at q, before the step (e_O per orientation)"),
    )
    return fn("clik_step", "One Euler step of closed-loop inverse kinematics (seed 004). "
              "e_P = p_d - p(q); e_O = 1/2 (n x n_d + s x s_d + a x a_d) (angle-axis), "
              "eta eps_d - eta_d eps - S(eps_d) eps (quaternion, sign chosen so that "
              "Q.Q_d >= 0) or phi_d - phi(q) wrapped to [-pi, pi] (ZYZ, R = Rz Ry Rz, "
              "sin(beta) >= 0). scheme 0: qdot = J_t^-1 (or J_t^+ with the null-space "
              "term) of [pdot_d + K_P e_P; w*], w* = L^-1 (L^T w_d + K_O e_O) "
              "(angle-axis), w_d + K_O e_O (quaternion), T(phi)(phidot_d + K_O e_O) "
              "(ZYZ). scheme 1: qdot = J_t^T K e (ZYZ: J_A^T K e). scheme 2: qddot = "
              "J_t^-1 (a* - Jdot qdot) with a* = a_d + KD (v_d - v) + K e (angle-axis and "
              "quaternion use w directly; ZYZ maps through T(phi) and Tdot). Returns 0; "
              "SINGULAR at a rank-deficient J_t, L or T(phi) (sin(beta) <= the 3x3 rank "
              "tolerance), with q_next = q, qd_next = 0; BAD_ARGUMENT for an unknown scheme "
              "or orientation or a zero quaternion (q_next = q); NONFINITE for a NaN or "
              "infinite input or result (every output 0).", "ik_clik", inputs, outputs, "clik",
              codes="SINGULAR NONFINITE BAD_ARGUMENT",
              extra=("fk", "jacobian_dot_qdot"), fk="fk",
              jacobian_dot_qdot="jacobian_dot_qdot")


def notes(model: SerialModel) -> list[str]:
    lines = []
    for k, (name, rows, explicit) in enumerate(model_tasks(model)):
        suffix = "" if k == 0 else f"_{name}"
        how = f"spec task {name!r}" if explicit else "default: rows of J not identically zero"
        lines.append(f"inverse kinematics{' (functions *' + suffix + ')' if suffix else ''}: "
                     f"task rows {row_names(rows)} of [v; w] ({how}); M = {len(rows)}")
    lines.append("inverse kinematics: least-norm solves by Householder QR with column "
                 "pivoting of J_t^T (stacked with lambda I for damped least squares), "
                 "written out in fixed-size loops; rank test |R_kk| <= tol |R_00|, tol = 8 "
                 "max(M, N) eps (derive.codegen.status)")
    return lines


def sizes(model: SerialModel) -> dict[str, int]:
    out = {}
    for k, (name, rows, _) in enumerate(model_tasks(model)):
        out["M" if k == 0 else f"M_{name.upper()}"] = len(rows)
    return out


def oracles(model: SerialModel, python: dict):
    from derive.codegen.oracles.ik import oracles as ik_oracles
    return ik_oracles(model)
