"""``derive jacobian`` and ``derive fk``: the symbolic Jacobian and forward kinematics."""
from __future__ import annotations

import argparse

from derive import budget
from derive.cli.common import add_common, frame_arg, loaded, point_arg


def joint_label(joint) -> str:
    """": shoulder_pan_joint" for joints that have names (URDF), else nothing."""
    name = getattr(joint, "name", None)
    return f": {name}" if name else ""


def names_json(spec) -> dict:
    """{"joint_names": [...]} for chains whose joints have names (URDF), else nothing."""
    names = [getattr(j, "name", None) for j in spec.joints]
    return {"joint_names": names} if all(names) else {}


def cmd_jacobian(args: argparse.Namespace) -> int:
    from derive.kinematics.serial import ROWS
    from derive.printing import render
    from derive.spec.urdf import recognition_json, recognition_lines
    robot = loaded(args)
    model, spec = robot.serial, robot.spec
    with budget.stage("deriving the Jacobian"):
        J = robot.jacobian(args.frame, args.point)
    point = args.point if isinstance(args.point, str) else f"origin of frame {args.point}"
    if args.format == "json":
        print(render.dumps({
            "name": spec.name, "joints": [str(q) for q in model.q], **names_json(spec),
            "parameters": render.parameters_json(spec.parameters),
            "frame": args.frame, "point": args.point, "rows": list(ROWS),
            "matrix": render.matrix_json(J), **recognition_json(spec)}))
    elif args.format == "latex":
        print("".join(f"% {line}\n" for line in recognition_lines(spec)), end="")
        print(render.matrix_latex(J, model.q, "J"))
    else:
        print(f"{spec.name}: geometric Jacobian J ({J.rows}x{J.cols}), twist [v; w], linear "
              "rows first")
        print(f"frame: {args.frame}   point: {point}   convention: {spec.convention}")
        for line in recognition_lines(spec):
            print(line)
        print("notation: s1 = sin(q1), c23 = cos(q2 + q3)\n")
        cols = [f"column {i + 1} (q{i + 1}{joint_label(j)}, {j.type})"
                for i, j in enumerate(spec.joints)]
        print(render.matrix_text(J, model.q, ROWS, cols))
    return 0


def cmd_fk(args: argparse.Namespace) -> int:
    from derive.printing import notation, render
    from derive.spec.urdf import recognition_json, recognition_lines
    robot = loaded(args)
    model, spec = robot.serial, robot.spec
    with budget.stage("deriving the pose"):
        T = robot.fk(args.frame, "base")
    if args.format == "json":
        print(render.dumps({
            "name": spec.name, "joints": [str(q) for q in model.q], **names_json(spec),
            "parameters": render.parameters_json(spec.parameters),
            "frame": args.frame, "wrt": "base", "matrix": render.matrix_json(T),
            **recognition_json(spec)}))
    elif args.format == "latex":
        print("".join(f"% {line}\n" for line in recognition_lines(spec)), end="")
        print(render.matrix_latex(T, model.q, "T"))
    else:
        print(f"{spec.name}: pose of frame {args.frame} in the base frame (4x4 homogeneous)")
        for line in recognition_lines(spec):
            print(line)
        print("notation: s1 = sin(q1), c23 = cos(q2 + q3)\n")
        names = ["R11", "R12", "R13", "px", "R21", "R22", "R23", "py",
                 "R31", "R32", "R33", "pz"]
        for r in range(3):
            for c in range(4):
                print(f"  {names[4 * r + c]:<3} = {notation.text(T[r, c], model.q)}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("jacobian", help="print the symbolic geometric Jacobian [v; w]")
    add_common(p)
    p.add_argument("--frame", type=frame_arg, default="base",
                   help="frame both parts are expressed in: base, tool or link N")
    p.add_argument("--point", type=point_arg, default="tool",
                   help="reference point of v: tool, wrist (centre) or origin of link N")
    p.set_defaults(handler=cmd_jacobian)

    p = sub.add_parser("fk", help="print the symbolic tool pose (forward kinematics)")
    add_common(p)
    p.add_argument("--frame", type=frame_arg, default="tool",
                   help="frame whose pose to print: tool (default) or link N")
    p.set_defaults(handler=cmd_fk)
