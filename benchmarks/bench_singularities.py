"""Singularity analysis time (median of 3 runs from a clear sympy cache).

Targets: PUMA 560 factored determinant under 1 s (symbolic and numeric geometry, both DH
conventions); the 7-joint iiwa14's maximal minors under 10 s. ``--baseline`` also times plain
sympy on the same PUMA Jacobian (det, trigsimp, factor), stopped after a time limit.
"""
from __future__ import annotations

import argparse
import multiprocessing
import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from derive.kinematics.serial import SerialModel  # noqa: E402
from derive.analysis.singularities.conditions import explain  # noqa: E402
from derive.analysis.singularities.determinant import analyse  # noqa: E402
from derive.spec.load import load_spec  # noqa: E402

CASES = [  # (robot, numeric geometry, target seconds for the factored determinant / minors)
    ("puma560", False, 1.0), ("puma560", True, 1.0), ("puma560_craig", False, 1.0),
    ("puma560_craig", True, 1.0), ("stanford", False, None), ("iiwa14", False, 10.0),
    ("iiwa14", True, 10.0)]


def _median(f, runs: int = 3) -> tuple[float, object]:
    from sympy.core.cache import clear_cache
    times, out = [], None
    for _ in range(runs):
        clear_cache()
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def _model(name: str, numeric: bool) -> SerialModel:
    return SerialModel(load_spec(str(ROOT / "robots" / f"{name}.yaml")), numeric_geometry=numeric)


def _baseline(name: str, numeric: bool) -> None:
    import sympy as sp
    J = _model(name, numeric).jacobian("base", "wrist")
    sp.factor(sp.trigsimp(sp.expand(J.det(method="berkowitz"))))


def baseline(name: str, numeric: bool, limit: float) -> str:
    proc = multiprocessing.Process(target=_baseline, args=(name, numeric))
    t0 = time.perf_counter()
    proc.start()
    proc.join(limit)
    if proc.is_alive():
        proc.terminate()
        proc.join()
        return f"> {limit:.0f}"
    return f"{time.perf_counter() - t0:.1f}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--baseline", action="store_true",
                        help="also time plain sympy on the PUMA 560 (slow)")
    parser.add_argument("--limit", type=float, default=120.0,
                        help="seconds before the baseline is stopped")
    args = parser.parse_args()
    failed = False
    print(f"{'robot':<15}{'geometry':>10}{'factored det (s)':>18}{'+ explained (s)':>17}"
          f"{'target (s)':>12}")
    for name, numeric, target in CASES:
        t_det, result = _median(lambda: analyse(_model(name, numeric)))
        t_all, _ = _median(lambda: explain(analyse(_model(name, numeric))))
        flag = "" if target is None else ("ok" if t_det < target else "SLOW")
        failed |= flag == "SLOW"
        geometry = "numeric" if numeric else "symbolic"
        print(f"{name:<15}{geometry:>10}{t_det:>18.3f}{t_all:>17.3f}"
              f"{(f'{target:.0f}' if target else '-'):>12}  {flag}")
    if args.baseline:
        for numeric in (False, True):
            print(f"plain sympy (det, trigsimp, factor) on puma560, "
                  f"{'numeric' if numeric else 'symbolic'} geometry: "
                  f"{baseline('puma560', numeric, args.limit)} s")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
