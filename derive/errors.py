"""The error types: bad input (its one-line format), failed verification, unemittable code."""
from __future__ import annotations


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
        where = self.file or "<input>"
        if self.line is not None:
            where += f":{self.line}"
        text = f"{where}: "
        if self.field:
            text += f"{self.field}: "
        return text + " ".join(self.message.split())


class VerificationError(Exception):
    """A numeric check failed (exit code 1)."""


class CodegenError(Exception):
    """An expression the generator cannot emit (a function outside the allow-list, a free
    symbol that is neither an input nor a parameter)."""
