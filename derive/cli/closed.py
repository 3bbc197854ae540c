"""``derive closed``: the symbolic quantities of a closed chain (eta, K, K*, det K*, J, J*, J_eq,
H), or their values at one configuration."""
from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from derive import budget
from derive.errors import SpecError

if TYPE_CHECKING:
    import numpy as np
    import sympy as sp

QUANTITIES = ("eta", "K", "Kstar", "det", "J", "Jstar", "Jeq", "H")


def _load(path: str, numeric: bool):
    from derive.api import load
    robot = load(path, numeric=numeric)
    if robot.kind != "closed_chain":
        raise SpecError(f"this command needs a closed chain, not kind {robot.kind!r}", file=path)
    with budget.stage("building the closed-chain model"):
        return robot.closed()


def _matrix_text(M: sp.Matrix, spec, rows, cols) -> list[str]:
    from derive.printing import closed as printing
    out = []
    for c, cname in enumerate(cols):
        out.append(f"  column {cname}")
        for r, rname in enumerate(rows):
            out.append(f"    {rname:<6} = {printing.text(M[r, c], spec)}")
    return out


def _wrench(text: str | None) -> np.ndarray | None:
    import numpy as np
    if text is None:
        return None
    try:
        values = [float(t) for t in text.split(",")]
    except ValueError:
        raise SpecError(f"expected six numbers fx,fy,fz,nx,ny,nz, got {text!r}",
                        field="--wrench") from None
    if len(values) != 6 or not all(np.isfinite(values)):
        raise SpecError(f"expected six finite numbers fx,fy,fz,nx,ny,nz, got {text!r}",
                        field="--wrench")
    return np.array(values)


def cmd_closed(args: argparse.Namespace) -> int:
    import numpy as np
    import sympy as sp

    from derive.analysis import closed_statics as statics
    from derive.analysis.singularities.closed import configuration_at, model_with, parse_at
    from derive.kinematics import closed_solve as solve
    from derive.kinematics.serial import ROWS
    from derive.printing import closed as printing
    from derive.printing import render
    model = _load(args.spec, args.numeric)
    spec = model.spec
    show = set(QUANTITIES) if args.show is None else set(args.show.split(","))
    bad = show - set(QUANTITIES)
    if bad:
        raise SpecError(f"unknown quantity {sorted(bad)[0]!r} (choose from "
                        f"{', '.join(QUANTITIES)})", field="--show")
    wrench = _wrench(args.wrench)
    theta_names = [v.name for v in spec.actuated]
    phi_names = [v.name for v in spec.passive]
    if args.at:
        values, overrides = parse_at(args.at, spec)
        model = model_with(spec, overrides)
        theta, phi, _ = configuration_at(model, values)
        out: dict = {"name": spec.name, "actuated": dict(zip(theta_names, theta.tolist())),
                     "passive": dict(zip(phi_names, phi.tolist()))}
        for q in ("eta", "K", "Kstar", "J", "Jstar"):
            if q in show:
                out[q] = model.numeric(q, theta, phi).tolist()
        if "det" in show:
            out["det_Kstar"] = float(np.linalg.det(model.numeric("Kstar", theta, phi)))
            out["kstar_rcond"] = solve.kstar_rcond(model, theta, phi)
        if "Jeq" in show or wrench is not None:
            Jeq, status = solve.jacobian_eq(model, theta, phi)
            out["Jeq_status"] = solve.STATUS_TEXT[status]
            out["Jeq"] = Jeq.tolist()
            if wrench is not None:
                out["tau"] = (Jeq.T @ wrench).tolist()
        H = statics.force_matrix_numeric(model, theta, phi)
        if "H" in show and H is not None:
            out["H"] = H.tolist()
            out["det_H"] = float(np.linalg.det(H))
            out["rank_H"] = int(np.linalg.matrix_rank(H, tol=1e-9 * max(1.0, np.abs(H).max())))
        if args.format == "json":
            print(render.dumps(out))
            return 0
        print(f"{spec.name} at " + ", ".join(f"{k} = {v:.6g}" for k, v in
                                             {**out["actuated"], **out["passive"]}.items()))
        for key, value in out.items():
            if key in ("name", "actuated", "passive"):
                continue
            if isinstance(value, list):
                print(f"{key} =")
                for row in np.atleast_2d(np.array(value, dtype=float)):
                    print("   " + " ".join(f"{x:11.6f}" for x in np.atleast_1d(row)))
            else:
                print(f"{key} = {value}")
        return 0

    sections: list[tuple[str, sp.Matrix, list[str], list[str]]] = []
    if "eta" in show:
        sections.append(("eta(theta, phi) = 0 (loop-closure equations)", model.eta,
                         model.eta_labels, ["eta"]))
    if "K" in show:
        sections.append(("K = d eta/d theta", model.K, model.eta_labels, theta_names))
    if "Kstar" in show:
        sections.append(("K* = d eta/d phi", model.Kstar, model.eta_labels, phi_names))
    if "J" in show:
        sections.append(("J: output twist [v; w] per actuated rate", model.J, list(ROWS),
                         theta_names))
    if "Jstar" in show:
        sections.append(("J*: output twist [v; w] per passive rate", model.Jstar, list(ROWS),
                         phi_names))
    H = statics.force_matrix(model) if "H" in show else None
    if H is not None:
        sections.append(("H: force matrix, columns [s_i; b_i x s_i] (moments about the base "
                         "origin)", H, ["fx", "fy", "fz", "nx", "ny", "nz"], theta_names))
    if args.format == "json":
        out = {"name": spec.name, "kind": spec.kind, "actuated": theta_names,
               "passive": phi_names, "parameters": render.parameters_json(spec.parameters),
               "rows": list(ROWS), "angular_note": model.angular_note}
        keys = {"eta(": "eta", "K =": "K", "K* ": "Kstar", "J:": "J", "J*:": "Jstar",
                "H:": "H"}
        for title, M, _, _ in sections:
            key = next(v for k, v in keys.items() if title.startswith(k))
            out[key] = render.matrix_json(M)
        if "det" in show:
            out["det_Kstar"] = _det_json(model.det_Kstar)
            out["det_K"] = _det_json(model.det_K) if model.n == model.m else None
        if "Jeq" in show:
            sym = model.Jeq_symbolic
            out["Jeq"] = None if sym is None else render.matrix_json(model.Jeq_display)
        print(render.dumps(out))
        return 0
    if args.format == "latex":
        names = {"eta": r"\eta", "K": "K", "Kstar": "K^*", "J": "J", "Jstar": "J^*", "H": "H"}
        keys = {"eta(": "eta", "K =": "K", "K* ": "Kstar", "J:": "J", "J*:": "Jstar",
                "H:": "H"}
        for title, M, _, _ in sections:
            key = next(v for k, v in keys.items() if title.startswith(k))
            rows = [" & ".join(printing.latex(M[r, c], spec) for c in range(M.cols))
                    for r in range(M.rows)]
            body = " \\\\\n  ".join(rows)
            print(f"{names[key]} = \\begin{{bmatrix}}\n  {body}\n\\end{{bmatrix}}")
        return 0
    print(f"{spec.name}: closed chain, n = {spec.n} actuated ({', '.join(theta_names)}), "
          f"m = {spec.m} passive ({', '.join(phi_names)})")
    print(printing.legend(spec))
    print(f"twist [v; w]: {model.angular_note}")
    for title, M, rows, cols in sections:
        print()
        print(title)
        print("\n".join(_matrix_text(M, spec, rows, cols)))
    if "det" in show:
        from derive.simplify.trig import product
        for label, det in (("det K*", model.det_Kstar),
                           ("det K", model.det_K if model.n == model.m else None)):
            if det is not None:
                print()
                print(f"{label} = {printing.text(product(*det), spec)}")
    if "Jeq" in show:
        print()
        sym = model.Jeq_symbolic
        if sym is None:
            print(f"J_eq: m = {model.m} passive variables, composed numerically by an LU "
                  "solve (derive closed --at ..., emitted <name>_jacobian_eq)")
        else:
            print("J_eq = J - J* K*^-1 K (6 x n), from adj(K*) / det K*")
            print("\n".join(_matrix_text(model.Jeq_display, spec, list(ROWS), theta_names)))
    return 0


def _det_json(det) -> dict | None:
    if det is None:
        return None
    import sympy as sp

    from derive.simplify.trig import product
    const, factors = det
    return {"determinant": sp.sstr(product(const, factors), order=None),
            "constant": sp.sstr(const, order=None),
            "factors": [{"expression": sp.sstr(f, order=None), "multiplicity": k}
                        for f, k in factors]}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("closed", help="closed chains: eta, K, K*, det K*, J, J*, J_eq, H")
    p.add_argument("spec", help="closed-chain spec file (kind: closed_chain)")
    p.add_argument("--format", choices=("text", "latex", "json"), default="text")
    p.add_argument("--numeric", action="store_true",
                   help="substitute the parameters' default values")
    p.add_argument("--show", help=f"comma-separated subset of {','.join(QUANTITIES)}")
    p.add_argument("--at", help="evaluate at name=value,... (every actuated variable; passive "
                   "ones default to a Newton solve from home; parameters override geometry)")
    p.add_argument("--wrench", help="with --at: fx,fy,fz,nx,ny,nz at the output point, prints "
                   "tau = J_eq^T F")
    p.set_defaults(handler=cmd_closed)
