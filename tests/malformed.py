"""The malformed-input corpus: specs derive must refuse with one located line (exit 2).

Half of it is mutations of the valid robots in robots/: every field of every spec gets bad
values of the wrong type or out of range, and every key of a fixed-schema mapping is renamed.
The mutation is textual (the YAML node's span is replaced), so the line of the mutated field
is known and the error must name it. The other half is written by hand: syntax, encodings,
aliases, nesting, sizes, files that are not files, URDF tricks and closed chains that do not
close. Everything is generated deterministically from the repository's robots.
"""
from __future__ import annotations

import pathlib
from dataclasses import dataclass, field

import yaml

ROOT = pathlib.Path(__file__).resolve().parent.parent
ROBOTS = ROOT / "robots"


@dataclass(frozen=True)
class Case:
    """One malformed input. ``files`` are written into an empty directory; ``entry`` is the
    file given to derive (None: a missing file; a name ending in / : a directory). The error
    must name ``line`` (None: no line is required) and a field starting with ``field``
    (None: no field is required)."""

    id: str
    files: dict[str, bytes]
    entry: str
    line: int | None
    field: str | None
    kind: str = "serial"           # serial | closed_chain | urdf (which commands to run)
    slow: bool = False
    extra: tuple[str, ...] = ()    # extra arguments after the spec
    # the commands that must refuse it; None: generate and the kind's own command
    commands: tuple[str, ...] | None = None
    needs: str = ""                # words the message must contain
    aux: dict[str, str] = field(default_factory=dict)


# -- mutations of the robots ---------------------------------------------------------------

# values for a field holding a number or an expression: each is wrong wherever one is expected
BAD_EXPRESSIONS = [
    "9^9^9^9", "10^400", "1/0", "sqrt(-1)", ".nan", "-.inf", "1e999", "'１.５'", "'١.٥'",
    "[1, 2]", "{k: 1}", "true", "null", "\"__import__('os')\"", "1:2", "'((((1'", "2^(1/13)",
    "1e-400", "9" * 120, "undefined_name", "'2 3'", "(2^0.5)^999", "'sin(1, 2)'",
]
# values for a field holding a name (a string): wrong types, and names no field accepts
BAD_NAMES = ["[x]", "{k: v}", "7", "'a/../b'", "null", "''"]
# keys whose values (or list items) are names, not expressions
NAME_KEYS = {"name", "kind", "convention", "type", "urdf", "base_link", "tip_link", "var",
             "point", "body", "description", "distance", "coincide", "centroid", "axes",
             "actuated", "passive", "tasks"}
# mappings whose keys are names the spec chooses (renaming one is not an error by itself)
FREE_KEYS = {"parameters", "bodies", "chains", "points", "tasks"}
# strings that are fine as a description, so not mutations of one
DESCRIPTION_OK = {"'a/../b'", "''"}


def _leaves(node: yaml.Node, path: tuple[str, ...]):
    """(path, scalar node) for every scalar value, and (path, key node) for every key."""
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            yield path + (k.value,), k, True
            yield from _leaves(v, path + (k.value,))
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            yield from _leaves(v, path + (f"[{i + 1}]",))
    else:
        yield path, node, False


def _is_name_field(path: tuple[str, ...]) -> bool:
    keys = [p for p in path if not p.startswith("[")]
    if path[0] == "tasks":
        return True
    if keys[-1] in NAME_KEYS:
        return True
    # actuated/passive entries given as mappings: name/type are names, qlim expressions
    return len(keys) >= 2 and keys[0] in ("actuated", "passive") and keys[-1] != "qlim"


def _kind(text: str) -> str:
    data = yaml.safe_load(text)
    return {"closed_chain": "closed_chain", "urdf": "urdf"}.get(data.get("kind"), "serial")


def robot_mutations() -> list[Case]:
    cases: list[Case] = []
    for spec in sorted(ROBOTS.glob("*.yaml")):
        text = spec.read_text(encoding="utf-8")
        kind = _kind(text)
        aux = {p.name: p.read_text(encoding="utf-8") for p in ROBOTS.glob("*.urdf")}
        root = yaml.compose(text)
        counter = 0
        for path, node, is_key in _leaves(root, ()):
            start, end = node.start_mark.index, node.end_mark.index
            line = node.start_mark.line + 1
            top = path[0]
            if is_key:
                parent = [p for p in path[:-1] if not p.startswith("[")]
                if parent and parent[-1] in FREE_KEYS:
                    continue
                values = ["bogus_field"]
            elif _is_name_field(path):
                values = [v for v in BAD_NAMES
                          if not (path[-1] == "description" and v in DESCRIPTION_OK)]
            else:
                values = BAD_EXPRESSIONS
            # one bad value per field, cycling through the list so every value is used
            value = values[counter % len(values)]
            mutated = text[:start] + value + text[end:]
            label = ".".join(path).replace(".[", "[")
            field = "bogus_field" if is_key and len(path) == 1 else top
            # the default suite runs every 6th; the rest are slow
            cases.append(Case(f"{spec.stem}:{label}={value[:12]}",
                              {spec.name: mutated.encode("utf-8")}, spec.name, line, field,
                              kind=kind, aux=aux if kind == "urdf" else {},
                              slow=len(cases) % 6 != 0))
            counter += 1
    return cases


def urdf_mutations() -> list[Case]:
    """Every number attribute of robots/ur5.urdf replaced by bad numbers, every link
    reference by a missing link, every joint type by an unknown one."""
    src = (ROBOTS / "ur5.urdf").read_text(encoding="utf-8")
    lines = src.split("\n")
    bad_numbers = ["1e999", "nan", "١.٥", "1" * 5000, "0x10", "1,5", "inf", "--1"]
    cases: list[Case] = []
    counter = 0
    for i, line in enumerate(lines):
        for attr in ("xyz", "rpy", "lower", "upper"):
            key = f'{attr}="'
            if key not in line:
                continue
            a = line.index(key) + len(key)
            b = line.index('"', a)
            parts = line[a:b].split()
            value = bad_numbers[counter % len(bad_numbers)]
            counter += 1
            parts[counter % len(parts)] = value
            new = line[:a] + " ".join(parts) + line[b:]
            text = "\n".join(lines[:i] + [new] + lines[i + 1:])
            cases.append(Case(f"ur5.urdf:{i + 1}:{attr}={value[:8]}",
                              {"ur5.urdf": text.encode()}, "ur5.urdf", i + 1, "joint",
                              kind="urdf"))
        for attr, bad in (("link=\"", "no_such_link"), ("type=\"", "ball")):
            if attr in line and "<joint" in line or (attr == "link=\"" and attr in line):
                a = line.index(attr) + len(attr)
                b = line.index('"', a)
                new = line[:a] + bad + line[b:]
                text = "\n".join(lines[:i] + [new] + lines[i + 1:])
                if "<link " in line:
                    continue  # renaming a link breaks the joints that name it, elsewhere
                cases.append(Case(f"ur5.urdf:{i + 1}:{attr[:-2]}={bad}",
                                  {"ur5.urdf": text.encode()}, "ur5.urdf", i + 1, "joint",
                                  kind="urdf"))
    return cases


# -- written by hand -------------------------------------------------------------------------

SERIAL = """\
name: arm
convention: standard
parameters: {a1: 1.0, a2: 0.5}
joints:
  - {type: revolute, a: a1, alpha: 0, d: 0}
  - {type: revolute, a: a2, alpha: 0, d: 0}
"""

FOUR_BAR = (ROBOTS / "four_bar.yaml").read_text(encoding="utf-8")


def _serial(old: str, new: str) -> bytes:
    assert old in SERIAL
    return SERIAL.replace(old, new, 1).encode("utf-8")


def _one(cid: str, data: bytes, line: int | None, field: str | None, *, name: str = "s.yaml",
         kind: str = "serial", slow: bool = False, needs: str = "") -> Case:
    return Case(cid, {name: data}, name, line, field, kind=kind, slow=slow, needs=needs)


def _joints(n: int) -> bytes:
    rows = "".join("  - {type: revolute, a: 1, alpha: 0, d: 0}\n" for _ in range(n))
    return f"name: arm\nconvention: standard\njoints:\n{rows}".encode()


def _laughs(levels: int) -> str:
    out = "  l0: &l0 [x, x, x, x, x, x, x, x, x]\n"
    for i in range(1, levels):
        out += f"  l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]\n"
    return out


def _urdf(body: str, head: str = '<?xml version="1.0"?>\n') -> bytes:
    return (head + '<robot name="r">\n' + body + "</robot>\n").encode("utf-8")


LINKS = '  <link name="a"/>\n  <link name="b"/>\n'
JOINT = ('  <joint name="j" type="revolute">\n    <parent link="a"/>\n    <child link="b"/>\n'
         '    <axis xyz="0 0 1"/>\n    <limit lower="-1" upper="1"/>\n  </joint>\n')


def handwritten() -> list[Case]:
    c: list[Case] = []
    # syntax errors
    c.append(_one("yaml-unclosed-flow", _serial("d: 0}\n  - {type", "d: 0\n  - {type"), None,
                  None))
    c.append(_one("yaml-tab-indent", _serial("joints:\n  -", "joints:\n\t-"), 5, None))
    c.append(_one("yaml-bad-indent", _serial("parameters:", " parameters:"), None, None))
    c.append(_one("yaml-two-documents", SERIAL.encode() + b"---\nname: b\n", None, None))
    c.append(_one("yaml-unknown-tag", _serial("a: a1", "a: !!python/object:os.system a1"), 5,
                  None))
    c.append(_one("yaml-custom-tag", _serial("a: a1", "a: !mytag a1"), 5, None))
    c.append(_one("yaml-undefined-alias", _serial("a: a1", "a: *nowhere"), 5, None))
    c.append(_one("yaml-scalar-root", b"just a string\n", 1, None))
    c.append(_one("yaml-list-root", b"- 1\n- 2\n", 1, None))
    c.append(_one("yaml-mapping-key", _serial("name: arm", "? [a, b]\n: arm"), 1, None))
    # duplicate keys, aliases, nesting
    c.append(_one("dup-top-key", _serial("name: arm\n", "name: arm\nname: arm2\n"), 2, "name"))
    c.append(_one("dup-joint-key", _serial("alpha: 0, d: 0}", "alpha: 0, alpha: 1, d: 0}"), 5,
                  "joints[1].alpha"))
    c.append(_one("dup-parameter", _serial("{a1: 1.0, a2: 0.5}", "{a1: 1.0, a1: 0.5}"), 3,
                  "parameters.a1"))
    c.append(_one("alias-bomb", (SERIAL + "description: *l8\nlaughs:\n" + _laughs(9))
                  .encode(), None, None))
    c.append(_one("alias-bomb-in-field", ("laughs:\n" + _laughs(9) + SERIAL.replace(
        "joints:", "tool: *l8\njoints:")).encode(), None, None))
    c.append(_one("alias-cycle", _serial("joints:\n", "tool: &t {xyz: *t}\njoints:\n"), 4,
                  None))
    c.append(_one("alias-500-joints", ("name: arm\nconvention: standard\njoints: [&j {type: "
                  "revolute, a: 1, alpha: 0, d: 0}, " + ", ".join(["*j"] * 500) + "]\n")
                  .encode(), 3, "joints"))
    for depth in (60, 1000, 5000):
        c.append(_one(f"nest-flow-{depth}", _serial("d: 0}\n  - {type: revolute, a: a2",
                      "d: " + "[" * depth + "]" * depth + "}\n  - {type: revolute, a: a2"), 5,
                      None))
    deep = "".join(" " * i + f"k{i}:\n" for i in range(1, 600)) + " " * 600 + "v\n"
    c.append(_one("nest-block-600", ("name: arm\nconvention: standard\njoints:\n" + deep)
                  .encode(), None, None))
    # sizes: megabyte lines and files
    c.append(_one("megabyte-expression", _serial("a: a1", "a: " + "1+" * 450_000 + "1"), 5,
                  "joints[1].a"))
    c.append(_one("megabyte-comment", SERIAL.encode() + b"# " + b"x" * 1_100_000 + b"\n",
                  None, None))
    c.append(_one("long-name", _serial("name: arm", "name: " + "a" * 100_000), 1, "name"))
    # encodings
    c.append(_one("invalid-utf8", _serial("arm", "a\xffm").replace(b"\xc3\xbf", b"\xff"), 1,
                  None))
    c.append(_one("utf16", SERIAL.encode("utf-16"), None, None))
    c.append(_one("bom-then-error", b"\xef\xbb\xbf" + _serial("standard", "craig"), 2,
                  "convention"))
    c.append(_one("nul-byte", _serial("a: a1", "a: a\x001"), None, None))
    c.append(_one("control-chars-in-name", _serial("name: arm", 'name: "a\\x1b[31m"'), 1,
                  "name"))
    # empty, missing, directories, devices
    c.append(_one("empty", b"", None, None))
    c.append(_one("only-comments", b"# nothing\n", None, None))
    c.append(_one("only-whitespace", b"   \n\n  \n", None, None))
    c.append(_one("null-document", b"~\n", 1, None))
    c.append(Case("missing-file", {}, "absent.yaml", None, None))
    c.append(Case("directory", {"d/x": b""}, "d", None, None))
    c.append(Case("newline-in-name", {"a\nb.yaml": _serial("standard", "craig")}, "a\nb.yaml",
                  2, "convention"))
    c.append(Case("urdf-directory", {"s.yaml": b"name: x\nkind: urdf\nurdf: sub\n",
                                     "sub/x": b""}, "s.yaml", 3, "urdf", kind="urdf"))
    c.append(_one("urdf-dev-zero", b"name: x\nkind: urdf\nurdf: /dev/zero\n", 3, "urdf",
                  kind="urdf"))
    c.append(_one("urdf-missing", b"name: x\nkind: urdf\nurdf: nothing.urdf\n", 3, "urdf",
                  kind="urdf"))
    c.append(_one("urdf-as-yaml", b"name: x\nkind: urdf\nurdf: s.yaml\n", None, None,
                  kind="urdf"))
    # numbers: towers, huge, division by zero, roots of negatives, NaN and inf
    for i, text in enumerate(["9^9^9^9", "10^10^10", "2^2^2^2^2^2", "(10^50)^(10^50)",
                              "2**2**2**2**2", "1.0001^100000000", "(-8)^(1/3)", "a1^a2",
                              "2^(1/1000)", "10^101", "0.1^101", "sqrt(2)^999"]):
        c.append(_one(f"power-{i}", _serial("a: a1", f"a: '{text}'"), 5, "joints[1].a"))
    for i, text in enumerate(["9" * 101, "9" * 5000, "1" + "0" * 4400, "1e-101", "1e-400",
                              "1e309", "123456789012345678901234567890e90"]):
        c.append(_one(f"huge-{i}", _serial("a1: 1.0", f"a1: {text}"), 3, "parameters.a1"))
    for i, text in enumerate(["1/0", "1/(a1-a1)", "0^-1", "a1/(2-2)", "1/0.0", "(1-1)^-2"]):
        c.append(_one(f"div-zero-{i}", _serial("a: a2", f"a: '{text}'"), 6, "joints[2].a"))
    for i, text in enumerate(["sqrt(-1)", "sqrt(-a1)", "sqrt(1-4)", "(-1)^0.5", "sqrt(-0.5)"]):
        c.append(_one(f"sqrt-neg-{i}", _serial("a1: 1.0", f"a1: '{text}'"), 3,
                      "parameters.a1"))
    for i, text in enumerate([".nan", ".NaN", ".NAN", "nan", "NaN", ".inf", "-.inf", "+.Inf",
                              ".INF", "inf", "-inf", "Infinity", "oo", "zoo", "1e309", "-1e999",
                              "'nan'", "float('nan')", "NaN*0", "inf-inf"]):
        c.append(_one(f"nan-inf-{i}", _serial("alpha: 0, d: 0}\n  - {type: revolute, a: a2",
                      f"alpha: {text}, d: 0}}\n  - {{type: revolute, a: a2"), 5,
                      "joints[1].alpha"))
    # many joints
    for n in (25, 200, 2000):
        c.append(_one(f"joints-{n}", _joints(n), 4, "joints"))
    # names: C keywords, slashes, dots
    for i, text in enumerate(["int", "while", "_Bool", "a/b", "../evil", "..", "a.b", "con.h",
                              "x y", "1arm", "arm;", "\"*/ extern\"", "'\"\"\"'", "a\\\\b"]):
        c.append(_one(f"name-{i}", _serial("name: arm", f"name: {text}"), 1, "name"))
    c.append(_one("param-c-keyword", _serial("{a1: 1.0, a2: 0.5}", "{a1: 1.0, a2: 0.5, "
                  "double: 1}"), 3, "parameters.double"))
    c.append(_one("param-slash", _serial("{a1: 1.0, a2: 0.5}", "{a1: 1.0, a2: 0.5, a/b: 1}"),
                  3, "parameters.a/b"))
    c.append(_one("param-joint-var", _serial("{a1: 1.0, a2: 0.5}", "{a1: 1.0, a2: 0.5, "
                  "q1: 1}"), 3, "parameters.q1"))
    c.append(_one("param-pi", _serial("{a1: 1.0, a2: 0.5}", "{a1: 1.0, a2: 0.5, pi: 3}"), 3,
                  "parameters.pi"))
    # reversed and degenerate limits
    for i, text in enumerate(["[1, -1]", "[0, 0]", "[90deg, -90deg]", "[pi, -pi]", "[1]",
                              "[1, 2, 3]", "[a1, 2]", "[-1, 1e999]"]):
        c.append(_one(f"qlim-{i}", _serial("alpha: 0, d: 0}\n  - {type: revolute, a: a2",
                      f"alpha: 0, d: 0, qlim: {text}}}\n  - {{type: revolute, a: a2"), 5,
                      "joints[1].qlim"))
    # wrong kinds and structure
    c.append(_one("unknown-kind", _serial("name: arm\n", "name: arm\nkind: parallel\n"), 2,
                  "kind"))
    c.append(_one("prismatic-with-d", _serial("type: revolute, a: a1, alpha: 0, d: 0",
                  "type: prismatic, a: a1, alpha: 0, d: 0"), 5, "joints[1].d"))
    c.append(_one("joint-scalar", _serial("  - {type: revolute, a: a1, alpha: 0, d: 0}",
                  "  - revolute"), 5, "joints[1]"))
    c.append(_one("tool-two-values", _serial("joints:", "tool: {xyz: [0, 0]}\njoints:"), 4,
                  "tool.xyz"))
    c.append(_one("base-unknown-key", _serial("joints:", "base: {xyz: [0, 0, 0], quat: 1}\n"
                  "joints:"), 4, "base.quat"))
    c.extend(_closed_cases())
    c.extend(_urdf_cases())
    return c


def _closed_cases() -> list[Case]:
    c: list[Case] = []

    def fb(old: str, new: str) -> bytes:
        assert old in FOUR_BAR, old
        return FOUR_BAR.replace(old, new, 1).encode("utf-8")

    def closed(cid, data, line, field, slow=False, extra=(), needs="", commands=None):
        return Case(cid, {"c.yaml": data}, "c.yaml", line, field, kind="closed_chain",
                    slow=slow, extra=extra, needs=needs, commands=commands)

    # `closed` and `singularities` derive symbolically and need no assembled configuration;
    # generate (its self-test references) does, and `closed --at` solves from home
    assembly = ("generate",)

    c.append(closed("closed-too-few-equations", fb(
        "  - l1*sin(theta1) + l2*sin(theta1 + phi2) - l3*sin(phi1)\n", ""), 10,
        "constraints"))
    c.append(closed("closed-constant-equation", fb("- l1*sin(theta1) + l2*sin(theta1 + phi2) "
                    "- l3*sin(phi1)", "- l1 - l2"), 11, "constraints[2]"))
    c.append(closed("closed-unknown-point", fb("point: tip", "point: nowhere"), 15,
                    "output.point"))
    c.append(closed("closed-variable-is-parameter", fb("passive: [phi1, phi2]",
                    "passive: [phi1, l2]"), 8, "passive[2]"))
    c.append(closed("closed-duplicate-variable", fb("passive: [phi1, phi2]",
                    "passive: [phi1, theta1]"), 8, "passive[2]"))
    c.append(closed("closed-no-actuated", fb("actuated: [theta1]", "actuated: []"), 7,
                    "actuated"))
    c.append(closed("closed-home-missing-value", fb("  point: tip", "  point: tip\nhome: "
                    "{theta1: 0.5}"), 16, "home"))
    c.append(closed("closed-many-variables", fb("passive: [phi1, phi2]", "passive: [" + ", ".join(
        f"p{i}" for i in range(30)) + "]"), 8, "passive"))
    c.append(closed("closed-tower-constraint", fb("l0 - l3*cos(phi1)", "l0 - l3^9^9^9"), 10,
                    "constraints[1]"))
    # inconsistent chains: they load, but no configuration assembles (found at generation)
    c.append(closed("closed-home-cannot-assemble", fb(
        "  point: tip", "  point: tip\nhome: {theta1: 0.5, phi1: 1.0, phi2: 0.5}").replace(
        b"l2: 1.0", b"l2: 5.0"), 16, "home", slow=True,
        commands=assembly))
    c.append(closed("closed-lengths-cannot-close", fb("l2: 1.0", "l2: 50.0"), 9,
                    "constraints", slow=True, commands=assembly))
    c.append(closed("closed-at-zero-length", FOUR_BAR.encode(), None, "--at",
                    extra=("--at", "theta1=0.5,l2=0"), slow=True, commands=("closed",)))
    for name, (old, new), line in (
            ("delta-length-typo", ("lb: 0.5", "lb: 0.05"), 44),
            ("five_bar-length-typo", ("l1: ", "l1: 10"), None)):
        robot, _ = name.split("-", 1)
        text = (ROBOTS / f"{robot}.yaml").read_text(encoding="utf-8")
        assert old in text
        mutated = text.replace(old, new, 1)
        home = [i + 1 for i, ln in enumerate(mutated.split("\n")) if ln.startswith("home:")]
        # the delta's is the typo the fuzz run found most likely: kept in the default suite
        c.append(closed(f"closed-{name}", mutated.encode(), home[0] if home else line, "home",
                        slow=robot != "delta", commands=assembly))
    return c


def _urdf_cases() -> list[Case]:
    c: list[Case] = []

    def u(cid, data, line, field, needs=""):
        return Case(cid, {"r.urdf": data}, "r.urdf", line, field, kind="urdf", needs=needs)

    bomb = ('<?xml version="1.0"?>\n<!DOCTYPE lolz [\n <!ENTITY lol "lol">\n'
            ' <!ENTITY lol2 "&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;">\n]>\n'
            '<robot name="&lol2;">\n' + LINKS + JOINT + '</robot>\n')
    c.append(u("urdf-entity-bomb", bomb.encode(), 2, None))
    c.append(u("urdf-external-entity", ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM'
                                        ' "file:///etc/passwd">]>\n<robot name="&x;"/>\n')
               .encode(), 2, None))
    c.append(u("urdf-parameter-entity", ('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY % p '
                                         'SYSTEM "http://x/y.dtd"> %p;]>\n<robot/>\n').encode(),
               2, None))
    c.append(u("urdf-undefined-entity", _urdf('  <link name="&nope;"/>\n'), 3, None))
    c.append(u("urdf-loop", _urdf(LINKS + JOINT + JOINT.replace('name="j"', 'name="k"')
                                  .replace('"a"', '"X"').replace('"b"', '"a"')
                                  .replace('"X"', '"b"')), None, "joint"))
    c.append(u("urdf-self-loop", _urdf(LINKS + JOINT.replace('<child link="b"/>',
                                                             '<child link="a"/>')), 5, "joint"))
    c.append(u("urdf-mimic", _urdf(LINKS + JOINT.replace(
        "  </joint>", '    <mimic joint="other"/>\n  </joint>')), 10, "joint j <mimic>"))
    c.append(u("urdf-zero-axis", _urdf(LINKS + JOINT.replace('xyz="0 0 1"', 'xyz="0 0 0"')),
               8, "joint j <axis>"))
    c.append(u("urdf-zero-axis-float", _urdf(LINKS + JOINT.replace('xyz="0 0 1"',
                                                                   'xyz="0.0 -0 0e5"')),
               8, "joint j <axis>"))
    c.append(u("urdf-reversed-limit", _urdf(LINKS + JOINT.replace('lower="-1" upper="1"',
                                                                  'lower="1" upper="-1"')),
               9, "joint j <limit>"))
    c.append(u("urdf-two-roots", _urdf(LINKS + '  <link name="c"/>\n' + JOINT), 5, "link c"))
    c.append(u("urdf-no-links", _urdf(""), 2, None))
    c.append(u("urdf-not-robot", b'<?xml version="1.0"?>\n<model/>\n', 2, None))
    c.append(u("urdf-version-2", _urdf(LINKS + JOINT, '<?xml version="2.0"?>\n'), 1, None))
    c.append(u("urdf-unknown-encoding", _urdf(LINKS + JOINT, '<?xml version="1.0" '
                                              'encoding="klingon"?>\n'), 1, None))
    c.append(u("urdf-processing-instruction", _urdf('<?php system("x") ?>\n' + LINKS + JOINT),
               3, None))
    c.append(u("urdf-pi-with-cdata", _urdf('<?x <![CDATA[ y ]]> ?>\n' + LINKS + JOINT), 3,
               None))
    c.append(u("urdf-unclosed", _urdf(LINKS + JOINT)[:-10], None, None))
    c.append(u("urdf-xacro", _urdf('<xacro:macro name="m"/>\n' + LINKS + JOINT).replace(
        b'<robot name="r">', b'<robot name="r" xmlns:xacro="x">'), 3, None))
    c.append(u("urdf-deep", _urdf("<a>" * 5000 + "</a>" * 5000 + "\n" + LINKS + JOINT), 3,
               None))
    c.append(u("urdf-arabic-digits", _urdf(LINKS + JOINT.replace('lower="-1"', 'lower="-١"')),
               9, "joint j <limit>"))
    c.append(u("urdf-fullwidth-digits", _urdf(LINKS + JOINT.replace('xyz="0 0 1"',
                                                                    'xyz="0 0 １.５"')),
               8, "joint j <axis>"))
    c.append(u("urdf-5000-digits", _urdf(LINKS + JOINT.replace('upper="1"',
                                                               'upper="' + "9" * 5000 + '"')),
               9, "joint j <limit>"))
    c.append(u("urdf-binary", b"\x00\x01\x02\xff" * 100, 1, None))
    c.append(u("urdf-utf8-invalid", _urdf(LINKS + JOINT).replace(b'"a"', b'"\xff"', 1), 3,
               None))
    c.append(u("urdf-duplicate-link", _urdf(LINKS + LINKS + JOINT), 5, "link a"))
    c.append(u("urdf-floating-joint", _urdf(LINKS + JOINT.replace("revolute", "floating")), 5,
               "joint j type"))
    c.append(u("urdf-unknown-joint-type", _urdf(LINKS + JOINT.replace("revolute", "ball")), 5,
               "joint j type"))
    c.append(u("urdf-missing-child", _urdf(LINKS + JOINT.replace('<child link="b"/>', '')), 5,
               "joint j <child>"))
    c.append(u("urdf-100-moving-joints", _urdf(
        "".join(f'  <link name="l{i}"/>\n' for i in range(101)) + "".join(
            f'  <joint name="j{i}" type="continuous"><parent link="l{i}"/><child link="l{i + 1}"'
            f'/><axis xyz="0 0 1"/></joint>\n' for i in range(100))), 128, "joint j24"))
    # a 100k-link chain with one moving joint and a loop at its far end: reading it is
    # linear in its size, so it is refused in seconds (it used to take hours)
    n = 100_000
    links = "".join(f'<link name="l{i}"/>\n' for i in range(n))
    joints = "".join(f'<joint name="j{i}" type="fixed"><parent link="l{i}"/><child link='
                     f'"l{i + 1}"/></joint>\n' for i in range(n - 1))
    loop = '<joint name="back" type="fixed"><parent link="l99999"/><child link="l0"/></joint>\n'
    c.append(Case("urdf-100k-links-loop", {"r.urdf": _urdf(links + joints + loop)}, "r.urdf",
                  None, "joint", kind="urdf", slow=True))
    return c


def corpus() -> list[Case]:
    return robot_mutations() + urdf_mutations() + handwritten()
