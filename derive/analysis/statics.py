"""Serial statics: joint torques that hold a wrench, two ways, and wrench/twist transforms.

The wrench gamma = [f; n] is what the tool applies to the environment: force f and moment n
about the tool origin, both expressed in the base frame (seeds 000, 002, 004). The joint
torques (forces, for prismatic joints) that keep the arm in equilibrium while it applies
gamma are tau = J^T gamma, by virtual work.

The second route is the inward recursion of seed 000, which never forms J: starting from the
wrench expressed in the tool frame, each link frame receives f_i = R f_{i+1} and
n_i = R n_{i+1} + O_{i+1} x f_{i+1}, and the joint takes the component along its own axis,
tau_i = n_i . z_i (revolute) or f_i . z_i (prismatic). Here the recursion walks the chain's
elementary motions (:mod:`derive.kinematics.chain`) one at a time, so a DH row in either convention, base
and tool transforms all cost nothing extra, and consecutive rotations about one axis merge
into angle sums as in the Jacobian (``l1*s23 + l2*s3``).
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.kinematics.chain import (AXES, Terms, Vec, add_terms, apply, cross, map_terms, scale,
                                     terms_of, total, unit)
from derive.kinematics.serial import Frame, Point, SerialModel, matmul

WRENCH_ROWS = ("fx", "fy", "fz", "nx", "ny", "nz")


def wrench_symbols(prefix: str = "") -> tuple[sp.Symbol, ...]:
    """fx fy fz nx ny nz (with an optional prefix, e.g. ``t`` for tool-frame components)."""
    return tuple(sp.Symbol(prefix + name, real=True) for name in WRENCH_ROWS)


def joint_torques(model: SerialModel, wrench: sp.Matrix | None = None, *,
                  frame: Frame = "base", point: Point = "tool") -> sp.Matrix:
    """tau = J^T gamma (N x 1); gamma = [f; n] expressed in ``frame``, n taken about ``point``.

    ``wrench`` defaults to the symbols fx..nz."""
    gamma = sp.Matrix(wrench if wrench is not None else wrench_symbols())
    if gamma.shape != (6, 1):
        raise ValueError(f"a wrench has 6 components [f; n], got shape {gamma.shape}")
    J = model.J if (frame, point) == ("base", "tool") else model.jacobian(frame, point)
    return matmul(J.T, gamma)


@dataclass(frozen=True)
class StaticRecursion:
    """Result of the inward force/moment recursion.

    ``links[i]`` is (f_i, n_i) for link frames 0..N, expressed in frame i with n_i about O_i:
    the force and moment the rest of the chain beyond frame i's joint exerts, as in seed 000.
    ``axes[k]`` is the same pair in the frame one of whose axes is joint k's axis (z of frame
    k - 1 in the standard convention, z of frame k in the modified one, the aligned axis of a
    URDF joint). ``tau`` is N x 1.
    """

    links: tuple[tuple[Vec, Vec], ...]
    axes: tuple[tuple[Vec, Vec], ...]
    tau: sp.Matrix


def inward_recursion(model: SerialModel, force: Vec, moment: Vec) -> StaticRecursion:
    """Seed 000's recursion from a tool wrench (``force``, ``moment`` about the tool origin),
    both expressed in the *tool* frame."""
    f: Terms = terms_of(tuple(force))  # type: ignore[arg-type]
    n: Terms = terms_of(tuple(moment))  # type: ignore[arg-type]
    at: dict[int, tuple[Terms, Terms]] = {len(model.motions): (f, n)}
    for pos in range(len(model.motions) - 1, -1, -1):
        m = model.motions[pos]
        if m.kind == "rot":
            # a vector of frame pos+1 written in frame pos: R(axis, angle) v
            f = apply([m], f, translate=False)
            n = apply([m], n, translate=False)
        elif m.value != 0:
            # frame pos+1 sits at t e_axis in frame pos: moment about O_pos gains t e x f
            t = scale(m.value, unit(m.axis))
            n = add_terms(n, map_terms(f, m.axis, lambda v, t=t: cross(t, v)))
        at[pos] = (f, n)
    links = tuple((total(at[model.frame_position[i]][0]), total(at[model.frame_position[i]][1]))
                  for i in range(model.n + 1))
    axes = []
    tau = []
    for ax in model.axes:
        fa, na = (total(t) for t in at[ax.position])
        axes.append((fa, na))
        along = fa if ax.type == "prismatic" else na
        tau.append(ax.sign * along[AXES.index(ax.axis)])
    return StaticRecursion(links=links, axes=tuple(axes), tau=sp.Matrix(tau))


def joint_torques_by_recursion(model: SerialModel, wrench: sp.Matrix | None = None
                               ) -> sp.Matrix:
    """tau from the recursion, for a wrench given like :func:`joint_torques`'s (base frame,
    tool origin): it is first carried into the tool frame, f' = R^T f, n' = R^T n."""
    gamma = sp.Matrix(wrench if wrench is not None else wrench_symbols())
    Rt = model.rotation("tool").T
    force = tuple(Rt * gamma[:3, :])
    moment = tuple(Rt * gamma[3:, :])
    return inward_recursion(model, force, moment).tau  # type: ignore[arg-type]


# -- wrench and twist transforms ---------------------------------------------------------------
def skew(r: Vec | sp.Matrix) -> sp.Matrix:
    """S(r) with S(r) x = r x x."""
    x, y, z = list(r)
    return sp.Matrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])


def twist_transform(R: sp.Matrix, r: Vec | sp.Matrix) -> sp.Matrix:
    """6 x 6 map of a twist [v; w] of a rigid body from frame 1 (v of O1) to frame 2 (v of O2).

    ``R`` is frame 2's orientation in frame 1 (columns: its axes), ``r`` = O2 - O1 in frame 1.
    v2 = R^T (v1 + w1 x r), w2 = R^T w1: [R^T, -R^T S(r); 0, R^T] (seed 004's J_1^2)."""
    Rt = R.T
    top = Rt.row_join(-Rt * skew(r))
    bottom = sp.zeros(3, 3).row_join(Rt)
    return top.col_join(bottom)


def wrench_transform(R: sp.Matrix, r: Vec | sp.Matrix) -> sp.Matrix:
    """6 x 6 map of a wrench [f; n] from frame 2 (n about O2) to frame 1 (n about O1): the
    transpose of :func:`twist_transform` (kineto-statics duality, seed 004):
    f1 = R f2, n1 = R n2 + r x (R f2)."""
    return twist_transform(R, r).T


def frame_twist_transform(model: SerialModel, src: Frame, dst: Frame) -> sp.Matrix:
    """Twist in ``src`` (v of its origin) -> twist in ``dst`` (v of its origin)."""
    R = model.rotation(dst, src)
    r = model.origin(model.position_of(dst), model.position_of(src))
    return twist_transform(R, r)


def frame_wrench_transform(model: SerialModel, src: Frame, dst: Frame) -> sp.Matrix:
    """Wrench in ``src`` (moment about its origin) -> wrench in ``dst`` (moment about its
    origin): f_dst = R^T f, n_dst = R^T (n - r x f), R and r of ``dst`` in ``src``.

    Dual to :func:`frame_twist_transform`: the power twist . wrench is the same in both."""
    R = model.rotation(dst, src)
    r = model.origin(model.position_of(dst), model.position_of(src))
    Rt = R.T
    top = Rt.row_join(sp.zeros(3, 3))
    bottom = (-Rt * skew(r)).row_join(Rt)
    return top.col_join(bottom)


__all__ = ["WRENCH_ROWS", "wrench_symbols", "joint_torques", "StaticRecursion",
           "inward_recursion", "joint_torques_by_recursion", "skew", "twist_transform",
           "wrench_transform", "frame_twist_transform", "frame_wrench_transform"]
