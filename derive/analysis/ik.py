"""The objectives inverse kinematics optimises in the null space of J (seed 004)."""
from __future__ import annotations

import sympy as sp

from derive.kinematics.serial import SerialModel


def joint_limits_objective(model: SerialModel) -> sp.Expr | None:
    """Seed 004: w(q) = -1/(2n) sum ((q_i - qbar_i) / (q_iM - q_im))^2, or None without
    qlim on every joint."""
    joints = model.spec.joints
    if not joints or any(j.qlim is None for j in joints):
        return None
    n = len(joints)
    terms = [((q - (j.qlim[0] + j.qlim[1]) / 2) / (j.qlim[1] - j.qlim[0])) ** 2
             for q, j in zip(model.q, joints)]
    return -sp.Add(*terms) / (2 * n)
