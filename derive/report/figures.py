"""The report's plots (matplotlib, headless Agg) and the numbers they are drawn from.

Every figure function returns a :class:`~derive.report.document.Figure` whose ``data`` holds
exactly the arrays that were drawn, so tests can check the numbers, not just the picture:

* :func:`planar_ellipses`: velocity and force ellipses of the linear part at configurations
  spread over the workspace of a planar arm (seeds 000 and 004);
* :func:`manipulability_map`: Yoshikawa's w of the task Jacobian over two joints;
* :func:`singular_loci`: the curves det J = 0 over the same two joints (square task J).
"""
from __future__ import annotations

import io
from collections.abc import Sequence

import matplotlib

matplotlib.use("Agg")
import contourpy  # noqa: E402
import numpy as np  # noqa: E402
import sympy as sp  # noqa: E402
from matplotlib.figure import Figure as MplFigure  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from derive.analysis.manipulability import (TaskJacobian, grid_evaluator, joint_range,
                                            nominal_configuration, part_jacobian)
from derive.kinematics.serial import SerialModel  # noqa: E402
from derive.printing import notation  # noqa: E402
from derive.report.document import Figure  # noqa: E402

_RC = {"font.size": 9, "svg.hashsalt": "derive", "mathtext.fontset": "cm"}
ELLIPSE_POINTS = 181
MAP_POINTS = 121
LOCI_POINTS = 241


def _png(fig: MplFigure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    return buf.getvalue()


def is_planar(model: SerialModel) -> bool:
    """All motion in the base x-y plane: vz, wx and wy vanish identically."""
    return all(sp.expand(e) == 0 for r in (2, 3, 4) for e in model.J.row(r))


def _unit(model: SerialModel, k: int) -> str:
    return "rad" if model.spec.joints[k].type == "revolute" else "m"


def _task_measure(J: np.ndarray) -> np.ndarray:
    """Yoshikawa's w over stacked Jacobians (..., m, n): |det| if square, else
    sqrt(det(J J^T))."""
    if J.shape[-1] == J.shape[-2]:
        return np.abs(np.linalg.det(J))
    G = J @ np.swapaxes(J, -1, -2)
    return np.sqrt(np.clip(np.linalg.det(G), 0.0, None))


# -- planar ellipses ---------------------------------------------------------------------------
def _ellipse_grid(model: SerialModel) -> np.ndarray:
    """Configurations over the first two joints (others nominal): 6 values of q1 across its
    range and 5 of q2, both kept away from the ends of the range."""
    q0 = nominal_configuration(model)
    lo1, hi1 = joint_range(model, 0)
    lo2, hi2 = joint_range(model, 1)
    q1s = lo1 + (hi1 - lo1) * np.linspace(0.5, 0.95, 6) if model.spec.joints[0].qlim is None \
        else np.linspace(lo1, hi1, 8)[1:-1]
    q2s = lo2 + (hi2 - lo2) * np.array([0.6, 0.675, 0.75, 0.825, 0.9])
    out = []
    for a in q1s:
        for b in q2s:
            q = q0.copy()
            q[0], q[1] = a, b
            out.append(q)
    return np.array(out)


def planar_ellipses(model: SerialModel) -> Figure:
    """Velocity (semi-axes sigma_i) and force (1/sigma_i) ellipses of the linear part, drawn at
    the tool positions of a grid of configurations, each family with one common scale."""
    Jv, rows = part_jacobian(model, "linear")
    values = model.spec.parameter_values()
    fJ = grid_evaluator(Jv, model.q, values)
    fp = grid_evaluator(model.fk[:2, 3], model.q, values)
    Q = _ellipse_grid(model)
    cols = [Q[:, k] for k in range(model.n)]
    J = fJ(*cols)                                  # (k, 2, n)
    P = fp(*cols)[:, :, 0]                         # (k, 2)
    U, S, _ = np.linalg.svd(J)
    reach = float(np.max(np.linalg.norm(P, axis=1)))
    vel_scale = 0.11 * reach / float(np.max(S))
    force_axes = 1.0 / S
    force_scale = 0.11 * reach / float(np.max(force_axes))
    t = np.linspace(0.0, 2 * np.pi, ELLIPSE_POINTS)
    circle = np.stack([np.cos(t), np.sin(t)])      # (2, m)
    vel = P[:, :, None] + vel_scale * np.einsum("kij,kj,jm->kim", U, S, circle)
    force = P[:, :, None] + force_scale * np.einsum("kij,kj,jm->kim", U, force_axes, circle)
    with matplotlib.rc_context(_RC):
        fig = MplFigure(figsize=(10, 4.6))
        for ax, curves, title, scale in (
                (fig.add_subplot(1, 2, 1), vel, "velocity ellipses (semi-axes $\\sigma_i$)",
                 vel_scale),
                (fig.add_subplot(1, 2, 2), force, "force ellipses (semi-axes $1/\\sigma_i$)",
                 force_scale)):
            for c in curves:
                ax.plot(c[0], c[1], lw=0.9, color="tab:blue" if curves is vel else "tab:red")
            ax.plot(P[:, 0], P[:, 1], ".", color="black", ms=2.5)
            ax.plot([0], [0], "k+", ms=8)
            ax.set_aspect("equal")
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
            ax.set_title(f"{title}, scale {scale:.3g}")
            ax.grid(alpha=0.3)
        fig.suptitle(f"{model.spec.name}: unit joint rates / unit joint torques, "
                     f"linear part ({', '.join(rows)})")
        fig.tight_layout()
        png = _png(fig)
    caption = (f"Velocity and force ellipses of {model.spec.name} at {len(Q)} configurations "
               f"(q1 and q2 over their ranges; other joints at the nominal configuration). "
               f"Each velocity ellipse is {{J q̇ : |q̇| = 1}} scaled by {vel_scale:.3g}; "
               f"each force ellipse is {{f : |J^T f| = 1}} scaled by {force_scale:.3g}. "
               "Major and minor axes swap between the two (kineto-statics duality).")
    return Figure("ellipses", png, caption, {
        "q": Q, "positions": P, "jacobians": J, "velocity_axes": S, "force_axes": force_axes,
        "directions": U, "velocity_scale": vel_scale, "force_scale": force_scale,
        "velocity_curves": vel, "force_curves": force})


# -- maps over two joints -----------------------------------------------------------------------
def choose_map_joints(model: SerialModel, task: TaskJacobian, samples: int = 24
                      ) -> tuple[int, int]:
    """The two joints along which w varies most (relative spread along a sweep of each joint,
    averaged over fixed pseudo-random configurations), in index order."""
    if model.n == 2:
        return 0, 1
    f = grid_evaluator(task.matrix, model.q, model.spec.parameter_values())
    rng = np.random.default_rng(6)
    ranges = [joint_range(model, k) for k in range(model.n)]
    base = np.array([[rng.uniform(lo, hi) for lo, hi in ranges] for _ in range(samples)])
    score = []
    for k in range(model.n):
        sweep = np.linspace(*ranges[k], 25)
        Q = np.repeat(base[:, None, :], len(sweep), axis=1)
        Q[:, :, k] = sweep
        w = _task_measure(f(*(Q[..., i] for i in range(model.n))))
        score.append(float(np.mean(np.std(w, axis=1) / (np.mean(w, axis=1) + 1e-300))))
    order = sorted(range(model.n), key=lambda k: (-round(score[k], 9), k))
    i, j = sorted(order[:2])
    return i, j


def _plane(model: SerialModel, i: int, j: int, points: int
           ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray], np.ndarray]:
    q0 = nominal_configuration(model)
    xi = np.linspace(*joint_range(model, i), points)
    xj = np.linspace(*joint_range(model, j), points)
    Xi, Xj = np.meshgrid(xi, xj)                   # rows follow q_j, columns q_i
    cols = [np.full_like(Xi, q0[k]) for k in range(model.n)]
    cols[i], cols[j] = Xi, Xj
    return xi, xj, cols, q0


def manipulability_map(model: SerialModel, task: TaskJacobian, joints: tuple[int, int]
                       ) -> Figure:
    i, j = joints
    xi, xj, cols, q0 = _plane(model, i, j, MAP_POINTS)
    f = grid_evaluator(task.matrix, model.q, model.spec.parameter_values())
    W = _task_measure(f(*cols))                    # (points_j, points_i)
    kind = "|det J|" if task.square else "sqrt(det(J J^T))"
    with matplotlib.rc_context(_RC):
        fig = MplFigure(figsize=(6.4, 4.8))
        ax = fig.add_subplot(1, 1, 1)
        mesh = ax.pcolormesh(xi, xj, W, shading="auto", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=f"w = {kind}")
        ax.plot([q0[i]], [q0[j]], "w+", ms=10)
        ax.set_xlabel(f"q{i + 1} ({_unit(model, i)})")
        ax.set_ylabel(f"q{j + 1} ({_unit(model, j)})")
        ax.set_title(f"{model.spec.name}: manipulability over q{i + 1}, q{j + 1} "
                     f"(rows {' '.join(task.names)})")
        fig.tight_layout()
        png = _png(fig)
    others = ", ".join(f"q{k + 1} = {q0[k]:.4g}" for k in range(model.n) if k not in joints)
    caption = (f"Yoshikawa's measure w = {kind} of the task Jacobian (rows "
               f"{', '.join(task.names)}) over q{i + 1} and q{j + 1}"
               + (f"; {others} (nominal, marked +)." if others else "."))
    return Figure("manipulability", png, caption, {
        "joints": joints, "qi": xi, "qj": xj, "w": W, "fixed": q0})


def singular_loci(model: SerialModel, task: TaskJacobian, joints: tuple[int, int],
                  factors: Sequence[tuple[sp.Expr, str]] = ()) -> Figure:
    """Singular loci over two joints: the curves det J = 0 of a square task Jacobian (contour
    segments of the signed determinant, black) and, for each factored condition given
    (expression, meaning), its own zero curves in colour. Conditions that do not change sign
    on the plane (squares, sums of squares) or do not involve either joint draw nothing and
    are listed in ``data["not_drawn"]``."""
    if not task.square and not factors:
        raise ValueError("singular loci as det J = 0 need a square task Jacobian, or the "
                         "factored conditions")
    i, j = joints
    xi, xj, cols, q0 = _plane(model, i, j, LOCI_POINTS)
    values = model.spec.parameter_values()
    segments: list[np.ndarray] = []
    D = None
    if task.square:
        f = grid_evaluator(task.matrix, model.q, values)
        D = np.linalg.det(f(*cols))
        scale = float(np.max(np.abs(D)))
        # round-off around an exact zero (s2 at q2 = pi) would draw a ragged line of sign flips
        D[np.abs(D) <= 1e-12 * scale] = 0.0
        segments = [np.asarray(s) for s in
                    contourpy.contour_generator(xi, xj, D / scale if scale > 0 else D).lines(0.0)]
    drawn: list[tuple[str, str, list[np.ndarray]]] = []
    not_drawn: list[tuple[str, str]] = []
    for expr, meaning in factors:
        text = notation.text(expr, model.q)
        if not (expr.has(model.q[i]) or expr.has(model.q[j])):
            not_drawn.append((text, "does not involve either joint of the plane"))
            continue
        F = grid_evaluator(sp.Matrix([expr]), model.q, values)(*cols)[..., 0, 0]
        fscale = float(np.max(np.abs(F)))
        if fscale > 0:
            F = np.where(np.abs(F) <= 1e-12 * fscale, 0.0, F / fscale)
        segs = [np.asarray(s) for s in contourpy.contour_generator(xi, xj, F).lines(0.0)]
        if segs and (F.min() < 0 < F.max() or np.any(F == 0)):
            drawn.append((text, meaning, segs))
        else:
            not_drawn.append((text, "does not change sign on this plane"))
    with matplotlib.rc_context(_RC):
        fig = MplFigure(figsize=(7.6, 5.2))
        ax = fig.add_subplot(1, 1, 1)
        if D is not None:
            ax.contourf(xi, xj, np.sign(D), levels=[-1.5, 0, 1.5],
                        colors=["#f3d9d9", "#d9e6f3"])

            for k, seg in enumerate(segments):
                ax.plot(seg[:, 0], seg[:, 1], color="black", lw=3.2, alpha=0.35,
                        label="det J = 0" if k == 0 else None)
        for n, (text, meaning, segs) in enumerate(drawn):
            color = _COLORS[n % len(_COLORS)]
            for k, seg in enumerate(segs):
                ax.plot(seg[:, 0], seg[:, 1], color=color, lw=1.4,
                        label=f"{text} = 0" if k == 0 else None)
        ax.plot([q0[i]], [q0[j]], "k+", ms=10, ls="none",
                label=f"q{i + 1}, q{j + 1} of the nominal configuration")
        ax.set_xlabel(f"q{i + 1} ({_unit(model, i)})")
        ax.set_ylabel(f"q{j + 1} ({_unit(model, j)})")
        ax.set_title(f"{model.spec.name}: singular loci over q{i + 1}, q{j + 1}")
        handles, _ = ax.get_legend_handles_labels()
        if D is not None:
            # the shading in the legend too: which side of det J = 0 is which
            handles += [Patch(facecolor="#d9e6f3", label="shaded: det J > 0"),
                        Patch(facecolor="#f3d9d9", label="shaded: det J < 0")]
        legend = ax.legend(handles=handles, loc="upper right", fontsize=7, framealpha=0.85)
        labels = [t.get_text() for t in legend.get_texts()]
        fig.tight_layout()
        png = _png(fig)
    others = ", ".join(f"q{k + 1} = {q0[k]:.4g}" for k in range(model.n) if k not in joints)
    caption = (f"Singular loci over q{i + 1} and q{j + 1}"
               + (f" ({others})" if others else "") + ". "
               + (f"Grey: det J = 0 of the task Jacobian (rows {', '.join(task.names)}), "
                  "computed numerically; shading gives its sign. " if D is not None else "")
               + ("Colours: the factored conditions of the singularity analysis. "
                  if drawn else "")
               + ("Not drawn: " + "; ".join(f"{t} ({why})" for t, why in not_drawn) + "."
                  if not_drawn else ""))
    return Figure("singular_loci", png, caption, {
        "joints": joints, "qi": xi, "qj": xj, "det": D, "segments": segments, "fixed": q0,
        "factors": drawn, "not_drawn": not_drawn, "legend": labels})


_COLORS = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown"]


# -- sections of a velocity ellipsoid ----------------------------------------------------------
PLANES = (("x", "y"), ("y", "z"), ("z", "x"))


def ellipsoid_sections(J: np.ndarray, title: str, caption: str, name: str = "ellipsoid",
                       quantity: str = "v", unit: str = "m/s") -> Figure:
    """The velocity ellipsoid {J qd : |qd| = 1} of a 3-row J (the linear velocity ``v`` of a
    point, or the angular velocity ``w`` of a body): its sections by the coordinate planes xy,
    yz, zx (the ellipses v^T (J J^T)^-1 v = 1 with the third component 0) and a 3-D view with
    its principal axes (seed 000's figure 6)."""
    J = np.asarray(J, dtype=float)
    if J.shape[0] != 3:
        raise ValueError("ellipsoid sections are for 3-row Jacobians (one part of J)")
    U, S, _ = np.linalg.svd(J, full_matrices=True)
    sigma = np.zeros(3)
    sigma[:len(S)] = S
    if sigma[-1] <= 1e-12 * sigma[0]:
        raise ValueError("the ellipsoid is flat (J has rank < 3): no elliptic sections")
    Ginv = np.linalg.inv(J @ J.T)
    t = np.linspace(0.0, 2 * np.pi, ELLIPSE_POINTS)
    sections = {}
    for a, b in PLANES:
        ia, ib = "xyz".index(a), "xyz".index(b)
        A = Ginv[np.ix_([ia, ib], [ia, ib])]
        lam, V = np.linalg.eigh(A)
        pts2 = V @ (np.vstack([np.cos(t), np.sin(t)]) / np.sqrt(lam)[:, None])
        pts = np.zeros((3, len(t)))
        pts[ia], pts[ib] = pts2
        sections[a + b] = pts
    with matplotlib.rc_context(_RC):
        fig = MplFigure(figsize=(11, 3.6))
        lim = 1.1 * sigma[0]
        for k, (a, b) in enumerate(PLANES):
            ax = fig.add_subplot(1, 4, k + 1)
            pts = sections[a + b]
            ia, ib = "xyz".index(a), "xyz".index(b)
            ax.plot(pts[ia], pts[ib], color="tab:blue")
            ax.set_xlim(-lim, lim)
            ax.set_ylim(-lim, lim)
            ax.set_aspect("equal")
            ax.grid(alpha=0.3)
            ax.set_xlabel(f"{quantity}{a} ({unit})")
            ax.set_ylabel(f"{quantity}{b} ({unit})")
            ax.set_title(f"section {quantity}{'xyz'[3 - ia - ib]} = 0")
        ax = fig.add_subplot(1, 4, 4, projection="3d")
        u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, np.pi, 13))
        sphere = np.stack([np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)])
        surf = np.einsum("ij,j,jkl->ikl", U, sigma, sphere)
        ax.plot_wireframe(surf[0], surf[1], surf[2], color="tab:blue", lw=0.4)
        for k in range(3):
            axis = U[:, k] * sigma[k]
            ax.plot([-axis[0], axis[0]], [-axis[1], axis[1]], [-axis[2], axis[2]],
                    color="tab:red", lw=1.2)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_zlim(-lim, lim)
        # three ticks an axis, small and close to it, and the box zoomed out a little, so
        # that the labels of a panel this size neither overlap nor fall off the figure
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(3, symmetric=True))
        ax.tick_params(labelsize=7, pad=0)
        ax.set_box_aspect((1, 1, 1), zoom=0.8)
        ax.set_xlabel(f"{quantity}x ({unit})", fontsize=8, labelpad=-2)
        ax.set_ylabel(f"{quantity}y ({unit})", fontsize=8, labelpad=-2)
        ax.set_zlabel(f"{quantity}z ({unit})", fontsize=8, labelpad=-2)
        ax.set_title("3-D view, principal axes")
        fig.suptitle(title)
        fig.tight_layout()
        png = _png(fig)
    return Figure(name, png, caption, {"J": J, "semi_axes": sigma, "directions": U,
                                        "sections": sections})
