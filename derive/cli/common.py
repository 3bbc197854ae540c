"""What every subcommand that reads a spec shares: its arguments and the serial model."""
from __future__ import annotations

import argparse


def frame_arg(text: str) -> str | int:
    if text in ("base", "tool"):
        return text
    if text.isdigit():
        return int(text)
    raise argparse.ArgumentTypeError(f"frame must be base, tool or a link number, got {text!r}")


def point_arg(text: str) -> str | int:
    if text in ("tool", "wrist"):
        return text
    if text.isdigit():
        return int(text)
    raise argparse.ArgumentTypeError(f"point must be tool, wrist or a link number, got {text!r}")


def loaded(args: argparse.Namespace, *, serial: bool = True):
    """The :class:`derive.api.Model` of ``args.spec`` (``--base``, ``--tip``, ``--numeric``
    where the command has them); with ``serial``, a closed chain is bad input."""
    from derive.api import load
    from derive.errors import SpecError
    model = load(args.spec, base=getattr(args, "base", None), tip=getattr(args, "tip", None),
                 numeric=getattr(args, "numeric", False))
    if serial and model.kind != "serial":
        raise SpecError(f"this command needs a serial chain, not kind {model.kind!r}",
                        file=args.spec)
    return model


def add_common(p: argparse.ArgumentParser, formats: bool = True) -> None:
    p.add_argument("spec", help="robot spec file (robots/<name>.yaml) or a .urdf file")
    if formats:
        p.add_argument("--format", choices=("text", "latex", "json"), default="text")
    p.add_argument("--numeric", action="store_true",
                   help="substitute the parameters' default values")
    p.add_argument("--base", metavar="LINK", help="URDF input: first link of the chain "
                   "(default: the root link)")
    p.add_argument("--tip", metavar="LINK", help="URDF input: last link of the chain, the tool "
                   "frame (default: the one leaf below the base)")
