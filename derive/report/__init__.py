"""``derive report``: what a person reads about one robot, as Markdown and as one
self-contained HTML page.

:func:`build_report` derives everything and returns a :class:`~.document.Report` (sections of
blocks, figures with the numbers behind them); :func:`write_report` renders it and writes the
files only once everything has been built, so a failure leaves no half-written report.
"""
from __future__ import annotations

import pathlib
from typing import TextIO

import numpy as np

from derive.printing.progress import Progress
from derive.report.document import Report, Section
from derive.report.sections import (figure_section, kinematics_section,
                                    manipulability_section, singularity_section, spec_section,
                                    statics_section, timing_section, verification_section)

SEED = 20261213


def build_report(spec_path: str, *, stream: TextIO | None = None, progress: bool = True,
                 base_link: str | None = None, tip_link: str | None = None,
                 verify: bool = True, snap="spec") -> Report:
    """Everything the report shows; ``verify`` runs ``derive verify`` (compiles the emitted
    code, seconds) for its section; ``snap``: URDF recognition, as for
    :func:`derive.spec.load.load_spec`."""
    from derive.analysis.manipulability import task_jacobian
    from derive.analysis.statics import joint_torques
    from derive.kinematics.model import load_serial_model
    from derive.spec.load import load_spec
    spec = load_spec(spec_path, base_link=base_link, tip_link=tip_link, snap=snap)
    if spec.kind == "closed_chain":
        return _closed_report(spec_path, stream, progress, verify)
    model = load_serial_model(spec_path, base_link=base_link, tip_link=tip_link, snap=snap)
    name = model.spec.name
    prog = Progress("report", name, enabled=progress, stream=stream, budget_stages=True)
    rng = np.random.default_rng(SEED)
    sections: list[Section] = [spec_section(model), kinematics_section(model, prog, rng),
                               statics_section(model, prog, rng)]
    singular, analysis, conditions = singularity_section(model, prog)
    with prog.step("task Jacobian"):
        # the rows the singularity analysis chose, so that maps, loci and conditions agree
        task = task_jacobian(model, analysis.rows if analysis is not None else None)
    manip, _ = manipulability_section(model, task, prog)
    sections.append(manip)
    sections.append(singular)
    factors = [(c.factor.expr, c.label) for c in conditions]
    sections.append(figure_section(model, task, prog, factors))
    verification, emitted_ops, verified = verification_section(
        spec_path, prog, run=verify, base_link=base_link, tip_link=tip_link, snap=snap)
    sections.append(verification)
    _typeset(sections, prog)
    with prog.step("operation counts"):
        exprs = {"forward kinematics T": model.fk[:3, :], "Jacobian J": model.J,
                 "joint torques J^T gamma": joint_torques(model)}
    sections.append(timing_section(model, prog, exprs, emitted_ops))
    return Report(name=name, title=f"derive report: {name}", sections=sections,
                  seconds=dict(prog.seconds), verified=verified)


def _closed_report(spec_path: str, stream, progress: bool, verify: bool) -> Report:
    from derive.report.closed import closed_sections
    from derive.spec.load import load_spec
    name = load_spec(spec_path).name
    prog = Progress("report", name, enabled=progress, stream=stream, budget_stages=True)
    name, sections, exprs, _, _ = closed_sections(spec_path, prog)
    verification, emitted_ops, verified = verification_section(spec_path, prog, run=verify)
    sections.append(verification)
    _typeset(sections, prog)
    sections.append(timing_section(None, prog, exprs, emitted_ops))
    return Report(name=name, title=f"derive report: {name} (closed chain)", sections=sections,
                  seconds=dict(prog.seconds), verified=verified)


def _typeset(sections: list[Section], prog: Progress) -> None:
    """Render every formula once, timed as a step (the HTML writer then reads the cache)."""
    from derive.report import mathsvg
    from derive.report.document import section_formulas
    latex = sorted(set(section_formulas(sections)))
    with prog.step(f"typesetting {len(latex)} formulas"):
        for text in latex:
            try:
                mathsvg.svg(text)
            except mathsvg.FormulaError:
                pass                       # the page shows such a formula as text


def render_report(report: Report) -> dict[str, bytes]:
    """File name -> contents: ``<name>.md``, ``<name>.html`` and the figures' PNGs."""
    from derive.report import html, markdown
    files = {f"{report.name}.md": markdown.render(report).encode("utf-8"),
             f"{report.name}.html": html.render(report).encode("utf-8")}
    for fig in report.figures():
        files[markdown.figure_file(report, fig)] = fig.png
    return files


def write_report(report: Report, outdir: str | pathlib.Path) -> list[pathlib.Path]:
    files = render_report(report)
    out = pathlib.Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, data in files.items():
        p = out / name
        p.write_bytes(data)
        paths.append(p)
    return paths


__all__ = ["build_report", "render_report", "write_report", "Report"]
