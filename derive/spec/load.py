"""Any spec file to its frozen spec object: DH tables, URDF chains and closed chains.

The one entry point of the input stage: :func:`load_spec` reads the file and hands it to the
loader of its kind (:mod:`.serial`, :mod:`.urdf`, :mod:`.closed`).
"""
from __future__ import annotations

from derive import budget
from derive.errors import SpecError
from derive.spec.serial import load_serial
from derive.spec.tolerance import SPEC_SNAP
from derive.spec.yamlnodes import read_doc

# what makes a path a URDF file; the URDF and closed-chain loaders are imported only for
# input of their kind (a DH table's command does not pay for them)
URDF_SUFFIXES = (".urdf", ".xml")


def is_urdf_path(path: str) -> bool:
    return path.lower().endswith(URDF_SUFFIXES)


def load_spec(path: str, *, base_link: str | None = None, tip_link: str | None = None,
              snap=SPEC_SNAP):
    """Load and validate any spec file; raises SpecError with file, line and field.

    A ``.urdf`` (or ``.xml``) file is read as a URDF, the chain running from ``base_link`` to
    ``tip_link`` (:func:`derive.spec.urdf.load_urdf`); a YAML spec of ``kind: urdf`` names its
    URDF and links itself. ``snap`` is the command line's recognition of URDF geometry
    (:mod:`derive.spec.snap`): a Tolerance, None (``--exact-input``) or SPEC_SNAP (the spec's
    own ``snap`` field, else the default tolerances).
    """
    budget.subject(path)
    with budget.stage("reading the spec"):
        spec = _load_any(path, base_link, tip_link, snap)
    budget.subject(*work_location(spec))
    return spec


def work_location(spec) -> tuple[str, int | None, str]:
    """(file, line, field) of what a spec's symbolic work follows, for errors about that
    work as a whole (the budget, recursion depth): a DH table's ``joints``, a closed chain's
    ``constraints``, a URDF's chain from its first moving joint's element."""
    if spec.kind == "closed_chain":
        return spec.path, spec.lines.get("constraints"), "constraints"
    if spec.convention == "urdf":         # derive.spec.urdf.UrdfSpec
        return spec.urdf, spec.joints[0].line, f"chain {spec.base_link} -> {spec.tip_link}"
    return spec.path, spec.lines.get("joints"), "joints"


def _load_any(path: str, base_link: str | None, tip_link: str | None, snap):
    if is_urdf_path(path):
        from derive.spec import urdf
        return urdf.load_urdf(path, base_link, tip_link,
                              urdf.DEFAULT_RECOGNITION if snap == SPEC_SNAP else snap)
    if base_link is not None or tip_link is not None:
        raise SpecError("--base/--tip select the links of a .urdf file; a spec of kind urdf "
                        "names them as base_link and tip_link", file=path)
    doc = read_doc(path)
    fields = doc.mapping(doc.root, "")
    kind = "serial"
    if "kind" in fields:
        kind = doc.string(fields["kind"][1], "kind")
    if kind == "urdf":
        from derive.spec import urdf
        return urdf.load_urdf_kind(doc, fields, snap)
    if snap != SPEC_SNAP:
        raise SpecError("--snap/--exact-input recognise the geometry of URDF input; a spec "
                        f"of kind {kind} writes its geometry exactly", file=path)
    if kind == "serial":
        return load_serial(doc, fields)
    if kind == "closed_chain":
        from derive.spec.closed import load_closed_chain
        return load_closed_chain(doc, fields)
    raise doc.error(fields["kind"][1], "kind",
                    f"unknown kind {kind!r} (serial, urdf, closed_chain)")
