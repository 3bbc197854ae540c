"""URDF input: the serial chain between two links of a ROS robot description.

A URDF is a tree of links joined by joints. Each joint has a fixed ``<origin xyz rpy>`` from
the parent link's frame to the joint frame (R = Rz(yaw) Ry(pitch) Rx(roll)) and moves the
child link about or along ``<axis>``, given in the joint frame. The chain from ``base_link`` to
``tip_link`` becomes a :class:`UrdfSpec`: fixed joints are folded into the origins of the
next moving joint (or of the tip), each revolute, continuous or prismatic joint is one joint
variable q_k, and ``<limit lower upper>`` becomes its qlim. ``<visual>``, ``<collision>``,
``<inertial>`` and everything but links and joints are ignored.

Numbers are read as the file writes them: integers stay exact (``0``, ``1``, ``-1``), decimals
become sympy Floats (``1.5708`` stays 1.5708), a decimal equal to zero becomes an exact 0, and
an angle whose double is exactly the double nearest to a multiple of pi/4
(``1.5707963267948966``, what ``repr(math.pi / 2)`` prints) becomes that exact multiple of pi,
since no double is nearer to it. The chain then recognises the geometry the file meant
(:mod:`derive.snap`: ``1.5708`` is pi/2, ``5.19179e-17`` is 0), within a tolerance the caller
sets (``--snap``, or None for ``--exact-input``), and keeps every change in ``UrdfSpec.snaps``.
Any error names the file, the element's line and the field.
"""
from __future__ import annotations

import math
import os
import re
import textwrap
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import sympy as sp

from derive.errors import SpecError
from derive.kinematics.chain import Motion, Vec, axis_motions, is_zero, origin_motions
from derive.spec.expr import check_number_text
from derive.spec.inputfile import file_problem
from derive.spec.serial import C_KEYWORDS, MAX_JOINTS, Pose, joint_symbols, load_name
from derive.spec.snap import (Deviation, Snap, exact_angle, exact_axis, exact_length,
                              frame_deviation, numeric_joint, summary)
from derive.spec.tolerance import SPEC_SNAP, Tolerance, parse_tolerance
from derive.spec.xmltree import Element, read_xml
from derive.spec.yamlnodes import Doc

MOVING = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic"}
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")

_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")
_INTEGER = re.compile(r"[+-]?[0-9]+\Z")
# the double nearest to each k pi/4 (evaluated past double precision, then rounded once)
_PI_MULTIPLES = {float(sp.N(k * sp.pi / 4, 30)): k * sp.pi / 4 for k in range(-8, 9) if k}
_C_NAME = re.compile(r"[^A-Za-z0-9_]")
_IDENTITY = Pose((sp.Integer(0),) * 3, (sp.Integer(0),) * 3)


# -- the file: links and joints -----------------------------------------------------------

@dataclass(frozen=True)
class RobotJoint:
    """One ``<joint>`` element as the file gives it (any type)."""

    name: str
    type: str
    parent: str
    child: str
    origin: Pose
    axis: Vec
    qlim: tuple[sp.Expr, sp.Expr] | None
    mimic_line: int | None
    line: int
    origin_text: tuple[int, str, str] | None = None   # line, xyz and rpy as written
    axis_text: tuple[int, str] | None = None           # line, xyz as written


@dataclass(frozen=True)
class Robot:
    """A URDF's kinematic tree: link name -> line, joint name -> joint, child link -> joint."""

    name: str
    path: str
    links: dict[str, int]
    joints: dict[str, RobotJoint]
    parent_joint: dict[str, RobotJoint]
    root: str


class _Located:
    """Builds SpecErrors for one file."""

    def __init__(self, path: str) -> None:
        self.path = path

    def error(self, at: Element | int | None, field: str | None, message: str) -> SpecError:
        """An error at an element (or a line number)."""
        line = at.line if isinstance(at, Element) else at
        return SpecError(message, file=self.path, line=line, field=field)

    def attr(self, el: Element, name: str, field: str) -> str:
        if name not in el.attrib:
            raise self.error(el, field, f"<{el.tag}> has no {name!r} attribute")
        value = el.attrib[name].strip()
        if not value:
            raise self.error(el, field, f"<{el.tag}> {name!r} is empty")
        return value

    def one(self, parent: Element, tag: str, field: str, *, required: bool) -> Element | None:
        found = parent.find_all(tag)
        if len(found) > 1:
            raise self.error(found[1], field, f"more than one <{tag}> (first on line "
                             f"{found[0].line})")
        if not found and required:
            raise self.error(parent, field, f"missing <{tag}>")
        return found[0] if found else None

    def number(self, el: Element, text: str, field: str, *, angle: bool = False) -> sp.Expr:
        """One URDF number: exact if written as an integer, else a Float (see module doc)."""
        if not _NUMBER.match(text):
            hint = " (an unexpanded xacro expression: run xacro first)" if "$" in text else ""
            raise self.error(el, field, f"malformed number {text!r}{hint}")
        try:
            check_number_text(text.lstrip("+-"))
        except SpecError as exc:
            raise self.error(el, field, exc.message) from None
        if _INTEGER.match(text):
            return sp.Integer(int(text))
        value = float(text)
        if not math.isfinite(value):
            raise self.error(el, field, f"{text!r} is not a finite number")
        if value == 0:
            return sp.Integer(0)
        if angle and value in _PI_MULTIPLES:
            return _PI_MULTIPLES[value]
        return sp.Float(text)  # sympy keeps every digit written (at least 15)

    def triple(self, el: Element, name: str, field: str, *, angle: bool = False) -> Vec:
        if name not in el.attrib:
            return (sp.Integer(0),) * 3  # type: ignore[return-value]
        parts = el.attrib[name].split()
        if len(parts) != 3:
            raise self.error(el, field, f"expected 3 numbers, got {len(parts)} in "
                             f"{el.attrib[name]!r}")
        return tuple(self.number(el, p, field, angle=angle) for p in parts)  # type: ignore


def _parse_joint(loc: _Located, el: Element, links: dict[str, int]) -> RobotJoint:
    name = loc.attr(el, "name", "joint name")
    where = f"joint {name}"
    jtype = loc.attr(el, "type", f"{where} type")
    if jtype not in JOINT_TYPES:
        raise loc.error(el, f"{where} type", f"unknown joint type {jtype!r} "
                        f"({', '.join(JOINT_TYPES)})")
    ends = {}
    for tag in ("parent", "child"):
        end = loc.one(el, tag, f"{where} <{tag}>", required=True)
        assert end is not None
        link = loc.attr(end, "link", f"{where} <{tag}> link")
        if link not in links:
            raise loc.error(end, f"{where} <{tag}> link", f"no link named {link!r}")
        ends[tag] = link
    if ends["parent"] == ends["child"]:
        raise loc.error(el, where, f"joins link {ends['child']!r} to itself (a loop)")
    origin_el = loc.one(el, "origin", f"{where} <origin>", required=False)
    origin = _IDENTITY
    if origin_el is not None:
        origin = Pose(loc.triple(origin_el, "xyz", f"{where} <origin> xyz"),
                      loc.triple(origin_el, "rpy", f"{where} <origin> rpy", angle=True))
    axis: Vec = (sp.Integer(1), sp.Integer(0), sp.Integer(0))  # URDF's default
    axis_el = loc.one(el, "axis", f"{where} <axis>", required=False)
    if axis_el is not None and jtype != "fixed":
        axis = loc.triple(axis_el, "xyz", f"{where} <axis> xyz")
        if "xyz" not in axis_el.attrib:
            raise loc.error(axis_el, f"{where} <axis> xyz", "<axis> has no 'xyz' attribute")
        if jtype in MOVING and all(is_zero(c) for c in axis):
            raise loc.error(axis_el, f"{where} <axis> xyz", "the axis is the zero vector")
    qlim = None
    limit_el = loc.one(el, "limit", f"{where} <limit>", required=jtype in ("revolute",
                                                                           "prismatic"))
    if limit_el is not None and jtype in ("revolute", "prismatic"):
        given = [k for k in ("lower", "upper") if k in limit_el.attrib]
        if given:  # an absent bound is 0, as in urdfdom
            lo, hi = (loc.number(limit_el, limit_el.attrib.get(k, "0"), f"{where} <limit> {k}",
                                 angle=jtype == "revolute") for k in ("lower", "upper"))
            if float(lo) > float(hi):
                raise loc.error(limit_el, f"{where} <limit>", f"lower limit {lo} is above "
                                f"upper limit {hi}")
            # lower == upper (CAD exporters write 0 0) gives no range: treat as unlimited
            qlim = (lo, hi) if float(lo) < float(hi) else None
    mimic = loc.one(el, "mimic", f"{where} <mimic>", required=False)
    origin_text = None if origin_el is None else (
        origin_el.line, origin_el.attrib.get("xyz", "0 0 0"), origin_el.attrib.get("rpy", "0 0 0"))
    axis_text = None if axis_el is None or jtype == "fixed" else (axis_el.line,
                                                                  axis_el.attrib["xyz"])
    return RobotJoint(name=name, type=jtype, parent=ends["parent"], child=ends["child"],
                      origin=origin, axis=axis, qlim=qlim,
                      mimic_line=mimic.line if mimic is not None else None, line=el.line,
                      origin_text=origin_text, axis_text=axis_text)


def read_urdf(path: str) -> Robot:
    """Parse and validate the links and joints of a URDF file."""
    loc = _Located(path)
    root = read_xml(path)
    if root.tag != "robot":
        raise loc.error(root, None, f"the root element is <{root.tag}>, not <robot>")
    for el in root.children:
        if el.tag.startswith("xacro:"):
            raise loc.error(el, el.tag, "a xacro macro file: expand it with xacro first")
    links: dict[str, int] = {}
    for el in root.find_all("link"):
        name = loc.attr(el, "name", "link name")
        if name in links:
            raise loc.error(el, f"link {name}", f"duplicate link name (first on line "
                            f"{links[name]})")
        links[name] = el.line
    if not links:
        raise loc.error(root, None, "the robot has no <link>")
    joints: dict[str, RobotJoint] = {}
    parent_joint: dict[str, RobotJoint] = {}
    for el in root.find_all("joint"):
        j = _parse_joint(loc, el, links)
        if j.name in joints:
            raise loc.error(el, f"joint {j.name}", f"duplicate joint name (first on line "
                            f"{joints[j.name].line})")
        if j.child in parent_joint:
            other = parent_joint[j.child]
            raise loc.error(el, f"joint {j.name}", f"link {j.child!r} is already the child of "
                            f"joint {other.name!r} (line {other.line}); a URDF is a tree")
        joints[j.name] = j
        parent_joint[j.child] = j
    roots = [name for name in links if name not in parent_joint]
    if not roots:
        j = next(iter(joints.values()))
        raise loc.error(j.line, f"joint {j.name}", "the joints form a loop: no link is "
                        "without a parent")
    _check_no_loop(loc, links, parent_joint)
    if len(roots) > 1:
        raise loc.error(links[roots[1]], f"link {roots[1]}",
                        f"a second root link besides {roots[0]!r} (line {links[roots[0]]}): "
                        "every link but one must be a joint's child")
    return Robot(name=root.attrib.get("name", "").strip(), path=path, links=links,
                 joints=joints, parent_joint=parent_joint, root=roots[0])


def _check_no_loop(loc: _Located, links: dict[str, int],
                   parent_joint: dict[str, "RobotJoint"]) -> None:
    """Every link must reach a root; one that does not sits on a loop. Each link is walked up
    once (links already known to reach a root end the walk), so this is linear in the links."""
    reaches_root: set[str] = set()
    for name in links:
        path: list[str] = []
        on_path: set[str] = set()
        link = name
        while link not in reaches_root and link in parent_joint:
            if link in on_path:
                j = parent_joint[link]
                cycle = path[path.index(link):] + [link]
                raise loc.error(j.line, f"joint {j.name}", "the joints form a loop: "
                                + " -> ".join(cycle))
            path.append(link)
            on_path.add(link)
            link = parent_joint[link].parent
        reaches_root.update(path)
        reaches_root.add(link)


# -- the chain between two links --------------------------------------------------------------

def default_tip(robot: Robot, base: str) -> str:
    """The one leaf below ``base``; a SpecError listing the leaves when there are several."""
    children: dict[str, list[str]] = {}
    for j in robot.joints.values():
        children.setdefault(j.parent, []).append(j.child)
    leaves, stack = [], [base]
    while stack:
        link = stack.pop()
        below = children.get(link, [])
        if not below and link != base:
            leaves.append(link)
        stack.extend(reversed(below))
    if len(leaves) != 1:
        listed = ", ".join(leaves[:8]) + (", ..." if len(leaves) > 8 else "")
        raise SpecError(f"link {base!r} has {len(leaves)} leaf links below it ({listed or 'none'})"
                        "; name the tip link", field="tip_link")
    return leaves[0]


def chain_joints(robot: Robot, base: str, tip: str) -> list[RobotJoint]:
    """The joints from ``base`` down to ``tip``, in order (SpecErrors carry no file line)."""
    for role, link in (("base_link", base), ("tip_link", tip)):
        if link not in robot.links:
            raise SpecError(f"no link named {link!r}", field=role)
    if base == tip:
        raise SpecError(f"base and tip are the same link {base!r}", field="tip_link")
    path: list[RobotJoint] = []
    link = tip
    while link != base:
        if link not in robot.parent_joint:
            raise SpecError(f"no path from {base!r} to {tip!r}: {base!r} is not an ancestor "
                            f"of {tip!r} (the chain runs from parent to child links)",
                            field="base_link")
        j = robot.parent_joint[link]
        path.append(j)
        link = j.parent
    return path[::-1]


# -- the spec object --------------------------------------------------------------------------

@dataclass(frozen=True)
class UrdfJoint:
    """One moving joint of the chain, with the fixed transforms leading to it.

    ``origins`` are the ``<origin>`` poses from the previous moving joint's child link (or the
    base link) to this joint's frame: those of folded fixed joints first, its own last.
    ``axis`` is in the joint frame, any nonzero length. Both are the recognised geometry
    (:mod:`derive.snap`); ``written_origins`` and ``written_axis`` are the file's.
    """

    name: str
    type: Literal["revolute", "prismatic"]
    urdf_type: str                       # revolute | continuous | prismatic
    origins: tuple[Pose, ...]
    axis: Vec
    qlim: tuple[sp.Expr, sp.Expr] | None
    line: int
    parent: str
    child: str
    offset: sp.Expr = sp.Integer(0)      # the URDF's zero is the joint's zero
    flip: bool = False                   # direction is carried by the axis' sign instead
    written_origins: tuple[Pose, ...] = ()   # origins and axis as the file writes them
    written_axis: Vec | None = None


@dataclass(frozen=True)
class UrdfSpec:
    """A URDF chain with the attributes of :class:`derive.spec.SerialSpec` where they apply.

    Same: ``name``, ``kind`` ("serial"), ``n``, ``q``, ``joints`` (each with ``type``
    revolute|prismatic, ``qlim``, ``line``, ``offset`` 0 and ``flip`` False),
    ``parameters`` and ``symbols`` (empty: geometry is numeric), ``parameter_values()``,
    ``path`` (the file the user named), ``source``. Different: ``convention`` is "urdf";
    joints have no DH fields (a, alpha, d, theta) but ``name``, ``origins`` and ``axis``;
    ``base`` and ``tool`` are None because the fixed transforms are in ``joints[k].origins``
    and ``tip_origins``. :class:`derive.serial.SerialModel` takes it through :meth:`chain`.
    """

    name: str
    path: str
    urdf: str
    base_link: str
    tip_link: str
    joints: tuple[UrdfJoint, ...]
    tip_origins: tuple[Pose, ...]
    parameters: dict[str, sp.Expr] = field(default_factory=dict)
    symbols: dict[str, sp.Symbol] = field(default_factory=dict, repr=False)
    written_tip_origins: tuple[Pose, ...] = ()
    tolerance: Tolerance | None = None   # None: read exactly as written
    snaps: tuple[Snap, ...] = ()

    kind = "serial"
    convention = "urdf"
    base = None
    tool = None

    @property
    def source(self) -> str:
        return f"{self.urdf} ({self.base_link} -> {self.tip_link})"

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def q(self) -> tuple[sp.Symbol, ...]:
        return joint_symbols(self.n)

    def parameter_values(self) -> dict[sp.Symbol, sp.Expr]:
        return {}

    @cached_property
    def deviation(self) -> Deviation | None:
        """How far the recognised chain's link frames are from the file's (None: no snap)."""
        if not self.snaps:
            return None
        written = [numeric_joint(j.written_origins, j.written_axis, j.type == "revolute",
                                 j.qlim) for j in self.joints]
        used = [numeric_joint(j.origins, j.axis, j.type == "revolute", j.qlim)
                for j in self.joints]
        tip = [numeric_joint(self.written_tip_origins, (1, 0, 0), True, None),
               numeric_joint(self.tip_origins, (1, 0, 0), True, None)]
        return frame_deviation(written, tip[0].origins, used, tip[1].origins)

    def snap_summary(self) -> str:
        """What recognition changed, for text output (never empty: no snap is silent)."""
        return summary(self.snaps, self.deviation, self.tolerance)

    def snap_json(self) -> dict:
        """``snapped``: every change (line, field, written, used); ``snap``: tolerances and the
        frames' deviation."""
        dev = self.deviation
        return {"snapped": [s.json() for s in self.snaps],
                "snap": {"exact_input": self.tolerance is None,
                         **({} if self.tolerance is None else
                            {"angle_tolerance_rad": self.tolerance.angle,
                             "length_tolerance_m": self.tolerance.length}),
                         "frame_deviation": None if dev is None else dev.json()}}

    def chain(self) -> tuple[list[Motion], dict]:
        """Motions base link -> tip link and the positions of frames base, 0..N, tool."""
        motions: list[Motion] = []
        frames: dict = {"base": 0, 0: 0}
        for k, (joint, qk) in enumerate(zip(self.joints, self.q)):
            for pose in joint.origins:
                motions.extend(origin_motions(pose.xyz, pose.rpy))
            kind = "rot" if joint.type == "revolute" else "trans"
            motions.extend(axis_motions(kind, joint.axis, qk, k))
            frames[k + 1] = len(motions)
        for pose in self.tip_origins:
            motions.extend(origin_motions(pose.xyz, pose.rpy))
        frames["tool"] = len(motions)
        return motions, frames


def _recognised_joint(j: RobotJoint, tol: Tolerance, snaps: list[Snap]) -> tuple[Pose, Vec]:
    """The origin and axis of ``j`` with recognised values exact; each change in ``snaps``."""
    where = f"joint {j.name}"
    xyz, rpy = list(j.origin.xyz), list(j.origin.rpy)
    if j.origin_text is not None:
        line, xyz_text, rpy_text = j.origin_text
        for values, texts, names, attribute, recognise, limit, unit in (
                (xyz, xyz_text, "xyz", "xyz", exact_length, tol.length, "m"),
                (rpy, rpy_text, ("roll", "pitch", "yaw"), "rpy", exact_angle, tol.angle, "rad")):
            for i, (value, text) in enumerate(zip(values, texts.split())):
                if not isinstance(value, sp.Float):
                    continue   # written as an integer, or already the double nearest k pi/4
                used = recognise(float(value), limit)
                if used is None:
                    continue
                values[i] = used
                snaps.append(Snap(line, f"{where} <origin> {attribute} {names[i]}", text, used,
                                  abs(float(value) - float(used)), unit))
    axis = j.axis
    if j.axis_text is not None and any(isinstance(c, sp.Float) for c in axis):
        line, text = j.axis_text
        found = exact_axis(tuple(float(c) for c in axis), tol.angle)
        if found is not None:
            exact, change = found
            axis = exact  # type: ignore[assignment]
            if any(float(a) != float(b) for a, b in zip(exact, j.axis)):
                snaps.append(Snap(line, f"{where} <axis> xyz", text, exact, change, "rad"))
    return Pose(tuple(xyz), tuple(rpy)), axis  # type: ignore[arg-type]


def build_spec(robot: Robot, base: str, tip: str, *, name: str, path: str,
               tolerance: Tolerance | None) -> UrdfSpec:
    """The chain from ``base`` to ``tip`` as a spec (SpecErrors located in the URDF), with the
    geometry recognised within ``tolerance`` (:mod:`derive.snap`; None: exactly as written)."""
    loc = _Located(robot.path)
    joints: list[UrdfJoint] = []
    pending: list[Pose] = []
    written: list[Pose] = []
    snaps: list[Snap] = []
    for j in chain_joints(robot, base, tip):
        if j.type in ("floating", "planar"):
            raise loc.error(j.line, f"joint {j.name} type", f"a {j.type} joint is not a "
                            "single-axis joint (revolute, continuous, prismatic or fixed)")
        if j.type != "fixed" and j.mimic_line is not None:
            raise loc.error(j.mimic_line, f"joint {j.name} <mimic>",
                            "mimic joints on the chain are not supported")
        origin, axis = (j.origin, j.axis) if tolerance is None else \
            _recognised_joint(j, tolerance, snaps)
        pending.append(origin)
        written.append(j.origin)
        if j.type == "fixed":
            continue
        joints.append(UrdfJoint(name=j.name, type=MOVING[j.type],  # type: ignore[arg-type]
                                urdf_type=j.type, origins=tuple(pending), axis=axis,
                                qlim=j.qlim if j.type != "continuous" else None, line=j.line,
                                parent=j.parent, child=j.child, written_origins=tuple(written),
                                written_axis=j.axis))
        pending, written = [], []
    if not joints:
        raise SpecError(f"no moving joint between {base!r} and {tip!r}", field="tip_link")
    if len(joints) > MAX_JOINTS:
        raise loc.error(joints[MAX_JOINTS].line, f"joint {joints[MAX_JOINTS].name}",
                        f"the chain from {base!r} to {tip!r} has {len(joints)} moving joints; "
                        f"derive handles chains of at most {MAX_JOINTS}")
    return UrdfSpec(name=name, path=path, urdf=robot.path, base_link=base, tip_link=tip,
                    joints=tuple(joints), tip_origins=tuple(pending),
                    written_tip_origins=tuple(written), tolerance=tolerance,
                    snaps=tuple(snaps))


def c_name(text: str) -> str:
    """A C identifier made from a robot name (used as the generated code's prefix)."""
    name = _C_NAME.sub("_", text).strip("_") or "robot"
    if not name[0].isalpha() or name in C_KEYWORDS:
        name = "r_" + name
    return name[:40]


def select_links(robot: Robot, base: str | None, tip: str | None) -> tuple[str, str]:
    """The base (default: the root link) and tip (default: the one leaf below the base)."""
    base = robot.root if base is None else base
    if base not in robot.links:
        raise SpecError(f"no link named {base!r}", field="base_link")
    return base, default_tip(robot, base) if tip is None else tip


DEFAULT_RECOGNITION = Tolerance()


def load_urdf(path: str, base_link: str | None = None, tip_link: str | None = None,
              tolerance: Tolerance | None = DEFAULT_RECOGNITION) -> UrdfSpec:
    """A .urdf file named directly, e.g. ``derive jacobian arm.urdf --base b --tip t``: the
    chain from ``base_link`` (default: the root link) to ``tip_link`` (default: the one leaf
    below the base), named after the ``<robot name>``, its geometry recognised within
    ``tolerance`` (None: exactly as written)."""
    robot = read_urdf(path)
    name = c_name(robot.name or os.path.splitext(os.path.basename(path))[0])
    try:
        base, tip = select_links(robot, base_link, tip_link)
        return build_spec(robot, base, tip, name=name, path=path, tolerance=tolerance)
    except SpecError as exc:
        if exc.file is not None:   # located in the URDF already
            raise
        option = {"base_link": "--base", "tip_link": "--tip"}.get(exc.field or "", exc.field)
        raise SpecError(exc.message, file=path, field=option) from None


URDF_FIELDS = {"name", "kind", "urdf", "base_link", "tip_link", "snap", "description"}
SNAP_FIELDS = ("angle", "length")


def _spec_tolerance(doc: Doc, fields: dict) -> Tolerance | None:
    """``snap: false`` (read exactly as written) or ``snap: {angle: rad, length: m}``."""
    if "snap" not in fields:
        return DEFAULT_RECOGNITION
    node = fields["snap"][1]
    if getattr(node, "tag", "").endswith(":bool"):
        if doc.boolean(node, "snap"):
            return DEFAULT_RECOGNITION
        return None
    given = doc.mapping(node, "snap")
    doc.check_keys(given, SNAP_FIELDS, "snap")
    values = {}
    for key in SNAP_FIELDS:
        if key in given:
            text = doc.expression_text(given[key][1], f"snap.{key}")
            try:
                values[key] = float(text)
            except ValueError:
                raise doc.error(given[key][1], f"snap.{key}", f"expected a number, got "
                                f"{text!r}") from None
    try:
        return parse_tolerance(f"{values.get('angle', DEFAULT_RECOGNITION.angle)!r},"
                               f"{values.get('length', DEFAULT_RECOGNITION.length)!r}")
    except ValueError as exc:
        raise doc.error(node, "snap", str(exc)) from None


def load_urdf_kind(doc: Doc, fields: dict, tolerance: Tolerance | None | str = SPEC_SNAP
                   ) -> UrdfSpec:
    """A spec file of ``kind: urdf``: name, urdf (path relative to the spec), base_link and
    tip_link (optional, defaults as for :func:`load_urdf`), snap (optional: ``false`` reads
    the file exactly as written, ``{angle: rad, length: m}`` sets the tolerances). A
    ``tolerance`` other than SPEC_SNAP (the command line's) overrides the spec's snap."""
    doc.check_keys(fields, URDF_FIELDS, "")
    name = load_name(doc, fields)
    if "urdf" not in fields:
        raise doc.error(doc.root, "urdf", "missing urdf (the URDF file, relative to this spec)")
    unode = fields["urdf"][1]
    rel = doc.string(unode, "urdf")
    spec_tolerance = _spec_tolerance(doc, fields)
    target = os.path.join(os.path.dirname(doc.path), rel)
    problem = file_problem(target)
    if problem is not None:
        raise doc.error(unode, "urdf", f"{rel!r}: {problem}")
    robot = read_urdf(target)
    links = {key: doc.string(fields[key][1], key) for key in ("base_link", "tip_link")
             if key in fields}
    try:
        base, tip = select_links(robot, links.get("base_link"), links.get("tip_link"))
        return build_spec(robot, base, tip, name=name, path=doc.path,
                          tolerance=spec_tolerance if tolerance == SPEC_SNAP else tolerance)
    except SpecError as exc:
        if exc.file is not None:
            raise
        key = exc.field or ""
        node = fields[key][1] if key in fields else doc.root
        raise doc.error(node, key, exc.message) from None


def recognition_lines(spec, width: int = 96) -> list[str]:
    """What recognition did to a URDF chain, wrapped for text output; nothing for other
    specs (a DH table is exact as written)."""
    if not isinstance(spec, UrdfSpec):
        return []
    return textwrap.wrap("geometry: " + spec.snap_summary(), width,
                         subsequent_indent="  ")


def recognition_json(spec) -> dict:
    """``snapped`` and ``snap`` (:meth:`UrdfSpec.snap_json`) for URDF chains, else nothing."""
    return spec.snap_json() if isinstance(spec, UrdfSpec) else {}
