"""What to generate: the language-neutral description every emitter renders.

A capability (serial kinematics, singularities, closed chains, statics, inverse kinematics)
contributes functions to a :class:`Unit` through a provider ``functions(model) -> list``.
Emitters for C and Python render a Unit through the templates in ``templates/``; they never
look at robot models themselves. Data flows one way: spec -> model -> Unit -> text.

Two kinds of function:

* :class:`ExprFunction`: outputs are sympy matrices of the inputs' symbols. The printer
  shares sin/cos, eliminates common subexpressions across all outputs and writes straight-line
  code.
* :class:`TemplateFunction`: an algorithm (LU solve, Newton iteration, damped least squares)
  written once per language as a jinja2 macro in ``templates/<lang>/``, calling the unit's
  expression functions. Its ``context`` carries the sizes and names the macro needs.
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

    @property
    def size(self) -> int:
        n = 1
        for s in self.shape:
            n *= s
        return n


@dataclass(frozen=True)
class ExprFunction:
    """``void <prefix>_<name>(inputs..., outputs...)`` with outputs given as expressions."""

    name: str
    doc: str                                   # what it returns: shape, frame, layout, units
    inputs: tuple[Array, ...]
    outputs: tuple[tuple[Array, sp.Matrix], ...]
    returns_scalar: bool = False               # True: one 1x1 output returned by value


@dataclass(frozen=True)
class TemplateFunction:
    """An algorithm written as a template macro (``templates/<lang>/<macro>.jinja``)."""

    name: str
    doc: str
    macro: str                                 # template file stem shared by all languages
    context: dict = field(default_factory=dict)
    requires: tuple[str, ...] = ()             # names of functions it calls


@dataclass
class Unit:
    """Everything one generated module holds."""

    name: str                                  # C prefix and Python module name
    spec_path: str                             # shown in the banner, relative to the repo
    kind: str                                  # "serial" | "closed_chain"
    notes: list[str]                           # header comment lines: convention, frames, ...
    sizes: dict[str, int]                      # #define <NAME>_<KEY> value
    parameters: dict[sp.Symbol, sp.Expr]       # geometry symbols -> default values
    functions: list[ExprFunction | TemplateFunction] = field(default_factory=list)
