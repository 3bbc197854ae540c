"""Closed-chain spec files (``kind: closed_chain``): loading, validation, frozen spec objects.

A closed chain names its actuated variables theta and passive variables phi and states m
loop-closure equations eta(theta, phi) = 0, one per passive variable. Equations are written out
or produced by geometric helpers:

* ``chains``: serial sub-chains in DH (standard or modified) from a base pose; each joint names
  the variable it carries. The chain's name is the point at its tool origin.
* ``bodies``: a rigid body whose pose (``xyz``, URDF ``rpy``) is given by expressions of the
  variables, with named points fixed in it (``<body>.<point>``; ``<body>`` is its origin).
* constraint helpers: ``{distance: [A, B], length: L}`` gives |B - A|^2 - L^2 (a leg, a rigid
  link, a side of a platform); ``{coincide: [A, B], axes: [x, y]}`` gives the chosen components
  of A - B (a chain closed back on the base or on another chain).

Every error names file, line and field (:class:`derive.errors.SpecError`, exit code 2).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Literal

import sympy as sp
import yaml

from derive.errors import SpecError
from derive.spec.serial import (MAX_JOINTS, Convention, Joint, Pose, check_identifier,
                                check_new_symbol_name, load_joint, load_name, load_parameters,
                                load_pose, number_value)
from derive.spec.yamlnodes import Doc, line_of

VarType = Literal["revolute", "prismatic"]
Role = Literal["actuated", "passive"]
Vec = tuple[sp.Expr, sp.Expr, sp.Expr]
AXIS_NAMES = ("x", "y", "z")

CLOSED_FIELDS = {"name", "kind", "description", "parameters", "actuated", "passive",
                 "constraints", "points", "output", "chains", "bodies", "home"}


@dataclass(frozen=True)
class Variable:
    """One joint variable. Revolute variables are angles (radians), prismatic ones lengths."""

    name: str
    symbol: sp.Symbol
    type: VarType
    role: Role
    qlim: tuple[sp.Expr, sp.Expr] | None
    line: int


@dataclass(frozen=True)
class SubChain:
    """A serial sub-chain from the base: DH rows, each driven by one named variable."""

    name: str
    convention: Convention
    joints: tuple[Joint, ...]
    variables: tuple[sp.Symbol, ...]       # the variable of each joint, in joint order
    base: Pose | None
    tool: Pose | None
    line: int


@dataclass(frozen=True)
class Body:
    """A rigid body: pose of its frame in the base frame, and points fixed in that frame."""

    name: str
    pose: Pose                             # expressions of the variables
    points: dict[str, Vec]                 # constant coordinates in the body frame
    line: int


@dataclass(frozen=True)
class PointDef:
    """A named point: coordinates in the base frame, or the centroid of other points."""

    name: str
    coords: Vec | None
    centroid: tuple[str, ...]
    line: int


@dataclass(frozen=True)
class Constraint:
    """One entry of ``constraints``: an equation, a distance or a coincidence of two points."""

    kind: Literal["equation", "distance", "coincide"]
    line: int
    field: str
    expr: sp.Expr | None = None
    points: tuple[str, ...] = ()
    length: sp.Expr | None = None
    axes: tuple[str, ...] = ()

    @property
    def count(self) -> int:
        """How many scalar equations this entry contributes."""
        return len(self.axes) if self.kind == "coincide" else 1

    def describe(self) -> str:
        if self.kind == "equation":
            return f"{sp.sstr(self.expr)} = 0"
        a, b = self.points
        if self.kind == "distance":
            return f"|{b} - {a}| = {sp.sstr(self.length)}"
        return f"{a} = {b} along {', '.join(self.axes)}"


@dataclass(frozen=True)
class Output:
    """The output point (rows vx, vy, vz) and the body whose angular velocity forms wx, wy, wz:
    three points on it, the name of a body or chain, or None (angular rows zero)."""

    point: str
    body: tuple[str, str, str] | str | None
    line: int
    body_line: int | None = None


@dataclass(frozen=True)
class ClosedChainSpec:
    name: str
    parameters: dict[str, sp.Expr]          # name -> default value, in file order
    actuated: tuple[Variable, ...]
    passive: tuple[Variable, ...]
    chains: dict[str, SubChain]
    bodies: dict[str, Body]
    points: dict[str, PointDef]
    constraints: tuple[Constraint, ...]
    output: Output
    path: str
    symbols: dict[str, sp.Symbol] = field(repr=False)     # parameter symbols
    description: str = ""
    home: dict[sp.Symbol, sp.Expr] | None = None   # an assembled configuration, all variables
    lines: dict[str, int] = field(default_factory=dict, repr=False)  # top-level field lines

    kind = "closed_chain"

    @property
    def n(self) -> int:
        return len(self.actuated)

    @property
    def m(self) -> int:
        return len(self.passive)

    @property
    def theta(self) -> tuple[sp.Symbol, ...]:
        return tuple(v.symbol for v in self.actuated)

    @property
    def phi(self) -> tuple[sp.Symbol, ...]:
        return tuple(v.symbol for v in self.passive)

    @property
    def variables(self) -> tuple[Variable, ...]:
        return self.actuated + self.passive

    def parameter_values(self) -> dict[sp.Symbol, sp.Expr]:
        return {self.symbols[k]: v for k, v in self.parameters.items()}

    def error(self, line: int | None, field: str, message: str) -> SpecError:
        return SpecError(message, file=self.path, line=line, field=field)


# -- variables ------------------------------------------------------------------------------
def _load_variables(doc: Doc, fields, key: Role, taken: set[str],
                    params: dict[str, sp.Symbol]) -> list[dict]:
    if key not in fields:
        raise doc.error(doc.root, key, f"missing list of {key} variables")
    node = fields[key][1]
    items = doc.sequence(node, key)
    if not items:
        raise doc.error(node, key, f"the list of {key} variables is empty")
    if len(items) + len(taken) - len(params) > MAX_JOINTS:
        raise doc.error(node, key, f"more than {MAX_JOINTS} actuated and passive variables; "
                        f"derive handles closed chains of at most {MAX_JOINTS}")
    out = []
    for i, item in enumerate(items):
        where = f"{key}[{i + 1}]"
        entry: dict = {"role": key, "line": line_of(item), "type": None, "qlim": None,
                       "qlim_node": None, "node": item, "field": where}
        if isinstance(item, yaml.MappingNode):
            sub = doc.mapping(item, where)
            doc.check_keys(sub, {"name", "type", "qlim"}, where)
            if "name" not in sub:
                raise doc.error(item, f"{where}.name", "missing variable name")
            name = check_identifier(doc, sub["name"][1], f"{where}.name", "variable name")
            if "type" in sub:
                tnode = sub["type"][1]
                vtype = doc.string(tnode, f"{where}.type")
                if vtype not in ("revolute", "prismatic"):
                    raise doc.error(tnode, f"{where}.type",
                                    f"unknown variable type {vtype!r} (revolute or prismatic)")
                entry["type"] = vtype
            if "qlim" in sub:
                entry["qlim_node"] = sub["qlim"][1]
        else:
            name = check_identifier(doc, item, where, "variable name")
        if name in params:
            raise doc.error(item, where, f"variable {name!r} has the name of a parameter")
        check_new_symbol_name(doc, item, where, name, taken)
        taken.add(name)
        entry["name"] = name
        out.append(entry)
    return out


def _qlim(doc: Doc, node: yaml.Node, where: str, env: dict[str, sp.Expr], angle: bool):
    items = doc.sequence(node, where)
    if len(items) != 2:
        raise doc.error(node, where, f"expected [lower, upper], got {len(items)} values")
    lo, hi = (number_value(doc, it, where, env, angle=angle) for it in items)
    if not (lo.is_number and hi.is_number):
        raise doc.error(node, where, "limits must be numbers")
    if not float(lo) < float(hi):
        raise doc.error(node, where, f"lower limit {lo} is not below upper {hi}")
    return (lo, hi)


# -- geometry helpers -----------------------------------------------------------------------
def _vector(doc: Doc, node: yaml.Node, where: str, env: dict[str, sp.Expr], *,
            angle: bool = False) -> Vec:
    items = doc.sequence(node, where)
    if len(items) != 3:
        raise doc.error(node, where, f"expected [x, y, z], got {len(items)} values")
    return tuple(_expression(doc, it, f"{where}[{i}]", env, angle=angle)  # type: ignore
                 for i, it in enumerate(items))


def _expression(doc: Doc, node: yaml.Node, where: str, env: dict[str, sp.Expr], *,
                angle: bool = False) -> sp.Expr:
    """A real expression of parameters and variables."""
    return number_value(doc, node, where, env, angle=angle)


def _relocated(exc: SpecError, prefix: str) -> SpecError:
    return SpecError(exc.message, file=exc.file, line=exc.line,
                     field=f"{prefix}.{exc.field}" if exc.field else prefix)


def _load_chains(doc: Doc, node: yaml.Node, params: dict[str, sp.Expr],
                 variables: dict[str, dict]) -> dict[str, SubChain]:
    chains: dict[str, SubChain] = {}
    used: dict[str, str] = {}
    for cname, (knode, cnode) in doc.mapping(node, "chains").items():
        where = f"chains.{cname}"
        check_identifier(doc, knode, where, "chain name")
        fields = doc.mapping(cnode, where)
        doc.check_keys(fields, {"convention", "base", "tool", "joints"}, where)
        if "convention" not in fields:
            raise doc.error(knode, f"{where}.convention",
                            "missing convention (standard or modified); there is no default")
        vnode = fields["convention"][1]
        convention = doc.string(vnode, f"{where}.convention")
        if convention not in ("standard", "modified"):
            raise doc.error(vnode, f"{where}.convention",
                            f"unknown convention {convention!r} (standard or modified)")
        if "joints" not in fields:
            raise doc.error(knode, f"{where}.joints", "missing joint list")
        jnode = fields["joints"][1]
        items = doc.sequence(jnode, f"{where}.joints")
        if not items:
            raise doc.error(jnode, f"{where}.joints", "the joint list is empty")
        joints: list[Joint] = []
        symbols: list[sp.Symbol] = []
        for i, item in enumerate(items):
            jwhere = f"{where}.joints[{i + 1}]"
            jfields = doc.mapping(item, jwhere)
            if "var" not in jfields:
                raise doc.error(item, f"{jwhere}.var", "missing var (the actuated or passive "
                                "variable this joint carries)")
            var_node = jfields["var"][1]
            var = doc.string(var_node, f"{jwhere}.var")
            if var not in variables:
                known = ", ".join(variables)
                raise doc.error(var_node, f"{jwhere}.var",
                                f"unknown variable {var!r} (declared: {known})")
            if var in used:
                raise doc.error(var_node, f"{jwhere}.var",
                                f"variable {var!r} already drives a joint of {used[var]}")
            used[var] = where
            plain = yaml.MappingNode(tag=item.tag,
                                     value=[(k, v) for k, v in item.value if k.value != "var"],
                                     start_mark=item.start_mark, end_mark=item.end_mark)
            try:
                joint = load_joint(doc, plain, i, dict(params), convention)  # type: ignore
            except SpecError as exc:
                raise _relocated(exc, where) from None
            entry = variables[var]
            if entry["type"] is not None and entry["type"] != joint.type:
                raise doc.error(item, f"{jwhere}.type", f"variable {var!r} is declared "
                                f"{entry['type']} but drives a {joint.type} joint")
            entry["type"] = joint.type
            if joint.qlim is not None:
                if entry["qlim"] is not None or entry["qlim_node"] is not None:
                    raise doc.error(item, f"{jwhere}.qlim",
                                    f"limits of {var!r} are given twice")
                entry["qlim"] = joint.qlim
            joints.append(joint)
            symbols.append(sp.Symbol(var, real=True))
        base = _pose(doc, fields, "base", where, params)
        tool = _pose(doc, fields, "tool", where, params)
        chains[cname] = SubChain(name=cname, convention=convention,  # type: ignore[arg-type]
                                 joints=tuple(joints), variables=tuple(symbols), base=base,
                                 tool=tool, line=line_of(knode))
    return chains


def _pose(doc: Doc, fields, key: str, where: str, env: dict[str, sp.Expr]) -> Pose | None:
    if key not in fields:
        return None
    try:
        return load_pose(doc, fields[key][1], key, dict(env))
    except SpecError as exc:
        raise _relocated(exc, where) from None


def _load_bodies(doc: Doc, node: yaml.Node, params: dict[str, sp.Expr],
                 env: dict[str, sp.Expr]) -> dict[str, Body]:
    bodies: dict[str, Body] = {}
    for bname, (knode, bnode) in doc.mapping(node, "bodies").items():
        where = f"bodies.{bname}"
        check_identifier(doc, knode, where, "body name")
        fields = doc.mapping(bnode, where)
        doc.check_keys(fields, {"xyz", "rpy", "points"}, where)
        if "xyz" not in fields:
            raise doc.error(knode, f"{where}.xyz", "missing xyz (the body origin in the base "
                            "frame, as expressions of the variables)")
        xyz = _vector(doc, fields["xyz"][1], f"{where}.xyz", env)
        zero = sp.Integer(0)
        rpy = (_vector(doc, fields["rpy"][1], f"{where}.rpy", env, angle=True)
               if "rpy" in fields else (zero, zero, zero))
        points: dict[str, Vec] = {}
        if "points" in fields:
            for pname, (pk, pnode) in doc.mapping(fields["points"][1],
                                                  f"{where}.points").items():
                check_identifier(doc, pk, f"{where}.points.{pname}", "point name")
                points[pname] = _vector(doc, pnode, f"{where}.points.{pname}", dict(params))
        bodies[bname] = Body(name=bname, pose=Pose(xyz=xyz, rpy=rpy), points=points,
                             line=line_of(knode))
    return bodies


def _point_ref(doc: Doc, node: yaml.Node, where: str, known: set[str]) -> str:
    name = doc.string(node, where)
    if name not in known:
        listed = ", ".join(sorted(known)) or "none"
        raise doc.error(node, where, f"unknown point {name!r} (points: {listed})")
    return name


def _load_points(doc: Doc, node: yaml.Node, env: dict[str, sp.Expr],
                 known: set[str]) -> dict[str, PointDef]:
    points: dict[str, PointDef] = {}
    for pname, (knode, pnode) in doc.mapping(node, "points").items():
        where = f"points.{pname}"
        check_identifier(doc, knode, where, "point name")
        if pname in known:
            raise doc.error(knode, where, f"point {pname!r} is already the name of a chain "
                            "or body")
        if isinstance(pnode, yaml.MappingNode):
            sub = doc.mapping(pnode, where)
            doc.check_keys(sub, {"centroid"}, where)
            if "centroid" not in sub:
                raise doc.error(pnode, where, "expected [x, y, z] or {centroid: [points]}")
            cnode = sub["centroid"][1]
            items = doc.sequence(cnode, f"{where}.centroid")
            if len(items) < 2:
                raise doc.error(cnode, f"{where}.centroid", "a centroid needs two or more "
                                "points")
            names = tuple(_point_ref(doc, it, f"{where}.centroid[{i + 1}]", known)
                          for i, it in enumerate(items))
            points[pname] = PointDef(pname, None, names, line_of(knode))
        else:
            points[pname] = PointDef(pname, _vector(doc, pnode, where, env), (),
                                     line_of(knode))
        known.add(pname)
    return points


def _load_constraints(doc: Doc, node: yaml.Node, env: dict[str, sp.Expr],
                      variables: set[sp.Symbol], known: set[str]) -> tuple[Constraint, ...]:
    items = doc.sequence(node, "constraints")
    if not items:
        raise doc.error(node, "constraints", "the list of constraints is empty")
    out: list[Constraint] = []
    for i, item in enumerate(items):
        where = f"constraints[{i + 1}]"
        line = line_of(item)
        if isinstance(item, yaml.MappingNode):
            sub = doc.mapping(item, where)
            helper = [k for k in ("distance", "coincide") if k in sub]
            if len(helper) != 1:
                raise doc.error(item, where, "expected an equation, {distance: [A, B], "
                                "length: L} or {coincide: [A, B], axes: [x, y, z]}")
            kind = helper[0]
            allowed = {"distance", "length"} if kind == "distance" else {"coincide", "axes"}
            doc.check_keys(sub, allowed, where)
            pnode = sub[kind][1]
            refs = doc.sequence(pnode, f"{where}.{kind}")
            if len(refs) != 2:
                raise doc.error(pnode, f"{where}.{kind}", f"expected two points, got "
                                f"{len(refs)}")
            names = tuple(_point_ref(doc, r, f"{where}.{kind}[{k + 1}]", known)
                          for k, r in enumerate(refs))
            if names[0] == names[1]:
                raise doc.error(pnode, f"{where}.{kind}", "the two points are the same")
            if kind == "distance":
                if "length" not in sub:
                    raise doc.error(item, f"{where}.length", "missing length")
                length = _expression(doc, sub["length"][1], f"{where}.length", env)
                if length.is_number and float(length) <= 0:
                    raise doc.error(sub["length"][1], f"{where}.length",
                                    "a length must be positive")
                out.append(Constraint("distance", line, where, points=names, length=length))
            else:
                axes = AXIS_NAMES
                if "axes" in sub:
                    anode = sub["axes"][1]
                    alist = [doc.string(a, f"{where}.axes") for a in doc.sequence(
                        anode, f"{where}.axes")]
                    bad = [a for a in alist if a not in AXIS_NAMES]
                    if bad or not alist or len(set(alist)) != len(alist):
                        raise doc.error(anode, f"{where}.axes", "expected distinct axes among "
                                        "x, y, z")
                    axes = tuple(sorted(alist, key=AXIS_NAMES.index))
                out.append(Constraint("coincide", line, where, points=names, axes=axes))
            continue
        expr = _expression(doc, item, where, env)
        if not expr.free_symbols & variables:
            raise doc.error(item, where, "this equation does not depend on any actuated or "
                            "passive variable")
        out.append(Constraint("equation", line, where, expr=expr))
    return tuple(out)


def _load_output(doc: Doc, node: yaml.Node, known: set[str], chains: dict, bodies: dict
                 ) -> Output:
    fields = doc.mapping(node, "output")
    doc.check_keys(fields, {"point", "body"}, "output")
    if "point" not in fields:
        raise doc.error(node, "output.point", "missing output point (its velocity forms rows "
                        "vx, vy, vz)")
    point = _point_ref(doc, fields["point"][1], "output.point", known)
    body: tuple[str, str, str] | str | None = None
    if "body" in fields:
        bnode = fields["body"][1]
        if isinstance(bnode, yaml.SequenceNode):
            items = doc.sequence(bnode, "output.body")
            if len(items) != 3:
                raise doc.error(bnode, "output.body", f"expected three points fixed on the "
                                f"output body, got {len(items)}")
            names = tuple(_point_ref(doc, it, f"output.body[{i + 1}]", known)
                          for i, it in enumerate(items))
            if len(set(names)) != 3:
                raise doc.error(bnode, "output.body", "the three points must be distinct")
            body = names  # type: ignore[assignment]
        else:
            name = doc.string(bnode, "output.body")
            if name not in chains and name not in bodies:
                raise doc.error(bnode, "output.body", f"{name!r} is neither a chain nor a "
                                "body; give a chain or body name or three points [p1, p2, p3]")
            body = name
    return Output(point=point, body=body, line=line_of(node),
                  body_line=line_of(fields["body"][0]) if "body" in fields else None)


def _variable_uses(constraints, points, bodies) -> tuple[set[sp.Symbol], set[sp.Symbol]]:
    """(symbols turned by a sine, cosine or a body's rpy; symbols appearing elsewhere)."""
    angles: set[sp.Symbol] = set()
    plain: list[sp.Expr] = []
    for c in constraints:
        plain += [e for e in (c.expr, c.length) if e is not None]
    for pt in points.values():
        plain += list(pt.coords or ())
    for body in bodies.values():
        plain += list(body.pose.xyz)
        for e in body.pose.rpy:
            angles |= sp.sympify(e).free_symbols
    lengths: set[sp.Symbol] = set()
    for e in plain:
        e = sp.sympify(e)
        for f in e.atoms(sp.sin, sp.cos, sp.tan):
            angles |= f.args[0].free_symbols
        lengths |= e.free_symbols
    return angles, lengths


def load_closed_chain(doc: Doc, fields: dict[str, tuple[yaml.Node, yaml.Node]]
                      ) -> ClosedChainSpec:
    doc.check_keys(fields, CLOSED_FIELDS, "")
    name = load_name(doc, fields)
    description = ""
    if "description" in fields:
        description = doc.string(fields["description"][1], "description")
    values, psyms = load_parameters(doc, fields.get("parameters", (None, None))[1])
    params: dict[str, sp.Expr] = dict(psyms)
    taken: set[str] = set(values)
    entries = (_load_variables(doc, fields, "actuated", taken, psyms) +
               _load_variables(doc, fields, "passive", taken, psyms))
    by_name = {e["name"]: e for e in entries}
    env: dict[str, sp.Expr] = dict(params)
    env.update({e["name"]: sp.Symbol(e["name"], real=True) for e in entries})

    chains = (_load_chains(doc, fields["chains"][1], params, by_name)
              if "chains" in fields else {})
    bodies = (_load_bodies(doc, fields["bodies"][1], params, env)
              if "bodies" in fields else {})
    known: set[str] = set()
    for cname, chain in chains.items():
        known.add(cname)
    for bname, body in bodies.items():
        if bname in known:
            raise doc.error(fields["bodies"][1], f"bodies.{bname}",
                            f"{bname!r} is already the name of a chain")
        known.add(bname)
        known.update(f"{bname}.{p}" for p in body.points)
    points = (_load_points(doc, fields["points"][1], env, known)
              if "points" in fields else {})

    variables: list[Variable] = []
    for e in entries:
        qlim = e["qlim"]
        if e["qlim_node"] is not None:
            qlim = _qlim(doc, e["qlim_node"], f"{e['field']}.qlim", dict(params),
                         angle=(e["type"] or "revolute") == "revolute")
        variables.append(Variable(name=e["name"], symbol=sp.Symbol(e["name"], real=True),
                                  type=e["type"] or "revolute", role=e["role"], qlim=qlim,
                                  line=e["line"]))
    actuated = tuple(v for v in variables if v.role == "actuated")
    passive = tuple(v for v in variables if v.role == "passive")

    if "constraints" not in fields:
        raise doc.error(doc.root, "constraints", "missing constraints (the loop-closure "
                        "equations eta(theta, phi) = 0)")
    cnode = fields["constraints"][1]
    constraints = _load_constraints(doc, cnode, env, {v.symbol for v in variables}, known)
    untyped = {e["name"] for e in entries if e["type"] is None}
    if untyped:
        # a bare name that drives no joint: an angle if it turns something (inside sin or
        # cos, or a body's rpy), a length if it only appears outside them (a slider)
        angles, lengths = _variable_uses(constraints, points, bodies)
        variables = [dataclasses.replace(v, type="prismatic")
                     if v.name in untyped and v.symbol in lengths and v.symbol not in angles
                     else v for v in variables]
        actuated = tuple(v for v in variables if v.role == "actuated")
        passive = tuple(v for v in variables if v.role == "passive")
    count = sum(c.count for c in constraints)
    if count != len(passive):
        raise doc.error(cnode, "constraints", f"{count} equations for {len(passive)} passive "
                        "variables; K* = d eta/d phi must be square (one equation per passive "
                        "variable)")
    if "output" not in fields:
        raise doc.error(doc.root, "output", "missing output (output.point names the point "
                        "whose velocity is computed)")
    output = _load_output(doc, fields["output"][1], known, chains, bodies)
    home = (_load_home(doc, fields["home"][1], variables, values) if "home" in fields
            else None)
    lines = {k: line_of(kn) for k, (kn, _) in fields.items()}
    return ClosedChainSpec(name=name, parameters=values, actuated=actuated, passive=passive,
                           chains=chains, bodies=bodies, points=points,
                           constraints=constraints, output=output, path=doc.path,
                           symbols=psyms, description=description, home=home, lines=lines)


def _load_home(doc: Doc, node: yaml.Node, variables: list[Variable],
               params: dict[str, sp.Expr]) -> dict[sp.Symbol, sp.Expr]:
    """``home``: one assembled configuration (every variable), which picks the assembly mode
    that checks and emitted self-tests start Newton from."""
    fields = doc.mapping(node, "home")
    names = {v.name: v for v in variables}
    doc.check_keys(fields, set(names), "home")
    missing = [v for v in names if v not in fields]
    if missing:
        raise doc.error(node, "home", f"missing values for {', '.join(missing)} (home gives "
                        "every variable)")
    out: dict[sp.Symbol, sp.Expr] = {}
    for key, (_, vnode) in fields.items():
        value = number_value(doc, vnode, f"home.{key}", dict(params),
                             angle=names[key].type == "revolute")
        if not value.is_number:
            raise doc.error(vnode, f"home.{key}", "home values must be numbers")
        out[names[key].symbol] = value
    return out
