"""Statics of closed chains (seed 000, lecture 5).

* tau = J_eq^T F: the actuator forces or torques that balance a wrench F = [f; n] applied at
  the output point (f the force, n the moment about the output point, base frame), by virtual
  work, for any closed chain.
* The force matrix H of a fully parallel platform with prismatic legs: each leg i from a point
  b_i to a point p_i pushes with force f_i along the unit vector s_i = (p_i - b_i) / l_i, so the
  wrench on the platform is [F; M] = H f with columns [s_i; b_i x s_i] (moments about the base
  origin B0, as in the seed). det H = 0 is a force singularity.

With moments about the output point instead, H_p = [I 0; -[p]x I] H satisfies H_p J_eq^T = I:
H is J_eq^-T, obtained without inverting anything.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from derive.kinematics.chain import Vec, cross, sub
from derive.kinematics.closed import ClosedChainModel
from derive.kinematics.closed_solve import OK, jacobian_eq
from derive.kinematics.numeric import evaluator


@dataclass(frozen=True)
class Leg:
    """A prismatic leg: a distance constraint whose length is an actuated prismatic variable."""

    index: int                 # position of the actuated variable in theta
    base_point: str
    platform_point: str
    length: sp.Symbol


def legs(model: ClosedChainModel) -> list[Leg]:
    prismatic = {v.symbol: i for i, v in enumerate(model.spec.actuated) if v.type == "prismatic"}
    out = []
    for c in model.spec.constraints:
        if c.kind == "distance" and c.length in prismatic:
            out.append(Leg(prismatic[c.length], c.points[0], c.points[1], c.length))
    return sorted(out, key=lambda leg: leg.index)


def fully_parallel_legs(model: ClosedChainModel) -> list[Leg] | None:
    """The legs when every actuated variable is the length of one leg, else None."""
    found = legs(model)
    if len(found) != model.n or len({leg.index for leg in found}) != model.n:
        return None
    return found


def force_matrix(model: ClosedChainModel) -> sp.Matrix | None:
    """H (6 x n), columns [s_i; b_i x s_i] with s_i = (p_i - b_i) / l_i; None when the
    mechanism is not a fully parallel platform with prismatic legs."""
    found = fully_parallel_legs(model)
    if found is None:
        return None
    cols = []
    for leg in found:
        b: Vec = model.points[leg.base_point]
        p: Vec = model.points[leg.platform_point]
        s = tuple(x / leg.length for x in sub(p, b))
        cols.append(list(s) + list(cross(b, s)))  # type: ignore[arg-type]
    return sp.Matrix(6, len(cols), lambda r, c: cols[c][r])


def force_matrix_numeric(model: ClosedChainModel, theta, phi) -> np.ndarray | None:
    H = force_matrix(model)
    if H is None:
        return None
    return evaluator(H, model.variables, model.parameter_values())(*theta, *phi)


def wrench_transform_to_point(p: np.ndarray) -> np.ndarray:
    """[I 0; -[p]x I]: a wrench with moment about the base origin to one about point p."""
    px = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    T = np.eye(6)
    T[3:, :3] = -px
    return T


def actuator_forces(model: ClosedChainModel, theta, phi, wrench) -> tuple[np.ndarray, int]:
    """tau = J_eq^T F (n,) for F = [f; n] at the output point, and the J_eq status."""
    Jeq, status = jacobian_eq(model, theta, phi)
    if status != OK:
        return np.full(model.n, np.nan), status
    return Jeq.T @ np.asarray(wrench, dtype=float), OK


def actuator_forces_symbolic(model: ClosedChainModel) -> sp.Matrix | None:
    """J_eq^T (n x 6) symbolic where J_eq is (adjugate over det K*), else None."""
    sym = model.Jeq_symbolic
    if sym is None:
        return None
    N, d = sym
    return (N / d).T
