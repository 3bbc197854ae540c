"""`derive dh` and the singularities of 5-joint arms, on the example-robot-data URDFs.

For each arm: the time to find, write, reload and check its DH table (median of 3 runs from a
clear sympy cache), the FK deviation of the written spec, and how many of its values came out
exact. For the 5-joint SO-100/SO-101 chains: the time of the singularity analysis (6 x 5 J,
its six 5 x 5 minors and their common factors; target 10 s).
"""
from __future__ import annotations

import importlib.metadata
import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from derive.kinematics.dh_table import convert, is_float  # noqa: E402
from derive.kinematics.serial import SerialModel  # noqa: E402
from derive.analysis.singularities.determinant import analyse  # noqa: E402
from derive.spec.load import load_spec  # noqa: E402

ARMS = [("ur5 (robots/)", None, None, None),
        ("ur3", "ur_description/urdf/ur3_robot.urdf", "base_link", "ee_link"),
        ("ur5", "ur_description/urdf/ur5_robot.urdf", None, "tool0"),
        ("ur10", "ur_description/urdf/ur10_joint_limited_robot.urdf", None, "tool0"),
        ("panda", "panda_description/urdf/panda.urdf", None, "panda_hand_tcp"),
        ("jaco2", "kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector"),
        ("xarm7", "xarm_description/urdf/xarm7.urdf", None, "link_eef"),
        ("z1", "z1_description/urdf/z1.urdf", None, "gripperStator"),
        ("so100", "so_arm_description/urdf/so100.urdf", None, "gripper"),
        ("so101", "so_arm_description/urdf/so101.urdf", None, "gripper_frame_link")]
TALL = ("so100", "so101")


def _erd() -> pathlib.Path | None:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    return pathlib.Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))


def _median(f, runs: int = 3):
    from sympy.core.cache import clear_cache
    times, out = [], None
    for _ in range(runs):
        clear_cache()
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def main() -> int:
    erd = _erd()
    print(f"{'arm':<15}{'joints':>7}{'dh (s)':>9}{'FK dev (m)':>12}{'exact values':>14}"
          f"{'singularities (s)':>19}")
    slow = False
    for name, rel, base, tip in ARMS:
        if rel is None:
            path = str(ROOT / "robots" / "ur5.urdf")
        elif erd is None:
            continue
        else:
            path = str(erd / rel)
        spec = load_spec(path, base_link=base, tip_link=tip)
        model = SerialModel(spec, numeric_geometry=True)
        t, conv = _median(lambda: convert(model, "standard", name="bench", source=path))
        values = [v for r in conv.table.rows for v in (r.theta, r.d, r.a, r.alpha)]
        exact = sum(not is_float(v) for v in values)
        tall = ""
        if name in TALL:
            t_s, result = _median(lambda: analyse(SerialModel(spec)), runs=1)
            tall = f"{t_s:.2f} ({len(result.rows)}x{spec.n})"
            slow |= t_s > 10
        print(f"{name:<15}{spec.n:>7}{t:>9.2f}{conv.position_error:>12.1e}"
              f"{f'{exact}/{len(values)}':>14}{tall:>19}")
    return 1 if slow else 0


if __name__ == "__main__":
    raise SystemExit(main())
