"""Spec file to symbolic model: the one entry point commands use."""
from __future__ import annotations

from .errors import SpecError
from .serial import SerialModel
from .spec import SerialSpec, load_spec


def load_serial_model(path: str, *, numeric: bool = False) -> SerialModel:
    spec = load_spec(path)
    if not isinstance(spec, SerialSpec):
        raise SpecError(f"this command needs a serial chain, not kind {spec.kind!r}", file=path)
    return SerialModel(spec, numeric_geometry=numeric)
