"""The package layout keeps its promises: no import cycles between modules of ``derive/``, and no
module reaches into another's private (``_name``) members. Checked with ``ast`` over the source,
function-level imports included, so a lazy import cannot hide a cycle."""
from __future__ import annotations

import ast
import functools
import pathlib

import pytest

PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "derive"


def module_of(path: pathlib.Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_of(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def absolute(name: str, level: int, module: str | None) -> str:
    """The module a (possibly relative) ``from`` import names, seen from module ``name``."""
    if level == 0:
        return module or ""
    base = name.split(".")
    if not is_package(name):
        base = base[:-1]
    base = base[: len(base) - (level - 1)]
    return ".".join(base + ([module] if module else []))


@functools.cache
def nodes_of(name: str) -> tuple[ast.AST, ...]:
    """Every node of module ``name``'s syntax tree, in ``ast.walk`` order: parsed once per
    test process (the tests below walk each module up to four times)."""
    return tuple(ast.walk(ast.parse(MODULES[name].read_text(), str(MODULES[name]))))


@functools.cache
def imports_of(name: str) -> tuple[tuple[str, str | None, int], ...]:
    """(imported module, imported member or None, line) for every import in module ``name``."""
    out: list[tuple[str, str | None, int]] = []
    for node in nodes_of(name):
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            target = absolute(name, node.level, node.module)
            for a in node.names:
                sub = f"{target}.{a.name}"
                if sub in MODULES:
                    out.append((sub, None, node.lineno))
                else:
                    out.append((target, a.name, node.lineno))
    return tuple((m, member, line) for m, member, line in out if m in MODULES)


@functools.cache
def graph() -> dict[str, list[str]]:
    """Module -> the modules of derive/ it imports (built when a test first asks, not when
    every worker collects this file)."""
    return {name: sorted({m for m, _, _ in imports_of(name) if m != name}) for name in MODULES}


def cycles(graph: dict[str, list[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_cycles_between_modules():
    assert cycles(graph()) == []


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": ["b"], "b": ["c"], "c": ["a"], "d": ["a"]}) == [["a", "b", "c"]]


def test_no_private_name_is_imported_from_another_module():
    bad = [f"{MODULES[name].relative_to(PACKAGE.parent)}:{line}: {member} from {m}"
           for name in MODULES for m, member, line in imports_of(name)
           if member and member.startswith("_") and m != name]
    assert bad == []


def test_no_private_attribute_of_another_module_is_used():
    """``from derive.x import y`` then ``y._private`` is reaching in too."""
    bad = []
    for name, path in MODULES.items():
        aliases: dict[str, str] = {}
        for node in nodes_of(name):
            if isinstance(node, ast.ImportFrom):
                target = absolute(name, node.level, node.module)
                for a in node.names:
                    if f"{target}.{a.name}" in MODULES:
                        aliases[a.asname or a.name] = f"{target}.{a.name}"
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.asname and a.name in MODULES:
                        aliases[a.asname] = a.name
        for node in nodes_of(name):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and node.attr.startswith("_")
                    and not node.attr.startswith("__")):
                bad.append(f"{path.relative_to(PACKAGE.parent)}:{node.lineno}: "
                           f"{node.value.id}.{node.attr}")
    assert bad == []


STAGES = ("spec", "kinematics", "simplify", "analysis", "printing", "codegen", "report", "cli")


@pytest.mark.parametrize("stage", STAGES)
def test_every_stage_is_a_package_of_its_own(stage):
    assert (PACKAGE / stage / "__init__.py").is_file()


def test_no_module_is_left_loose_at_the_top():
    """Beyond the stages, the top level holds the entry points, the Python API, the error
    types, the version and the work budget (every stage marks its work with budget.stage)
    only."""
    loose = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert loose == ["__init__.py", "__main__.py", "api.py", "budget.py", "errors.py",
                     "version.py"]


def test_argparse_lives_in_the_cli_package_only():
    users = sorted(name for name in MODULES if not name.startswith("derive.cli")
                   and any(m == "argparse" for m, _, _ in
                           [(a.name, None, 0) for node in nodes_of(name)
                            if isinstance(node, ast.Import) for a in node.names]))
    assert users == []


# Stages in import order: a module may import its own stage and those before it.
# ``derive`` is the package itself (its public API may import any stage).
ORDER = ("errors", "version", "budget", "simplify", "spec", "kinematics", "analysis", "printing",
         "codegen", "report", "api", "cli", "__main__", "derive")
# The two upstream imports the layout allows, each for a reason the README states: a URDF joint
# becomes the elementary motions of kinematics/chain.py (which imports nothing of derive), and
# closed-chain singularity labels are written in the closed chains' notation.
UPSTREAM = {("derive.spec.urdf", "derive.kinematics.chain"),
            ("derive.analysis.singularities.closed", "derive.printing.closed")}


def stage_of(name: str) -> str:
    return name.split(".")[1] if "." in name else name


def test_imports_point_downstream_only():
    bad = [f"{a} -> {b}" for a, targets in graph().items() for b in targets
           if ORDER.index(stage_of(b)) > ORDER.index(stage_of(a)) and (a, b) not in UPSTREAM]
    assert bad == []


def test_the_allowed_upstream_imports_are_still_needed():
    assert all(b in graph()[a] for a, b in UPSTREAM)


def test_the_shared_vocabulary_imports_nothing_of_derive():
    """chain.py and the trig ring import nothing of derive."""
    assert graph()["derive.kinematics.chain"] == []
    assert graph()["derive.simplify.trig"] == []
