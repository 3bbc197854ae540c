"""Reading an input file: only a regular file, only up to a size, every failure a SpecError.

A directory, a FIFO or a device such as ``/dev/zero`` is refused by its type before it is
opened, so derive neither blocks on a pipe nor reads an endless stream.
"""
from __future__ import annotations

import os
import stat

from derive.errors import SpecError


def file_problem(path: str) -> str | None:
    """Why ``path`` cannot be read as an input file, or None when it is a regular file."""
    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        return f"cannot read file: {exc.strerror or exc}"
    except ValueError:  # e.g. a NUL byte in the name
        return "cannot read file: invalid file name"
    if stat.S_ISDIR(mode):
        return "cannot read file: it is a directory"
    if not stat.S_ISREG(mode):
        return "cannot read file: not a regular file"
    return None


def read_input(path: str, max_bytes: int) -> bytes:
    """The bytes of the regular file at ``path``, at most ``max_bytes`` of them."""
    problem = file_problem(path)
    if problem is not None:
        raise SpecError(problem, file=path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as exc:
        raise SpecError(f"cannot read file: {exc.strerror or exc}", file=path) from None
    if len(raw) > max_bytes:
        raise SpecError(f"file larger than {max_bytes} bytes", file=path)
    return raw
