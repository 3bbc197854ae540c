"""Closed chains: symbolic derivation time per mechanism (median of 3 runs from a clear sympy
cache) and the numeric direct kinematics and J_eq of the model side (numpy), per call.

Derivation covers eta, K, K*, J, J*, det K* factored, the symbolic J_eq where m <= 3, the
gain / loss / constraint conditions of `derive singularities`. No targets: figures only.
"""
from __future__ import annotations

import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


from derive.analysis.singularities import closed as singularities
from derive.kinematics import closed_solve as solve  # noqa: E402
from derive.kinematics.closed import ClosedChainModel  # noqa: E402
from derive.spec.load import load_spec  # noqa: E402

ROBOTS = ("four_bar", "five_bar", "rps3", "delta", "planar_3rrr", "stewart_gough")


def derive_everything(path: str) -> ClosedChainModel:
    m = ClosedChainModel(load_spec(path))
    m.K, m.Kstar, m.J, m.Jstar, m.det_Kstar, m.det_K
    if m.Jeq_symbolic is not None:
        m.Jeq_display
    rows = singularities.default_rows(m)
    singularities.gain_condition(m)
    singularities.loss_condition(m, rows)
    singularities.constraint_condition(m)
    return m


def per_call(f, repeat: int = 200) -> float:
    t0 = time.perf_counter()
    for _ in range(repeat):
        f()
    return (time.perf_counter() - t0) / repeat


def main() -> int:
    from sympy.core.cache import clear_cache
    print(f"{'mechanism':<16}{'n':>3}{'m':>3}{'derivation (s)':>16}{'solve_passive (us)':>20}"
          f"{'jacobian_eq (us)':>18}")
    for name in ROBOTS:
        path = str(ROOT / "robots" / f"{name}.yaml")
        times = []
        for _ in range(3):
            clear_cache()
            t0 = time.perf_counter()
            m = derive_everything(path)
            times.append(time.perf_counter() - t0)
        theta, phi = solve.home_configuration(m)
        guess = phi + 0.01
        t_solve = per_call(lambda: solve.solve_passive(m, theta, guess))
        t_jeq = per_call(lambda: solve.jacobian_eq(m, theta, phi))
        print(f"{name:<16}{m.n:>3}{m.m:>3}{statistics.median(times):>16.2f}"
              f"{t_solve * 1e6:>20.0f}{t_jeq * 1e6:>18.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
