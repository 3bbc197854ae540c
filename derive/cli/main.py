"""The ``derive`` command line: one subcommand module per capability in :mod:`derive.cli`.

Each module has ``register(sub)``, which adds its subcommands and their handlers; a handler
parses nothing itself beyond argparse and calls the library. Exit codes: 0 ok, 1 verification
failure, 2 bad input or usage.
"""
from __future__ import annotations

import argparse
import atexit
import functools
import gc
import importlib
import importlib.machinery
import os
import sys
import threading
import types
from collections.abc import Sequence

from derive import budget
from derive.cli import (closed, dh, generate, kinematics, report, singularities, statics,
                        verify)
from derive.errors import SpecError, VerificationError, reset_warnings

# in the order `derive --help` lists them
SUBCOMMANDS = (kinematics, singularities, closed, generate, verify, statics, report, dh)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="derive",
        description="Symbolic velocity kinematics and code generation for manipulators.")
    parser.add_argument("--budget", type=_seconds, default=budget.DEFAULT_SECONDS,
                        metavar="SECONDS", help="CPU seconds of symbolic work a command may "
                        f"spend before it stops with an error (default {budget.DEFAULT_SECONDS:g}"
                        "; 0: no limit)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in SUBCOMMANDS:
        module.register(sub)
    return parser


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0 <= value < 1e9:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}")
    return value


def _input_file(args: argparse.Namespace) -> str | None:
    """The spec file to name in errors raised without a file: the one the command reads, or
    (``derive generate`` with several) the one being worked on."""
    spec = getattr(args, "spec", None)
    if isinstance(spec, list):
        spec = spec[0] if len(spec) == 1 else budget.current_subject()[0]
    return spec if isinstance(spec, str) else None


@functools.lru_cache(maxsize=1)
def _parser() -> argparse.ArgumentParser:
    """The parser, built once per process: parse_args leaves it unchanged, and building it
    (eight subcommands, about a hundred options) costs milliseconds that a process calling
    main() many times (the test suite, a script) would pay on every call."""
    return build_parser()


# the cyclic garbage collector's thresholds for a process that runs one command (see run)
GC_THRESHOLDS = (3_000_000, 50, 100)


def _collect_rarely() -> None:
    """Tune the cyclic garbage collector for one command's process.

    Symbolic work allocates millions of small objects that live long (derived expressions,
    sympy's caches, the optimiser's DAGs), and the collector traverses every one that
    outlives a collection: with Python's default thresholds (700, 10, 10) that was 12% of a
    PUMA 560 ``generate`` and 17% of a 7-joint arm's (ten full collections of the heap
    among them). What the imports made is frozen (it lives as long as the process), and the
    collector runs once the command holds three million objects more than at its last
    collection: no 7-joint arm's ``generate`` gets there (a Sawyer-class arm makes about two
    million), so none pays for collecting, for about 16% more peak memory; a longer command
    (many specs, a runaway input until the budget stops it) is still collected, every three
    million objects."""
    gc.freeze()
    gc.set_threshold(*GC_THRESHOLDS)


def run() -> None:
    """The ``derive`` command (the console script and ``python -m derive``): the process
    runs this one command, so the garbage collector is tuned for it
    (:func:`_collect_rarely`), and it ends without tearing the interpreter down
    (:func:`_exit`). :func:`main` is the same command without either, for a caller that
    goes on (a test, a script running several commands)."""
    _collect_rarely()
    defer_sympy_tensor()
    one_blas_thread()
    _exit(main())


# numpy's OpenBLAS, as the command's process runs it (see one_blas_thread)
BLAS_THREADS = {"OPENBLAS_NUM_THREADS": "1"}


def one_blas_thread() -> None:
    """Let numpy's OpenBLAS run on the command's own thread (unless the environment already
    says how many threads it gets): loaded with numpy, it starts a thread for each further
    core, and each spins between the calls it is given. Every matrix derive hands it is
    far too small for OpenBLAS to split it over threads (a 6 x 7 Jacobian, a stack of
    them), so the only work those threads did was spinning: 16% of a ``derive
    singularities``'s CPU time on two cores. Set before numpy is imported (building the
    parser imports none), so it applies from its first call."""
    for name, value in BLAS_THREADS.items():
        os.environ.setdefault(name, value)


# what sympy's sum constructor imports on its first call, only to test for tensor terms
TENSOR_MODULE = "sympy.tensor.tensor"


class _NoInstance:
    """A class nothing is an instance of: what :class:`_TensorStandIn` gives ``Add.flatten``
    for ``TensExpr`` and ``TensAdd``."""


class _TensorStandIn(types.ModuleType):
    """``sympy.tensor.tensor`` in the command's process until something needs more of it
    than sympy's sum constructor.

    ``Add.flatten`` imports ``TensExpr`` and ``TensAdd`` from it on every call, only to ask
    whether a term is an instance of ``TensExpr`` (``TensAdd`` is used only when one is).
    The first call imports the module and, with it, ``sympy.combinatorics``, which builds
    its polyhedra as it is imported: 7% of the instructions of a ``derive singularities``
    (about 0.03 s), for a class of which no instance can exist until that module has been
    imported. So ``Add.flatten`` gets :class:`_NoInstance` for both names (its test answers
    False, as it would), and anything else (another name, or those two names asked for by
    any other code) imports the real module, which then replaces this one in
    ``sys.modules`` and in the ``sympy.tensor`` package: every later import gets the real
    module, ``Add.flatten``'s included, and the stand-in forwards to it whoever kept it."""

    def __getattr__(self, name: str):
        if name.startswith("__"):
            raise AttributeError(name)
        if name in ("TensExpr", "TensAdd") and self.__dict__.get("_real") is None \
                and sys._getframe(1).f_code is _flatten_code():
            return _NoInstance
        return getattr(self._import_real(), name)

    def _import_real(self) -> types.ModuleType:
        real = self.__dict__.get("_real")
        if real is None:
            if sys.modules.get(self.__name__) is self:
                del sys.modules[self.__name__]
            real = self.__dict__["_real"] = importlib.import_module(self.__name__)
        return real


@functools.lru_cache(maxsize=1)
def _flatten_code() -> types.CodeType:
    from sympy.core.add import Add
    return Add.flatten.__func__.__code__


class _TensorFinder:
    """Creates :class:`_TensorStandIn` the first time ``sympy.tensor.tensor`` is imported
    (after its package, which the import system then gives the attribute as for any
    submodule), and leaves the import system at once: it is asked once."""

    @classmethod
    def find_spec(cls, name, path=None, target=None):
        if name != TENSOR_MODULE:
            return None
        if cls in sys.meta_path:
            sys.meta_path.remove(cls)
        return importlib.machinery.ModuleSpec(name, cls)

    @staticmethod
    def create_module(spec) -> types.ModuleType:
        return _TensorStandIn(spec.name)

    @staticmethod
    def exec_module(module: types.ModuleType) -> None:
        pass


def defer_sympy_tensor() -> None:
    """Let the command's process (:func:`run`) do without ``sympy.tensor.tensor`` until it
    needs it (see :class:`_TensorStandIn`); nothing changes once it has been imported."""
    if TENSOR_MODULE not in sys.modules and _TensorFinder not in sys.meta_path:
        sys.meta_path.insert(0, _TensorFinder)


def _exit(code: int) -> None:
    """End the process with ``code`` once the command is done, skipping the interpreter's
    teardown: a final collection over the whole heap and the freeing of every object one by
    one, which took 0.3 CPU s after a PUMA 560 ``generate`` and 0.7 s after a 7-joint arm's.
    What the process owes the outside world is done first: the outputs are written and
    closed by then, stdout and stderr are flushed and the ``atexit`` handlers run (the
    temporary files a library cleans up at exit among them). Where that cannot be relied
    on the normal exit is taken: another thread still running, a profiler or tracer
    attached (it writes its results at exit), a flush that fails (a closed pipe, which
    Python's own exit reports); what the command made is frozen first, so that even then
    the interpreter's last collection skips it (0.4 s of a PUMA 560 generate)."""
    gc.freeze()
    if threading.active_count() > 1 or sys.getprofile() is not None \
            or sys.gettrace() is not None:
        sys.exit(code)
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):
        sys.exit(code)
    atexit._run_exitfuncs()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except (OSError, ValueError):
        pass
    os._exit(code)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command (``argv`` None: the process's command line) and return its exit
    code; the process itself runs :func:`run`."""
    parser = _parser()
    args = parser.parse_args(argv)
    budget.reset()
    budget.subject(_input_file(args))
    reset_warnings()
    try:
        with budget.limited(args.budget), budget.stage(f"derive {args.command}"):
            return args.handler(args)
    except SpecError as exc:
        print(f"derive: error: {exc.located(file=_input_file(args))}", file=sys.stderr)
        return 2
    except (RecursionError, MemoryError) as exc:
        # the last guard: bounds at parse time and the budget should stop bad input first
        what = "nested too deeply" if isinstance(exc, RecursionError) else "too large"
        error = budget.work_error(f"{budget.failed_stage()}: the expressions are {what} to "
                                  f"derive ({type(exc).__name__})")
        print(f"derive: error: {error.located(file=_input_file(args))}", file=sys.stderr)
        return 2
    except VerificationError as exc:
        print(f"derive: verification failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0
    except OSError as exc:
        # an output that cannot be written (--out under a file, a full disk): inputs are read
        # through derive.spec.inputfile, which reports its own errors
        name = exc.filename if isinstance(exc.filename, str) else _input_file(args)
        error = SpecError(f"cannot write: {exc.strerror or exc}", file=name)
        print(f"derive: error: {error}", file=sys.stderr)
        return 2
