"""The emitter: a :class:`~.unit.Unit` rendered through the jinja2 templates in ``templates/``.

``emit(unit, options)`` returns ``{filename: text}`` for the files of ``<name>/`` and writes
nothing; :mod:`.generate` writes them atomically. Everything here is deterministic: no
timestamps, no dict or set order that depends on hashing.
"""
from __future__ import annotations

import dataclasses
import keyword
import pathlib
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import jinja2
import sympy as sp

from derive.codegen import footprint, trig_poly
from derive.codegen.escape import c_comment, py_doc
from derive.codegen.opcount import OpCount
from derive.codegen.options import Options
from derive.codegen.printers import CPrinter, PythonPrinter, double_literal, float_literal
from derive.codegen.reference import reference_cases
from derive.codegen.status import CODES, contract_notes
from derive.codegen.schedule import schedule
from derive.codegen.straightline import OutputEntry, Program, lower
from derive.codegen.unit import Array, ExprFunction, TemplateFunction, Unit
from derive.printing.progress import Progress

REPO = pathlib.Path(__file__).resolve().parents[2]


def templates_dir() -> pathlib.Path:
    """The templates: ``templates/`` of the checkout, or the copy an installed wheel carries as
    the package data ``derive.templates`` (pyproject.toml maps that package to ``templates/``)."""
    installed = pathlib.Path(__file__).resolve().parents[1] / "templates"
    return installed if installed.is_dir() else REPO / "templates"


TEMPLATES = templates_dir()
# |got - expected| <= tol * (1 + |expected|) in test_<name>.c
SELFTEST_TOLERANCE = {"double": 1e-9, "float": 2e-4}


def _repo_relative(path: str) -> str:
    p = pathlib.Path(path)
    try:
        return p.resolve().relative_to(REPO).as_posix()
    except ValueError:
        return p.as_posix()


def comment_path(path: str) -> str:
    """The spec path as a line comment of a build file may show it: repository-relative, and
    anything but printable ASCII (a newline would end the comment) replaced by ``?``."""
    return re.sub(r"[^\x20-\x7e]", "?", _repo_relative(path))


@dataclass
class UnitView:
    """``u`` in every template: names and formatting that depend on the build, not on the
    function (documented in :mod:`derive.codegen.unit`)."""

    prefix: str
    upper: str
    sizes: dict[str, int]
    scalar: str
    lang: str
    runtime_params: bool
    trig: str = "libm"
    functions: dict[str, Any] = field(default_factory=dict, repr=False)

    def lit(self, x: float) -> str:
        x = _literal_value(x)
        if self.lang == "c" and self.scalar == "float":
            return float_literal(x)
        return double_literal(x)

    def math(self, name: str) -> str:
        if self.lang == "python":
            return f"np.{name}"
        return name + ("f" if self.scalar == "float" else "")

    @property
    def params_arg(self) -> str:
        if not self.runtime_params:
            return ""
        return f"const {self.prefix}_params *p, " if self.lang == "c" else "params, "

    @property
    def params_pass(self) -> str:
        if not self.runtime_params:
            return ""
        return "p, " if self.lang == "c" else "params=params"

    def extent(self, arr: Array) -> str:
        if not arr.extent:
            return str(arr.size)
        return re.sub(r"[A-Za-z_]\w*",
                      lambda m: f"{self.upper}_{m.group()}" if m.group() in self.sizes
                      else m.group(), arr.extent)


def _literal_value(x) -> float | sp.Float:
    """What the literal printers take for a template's number: a float or int as it is
    (``float`` of it is what ``float`` of its ``sp.Float`` gives, without making one: the
    self-test prints thousands), anything else as a ``sp.Float``."""
    return x if type(x) in (float, int) else sp.Float(x)


@dataclass(repr=False)
class FunctionView:
    """One function as the templates see it."""

    fn: ExprFunction | TemplateFunction
    name: str
    doc: str
    inputs: tuple[Array, ...]
    outputs: tuple[Array, ...]
    program: Program | None = None
    c_signature: str = ""
    c_lines: list[str] = field(default_factory=list)
    py_lines: list[str] = field(default_factory=list)
    py_args: list[str] = field(default_factory=list)
    py_np_lines: list[str] = field(default_factory=list)
    py_shapes: str = "()"
    py_shape_list: list[str] = field(default_factory=list)
    py_offsets: list[int] = field(default_factory=list)
    py_arrays: list[Array] = field(default_factory=list)    # what the numpy body returns
    ops: OpCount | None = None
    libm: tuple[str, ...] = ()
    temporaries: int = 0
    unused: list[str] = field(default_factory=list)
    libm_sincos: bool = False      # C: calls <PREFIX>_SINCOS (libm's sin and cos of one angle)
    sincos2: bool = False          # C, --trig poly: calls <prefix>_sincos2 (two angles at once)

    @property
    def is_template(self) -> bool:
        return isinstance(self.fn, TemplateFunction)

    @property
    def returns_scalar(self) -> bool:
        return isinstance(self.fn, ExprFunction) and self.fn.returns_scalar

    @property
    def returns_int(self) -> bool:
        return self.fn.returns == "int"

    @property
    def guarded(self) -> bool:
        return isinstance(self.fn, ExprFunction) and self.fn.guard is not None


GUARD = "guard"      # the program output that holds an ExprFunction's guard value


def lowered(fn: ExprFunction) -> ExprFunction:
    """``fn`` with its guard (if any) as one more output, lowered with the others."""
    if fn.guard is None:
        return fn
    guard = (Array(GUARD, (1,), ""), sp.Matrix([[fn.guard]]))
    return dataclasses.replace(fn, outputs=(*fn.outputs, guard), alternatives=tuple(
        (*alt, guard[1]) for alt in fn.alternatives))


def _c_names(program: Program, runtime: bool) -> dict[sp.Symbol, str]:
    names = {s: f"{arr}[{i}]" for s, (arr, i) in program.inputs.items()}
    if runtime:
        names.update({p: f"p->{p.name}" for p in program.parameters})
    return names


def _c_view(view: FunctionView, u: UnitView) -> None:
    if isinstance(view.fn, TemplateFunction):
        return
    s = u.scalar
    args = [u.params_arg.rstrip(", ")] if u.runtime_params else []
    args += [f"const {s} {a.name}[{u.extent(a)}]" for a in view.inputs]
    results = [a for a in view.outputs if a.name != "status"] if view.guarded else view.outputs
    if view.returns_scalar:
        ret = s
    else:
        ret = "int" if view.guarded else "void"
        args += [f"{s} {a.name}[{u.extent(a)}]" for a in results]
    view.c_signature = f"{ret} {u.prefix}_{view.name}({', '.join(args)})"
    prog = view.program
    assert prog is not None
    printer = CPrinter(s, _c_names(prog, u.runtime_params))
    used_arrays = {prog.inputs[x][0] for a in prog.temps for x in a.expr.free_symbols
                   if x in prog.inputs}
    used_arrays |= {prog.inputs[x][0] for o in prog.outputs for x in o.expr.free_symbols
                    if x in prog.inputs}
    view.unused = [a.name for a in view.inputs if a.name not in used_arrays]
    if u.runtime_params and not prog.parameters:
        view.unused.insert(0, "p")
    # stores right after what they read (derive.codegen.schedule), but not past the guard
    sequence = prog.temps if view.returns_scalar or view.guarded else schedule(
        prog.temps, prog.outputs, pinned={a.symbol for a in prog.temps
                                          if isinstance(a.expr, (sp.sin, sp.cos))})
    pairs = _sincos_pairs(prog) if u.trig == "poly" else {}
    twos = _sincos_twos(prog, sequence, pairs) if u.trig == "poly" and u.scalar in PAIRED \
        else {}
    later = {b.symbol for b in twos.values()}
    libm_pairs = _libm_pairs(prog) if u.trig == "libm" else {}
    second = {c for _, c in libm_pairs.values()}
    body: list[str] = []
    for a in sequence:
        if isinstance(a, OutputEntry):
            body.append(f"{a.array}[{a.index}] = {printer.doprint(a.expr)};")
            continue
        if a.symbol in libm_pairs:
            arg, c_sym = libm_pairs[a.symbol]
            body += [f"{s} {a.symbol.name};", f"{s} {c_sym.name};",
                     f"{u.upper}_SINCOS({printer.doprint(arg)}, &{a.symbol.name}, "
                     f"&{c_sym.name});"]
            view.libm_sincos = True
            continue
        if a.symbol in second:
            continue
        if a.symbol in pairs:
            pair, field_name, first = pairs[a.symbol]
            if a.symbol in twos:
                other = twos[a.symbol]
                pair_b = pairs[other.symbol][0]
                body += [f"{u.prefix}_sincos_pair {pair};", f"{u.prefix}_sincos_pair {pair_b};",
                         f"{u.prefix}_sincos2({printer.doprint(a.expr.args[0])}, "
                         f"{printer.doprint(other.expr.args[0])}, &{pair}, &{pair_b});"]
                view.sincos2 = True
            elif first and a.symbol not in later:
                arg = printer.doprint(a.expr.args[0])
                body.append(f"const {u.prefix}_sincos_pair {pair} = {u.prefix}_sincos({arg});")
            body.append(f"const {s} {a.symbol.name} = {pair}.{field_name};")
            continue
        body.append(f"const {s} {a.symbol.name} = {printer.doprint(a.expr)};")
    if view.returns_scalar:
        body.append(f"return {printer.doprint(prog.outputs[0].expr)};")
    elif view.guarded:
        assert isinstance(view.fn, ExprFunction)
        tol = u.lit(dict(view.fn.guard_tol)[s])
        guard = next(o for o in prog.outputs if o.array == GUARD)
        zero = [line for a in results for line in (
            f"for (i = 0; i < {u.extent(a)}; ++i) {{", f"    {a.name}[i] = {u.lit(0)};", "}")]

        def finite(arrays) -> list[str]:
            return [line for a in arrays for line in (
                f"for (i = 0; i < {u.extent(a)}; ++i) {{",
                f"    bad |= !isfinite({a.name}[i]);", "}")]
        ind = "    "
        if guard.expr.is_number:
            # the guard reduced to a constant in the trig ring: never singular, no test
            assert float(guard.expr) > float(dict(view.fn.guard_tol)[s]), guard.expr
            test = [f"{ind}/* the representation singularity: never ({GUARD} = "
                    f"{printer.doprint(guard.expr)} at every configuration) */"]
        else:
            test = [f"{ind}const {s} {GUARD} = {printer.doprint(guard.expr)};",
                    f"{ind}/* the representation singularity: {GUARD} <= {tol} */",
                    f"{ind}if (!({GUARD} > {tol})) {{", *[2 * ind + z for z in zero],
                    f"{2 * ind}return {u.upper}_SINGULAR;", f"{ind}}}"]
        lines = ["int i;", "int bad = 0;", *finite(view.inputs), "if (bad) {",
                 *[ind + z for z in zero], f"{ind}return {u.upper}_NONFINITE;", "}", "{",
                 *[ind + b for b in body], *test,
                 *[f"{ind}{o.array}[{o.index}] = {printer.doprint(o.expr)};"
                   for o in prog.outputs if o.array != GUARD],
                 "}", *finite(results), "if (bad) {", *[ind + z for z in zero],
                 f"{ind}return {u.upper}_NONFINITE;", "}", f"return {u.upper}_OK;"]
        view.c_lines = lines
        return
    view.c_lines = body


def _sincos_pairs(prog: Program) -> dict[sp.Symbol, tuple[str, str, bool]]:
    """--trig poly: temporary -> (its angle's pair variable, "s" or "c", whether it is the
    angle's first temporary, which calls the sincos)."""
    taken = {a.symbol.name for a in prog.temps}
    pair_of: dict[sp.Expr, str] = {}
    out: dict[sp.Symbol, tuple[str, str, bool]] = {}
    for a in prog.temps:
        if not isinstance(a.expr, (sp.sin, sp.cos)):
            continue
        arg = a.expr.args[0]
        first = arg not in pair_of
        if first:
            name = "sc" + a.symbol.name[1:]
            while name in taken:
                name += "_"
            taken.add(name)
            pair_of[arg] = name
        out[a.symbol] = (pair_of[arg], "s" if isinstance(a.expr, sp.sin) else "c", first)
    return out


# --trig poly: the scalar types whose two-angle sincos has a vector path (SSE2 doubles)
PAIRED = ("double",)


def _sincos_twos(prog: Program, sequence: Sequence, pairs: dict[sp.Symbol, tuple[str, str, bool]]
                 ) -> dict[sp.Symbol, Any]:
    """--trig poly: the angles whose sines and cosines come two at a time from one
    ``<prefix>_sincos2``: first temporary of one angle -> the first temporary (entry) of the
    next, in the order the body calls them, where the next angle reads no temporary (so the
    call can compute it where the first is)."""
    temps = {a.symbol for a in prog.temps}
    firsts = [a for a in sequence if not isinstance(a, OutputEntry) and a.symbol in pairs
              and pairs[a.symbol][2]]
    out: dict[sp.Symbol, Any] = {}
    i = 0
    while i + 1 < len(firsts):
        a, b = firsts[i], firsts[i + 1]
        if not (b.expr.args[0].free_symbols & temps):
            out[a.symbol] = b
            i += 2
        else:
            i += 1
    return out


def _libm_pairs(prog: Program) -> dict[sp.Symbol, tuple[sp.Expr, sp.Symbol]]:
    """--trig libm: the sine temporary of every angle whose cosine is a temporary too ->
    (the angle, the cosine temporary): both come from one ``<PREFIX>_SINCOS``."""
    cos_of = {a.expr.args[0]: a.symbol for a in prog.temps if isinstance(a.expr, sp.cos)}
    return {a.symbol: (a.expr.args[0], cos_of[a.expr.args[0]]) for a in prog.temps
            if isinstance(a.expr, sp.sin) and a.expr.args[0] in cos_of}


def uses_sincos(views: Sequence["FunctionView"]) -> bool:
    """Whether any printed function calls the --trig poly sincos."""
    return any(v.program is not None and any(isinstance(a.expr, (sp.sin, sp.cos))
                                             for a in v.program.temps) for v in views)


def _numpy_lines(prog: Program, printer: PythonPrinter, texts: Sequence[str]) -> list[str]:
    """The body's lines for numpy: each angle's sine and cosine from one ``sincos`` call
    (on real arrays a half-angle tangent, which numpy evaluates many times faster than
    sin and cos); ``texts``: each temporary's expression as the printer prints it."""
    pairs: dict[sp.Expr, dict[str, sp.Symbol]] = {}
    for a in prog.temps:
        if isinstance(a.expr, (sp.sin, sp.cos)):
            pairs.setdefault(a.expr.args[0], {})[type(a.expr).__name__] = a.symbol
    lines, done = [], set()
    for a, text in zip(prog.temps, texts):
        if isinstance(a.expr, (sp.sin, sp.cos)):
            arg = a.expr.args[0]
            if arg in done:
                continue
            done.add(arg)
            got = pairs[arg]
            s_name = got["sin"].name if "sin" in got else "_"
            c_name = got["cos"].name if "cos" in got else "_"
            lines.append(f"{s_name}, {c_name} = sincos({printer.doprint(arg)})")
        else:
            lines.append(f"{a.symbol.name} = {text}")
    return lines


def _py_view(view: FunctionView, u: UnitView) -> None:
    if isinstance(view.fn, TemplateFunction):
        return
    prog = view.program
    assert prog is not None
    names = {p: f"p_{p.name}" for p in prog.parameters}
    printer = PythonPrinter(names)
    view.py_args = [s.name for s in prog.inputs] + [names[p] for p in prog.parameters]
    texts = [printer.doprint(a.expr) for a in prog.temps]
    lines = [f"{a.symbol.name} = {text}" for a, text in zip(prog.temps, texts)]
    entries = [printer.doprint(o.expr) for o in prog.outputs]
    ret = "return (" + ", ".join(entries) + ("," if len(entries) == 1 else "") + ")"
    view.py_lines = lines + [ret]
    view.py_np_lines = _numpy_lines(prog, printer, texts) + [ret]
    arrays = [a for a in view.outputs if a.name != "status"] if view.guarded else view.outputs
    if view.guarded:
        arrays = [*arrays, Array(GUARD, (1,), "")]
    shapes = [() if view.returns_scalar or a.name == GUARD and view.guarded else a.shape
              for a in arrays]
    view.py_arrays = list(arrays)
    view.py_shapes = repr(tuple(shapes))
    view.py_shape_list = [repr(tuple(s)) for s in shapes]
    offsets, k = [], 0
    for a in arrays:
        offsets.append(k)
        k += a.size
    view.py_offsets = offsets


def function_views(unit: Unit, options: Options, u: UnitView,
                   programs: dict[str, Program] | None = None,
                   choice: dict[str, int] | None = None,
                   progress: Progress | None = None,
                   dags: dict | None = None) -> list[FunctionView]:
    """Lowered and printed functions, callees first; ``programs`` caches lowerings, ``dags``
    the DAG of each function family (:func:`.straightline.lower`)."""
    params = tuple(unit.parameters) if unit.runtime_params else ()
    programs = {} if programs is None else programs
    dags = {} if dags is None else dags
    progress = progress or Progress.quiet()
    views = []
    for fn in unit.functions:
        if isinstance(fn, ExprFunction):
            if fn.name not in programs:
                with progress.step(f"simplifying {fn.name} (cse, sharing)"):
                    programs[fn.name] = lower(lowered(fn), params, options, choice, dags)
            prog = programs[fn.name]
            v = FunctionView(fn, fn.name, fn.doc, fn.inputs, fn.result_arrays,
                             program=prog, ops=prog.ops, libm=prog.functions_used,
                             temporaries=len(prog.temps))
        else:
            v = FunctionView(fn, fn.name, fn.doc, fn.inputs, fn.outputs)
        views.append(v)
    order = _callees_first(views)
    for v in order:
        if u.lang == "c":
            _c_view(v, u)
        else:
            _py_view(v, u)
    return order


LIBM = ("sin", "cos", "sqrt", "fabs", "atan2")


def libm_calls(text: str, names: Sequence[str] = LIBM) -> set[str]:
    """The math functions a C text calls (``sinf`` counts as ``sinf``)."""
    pattern = r"\b(" + "|".join(names) + r")(f?)\("
    return {m.group(1) + m.group(2) for m in re.finditer(pattern, text)}


def stack_figures(texts: dict[str, tuple[str, str]], u: UnitView
                  ) -> dict[str, footprint.StackFigure]:
    """The header's stack figures (derive.codegen.footprint) from each C function's emitted
    text, name -> (signature, body), names with the unit's prefix."""
    sizes = {f"{u.upper}_{k}": v for k, v in u.sizes.items()}
    names = set(texts)
    frames = {name: footprint.frame(name, footprint.signature_params(sig), body, sizes,
                                    u.scalar, u.prefix, names)
              for name, (sig, body) in texts.items()}
    return footprint.figures(frames)


def _sincos_texts(definition: str, prefix: str) -> dict[str, tuple[str, str]]:
    """The --trig poly functions' (signature, body) texts, by name."""
    out = {}
    for name, ret in (("sincos", f"{prefix}_sincos_pair"), ("sincos2", "void")):
        m = re.search(rf"^({ret} {prefix}_{name}\(.*?\))\n\{{\n(.*?)\n\}}$",
                      definition, re.M | re.S)
        if m is None and name == "sincos":
            raise ValueError("the --trig poly sincos definition has an unexpected form")
        if m is not None:
            out[f"{prefix}_{name}"] = (m.group(1), m.group(2))
    return out


def _callees_first(views: list[FunctionView]) -> list[FunctionView]:
    by_name = {v.name: v for v in views}
    done: list[FunctionView] = []
    state: dict[str, int] = {}

    def visit(v: FunctionView) -> None:
        if state.get(v.name) == 2:
            return
        if state.get(v.name) == 1:
            raise ValueError(f"template functions call each other in a cycle at {v.name}")
        state[v.name] = 1
        if isinstance(v.fn, TemplateFunction):
            for r in v.fn.requires:
                if r not in by_name:
                    raise ValueError(f"{v.name} requires {r}, which is not in the unit")
                visit(by_name[r])
        state[v.name] = 2
        done.append(v)

    for v in views:
        visit(v)
    return done


# the options every template is compiled with (they are part of the compiled code's cache key)
_ENV_OPTIONS = {"keep_trailing_newline": True, "trim_blocks": True, "lstrip_blocks": True,
                "autoescape": False}


class _BytecodeCache(jinja2.FileSystemBytecodeCache):
    """jinja2's cache of compiled templates in a private directory of the user's (jinja2
    makes it mode 0700 and refuses one owned by another user): compiling every template
    costs about 0.2 CPU s per process, loading them compiled about 0.01 s. A template's
    entry is keyed by its name, file and a checksum of its source; the file names carry
    jinja2's and Python's versions and the options above, so a stale entry is never used.
    The cache is only ever an accelerator: when it cannot be read or written, templates are
    compiled as without it."""

    def load_bytecode(self, bucket: jinja2.bccache.Bucket) -> None:
        try:
            super().load_bytecode(bucket)
        except (OSError, EOFError, ValueError):
            bucket.reset()

    def dump_bytecode(self, bucket: jinja2.bccache.Bucket) -> None:
        try:
            super().dump_bytecode(bucket)
        except OSError:
            pass


def _bytecode_cache() -> jinja2.BytecodeCache | None:
    import hashlib
    import sys
    tag = hashlib.sha1(repr((jinja2.__version__, sys.version, sorted(_ENV_OPTIONS.items())))
                       .encode()).hexdigest()[:16]
    try:
        return _BytecodeCache(pattern=f"__derive_{tag}_%s.cache")
    except (OSError, RuntimeError):          # no safe directory for it: compile every time
        return None


_ENVIRONMENTS: dict[tuple[str, ...], jinja2.Environment] = {}


def environment(template_dirs: Sequence[pathlib.Path] = ()) -> jinja2.Environment:
    """The template environment for ``template_dirs`` (searched before ``templates/``), one
    per process and directories: it keeps the templates it has compiled (a template whose
    file changes is compiled again), so a run over many specs compiles each once."""
    dirs = tuple(str(p) for p in (*template_dirs, TEMPLATES))
    env = _ENVIRONMENTS.get(dirs)
    if env is None:
        env = _ENVIRONMENTS[dirs] = _new_environment(dirs)
    return env


def _new_environment(dirs: tuple[str, ...]) -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(list(dirs)),
                             undefined=jinja2.StrictUndefined,
                             bytecode_cache=_bytecode_cache(), **_ENV_OPTIONS)
    env.filters["split_lines"] = lambda text: text.split("\n")
    # text from inputs (paths, link and joint names, docs built from them): inert in a C
    # comment or a Python docstring (derive.codegen.escape)
    env.filters["c_comment"] = c_comment
    env.filters["py_doc"] = py_doc
    env.filters["repr17"] = lambda x: double_literal(_literal_value(x))
    env.filters["suffix"] = lambda text, s: f"{text}{s}"
    env.filters["prefix"] = lambda text, s: f"{s}{text}"
    # a C parameter may be a Python keyword (lambda): Python spells it with a trailing _
    env.filters["pyname"] = lambda text: f"{text}_" if keyword.iskeyword(text) else text
    return env


def _unit_view(unit: Unit, options: Options, lang: str) -> UnitView:
    return UnitView(prefix=unit.name, upper=unit.name.upper(), sizes=dict(unit.sizes),
                    scalar=options.scalar if lang == "c" else "double", lang=lang,
                    runtime_params=unit.runtime_params,
                    trig=options.trig if lang == "c" else "libm")


def emit(unit: Unit, options: Options = Options(), languages: Sequence[str] = ("c", "python"),
         template_dirs: Sequence[pathlib.Path] = (), cache: dict | None = None,
         progress: Progress | None = None) -> dict[str, str]:
    """Every file of ``<unit.name>/`` as text, rendered in memory.

    ``cache`` (an empty dict, reused across calls for the same unit) keeps lowerings and
    self-test references, so a float build after a double one costs only the printing.
    ``progress`` times the stages: lowering each function, printing, the references."""
    progress = progress or Progress.quiet()
    # the unit decides: a spec without parameters has nothing to pass at run time
    options = dataclasses.replace(options, runtime_params=unit.runtime_params)
    for lang in languages:
        if lang not in ("c", "python"):
            raise ValueError(f"unknown language {lang!r} (c, python)")
    env = environment(template_dirs)
    spec_path = _repo_relative(unit.spec_path)
    params = [(p.name, double_literal(unit.parameters[p])) for p in unit.parameters]

    built: dict[str, tuple] = {}
    cache = {} if cache is None else cache
    programs: dict[str, Program] = cache.setdefault(
        ("programs", options.trig_sums, options.cse), {})

    def language_view(lang: str) -> tuple:
        """What every template of ``lang`` shares (computed once, for the header, the
        source and the self-test alike): the unit and function views, the template
        functions' macro modules, the libm functions, the --trig poly constants and the
        stack figures."""
        u = _unit_view(unit, options, lang)
        views = function_views(unit, options, u, programs,
                               cache.setdefault("cse_choice", {}), progress,
                               cache.setdefault(("dags", options.trig_sums, options.cse),
                                                {}))
        u.functions = {v.name: v for v in views}
        macros = {v.name: env.get_template(f"{lang}/{v.fn.macro}.jinja").module
                  for v in views if v.is_template}
        libm = sorted({u.math(f) for v in views for f in v.libm})
        sincos = None
        if u.trig == "poly" and uses_sincos(views):
            sincos = {"constants": trig_poly.CONSTANTS[u.scalar],
                      "x_max": f"{trig_poly.X_MAX:g}", "error_ulp": f"{trig_poly.ERROR_ULP:g}",
                      "pairs": any(v.sincos2 for v in views)}
        stack: dict[str, footprint.StackFigure] = {}
        if lang == "c":
            bodies = {v.name: macros[v.name].body(v.fn, u) for v in views if v.is_template}
            libm = sorted(set(libm) | {m for b in bodies.values() for m in libm_calls(b)})
            texts = {f"{u.prefix}_{v.name}": (
                (macros[v.name].signature(v.fn, u), bodies[v.name]) if v.is_template
                else (v.c_signature, "\n".join(v.c_lines))) for v in views}
            if sincos:
                texts.update(_sincos_texts(
                    env.get_template("c/sincos.jinja").module.definition(
                        u, sincos["constants"], sincos["x_max"], sincos["error_ulp"],
                        sincos["pairs"]), u.prefix))
            stack = stack_figures(texts, u)
        return u, views, macros, libm, sincos, stack

    def render(lang: str, template: str, **extra: Any) -> str:
        if lang not in built:
            built[lang] = language_view(lang)
        u, views, macros, libm, sincos, stack = built[lang]
        with progress.step(f"printing {template.split('/')[-1].split('.')[0]} ({u.lang}, "
                           f"{u.scalar})"):
            return env.get_template(template).render(
                unit=unit, u=u, functions=views, options=options, spec_path=spec_path,
                params=params, macros=macros, template=template, libm=libm, sincos=sincos,
                libm_sincos=any(v.libm_sincos for v in views),
                status_codes=CODES, stack=stack, save_area=footprint.SAVE_AREA,
                pointer_bytes=footprint.POINTER, stack_title=footprint.HEADER_TITLE,
                contract=contract_notes(u.upper + "_" if lang == "c" else ""),
                scalar_bytes=footprint.SLOT[u.scalar],
                width=max((len(unit.name) + 1 + len(v.name) for v in views), default=0),
                **extra)

    files: dict[str, str] = {}
    if "c" in languages:
        files[f"{unit.name}.h"] = render("c", "c/header.h.jinja")
        files[f"{unit.name}.c"] = render("c", "c/source.c.jinja")
        if "cases" not in cache:
            # from the symbolic model alone: the emitted code is never run here
            with progress.step("self-test reference values (mpmath, 30 digits)"):
                cache["cases"] = reference_cases(unit)
        files[f"test_{unit.name}.c"] = render(
            "c", "c/selftest.c.jinja", cases=cache["cases"],
            tolerance=SELFTEST_TOLERANCE[options.scalar])
    if "python" in languages:
        files[f"{unit.name}.py"] = render("python", "python/module.py.jinja")
    return files
