"""``derive dh SPEC [--base L --tip L] [--convention standard|modified] [--out FILE]``.

Prints the DH table of a serial chain (a URDF's, or a DH spec's in the other convention) with
its base and tool transforms, and writes it as a spec file with ``--out``. The math is in
:mod:`derive.kinematics.dh_table`.
"""
from __future__ import annotations

import argparse
import json
import os
import tempfile
from typing import TYPE_CHECKING

from derive.cli.common import add_common, recognition
from derive.errors import SpecError

if TYPE_CHECKING:
    import sympy as sp


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("dh", help="print (and write) the equivalent DH table of a serial chain")
    add_common(p, formats=False)
    p.add_argument("--format", choices=("text", "json"), default="text")
    p.add_argument("--convention", choices=("standard", "modified"), default="standard",
                   help="standard: T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i); modified "
                        "(Craig): T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)")
    p.add_argument("--out", metavar="FILE", help="write the table as a spec file (YAML)")
    p.add_argument("--name", help="robot name of the written spec (default: <name>_dh)")
    p.set_defaults(handler=run)


def _variable(value: sp.Expr, q: str, flip: bool) -> str:
    """offset + q, or offset - q where flipped, as people write it."""
    from derive.kinematics.dh_table import spec_text
    if value == 0:
        return f"-{q}" if flip else q
    if flip:
        return f"{spec_text(value)} - {q}"
    negative = float(value) < 0
    return f"{q} {'-' if negative else '+'} {spec_text(-value if negative else value)}"


def table_rows(conv) -> list[dict[str, str]]:
    import sympy as sp

    from derive.kinematics.dh_table import spec_text
    rows = conv.table.rows
    out = []
    for i, row in enumerate(rows):
        q = f"q{i + 1}"
        if conv.convention == "standard":
            a, alpha = row.a, row.alpha
        else:
            a = rows[i - 1].a if i else sp.Integer(0)
            alpha = rows[i - 1].alpha if i else sp.Integer(0)
        if row.type == "revolute":
            theta, d = _variable(row.theta, q, row.flip), spec_text(row.d)
        else:
            theta, d = spec_text(row.theta), _variable(row.d, q, row.flip)
        out.append({"type": row.type, "theta": theta, "d": d, "a": spec_text(a),
                    "alpha": spec_text(alpha)})
    return out


def _pose_text(pose) -> str:
    from derive.kinematics.dh_table import spec_text
    p, r = pose
    return (f"xyz [{', '.join(spec_text(v) for v in p)}], "
            f"rpy [{', '.join(spec_text(v) for v in r)}]")


def to_text(conv, spec, source: str) -> str:
    names = [getattr(j, "name", "") or "" for j in spec.joints]
    rows = table_rows(conv)
    if conv.convention == "standard":
        head = ("standard convention: T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)",
                ["theta", "d", "a", "alpha"], ["theta", "d", "a", "alpha"])
    else:
        head = ("modified (Craig) convention: T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) "
                "Tz(d_i)", ["alpha_{i-1}", "a_{i-1}", "theta_i", "d_i"],
                ["alpha", "a", "theta", "d"])
    title, labels, keys = head
    table = [["joint", "type", *labels]]
    for i, (row, name) in enumerate(zip(rows, names)):
        table.append([f"{i + 1}{' ' + name if name else ''}", row["type"],
                      *(row[k] for k in keys)])
    widths = [max(len(r[c]) for r in table) for c in range(len(table[0]))]
    from derive.spec.urdf import recognition_lines
    lines = [f"{spec.name}: DH table of {source}", *recognition_lines(spec), title, ""]
    lines += ["  " + "   ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip()
              for r in table]
    n = len(rows)
    lines += ["", f"base (frame 0 in the base frame): {_pose_text(conv.table.base_pose())}",
              f"tool (the tip in frame {n}): {_pose_text(conv.table.tool_pose())}",
              f"joint variables are the source's q1..q{n}; FK of this table equals the "
              f"source's within {max(conv.position_error, 1e-16):.1g} m and "
              f"{max(conv.rotation_error, 1e-16):.1g} rad at random configurations"]
    return "\n".join(lines)


def to_json(conv, spec, source: str) -> str:
    from derive.kinematics.dh_table import spec_text
    names = [getattr(j, "name", None) for j in spec.joints]
    rows = table_rows(conv)
    for row, name in zip(rows, names):
        if name:
            row["name"] = name

    def pose(p):
        return {"xyz": [spec_text(v) for v in p[0]], "rpy": [spec_text(v) for v in p[1]]}
    from derive.spec.urdf import recognition_json
    return json.dumps({**recognition_json(spec),
                       "name": spec.name, "source": source, "convention": conv.convention,
                       "rows": rows, "base": pose(conv.table.base_pose()),
                       "tool": pose(conv.table.tool_pose()),
                       "fk_deviation": {"position": conv.position_error,
                                        "orientation": conv.rotation_error}}, indent=2)


def run(args: argparse.Namespace) -> int:
    from derive.kinematics.dh_table import convert
    from derive.kinematics.serial import SerialModel
    from derive.spec.load import load_spec
    from derive.spec.serial import c_prefix_problem
    from derive.spec.urdf import c_name
    spec = load_spec(args.spec, base_link=args.base, tip_link=args.tip, snap=recognition(args))
    if spec.kind != "serial":
        raise SpecError(f"derive dh converts serial chains; this is a {spec.kind} spec",
                        file=args.spec)
    name = args.name if args.name is not None else c_name(f"{spec.name}_dh")
    problem = c_prefix_problem(name)
    if problem:
        raise SpecError(problem, field="--name")
    model = SerialModel(spec, numeric_geometry=True)
    source = getattr(spec, "source", "") or args.spec
    if not source or source == spec.path:
        source = args.spec
    conv = convert(model, args.convention, name=name, source=source)
    print(to_json(conv, spec, source) if args.format == "json" else to_text(conv, spec, source))
    if args.out:
        folder = os.path.dirname(os.path.abspath(args.out))
        try:
            fd, tmp = tempfile.mkstemp(dir=folder, suffix=".yaml.tmp")
        except OSError as exc:
            raise SpecError(f"cannot write {args.out}: {exc.strerror}", field="--out") from None
        with os.fdopen(fd, "w") as fh:
            fh.write(conv.yaml)
        os.replace(tmp, args.out)
        if args.format == "text":
            print(f"\nwrote {args.out} (a {args.convention} DH spec; `derive fk {args.out}`)")
    return 0
