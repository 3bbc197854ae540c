"""``derive singularities SPEC [--format text|latex|json] [--rows ...] [--at q1=..,q2=..]``.

Registering the subcommand imports nothing heavy; the work is in :mod:`.report` and below.
"""
from __future__ import annotations

import argparse

from ..errors import SpecError
from ..progress import Progress


def register(sub: argparse._SubParsersAction) -> None:
    from ..cli import _add_common           # spec, --format, --numeric, --base, --tip
    p = sub.add_parser("singularities", help="print the factored singularity conditions")
    _add_common(p)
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
    from ..serial import SerialModel
    from ..spec import load_spec
    from .conditions import explain, local
    from .determinant import analyse, parse_rows
    from .report import parse_configuration, to_json, to_latex, to_text
    spec = load_spec(args.spec, base_link=args.base, tip_link=args.tip)
    if spec.kind != "serial":
        from ..closed.singularities import run as closed_run  # the closed-chain capability
        return closed_run(args)
    prog = Progress("singularities", spec.name, enabled=not args.quiet)
    model = SerialModel(spec, numeric_geometry=args.numeric)
    try:
        rows = parse_rows(args.rows) if args.rows is not None else None
        at = parse_configuration(args.at, model) if args.at is not None else None
    except SpecError as exc:
        raise exc.located(file=args.spec) from None
    with prog.step("Jacobian, determinant and minors"):
        result = analyse(model, rows)
    with prog.step("factoring and explaining the conditions"):
        conditions = explain(result)
    with prog.step(f"conditions of {len(result.minors)} minors"):
        minors = [(m, explain(result, m)) for m in result.minors]
    with prog.step("analysis at the --at configuration"):
        loc = local(result, at, conditions) if at is not None else None
    out = {"json": to_json, "latex": to_latex, "text": to_text}[args.format]
    with prog.step("formatting"):
        text = out(result, conditions, minors, loc)
    print(text)
    return 0
