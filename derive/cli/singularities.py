"""``derive singularities SPEC [--format text|latex|json] [--rows ...] [--at q1=..,q2=..]``.

Serial chains: :mod:`derive.analysis.singularities.determinant` and ``.conditions``, printed by
:mod:`derive.printing.singularities`. Closed chains: :mod:`derive.analysis.singularities.closed`,
printed by :mod:`derive.printing.closed_singularities`. Registering imports nothing heavy.
"""
from __future__ import annotations

import argparse

from derive import budget
from derive.cli.common import add_common
from derive.errors import SpecError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("singularities", help="print the factored singularity conditions")
    add_common(p)
    p.add_argument("--rows", default=None,
                   help="task rows of J [v; w]: a comma list of vx vy vz wx wy wz, or "
                        "position, orientation, planar, all (default: chosen from the rank)")
    p.add_argument("--at", default=None, metavar="q1=..,q2=..",
                   help="also report rank, smallest singular value and lost directions at "
                        "this configuration (every joint; values like pi/2 or 30deg)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress lines on stderr (stages over a second print one)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from derive.cli.common import loaded
    from derive.printing.progress import Progress
    from derive.printing.singularities import to_json, to_latex, to_text
    robot = loaded(args, serial=False)
    if robot.kind != "serial":
        return closed_chain(args)
    prog = Progress("singularities", robot.spec.name, enabled=not args.quiet)
    with budget.stage("deriving the singularity conditions"):
        s = robot.singularities(args.rows, args.at, progress=prog)
    out = {"json": to_json, "latex": to_latex, "text": to_text}[args.format]
    with prog.step("formatting"):
        text = out(s.analysis, s.conditions, s.minor_conditions, s.local)
    print(text)
    return 0


def closed_chain(args: argparse.Namespace) -> int:
    """``derive singularities`` for a closed-chain spec: the symbolic conditions, or with
    ``args.at`` the classification of one configuration. Returns the exit code."""
    from derive.analysis.singularities.closed import (DEFAULT_TOL, classify, conditions,
                                                      configuration_at, model_with, parse_at,
                                                      parse_rows)
    from derive.kinematics.closed import ClosedChainModel
    from derive.printing import closed_singularities as show
    from derive.printing import render
    from derive.printing.progress import Progress
    from derive.spec.closed import ClosedChainSpec
    from derive.spec.load import load_spec
    spec = load_spec(args.spec)
    if not isinstance(spec, ClosedChainSpec):
        raise SpecError("this singularity analysis is for closed chains (kind: closed_chain)",
                        file=args.spec)
    fmt = getattr(args, "format", "text") or "text"
    tol = getattr(args, "tol", None) or DEFAULT_TOL
    numeric = bool(getattr(args, "numeric", False))
    header = {"name": spec.name, "kind": spec.kind,
              "actuated": [v.name for v in spec.actuated],
              "passive": [v.name for v in spec.passive],
              "parameters": render.parameters_json(spec.parameters)}
    if getattr(args, "at", None):
        values, overrides = parse_at(args.at, spec)
        model = model_with(spec, overrides, numeric)
        rows = parse_rows(getattr(args, "rows", None), model)
        theta, phi, solved = configuration_at(model, values)
        shown = dict(values)
        shown.update({v.name: float(x) for v, x in zip(spec.passive, phi)})
        c = classify(model, theta, phi, rows, tol, shown, solved)
        if fmt == "json":
            header["parameters"].update(overrides)
            print(render.dumps({**header, "at": show.classification_json(c)}))
        else:
            print(f"{spec.name}: closed chain, n = {spec.n} actuated, m = {spec.m} passive")
            print("\n".join(show.classification_text(c, model)))
        return 0
    prog = Progress("singularities", spec.name, enabled=not getattr(args, "quiet", False))
    with prog.step("closed-chain model (eta, K, K*)"):
        model = ClosedChainModel(spec, numeric_geometry=numeric)
    rows = parse_rows(getattr(args, "rows", None), model)
    with prog.step("closed-chain singularity conditions"):
        found = conditions(model, rows)
    if fmt == "json":
        print(render.dumps({**header, **{c.kind: show.condition_json(c) for c in found
                                          if c is not None}}))
    elif fmt == "latex":
        text = show.conditions_latex(spec, found)
        if text:
            print(text)
    else:
        print(show.conditions_text(model, rows, found))
    return 0
