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


def serial_model(args: argparse.Namespace):
    from derive.kinematics.model import load_serial_model
    return load_serial_model(args.spec, numeric=getattr(args, "numeric", False),
                             base_link=getattr(args, "base", None),
                             tip_link=getattr(args, "tip", None))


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
