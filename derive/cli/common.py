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
                 numeric=getattr(args, "numeric", False), snap=recognition(args))
    if serial and model.kind != "serial":
        raise SpecError(f"this command needs a serial chain, not kind {model.kind!r}",
                        file=args.spec)
    return model


def tolerance_arg(text: str):
    from derive.spec.tolerance import parse_tolerance
    try:
        return parse_tolerance(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_recognition(p: argparse.ArgumentParser) -> None:
    """``--snap`` and ``--exact-input``: how URDF geometry is recognised (derive.spec.snap)."""
    from derive.spec.tolerance import DEFAULT_ANGLE, DEFAULT_LENGTH
    g = p.add_mutually_exclusive_group()
    g.add_argument("--snap", metavar="ANGLE[,LENGTH]", type=tolerance_arg, default=None,
                   help="URDF input: take angles within ANGLE rad of a multiple of pi/12, "
                   "axes within ANGLE of an exact direction and lengths below LENGTH m as "
                   f"exact (default {DEFAULT_ANGLE:g},{DEFAULT_LENGTH:g}); every change is "
                   "reported")
    g.add_argument("--exact-input", action="store_true",
                   help="URDF input: use every number exactly as the file writes it")


def recognition(args: argparse.Namespace):
    """The ``snap`` argument of load_spec from --snap / --exact-input."""
    from derive.spec.tolerance import SPEC_SNAP
    if getattr(args, "exact_input", False):
        return None
    snap = getattr(args, "snap", None)
    return SPEC_SNAP if snap is None else snap


def add_links(p: argparse.ArgumentParser) -> None:
    """``--base`` and ``--tip``: the chain of a ``.urdf`` file."""
    p.add_argument("--base", metavar="LINK", help="URDF input: first link of the chain "
                   "(default: the root link)")
    p.add_argument("--tip", metavar="LINK", help="URDF input: last link of the chain, the tool "
                   "frame (default: the one leaf below the base)")


def add_common(p: argparse.ArgumentParser, formats: bool = True) -> None:
    p.add_argument("spec", help="robot spec file (robots/<name>.yaml) or a .urdf file")
    if formats:
        p.add_argument("--format", choices=("text", "latex", "json"), default="text")
    p.add_argument("--numeric", action="store_true",
                   help="substitute the parameters' default values")
    add_links(p)
    add_recognition(p)
