"""``derive verify SPEC [--configs N] [--seed S] [--dir DIR] [--trig libm|poly] [--quiet]``."""
from __future__ import annotations

import argparse

from derive.cli.common import add_links, add_recognition, recognition
from derive.codegen.options import TRIG
from derive.errors import VerificationError


def cmd_verify(args: argparse.Namespace) -> int:
    from derive.codegen.verify import available_compilers, verify_spec
    from derive.printing.progress import Progress
    report = verify_spec(args.spec, configs=args.configs, seed=args.seed, directory=args.dir,
                         snap=recognition(args), base_link=args.base, tip_link=args.tip,
                         trig=args.trig,
                         progress=Progress("verify", enabled=not args.quiet))
    trig = "" if args.trig == "libm" else f"; --trig {args.trig}"
    print(f"derive verify {args.spec}: compilers {', '.join(available_compilers())}; "
          f"{args.configs} random configurations (seed {args.seed}){trig}\n")
    print(report.table())
    for line in report.lines:
        print(line)
    failed = [s for s in report.scores if not s.ok]
    if failed:
        raise VerificationError(f"{len(failed)} of {len(report.scores)} checks failed "
                                f"(first: {failed[0].function}: {failed[0].check})")
    print(f"\nall {len(report.scores)} checks passed")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("verify", help="compile the generated C and prove it numerically",
                       description="``derive verify SPEC``: compile the emitted C, load it, "
                       "and prove it numerically.")
    p.add_argument("spec", help="robot spec file (robots/<name>.yaml) or a .urdf file")
    p.add_argument("--configs", type=int, default=8, help="random configurations (default 8)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--dir", metavar="DIR", default=None,
                   help="check the files already generated in DIR (or DIR/<name>/) instead "
                   "of generating them afresh; they must come from this spec")
    p.add_argument("--trig", choices=TRIG, default="libm",
                   help="verify the C emitted with this --trig (default libm)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress lines on stderr (stages over a second print one)")
    add_links(p)
    add_recognition(p)
    p.set_defaults(handler=cmd_verify)
