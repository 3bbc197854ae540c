"""Spec file to symbolic model: the one entry point commands use."""
from __future__ import annotations

from derive import budget
from derive.errors import SpecError
from derive.kinematics.serial import SerialModel
from derive.spec.load import load_spec
from derive.spec.tolerance import SPEC_SNAP


def load_serial_model(path: str, *, numeric: bool = False, base_link: str | None = None,
                      tip_link: str | None = None, snap=SPEC_SNAP) -> SerialModel:
    """The model of a DH spec, a URDF spec or a .urdf file (chain ``base_link`` -> ``tip_link``;
    ``snap`` as for :func:`derive.spec.load_spec`)."""
    spec = load_spec(path, base_link=base_link, tip_link=tip_link, snap=snap)
    if spec.kind != "serial":
        raise SpecError(f"this command needs a serial chain, not kind {spec.kind!r}", file=path)
    with budget.stage("building the kinematic model"):
        return SerialModel(spec, numeric_geometry=numeric)
