"""Progress of long commands on stderr: one line per stage that took over a second.

Used by ``derive generate``, ``verify``, ``singularities`` and ``report``.

``generate``, ``verify``, ``singularities`` and ``report`` time their stages through one
:class:`Progress` each; a stage that took at least :data:`THRESHOLD_SECONDS` prints

    derive verify kinova_gen3: compiling (gcc, clang) done in 4.21 s

when it ends. Quick stages print nothing, ``--quiet`` turns every line off, and nothing is ever
written to stdout, so ``--format json`` output stays clean. Every stage's time is kept in
:attr:`Progress.seconds` either way (the report shows them).
"""
from __future__ import annotations

import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from typing import TextIO

from derive import budget

THRESHOLD_SECONDS = 1.0     # shorter stages print nothing (read when a stage ends)


class Progress:
    """Timed stages of one command on one spec; prints on ``stream`` (stderr by default)."""

    def __init__(self, command: str, name: str = "", *, enabled: bool = True,
                 stream: TextIO | None = None, budget_stages: bool = False) -> None:
        self.command = command
        self.name = name
        self.enabled = enabled
        self.stream = stream
        self.budget_stages = budget_stages     # each step also a budget stage (report)
        self.seconds: dict[str, float] = {}

    @classmethod
    def quiet(cls) -> "Progress":
        """Times stages, prints nothing: the default of library calls."""
        return cls("", enabled=False)

    def for_spec(self, name: str) -> "Progress":
        """The same command and switches, for another spec (its own stage times)."""
        return Progress(self.command, name, enabled=self.enabled, stream=self.stream,
                        budget_stages=self.budget_stages)

    @contextmanager
    def step(self, what: str) -> Iterator[None]:
        """Time the body (with ``budget_stages``, also as the budget's stage: a budget error
        names it)."""
        t0 = time.perf_counter()
        with budget.stage(what) if self.budget_stages else nullcontext():
            yield
        dt = time.perf_counter() - t0
        self.seconds[what] = self.seconds.get(what, 0.0) + dt
        if self.enabled and dt >= THRESHOLD_SECONDS:
            where = f" {self.name}" if self.name else ""
            stream = self.stream if self.stream is not None else sys.stderr
            print(f"derive {self.command}{where}: {what} done in {dt:.2f} s", file=stream,
                  flush=True)
