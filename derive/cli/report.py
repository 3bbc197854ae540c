"""The ``derive report`` subcommand."""
from __future__ import annotations

import argparse
import pathlib
import sys

from derive.cli.common import add_links, add_recognition, recognition
from derive.errors import VerificationError


def cmd_report(args: argparse.Namespace) -> int:
    from derive.report import build_report, write_report
    from derive.spec.load import load_spec
    outdir = args.output
    if outdir is None:
        name = load_spec(args.spec, base_link=args.base, tip_link=args.tip,
                         snap=recognition(args)).name
        outdir = str(pathlib.Path("out") / "report" / name)
    report = build_report(args.spec, progress=not args.quiet, base_link=args.base,
                          tip_link=args.tip, verify=not args.no_verify,
                          snap=recognition(args))
    paths = write_report(report, outdir)
    for p in paths:
        print(p)
    for title, source in report.pending():
        print(f"note: section '{title}' is pending: waits for {source}", file=sys.stderr)
    if not report.verified:
        raise VerificationError(f"the emitted code of {report.name} failed derive verify; "
                                f"the report ({outdir}) shows which checks")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("report", help="write a Markdown and a self-contained HTML report "
                       "(formulas, statics, manipulability, plots)")
    p.add_argument("spec", help="robot spec file (robots/<name>.yaml) or a .urdf file")
    add_links(p)
    p.add_argument("-o", "--output", metavar="DIR",
                   help="output directory (default out/report/<name>)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--no-verify", action="store_true",
                   help="skip derive verify (compiling and running the emitted code)")
    add_recognition(p)
    p.set_defaults(handler=cmd_report)
