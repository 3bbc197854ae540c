"""What to generate: the language-neutral description every emitter renders.

A capability (serial kinematics, singularities, closed chains, statics, inverse kinematics)
contributes functions to a :class:`Unit` through a provider ``functions(model) -> list``.
Emitters for C and Python render a Unit through the templates in ``templates/``; they never
look at robot models themselves. Data flows one way: spec -> model -> Unit -> text.

Two kinds of function:

* :class:`ExprFunction`: outputs are sympy matrices of the inputs' symbols. The printer
  shares sin/cos, eliminates common subexpressions across all outputs and writes straight-line
  code.
* :class:`TemplateFunction`: an algorithm (QR solve, Newton iteration, damped least squares)
  written once per language as a jinja2 macro in ``templates/<lang>/``, calling the unit's
  expression functions. Its ``context`` carries the sizes and names the macro needs.

How a template function is rendered
-----------------------------------
For each language ``<lang>`` in (``c``, ``python``) the file ``templates/<lang>/<macro>.jinja``
must define these jinja2 macros (the emitter imports the file and calls them):

* ``signature(f, u)`` (C only): the prototype without the trailing ``;``, e.g.
  ``void {{ u.prefix }}_{{ f.name }}(const {{ u.scalar }} q[{{ u.sizes.N }}], ...)``. The
  header declares it, the source defines it with the body below.
* ``body(f, u)``: the statements of the function. In C they go between the braces of the
  definition; in Python they are the body of ``def {{ f.name }}(...)`` whose parameters are
  the names of ``f.inputs`` (then ``params=DEFAULT_PARAMS`` in a runtime-params build), and
  must ``return`` the outputs in ``f.outputs`` order.

``f`` is the :class:`TemplateFunction` (``f.context`` is the macro's own data: sizes, names
of the functions it calls, tolerances). ``u`` describes the emitted unit, the same object for
every macro:

* ``u.prefix`` (C symbol prefix, the unit name), ``u.upper`` (macro prefix), ``u.sizes``
  (``{"N": 6, ...}``, each also a ``#define <UPPER>_<KEY>``);
* ``u.scalar`` (``double`` or ``float``), ``u.lit(x)`` (a literal: ``0.5`` or ``0.5F``),
  ``u.math(name)`` (``sqrt`` or ``sqrtf``; Python: ``np.sqrt``);
* ``u.params_arg`` (``"const <prefix>_params *p, "`` in a runtime-params C build, else
  ``""``) and ``u.params_pass`` (``"p, "`` or ``""``): put them first in every call to another
  function of the unit and in the signature, so a template function works in both builds;
  in Python ``u.params_pass`` is ``"params=params"`` or ``""``;
* ``u.functions`` (name -> function) to look up a callee's arrays.

An input :class:`Array` with ``by_value`` set (``"scalar"`` or ``"int"``) is one value passed
by value in C; the signature macro spells it (``double lambda``, ``int scheme``). Python
receives a float or int, or an array of shape (..., 1) in batches. A template function may
return ``int`` (a status) in C; the self-test and ``derive verify`` compare its outputs.

``returns`` makes the last of ``f.outputs`` (size 1) the C return value: ``"int"`` for a
status (0 ok), ``"scalar"`` for a number; Python returns it last, as an array. An input named
in ``inout`` is also an output of the same name: C receives one non-const array (the guess
in, the result out); Python takes it as an input and returns the result. A macro file may
define ``selftest(f, u, args, outs)``, the statements ``test_<name>.c`` runs to call the
function for one case (``args``: the inputs' C names, ``outs``: the output buffers'); without
it the self-test calls ``<prefix>_<name>(args..., outs...)``.

C rules hold for macro code too: fixed-size local arrays only (sizes from ``u.sizes``, no
VLAs), no recursion, no allocation, ``const`` where a value is not reassigned, and no
file-scope helpers (``derive verify`` compiles several builds of one unit in a single
translation unit, renaming only the unit's functions): a helper is a TemplateFunction of its
own, listed in ``requires``. Each function
in ``requires`` must be in the unit; the emitter orders definitions so callees come first.
The serial provider has no template function (issue 3 needs none);
``tests/test_codegen_template.py`` renders and runs one to keep the mechanism honest.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp


@dataclass(frozen=True)
class Array:
    """A fixed-size array argument or result, flattened row-major.

    ``symbols`` are the sympy symbols an input binds, in flattened order (empty for outputs).
    ``shape`` is the logical shape, e.g. (6, 7) for a Jacobian; C sees ``double name[6*7]``.
    """

    name: str
    shape: tuple[int, ...]
    doc: str
    symbols: tuple[sp.Symbol, ...] = ()
    extent: str = ""          # C extent in size keys, e.g. "6*N"; empty: the number
    sample: tuple[tuple[float, float], ...] = ()   # per-entry ranges for test inputs
    # "" an array (pointer); "scalar": one value of the unit's scalar type passed by value
    # (C ``double lambda``); "int": a C ``int`` by value (an enumeration; ``sample`` holds the
    # inclusive range its test values are drawn from). Shape (1,) either way.
    by_value: str = ""

    @property
    def size(self) -> int:
        n = 1
        for s in self.shape:
            n *= s
        return n


STATUS_ARRAY = Array("status", (1,), "status (0 OK, 1 SINGULAR, 3 NONFINITE; "
                     "derive.codegen.status)")


@dataclass(frozen=True)
class ExprFunction:
    """``void <prefix>_<name>(inputs..., outputs...)`` with outputs given as expressions."""

    name: str
    doc: str                                   # what it returns: shape, frame, layout, units
    inputs: tuple[Array, ...]
    outputs: tuple[tuple[Array, sp.Matrix], ...]
    returns_scalar: bool = False               # True: one 1x1 output returned by value
    # A representation singularity: with ``guard`` set the function returns an int status
    # (derive.codegen.status): SINGULAR, outputs zero, where guard <= tol (per scalar type,
    # ``guard_tol`` pairs); NONFINITE for a non-finite input or output. Python returns
    # (outputs..., status).
    guard: sp.Expr | None = None
    guard_tol: tuple[tuple[str, float], ...] = ()
    # The same outputs written another way, equal in value (e.g. the Jacobian as a chain of
    # rotations and cross products instead of simplified entries): the lowering optimises each
    # and emits the cheapest, the first of equals (``outputs`` before any of these). Self-test
    # references and documentation always use ``outputs``.
    alternatives: tuple[tuple[sp.Matrix, ...], ...] = ()
    # Functions of one unit with the same family are lowered one after another in one
    # expression DAG (derive.codegen.straightline.lower): for functions built on each
    # other's expressions (det J J^T is the sum of the squared maximal minors, the
    # manipulability its root) the optimiser's memo then answers the shared parts once.
    family: str = ""

    @property
    def returns(self) -> str:
        return "int" if self.guard is not None else ""

    @property
    def result_arrays(self) -> tuple[Array, ...]:
        """The outputs as callers see them: the status last when there is a guard."""
        arrays = tuple(a for a, _ in self.outputs)
        return arrays + (STATUS_ARRAY,) if self.guard is not None else arrays


@dataclass(frozen=True)
class TemplateFunction:
    """An algorithm written as a template macro (``templates/<lang>/<macro>.jinja``)."""

    name: str
    doc: str
    macro: str                                 # template file stem shared by all languages
    inputs: tuple[Array, ...] = ()
    outputs: tuple[Array, ...] = ()
    context: dict = field(default_factory=dict)
    requires: tuple[str, ...] = ()             # names of functions it calls
    returns: str = ""                          # "int" or "scalar": the last output is returned
    inout: tuple[str, ...] = ()                # inputs the C function overwrites (outputs too)


@dataclass(frozen=True)
class SpecialCase:
    """A self-test case chosen for what it exercises, not drawn at random.

    ``inputs`` fixes entries of input arrays, name -> ((index, value), ...) (the rest are
    drawn as for a random case);
    ``rank_singular``: the configuration is an exact singularity (``derive singularities``
    printed it), so every rank-deciding function whose task Jacobian is rank-deficient there
    must return SINGULAR; ``converges``: functions that must return OK here (a solve
    from a guess near its solution)."""

    label: str
    inputs: dict[str, tuple[tuple[int, float], ...]]
    rank_singular: bool = False
    converges: tuple[str, ...] = ()


@dataclass
class Unit:
    """Everything one generated module holds."""

    name: str                                  # C prefix and Python module name
    spec_path: str                             # shown in the banner, relative to the repo
    kind: str                                  # "serial" | "closed_chain"
    notes: list[str]                           # header comment lines: convention, frames, ...
    sizes: dict[str, int]                      # #define <NAME>_<KEY> value
    parameters: dict[sp.Symbol, sp.Expr]       # geometry symbols -> default values
    runtime_params: bool = False               # True: parameters are a struct argument
    functions: list[ExprFunction | TemplateFunction] = field(default_factory=list)
    cases: list[SpecialCase] = field(default_factory=list)     # self-test cases to add
