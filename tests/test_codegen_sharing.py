"""The op-count optimiser (derive/codegen/dag.py, sharing.py): every strategy keeps every
value, its op count is the printed program's, and hash-consing shares what repeats."""
from __future__ import annotations

import math
import pathlib
import random

import pytest
import sympy as sp

from derive.codegen import sharing
from derive.codegen.build import build_unit
from derive.codegen.dag import Dag
from derive.codegen.opcount import count_ops
from derive.codegen.straightline import TrigTable, fold_numbers
from derive.codegen.unit import ExprFunction
from derive.spec.load import load_spec

ROBOTS = pathlib.Path(__file__).resolve().parents[1] / "robots"


def _evaluate(dag: Dag, roots, values: dict) -> list[float]:
    memo: dict[int, float] = {}

    def ev(n: int) -> float:
        if n not in memo:
            k, d = dag.kind[n], dag.data[n]
            if k == "sym":
                r = values[d]
            elif k == "num":
                r = float(d)
            elif k == "add":
                r = sum(s * ev(c) for c, s in d)
            elif k == "mul":
                r = math.prod(ev(c) ** e for c, e in d)
            elif k == "sqrt":
                r = math.sqrt(ev(d))
            elif k == "neg":
                r = -ev(d)
            else:
                r = abs(ev(d[1]))
            memo[n] = r
        return memo[n]
    return [s * ev(n) for n, s in roots]


def _function_exprs(spec_name: str, fn_name: str) -> list[sp.Expr]:
    """The function's outputs as the optimiser receives them (numbers folded, sin/cos
    named)."""
    unit = build_unit(load_spec(str(ROBOTS / f"{spec_name}.yaml")))
    fn = next(f for f in unit.functions if isinstance(f, ExprFunction) and f.name == fn_name)
    exprs = [fold_numbers(sp.sympify(e)) for _, M in fn.outputs for e in M]
    inputs = [s for arr in fn.inputs for s in arr.symbols]
    return TrigTable(inputs, "identity").replace(exprs)


@pytest.mark.parametrize("spec_name,fn_name", [
    ("puma560", "jacobian"), ("puma560", "analytical_jacobian_zyz"),
    ("planar3r_clik", "joint_torques"), ("spherical_wrist", "analytical_jacobian_zyz")])
def test_every_strategy_keeps_values_and_counts_as_printed(spec_name, fn_name):
    exprs = _function_exprs(spec_name, fn_name)
    dag = Dag()
    start = [dag.from_sympy(e) for e in exprs]
    symbols = sorted(set().union(*[e.free_symbols for e in exprs]), key=str)
    rng = random.Random(7)
    # sines and cosines are independent symbols here: the rewrites are identities in them
    values = {s: rng.uniform(0.2, 1.0) for s in symbols}
    reference = _evaluate(dag, start, values)
    for strategy in sharing.STRATEGIES:
        roots = sharing.optimise(dag, start, strategy)
        got = _evaluate(dag, roots, values)
        assert max(abs(a - b) / (1 + abs(b)) for a, b in zip(got, reference)) < 1e-12, strategy
        names, program = dag.to_sympy(roots, iter(sp.symbols("z0:2000", real=True)))
        printed = sum(count_ops(e).arithmetic for e in program)
        # the DAG's count is the printed one, up to one operation where sympy's evaluation
        # reshapes a product with Abs or a root (the headers quote the printed count)
        assert abs(printed - dag.cost(roots)) <= 1, strategy
        assert dag.cost(roots) <= dag.cost(start), strategy


def test_hash_consing_shares_repeats_and_signs():
    a, b, c = sp.symbols("a b c", real=True)
    dag = Dag()
    x = dag.from_sympy(a * (b - c))
    y = dag.from_sympy(a * (c - b))
    assert x[0] == y[0] and x[1] == -y[1]           # one node, opposite signs
    # a*b*c and a*b*c + a twice: one product node, shared
    r = [dag.from_sympy(a * b * c), dag.from_sympy(a * b * c + a)]
    names, program = dag.to_sympy(r, iter(sp.symbols("t0:9", real=True)))
    assert len(names) == 1 and sum(count_ops(e).arithmetic for e in program) == 3


def test_pairs_and_factors_are_found():
    a, b, c, d, e = sp.symbols("a b c d e", real=True)
    exprs = [a * b * c, a * b * d, a * c + a * d + e]
    dag = Dag()
    start = [dag.from_sympy(x) for x in exprs]
    best = min(dag.cost(sharing.optimise(dag, start, s)) for s in sharing.STRATEGIES)
    # a*b once (1), times c and d (2), a*(c + d) + e (3)
    assert dag.cost(start) == 8 and best == 6
