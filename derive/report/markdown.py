"""The report as Markdown (GitHub flavour: $...$ math, pipe tables), figures as PNG files
next to it."""
from __future__ import annotations

from derive.report.document import Code, Figure, Line, Math, Report, Table, Text


def figure_file(report: Report, fig: Figure) -> str:
    return f"{report.name}_{fig.name}.png"


def _cell(c) -> str:
    if isinstance(c, Math):
        return f"${c.latex}$".replace("|", "\\|")
    if isinstance(c, Code):
        return f"`{c.text}`".replace("|", "\\|")
    return str(c).replace("|", "\\|")


def _inline(parts) -> str:
    return "".join(f"${p.latex}$" if isinstance(p, Math) else p for p in parts)


def render(report: Report) -> str:
    out = [f"# {report.title}", ""]
    for section in report.sections:
        out += [f"## {section.title}", ""]
        if section.pending:
            out += [f"> **Pending:** waits for {section.pending}.", ""]
        for b in section.blocks:
            if isinstance(b, Text):
                out += [b.text, ""]
            elif isinstance(b, Line):
                out += [_inline(b.parts), ""]
            elif isinstance(b, Math):
                out += [f"$$\n{b.latex}\n$$" if b.display else f"${b.latex}$", ""]
            elif isinstance(b, Code):
                out += ["```", b.text, "```", ""]
            elif isinstance(b, Table):
                out.append("| " + " | ".join(_cell(h) for h in b.header) + " |")
                out.append("|" + "---|" * len(b.header))
                for row in b.rows:
                    out.append("| " + " | ".join(_cell(c) for c in row) + " |")
                out.append("")
                if b.caption:
                    out += [f"*{b.caption}*", ""]
            elif isinstance(b, Figure):
                out += [f"![{b.name}]({figure_file(report, b)})", "", f"*{b.caption}*", ""]
    return "\n".join(out).rstrip() + "\n"
