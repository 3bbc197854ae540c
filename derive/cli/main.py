"""The ``derive`` command line: one subcommand module per capability in :mod:`derive.cli`.

Each module has ``register(sub)``, which adds its subcommands and their handlers; a handler
parses nothing itself beyond argparse and calls the library. Exit codes: 0 ok, 1 verification
failure, 2 bad input or usage.
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from derive.cli import closed, generate, kinematics, report, singularities, statics, verify
from derive.errors import SpecError, VerificationError

# in the order `derive --help` lists them
SUBCOMMANDS = (kinematics, singularities, closed, generate, verify, statics, report)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="derive",
        description="Symbolic velocity kinematics and code generation for manipulators.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in SUBCOMMANDS:
        module.register(sub)
    return parser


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
