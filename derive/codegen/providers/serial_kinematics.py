"""Code-generation provider: forward kinematics and Jacobians of a serial chain.

A provider is a module listed in :data:`derive.codegen.build.PROVIDERS` with

* ``KINDS``: the spec kinds it serves (``("serial",)`` here);
* ``functions(model) -> list[ExprFunction | TemplateFunction]``: what it contributes to the
  unit, in the order the header lists them;
* optionally ``notes(model) -> list[str]`` (header lines) and ``sizes(model) -> dict``;
* optionally ``oracles(model, python) -> list[Oracle]`` (:mod:`derive.codegen.checks`): independent
  references ``derive verify`` compares the compiled functions with.
"""
from __future__ import annotations

import math
import pathlib

import sympy as sp

from derive.codegen.status import rank_tolerance
from derive.codegen.unit import Array, ExprFunction
from derive.kinematics.chain import root
from derive.kinematics.numeric import expands_nonzero
from derive.kinematics.serial import SerialModel, guard_squared, matmul, vcross
from derive.simplify.trig import normal_sizes, ring_normal

KINDS = ("serial",)

_CONVENTION = {
    "standard": "standard DH: T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)",
    "modified": "Craig's modified DH: T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)",
}


def joint_ranges(model: SerialModel) -> tuple[tuple[float, float], ...]:
    """Where test configurations are drawn: qlim, else a full turn or +-1 m."""
    out = []
    for j in model.spec.joints:
        if j.qlim is not None:
            out.append((float(j.qlim[0]), float(j.qlim[1])))
        elif j.type == "revolute":
            out.append((-math.pi, math.pi))
        else:
            out.append((-1.0, 1.0))
    return tuple(out)


def q_array(model: SerialModel) -> Array:
    return Array("q", (model.n,), "joint positions (rad for revolute, m for prismatic)",
                 tuple(model.q), extent="N", sample=joint_ranges(model))


def qd_array(model: SerialModel) -> Array:
    return Array("qd", (model.n,), "joint velocities (rad/s, m/s)", tuple(model.qd),
                 extent="N", sample=((-1.0, 1.0),) * model.n)


def singular_everywhere(model: SerialModel, angles: str) -> bool:
    """ZYZ angles of a planar arm have sin(beta) = 0 at every configuration: the expansion
    of sin(beta)^2 is 0 (decided numerically first where it is clearly not,
    :func:`~derive.kinematics.numeric.expands_nonzero`)."""
    return not expands_nonzero(guard_squared(model.fk[:3, :3], angles))


def _cosines_as_sines(expr: sp.Expr) -> sp.Expr:
    """``expr`` expanded with every cos(x)^k, k >= 2, rewritten through 1 - sin(x)^2: the
    ring's other normal form (:func:`~derive.simplify.trig.ring_normal` keeps the cosines)."""
    powers = {p for p in expr.atoms(sp.Pow)
              if isinstance(p.base, sp.cos) and p.exp.is_Integer and p.exp >= 2}
    return sp.expand(expr.xreplace({
        p: sp.cos(p.base.args[0]) ** (int(p.exp) % 2)
        * (1 - sp.sin(p.base.args[0]) ** 2) ** (int(p.exp) // 2) for p in powers}))


def representation_squared(model: SerialModel, angles: str) -> sp.Expr:
    """sin(beta)^2 (ZYZ) or cos(pitch)^2 (rpy) of the tool rotation, the square of the
    analytical Jacobian's guard and its divisor.

    Reduced in the trig ring (s_i^2 + c_i^2 = 1) when a normal form is a single term: 1 on a
    SCARA (the guard is then a constant: never singular), cos(q2)^2 on a polar arm (the guard
    |c2|). Otherwise the sum of two squared entries of R, which the emitted code shares with
    the outputs (a normal form is a long polynomial there)."""
    value = guard_squared(model.fk[:3, :3], angles)
    reduced = _one_term(value)
    return value if reduced is None else reduced


def _one_term(expr: sp.Expr) -> sp.Expr | None:
    """A normal form of ``expr`` in the trig ring that is a single term (0, 1, s2*c3^2...),
    else None."""
    sizes = normal_sizes(expr)            # cheap: most guards of a 7-joint arm are long
    if sizes is not None and min(sizes) > 1:
        return None
    normal = ring_normal(expr)
    for form in (normal, _cosines_as_sines(normal)):
        if len(sp.Add.make_args(form)) == 1:
            return form
    return None


def analytical_jacobian(model: SerialModel, angles: str, squared: sp.Expr) -> sp.Matrix:
    """The analytical Jacobian with the divisor ``squared`` (:func:`representation_squared`).

    Where that divisor was reduced in the ring, sympy no longer cancels it against the
    numerators of the angle-rate rows (c1^2 + s1^2 over c1^2 + s1^2), so each of those
    entries whose numerator is a single term in the ring is reduced there too."""
    JA = model.analytical_jacobian(angles, squared)  # type: ignore[arg-type]
    if squared == guard_squared(model.fk[:3, :3], angles):
        return JA
    for k in range(3 * model.n, 6 * model.n):
        num, den = sp.fraction(JA[k])
        reduced = _one_term(num) if num.has(sp.sin, sp.cos) else None
        if reduced is not None:
            JA[k] = reduced / den
    return JA


_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}   # the axis an elementary motion acts along


def _rotation(axis: str, angle: sp.Expr) -> sp.Matrix:
    c, s = sp.cos(angle), sp.sin(angle)
    if axis == "x":
        return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def chain_fk(model: SerialModel) -> sp.Matrix:
    """The tool pose in evaluation form: the rotation by one product per motion along the
    chain and the origin as the sum of each translation along its frame's axis. Equal to
    :attr:`SerialModel.fk`; cheaper to evaluate on some arms (iiwa14, Stanford)."""
    R, p = sp.eye(3), sp.zeros(3, 1)
    for m in model.motions:
        if m.kind == "rot":
            R = matmul(R, _rotation(m.axis, m.value))
        else:
            p = p + R[:, _AXIS_INDEX[m.axis]] * m.value
    T = sp.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def chain_jacobian(model: SerialModel) -> sp.Matrix:
    """J (base frame, tool origin) in evaluation form, as a casadi user builds it by hand: the
    rotation of each motion's frame by one product per motion along the chain (exact zeros
    and ones of constant twists fall out), each joint axis z read off it, and v = z x r with
    r, the tool origin relative to the joint's frame, summed backwards over the translations
    after it (no subtraction of positions). Equal to :attr:`SerialModel.J`; on arms whose
    every column shares the chain (the iiwa14) cheaper to evaluate than its entries."""
    R = sp.eye(3)
    frames: list[sp.Matrix] = []                  # rotation before each motion
    steps: list[sp.Matrix | None] = []            # the translation each motion adds
    for m in model.motions:
        frames.append(R)
        if m.kind == "rot":
            R = matmul(R, _rotation(m.axis, m.value))
            steps.append(None)
        else:
            steps.append(R[:, _AXIS_INDEX[m.axis]] * m.value)
    after: list[sp.Matrix] = [sp.zeros(3, 1)] * (len(steps) + 1)
    for pos in reversed(range(len(steps))):
        step = steps[pos]
        after[pos] = after[pos + 1] if step is None else after[pos + 1] + step
    return _columns(model, frames, after)


def _columns(model: SerialModel, rotations: list[sp.Matrix], after: list[sp.Matrix]
             ) -> sp.Matrix:
    """J's columns from the rotation of the frame before each motion and the translations
    from each motion to the tool, both in the frame J is expressed in: [z x r; z] for a
    revolute joint, [z; 0] for a prismatic one."""
    cols = []
    for ax in model.axes:
        z = rotations[ax.position][:, _AXIS_INDEX[ax.axis]] * ax.sign
        if ax.type == "prismatic":
            cols.append(sp.Matrix.vstack(z, sp.zeros(3, 1)))
        else:
            cols.append(sp.Matrix.vstack(vcross(z, after[ax.position]), z))
    return sp.Matrix.hstack(*cols)


def chain_jacobian_tool(model: SerialModel) -> sp.Matrix:
    """J in the tool frame at the tool origin, in evaluation form: the chain walked backwards
    from the tool, the rotation from each motion's frame to the tool's by one product per
    motion, each joint axis z read off it and v = z x r with r summed backwards over the
    translations after the joint, all in tool coordinates. Equal to
    ``model.jacobian("tool")``; cheaper to evaluate on some arms (iiwa14 179 -> 121 ops)."""
    n = len(model.motions)
    to_tool: list[sp.Matrix] = [sp.eye(3)] * (n + 1)      # frame before motion k -> tool
    after: list[sp.Matrix] = [sp.zeros(3, 1)] * (n + 1)   # translations from motion k on
    for pos in reversed(range(n)):
        m = model.motions[pos]
        if m.kind == "rot":
            to_tool[pos] = matmul(to_tool[pos + 1], _rotation(m.axis, m.value).T)
            after[pos] = after[pos + 1]
        else:
            to_tool[pos] = to_tool[pos + 1]
            after[pos] = after[pos + 1] + to_tool[pos][:, _AXIS_INDEX[m.axis]] * m.value
    return _columns(model, to_tool, after)


def functions(model: SerialModel) -> list[ExprFunction]:
    n = model.n
    q = q_array(model)
    jac = Array("J", (6, n), "row-major 6xN, twist [v; w]", extent="6*N")
    out = [
        ExprFunction(
            "fk", "Pose of the tool frame in the base frame: T (4x4, row-major), rotation in "
            "T[0..2][0..2], tool origin in T[0..2][3] (m).",
            (q,), ((Array("T", (4, 4), "row-major 4x4 homogeneous transform"), model.fk),),
            alternatives=((chain_fk(model),),)),
        ExprFunction(
            "jacobian", "Geometric Jacobian J (6xN, row-major) in the base frame at the tool "
            "origin: [v; w] = J qd, v the tool origin's velocity, w the angular velocity.",
            (q,), ((jac, model.J),), alternatives=((chain_jacobian(model),),)),
        ExprFunction(
            "jacobian_tool", "Geometric Jacobian J (6xN, row-major) in the tool frame at the "
            "tool origin: [v; w] = J qd with both parts expressed in the tool frame.",
            (q,), ((jac, model.jacobian("tool")),),
            alternatives=((chain_jacobian_tool(model),),)),
    ]
    descriptions = {
        "zyz": "ZYZ Euler angles (alpha, beta, gamma), R = Rz(alpha) Ry(beta) Rz(gamma), "
               "branch sin(beta) > 0, singular where sin(beta) = 0",
        "rpy": "roll-pitch-yaw (roll, pitch, yaw), R = Rz(yaw) Ry(pitch) Rx(roll), branch "
               "cos(pitch) > 0, singular where cos(pitch) = 0",
    }
    for angles in ("zyz", "rpy"):
        if singular_everywhere(model, angles):
            continue
        squared = representation_squared(model, angles)
        guard = root(squared)
        tol = tuple((s, rank_tolerance(s, 3, 3)) for s in ("double", "float"))
        which = "sin(beta)" if angles == "zyz" else "cos(pitch)"
        if guard.is_number:
            status = (f"|{which}| = {guard} at every configuration of this arm: it never "
                      "returns SINGULAR; NONFINITE for a non-finite q.")
        else:
            status = (f"Returns SINGULAR (JA = 0) where {which} <= {tol[0][1]:.3g} (float "
                      f"{tol[1][1]:.3g}), the 3x3 rank tolerance of derive.codegen.status, "
                      "NONFINITE for a non-finite q.")
        out.append(ExprFunction(
            f"analytical_jacobian_{angles}",
            f"Analytical Jacobian JA (6xN, row-major) in the base frame at the tool origin: "
            f"[v; phi_dot] = JA qd with phi the {descriptions[angles]}. " + status,
            (q,), ((Array("JA", (6, n), "row-major 6xN, [v; phi_dot]", extent="6*N"),
                    analytical_jacobian(model, angles, squared)),),
            guard=guard, guard_tol=tol))
    out.append(ExprFunction(
        "jacobian_dot_qdot", "J-dot times q-dot (6), base frame, tool origin: the tool "
        "acceleration is [a; alpha] = J qdd + Jdqd.",
        (q, qd_array(model)),
        ((Array("Jdqd", (6,), "[linear; angular] bias acceleration"),
          model.jacobian_dot_qdot()),)))
    return out


def notes(model: SerialModel) -> list[str]:
    spec = model.spec
    convention = _CONVENTION.get(spec.convention) or (
        f"URDF chain {pathlib.Path(spec.urdf).name} ({spec.base_link} -> {spec.tip_link}): "
        "each joint's <origin> (xyz, then rpy as Rz Ry Rx), then a rotation about "
        "(translation along) its unit <axis>")
    lines = [
        f"convention: {convention}",
        "frames: base = world frame (the spec's base transform places link frame 0 in it); "
        "tool = link frame N moved by the spec's tool transform",
        "twist order [v; w]: rows 0-2 linear velocity of the tool origin, rows 3-5 angular "
        "velocity",
        "layout: matrices are row-major, entry (r, c) of an R x C matrix at [r*C + c]",
        "units: metres and radians (prismatic joints in metres)",
    ]
    if spec.convention == "urdf":   # what recognition changed against the file as written
        lines.append("URDF geometry: " + spec.snap_summary())
    for angles in ("zyz", "rpy"):
        if singular_everywhere(model, angles):
            lines.append(f"analytical_jacobian_{angles} omitted: that angle set is singular at "
                         "every configuration of this arm")
    return lines


def sizes(model: SerialModel) -> dict[str, int]:
    return {"N": model.n}


def oracles(model: SerialModel, python: dict):
    """Independent references for ``derive verify``; ``python`` is the emitted module's
    namespace (for complex-step checks of the numpy code)."""
    from derive.codegen.oracles.serial import oracles as serial_oracles
    return serial_oracles(model, python)
