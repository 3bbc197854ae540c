"""Benchmark (not a test): how the op-count optimiser's work grows with the expression DAG.

    python benchmarks/bench_optimiser.py [--set robots,dh] [--calls]

Every function of every spec of the set is lowered as ``derive generate`` lowers it (one DAG
per function family, every strategy), and each optimiser call (``straightline._optimised``)
is measured: the live nodes of its input DAG (the function's outputs after CSE), the work of
the factoring search (terms of the sums it factors: ``sharing.WORK``), and its CPU time.
Printed per spec: calls, input nodes, work and CPU s, work per node and CPU ms per 100
nodes; then, over all calls with at least 50 nodes, the slope of log(work) and of log(CPU)
against log(nodes) (1 means linear) and the calls with the most work per node. ``--calls``
prints every call.
"""
from __future__ import annotations

import argparse
import math
from collections.abc import Iterator
from contextlib import contextmanager
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))


def slope(points: list[tuple[float, float]]) -> float:
    """Least-squares slope of log y against log x."""
    xs = [math.log(x) for x, _ in points]
    ys = [math.log(max(y, 1e-9)) for _, y in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx else float("nan")


@contextmanager
def recorded() -> Iterator[list[tuple[int, int, int, float]]]:
    """Every optimiser call (``straightline._optimised``) while the block runs, as (exprs,
    input nodes, work, CPU s): the live nodes of its input DAG (the outputs after CSE, made
    before the call so that the call finds them), the terms of the sums the factoring search
    factored (``sharing.WORK``) and the call's CPU time."""
    from derive.codegen import sharing, straightline
    plain = straightline._optimised
    calls: list[tuple[int, int, int, float]] = []

    def measured(exprs, strategies, dag=None):
        d = straightline.Dag() if dag is None else dag
        nodes = len(d.live([d.from_sympy(e) for e in exprs])[0])
        before = sum(sharing.WORK.values())
        t0 = time.process_time()
        got = plain(exprs, strategies, d)
        calls.append((len(exprs), nodes, sum(sharing.WORK.values()) - before,
                      time.process_time() - t0))
        return got

    straightline._optimised = measured
    try:
        yield calls
    finally:
        straightline._optimised = plain


# the Sawyer-class arm's joint offsets d (m), then two more for 8 and 9 joints
SCALING_D = (0.317, 0.1925, 0.4, 0.1685, 0.4, 0.1363, 0.13375, 0.21, 0.17)
SCALING_FUNCTIONS = ("fk", "jacobian", "jacobian_tool", "jacobian_dot_qdot", "jacobian_dot")


def scaling_spec(n: int) -> str:
    """A standard DH table of ``n`` revolute joints: a1 = 0.081, d from SCALING_D, alpha =
    -pi/2 on every joint but the last."""
    lines = [f"name: offsets{n}", "convention: standard", "joints:"]
    for i in range(n):
        alpha = "-pi/2" if i < n - 1 else "0"
        lines.append(f"  - {{type: revolute, a: {0.081 if i == 0 else 0}, alpha: {alpha}, "
                     f"d: {SCALING_D[i]}}}")
    return "\n".join(lines) + "\n"


def scaling(tmp: pathlib.Path) -> None:
    """The scaling table (module docstring)."""
    from sympy.core.cache import clear_cache

    from derive.codegen import straightline
    from derive.codegen.build import model_for
    from derive.codegen.emit import lowered
    from derive.codegen.providers import ik, serial_kinematics
    from derive.spec.load import load_spec
    rows: dict[str, list[tuple[int, int, int, float, int]]] = {}   # n, nodes, work, CPU, ops
    print(f"\nscaling: {'function':<18} {'joints':>6} {'nodes':>6} {'work':>7} "
          f"{'CPU s':>6} {'ms/100 nodes':>12} {'ops':>5}")
    for n in range(3, len(SCALING_D) + 1):
        path = tmp / f"offsets{n}.yaml"
        path.write_text(scaling_spec(n))
        clear_cache()
        model = model_for(load_spec(str(path)))
        # only the providers of these functions: the singularity analysis of a 9-joint arm
        # would be most of the run
        fns = {f.name: f for p in (serial_kinematics, ik) for f in p.functions(model)}
        for fn in [fns[name] for name in SCALING_FUNCTIONS]:
            times = []
            for _ in range(3):
                with recorded() as seen:
                    t0 = time.process_time()
                    program = straightline.lower(lowered(fn))
                    times.append(time.process_time() - t0)
            cpu = sorted(times)[1]
            nodes = sum(c[1] for c in seen)
            work = sum(c[2] for c in seen)
            ops = program.ops.arithmetic
            rows.setdefault(fn.name, []).append((n, nodes, work, cpu, ops))
            print(f"scaling: {fn.name:<18} {n:>6} {nodes:>6} {work:>7} {cpu:>6.3f} "
                  f"{100e3 * cpu / nodes:>12.2f} {ops:>5}", flush=True)
    print("scaling, 5 to 9 joints: slope of log(CPU) and of log(work) on log(input nodes)")
    for name, got in rows.items():
        big = [r for r in got if r[0] >= 5]
        print(f"  {name:<18} CPU {slope([(r[1], r[3]) for r in big]):.2f}, work "
              f"{slope([(r[1], r[2]) for r in big]):.2f}; nodes {big[0][1]} -> {big[-1][1]}, "
              f"ops {big[0][4]} -> {big[-1][4]}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", default="robots,dh")
    ap.add_argument("--calls", action="store_true")
    ap.add_argument("--scaling-only", action="store_true")
    args = ap.parse_args()
    if args.scaling_only:
        with tempfile.TemporaryDirectory() as tmp:
            scaling(pathlib.Path(tmp))
        return 0
    import opcounts
    from sympy.core.cache import clear_cache
    calls: list[tuple[str, int, int, int, float]] = []   # spec, exprs, nodes, work, CPU s
    print(f"{'spec':<22} {'calls':>5} {'nodes':>7} {'work':>8} {'CPU s':>6} "
          f"{'work/node':>9} {'ms/100 nodes':>12}")
    with tempfile.TemporaryDirectory() as tmp:
        for label, path, runtime in opcounts.specs(set(args.set.split(",")), pathlib.Path(tmp)):
            clear_cache()
            with recorded() as got:
                opcounts.lowered_counts(path, runtime)
            mine = [(label, *c) for c in got]
            if not mine:
                continue
            calls += mine
            n = sum(c[2] for c in mine)
            w = sum(c[3] for c in mine)
            t = sum(c[4] for c in mine)
            print(f"{label:<22} {len(mine):>5} {n:>7} {w:>8} {t:>6.2f} {w / n:>9.2f} "
                  f"{100e3 * t / n:>12.2f}", flush=True)
    if args.calls:
        for c in calls:
            print(f"  {c[0]:<22} {c[1]:>3} exprs {c[2]:>6} nodes {c[3]:>7} work "
                  f"{c[4]:6.3f} s")
    big = [c for c in calls if c[2] >= 50]
    n = sum(c[2] for c in calls)
    w = sum(c[3] for c in calls)
    t = sum(c[4] for c in calls)
    print(f"all: {len(calls)} calls, {n} nodes, work {w} ({w / n:.2f} per node), "
          f"{t:.2f} CPU s ({100e3 * t / n:.2f} ms per 100 nodes)")
    if len(big) >= 2:
        print(f"calls of 50 nodes or more ({len(big)}): slope of log(work) on log(nodes) "
              f"{slope([(c[2], c[3]) for c in big]):.2f}, of log(CPU) "
              f"{slope([(c[2], c[4]) for c in big]):.2f} (1 = linear)")
        print("most work per node:")
        for c in sorted(big, key=lambda c: -c[3] / c[2])[:5]:
            print(f"  {c[0]:<22} {c[1]:>3} exprs {c[2]:>6} nodes {c[3]:>7} work "
                  f"({c[3] / c[2]:.1f} per node) {c[4]:.2f} s")
    with tempfile.TemporaryDirectory() as tmp:
        scaling(pathlib.Path(tmp))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
