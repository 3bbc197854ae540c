"""Numeric closed-chain kinematics on the model side (numpy): direct kinematics by Newton,
J_eq by a linear solve, and the finite-difference references the checks compare against.

These are the reference the emitted code is verified against; they use numpy's LAPACK solves,
so they are a second implementation, not a copy, of the emitted QR and Newton code.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from derive.kinematics.closed import ClosedChainModel

# Status codes shared with the emitted code.
# the status codes of generated code (derive.codegen.status; a test keeps them equal)
OK = 0
SINGULAR = 1
NO_CONVERGENCE = 2
STATUS_TEXT = {OK: "ok", NO_CONVERGENCE: "no convergence within the iteration cap",
               SINGULAR: "K* numerically singular"}

TOLERANCE = 1e-12          # on max |eta|
MAX_ITERATIONS = 50
RCOND_SINGULAR = 1e-13     # reciprocal condition of K* below which it counts as singular


@dataclass(frozen=True)
class PassiveSolution:
    phi: np.ndarray
    status: int
    iterations: int
    residual: float


def solve_passive(model: ClosedChainModel, theta, phi_guess, *, tol: float = TOLERANCE,
                  max_iter: int = MAX_ITERATIONS) -> PassiveSolution:
    """Direct kinematics: phi with eta(theta, phi) = 0, by Newton from ``phi_guess``.

    Each step solves K* dphi = -eta and is halved (up to 30 times) until |eta| decreases, which
    keeps Newton from jumping to another assembly mode from a good guess."""
    theta = np.asarray(theta, dtype=float)
    phi = np.array(phi_guess, dtype=float)
    r = model.numeric("eta", theta, phi).ravel()
    norm = float(np.max(np.abs(r)))
    for it in range(max_iter + 1):
        if norm <= tol:
            return PassiveSolution(phi, OK, it, norm)
        if it == max_iter:
            break
        Ks = model.numeric("Kstar", theta, phi)
        if 1.0 / np.linalg.cond(Ks, 1) < RCOND_SINGULAR:
            return PassiveSolution(phi, SINGULAR, it, norm)
        step = np.linalg.solve(Ks, -r)
        t = 1.0
        for _ in range(31):
            trial = phi + t * step
            r_trial = model.numeric("eta", theta, trial).ravel()
            n_trial = float(np.max(np.abs(r_trial)))
            if n_trial < norm or t < 1e-9:
                break
            t *= 0.5
        phi, r, norm = trial, r_trial, n_trial
    return PassiveSolution(phi, NO_CONVERGENCE, max_iter, norm)


def kstar_rcond(model: ClosedChainModel, theta, phi) -> float:
    """Reciprocal 1-norm condition number of K*."""
    Ks = model.numeric("Kstar", theta, phi)
    with np.errstate(all="ignore"):
        c = np.linalg.cond(Ks, 1)
    return 0.0 if not np.isfinite(c) else 1.0 / c


def jacobian_eq(model: ClosedChainModel, theta, phi) -> tuple[np.ndarray, int]:
    """J_eq = J - J* (K*^-1 K) (6 x n) by a linear solve, and a status (SINGULAR or OK)."""
    if kstar_rcond(model, theta, phi) < RCOND_SINGULAR:
        return np.full((6, model.n), np.nan), SINGULAR
    K = model.numeric("K", theta, phi)
    Ks = model.numeric("Kstar", theta, phi)
    X = np.linalg.solve(Ks, K)
    return model.numeric("J", theta, phi) - model.numeric("Jstar", theta, phi) @ X, OK


def passive_rates(model: ClosedChainModel, theta, phi) -> np.ndarray:
    """d phi / d theta = -K*^-1 K (m x n) on the manifold."""
    return -np.linalg.solve(model.numeric("Kstar", theta, phi), model.numeric("K", theta, phi))


def jacobian_eq_by_resolving(model: ClosedChainModel, theta, phi, h: float = 1e-6
                             ) -> np.ndarray:
    """J_eq by central differences along theta, re-solving the passive variables at each step
    (Newton from the current phi). Angular rows come from the output body's orientation.

    An independent route: no K, K* or J enters, only eta and the positions of points."""
    theta = np.asarray(theta, dtype=float)
    phi = np.asarray(phi, dtype=float)
    cols = []
    for k in range(model.n):
        dt = np.zeros(model.n)
        dt[k] = h
        states = []
        for sgn in (1.0, -1.0):
            sol = solve_passive(model, theta + sgn * dt, phi, tol=1e-14)
            if sol.status != OK:
                raise ArithmeticError(f"direct kinematics failed at a difference step "
                                      f"({STATUS_TEXT[sol.status]})")
            states.append((theta + sgn * dt, sol.phi))
        (tp, pp), (tm, pm) = states
        v = (output_point(model, tp, pp) - output_point(model, tm, pm)) / (2 * h)
        Rp, Rm = output_frame(model, tp, pp), output_frame(model, tm, pm)
        w = np.zeros(3)
        if Rp is not None:
            R = output_frame(model, theta, phi)
            W = (Rp - Rm) / (2 * h) @ R.T
            w = np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]]) / 2
        cols.append(np.concatenate([v, w]))
    return np.array(cols).T


def output_point(model: ClosedChainModel, theta, phi) -> np.ndarray:
    return model.numeric("point", theta, phi).ravel()


def output_frame(model: ClosedChainModel, theta, phi) -> np.ndarray | None:
    """Orientation of the output body, built independently of the symbolic J rows: from its
    three points (x along p2 - p1, z along (p2 - p1) x (p3 - p1)), from the body's rpy, or from
    the chain's forward kinematics."""
    body = model.spec.output.body
    if body is None:
        return None
    args = list(theta) + list(phi)
    if isinstance(body, tuple):
        p1, p2, p3 = (model.point_numeric(p)(*args).ravel() for p in body)
        x = (p2 - p1) / np.linalg.norm(p2 - p1)
        z = np.cross(p2 - p1, p3 - p1)
        z /= np.linalg.norm(z)
        return np.column_stack([x, np.cross(z, x), z])
    return model.orientation_numeric(body)(*args)


def home_configuration(model: ClosedChainModel) -> tuple[np.ndarray, np.ndarray]:
    """(theta, phi) of an assembled configuration: the spec's ``home`` with phi polished by
    Newton, or, without one, the first of a fixed sequence of random starts that converges at a
    regular point (K* well conditioned)."""
    spec = model.spec
    if spec.home is not None:
        theta = np.array([float(spec.home[s]) for s in model.theta])
        phi0 = np.array([float(spec.home[s]) for s in model.phi])
        sol = solve_passive(model, theta, phi0)
        if sol.status != OK:
            raise spec.error(spec.lines.get("home"), "home", "the mechanism does not "
                             "assemble at home: the passive variables do not solve from the "
                             f"home values ({STATUS_TEXT[sol.status]}); check the lengths "
                             "and the home values")
        return theta, sol.phi
    rng = np.random.default_rng(12345)
    with np.errstate(all="ignore"):
        for _ in range(200):
            theta = _draw(model, rng, model.spec.actuated)
            phi0 = _draw(model, rng, model.spec.passive)
            sol = solve_passive(model, theta, phi0)
            if sol.status == OK and kstar_rcond(model, theta, sol.phi) > 1e-3:
                return theta, sol.phi
    raise spec.error(spec.lines.get("constraints"), "constraints", "no assembled "
                     "configuration found from 200 random starts: the constraints may be "
                     "inconsistent (check the lengths), or give one as home")


def _draw(model: ClosedChainModel, rng: np.random.Generator, variables) -> np.ndarray:
    out = []
    for v in variables:
        if v.qlim is not None:
            lo, hi = float(v.qlim[0]), float(v.qlim[1])
        elif v.type == "revolute":
            lo, hi = -np.pi, np.pi
        else:
            lo, hi = 0.2, 1.5
        out.append(rng.uniform(lo, hi))
    return np.array(out)


def sample_configurations(model: ClosedChainModel, rng: np.random.Generator, count: int,
                          spread: float = 0.15, min_rcond: float = 1e-4
                          ) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` assembled configurations near home, in home's assembly mode: theta moved by up
    to ``spread`` (relative for lengths), phi followed by Newton in ten continuation steps;
    configurations near a gain singularity (rcond(K*) < min_rcond) are skipped."""
    theta0, phi0 = home_configuration(model)
    scale = np.array([1.0 if v.type == "revolute" else max(abs(t), 0.1)
                      for v, t in zip(model.spec.actuated, theta0)])
    out: list[tuple[np.ndarray, np.ndarray]] = []
    for _ in range(20 * count):
        if len(out) == count:
            break
        target = theta0 + spread * scale * rng.uniform(-1, 1, model.n)
        phi, ok = phi0.copy(), True
        for s in np.linspace(0.1, 1.0, 10):
            sol = solve_passive(model, theta0 + s * (target - theta0), phi)
            if sol.status != OK:
                ok = False
                break
            phi = sol.phi
        if ok and kstar_rcond(model, target, phi) > min_rcond:
            out.append((target, phi))
    if len(out) < count:
        spec = model.spec
        raise spec.error(spec.lines.get("home"), "home", f"only {len(out)} of {count} "
                         "configurations assemble near home: the mechanism is at or near a "
                         "singularity there; choose another home")
    return out
