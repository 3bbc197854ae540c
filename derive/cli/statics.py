"""The ``derive statics`` and ``derive manipulability`` subcommands."""
from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING

from derive.cli.common import add_links, add_recognition, loaded
from derive.errors import SpecError

if TYPE_CHECKING:
    import numpy as np


def _model(args: argparse.Namespace):
    return loaded(args).serial


def _add_spec(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", help="robot spec file (robots/<name>.yaml) or a .urdf file")
    add_links(p)
    add_recognition(p)


def cmd_statics(args: argparse.Namespace) -> int:
    from derive.analysis.statics import inward_recursion, joint_torques, wrench_symbols
    from derive.printing import notation, render
    from derive.spec.urdf import recognition_json, recognition_lines
    model = _model(args)
    spec = model.spec
    if args.tool_frame:
        w = wrench_symbols("t")
        tau = inward_recursion(model, w[:3], w[3:]).tau
        frame, route = "tool", "inward force/moment recursion (seed 000)"
    else:
        w = wrench_symbols()
        tau = joint_torques(model)
        frame, route = "base", "tau = J^T gamma"
    if args.format == "json":
        print(render.dumps({"name": spec.name, "joints": [str(q) for q in model.q],
                            "parameters": render.parameters_json(spec.parameters),
                            "wrench": [str(s) for s in w], "frame": frame,
                            "tau": [notation.plain(e) for e in tau],
                            **recognition_json(spec)}))
    elif args.format == "latex":
        print("".join(f"% {line}\n" for line in recognition_lines(spec)), end="")
        print(render.matrix_latex(tau, model.q, "\\tau"))
    else:
        print(f"{spec.name}: joint torques (forces for prismatic joints) holding the tool "
              f"wrench, by {route}")
        for line in recognition_lines(spec):
            print(line)
        print(f"wrench [{' '.join(str(s) for s in w)}]: force, and moment about the tool "
              f"origin, in the {frame} frame")
        print("notation: s1 = sin(q1), c23 = cos(q2 + q3)\n")
        names = [f"tau{i + 1}" for i in range(model.n)]
        for name, e in zip(names, tau):
            print(f"  {name:<5} = {notation.text(e, model.q)}")
    return 0


class UsageError(Exception):
    """A bad option value: one line on stderr, exit 2."""


def _configuration(text: str | None, model) -> np.ndarray:
    import numpy as np

    from derive.analysis.manipulability import nominal_configuration
    if text is None:
        return nominal_configuration(model)
    from derive.spec.expr import parse_expression
    values = []
    for item in text.split(","):
        try:
            values.append(float(parse_expression(item.strip(), {})))
        except (SpecError, TypeError, ValueError):
            raise UsageError(f"--at: cannot read {item.strip()!r} as a number (radians, "
                             "135deg, pi/4; metres for prismatic joints)") from None
    if len(values) != model.n:
        raise UsageError(f"--at: expected {model.n} values, got {len(values)}")
    return np.array(values)


def _finite(x: float) -> float | None:
    """JSON has no infinity: an unbounded force axis or condition number is null."""
    return float(x) if math.isfinite(x) else None


def _fmt(x: float | None) -> str:
    return "inf" if x is None else f"{x:.6g}"


def cmd_manipulability(args: argparse.Namespace) -> int:
    from derive.analysis.manipulability import (MAX_ISOTROPY_JOINTS, condition_number,
                                                force_ellipsoid, isotropy, part_evaluator,
                                                part_jacobian, part_rows, solution_text,
                                                velocity_ellipsoid, yoshikawa, yoshikawa_symbolic)
    from derive.printing import notation, render
    from derive.spec.urdf import recognition_json, recognition_lines
    model = _model(args)
    try:
        q = _configuration(args.at, model)
    except UsageError as exc:
        print(f"derive: error: {exc}", file=sys.stderr)
        return 2
    out: dict = {"name": model.spec.name, "q": [float(x) for x in q], "parts": {}}
    for part in ("linear", "angular"):
        if not part_rows(model.J, part):
            continue
        f, names = part_evaluator(model, part)
        J = f(*q)
        ve, fe = velocity_ellipsoid(J), force_ellipsoid(J)
        entry = {"rows": names, "velocity_semi_axes": [_finite(x) for x in ve.semi_axes],
                 "force_semi_axes": [_finite(x) for x in fe.semi_axes],
                 "directions": ve.directions.T.tolist(), "w": yoshikawa(J),
                 "condition_number": _finite(condition_number(J))}
        if model.n <= MAX_ISOTROPY_JOINTS:
            Jp, _ = part_jacobian(model, part)
            entry["w_symbolic"] = notation.plain(yoshikawa_symbolic(Jp, model))
            entry["w_text"] = notation.text(yoshikawa_symbolic(Jp, model), model.q)
            if len(names) >= 2:
                iso = isotropy(model, part)
                entry["isotropy"] = {
                    "frame": iso.frame,
                    "conditions": [notation.text(c, model.q) for c in iso.conditions],
                    "solved": iso.solved, "unit_dependent": iso.unit_dependent,
                    "constant": any(c.is_number for c in iso.conditions),
                    "solutions": [solution_text(s, model) for s in iso.solutions]}
        out["parts"][part] = entry
    if args.format == "json":
        print(render.dumps({**out, **recognition_json(model.spec)}))
        return 0
    print(f"{model.spec.name}: manipulability, linear and angular parts of J separately")
    for line in recognition_lines(model.spec):
        print(line)
    print("at q = (" + ", ".join(f"{x:.6g}" for x in q) + ")\n")
    for part, e in out["parts"].items():
        print(f"{part} part ({' '.join(e['rows'])})")
        if "w_text" in e:
            print(f"  Yoshikawa w       = {e['w_text']}")
        print(f"  w at q            = {e['w']:.6g}")
        print(f"  condition number  = {_fmt(e['condition_number'])}")
        print("  velocity semi-axes (sigma_i) = " +
              ", ".join(_fmt(x) for x in e["velocity_semi_axes"]))
        print("  force semi-axes (1/sigma_i)  = " +
              ", ".join(_fmt(x) for x in e["force_semi_axes"]))
        for k, d in enumerate(e["directions"]):
            print(f"  axis {k + 1} direction      = (" + ", ".join(f"{x:.4f}" for x in d) + ")")
        iso = e.get("isotropy")
        if iso:
            print(f"  isotropy conditions (frame {iso['frame']}):")
            for c in iso["conditions"]:
                print(f"    {c} = 0")
            if iso["solutions"]:
                for s in iso["solutions"]:
                    print(f"    isotropic: {s}")
            elif iso["constant"]:
                print("    a condition is a non-zero constant: never isotropic")
            elif iso["solved"]:
                print("    no real solution: never isotropic")
            else:
                print("    more unknowns than equations: a family, left as conditions")
            if iso["unit_dependent"]:
                print("    (revolute and prismatic columns mix: depends on the length unit)")
        print()
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("statics", help="print the joint torques tau = J^T gamma holding a "
                       "tool wrench")
    _add_spec(p)
    p.add_argument("--format", choices=("text", "latex", "json"), default="text")
    p.add_argument("--tool-frame", action="store_true",
                   help="wrench given in the tool frame, torques by the inward recursion")
    p.set_defaults(handler=cmd_statics)

    p = sub.add_parser("manipulability", help="print Yoshikawa's measure, isotropy "
                       "conditions and the velocity/force ellipsoids")
    _add_spec(p)
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument("--at", metavar="Q1,Q2,...",
                   help="configuration (radians, or e.g. 135deg; default: the nominal one)")
    p.set_defaults(handler=cmd_manipulability)
