"""The objectives inverse kinematics optimises in the null space of J (seed 004), and the task
rows it controls."""
from __future__ import annotations

import sympy as sp

from derive.kinematics.numeric import expands_nonzero
from derive.kinematics.serial import SerialModel
from derive.spec.tasks import tasks_of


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


def model_tasks(model: SerialModel) -> tuple[tuple[str, tuple[int, ...], bool], ...]:
    """:func:`derive.spec.tasks.tasks_of` the model's J, the default rows by the numeric
    probe (a long entry of a 7-joint arm's J is not expanded to see that it is not 0)."""
    return tasks_of(model.spec, model.J, expands_nonzero)
