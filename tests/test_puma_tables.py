"""Corke's standard table and Craig's modified table describe the same PUMA 560.

Their joint zeros differ: Craig's q1 and q2 are Corke's plus pi (found from the geometry and
checked here). With that mapping the wrist centre, the wrist orientation and the whole
Jacobian at the wrist centre agree, for symbolic as well as numeric geometry.
"""
from __future__ import annotations

import pathlib

import numpy as np
import sympy as sp

from derive.kinematics.numeric import evaluator
from derive.kinematics.serial import SerialModel
from derive.spec.load import load_spec

ROBOTS = pathlib.Path(__file__).resolve().parent.parent / "robots"
OFFSET = np.array([np.pi, np.pi, 0, 0, 0, 0])


def _models():
    return (SerialModel(load_spec(str(ROBOTS / "puma560.yaml"))),
            SerialModel(load_spec(str(ROBOTS / "puma560_craig.yaml"))))


def test_same_wrist_centre_orientation_and_jacobian(rng):
    std, mdh = _models()
    assert std.spec.parameters == mdh.spec.parameters
    vals = std.spec.parameter_values()
    for M in (lambda m: m.jacobian(point="wrist"), lambda m: m.pose(6)):
        fs, fm = evaluator(M(std), std.q, vals), evaluator(M(mdh), mdh.q, vals)
        for _ in range(5):
            q = rng.uniform(-np.pi, np.pi, 6)
            np.testing.assert_allclose(fs(*q), fm(*(q + OFFSET)), atol=1e-12)


def test_mapping_is_needed():
    """Without the offset the tables disagree: the test above is not vacuous."""
    std, mdh = _models()
    vals = std.spec.parameter_values()
    q = np.full(6, 0.3)
    a = evaluator(std.jacobian(point="wrist"), std.q, vals)(*q)
    b = evaluator(mdh.jacobian(point="wrist"), mdh.q, vals)(*q)
    assert np.abs(a - b).max() > 0.1


def test_symbolic_wrist_jacobians_agree():
    std, mdh = _models()
    Js = std.jacobian(point="wrist")
    Jm = mdh.jacobian(point="wrist").xreplace(
        {mq: sq for mq, sq in zip(mdh.q, std.q)}).xreplace(
        {std.q[0]: std.q[0] + sp.pi, std.q[1]: std.q[1] + sp.pi})
    assert all(sp.expand(sp.expand_trig(x - y)) == 0 for x, y in zip(Js, Jm))
