"""Statics, manipulability and report timings (figures, not pass/fail tests).

Per robot, median of 3 runs from a clear sympy cache: tau = J^T gamma, the inward recursion
(both symbolic, geometry kept symbolic), symbolic isotropy (arms up to 4 joints) and a whole
`derive report` build (figures and typesetting included, files not written).
"""
from __future__ import annotations

import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from sympy.core.cache import clear_cache  # noqa: E402

from derive.analysis.manipulability import MAX_ISOTROPY_JOINTS, isotropy  # noqa: E402
from derive.report import build_report, render_report  # noqa: E402
from derive.kinematics.serial import SerialModel  # noqa: E402
from derive.spec.load import load_spec  # noqa: E402
from derive.analysis.statics import joint_torques, joint_torques_by_recursion  # noqa: E402

ROBOTS = ["planar2r", "planar3r", "anthropomorphic", "puma560", "iiwa14"]


def timed(f, runs: int = 3) -> float:
    times = []
    for _ in range(runs):
        clear_cache()
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> int:
    print(f"{'robot':<18}{'J^T gamma (s)':>14}{'recursion (s)':>15}{'isotropy (s)':>14}"
          f"{'report (s)':>12}")
    for name in ROBOTS:
        path = str(ROOT / "robots" / f"{name}.yaml")
        spec = load_spec(path)
        t_jt = timed(lambda: joint_torques(SerialModel(spec)))
        t_rec = timed(lambda: joint_torques_by_recursion(SerialModel(spec)))
        t_iso = (timed(lambda: isotropy(SerialModel(spec), "linear"))
                 if spec.n <= MAX_ISOTROPY_JOINTS else float("nan"))
        t_rep = timed(lambda: render_report(build_report(path, progress=False)), runs=1)
        print(f"{name:<18}{t_jt:>14.3f}{t_rec:>15.3f}{t_iso:>14.3f}{t_rep:>12.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
