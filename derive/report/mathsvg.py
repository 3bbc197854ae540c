"""LaTeX (mathtext subset) to standalone SVG fragments, drawn by matplotlib with no network.

Glyphs are written as paths, so the page needs no fonts. Each fragment's ids get a prefix so
that many fragments can sit inline in one HTML page; metadata (the date) is dropped so that
the output is byte-identical from run to run.
"""
from __future__ import annotations

import io
import re
from functools import lru_cache

import matplotlib

matplotlib.use("Agg")
from matplotlib import mathtext  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.font_manager import FontProperties  # noqa: E402

FONT_SIZE = 13.0
_RC = {"mathtext.fontset": "cm", "svg.hashsalt": "derive", "svg.fonttype": "path"}


class FormulaError(ValueError):
    """mathtext could not typeset a formula."""


@lru_cache(maxsize=4096)
def svg(latex: str, size: float = FONT_SIZE) -> str:
    """``<svg ...>...</svg>`` of ``$latex$``, width and height in pt, transparent."""
    text = f"${latex}$"
    with matplotlib.rc_context(_RC):
        prop = FontProperties(size=size)
        parser = mathtext.MathTextParser("path")
        try:
            width, height, depth, _, _ = parser.parse(text, dpi=72, prop=prop)
        except ValueError as exc:
            raise FormulaError(f"cannot typeset {latex!r}: {exc}") from None
        fig = Figure(figsize=(width / 72, height / 72))
        fig.text(0, depth / height, text, fontproperties=prop)
        buf = io.BytesIO()
        fig.savefig(buf, dpi=72, format="svg", transparent=True, metadata={"Date": None})
    out = buf.getvalue().decode("utf-8")
    out = out[out.index("<svg"):]
    out = re.sub(r"\s*<metadata>.*?</metadata>", "", out, flags=re.S)
    # the page-wide "*{...}" style matplotlib adds would leak out of an inline fragment
    out = re.sub(r"\s*<style type=\"text/css\">.*?</style>", "", out, flags=re.S)
    # sit on the text baseline: the formula's depth below it
    return out.replace("<svg ", f'<svg style="vertical-align: -{depth:.2f}pt" ', 1)


def inline_svg(latex: str, prefix: str, css_class: str = "formula") -> str:
    """:func:`svg` with ids prefixed (unique in a page) and a CSS class on the root."""
    out = svg(latex)
    out = re.sub(r'id="([^"]+)"', lambda m: f'id="{prefix}-{m.group(1)}"', out)
    out = re.sub(r'href="#([^"]+)"', lambda m: f'href="#{prefix}-{m.group(1)}"', out)
    return out.replace("<svg ", f'<svg class="{css_class}" role="img" ', 1)


def typesettable(latex: str) -> bool:
    try:
        svg(latex)
    except FormulaError:
        return False
    return True
