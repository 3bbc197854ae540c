"""Code-generation provider (see :mod:`derive.codegen.build`): statics and velocity ellipsoids.

* ``joint_torques(q, wrench, tau)``: tau = J^T gamma (N), gamma = [f; n] the wrench the tool
  applies (force in N, moment in N m about the tool origin, both in the base frame). An
  expression function: printed, shared and verified like J itself.
* ``velocity_ellipsoid_linear`` / ``_angular(q, axes, directions)``: semi-axes sigma_i
  (descending) and directions u_i (columns of the row-major m x m ``directions``) of the
  velocity ellipsoid of one part of J (rows that vanish identically left out). A template
  function (``templates/<lang>/velocity_ellipsoid.jinja``): one-sided Jacobi in C (row
  rotations of the m x N part until its rows are orthogonal; fixed sweep limit, no
  allocation), numpy's SVD in Python. Each direction's largest component is made positive so
  that both languages give the same signs. The force ellipsoid has semi-axes 1/sigma_i
  along the same directions. ``<name>_manipulability`` is the singularity provider's.

``oracles`` gives ``derive verify`` its independent references: J^T gamma and the SVD of J
from casadi AD of an FK built straight from the spec, and J^T gamma from central differences
of the compiled FK.
"""
from __future__ import annotations

import numpy as np

from derive.analysis.manipulability import part_rows
from derive.analysis.statics import joint_torques, wrench_symbols
from derive.codegen.unit import Array, ExprFunction, TemplateFunction
from derive.kinematics.serial import ROWS, SerialModel

KINDS = ("serial",)
WRENCH_RANGE = (-5.0, 5.0)   # |tau| stays under verify's redraw threshold (1e2)
JACOBI_SWEEPS = 30


def wrench_array() -> Array:
    return Array("wrench", (6,), "tool wrench [f; n]: force (N) and moment about the tool "
                 "origin (N m), base frame", wrench_symbols(), sample=(WRENCH_RANGE,) * 6)


def _q(model: SerialModel) -> Array:
    from derive.codegen.providers.serial_kinematics import q_array
    return q_array(model)


def ellipsoid_parts(model: SerialModel) -> list[tuple[str, list[int]]]:
    """(part, rows of J) for the parts with at least one non-vanishing row whose singular
    values are distinct somewhere (see :func:`repeated_everywhere`)."""
    return [(p, rows) for p in ("linear", "angular")
            if (rows := part_rows(model.J, p)) and not repeated_everywhere(model, rows)]


def repeated_everywhere(model: SerialModel, rows: list[int], samples: int = 6) -> bool:
    """True when two singular values of these rows of J coincide at every configuration (the
    angular part of the polar RRP arm: z0 and z1 are orthonormal, sigma = 1, 1, 0), so the
    directions are not unique and no function can return them consistently."""
    for J in _sampled_jacobians(model, samples):
        sigma, _ = canonical_svd(J[rows, :])
        if len(sigma) < 2 or np.min(np.abs(np.diff(sigma))) > 1e-9 * max(sigma[0], 1.0):
            return False
    return True


_SAMPLED: list = [None, None, None]       # [model, samples, J at each]: the build in progress


def _sampled_jacobians(model: SerialModel, samples: int) -> list[np.ndarray]:
    """J at ``samples`` fixed random configurations, evaluated once per model (the functions
    and the notes both ask, for each part)."""
    if _SAMPLED[0] is not model or _SAMPLED[1] != samples:
        from derive.codegen.providers.serial_kinematics import joint_ranges
        from derive.kinematics.numeric import evaluator
        f = evaluator(model.J, model.q, model.spec.parameter_values())
        rng = np.random.default_rng(11)
        ranges = joint_ranges(model)
        _SAMPLED[:] = [model, samples,
                       [np.asarray(f(*[rng.uniform(lo, hi) for lo, hi in ranges]), float)
                        for _ in range(samples)]]
    return _SAMPLED[2]


def functions(model: SerialModel) -> list[ExprFunction | TemplateFunction]:
    n = model.n
    q = _q(model)
    out: list[ExprFunction | TemplateFunction] = [ExprFunction(
        "joint_torques", "Joint torques (N m; N for prismatic joints) tau = J^T [f; n] that "
        "hold the wrench [f; n] the tool applies (force and moment about the tool origin, "
        "base frame).", (q, wrench_array()),
        ((Array("tau", (n,), "joint torques / forces", extent="N"), joint_torques(model)),))]
    for part, rows in ellipsoid_parts(model):
        m = len(rows)
        names = " ".join(ROWS[r] for r in rows)
        out.append(TemplateFunction(
            f"velocity_ellipsoid_{part}",
            f"Velocity ellipsoid of the {part} part of J (rows {names}) for unit joint rates: "
            f"semi-axes sigma_1 >= .. >= sigma_{m} (the singular values) and directions u_i "
            f"(columns of the row-major {m}x{m} matrix, largest component positive). The "
            "force ellipsoid has semi-axes 1/sigma_i along the same directions.",
            "velocity_ellipsoid",
            inputs=(q,),
            outputs=(Array("axes", (m,), "semi-axes sigma_i, descending"),
                     Array("directions", (m, m), f"row-major {m}x{m}, column i = u_i")),
            context={"jacobian": "jacobian", "rows": rows, "m": m, "n": n,
                     "sweeps": JACOBI_SWEEPS},
            requires=("jacobian",)))
    return out


def notes(model: SerialModel) -> list[str]:
    out = ["statics: wrench [f; n] = force and moment about the tool origin, base frame; "
           "tau = J^T [f; n]"]
    for part in ("linear", "angular"):
        rows = part_rows(model.J, part)
        if rows and repeated_everywhere(model, rows):
            out.append(f"velocity_ellipsoid_{part} omitted: two of its semi-axes are equal at "
                       "every configuration, so its directions are not unique")
    return out


# -- verification ------------------------------------------------------------------------------
def canonical_svd(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Singular values (descending, padded to the row count) and left singular vectors with
    each column's largest-magnitude component positive: the emitted functions' convention."""
    U, s, _ = np.linalg.svd(np.asarray(A, dtype=float), full_matrices=True)
    sigma = np.zeros(U.shape[0])
    sigma[:len(s)] = s
    idx = np.argmax(np.abs(U), axis=0)
    U = U * np.sign(U[idx, np.arange(U.shape[1])])
    return sigma, U


def oracles(model: SerialModel, python: dict | None = None):
    from derive.codegen.checks import Oracle
    from derive.codegen.oracles.serial import casadi_chain, fd_jacobian
    chain = casadi_chain(model.spec)
    n = model.n

    def casadi_j(q: np.ndarray) -> np.ndarray:
        return chain.evaluate("jacobian", q).reshape(6, n)

    def tau_ad(inputs, call):
        return [casadi_j(inputs["q"]).T @ inputs["wrench"]]

    def tau_fd(inputs, call):
        return [fd_jacobian(call, inputs["q"]).T @ inputs["wrench"]]

    out = [Oracle("joint_torques", "J^T F, J by casadi AD of an FK built from the spec",
                  tau_ad, atol=1e-10, rtol=1e-9),
           Oracle("joint_torques", "J^T F, J by central FD of C fk", tau_fd, atol=1e-6,
                  rtol=1e-6)]
    for part, rows in ellipsoid_parts(model):
        def svd_ad(inputs, call, rows=rows):
            sigma, U = canonical_svd(casadi_j(inputs["q"])[rows])
            gaps = np.abs(np.diff(sigma))
            if len(gaps) and gaps.min() < 1e-6 * max(sigma[0], 1.0):
                return None                    # repeated axes: directions not unique
            return [sigma, U.ravel()]
        out.append(Oracle(f"velocity_ellipsoid_{part}", "SVD (numpy) of J by casadi AD",
                          svd_ad, atol=1e-9, rtol=1e-8))
    return out


__all__ = ["KINDS", "functions", "notes", "oracles", "canonical_svd"]
