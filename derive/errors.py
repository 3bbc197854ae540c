"""The error types: bad input (its one-line format), failed verification, unemittable code."""
from __future__ import annotations

import unicodedata


class SpecError(Exception):
    """Bad input: reported as ``file:line: field: message`` and exit code 2."""

    def __init__(self, message: str, *, file: str | None = None, line: int | None = None,
                 field: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        self.line = line
        self.field = field

    def located(self, *, file: str | None = None, line: int | None = None,
                field: str | None = None) -> "SpecError":
        """The same error with missing location parts filled in."""
        return SpecError(self.message, file=self.file or file,
                         line=self.line if self.line is not None else line,
                         field=self.field or field)

    def __str__(self) -> str:
        where = one_line(self.file) if self.file else "<input>"
        if self.line is not None:
            where += f":{self.line}"
        text = f"{where}: "
        if self.field:
            text += f"{one_line(self.field)}: "
        return text + one_line(" ".join(self.message.split()))


def one_line(text: str) -> str:
    """``text`` with every control, line or paragraph separator escaped as Python writes it
    (a file named ``a\nb.yaml`` prints as ``a\\nb.yaml``), so a message stays one line and
    puts no terminal escape on the user's screen."""
    return "".join(repr(c)[1:-1] if unicodedata.category(c) in ("Cc", "Zl", "Zp") else c
                   for c in text)


_warned: set[str] = set()


def warn(warning: SpecError) -> None:
    """Print ``warning`` (located like an error) once on stderr: input derive accepts but that
    is probably not what the user meant."""
    import sys
    text = str(warning)
    if text not in _warned:
        _warned.add(text)
        print(f"derive: warning: {text}", file=sys.stderr)


def reset_warnings() -> None:
    """Forget which warnings were printed (a new command starts)."""
    _warned.clear()


class VerificationError(Exception):
    """A numeric check failed (exit code 1)."""


class CodegenError(Exception):
    """An expression the generator cannot emit (a function outside the allow-list, a free
    symbol that is neither an input nor a parameter)."""
