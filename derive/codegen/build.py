"""The build step: a spec and the registered providers give one :class:`~.unit.Unit`.

Adding a capability to the generated code is one line here: add the provider's module
path and the spec kinds it serves to :data:`PROVIDERS`. A provider module
(``derive/codegen/providers/``; see :mod:`.providers.serial_kinematics`, the first one)
declares ``KINDS`` (spec kinds it serves) and ``functions(model)``, and optionally
``notes(model)``, ``sizes(model)``, ``cases(model)`` (self-test cases,
:class:`~.unit.SpecialCase`) and ``oracles(model, python)``. A new spec kind also needs its model
constructor in :data:`MODELS`. Providers run in the order listed; function names must be
unique across them.
"""
from __future__ import annotations

import dataclasses
import importlib
from collections.abc import Callable
from types import ModuleType
from typing import Any

from derive.codegen.unit import ExprFunction, TemplateFunction, Unit
from derive.errors import SpecError

# module path -> the spec kinds it serves (the module's KINDS, which providers_for checks):
# a command imports the providers of its spec's kind only
PROVIDERS: dict[str, tuple[str, ...]] = {
    "derive.codegen.providers.serial_kinematics": ("serial",),
    "derive.codegen.providers.singularities": ("serial",),
    "derive.codegen.providers.statics": ("serial",),
    "derive.codegen.providers.closed": ("closed_chain",),
    "derive.codegen.providers.ik": ("serial",),
}


def _serial_model(spec: Any, numeric_geometry: bool) -> Any:
    from derive.kinematics.serial import SerialModel
    return SerialModel(spec, numeric_geometry=numeric_geometry)


def _closed_chain_model(spec: Any, numeric_geometry: bool) -> Any:
    from derive.kinematics.closed import ClosedChainModel
    return ClosedChainModel(spec, numeric_geometry=numeric_geometry)


# spec kind -> model(spec, numeric_geometry)
MODELS: dict[str, Callable[[Any, bool], Any]] = {
    "serial": _serial_model,
    "closed_chain": _closed_chain_model,
}


def _shared_inputs(fn, inputs: dict):
    """One description per input array name across providers (the first one's: its doc,
    C extent and test ranges), so every signature spells ``q`` alike."""
    if not isinstance(fn, ExprFunction):
        return fn
    arrays = []
    for a in fn.inputs:
        first = inputs.setdefault(a.name, a)
        same = first.shape == a.shape and first.symbols == a.symbols
        arrays.append(first if same else a)
    return dataclasses.replace(fn, inputs=tuple(arrays))


class NoProvider(SpecError):
    """No provider emits code for this kind of spec (yet)."""


def providers_for(kind: str) -> list[ModuleType]:
    out = []
    for path, kinds in PROVIDERS.items():
        if kind not in kinds:
            continue
        module = importlib.import_module(path)
        if tuple(getattr(module, "KINDS", ())) != kinds:
            raise ValueError(f"{path} serves {getattr(module, 'KINDS', ())}, PROVIDERS says "
                             f"{kinds}")
        out.append(module)
    return out


def model_for(spec: Any, *, runtime_params: bool = False) -> Any:
    if spec.kind not in MODELS or not providers_for(spec.kind):
        raise NoProvider(f"no code-generation provider for kind {spec.kind!r} yet",
                         file=spec.path)
    return MODELS[spec.kind](spec, not runtime_params)


def build_unit(spec: Any, *, runtime_params: bool = False, model: Any = None) -> Unit:
    """Collect every provider's functions for ``spec`` into one unit.

    Geometry parameters are substituted by their defaults unless ``runtime_params``, in which
    case they stay symbols and the emitted code takes them as an argument.
    """
    if model is None:
        model = model_for(spec, runtime_params=runtime_params)
    params = dict(spec.parameter_values())
    unit = Unit(name=spec.name, spec_path=spec.path, kind=spec.kind, notes=[], sizes={},
                parameters=params, runtime_params=runtime_params and bool(params))
    if runtime_params and not params:
        unit.notes.append("geometry: the spec names no parameters, so a runtime-params build "
                          "has the same signatures as a baked one")
    seen: set[str] = set()
    inputs: dict = {}
    for provider in providers_for(spec.kind):
        for fn in provider.functions(model):
            if not isinstance(fn, (ExprFunction, TemplateFunction)):
                raise TypeError(f"{provider.__name__} returned {type(fn).__name__}")
            if fn.name in seen:
                raise ValueError(f"function {fn.name!r} contributed twice "
                                 f"(second time by {provider.__name__})")
            seen.add(fn.name)
            unit.functions.append(_shared_inputs(fn, inputs))
        if hasattr(provider, "notes"):
            unit.notes.extend(provider.notes(model))
        if hasattr(provider, "sizes"):
            unit.sizes.update(provider.sizes(model))
        if hasattr(provider, "cases"):
            unit.cases.extend(provider.cases(model))
    return unit
