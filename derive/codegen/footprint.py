"""What a generated header promises about resources, and how to check it on an object file.

**Stack.** For every C function the header states two figures, computed at generation time
from the C text derive emits (so the same on every machine):

* ``arrays``: bytes of the local arrays on the call chain with the most of them (the
  function's own plus its callees', which are live at once);
* ``bound``: an upper bound on the stack one call uses, its frame plus its deepest chain of
  callees in the same file. Per frame on the chain it adds the local arrays, one slot per
  scalar local and per parameter (the scalar type's size; ``int`` and ``unsigned`` 4 bytes;
  a pointer 8, its size on a 64-bit host) and :data:`SAVE_AREA` bytes for the return
  address, the callee-saved registers and alignment. Locals in ``static`` storage are not on
  the stack. A register allocator gives a local at most one slot and keeps many in
  registers, so optimised builds stay below it; it is checked, not proven: gcc
  ``-fstack-usage`` at -O2 on the Cortex-M4F and M3 (``make firmware-test``) and on x86-64
  (``derive verify``) must measure every function within it. gcc -O0 with software doubles
  keeps unnamed temporaries across helper calls and can exceed it by about 1.5%.

**libm.** The header's ``libm:`` line names every math function the C text calls;
:func:`libm_references` reads the ones an object really references (``nm -u``), with gcc's
fused ``sincos`` counted as ``sin`` and ``cos``, to compare.
"""
from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

# Cortex-M4F (AAPCS with VFP): r4-r11 and lr (36 bytes) and s16-s31 (64), plus 4 to keep sp
# 8-byte aligned. x86-64 System V needs at most 64 (return address, rbx, rbp, r12-r15,
# alignment); the Cortex-M3 40. ABIs with larger save areas (AArch64 160 bytes, Windows x64
# 232) exceed the bound by the difference on each frame.
SAVE_AREA = 104
POINTER = 8
SLOT = {"double": 8, "float": 4, "int": 4, "unsigned": 4}

_COMMENT = re.compile(r"/\*.*?\*/", re.S)


def _types(prefix: str) -> str:
    p = re.escape(prefix)
    return rf"(?:double|float|int|unsigned|{p}_sincos_pair|{p}_v2u|{p}_v2)"


@dataclass(frozen=True)
class Frame:
    """One C function's own stack data: bytes of local arrays, bytes of scalar locals and
    parameters, and the functions of the same file it calls."""

    arrays: int
    scalars: int
    callees: tuple[str, ...]


@dataclass(frozen=True)
class StackFigure:
    arrays: int          # local-array bytes on the chain with the most of them
    bound: int           # upper bound on the stack of one call (frame plus callees)


def _extent(text: str, sizes: Mapping[str, int], where: str) -> int:
    expr = re.sub(r"\b[A-Z][A-Z0-9_]*\b", lambda m: str(sizes[m.group()]), text)
    if not re.fullmatch(r"[0-9 *+()]+", expr):
        raise ValueError(f"{where}: array extent {text!r} is not a constant")
    return int(eval(expr, {"__builtins__": {}}))      # digits, * + ( ) only


def frame(name: str, signature: str, body: str, sizes: Mapping[str, int], scalar: str,
          prefix: str, functions: frozenset[str] | set[str]) -> Frame:
    """The stack data of one function from its emitted C text. ``sizes`` maps the header's
    macros (``PUMA560_N``) to values; ``functions`` are the file's function names, so calls
    to them become callees. Every declaration in the body is counted: an occurrence of a
    type name followed by an identifier that is not a declaration this parser reads is an
    error, not a miss."""
    types = _types(prefix)
    scalar_slot = {**SLOT, f"{prefix}_sincos_pair": 2 * SLOT[scalar], f"{prefix}_v2": 16,
                   f"{prefix}_v2u": 16}
    text = _COMMENT.sub("", body)
    decl = re.compile(rf"(?P<static>\bstatic\s+)?(?:\bconst\s+)?(?:\bvolatile\s+)?\b"
                      rf"(?P<type>{types})\s+"
                      rf"(?P<name>[A-Za-z_]\w*)(?P<dims>(?:\s*\[[^\]]*\])*)\s*(?:=|;)")
    found = list(decl.finditer(text))
    every = re.findall(rf"\b{types}\s+[A-Za-z_]", text)
    if len(every) != len(found):
        raise ValueError(f"{name}: a declaration the stack figure cannot read")
    arrays = scalars = 0
    for m in found:
        if m.group("static"):
            continue
        size = scalar_slot[m.group("type")]
        dims = re.findall(r"\[([^\]]*)\]", m.group("dims"))
        if dims:
            count = 1
            for d in dims:
                count *= _extent(d, sizes, name)
            arrays += size * count
        else:
            scalars += size
    params = [p.strip() for p in signature.split(",") if p.strip() and p.strip() != "void"]
    for p in params:
        if "[" in p or "*" in p:
            scalars += POINTER
        else:
            m = re.match(rf"(?:const\s+)?({types})\s", p)
            if m is None:
                raise ValueError(f"{name}: cannot read parameter {p!r}")
            scalars += scalar_slot[m.group(1)]
    called = sorted({m for m in re.findall(rf"\b({re.escape(prefix)}_\w+)\s*\(", text)
                     if m in functions and m != name})
    return Frame(arrays, scalars, tuple(called))


def figures(frames: Mapping[str, Frame]) -> dict[str, StackFigure]:
    """Per function: its arrays and stack bound, along its calls (the emitted code has no
    recursion; a cycle is an error)."""
    done: dict[str, StackFigure] = {}

    def visit(name: str, path: tuple[str, ...]) -> StackFigure:
        if name in path:
            raise ValueError(f"recursion through {name}")
        if name not in done:
            f = frames[name]
            below = [visit(c, path + (name,)) for c in f.callees]
            done[name] = StackFigure(
                f.arrays + max((b.arrays for b in below), default=0),
                f.arrays + f.scalars + SAVE_AREA + max((b.bound for b in below), default=0))
        return done[name]

    return {name: visit(name, ()) for name in frames}


def signature_params(signature: str) -> str:
    """The parameter list of a C function signature (the text inside its parentheses)."""
    return signature[signature.index("(") + 1:signature.rindex(")")]


# the header's table rows: " *   <function> <arrays> <bound>"
HEADER_TITLE = "stack bytes per function"
_ROW = re.compile(r"^ \*   (\w+) +(\d+) +(\d+)$", re.M)


def header_figures(header: str) -> dict[str, StackFigure]:
    """The stack table of a generated header, function name -> figures."""
    if HEADER_TITLE not in header:
        return {}
    table = header.split(HEADER_TITLE, 1)[1].split(" * ops", 1)[0]
    return {fn: StackFigure(int(a), int(b)) for fn, a, b in _ROW.findall(table)}


def declared_functions(header: str) -> list[str]:
    """The functions a generated header declares (one prototype a line)."""
    return re.findall(r"^(?:int|void|double|float) (\w+)\(", header, re.M)


# ---- measurements: gcc's -fcallgraph-info=su, nm -u ---------------------------------------

def parse_callgraph(text: str) -> tuple[dict[str, int], dict[str, list[str]], list[str]]:
    """Frames, call edges and dynamically sized frames from gcc's -fcallgraph-info=su file."""
    frames: dict[str, int] = {}
    dynamic: list[str] = []
    for title, label in re.findall(r'node: \{ title: "([^"]+)" label: "([^"]*)"', text):
        m = re.search(r"\\n(\d+) bytes \(([a-z,]+)\)", label)
        if m:
            frames[title] = int(m.group(1))
            if m.group(2) != "static":
                dynamic.append(title)
    edges: dict[str, list[str]] = {}
    for src, dst in re.findall(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
        edges.setdefault(src, []).append(dst)
    return frames, edges, dynamic


def worst_stack(fn: str, frames: Mapping[str, int], edges: Mapping[str, list[str]],
                seen: tuple[str, ...] = ()) -> int:
    """Measured frame of fn plus its deepest call chain among functions with a frame (those
    of the same file: libm and compiler helpers come precompiled, without stack data)."""
    if fn in seen:
        raise ValueError(f"recursion through {fn}")
    callees = [worst_stack(c, frames, edges, seen + (fn,)) for c in edges.get(fn, ())
               if c in frames]
    return frames[fn] + max(callees, default=0)


def over_bound(stated: Mapping[str, StackFigure], measured: Mapping[str, int]) -> list[str]:
    """Functions whose measured stack exceeds the stated bound, or that the header states a
    bound for and the measurement lacks (one line each)."""
    bad = []
    for fn, fig in sorted(stated.items()):
        if fn not in measured:
            bad.append(f"{fn}: no measurement")
        elif measured[fn] > fig.bound:
            bad.append(f"{fn}: {measured[fn]} bytes measured, bound {fig.bound}")
    return bad


MATH = frozenset("""sin cos tan asin acos atan atan2 sinh cosh tanh exp log log10 pow sqrt
    cbrt hypot fabs floor ceil round trunc fmod fmin fmax copysign""".split())


def libm_references(undefined: list[str] | set[str]) -> set[str]:
    """The math functions among an object's undefined symbols (``nm -u``): double and float
    names, with ``sincos``/``sincosf`` (gcc fuses sin and cos of one angle) as both."""
    out: set[str] = set()
    for name in undefined:
        if name in ("sincos", "sincosf"):
            f = name[6:]
            out |= {"sin" + f, "cos" + f}
        elif name in MATH or (name.endswith("f") and name[:-1] in MATH):
            out.add(name)
    return out


def header_libm(header: str) -> set[str]:
    """The functions the header's ``libm:`` line names (empty for ``none``)."""
    m = re.search(r"^ \* libm: ([^:]*):", header, re.M)
    if m is None:
        raise ValueError("the header has no libm line")
    text = m.group(1).strip()
    return set() if text == "none" else {x.strip() for x in text.split(",")}
