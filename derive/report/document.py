"""The report as data: sections of blocks that the Markdown and HTML writers both render.

Formulas are LaTeX strings (the subset matplotlib's mathtext draws, so the HTML page can show
them as inline SVG with no network); figures carry their PNG bytes and the numbers they were
drawn from, which the tests check.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Union


@dataclass(frozen=True)
class Math:
    """A formula (LaTeX without the dollar signs); ``display`` centres it on its own line."""

    latex: str
    display: bool = False


@dataclass(frozen=True)
class Text:
    """Plain prose; ``Math`` pieces may be mixed in through :class:`Line`."""

    text: str


Inline = Union[str, Math]


@dataclass(frozen=True)
class Line:
    """One paragraph of text and inline formulas."""

    parts: tuple[Inline, ...]


Cell = Union[str, Math, "Code"]


@dataclass(frozen=True)
class Code:
    """Monospaced text: a formula too long to typeset, a command, program output."""

    text: str


@dataclass(frozen=True)
class Table:
    header: tuple[str, ...]
    rows: tuple[tuple[Cell, ...], ...]
    caption: str = ""


@dataclass(frozen=True)
class Figure:
    """A PNG and the arrays behind it (``data``), saved as ``<report>_<name>.png``."""

    name: str
    png: bytes
    caption: str
    data: dict = field(default_factory=dict, compare=False, repr=False)


Block = Union[Text, Line, Math, Table, Figure, Code]


@dataclass
class Section:
    """``pending`` names the data source a section waits for; such a section says so and
    shows nothing else from that source."""

    title: str
    blocks: list[Block] = field(default_factory=list)
    pending: str | None = None


@dataclass
class Report:
    name: str
    title: str
    sections: list[Section]
    seconds: dict[str, float] = field(default_factory=dict)
    verified: bool = True              # False when derive verify ran and a check failed

    def figures(self) -> list[Figure]:
        return [b for s in self.sections for b in s.blocks if isinstance(b, Figure)]

    def formulas(self) -> list[str]:
        """Every formula's LaTeX, in page order."""
        return section_formulas(self.sections)

    def pending(self) -> list[tuple[str, str]]:
        return [(s.title, s.pending) for s in self.sections if s.pending]


def section_formulas(sections: list[Section]) -> list[str]:
    out: list[str] = []
    for s in sections:
        for b in s.blocks:
            if isinstance(b, Math):
                out.append(b.latex)
            elif isinstance(b, Line):
                out += [p.latex for p in b.parts if isinstance(p, Math)]
            elif isinstance(b, Table):
                out += [c.latex for r in b.rows for c in r if isinstance(c, Math)]
    return out
