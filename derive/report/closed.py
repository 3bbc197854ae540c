"""The report of a closed chain (``kind: closed_chain``): loop closure, J_eq, statics and
manipulability from J_eq, the closed-chain singularity analysis, velocity-ellipsoid sections.

Everything numeric is taken at the spec's home configuration (passive variables solved by the
closed-chain model's Newton iteration); the ellipsoids, measures and condition numbers are
:mod:`derive.analysis.manipulability`'s, applied to J_eq's linear and angular parts separately.
"""
from __future__ import annotations

import numpy as np
import sympy as sp

from derive.analysis.manipulability import (condition_number, force_ellipsoid, velocity_ellipsoid,
                                            yoshikawa)
from derive.printing.progress import Progress
from derive.report import figures
from derive.report.document import Code, Line, Math, Section, Table, Text
from derive.report.sections import LONG_LATEX, number_text, shown_path

ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")


def _tex(expr: sp.Expr, spec) -> Math | Code:
    from derive.printing import closed as printing
    latex = printing.latex(expr, spec)
    return Math(latex) if len(latex) <= LONG_LATEX else Code(printing.text(expr, spec))


def _matrix(M: sp.Matrix, spec, row_names, col_names, caption: str) -> Table:
    rows = []
    for c, cname in enumerate(col_names):
        for r, rname in enumerate(row_names):
            rows.append((cname if r == 0 else "", rname, _tex(M[r, c], spec)))
    return Table(("column", "entry", "value"), tuple(rows), caption)


def closed_sections(spec_path: str, progress: Progress
                    ) -> tuple[str, list[Section], dict[str, sp.Matrix], object, tuple]:
    """(name, sections, symbolic expressions for op counts, model, (theta, phi) at home)."""
    from derive.analysis import closed_statics as statics
    from derive.kinematics import closed_solve as solve
    from derive.kinematics.closed import ClosedChainModel
    from derive.printing import closed as printing
    from derive.spec.load import load_spec
    spec = load_spec(spec_path)
    with progress.step("closed-chain model (eta, K, K*, J, J*)"):
        model = ClosedChainModel(spec)
    with progress.step("home configuration (Newton on the passive variables)"):
        theta, phi = solve.home_configuration(model)
    th_names = [str(s) for s in model.theta]
    ph_names = [str(s) for s in model.phi]
    sections: list[Section] = []

    s = Section("Mechanism")
    s.blocks.append(Line((f"{spec.name}: closed chain, {model.n} actuated and {model.m} passive "
                          f"variables, {len(model.eta)} loop-closure equations, spec file "
                          f"{shown_path(spec.path)}. {printing.legend(spec)}.",)))
    s.blocks.append(Table(("variable", "kind", "type", "home value"), tuple(
        [(v.name, "actuated", v.type, number_text(float(x))) for v, x in zip(spec.actuated, theta)]
        + [(v.name, "passive", v.type, number_text(float(x))) for v, x in zip(spec.passive, phi)]),
        "Home: the spec's values with the passive ones solved to |eta| < 1e-12."))
    if spec.parameters:
        s.blocks.append(Table(("parameter", "default value"), tuple(
            (k, number_text(float(v))) for k, v in spec.parameters.items()), ""))
    s.blocks.append(Table(("equation", "eta = 0"), tuple(
        (label, _tex(e, spec)) for label, e in zip(model.eta_labels, model.eta)), ""))
    sections.append(s)

    s = Section("Loop closure and the equivalent Jacobian")
    s.blocks.append(Line(("K = d eta / d theta and K* = d eta / d phi; with the output twist ",
                          "[v; w] = J theta-dot + J* phi-dot, ",
                          Math("J_{eq} = J - J^{*} K^{*-1} K"), " (seed 000).")))
    with progress.step("K and K*"):
        K, Ks = model.K, model.Kstar
    s.blocks.append(_matrix(K, spec, [f"eta{i + 1}" for i in range(K.rows)], th_names,
                            f"K ({K.rows} x {K.cols})"))
    s.blocks.append(_matrix(Ks, spec, [f"eta{i + 1}" for i in range(Ks.rows)], ph_names,
                            f"K* ({Ks.rows} x {Ks.cols})"))
    Jeq, status = solve.jacobian_eq(model, theta, phi)
    rows = [i for i in range(6) if np.any(np.abs(Jeq[i]) > 0)]
    s.blocks.append(Table(("row", *th_names), tuple(
        (ROWS[i], *[f"{x:.4f}" for x in Jeq[i]]) for i in range(6)),
        "J_eq at home, by a linear solve with K* (rows vx vy vz: the output point; wx wy wz: "
        "the output body)."))
    with progress.step("J_eq check (re-solving the passive variables)"):
        Jfd = solve.jacobian_eq_by_resolving(model, theta, phi)
    err = float(np.max(np.abs(Jeq - Jfd)))
    s.blocks.append(Table(("check", "max abs difference", "max abs entry"), ((
        "J_eq against central differences along theta with the passive variables re-solved "
        "(no K, K* or J)", number_text(err), number_text(float(np.max(np.abs(Jeq))))),), ""))
    sections.append(s)

    s = Section("Statics")
    s.blocks.append(Line(("Actuator forces (torques) balancing a wrench F = [f; n] at the output "
                          "point (moment about it, base frame): ", Math("\\tau = J_{eq}^{T} F"),
                          ", by virtual work.")))
    unit = [("fz = 1 N", np.array([0, 0, 1.0, 0, 0, 0])),
            ("fx = 1 N", np.array([1.0, 0, 0, 0, 0, 0])),
            ("nz = 1 N m", np.array([0, 0, 0, 0, 0, 1.0]))]
    trows = []
    for label, F in unit:
        tau, st = statics.actuator_forces(model, theta, phi, F)
        trows.append((label, ", ".join(f"{x:.5g}" for x in tau)))
    s.blocks.append(Table(("wrench", f"tau ({', '.join(th_names)})"), tuple(trows),
                          "At home."))
    H = statics.force_matrix_numeric(model, theta, phi)
    if H is not None:
        Hp = statics.wrench_transform_to_point(solve.output_point(model, theta, phi)) @ H
        res = float(np.max(np.abs(Hp @ Jeq.T - np.eye(model.n))))
        s.blocks.append(Text(f"Force matrix H of the legs (columns [s_i; b_i x s_i]): with "
                             f"moments about the output point, H_p J_eq^T = I to {res:.1e}."))
    sections.append(s)

    s = Section("Manipulability")
    s.blocks.append(Text("Velocity ellipsoid {J_eq theta-dot : |theta-dot| = 1}: semi-axes the "
                         "singular values sigma_i of J_eq, directions its left singular "
                         "vectors; force ellipsoid semi-axes 1/sigma_i along the same "
                         "directions; linear and angular parts separately."))
    mrows = []
    for part, idx in (("linear", [0, 1, 2]), ("angular", [3, 4, 5])):
        use = [i for i in idx if i in rows]
        if not use:
            continue
        A = Jeq[use]
        ve, fe = velocity_ellipsoid(A), force_ellipsoid(A)
        dirs = "; ".join("(" + ", ".join(f"{x:.4f}" for x in ve.directions[:, k]) + ")"
                         for k in range(len(use)))
        mrows.append((f"{part} ({' '.join(ROWS[i] for i in use)})",
                      ", ".join(number_text(x) for x in ve.semi_axes),
                      ", ".join(number_text(x) for x in fe.semi_axes), dirs, number_text(yoshikawa(A)),
                      number_text(condition_number(A))))
    s.blocks.append(Table(("part", "velocity semi-axes sigma_i", "force semi-axes 1/sigma_i",
                           "directions u_i", "w", "kappa"), tuple(mrows), "At home."))
    sections.append(s)

    s = Section("Singularity conditions")
    with progress.step("closed-chain singularities (derive singularities)"):
        from derive.analysis.singularities.closed import conditions, parse_rows
        from derive.printing.closed_singularities import conditions_text
        rows_shown = parse_rows(None, model)
        text = conditions_text(model, rows_shown, conditions(model, rows_shown))
    s.blocks.append(Text("From derive singularities (gain: det K* = 0; loss: rank J_eq drops; "
                         "constraint: rank [K K*] < m):"))
    s.blocks.append(Code(text.rstrip()))
    sections.append(s)

    s = Section("Figures")
    if all(i in rows for i in (0, 1, 2)) and np.linalg.matrix_rank(Jeq[:3]) == 3:
        with progress.step("velocity ellipsoid sections"):
            s.blocks.append(figures.ellipsoid_sections(
                Jeq[:3], f"{spec.name}: velocity ellipsoid of the output point at home",
                "Sections by the coordinate planes of the base frame and a 3-D view of "
                "{J_eq,v theta-dot : |theta-dot| = 1} at home; red: principal axes sigma_i "
                "u_i."))
    if all(i in rows for i in (3, 4, 5)) and np.linalg.matrix_rank(Jeq[3:]) == 3:
        with progress.step("angular velocity ellipsoid sections"):
            s.blocks.append(figures.ellipsoid_sections(
                Jeq[3:], f"{spec.name}: angular velocity ellipsoid of the output body at home",
                "Sections and a 3-D view of {J_eq,w theta-dot : |theta-dot| = 1} at home "
                "(rad/s).", name="ellipsoid_angular", quantity="w", unit="rad/s"))
    sections.append(s)
    exprs = {"loop closure eta": model.eta, "K": K, "K*": Ks, "J": model.J, "J*": model.Jstar}
    return spec.name, sections, exprs, model, (theta, phi)
