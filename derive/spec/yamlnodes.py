"""Reading YAML with the line of every value, so errors can name file, line and field.

PyYAML's composer gives nodes with marks; this module turns them into checked Python values
field by field, and rejects what plain ``yaml.safe_load`` would silently accept (duplicate keys).
Nesting depth (``MAX_DEPTH``) and what aliases expand to (``MAX_EXPANDED``: every node counted
each time an alias repeats it, so a "billion laughs" document stops at composing) are bounded,
and an alias inside the node it names (a cycle) is refused.
"""
from __future__ import annotations

from collections.abc import Iterator, Mapping

import yaml

from derive.errors import SpecError
from derive.spec.inputfile import read_input

# Tags PyYAML's SafeLoader resolves plain scalars to.
_INT = "tag:yaml.org,2002:int"
_FLOAT = "tag:yaml.org,2002:float"
_BOOL = "tag:yaml.org,2002:bool"
_NULL = "tag:yaml.org,2002:null"
_STR = "tag:yaml.org,2002:str"
_MAP = "tag:yaml.org,2002:map"
_SEQ = "tag:yaml.org,2002:seq"

_KIND = {_INT: "an integer", _FLOAT: "a number", _BOOL: "a boolean", _NULL: "null",
         _STR: "a string", _MAP: "a mapping", _SEQ: "a list"}

MAX_BYTES = 1_000_000
MAX_DEPTH = 50
MAX_EXPANDED = 100_000


class _BoundedLoader(yaml.SafeLoader):
    """PyYAML's safe loader with the composer's recursion bounded by MAX_DEPTH."""

    depth = 0

    def compose_node(self, parent, index):  # type: ignore[no-untyped-def]
        self.depth += 1
        try:
            if self.depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise SpecError(f"YAML nested more than {MAX_DEPTH} levels deep",
                                line=mark.line + 1)
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1


def _compose(text: str) -> yaml.Node | None:
    loader = _BoundedLoader(text)
    try:
        return loader.get_single_node()
    finally:
        loader.dispose()


def _check_expansion(root: yaml.Node) -> None:
    """Reject alias cycles and documents whose aliases expand past MAX_EXPANDED nodes.

    The expanded size of a node is computed once per node (children first, by an explicit
    stack), so the check is linear in the nodes written, however much they would expand."""
    size: dict[int, int] = {}
    on_path: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        key = id(node)
        children = _children(node)
        if done:
            on_path.discard(key)
            size[key] = 1 + sum(size[id(c)] for c in children)
            if size[key] > MAX_EXPANDED:
                raise SpecError(f"YAML aliases expand to more than {MAX_EXPANDED} values",
                                line=line_of(node))
            continue
        if key in size:
            continue
        if key in on_path:
            raise SpecError("a YAML alias refers to a node that contains it",
                            line=line_of(node))
        on_path.add(key)
        stack.append((node, True))
        for c in children:
            if id(c) in on_path:
                raise SpecError("a YAML alias refers to a node that contains it",
                                line=line_of(c))
            if id(c) not in size:
                stack.append((c, False))


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.MappingNode):
        return [x for kv in node.value for x in kv]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def line_of(node: yaml.Node) -> int:
    return node.start_mark.line + 1


def describe(node: yaml.Node) -> str:
    return _KIND.get(node.tag, f"a {node.tag!r} value")


class Doc:
    """A parsed YAML file: the root node plus where it came from."""

    def __init__(self, path: str, root: yaml.Node) -> None:
        self.path = path
        self.root = root

    def error(self, node: yaml.Node | None, field: str, message: str) -> SpecError:
        return SpecError(message, file=self.path, line=line_of(node) if node else None,
                         field=field)

    def mapping(self, node: yaml.Node, field: str) -> dict[str, tuple[yaml.Node, yaml.Node]]:
        """Keys to (key node, value node), in file order, rejecting duplicates."""
        if not isinstance(node, yaml.MappingNode):
            raise self.error(node, field, f"expected a mapping, got {describe(node)}")
        out: dict[str, tuple[yaml.Node, yaml.Node]] = {}
        for knode, vnode in node.value:
            if not isinstance(knode, yaml.ScalarNode) or knode.tag != _STR:
                raise self.error(knode, field, f"keys must be names, got {describe(knode)}")
            if knode.value in out:
                where = f"{field}.{knode.value}" if field else knode.value
                raise self.error(knode, where, f"duplicate key {knode.value!r} (first on line "
                                 f"{line_of(out[knode.value][0])})")
            out[knode.value] = (knode, vnode)
        return out

    def sequence(self, node: yaml.Node, field: str) -> list[yaml.Node]:
        if not isinstance(node, yaml.SequenceNode):
            raise self.error(node, field, f"expected a list, got {describe(node)}")
        return list(node.value)

    def string(self, node: yaml.Node, field: str) -> str:
        if not isinstance(node, yaml.ScalarNode) or node.tag != _STR:
            raise self.error(node, field, f"expected a string, got {describe(node)}")
        return node.value

    def boolean(self, node: yaml.Node, field: str) -> bool:
        if not isinstance(node, yaml.ScalarNode) or node.tag != _BOOL:
            raise self.error(node, field, f"expected true or false, got {describe(node)}")
        return node.value.lower() in ("true", "yes", "on", "y")

    def expression_text(self, node: yaml.Node, field: str) -> str:
        """The source text of a number-or-expression scalar, rejecting other YAML types."""
        if not isinstance(node, yaml.ScalarNode):
            raise self.error(node, field,
                             f"expected a number or an expression, got {describe(node)}")
        if node.tag == _FLOAT and node.value.lower().lstrip("+-") in (".nan", ".inf"):
            raise self.error(node, field, f"{node.value} is not a finite number")
        if node.tag in (_INT, _FLOAT, _STR):
            if node.tag == _STR and not node.value.strip():
                raise self.error(node, field, "expected a number or an expression, got an "
                                 "empty string")
            return node.value
        raise self.error(node, field, f"expected a number or an expression, got {describe(node)}")

    def check_keys(self, fields: Mapping[str, tuple[yaml.Node, yaml.Node]], allowed: Iterator[str]
                   | set[str] | frozenset[str] | tuple[str, ...], field: str) -> None:
        allowed = set(allowed)
        for key, (knode, _) in fields.items():
            if key not in allowed:
                where = f"{field}.{key}" if field else key
                raise self.error(knode, where, f"unknown field {key!r} (allowed: "
                                 f"{', '.join(sorted(allowed))})")


def read_doc(path: str) -> Doc:
    """Parse ``path`` into a :class:`Doc`, turning every I/O or YAML failure into a SpecError."""
    raw = read_input(path, MAX_BYTES)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SpecError(f"not UTF-8 text (byte {exc.start})", file=path,
                        line=raw.count(b"\n", 0, exc.start) + 1) from None
    try:
        root = _compose(text)
        if root is not None:
            _check_expansion(root)
    except SpecError as exc:
        raise exc.located(file=path) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        raise SpecError(f"invalid YAML: {exc.problem or exc.context}", file=path,
                        line=line) from None
    except yaml.YAMLError as exc:
        raise SpecError(f"invalid YAML: {exc}", file=path) from None
    if root is None:
        raise SpecError("the file is empty", file=path)
    bad = next((n for n in _walk(root) if n.tag not in _KIND), None)
    if bad is not None:
        raise SpecError(f"YAML tag {bad.tag!r} is not allowed", file=path, line=line_of(bad))
    return Doc(path, root)


def _walk(node: yaml.Node) -> Iterator[yaml.Node]:
    stack = [node]
    seen: set[int] = set()
    while stack:
        n = stack.pop()
        if id(n) in seen:  # YAML aliases share nodes; visit each once
            continue
        seen.add(id(n))
        yield n
        if isinstance(n, yaml.MappingNode):
            for k, v in n.value:
                stack.extend((k, v))
        elif isinstance(n, yaml.SequenceNode):
            stack.extend(n.value)
