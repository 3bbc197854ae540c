"""The report as one self-contained HTML page: formulas as inline SVG (matplotlib mathtext,
glyphs as paths), figures as base64 PNG, styles inline. Nothing is fetched from anywhere."""
from __future__ import annotations

import base64
import html
import itertools
import re

from derive.report import mathsvg
from derive.report.document import Code, Figure, Line, Math, Report, Table, Text

CSS = """
body { font-family: "DejaVu Sans", Arial, sans-serif; font-size: 15px; color: #1b1b1b;
       max-width: 1100px; margin: 2em auto; padding: 0 1.5em; line-height: 1.5; }
h1 { font-size: 1.7em; border-bottom: 2px solid #444; padding-bottom: .2em; }
h2 { font-size: 1.3em; margin-top: 2em; border-bottom: 1px solid #bbb; }
table { border-collapse: collapse; margin: .8em 0; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: left; vertical-align: middle; }
th { background: #f1f1f1; }
caption { caption-side: bottom; font-size: .9em; color: #555; text-align: left;
          padding-top: .3em; }
.scroll { overflow-x: auto; }
.pending { background: #fff6dd; border-left: 4px solid #e0a800; padding: .5em 1em; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: .9em; color: #444; }
code, pre { font-family: "DejaVu Sans Mono", monospace; font-size: .88em; }
pre { background: #f6f6f6; padding: .6em; overflow-x: auto; }
svg.formula { overflow: visible; }
div.display { text-align: center; margin: .8em 0; overflow-x: auto; }
nav ol { columns: 2; }
"""


class _Formulas:
    def __init__(self) -> None:
        self.count = itertools.count(1)

    def __call__(self, m: Math) -> str:
        n = next(self.count)
        try:
            svg = mathsvg.inline_svg(m.latex, f"f{n}")
        except mathsvg.FormulaError:
            return f'<code class="formula-text">{html.escape(m.latex)}</code>'
        return f'<div class="display">{svg}</div>' if m.display else svg


def _anchor(title: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-")


def render(report: Report) -> str:
    tex = _Formulas()

    def cell(c) -> str:
        if isinstance(c, Math):
            return tex(c)
        if isinstance(c, Code):
            return f"<code>{html.escape(c.text)}</code>"
        return html.escape(str(c))

    body: list[str] = [f"<h1>{html.escape(report.title)}</h1>", "<nav><ol>"]
    for s in report.sections:
        body.append(f'<li><a href="#{_anchor(s.title)}">{html.escape(s.title)}</a>'
                    + (" (pending)" if s.pending else "") + "</li>")
    body.append("</ol></nav>")
    for s in report.sections:
        body.append(f'<section id="{_anchor(s.title)}"><h2>{html.escape(s.title)}</h2>')
        if s.pending:
            body.append(f'<p class="pending"><b>Pending:</b> waits for '
                        f"{html.escape(s.pending)}.</p>")
        for b in s.blocks:
            if isinstance(b, Text):
                body.append(f"<p>{html.escape(b.text)}</p>")
            elif isinstance(b, Line):
                body.append("<p>" + "".join(tex(p) if isinstance(p, Math) else html.escape(p)
                                            for p in b.parts) + "</p>")
            elif isinstance(b, Math):
                body.append(tex(b) if b.display else f"<p>{tex(b)}</p>")
            elif isinstance(b, Code):
                body.append(f"<pre>{html.escape(b.text)}</pre>")
            elif isinstance(b, Table):
                rows = ["<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in b.header)
                        + "</tr>"]
                rows += ["<tr>" + "".join(f"<td>{cell(c)}</td>" for c in r) + "</tr>"
                         for r in b.rows]
                cap = f"<caption>{html.escape(b.caption)}</caption>" if b.caption else ""
                body.append(f'<div class="scroll"><table>{cap}{"".join(rows)}</table></div>')
            elif isinstance(b, Figure):
                data = base64.b64encode(b.png).decode("ascii")
                body.append(f'<figure id="figure-{b.name}"><img alt="{html.escape(b.name)}" '
                            f'src="data:image/png;base64,{data}"><figcaption>'
                            f"{html.escape(b.caption)}</figcaption></figure>")
        body.append("</section>")
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{html.escape(report.title)}</title>\n<style>{CSS}</style>\n</head>\n"
            "<body>\n" + "\n".join(body) + "\n</body>\n</html>\n")
