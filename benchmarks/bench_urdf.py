"""URDF chains: load + every derivation of bench_derivation, per robot (median of 3 fresh
runs), with the size of J (sympy operation count). Real arms from example-robot-data when it is
installed: general float rotations (Kinova, xArm, Baxter) make J large, exact ones (UR5, Panda)
keep it as short as a DH table.
"""
from __future__ import annotations

import importlib.metadata
import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import sympy as sp  # noqa: E402
from sympy.core.cache import clear_cache  # noqa: E402

from bench_derivation import derive_everything  # noqa: E402
from derive.kinematics.serial import SerialModel  # noqa: E402
from derive.spec.urdf import load_urdf, read_urdf  # noqa: E402

SHIPPED = [("ur_description/urdf/ur5_robot.urdf", None, "tool0"),
           ("panda_description/urdf/panda.urdf", None, "panda_hand_tcp"),
           ("kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector"),
           ("xarm_description/urdf/xarm7.urdf", None, "link_eef"),
           ("baxter_description/urdf/baxter.urdf", "torso", "left_hand_link")]


def cases() -> list[tuple[str, str, str | None, str | None]]:
    out = [("robots/ur5.urdf", str(ROOT / "robots" / "ur5.urdf"), None, None)]
    try:
        dist = importlib.metadata.distribution("example-robot-data")
        erd = pathlib.Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
        out += [(rel.split("/")[-1], str(erd / rel), base, tip) for rel, base, tip in SHIPPED]
    except importlib.metadata.PackageNotFoundError:
        print("(example-robot-data not installed: robots/ur5.urdf only)")
    return out


def main() -> int:
    print(f"{'urdf':<22}{'joints':>7}{'ops(J)':>9}{'load (s)':>10}{'derivation (s)':>16}")
    for label, path, base, tip in cases():
        loads, runs = [], []
        for _ in range(3):
            clear_cache()
            t0 = time.perf_counter()
            spec = load_urdf(path, base, tip)
            t1 = time.perf_counter()
            derive_everything(spec)
            runs.append(time.perf_counter() - t1)
            loads.append(t1 - t0)
        ops = sp.count_ops(SerialModel(spec).J)
        print(f"{label:<22}{spec.n:>7}{ops:>9}{statistics.median(loads):>10.3f}"
              f"{statistics.median(runs):>16.3f}")
    reading_scales()
    return 0


def reading_scales() -> None:
    """Reading (parsing and validating the link tree) a long chain of fixed joints: linear
    in the links, so the CPU time per link stays flat from 1k to 100k links."""
    import tempfile
    print(f"\n{'links':>8}{'read (s CPU)':>14}{'us/link':>9}")
    with tempfile.TemporaryDirectory() as tmp:
        for n in (1_000, 10_000, 100_000):
            body = [f'<link name="l{i}"/>' for i in range(n)] + [
                f'<joint name="j{i}" type="{"revolute" if i == n // 2 else "fixed"}">'
                f'<parent link="l{i - 1}"/><child link="l{i}"/><origin xyz="0 0 0.{i % 97}"/>'
                '<axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>' for i in range(1, n)]
            path = pathlib.Path(tmp) / f"chain{n}.urdf"
            path.write_text('<robot name="chain">' + "\n".join(body) + "</robot>\n")
            t0 = time.process_time()
            read_urdf(str(path))
            dt = time.process_time() - t0
            print(f"{n:>8}{dt:>14.2f}{1e6 * dt / n:>9.1f}")


if __name__ == "__main__":
    sys.exit(main())
