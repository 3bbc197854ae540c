"""``derive generate SPEC... [--lang] [--scalar] [--runtime-params] [--trig] [--quiet]
[--out DIR] [--check]``."""
from __future__ import annotations

import argparse
import pathlib
import sys

from derive.cli.common import add_links, add_recognition, recognition
from derive.codegen.options import BUILDS, DEFAULT_OUT, LANGUAGES, TRIG
from derive.errors import SpecError, VerificationError


def comma_list(flag: str, choices: tuple[str, ...]):
    """An argparse type: a comma-separated, non-empty selection among ``choices``."""
    def parse(text: str) -> tuple[str, ...]:
        chosen = tuple(x.strip() for x in text.split(",") if x.strip())
        if not chosen or any(x not in choices for x in chosen):
            raise argparse.ArgumentTypeError(
                f"{flag} takes a comma-separated list of {', '.join(choices)}, got {text!r}")
        return chosen
    return parse


languages = comma_list("--lang", LANGUAGES)
builds = comma_list("--build", BUILDS)


def cmd_generate(args: argparse.Namespace) -> int:
    from derive.codegen.build import NoProvider
    from derive.codegen.generate import (foreign_output, render_spec, stale_files,
                                         write_atomically)
    from derive.codegen.options import Options
    from derive.printing.progress import Progress
    options = Options(scalar=args.scalar, runtime_params=args.runtime_params, trig=args.trig)
    out = pathlib.Path(args.out)
    progress = Progress("generate", enabled=not args.quiet)
    if args.prefix is not None and len(args.spec) > 1:
        raise SpecError("--prefix names one output; give one spec with it", field="--prefix")
    for flag, value in (("--base", args.base), ("--tip", args.tip)):
        if value is not None and len(args.spec) > 1:
            raise SpecError(f"{flag} selects the chain of one .urdf file; give one spec with "
                            "it", field=flag)
    rendered: list[tuple[str, dict[str, str]]] = []
    sources: dict[str, str] = {}
    for path in args.spec:
        try:
            rendered.append(render_spec(path, options, args.lang, prefix=args.prefix,
                                        build=args.build, snap=recognition(args),
                                        base_link=args.base, tip_link=args.tip,
                                        progress=progress))
        except NoProvider as exc:
            print(f"derive: skip {path}: {exc.message}", file=sys.stderr)
            continue
        except SpecError as exc:
            # several specs: an error raised without a file is about this one
            raise exc.located(file=path) from None
        name = rendered[-1][0]
        if name in sources:
            raise SpecError(f"its name {name!r} is also the name of {sources[name]}; output "
                            "directories would collide", file=path, field="name")
        sources[name] = path
    if not rendered:
        raise SpecError("nothing to generate: no spec has a code-generation provider",
                        file=args.spec[0] if len(args.spec) == 1 else None)
    if args.check:
        problems = [p for name, files in rendered for p in stale_files(out, name, files)]
        for p in problems:
            print(p, file=sys.stderr)
        if problems:
            raise VerificationError(f"{len(problems)} generated file(s) are stale; run "
                                    "`make generate`")
        print(f"{out}: up to date ({len(rendered)} specs)")
        return 0
    if not args.force:
        for name, files in rendered:
            problem = foreign_output(out, name, files)
            if problem:
                raise SpecError(f"{problem}; refusing to replace it (--force replaces it)",
                                field="--out")
    for name, files in rendered:
        write_atomically(out, name, files)
        print(f"{out / name}/: {', '.join(sorted(files))}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("generate", help="emit C and Python code for one or more specs",
                       description="Write DIR/<name>/ for each SPEC: <name>.h, <name>.c, "
                       "test_<name>.c (C) and <name>.py (Python).")
    p.add_argument("spec", nargs="+", help="robot spec file(s) (robots/<name>.yaml) or .urdf "
                   "files")
    p.add_argument("--lang", type=languages, default=LANGUAGES,
                   help="comma-separated languages: c,python (default both)")
    p.add_argument("--scalar", choices=("double", "float"), default="double",
                   help="C scalar type (default double)")
    p.add_argument("--runtime-params", action="store_true",
                   help="pass geometry as a const struct argument instead of baking it in")
    p.add_argument("--trig", choices=TRIG, default="libm",
                   help="C sines and cosines: libm calls (default) or poly, one inline sincos "
                   "of derive's own per joint angle (2 ulp for |q| <= 1e4, libm beyond; the "
                   "Python output ignores it)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress lines on stderr (stages over a second print one)")
    p.add_argument("--out", default=DEFAULT_OUT, help="output directory (default generated/)")
    p.add_argument("--prefix", metavar="NAME", default=None,
                   help="C symbol prefix, Python module and folder name (default: the spec's "
                   "name)")
    p.add_argument("--build", type=builds, default=(), metavar="cmake,pkgconfig",
                   help="also write build-system files: CMakeLists.txt (static library "
                   "<name>::<name>, install rules, <name>Config.cmake) and <name>.pc.in")
    p.add_argument("--force", action="store_true",
                   help="replace an output folder generated from another spec, or holding "
                   "files derive did not generate")
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 if DIR/<name>/ differs from what would be "
                   "generated")
    add_links(p)
    add_recognition(p)
    p.set_defaults(handler=cmd_generate)
