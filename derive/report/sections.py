"""What the report says about one serial spec: its sections, built from the model.

Each builder returns a :class:`~derive.report.document.Section`. Sections whose data comes
from a capability that has not landed (the factored singularity conditions of
``derive singularities``, the verification table of ``derive verify``, the emitted
functions' op counts) are marked pending with the reason, and show nothing invented.
"""
from __future__ import annotations

import math
import pathlib

import numpy as np
import sympy as sp

from derive.analysis.manipulability import (Isotropy, TaskJacobian, condition_number,
                                            force_ellipsoid, grid_evaluator, isotropy, joint_range,
                                            nominal_configuration, part_jacobian, part_rows,
                                            simplest_frame, solution_text, velocity_ellipsoid,
                                            yoshikawa, yoshikawa_symbolic)
from derive.analysis.statics import (WRENCH_ROWS, inward_recursion, joint_torques,
                                     joint_torques_by_recursion, wrench_symbols)
from derive.kinematics.serial import ROWS, SerialModel
from derive.printing import notation
from derive.printing.progress import Progress
from derive.report import figures
from derive.report.document import Code, Line, Math, Section, Table, Text

LONG_LATEX = 420          # longer entries are shown as text, not typeset
CHECK_CONFIGS = 8
SYMBOLIC_MAX_JOINTS = 4   # tau and w printed (and proved in the trig ring) up to this size


def _wrench_names() -> dict[sp.Symbol, str]:
    names = {}
    for prefix, mark in (("", ""), ("t", "'")):
        for sym, row in zip(wrench_symbols(prefix), WRENCH_ROWS):
            names[sym] = f"{row[0]}{mark}_{{{row[1]}}}"
    return names


_SYMBOL_NAMES = _wrench_names()


def _tex(expr: sp.Expr, model: SerialModel) -> Math | Code:
    latex = notation.TrigLatexPrinter(model.q, {"symbol_names": _SYMBOL_NAMES}).doprint(expr)
    if len(latex) > LONG_LATEX:
        return Code(notation.text(expr, model.q))
    return Math(latex)


def number_text(value: float) -> str:
    if value == 0 or math.isfinite(value) and 1e-3 <= abs(value) < 1e5:
        return f"{value:.6g}"
    return f"{value:.3e}"


def _entries(M: sp.Matrix, model: SerialModel, row_names, col_names, caption: str) -> Table:
    """A matrix as one line per entry, grouped by column (wide matrices stay readable)."""
    rows = []
    for c, cname in enumerate(col_names):
        for r, rname in enumerate(row_names):
            rows.append((cname if r == 0 else "", rname, _tex(M[r, c], model)))
    return Table(("column", "entry", "value"), tuple(rows), caption)


# -- spec ----------------------------------------------------------------------------------------
def spec_section(model: SerialModel) -> Section:
    spec = model.spec
    q = model.q
    s = Section("Robot")
    described = {"standard": " (standard DH: T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i))",
                 "modified": " (Craig's modified DH: T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) "
                             "Rz(theta_i) Tz(d_i))",
                 "urdf": f" (a URDF chain: {shown_path(spec.urdf)} ({spec.base_link} -> "
                         f"{spec.tip_link}))" if spec.convention == "urdf" else ""
                 }[spec.convention]
    s.blocks.append(Line((f"{spec.name}: {spec.n} joints, convention {spec.convention}"
                          f"{described}, spec file {shown_path(spec.path)}.",)))
    if spec.parameters:
        s.blocks.append(Table(("parameter", "default value"),
                              tuple((Math(notation.latex(spec.symbols[k], q)), number_text(float(v)))
                                    for k, v in spec.parameters.items()),
                              "Named geometry (kept symbolic in every formula below)."))
    if spec.convention == "urdf":
        s.blocks.append(Text("URDF geometry: " + spec.snap_summary() + "."))
        s.blocks.append(_urdf_table(model))
        return s
    a_name, alpha_name = ("a", "alpha") if spec.convention == "standard" else \
        ("a_{i-1}", "alpha_{i-1}")
    rows = []
    for i, j in enumerate(spec.joints):
        var = j.variable_value(q[i])
        theta = var if j.type == "revolute" else j.theta
        d = j.d if j.type == "revolute" else var
        lim = "" if j.qlim is None else "[" + ", ".join(j.qlim_text) + "]"
        rows.append((str(i + 1), j.type, Math(notation.latex(j.a, q)),
                     Math(notation.latex(j.alpha, q)), Math(notation.latex(theta, q)),
                     Math(notation.latex(d, q)), lim))
    s.blocks.append(Table(("joint", "type", a_name, alpha_name, "theta", "d", "qlim"),
                          tuple(rows), "DH table; the joint variables are q1..qN."))
    for what, pose in (("base", spec.base), ("tool", spec.tool)):
        if pose is not None and not pose.is_identity:
            s.blocks.append(Line((f"{what} transform: xyz = (" +
                                  ", ".join(as_written(v, q) for v in pose.xyz) +
                                  "), rpy = (" + ", ".join(as_written(v, q) for v in pose.rpy)
                                  + ")",)))
    return s


def as_written(value: sp.Expr, q) -> str:
    """A spec value as a person wrote it: decimals in their shortest form (0.05, not
    0.0500000000000000), anything else in the compact notation."""
    if isinstance(value, sp.Float):
        return format(float(value), ".15g")
    return notation.text(value, q)


def shown_path(path: str) -> str:
    """A path as a shared report should show it: relative to the working directory when it
    lies below it (the user gave it that way or could have), else as given."""
    p = pathlib.Path(path)
    if p.is_absolute():
        try:
            return p.relative_to(pathlib.Path.cwd()).as_posix()
        except ValueError:
            return path
    return path


def _urdf_table(model: SerialModel) -> Table:
    spec = model.spec
    rows = []
    for i, j in enumerate(spec.joints):
        lim = "" if j.qlim is None else \
            f"[{number_text(float(j.qlim[0]))}, {number_text(float(j.qlim[1]))}]"
        last = j.origins[-1] if j.origins else None
        origin = "" if last is None else (
            "xyz (" + ", ".join(number_text(float(v)) for v in last.xyz) + "), rpy (" +
            ", ".join(number_text(float(v)) for v in last.rpy) + ")")
        rows.append((f"q{i + 1}", j.name, j.type, f"{j.parent} -> {j.child}",
                     "(" + ", ".join(number_text(float(v)) for v in j.axis) + ")", origin, lim))
    return Table(("variable", "joint", "type", "links", "axis", "origin", "limits"),
                 tuple(rows), "Moving joints of the chain; the origin is the joint's own "
                 "<origin> (fixed joints before it are folded into the chain).")


def kinematics_section(model: SerialModel, progress: Progress, rng: np.random.Generator
                       ) -> Section:
    s = Section("Forward kinematics and Jacobian")
    s.blocks.append(Line(("Notation of the seeds: ", Math("s_{1} = \\sin q_{1}"), ", ",
                          Math("c_{23} = \\cos(q_{2} + q_{3})"),
                          ". Twists are [v; w], linear rows first; J is the geometric Jacobian "
                          "of the tool origin, both parts in the base frame.")))
    with progress.step("forward kinematics"):
        T = model.fk
    names = ["R11", "R21", "R31", "px", "R12", "R22", "R32", "py", "R13", "R23", "R33", "pz"]
    entries = []
    for c in range(4):
        for r in range(3):
            entries.append((names[4 * c + r] if c < 3 else ("px", "py", "pz")[r],
                            _tex(T[r, c], model)))
    s.blocks.append(Table(("entry", "value"), tuple(entries),
                          "Tool pose in the base frame: rotation columns, then position."))
    with progress.step("Jacobian"):
        J = model.J
    cols = [f"q{i + 1} ({j.type})" for i, j in enumerate(model.spec.joints)]
    s.blocks.append(_entries(J, model, ROWS, cols, f"J ({J.rows} x {J.cols}), by column."))
    with progress.step("Jacobian check"):
        err, scale = jacobian_fd_error(model, rng)
    s.blocks.append(Table(("check", "configurations", "max abs difference", "max abs entry"),
                          (("J against central differences of the forward kinematics "
                            "(h = 1e-6)", str(CHECK_CONFIGS), number_text(err), number_text(scale)),), ""))
    return s


def jacobian_fd_error(model: SerialModel, rng: np.random.Generator) -> tuple[float, float]:
    """max |J - J_fd| over random configurations, J_fd from differences of the tool pose:
    position rows from dp/dq, angular rows from the skew part of (dR/dq) R^T."""
    values = model.spec.parameter_values()
    fT = grid_evaluator(model.fk, model.q, values)
    fJ = grid_evaluator(model.J, model.q, values)
    h = 1e-6
    err = scale = 0.0
    for _ in range(CHECK_CONFIGS):
        q = _random_q(model, rng)
        J = fJ(*q)
        R = fT(*q)[:3, :3]
        Jfd = np.zeros_like(J)
        for k in range(model.n):
            dq = np.zeros(model.n)
            dq[k] = h
            Tp, Tm = fT(*(q + dq)), fT(*(q - dq))
            Jfd[:3, k] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            Wm = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ R.T
            Jfd[3:, k] = (Wm[2, 1], Wm[0, 2], Wm[1, 0])
        err = max(err, float(np.max(np.abs(J - Jfd))))
        scale = max(scale, float(np.max(np.abs(J))))
    return err, scale


# -- statics -------------------------------------------------------------------------------------
def statics_section(model: SerialModel, progress: Progress, rng: np.random.Generator
                    ) -> Section:
    s = Section("Statics")
    s.blocks.append(Line((
        "The tool applies the wrench ", Math("\\gamma = [f;\\, n]"),
        " (force, and moment about the tool origin, both in the base frame). The joint torques "
        "(forces for prismatic joints) that hold it are ", Math("\\tau = J^{T} \\gamma"),
        " (virtual work). The second route is the inward recursion of seed 000, ",
        Math("f_{i} = R\\, f_{i+1}"), ", ", Math("n_{i} = R\\, n_{i+1} + O_{i+1} \\times f_{i+1}"),
        ", with ", Math("\\tau_{i} = n_{i} \\cdot z_{i}"), " (revolute) or ",
        Math("f_{i} \\cdot z_{i}"), " (prismatic); it never forms J.")))
    W = wrench_symbols()
    with progress.step("joint torques tau = J^T gamma"):
        tau = joint_torques(model)
    with progress.step("inward force/moment recursion"):
        tau_rec = joint_torques_by_recursion(model)
    if model.n <= SYMBOLIC_MAX_JOINTS:
        s.blocks.append(Table(("torque", "tau = J^T gamma"),
                              tuple((f"tau{i + 1}", _tex(tau[i], model))
                                    for i in range(model.n)), ""))
        tw = wrench_symbols("t")
        with progress.step("recursion in the tool frame"):
            rec = inward_recursion(model, tw[:3], tw[3:])
        s.blocks.append(Table(
            ("torque", "by the recursion, tool-frame wrench (f', n')"),
            tuple((f"tau{i + 1}", _tex(rec.tau[i], model)) for i in range(model.n)),
            "The same torques with the wrench given in the tool frame, as seed 000 writes "
            "its 3R example."))
    else:
        s.blocks.append(Line((f"With {model.n} joints each tau_i = (column i of J) . gamma; "
                              "the entries are J's (above), so they are not repeated.",)))
    with progress.step("statics check"):
        f1 = grid_evaluator(tau, list(model.q) + list(W), model.spec.parameter_values())
        f2 = grid_evaluator(tau_rec, list(model.q) + list(W), model.spec.parameter_values())
        err = 0.0
        scale = 0.0
        for _ in range(CHECK_CONFIGS):
            x = np.concatenate([_random_q(model, rng), rng.uniform(-10, 10, 6)])
            a, b = f1(*x), f2(*x)
            err = max(err, float(np.max(np.abs(a - b))))
            scale = max(scale, float(np.max(np.abs(a))))
    s.blocks.append(Table(("check", "configurations", "max abs difference", "max abs tau"),
                          (("J^T gamma against the recursion (random q, random gamma)",
                            str(CHECK_CONFIGS), number_text(err), number_text(scale)),), ""))
    return s


def _random_q(model: SerialModel, rng: np.random.Generator) -> np.ndarray:
    return np.array([rng.uniform(*joint_range(model, k)) for k in range(model.n)])


# -- manipulability --------------------------------------------------------------------------------
def manipulability_section(model: SerialModel, task: TaskJacobian, progress: Progress
                           ) -> tuple[Section, list[Isotropy]]:
    s = Section("Manipulability")
    s.blocks.append(Line((
        "With unit joint rates the tool velocity lies on the ellipsoid ",
        Math("v^{T} (J J^{T})^{-1} v = 1"), ": semi-axes are the singular values ",
        Math("\\sigma_i"), " of J, directions its left singular vectors; the force ellipsoid ",
        Math("f^{T} J J^{T} f = 1"), " has semi-axes ", Math("1/\\sigma_i"),
        " along the same directions. Yoshikawa's measure ",
        Math("w = \\sqrt{\\det(J J^{T})}"), ", condition number ",
        Math("\\kappa = \\sigma_{max} / \\sigma_{min}"),
        ". Linear and angular parts are taken separately (their units differ); rows that "
        "vanish identically are left out.")))
    q0 = nominal_configuration(model)
    values = model.spec.parameter_values()
    rows = []
    isos: list[Isotropy] = []
    for part in ("linear", "angular"):
        Jp, names = part_jacobian(model, part)  # type: ignore[arg-type]
        if not names:
            continue
        Jn = grid_evaluator(Jp, model.q, values)(*q0)
        ve, fe = velocity_ellipsoid(Jn), force_ellipsoid(Jn)
        dirs = "; ".join("(" + ", ".join(f"{x:.4f}" for x in ve.directions[:, k]) + ")"
                         for k in range(len(names)))
        rows.append((f"{part} ({' '.join(names)})",
                     ", ".join(number_text(x) for x in ve.semi_axes),
                     ", ".join(number_text(x) for x in fe.semi_axes), dirs,
                     number_text(yoshikawa(Jn)), number_text(condition_number(Jn))))
    s.blocks.append(Table(("part", "velocity semi-axes sigma_i", "force semi-axes 1/sigma_i",
                           "directions u_i", "w", "kappa"), tuple(rows),
                          "At the nominal configuration q = (" +
                          ", ".join(f"{x:.4g}" for x in q0) + ")."))
    if model.n <= SYMBOLIC_MAX_JOINTS:
        with progress.step("Yoshikawa measure (symbolic)"):
            lines = []
            for part in ("linear", "angular"):
                # w is frame-invariant: take the frame where the part is simplest
                frame = simplest_frame(model, part)  # type: ignore[arg-type]
                Jp, names = part_jacobian(model, part, frame)  # type: ignore[arg-type]
                if len(names) >= 2:
                    lines.append((f"{part} ({' '.join(names)})",
                                  _tex(yoshikawa_symbolic(Jp, model), model)))
            lines.append((f"task ({' '.join(task.names)})",
                          _tex(yoshikawa_symbolic(task.matrix, model), model)))
        s.blocks.append(Table(("Jacobian", "w"), tuple(lines),
                              "Yoshikawa's measure, factored in the ring of s_i, c_i."))
        s.blocks.append(Text("Isotropy (all sigma_i equal: J^T J = lambda I, or J J^T = lambda I "
                             "for a wide part) is solved symbolically for the joints it "
                             "involves and all but one geometry parameter."))
        with progress.step("isotropy conditions"):
            for part in ("linear", "angular"):
                if len(part_rows(model.J, part)) >= 2:  # type: ignore[arg-type]
                    isos.append(isotropy(model, part))  # type: ignore[arg-type]
        for iso in isos:
            s.blocks.extend(_isotropy_blocks(iso, model))
    else:
        s.blocks.append(Text(f"Symbolic measures and isotropy are derived for arms of up to "
                             f"{SYMBOLIC_MAX_JOINTS} joints; this one has {model.n} (see the "
                             "manipulability map below for w over two joints)."))
    return s, isos


def _isotropy_blocks(iso: Isotropy, model: SerialModel) -> list:
    out: list = []
    head = f"Isotropy of the {iso.part} part ({' '.join(iso.rows)}), conditions written in " \
           f"frame {iso.frame}:"
    out.append(Text(head))
    if not iso.conditions:
        out.append(Text("no conditions (the Gram matrix is a multiple of I everywhere)."))
        return out
    out.append(Table(("condition", ""), tuple((_tex(c, model), "= 0")
                                            for c in iso.conditions), ""))
    if any(c.is_number for c in iso.conditions):
        out.append(Text("A condition is a non-zero constant: this part is never isotropic."))
    elif not iso.solved:
        out.append(Text("More unknowns than equations: the isotropic set is a family, "
                        "left as the conditions above."))
    elif not iso.solutions:
        out.append(Text(f"No real solution for {', '.join(map(str, iso.unknowns))} with "
                        "positive lengths inside the joint limits: never isotropic."))
    else:
        out.append(Table(("isotropic solutions",),
                         tuple((Code(solution_text(sol, model)),) for sol in iso.solutions),
                         ""))
    if iso.unit_dependent:
        out.append(Text("Revolute and prismatic columns mix here, so this answer depends on "
                        "the length unit (seed 000's caution about the condition number)."))
    return out


# -- singularities ---------------------------------------------------------------------------------
def singularity_section(model: SerialModel, progress: Progress) -> tuple[Section, object, list]:
    """The factored conditions of ``derive singularities`` (:mod:`derive.analysis.singularities`): det J over
    the rows it chooses, one ``factor = 0`` per line with the joints, the solutions and the
    meaning. Returns the section, the analysis (None if it could not be made) and the
    conditions."""
    from derive.analysis.singularities.conditions import explain
    from derive.analysis.singularities.determinant import analyse
    from derive.errors import SpecError
    from derive.printing.factors import product_text, sum_text
    from derive.simplify.trig import NotTrigPolynomial
    s = Section("Singularity conditions")
    try:
        with progress.step("singularity conditions"):
            result = analyse(model)
            conditions = explain(result)
    except (SpecError, NotTrigPolynomial, ValueError) as exc:
        s.blocks.append(Text(f"derive singularities could not analyse this chain: {exc}"))
        return s, None, []
    q = model.q
    det = result.determinant
    rows = " ".join(result.rows)
    if result.tall:
        what = (f"det(J^T J), the sum of the squared {model.n}x{model.n} minors (fewer joints "
                "than rows: the conditions are the minors' common factors)")
    elif result.redundant:
        what = "det(J J^T), the sum of the squared maximal minors (a redundant arm)"
    else:
        what = "det J"
    s.blocks.append(Line((f"From derive singularities: {what} over rows {rows}, factored in "
                          "the ring of s_i, c_i:",)))
    latex = product_text(det, q, notation.latex, times=" ")
    s.blocks.append(Math(latex, display=True) if len(latex) <= LONG_LATEX else
                    Code(product_text(det, q)))
    rows_out = []
    for c in conditions:
        sols = " or ".join(sp.sstr(v) for v in c.solutions)
        if c.note:
            sols = f"{sols} ({c.note})" if sols else c.note
        body = sum_text(c.factor.expr, q, notation.latex)
        cell = Math(body + " = 0") if len(body) <= LONG_LATEX else \
            Code(sum_text(c.factor.expr, q) + " = 0")
        rows_out.append((cell, " ".join(f"q{j + 1}" for j in c.joints), sols, c.label))
    for e, _ in det.architecture:
        rows_out.append((Math(notation.latex(e, q) + " = 0"), "-", "",
                         "architecture: singular at every configuration"))
    if rows_out:
        s.blocks.append(Table(("condition", "joints", "solutions", "meaning"), tuple(rows_out),
                              "One factor per line; each factor's zero set is verified against "
                              "the rank of J by the singularity analysis."))
    else:
        s.blocks.append(Text("None: the determinant never vanishes."))
    s.blocks.append(Text(f"The same as data: derive singularities {shown_path(model.spec.path)} "
                         "--format json."))
    return s, result, conditions


# -- verification of the emitted code ---------------------------------------------------------------
VERIFY_CONFIGS = 8


def verification_section(spec_path: str, progress: Progress, *, run: bool = True,
                         base_link: str | None = None, tip_link: str | None = None,
                         snap="spec") -> tuple[Section, list[tuple], bool]:
    """``derive verify`` on this spec: every emitted function compiled (gcc and clang; double,
    float, runtime parameters), run and compared with its references. Returns the section,
    the op counts of the emitted expression functions (name, ops summary) and whether every
    check passed (True when verification was not run). ``base_link``, ``tip_link``, ``snap``:
    the chain of a ``.urdf`` file and its recognition, as the report loaded it."""
    from derive.codegen import verify
    from derive.codegen.build import NoProvider
    from derive.codegen.straightline import lower
    from derive.codegen.unit import ExprFunction
    from derive.errors import SpecError
    s = Section("Verification of the emitted code")
    try:
        with progress.step("generating code"):
            prep = verify.prepare(spec_path, base_link=base_link, tip_link=tip_link, snap=snap)
    except NoProvider as exc:
        s.blocks.append(Text(f"Not run: {exc.message}."))
        return s, [], True
    unit = prep.units[verify.VARIANTS[0]]
    with progress.step("op counts of the emitted code"):
        ops = [(f.name, lower(f).ops.summary()) for f in unit.functions
               if isinstance(f, ExprFunction)]
    if not run:
        s.blocks.append(Text("Not run (--no-verify)."))
        return s, ops, True
    try:
        with progress.step(f"derive verify ({VERIFY_CONFIGS} configurations, compile and "
                           "compare)"):
            result = verify.run_checks(prep, configs=VERIFY_CONFIGS)
    except SpecError as exc:
        s.blocks.append(Text(f"Not run: {exc.message}."))
        return s, ops, True
    s.blocks.append(Text(f"derive verify {shown_path(spec_path)}: {len(result.scores)} checks at "
                         f"{VERIFY_CONFIGS} random configurations; "
                         + ("all passed." if result.ok else
                            f"{sum(not x.ok for x in result.scores)} FAILED.")))
    rows = []
    for name in [f.name for f in unit.functions]:
        mine = [x for x in result.scores if x.function == name]
        numeric = [x for x in mine if x.numeric and x.samples]
        double = [x.max_abs for x in numeric if "float" not in x.check]
        single = [x.max_abs for x in numeric if "float" in x.check]
        refs = sorted({x.check.split(" vs ", 1)[1] for x in numeric if " vs " in x.check})
        rows.append((name, f"{sum(x.ok for x in mine)}/{len(mine)}",
                     number_text(max(double, default=0.0)), number_text(max(single, default=0.0)),
                     "; ".join(refs)))
    s.blocks.append(Table(("function", "checks passed", "max abs error (double)",
                           "max abs error (float)", "compared with"), tuple(rows),
                          "Worst absolute errors over every build (gcc and clang; double, "
                          "float, runtime parameters) and reference; tolerances 1e-10 + "
                          "1e-10 |x| (double), 2e-5 + 2e-5 |x| (float)."))
    s.blocks.append(Code(result.table() + "\n" + "\n".join(result.lines)))
    return s, ops, result.ok


# -- op counts and timings -------------------------------------------------------------------------
def timing_section(model: SerialModel | None, progress: Progress,
                   expressions: dict[str, sp.Matrix],
                   emitted_ops: list[tuple] = ()) -> Section:
    s = Section("Operation counts and timings")
    if emitted_ops:
        s.blocks.append(Table(("emitted function", "operations (as printed in C)"),
                              tuple(emitted_ops), "From the code generator's lowering: shared "
                              "sin/cos and common subexpressions, before compiler "
                              "optimisation."))
    rows = []
    for name, M in expressions.items():
        raw = sp.count_ops(list(M))
        repl, reduced = sp.cse(list(M))
        shared = sum(sp.count_ops(e) for _, e in repl) + sp.count_ops(reduced)
        rows.append((name, f"{M.rows} x {M.cols}", str(raw), str(shared)))
    s.blocks.append(Table(("expression", "shape", "operations", "after common subexpressions"),
                          tuple(rows), "sympy's count_ops of the symbolic results."))
    s.blocks.append(Table(("step", "seconds"),
                          tuple((k, f"{v:.3f}") for k, v in progress.seconds.items()),
                          "Wall-clock time of each step of this report (the plots included), "
                          "on the machine that built it."))
    return s


# -- figures ----------------------------------------------------------------------------------------
def figure_section(model: SerialModel, task: TaskJacobian, progress: Progress,
                   factors: list[tuple[sp.Expr, str]] = ()) -> Section:
    s = Section("Figures")
    if model.n < 2:
        # every figure is drawn over two joints (the ellipses' grid, the maps' plane)
        s.blocks.append(Text("No figures: they are drawn over a grid of two joints, and this "
                             "chain has one."))
        return s
    if figures.is_planar(model):
        with progress.step("velocity and force ellipses"):
            s.blocks.append(figures.planar_ellipses(model))
    else:
        Jv, names = part_jacobian(model, "linear")
        if len(names) == 3:
            q0 = nominal_configuration(model)
            J = grid_evaluator(Jv, model.q, model.spec.parameter_values())(*q0)
            if np.linalg.matrix_rank(J) == 3:
                with progress.step("velocity ellipsoid sections"):
                    s.blocks.append(figures.ellipsoid_sections(
                        J, f"{model.spec.name}: velocity ellipsoid of the tool origin at the "
                        "nominal configuration",
                        "Sections by the coordinate planes of the base frame and a 3-D view of "
                        "{J_v q̇ : |q̇| = 1} at q = (" + ", ".join(f"{x:.4g}" for x in q0) +
                        "); red: principal axes sigma_i u_i."))
    with progress.step("choosing the joints of the maps"):
        joints = figures.choose_map_joints(model, task)
    with progress.step("manipulability map"):
        s.blocks.append(figures.manipulability_map(model, task, joints))
    if task.square or factors:
        with progress.step("singular loci"):
            s.blocks.append(figures.singular_loci(model, task, joints, factors))
    else:
        s.blocks.append(Text(f"No singular-loci plot: the task Jacobian is "
                             f"{task.matrix.rows} x {task.matrix.cols} ({task.why}), so det J "
                             "is not defined, and no factored conditions are available; "
                             "w = 0 in the map marks its singular set."))
    return s
