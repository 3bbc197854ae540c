"""URDF chains of real arms: what recognition snaps, how large J is, and how long the
singularity analysis and code generation take (figures, not pass/fail tests).

Every serial arm example-robot-data ships (UR3/5/10, Panda, JACO2, xArm7, Z1, SO-100, SO-101,
the arms of Baxter, Talos and TIAGo) plus robots/ur5.urdf, and two vendor arms beyond issue
12's list (PR2's and TIAGo Pro's left arms), each with derive's default recognition
(derive.spec.snap). Columns:

- snaps: values recognised; rep: every snap reported (the text note's count and largest
  change and the JSON ``snapped`` list agree with the recognition's record: "ok");
  dev: the printed bound on how far any link frame moves (m, rad);
- J/joint: characters of ``derive jacobian --format json``'s matrix per joint (target 2,000);
- ops(J) and, where a published DH table of the same robot is in benchmarks/dh_tables/, the
  ratio to that table's ops(J) (target at most 1.5);
- sing: ``derive singularities`` (analyse and explain): det J of a 6-joint arm, the maximal
  minors of a 7-joint arm, the row-subset minors of a 5-joint one; CPU seconds (target 10,
  and 5 for the Panda's minors, issue 13), with the number of factors and how many got a label;
- dh: ``derive dh``'s standard table written as a spec, loaded back, and its FK compared with
  the URDF chain's at 20 random configurations (largest position error, m; "none" with the
  reason's start when the chain has no DH table);
- gen: ``derive generate`` of a ``kind: urdf`` spec (C and Python), CPU seconds (target 10).

CPU seconds (time.process_time) are given because the machine may be shared (the load average
is printed first); wall seconds on an idle machine are about the same. ``--quick`` skips code
generation; ``--only LABEL[,LABEL]`` runs those arms.
"""
from __future__ import annotations

import importlib.metadata
import json
import os
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import sympy as sp  # noqa: E402
from sympy.core.cache import clear_cache  # noqa: E402

from derive.analysis.singularities.conditions import explain  # noqa: E402
from derive.analysis.singularities.determinant import analyse  # noqa: E402
from derive.codegen.generate import render_spec  # noqa: E402
from derive.codegen.options import Options  # noqa: E402
from derive.kinematics.serial import SerialModel  # noqa: E402
from derive.printing import render  # noqa: E402
from derive.spec.load import load_spec  # noqa: E402
from derive.spec.urdf import load_urdf, read_urdf  # noqa: E402

DH = ROOT / "benchmarks" / "dh_tables"
# (label, file under example-robot-data's robots/, base link or None, tip link, DH table)
ARMS = [
    ("UR3", "ur_description/urdf/ur3_robot.urdf", "base_link", "ee_link", "ur3"),
    ("UR5", "ur_description/urdf/ur5_robot.urdf", None, "tool0", "ur5"),
    ("UR10", "ur_description/urdf/ur10_robot.urdf", None, "tool0", "ur10"),
    ("Panda", "panda_description/urdf/panda.urdf", None, "panda_hand_tcp", "panda"),
    ("JACO2", "kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector", None),
    ("xArm7", "xarm_description/urdf/xarm7.urdf", None, "link_eef", "xarm7"),
    ("Z1", "z1_description/urdf/z1.urdf", None, "gripperStator", None),
    ("SO-100", "so_arm_description/urdf/so100.urdf", None, "jaw", None),
    ("SO-101", "so_arm_description/urdf/so101.urdf", "base_link", "gripper_frame_link", None),
    ("Baxter left", "baxter_description/urdf/baxter.urdf", "torso", "left_hand_link", None),
    ("Talos left", "talos_data/robots/talos_left_arm.urdf", None, "gripper_left_base_link",
     None),
    ("TIAGo arm", "tiago_description/robots/tiago_no_hand.urdf", "torso_lift_link",
     "arm_tool_link", None),
    # other vendors' arms, beyond issue 12's list
    ("PR2 left", "pr2_description/urdf/pr2.urdf", "torso_lift_link", "l_wrist_roll_link",
     None),
]
# run only when named with --only: TIAGo Pro's left arm writes pi as 3.14 (0.0016 rad off,
# past the default tolerance) and mounts the arm at -118.5 and -70 deg, so its J is
# 9,000 chars per joint and its minors take minutes (README, URDF input)
EXTRA = [
    ("TIAGoPro L", "tiago_pro_description/robots/tiago_pro.urdf", "torso_lift_link",
     "arm_left_7_link", None),
]


def robots_dir() -> pathlib.Path | None:
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    path = pathlib.Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    return path if path.is_dir() else None


def cpu(f):
    clear_cache()
    t0 = time.process_time()
    out = f()
    return out, time.process_time() - t0


def row(label: str, path: str, base, tip, dh, generate: bool) -> str:
    spec, _ = cpu(lambda: load_urdf(path, base, tip))
    dev = spec.deviation
    model = SerialModel(spec)
    J = model.J
    chars = len(json.dumps(render.matrix_json(J)))
    ops = sp.count_ops(J)
    ratio = "-"
    if dh:
        dh_ops = sp.count_ops(SerialModel(load_spec(str(DH / f"{dh}.yaml")),
                                          numeric_geometry=True).J)
        ratio = f"{ops / dh_ops:.2f}"

    def singularities():
        result = analyse(SerialModel(spec), None)
        conds = explain(result)
        minors = [explain(result, m) for m in result.minors]
        everything = conds + [c for cs in minors for c in cs]
        kind = "tall" if result.tall else "minors" if result.redundant else "det"
        return len(everything), sum(1 for c in everything if c.label), kind
    (factors, labelled, kind), t_sing = cpu(singularities)
    gen = "-"
    if generate:
        with tempfile.TemporaryDirectory() as tmp:
            yaml = pathlib.Path(tmp) / "arm.yaml"
            yaml.write_text(f"name: arm\nkind: urdf\nurdf: {path}\n"
                            + (f"base_link: {base}\n" if base else "")
                            + (f"tip_link: {tip}\n" if tip else ""))
            _, t_gen = cpu(lambda: render_spec(str(yaml), Options(), ("c", "python")))
        gen = f"{t_gen:.1f}"
    bound = "-" if dev is None else f"{dev.bound_position:.1e} m {dev.bound_orientation:.1e}"
    return (f"{label:<12}{spec.n:>3}{len(spec.snaps):>6} {reported(spec):<4} {bound:<20}"
            f"{chars // spec.n:>8}{ops:>7}{ratio:>6}{t_sing:>8.1f} {kind:<7}"
            f"{labelled:>2}/{factors:<3}{dh_fk(spec):>9}{gen:>7}")


def reported(spec) -> str:
    """'ok' when the text note and the JSON list report every snap the recognition made."""
    import re

    from derive.spec.urdf import recognition_json, recognition_lines
    text = " ".join(recognition_lines(spec))
    doc = recognition_json(spec)
    n = len(spec.snaps)
    if n == 0:
        return "ok" if doc.get("snapped") == [] else "BAD"
    m = re.search(r"snapped (\d+) values?", text)
    ok = (m is not None and int(m.group(1)) == n and "largest change" in text
          and len(doc.get("snapped", [])) == n
          and all({"line", "field", "written", "used"} <= set(e) for e in doc["snapped"]))
    return "ok" if ok else "BAD"


def dh_fk(spec) -> str:
    """FK of ``derive dh``'s table, written and loaded back, against the URDF chain's."""
    import numpy as np

    from derive.errors import SpecError
    from derive.kinematics.dh_table import convert
    from derive.kinematics.numeric import Program
    model = SerialModel(spec, numeric_geometry=True)
    try:
        conv = convert(model, "standard", name="arm_dh", source=spec.path or "")
    except SpecError:
        return "none"
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "arm_dh.yaml"
        path.write_text(conv.yaml)
        dh = SerialModel(load_spec(str(path)), numeric_geometry=True)
    a = Program(list(model.fk[:3, :]), model.q)
    b = Program(list(dh.fk[:3, :]), dh.q)
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, spec.n)
        x, y = np.asarray(a.run(q), float), np.asarray(b.run(q), float)
        worst = max(worst, float(np.abs(x - y).max()))
    return f"{worst:.0e}"


def main() -> int:
    generate = "--quick" not in sys.argv
    only = sys.argv[sys.argv.index("--only") + 1].split(",") if "--only" in sys.argv else None
    erd = robots_dir()
    print(f"load average {os.getloadavg()[0]:.1f} (2 cores); CPU seconds")
    print(f"{'arm':<12}{'n':>3}{'snaps':>6} {'rep':<4} {'dev (m, rad)':<20}{'J/joint':>8}"
          f"{'ops(J)':>7}{'/DH':>6}{'sing s':>8} {'of':<7}{'lab':>6}{'dh FK':>9}{'gen s':>7}",
          flush=True)
    if only is None:
        print(row("robots/ur5", str(ROOT / "robots" / "ur5.urdf"), None, None, "ur5",
                  generate), flush=True)
    if erd is None:
        print("(example-robot-data is not installed: robots/ur5.urdf only)")
        reading_scales()
        return 0
    for label, rel, base, tip, dh in ARMS + EXTRA:
        if (only is None and (label, rel, base, tip, dh) in ARMS) or (only and label in only):
            print(row(label, str(erd / rel), base, tip, dh, generate), flush=True)
    if only is None:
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
