"""The seeds' closed forms, reproduced symbolically (not just numerically)."""
from __future__ import annotations

import pathlib

import sympy as sp

from derive.kinematics.serial import SerialModel
from derive.spec.load import load_spec

ROBOTS = pathlib.Path(__file__).resolve().parent.parent / "robots"


def model(name: str) -> SerialModel:
    return SerialModel(load_spec(str(ROBOTS / f"{name}.yaml")))


def trig(model: SerialModel, text: str) -> sp.Matrix:
    """A seed formula typed in its own notation (s1, c23, ...), as sympy."""
    env = {str(q): q for q in model.q}
    env.update(model.spec.symbols)
    for i in range(1, model.n + 1):
        for j in range(i, model.n + 1):
            idx = "".join(str(k) for k in range(i, j + 1))
            arg = sum(model.q[k - 1] for k in range(i, j + 1))
            env[f"s{idx}"] = sp.sin(arg)
            env[f"c{idx}"] = sp.cos(arg)
    return sp.Matrix(sp.sympify(text, locals=env))


def same(a: sp.Matrix, b: sp.Matrix) -> bool:
    return all(sp.expand(sp.expand_trig(x - y)) == 0 for x, y in zip(a, b))


def identical(a: sp.Matrix, b: sp.Matrix) -> bool:
    """Equal as written: our entries come out in the seed's own form, not just equivalent."""
    return all(sp.expand(x - y) == 0 for x, y in zip(a, b))


def test_planar_2r_jacobian_seed_004():
    m = model("planar2r")
    seed = trig(m, "[[-a1*s1 - a2*s12, -a2*s12], [a1*c1 + a2*c12, a2*c12]]")
    assert identical(m.J[:2, :], seed)
    assert list(m.J[5, :]) == [1, 1]


def test_planar_3r_jacobian_seed_000_modified_dh():
    m = model("planar3r")
    seed = trig(m, """[[-l1*s1 - l2*s12 - l3*s123, -l2*s12 - l3*s123, -l3*s123],
                       [l1*c1 + l2*c12 + l3*c123, l2*c12 + l3*c123, l3*c123],
                       [0, 0, 0], [0, 0, 0], [0, 0, 0], [1, 1, 1]]""")
    assert identical(m.J, seed)


def test_planar_3r_tool_frame_velocity_seed_000():
    """Seed 000: Tool V_Tool = ((l1 s23 + l2 s3) qd1 + l2 s3 qd2,
    (l1 c23 + l2 c3 + l3) qd1 + (l2 c3 + l3) qd2 + l3 qd3, 0)."""
    m = model("planar3r")
    v, w = m.propagate_velocities()[-1]
    qd1, qd2, qd3 = m.qd
    seed = trig(m, "[(l1*s23 + l2*s3), (l1*c23 + l2*c3 + l3), 0]") * qd1 \
        + trig(m, "[l2*s3, l2*c3 + l3, 0]") * qd2 + trig(m, "[0, l3, 0]") * qd3
    assert same(sp.Matrix(v), seed)
    assert same(sp.Matrix(w), sp.Matrix([0, 0, qd1 + qd2 + qd3]))


def test_anthropomorphic_jacobian_seed_001():
    m = model("anthropomorphic")
    seed = trig(m, """[[-s1*(a2*c2 + a3*c23), -c1*(a2*s2 + a3*s23), -a3*c1*s23],
                       [c1*(a2*c2 + a3*c23), -s1*(a2*s2 + a3*s23), -a3*s1*s23],
                       [0, a2*c2 + a3*c23, a3*c23],
                       [0, s1, s1], [0, -c1, -c1], [1, 0, 0]]""")
    assert identical(m.J, seed)
    p3 = trig(m, "[c1*(a2*c2 + a3*c23), s1*(a2*c2 + a3*c23), a2*s2 + a3*s23]")
    assert identical(m.fk[:3, 3], p3)


def test_stanford_axes_and_origins_seed_001():
    m = model("stanford")
    z = {i: m.rotation(i)[:, 2] for i in range(6)}
    p = {i: m.pose(i)[:3, 3] for i in range(7)}
    env = lambda t: trig(m, t).subs(sp.Symbol("d3"), m.q[2])  # noqa: E731  the seed's d3 is q3
    assert identical(z[0], env("[0, 0, 1]"))
    assert identical(z[1], env("[-s1, c1, 0]"))
    assert identical(z[2], env("[c1*s2, s1*s2, c2]"))
    assert identical(z[3], z[2])
    assert identical(z[4], env("[-c1*c2*s4 - s1*c4, -s1*c2*s4 + c1*c4, s2*s4]"))
    assert identical(z[5], env("""[c1*(c2*c4*s5 + s2*c5) - s1*s4*s5,
                                    s1*(c2*c4*s5 + s2*c5) + c1*s4*s5, -s2*c4*s5 + c2*c5]"""))
    assert identical(p[0], sp.zeros(3, 1)) and identical(p[1], sp.zeros(3, 1))
    wrist = env("[c1*s2*d3 - s1*d2, s1*s2*d3 + c1*d2, c2*d3]")
    for i in (3, 4, 5):
        assert identical(p[i], wrist)
    p6 = env("""[c1*s2*d3 - s1*d2 + (c1*(c2*c4*s5 + s2*c5) - s1*s4*s5)*d6,
                 s1*s2*d3 + c1*d2 + (s1*(c2*c4*s5 + s2*c5) + c1*s4*s5)*d6,
                 c2*d3 + (-s2*c4*s5 + c2*c5)*d6]""")
    assert identical(p[6], p6)


def test_polar_rrp_first_column_seed_002():
    m = model("polar_rrp")
    seed = trig(m, "[-d3*s1*s2, d3*c1*s2, 0, 0, 0, 1]").subs(sp.Symbol("d3"), m.q[2])
    assert identical(m.J[:, 0], seed)
    assert identical(m.J[:3, 2], trig(m, "[c1*s2, s1*s2, c2]"))
