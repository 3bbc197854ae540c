"""The one trig ring (derive/simplify/trig.py) as closed chains use it: its normal form, its
factoring (the same TrigRing.factor serial singularities use), products of printed factors equal
to what they factor, and factoring that is the same in every process and bounded in time."""
from __future__ import annotations

import os
import pathlib
import random
import subprocess
import sys

import pytest
import sympy as sp
from closed_helpers import model
from sympy.core import random as sympy_random

from derive.analysis.singularities import closed as S
from derive.simplify import trig
from derive.simplify.trig import TrigRing, factor_list, product, ring_normal, sparse_det

ROOT = pathlib.Path(__file__).resolve().parent.parent
CLOSED = ["four_bar", "five_bar", "delta", "rps3", "planar_3rrr", "stewart_gough"]


# -- the ring -------------------------------------------------------------------------------
def test_over_makes_angles_plain_variables_and_both():
    x, t, a = sp.symbols("x t a")
    ring = TrigRing.over((t,), [x * sp.sin(t) + t * sp.cos(a) + a])
    assert ring.q == (t, a, x)                      # the order given first, then by name
    assert ring.revolute == (True, True, False)
    assert ring.bare == {0, 1}                      # t and a also appear outside sin/cos
    assert len(ring.gens) == 2 + 1 + 2 + 1 + 1      # s_t, c_t, t, s_a, c_a, a, x


def test_the_normal_form_knows_both_identities():
    t, u = sp.symbols("t u")
    assert ring_normal(sp.sin(t) ** 2 + sp.cos(t) ** 2 - 1) == 0
    assert ring_normal(sp.sin(t + u) - sp.sin(t) * sp.cos(u) - sp.cos(t) * sp.sin(u)) == 0
    # sqrt(3) is an opaque generator k with k^2 = 3
    e = (sp.sqrt(3) * sp.cos(t) + 1) * (sp.sqrt(3) * sp.cos(t) - 1) - 3 * sp.cos(t) ** 2 + 1
    assert ring_normal(e) == 0
    assert ring_normal(sp.sin(t) ** 3) == sp.sin(t) - sp.sin(t) * sp.cos(t) ** 2


def test_normal_sizes_count_the_terms_of_both_normal_forms():
    """trig.normal_sizes (FLINT division) counts what ring_normal and its cosine twin print."""
    t, u, a = sp.symbols("t u a")
    cases = [sp.sin(t) ** 3, (sp.cos(t + u) + sp.sin(t)) ** 3 * sp.cos(u) - sp.sin(u) ** 2,
             (sp.sqrt(2) * sp.cos(t) + sp.sin(u)) ** 2 + sp.sqrt(3) * sp.sin(t + u) ** 3,
             sp.sin(t) ** 2 + sp.cos(t) ** 2 - 1, a * sp.cos(t) ** 4 + sp.Rational(1, 3)]
    for e in cases:
        normal = ring_normal(e)
        cosines = sp.expand(normal.xreplace({p: sp.cos(p.base.args[0]) ** (int(p.exp) % 2) * (
            1 - sp.sin(p.base.args[0]) ** 2) ** (int(p.exp) // 2) for p in normal.atoms(sp.Pow)
            if isinstance(p.base, sp.cos) and p.exp >= 2}))
        expected = tuple(0 if x == 0 else len(sp.Add.make_args(x)) for x in (normal, cosines))
        assert trig.normal_sizes(e) == expected, e
    assert trig.normal_sizes(sp.sqrt(a) * sp.sin(t) ** 2) is None   # a root of a parameter


def test_ring_factoring_finds_what_polynomial_factoring_misses():
    """1 - 2 cos^2 is irreducible as a polynomial in cos, but is (s - c)(s + c) in the ring."""
    t = sp.Symbol("t")
    e = 1 - 2 * sp.cos(t) ** 2
    assert len(sp.factor_list(e)[1]) == 1
    const, factors = factor_list(e)
    assert sorted(k for _, k in factors) == [1, 1] and len(factors) == 2
    assert ring_normal(product(const, factors) - e) == 0


def test_a_plain_variable_with_an_angle_factors():
    x, t = sp.symbols("x t")
    e = sp.expand((x * sp.sin(t) + 1) * (x - sp.cos(t)) * x ** 2)
    const, factors = factor_list(e)
    assert ring_normal(product(const, factors) - e) == 0
    assert sorted(k for _, k in factors) == [1, 1, 2]


# -- closed chains: products of the printed factors -----------------------------------------
def _random_point(m, rng):
    point = {s: rng.uniform(-3, 3) for s in m.variables}
    point.update({s: float(v) * rng.uniform(0.7, 1.3) for s, v in m.parameter_values().items()})
    return point


def _close(a, b):
    a, b = complex(a), complex(b)
    return abs(a - b) <= 1e-8 * (1 + abs(a) + abs(b))


HEAVY = {"delta", "rps3", "planar_3rrr", "stewart_gough"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in HEAVY else n
                                  for n in CLOSED])
def test_printed_factors_multiply_to_what_they_factor(name):
    """det K*, det K, the loss minor and every J_eq entry, at random points off the manifold
    and with random geometry: constant * prod(factor^k) equals the unfactored quantity."""
    m = model(name)
    rng = random.Random(3)
    pairs = []
    if m.det_Kstar is not None:
        pairs.append((product(*m.det_Kstar), sparse_det(m.Kstar)))
    if m.n == m.m and m.det_K is not None:
        pairs.append((product(*m.det_K), sparse_det(m.K)))
    loss = S.loss_condition(m, S.default_rows(m))
    if loss.available and not loss.minors:
        pairs.append((loss.determinant, sparse_det(S._bordered(m, loss.rows))))
    if m.Jeq_display is not None:
        N, d = m.Jeq_symbolic
        pairs += [(shown, e / d) for shown, e in zip(m.Jeq_display, N) if e != 0]
    if name != "stewart_gough":
        assert pairs
    for shown, plain in pairs:
        symbols = sorted(shown.free_symbols | plain.free_symbols, key=sp.default_sort_key)
        f, g = (sp.lambdify(symbols, e, "math") for e in (shown, plain))
        for _ in range(3):
            point = _random_point(m, rng)
            args = [point[s] for s in symbols]
            assert _close(f(*args), g(*args)), (name, shown)


@pytest.mark.parametrize("name", ["five_bar", "delta",
                                  pytest.param("rps3", marks=pytest.mark.slow),
                                  pytest.param("planar_3rrr", marks=pytest.mark.slow)])
def test_every_det_K_factor_vanishes_with_det_K(name):
    m = model(name)
    cond = S.det_K_condition(m)
    if cond is None or not cond.available:
        pytest.skip("no symbolic det K")
    zeros = S._ZeroSets(m)
    det = sp.lambdify(zeros.symbols, sparse_det(m.K), "math")
    for f in cond.factors:
        if not f.variables:
            continue
        points = zeros.samples(f.expression)
        assert points, f.expression
        scale = max(abs(det(*[p[s] for s in zeros.symbols])) for p in
                    (zeros._point() for _ in range(3)))
        for p in points:
            assert abs(det(*[p[s] for s in zeros.symbols])) <= 1e-7 * scale, f.expression


# -- the same in every process, and bounded --------------------------------------------------
def _rps3_det_K_piece() -> sp.Expr:
    m = model("rps3")
    e = sparse_det(m.K.applyfunc(sp.factor_terms))
    return max(sp.Mul.make_args(sp.factor_terms(e)), key=sp.count_ops)


def test_factoring_ignores_and_keeps_sympys_random_state():
    """sympy's Wang factoring draws from sympy's generator; with it seeded 37 the unseeded
    factoring of this 3-RPS det K piece ran for minutes (0.3 s with most seeds). The ring
    factors with FLINT, so the answer and the time do not depend on sympy's state, which it
    leaves alone."""
    piece = _rps3_det_K_piece()
    answers = []
    for seed in (37, 0):
        sympy_random.seed(seed)
        sp.core.cache.clear_cache()
        state = sympy_random.rng.getstate()
        answers.append(factor_list(piece))
        assert sympy_random.rng.getstate() == state
    assert answers[0] == answers[1]


def test_factor_poly_is_sympys_factor_list():
    t, x, y = sp.symbols("t x y")
    P = sp.Poly(sp.expand(-3 * (x * y + t ** 3 + 2) * (x ** 2 - y * t + 1) ** 2 * (x + y + t)),
                x, y, t)
    assert trig.factor_poly(P) == P.factor_list()


COMMANDS = [["closed", "--format", f] for f in ("text", "json", "latex")] + \
    [["singularities", "-q", "--format", f] for f in ("text", "json", "latex")]

RUN = """
import contextlib, io, json, pathlib, re, sys, tempfile
from derive.cli.main import main
spec, commands, report = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3] == "1"
out = {}
for command in commands:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main([command[0], spec] + command[1:])
    out[" ".join(command)] = (rc, buf.getvalue())
if report:
    with tempfile.TemporaryDirectory() as d, contextlib.redirect_stdout(io.StringIO()):
        main(["report", spec, "-o", d, "-q", "--no-verify"])
        for p in sorted(pathlib.Path(d).glob("*.md")):
            # the table of stage timings is the one part that differs from run to run
            text = re.sub(r"(?m)^\\| [^|\\n]+ \\| [0-9.]+ \\|$", "| timing |", p.read_text())
            out["report " + p.name] = (0, text)
print(json.dumps(out))
"""


def _outputs(spec: str, seed: str, commands, report: bool) -> dict:
    env = dict(os.environ, PYTHONHASHSEED=seed)
    done = subprocess.run([sys.executable, "-c", RUN, spec, __import__("json").dumps(commands),
                           "1" if report else "0"], capture_output=True, text=True, env=env,
                          cwd=ROOT, check=True)
    return __import__("json").loads(done.stdout.splitlines()[-1])


def test_closed_singularities_are_the_same_under_two_hash_seeds():
    """The cheap default sibling of the slow test below."""
    spec = str(ROOT / "robots" / "four_bar.yaml")
    a = _outputs(spec, "0", [COMMANDS[4]], False)
    b = _outputs(spec, "12345", [COMMANDS[4]], False)
    assert a == b and a[" ".join(COMMANDS[4])][0] == 0


@pytest.mark.slow
@pytest.mark.timeout(3600)
@pytest.mark.parametrize("name", CLOSED)
def test_closed_chain_outputs_are_byte_identical_under_every_hash_seed(name):
    """derive closed and derive singularities (text, json, latex) and derive report, in fresh
    processes under PYTHONHASHSEED 0, 1, 2, 12345 and a random one: the same bytes."""
    spec = str(ROOT / "robots" / f"{name}.yaml")
    seeds = ["0", "1", "2", "12345", str(random.SystemRandom().randrange(2 ** 32))]
    first = _outputs(spec, seeds[0], COMMANDS, True)
    assert all(rc == 0 for rc, _ in first.values())
    for seed in seeds[1:]:
        assert _outputs(spec, seed, COMMANDS, True) == first, f"PYTHONHASHSEED={seed}"


def test_half_angle_sums_in_flint_rationals_are_the_rings_rationals():
    """_accumulate sums in FLINT rationals; the expansions it reads are the memoised ones
    converted once, and the sums come back as the ring's rationals, zeros dropped."""
    from derive.simplify import trig
    exp = trig._full_expansion(2, 2)
    fq = trig._fmpq_terms(exp)
    assert trig._fmpq_terms(exp) is fq
    assert {k: sp.Rational(int(v.p), int(v.q)) for k, v in fq.items()} == \
        {k: sp.Rational(v) for k, v in exp.items()}
    out: dict = {}
    trig._accumulate(out, [0, 0, 0, 0], trig._to_fmpq(trig._QQ(3, 7)), [(0, 1, fq)])
    trig._accumulate(out, [0, 0, 0, 0], trig._to_fmpq(trig._QQ(-3, 7)), [(0, 1, fq)])
    trig._accumulate(out, [0, 0, 1, 0], trig._to_fmpq(trig._QQ(1, 3)), [(2, 3, fq)])
    back = trig._from_fmpq(out)
    want = {(0, 0, 1 + a, b): trig._QQ(1, 3) * c for (a, b), c in exp.items()}
    assert back == want and all(type(c) is type(trig._QQ(1)) for c in back.values())
