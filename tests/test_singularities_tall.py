"""Chains with fewer joints than task rows (a 5-joint arm, 6 rows): the rank of the 6 x 5 J
drops where every 5 x 5 minor over a choice of rows vanishes; their common factors are the
singularity conditions.

Each printed condition is checked here on its own zero set: there the 6 x 5 Jacobian (built
numerically, independently of the symbolic minors) loses rank, while a factor of one minor
only (what picking five of the six rows would report) does not.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from derive.cli.main import main
from derive.kinematics.serial import SerialModel
from derive.analysis.singularities.conditions import default_values, explain, zero_set
from derive.analysis.singularities.determinant import analyse
from derive.analysis.singularities.frames import NumericChain
from derive.spec.load import load_spec

ARM5 = """name: arm5
convention: standard
parameters: {d1: 0.1, a2: 0.11, a3: 0.13, d5: 0.1}
joints:
  - {type: revolute, a: 0, alpha: pi/2, d: d1}
  - {type: revolute, a: a2, alpha: 0, d: 0}
  - {type: revolute, a: a3, alpha: 0, d: 0}
  - {type: revolute, a: 0, alpha: pi/2, d: 0}
  - {type: revolute, a: 0, alpha: 0, d: d5}
"""


@pytest.fixture
def arm5(tmp_path):
    path = tmp_path / "arm5.yaml"
    path.write_text(ARM5)
    return path


def _ratio(chain: NumericChain, q) -> float:
    sv = np.linalg.svd(chain.jacobian(q), compute_uv=False)
    return sv[-1] / sv[0]


def test_five_joints_six_rows_common_factors_drop_the_rank(arm5):
    model = SerialModel(load_spec(str(arm5)))
    result = analyse(model)
    assert result.tall and result.rows == ("vx", "vy", "vz", "wx", "wy", "wz")
    assert len(result.minors) == 6 and all(m.rows for m in result.minors)
    conditions = explain(result)
    common = [c for c in conditions if c.factor.poly is not None]
    assert [str(c.factor.expr) for c in common] == ["sin(q3)"]
    assert "elbow" in common[0].label
    chain = NumericChain(model, default_values(model))
    rng = np.random.default_rng(3)
    for c in common:
        points = zero_set(result.ring, c.factor, model, default_values(model), rng)
        assert len(points) >= 3
        for q in points:
            assert _ratio(chain, q) < 1e-9
    # a factor of one minor only: the rank of the whole J stays full on its zero set
    only = {str(f.expr) for m in result.minors for f in m.factors} - {"sin(q3)"}
    assert "sin(q2 + q3 + q4)" in only
    single = next(f for m in result.minors for f in m.factors
                  if str(f.expr) == "sin(q2 + q3 + q4)")
    for q in zero_set(result.ring, single, model, default_values(model), rng):
        assert _ratio(chain, q) > 1e-4
    # the lower-dimensional locus: tool point on axis 1 and axis 5 along axis 1
    assert any(c.factor.poly is None for c in conditions)
    for q3 in rng.uniform(0.3, 2.5, 3):
        a2, a3 = 0.11, 0.13
        # a2 c2 + a3 c23 = 0 -> tan q2 = (a2 + a3 c3) / (a3 s3)
        q2 = np.arctan2(a2 + a3 * np.cos(q3), a3 * np.sin(q3))
        q = np.array([rng.uniform(-3, 3), q2, q3, -q2 - q3, rng.uniform(-3, 3)])
        assert abs(a2 * np.cos(q2) + a3 * np.cos(q2 + q3)) < 1e-12
        assert _ratio(chain, q) < 1e-9


def test_picked_rows_give_the_square_determinant(arm5, capsys):
    assert main(["singularities", str(arm5), "--rows", "vx,vy,vz,wx,wy"]) == 0
    out = capsys.readouterr().out
    assert "(5x5)" in out and "det J =" in out and "s234" in out
    assert main(["singularities", str(arm5), "--rows", "all"]) == 0
    out = capsys.readouterr().out
    assert "5 joints, 6 rows: the rank drops below 5" in out
    assert "minor without row wz (rows vx vy vz wx wy)" in out
    assert "det(J^T J)" in out


def test_tall_json_names_each_minors_rows(arm5, capsys):
    assert main(["singularities", str(arm5), "--format", "json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert sorted(len(m["rows"]) for m in data["minors"]) == [5] * 6
    assert [f["expression"] for f in data["factors"] if f["label"] and "elbow" in
            f["label"]] == ["sin(q3)"]


def test_position_rows_of_a_two_joint_spatial_chain(tmp_path):
    """2 joints, position rows (3 x 2): frames may change, the point may not."""
    path = tmp_path / "rr.yaml"
    path.write_text("""name: rr
convention: standard
parameters: {a1: 0.3, a2: 0.2}
joints:
  - {type: revolute, a: a1, alpha: pi/2, d: 0}
  - {type: revolute, a: a2, alpha: 0, d: 0}
""")
    model = SerialModel(load_spec(str(path)))
    result = analyse(model, ("vx", "vy", "vz"))
    assert result.tall and all(m.point == "tool" for m in result.minors if not m.is_zero)
    conditions = [c for c in explain(result) if c.factor.poly is not None]
    chain = NumericChain(model, default_values(model))
    rng = np.random.default_rng(5)
    assert conditions
    for c in conditions:
        for q in zero_set(result.ring, c.factor, model, default_values(model), rng):
            sv = np.linalg.svd(chain.jacobian(q)[:3], compute_uv=False)
            assert sv[-1] / sv[0] < 1e-9
