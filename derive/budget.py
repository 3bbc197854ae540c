"""The budget of symbolic work one command may spend, and the stage it is spending it on.

Bounds at parse time (:mod:`derive.expr`, the joint limits of the spec loaders) keep every
single value small, but a chain within them can still be beyond reach: eight joints with
generic twists already make the code-generation simplifier run for many minutes. So each
command runs under a CPU-time budget (``DEFAULT_SECONDS``, ``derive --budget``). CPU time, not
wall time, so a loaded machine does not make a command fail that passes on an idle one, and a
compiler derive starts (a child process) does not count. When the budget is spent the command
stops with one line naming the stage that was running; nothing has been written by then,
because commands write their output only after all symbolic work (``derive generate`` is all
or nothing).
"""
from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from derive.errors import SpecError

DEFAULT_SECONDS = 300.0
_RETRY_SECONDS = 0.25   # re-raise this often if library code swallowed the first raise

_stages: list[str] = []
_failed: list[str] = []   # the innermost stage an exception left, until the next command
_armed = False
_limit = 0.0


class BudgetExceeded(SpecError):
    """The command spent its symbolic-work budget (exit code 2, like any unusable input)."""


@contextmanager
def stage(name: str) -> Iterator[None]:
    """Mark the body as stage ``name`` (the innermost stage is the one a budget error names)."""
    _stages.append(name)
    try:
        yield
    except BaseException:
        if not _failed:
            _failed.append(name)
        raise
    finally:
        _stages.pop()


def current_stage() -> str:
    return _stages[-1] if _stages else "starting"


def failed_stage() -> str:
    """The innermost stage the exception being handled came out of."""
    return _failed[0] if _failed else current_stage()


def reset() -> None:
    """Forget the stage of an earlier failure (a new command starts)."""
    _failed.clear()


def _expired(signum: int, frame: object) -> None:
    if _armed:
        raise BudgetExceeded(f"{current_stage()}: stopped after {_limit:g} s of CPU time, the "
                             "budget for symbolic work (derive --budget SECONDS); the spec is "
                             "too large or too irregular to derive within it")


@contextmanager
def limited(seconds: float | None) -> Iterator[None]:
    """Run the body under a CPU-time limit of ``seconds`` (None or 0: no limit). Only in the
    main thread of a platform with interval timers; elsewhere the body runs unlimited."""
    global _armed, _limit
    usable = (seconds and hasattr(signal, "setitimer")
              and threading.current_thread() is threading.main_thread() and not _armed)
    if not usable:
        yield
        return
    previous = signal.signal(signal.SIGPROF, _expired)
    _limit = float(seconds)
    _armed = True
    signal.setitimer(signal.ITIMER_PROF, _limit, _RETRY_SECONDS)
    try:
        yield
    finally:
        _armed = False
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, previous)
