"""The budget of symbolic work one command may spend, and the stage it is spending it on.

Bounds at parse time (:mod:`derive.expr`, the joint limits of the spec loaders) keep every
single value small, but a chain within them can still be beyond reach: eight joints with
generic twists already make the code-generation simplifier run for many minutes. So each
command runs under a CPU-time budget (``DEFAULT_SECONDS``, ``derive --budget``). CPU time, not
wall time, so a loaded machine does not make a command fail that passes on an idle one, and a
compiler derive starts (a child process) does not count. When the budget is spent the command
stops with one line naming the stage that was running and the input it was working on
(:func:`subject`: the spec file, and the field whose size the work follows, with its line);
nothing has been written by then, because commands write their output only after all
symbolic work (``derive generate`` is all or nothing).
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
_raised: list[BudgetExceeded] = []   # the first budget error the timer raised, while armed
# (file, line, field) of the input the running work is about; set by the spec loader
_subject: list[tuple[str | None, int | None, str | None]] = []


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
    """Forget the stage and input of an earlier failure (a new command starts)."""
    _failed.clear()
    _subject.clear()


def subject(file: str | None, line: int | None = None, field: str | None = None) -> None:
    """Name the input the work from here on is about, replacing the last one (``derive
    generate`` loads its specs one after another): a spec file while it is read, then the
    field its derivation follows (``joints``, ``constraints``, a URDF chain) and that
    field's line."""
    _subject[:] = [(file, line, field)]


def current_subject() -> tuple[str | None, int | None, str | None]:
    return _subject[0] if _subject else (None, None, None)


def work_error(message: str, cls: type[SpecError] = SpecError) -> SpecError:
    """An error about the running work as a whole (budget, recursion depth), located at
    :func:`current_subject`. Without a line (the file was still being read) it says so."""
    file, line, field = current_subject()
    if file is not None and line is None:
        message += ("; no line or field to point at: the work was on the file as a whole"
                    if field is None else f"; no line to point at: the work was on all of "
                    f"{field}")
    return cls(message, file=file, line=line, field=field)


def _expired(signum: int, frame: object) -> None:
    if _armed:
        error = work_error(f"{current_stage()}: stopped after {_limit:g} s of CPU time, the "
                           "budget for symbolic work (derive --budget SECONDS); the spec is "
                           "too large or too irregular to derive within it", BudgetExceeded)
        if not _raised:
            _raised.append(error)
        raise error


def _budget_cause(exc: BaseException) -> BudgetExceeded | None:
    """The budget error ``exc`` was raised from or while handling, if any."""
    seen: set[int] = set()
    todo: list[BaseException | None] = [exc]
    while todo:
        e = todo.pop()
        if e is None or id(e) in seen:
            continue
        seen.add(id(e))
        if isinstance(e, BudgetExceeded):
            return e
        todo += [e.__cause__, e.__context__]
    return None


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
    _raised.clear()
    _armed = True
    signal.setitimer(signal.ITIMER_PROF, _limit, _RETRY_SECONDS)
    try:
        yield
    except BudgetExceeded:
        raise
    except Exception as exc:
        # library code that wraps what it catches (numpy's polynomial arithmetic turns any
        # exception into "ValueError: Coefficient arrays have no common type") or swallows
        # it (numpy's Polynomial.__add__ answers NotImplemented, and Python then raises a
        # TypeError with no trace of the budget) would turn the budget's one line into a
        # traceback: once the budget has been spent, whatever comes out is that error
        spent = _budget_cause(exc) or (_raised[0] if _raised else None)
        if spent is None:
            raise
        raise spent from None
    finally:
        _raised.clear()
        _armed = False
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, previous)

