"""Seed 004's comparison of inverse kinematics algorithms, run through the emitted C.

The three-link planar arm ``robots/planar3r_clik.yaml`` (a1 = a2 = a3 = 0.5 m) starts at
q0 = (pi, -pi/2, -pi/2) and tracks p_d(t) = (0.25 (1 - cos pi t), 0.25 (2 + sin pi t)),
phi_d(t) = sin(pi t / 24) for 4 s, Euler integration at 1 ms, through
``planar3r_clik_clik_step`` (pose task vx, vy, wz) and ``planar3r_clik_clik_step_position``
(position task vx, vy), compiled and loaded with ctypes:

* ``open-loop``: qdot = J_A^-1 xdot_d (the step with K = 0);
* ``clik-inverse``: qdot = J_A^-1 (xdot_d + K e), K = diag(500, 500, 100);
* ``pinv``: free orientation, qdot = J_P^+ (pdot_d + K_P e_P), K_P = diag(500, 500);
* ``transpose``: qdot = J_P^T K_P e_P;
* ``null-manipulability``: pinv plus (I - J_P^+ J_P) qdot_a, qdot_a = k_a dw/dq, k_a = 50,
  w = (s2^2 + s3^2) / 2 (the seed's measure for this arm);
* ``null-joint-limits``: the same with w the distance from the joint limits (the emitted
  ``joint_limits_gradient``), k_a = 250.
"""
from __future__ import annotations

import ctypes
import math
import pathlib
import subprocess
import tempfile
from dataclasses import dataclass

import numpy as np

from derive.codegen.build import build_unit
from derive.codegen.emit import emit
from derive.spec.load import load_spec

SPEC = pathlib.Path(__file__).resolve().parents[2] / "robots" / "planar3r_clik.yaml"
Q0 = (math.pi, -math.pi / 2, -math.pi / 2)
DT = 1e-3
DURATION = 4.0
SCHEMES = ("open-loop", "clik-inverse", "pinv", "transpose", "null-manipulability",
           "null-joint-limits")


@dataclass
class Run:
    scheme: str
    t: np.ndarray
    q: np.ndarray           # (steps, 3)
    e: np.ndarray           # (steps, 6): [e_P; e_O] from the emitted step
    status: int             # first nonzero status, else 0

    @property
    def position_error(self) -> np.ndarray:
        return np.linalg.norm(self.e[:, :2], axis=1)

    @property
    def orientation_error(self) -> np.ndarray:
        return np.abs(self.e[:, 5])

    @property
    def manipulability(self) -> np.ndarray:
        """The seed's w = (s2^2 + s3^2) / 2."""
        return 0.5 * (np.sin(self.q[:, 1]) ** 2 + np.sin(self.q[:, 2]) ** 2)

    @property
    def joint_limit_distance(self) -> np.ndarray:
        lo = np.array([-2 * math.pi, -math.pi / 2, -3 * math.pi / 2])
        hi = np.array([2 * math.pi, math.pi / 2, -math.pi / 2])
        return -np.sum(((self.q - (lo + hi) / 2) / (hi - lo)) ** 2, axis=1) / 6


def build_library(directory: pathlib.Path, compiler: str = "gcc") -> ctypes.CDLL:
    """Emit planar3r_clik.c exactly as ``derive generate`` does and compile it with the
    project's warning flags."""
    unit = build_unit(load_spec(str(SPEC)))
    files = emit(unit, languages=("c",))
    for name, text in files.items():
        (directory / name).write_text(text, encoding="utf-8")
    lib = directory / "libplanar3r_clik.so"
    subprocess.run([compiler, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2",
                    "-fPIC", "-shared", str(directory / "planar3r_clik.c"), "-o", str(lib),
                    "-lm"], check=True, capture_output=True, text=True)
    return ctypes.CDLL(str(lib))


def desired(t: float) -> tuple[np.ndarray, np.ndarray]:
    """pose_d (p; unit quaternion of Rz(phi_d)) and v_d ([pdot; w]) at time t."""
    phi = math.sin(math.pi * t / 24)
    dphi = math.pi / 24 * math.cos(math.pi * t / 24)
    pose = np.array([0.25 * (1 - math.cos(math.pi * t)), 0.25 * (2 + math.sin(math.pi * t)),
                     0.0, math.cos(phi / 2), 0.0, 0.0, math.sin(phi / 2)])
    vel = np.array([0.25 * math.pi * math.sin(math.pi * t),
                    0.25 * math.pi * math.cos(math.pi * t), 0.0, 0.0, 0.0, dphi])
    return pose, vel


def simulate(lib: ctypes.CDLL, scheme: str, duration: float = DURATION) -> Run:
    d = ctypes.POINTER(ctypes.c_double)

    def ptr(a: np.ndarray):
        return a.ctypes.data_as(d)

    position = scheme not in ("open-loop", "clik-inverse")
    step = lib.planar3r_clik_clik_step_position if position else lib.planar3r_clik_clik_step
    step.restype = ctypes.c_int
    grad = lib.planar3r_clik_joint_limits_gradient
    gains = {"open-loop": (0, 0, 0, 0, 0, 0), "clik-inverse": (500, 500, 0, 0, 0, 100)}
    K = np.array(gains.get(scheme, (500, 500, 0, 0, 0, 0)), dtype=float)
    KD = np.zeros(6)
    a_d = np.zeros(6)
    which = 1 if scheme == "transpose" else 0
    steps = int(round(duration / DT)) + 1
    q = np.array(Q0, dtype=float)
    qd = np.zeros(3)
    qa = np.zeros(3)
    qn, qdn, e = np.zeros(3), np.zeros(3), np.zeros(6)
    g = np.zeros(3)
    qs, es = np.empty((steps, 3)), np.empty((steps, 6))
    status = 0
    for k in range(steps):
        t = k * DT
        pose, vel = desired(t)
        if scheme == "null-manipulability":
            qa = 50.0 * np.array([0.0, math.sin(q[1]) * math.cos(q[1]),
                                  math.sin(q[2]) * math.cos(q[2])])
        elif scheme == "null-joint-limits":
            grad(ptr(q), ptr(g))
            qa = 250.0 * g
        rc = step(ptr(q), ptr(qd), ptr(pose), ptr(vel), ptr(a_d), ptr(K), ptr(KD), ptr(qa),
                  ctypes.c_double(DT), ctypes.c_int(which), ctypes.c_int(0), ptr(qn),
                  ptr(qdn), ptr(e))
        status = status or rc
        qs[k], es[k] = q, e
        q = qn.copy()
    return Run(scheme, np.arange(steps) * DT, qs, es, status)


def compare(directory: pathlib.Path | None = None) -> list[Run]:
    with tempfile.TemporaryDirectory(prefix="derive-clik-") as tmp:
        lib = build_library(pathlib.Path(directory or tmp))
        return [simulate(lib, s) for s in SCHEMES]


def table(runs: list[Run]) -> str:
    head = ("scheme", "max |e_P| (m)", "|e_P| at 4 s", "max |e_phi| (rad)", "min w_manip",
            "min w_limits", "status")
    rows = [head]
    for r in runs:
        rows.append((r.scheme, f"{r.position_error.max():.3e}", f"{r.position_error[-1]:.3e}",
                     f"{r.orientation_error.max():.3e}", f"{r.manipulability.min():.4f}",
                     f"{r.joint_limit_distance.min():.4f}", str(r.status)))
    w = [max(len(x[i]) for x in rows) for i in range(len(head))]
    lines = ["| " + " | ".join(c.ljust(w[i]) for i, c in enumerate(x)) + " |" for x in rows]
    lines.insert(1, "|" + "|".join("-" * (n + 2) for n in w) + "|")
    return "\n".join(lines)


def plot(runs: list[Run], out: pathlib.Path) -> list[pathlib.Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, ax = plt.subplots(figsize=(7, 4))
    for r in runs:
        ax.semilogy(r.t, np.maximum(r.position_error, 1e-16), label=r.scheme)
    ax.set(xlabel="t (s)", ylabel="|e_P| (m)", title="position error norm")
    ax.legend(fontsize=8)
    fig.tight_layout()
    paths.append(out / "position_error.png")
    fig.savefig(paths[-1], dpi=100)
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    for r in runs:
        if r.scheme in ("pinv", "null-manipulability", "null-joint-limits"):
            axs[0].plot(r.t, r.manipulability, label=r.scheme)
            axs[1].plot(r.t, r.q[:, 2], label=r.scheme)
    axs[0].set(xlabel="t (s)", ylabel="(s2^2 + s3^2)/2", title="manipulability")
    axs[1].axhline(-math.pi / 2, color="k", lw=0.5)
    axs[1].axhline(-3 * math.pi / 2, color="k", lw=0.5)
    axs[1].set(xlabel="t (s)", ylabel="q3 (rad)", title="joint 3 and its limits")
    axs[0].legend(fontsize=8)
    fig.tight_layout()
    paths.append(out / "null_space.png")
    fig.savefig(paths[-1], dpi=100)
    plt.close("all")
    return paths
