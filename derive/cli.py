"""The ``derive`` command line: one subcommand per capability.

Exit codes: 0 ok, 1 verification failure, 2 bad input or usage.
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence

from .errors import SpecError, VerificationError

Handler = Callable[[argparse.Namespace], int]


def _frame(text: str) -> str | int:
    if text in ("base", "tool"):
        return text
    if text.isdigit():
        return int(text)
    raise argparse.ArgumentTypeError(f"frame must be base, tool or a link number, got {text!r}")


def _point(text: str) -> str | int:
    if text in ("tool", "wrist"):
        return text
    if text.isdigit():
        return int(text)
    raise argparse.ArgumentTypeError(f"point must be tool, wrist or a link number, got {text!r}")


def _serial(args: argparse.Namespace):
    from .model import load_serial_model
    return load_serial_model(args.spec, numeric=getattr(args, "numeric", False),
                             base_link=getattr(args, "base", None),
                             tip_link=getattr(args, "tip", None), snap=recognition(args))


def _tolerance(text: str):
    from .snap import parse_tolerance
    try:
        return parse_tolerance(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_recognition(p: argparse.ArgumentParser) -> None:
    """``--snap TOL`` and ``--exact-input``: how URDF geometry is recognised (derive.snap)."""
    from .snap import DEFAULT_ANGLE, DEFAULT_LENGTH
    g = p.add_mutually_exclusive_group()
    g.add_argument("--snap", metavar="ANGLE[,LENGTH]", type=_tolerance, default=None,
                   help="URDF input: take angles within ANGLE rad of a multiple of pi/12, "
                   "axes within ANGLE of an exact direction and lengths below LENGTH m as "
                   f"exact (default {DEFAULT_ANGLE:g},{DEFAULT_LENGTH:g}); every change is "
                   "reported")
    g.add_argument("--exact-input", action="store_true",
                   help="URDF input: use every number exactly as the file writes it")


def recognition(args: argparse.Namespace):
    """The ``snap`` argument of load_spec from --snap / --exact-input."""
    from .spec import SPEC_SNAP
    if getattr(args, "exact_input", False):
        return None
    snap = getattr(args, "snap", None)
    return SPEC_SNAP if snap is None else snap


def _joint_name(joint) -> str:
    """": shoulder_pan_joint" for joints that have names (URDF), else nothing."""
    name = getattr(joint, "name", None)
    return f": {name}" if name else ""


def _names_json(spec) -> dict:
    """{"joint_names": [...]} for chains whose joints have names (URDF), else nothing."""
    names = [getattr(j, "name", None) for j in spec.joints]
    return {"joint_names": names} if all(names) else {}


def cmd_jacobian(args: argparse.Namespace) -> int:
    from . import render
    from .serial import ROWS
    from .urdf import recognition_json, recognition_lines
    model = _serial(args)
    spec = model.spec
    try:
        J = model.jacobian(args.frame, args.point)
    except ValueError as exc:
        raise SpecError(str(exc), file=spec.path) from None
    point = args.point if isinstance(args.point, str) else f"origin of frame {args.point}"
    if args.format == "json":
        print(render.dumps({
            "name": spec.name, "joints": [str(q) for q in model.q], **_names_json(spec),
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
        print("\n".join(recognition_lines(spec)), end="\n" if recognition_lines(spec) else "")
        print("notation: s1 = sin(q1), c23 = cos(q2 + q3)\n")
        cols = [f"column {i + 1} (q{i + 1}{_joint_name(j)}, {j.type})"
                for i, j in enumerate(spec.joints)]
        print(render.matrix_text(J, model.q, ROWS, cols))
    return 0


def cmd_fk(args: argparse.Namespace) -> int:
    from . import notation, render
    from .urdf import recognition_json, recognition_lines
    model = _serial(args)
    spec = model.spec
    try:
        T = model.pose(args.frame, "base")
    except ValueError as exc:
        raise SpecError(str(exc), file=spec.path) from None
    if args.format == "json":
        print(render.dumps({
            "name": spec.name, "joints": [str(q) for q in model.q], **_names_json(spec),
            "parameters": render.parameters_json(spec.parameters),
            "frame": args.frame, "wrt": "base", "matrix": render.matrix_json(T),
            **recognition_json(spec)}))
    elif args.format == "latex":
        print("".join(f"% {line}\n" for line in recognition_lines(spec)), end="")
        print(render.matrix_latex(T, model.q, "T"))
    else:
        print(f"{spec.name}: pose of frame {args.frame} in the base frame (4x4 homogeneous)")
        print("\n".join(recognition_lines(spec)), end="\n" if recognition_lines(spec) else "")
        print("notation: s1 = sin(q1), c23 = cos(q2 + q3)\n")
        names = ["R11", "R12", "R13", "px", "R21", "R22", "R23", "py",
                 "R31", "R32", "R33", "pz"]
        for r in range(3):
            for c in range(4):
                print(f"  {names[4 * r + c]:<3} = {notation.text(T[r, c], model.q)}")
    return 0


def _add_common(p: argparse.ArgumentParser, formats: bool = True) -> None:
    p.add_argument("spec", help="robot spec file (robots/<name>.yaml) or a .urdf file")
    if formats:
        p.add_argument("--format", choices=("text", "latex", "json"), default="text")
    p.add_argument("--numeric", action="store_true",
                   help="substitute the parameters' default values")
    p.add_argument("--base", metavar="LINK", help="URDF input: first link of the chain "
                   "(default: the root link)")
    p.add_argument("--tip", metavar="LINK", help="URDF input: last link of the chain, the tool "
                   "frame (default: the one leaf below the base)")
    add_recognition(p)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="derive",
        description="Symbolic velocity kinematics and code generation for manipulators.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("jacobian", help="print the symbolic geometric Jacobian [v; w]")
    _add_common(p)
    p.add_argument("--frame", type=_frame, default="base",
                   help="frame both parts are expressed in: base, tool or link N")
    p.add_argument("--point", type=_point, default="tool",
                   help="reference point of v: tool, wrist (centre) or origin of link N")
    p.set_defaults(handler=cmd_jacobian)

    p = sub.add_parser("fk", help="print the symbolic tool pose (forward kinematics)")
    _add_common(p)
    p.add_argument("--frame", type=_frame, default="tool",
                   help="frame whose pose to print: tool (default) or link N")
    p.set_defaults(handler=cmd_fk)

    for register in _registrations():
        register(sub)
    return parser


def _registrations() -> list[Callable[[argparse._SubParsersAction], None]]:
    """Subcommands that live with the capability they expose."""
    from .closed.cli import register as closed_chains
    from .codegen import generate, verify
    from .report.cli import register as register_report
    from .singular.command import register as singularities
    from .statics_cmd import register as register_statics
    return [singularities, closed_chains, generate.register, verify.register,
            register_statics, register_report]


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except SpecError as exc:
        print(f"derive: error: {exc}", file=sys.stderr)
        return 2
    except VerificationError as exc:
        print(f"derive: verification failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0
