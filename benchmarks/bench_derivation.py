"""Symbolic derivation time: everything issue 2 derives, per robot (median of 3 fresh runs).

Targets: PUMA 560 with symbolic geometry under 1 s; a 7-joint arm under 2 s.
"""
from __future__ import annotations

import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from derive.kinematics.serial import SerialModel  # noqa: E402
from derive.spec.load import load_spec  # noqa: E402

TARGETS = {"puma560": 1.0, "puma560_craig": 1.0, "iiwa14": 2.0}


def derive_everything(path) -> None:
    """Every derivation, for a spec file path or a loaded spec (a URDF chain)."""
    model = SerialModel(load_spec(path) if isinstance(path, str) else path)
    model.fk
    model.link_poses()
    model.J
    model.jacobian("tool")
    for k in range(model.n + 1):
        model.jacobian(k)
    if model.n >= 6:
        try:
            model.jacobian(point="wrist")
        except ValueError:  # no spherical wrist (UR5, Panda)
            pass
    model.jacobian_dot()
    model.jacobian_dot_qdot()
    model.analytical_jacobian("zyz")
    model.analytical_jacobian("rpy")
    model.propagate_velocities()


def main() -> int:
    failed = False
    print(f"{'robot':<18}{'derivation (s)':>16}{'target (s)':>12}")
    for name in sorted(TARGETS) + ["stanford", "scara", "planar3r"]:
        path = str(ROOT / "robots" / f"{name}.yaml")
        times = []
        for _ in range(3):
            # sympy caches; clear so each run derives from scratch
            from sympy.core.cache import clear_cache
            clear_cache()
            t0 = time.perf_counter()
            derive_everything(path)
            times.append(time.perf_counter() - t0)
        t = statistics.median(times)
        target = TARGETS.get(name)
        flag = "" if target is None else ("ok" if t < target else "SLOW")
        failed |= flag == "SLOW"
        print(f"{name:<18}{t:>16.3f}{(f'{target:.1f}' if target else '-'):>12}  {flag}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
