"""What ``derive verify`` compares, and how a comparison is scored.

An :class:`Oracle` is an independent reference for one function of a unit. Providers return
them from ``oracles(model)``; ``derive verify`` evaluates each at every random configuration
and compares it with the compiled C (gcc, double). The generic comparisons every function
gets (C double/float, each compiler, runtime parameters, Python, the unsimplified symbolic
expression) live in :mod:`.verify`; oracles add what only the capability knows (finite
differences of FK, casadi AD of an FK built from the DH table, ...).
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

Inputs = dict[str, np.ndarray]
# call(function_name, inputs) -> outputs, each a flat float64 array (C, gcc, double)
Caller = Callable[[str, Inputs], list[np.ndarray]]


@dataclass(frozen=True)
class Oracle:
    """``reference(inputs, call)`` returns the expected outputs of ``function`` (one flat
    array per output) at ``inputs``, or None to skip that configuration (e.g. too close to
    a singularity for finite differences). ``call`` runs any compiled function of the unit."""

    function: str
    name: str
    reference: Callable[[Inputs, Caller], list[np.ndarray] | None]
    atol: float
    rtol: float


@dataclass
class Score:
    """Worst errors of one check over all configurations."""

    function: str
    check: str
    atol: float
    rtol: float
    max_abs: float = 0.0
    max_rel: float = 0.0
    worst_excess: float = 0.0      # max of |a - b| / (atol + rtol |b|); pass when <= 1
    samples: int = 0
    note: str = ""
    failed_reason: str = ""
    numeric: bool = True            # False: a pass/fail step (compile, self-test)

    def add(self, got: Sequence[np.ndarray], want: Sequence[np.ndarray]) -> None:
        for g, w in zip(got, want, strict=True):
            g = np.asarray(g, dtype=float).ravel()
            w = np.asarray(w, dtype=float).ravel()
            if g.shape != w.shape:
                self.failed_reason = f"shape {g.shape} != {w.shape}"
                self.worst_excess = np.inf
                return
            err = np.abs(g - w)
            if not np.all(np.isfinite(g)):
                self.failed_reason = "non-finite output"
                self.worst_excess = np.inf
                return
            self.max_abs = max(self.max_abs, float(err.max(initial=0.0)))
            big = np.abs(w) > 1e-9
            if big.any():
                self.max_rel = max(self.max_rel, float((err[big] / np.abs(w[big])).max()))
            self.worst_excess = max(self.worst_excess,
                                    float((err / (self.atol + self.rtol * np.abs(w))).max(
                                        initial=0.0)))
        self.samples += 1

    @property
    def ok(self) -> bool:
        return not self.failed_reason and self.worst_excess <= 1.0 and self.samples > 0


@dataclass
class Report:
    scores: list[Score] = field(default_factory=list)
    lines: list[str] = field(default_factory=list)    # free-form notes printed after the table

    @property
    def ok(self) -> bool:
        return all(s.ok for s in self.scores)

    def table(self) -> str:
        head = ("function", "check", "max abs", "max rel", "tolerance", "n", "result")
        rows = [head]
        for s in self.scores:
            result = "ok" if s.ok else ("FAIL " + (s.failed_reason or
                                                   ("no samples" if not s.samples else
                                                    f"{s.worst_excess:.3g}x tolerance")))
            if s.numeric:
                rows.append((s.function, s.check, f"{s.max_abs:.2e}", f"{s.max_rel:.2e}",
                             f"{s.atol:.0e}+{s.rtol:.0e}|x|", str(s.samples), result))
            else:
                rows.append((s.function, s.check, "-", "-", "pass/fail", "-", result))
        widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
        out = []
        for k, r in enumerate(rows):
            out.append("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
            if k == 0:
                out.append("  ".join("-" * w for w in widths))
        return "\n".join(out)
