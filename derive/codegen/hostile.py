"""The hostile-input harness (``make test-hostile``): the status contract under sanitizers.

For one generated directory ``<dir>/<name>.h, <name>.c`` it writes a C driver that calls every
function the header declares ``calls`` times with random inputs (uniform in +-3, with some
entries 1e300, -0.0 or denormal), exactly singular joint values (the ``= 0 at qJ = x``
configurations of the self-test), and NaN or +-inf in one random slot (by-value ones
included), and for closed chains the self-test's exact gain singularities (every theta and phi
entry, ``gain singularity ... at theta = (...), phi = (...)``), builds it with
``-fsanitize=address,undefined -fno-sanitize-recover=all`` and runs it. It asserts
derive.codegen.status's contract:

* an ``int`` function given a non-finite input returns NONFINITE;
* at a closed chain's exact gain singularity (det K* = 0) every function of theta and phi
  that decides the rank of K* fails: ``int`` ones do not return OK, ``kstar_rcond`` returns 0;
* an ``int`` function that returns OK leaves every output finite, and never returns a code
  outside the contract;
* a ``void`` or value function given moderate finite inputs (|x| <= 3) returns finite
  outputs.

The prototypes are read from the header (one per line, as the templates write them), so the
harness tests what a firmware build sees.
"""
from __future__ import annotations

import pathlib
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass

from derive.codegen import status

SANITIZE = ("-fsanitize=address,undefined", "-fno-sanitize-recover=all")
# clang 14 at -O1 with -fsanitize=undefined spends minutes on each generated file (70 s of
# CPU on planar3r.c, 0.5 s at -O0); the instrumentation is the same at -O0
OPT = {"gcc": "-O1", "clang": "-O0"}
_PROTO = re.compile(r"^(int|void|double|float) (\w+)\((.*)\);$", re.M)
_DEFINE = re.compile(r"^#define (\w+) (\d+)\b", re.M)


@dataclass(frozen=True)
class Param:
    name: str
    kind: str            # "in", "out", "scalar", "int", "params"
    size: int = 1


@dataclass(frozen=True)
class Prototype:
    ret: str
    name: str
    params: tuple[Param, ...]


def prototypes(header: str) -> list[Prototype]:
    defines = {k: int(v) for k, v in _DEFINE.findall(header)}

    def size(extent: str) -> int:
        expr = re.sub(r"\b[A-Z]\w*\b", lambda m: str(defines[m.group()]), extent)
        if not re.fullmatch(r"[0-9 *+]+", expr):
            raise ValueError(f"extent {extent!r}")
        return int(eval(expr, {"__builtins__": {}}))     # digits, * and +

    out = []
    for ret, name, args in _PROTO.findall(header):
        params = []
        for arg in (a.strip() for a in args.split(",")):
            if arg.endswith("*p"):
                params.append(Param("p", "params"))
                continue
            m = re.fullmatch(r"(const )?(double|float|int) (\w+)(?:\[(.+)\])?", arg)
            if m is None:
                raise ValueError(f"{name}: cannot read parameter {arg!r}")
            const, ctype, pname, extent = m.groups()
            if extent is None:
                params.append(Param(pname, "int" if ctype == "int" else "scalar"))
            else:
                params.append(Param(pname, "in" if const else "out", size(extent)))
        out.append(Prototype(ret, name, tuple(params)))
    return out


def singular_joints(selftest: str) -> list[tuple[int, float]]:
    """(joint index, value) of the self-test's exact singular configurations."""
    return [(int(j) - 1, float(x)) for j, x in
            re.findall(r"= 0 at q(\d+) = ([-+0-9.eE]+) \*/", selftest)]


def gain_singularities(selftest: str) -> list[tuple[list[float], list[float]]]:
    """(theta, phi) of a closed chain self-test's exact gain singularities."""
    return [([float(x) for x in t.split(",")], [float(x) for x in p.split(",")])
            for t, p in re.findall(r"gain singularity .* = 0 at theta = \(([^)]*)\), "
                                   r"phi = \(([^)]*)\) \*/", selftest)]


# functions of theta and phi that do not decide the rank of K* (expression functions)
_NOT_RANK = ("_constraints", "_K", "_Kstar", "_jacobian", "_jacobian_passive",
             "_output_point", "_output_rotation")


def driver(name: str, protos: list[Prototype], scalar: str, singular: list[tuple[int, float]],
           calls: int, inout: dict[str, set[str]],
           gain: list[tuple[list[float], list[float]]] = ()) -> str:
    """C source of the harness for one unit."""
    upper = name.upper()
    s = scalar
    lines = [
        f'#include "{name}.h"', "#include <float.h>", "#include <math.h>", "#include <stdio.h>",
        "#include <stdlib.h>", "",
        "static unsigned long long state = 88172645463325252ULL;",
        "static double uniform(void)",
        "{",
        "    state ^= state << 13;", "    state ^= state >> 7;", "    state ^= state << 17;",
        "    return (double)(state >> 11) * (1.0 / 9007199254740992.0);",
        "}",
        f"static {s} entry(void)",
        "{",
        "    const double u = uniform();",
        f"    if (u < 0.01) return ({s})1e300;",
        f"    if (u < 0.02) return ({s})-0.0;",
        f"    if (u < 0.03) return ({s})(DBL_MIN / 4);",
        f"    return ({s})(6.0 * uniform() - 3.0);",
        "}",
        f"static {s} poison(void)",
        "{",
        "    const double u = uniform();",
        f"    return u < 0.34 ? ({s})NAN : (u < 0.67 ? ({s})INFINITY : ({s})-INFINITY);",
        "}",
        f"static int finite_all(const {s} *x, int n)",
        "{",
        "    int i;",
        "    for (i = 0; i < n; ++i) {",
        "        if (!isfinite(x[i])) return 0;",
        "    }",
        "    return 1;",
        "}",
        f"static int moderate_all(const {s} *x, int n)",
        "{",
        "    int i;",
        "    for (i = 0; i < n; ++i) {",
        "        if (!(fabs((double)x[i]) <= 3.0)) return 0;",
        "    }",
        "    return 1;",
        "}",
        "static int failures = 0;",
        "static void fail(const char *fn, const char *what, long call)",
        "{",
        '    printf("FAIL %s call %ld: %s\\n", fn, call, what);',
        "    if (++failures > 20) exit(1);",
        "}",
        "",
        "int main(void)",
        "{",
        "    long call;",
        "    int k;",
    ]
    sing = ", ".join(f"{{{j}, {x!r}}}" for j, x in singular) or "{0, 0.0}"
    lines.append(f"    static const double singular[][2] = {{{sing}}};")
    lines.append(f"    const int n_singular = {len(singular)};")
    lines.append("    (void)singular;")
    lines.append("    (void)n_singular;")
    if gain:
        rows = lambda k: ", ".join("{" + ", ".join(repr(x) for x in g[k]) + "}" for g in gain)
        lines.append(f"    static const double gain_theta[][{len(gain[0][0])}] = {{{rows(0)}}};")
        lines.append(f"    static const double gain_phi[][{len(gain[0][1])}] = {{{rows(1)}}};")
    for p in protos:
        body = [f"    /* {p.name} */", "    for (call = 0; call < %d; ++call) {" % calls]
        ind = "        "
        args = []
        ins = [a for a in p.params if a.kind in ("in", "scalar")]
        body.append(f"{ind}int bad = 0;")
        body.append(f"{ind}int poisoned = -1;")
        body.append(f"{ind}int moderate = 1;")
        body.append(f"{ind}int at_gain = 0;")
        for a in p.params:
            if a.kind in ("in", "out"):
                body.append(f"{ind}{s} {a.name}[{a.size}];")
            elif a.kind == "scalar":
                body.append(f"{ind}{s} {a.name};")
            elif a.kind == "int":
                body.append(f"{ind}int {a.name} = (int)(uniform() * 7.0) - 2;")
        for a in p.params:
            if a.kind == "in":
                body.append(f"{ind}for (k = 0; k < {a.size}; ++k) {a.name}[k] = entry();")
            elif a.kind == "scalar":
                body.append(f"{ind}{a.name} = ({s})(0.5 * uniform());")
            elif a.kind == "out":
                body.append(f"{ind}for (k = 0; k < {a.size}; ++k) {a.name}[k] = ({s})7.0;")
        if any(a.name == "q" for a in ins) and singular:
            body.append(f"{ind}if (n_singular && uniform() < 0.3) {{")
            body.append(f"{ind}    const int c = (int)(uniform() * n_singular) % n_singular;")
            body.append(f"{ind}    q[(int)singular[c][0]] = ({s})singular[c][1];")
            body.append(f"{ind}}}")
        names = {a.name: a for a in p.params}
        rank = gain and "theta" in names and "phi" in names and p.ret != "void" \
            and not p.name.endswith(_NOT_RANK)
        if rank:
            body.append(f"{ind}if (uniform() < 0.3) {{")
            body.append(f"{ind}    const int c = (int)(uniform() * {len(gain)}) % {len(gain)};")
            body.append(f"{ind}    for (k = 0; k < {names['theta'].size}; ++k) "
                        f"theta[k] = ({s})gain_theta[c][k];")
            body.append(f"{ind}    for (k = 0; k < {names['phi'].size}; ++k) "
                        f"phi[k] = ({s})gain_phi[c][k];")
            body.append(f"{ind}    at_gain = 1;")
            body.append(f"{ind}}}")
        if ins:
            body.append(f"{ind}if (uniform() < 0.25) {{")
            body.append(f"{ind}    poisoned = (int)(uniform() * {len(ins)}) % {len(ins)};")
            for i, a in enumerate(ins):
                target = f"{a.name}[(int)(uniform() * {a.size}) % {a.size}]" \
                    if a.kind == "in" else a.name
                body.append(f"{ind}    if (poisoned == {i}) {target} = poison();")
            body.append(f"{ind}}}")
        for a in ins:
            ref = a.name if a.kind == "in" else f"&{a.name}"
            body.append(f"{ind}moderate &= moderate_all({ref}, {a.size});")
        for a in p.params:
            if a.kind == "params":
                args.append(f"&{name}_default_params")
            else:
                args.append(a.name)
        call = f"{upper.lower()}_{p.name[len(name) + 1:]}" if False else p.name
        outs = [a for a in p.params if a.kind == "out"]
        if p.ret == "int":
            body.append(f"{ind}{{")
            body.append(f"{ind}    const int st = {call}({', '.join(args)});")
            body.append(f"{ind}    if (poisoned >= 0 && st != {upper}_NONFINITE) fail(\"{p.name}\", "
                        f"\"non-finite input without {upper}_NONFINITE\", call);")
            body.append(f"{ind}    if (st < {upper}_OK || st > {upper}_BAD_ARGUMENT) fail(\"{p.name}\", "
                        "\"status outside the contract\", call);")
            if rank:
                body.append(f"{ind}    if (at_gain && poisoned < 0 && st == {upper}_OK) "
                            f"fail(\"{p.name}\", \"status OK at an exact gain singularity\", "
                            "call);")
            for a in outs:
                body.append(f"{ind}    if (st == {upper}_OK && !finite_all({a.name}, {a.size})) "
                            f"fail(\"{p.name}\", \"status OK with a non-finite {a.name}\", "
                            "call);")
            body.append(f"{ind}}}")
        else:
            res = f"{ind}{{\n{ind}    const {s} r[1] = {{{call}({', '.join(args)})}};\n" \
                if p.ret in ("double", "float") else f"{ind}{call}({', '.join(args)});\n{ind}{{\n"
            body.append(res.rstrip("\n"))
            if rank:
                body.append(f"{ind}    if (at_gain && poisoned < 0 && r[0] != 0) "
                            f"fail(\"{p.name}\", \"non-zero value at an exact gain "
                            "singularity\", call);")
            checks = [("r", 1)] if p.ret in ("double", "float") else []
            checks += [(a.name, a.size) for a in outs]
            for arr, n in checks:
                body.append(f"{ind}    if (poisoned < 0 && moderate && !finite_all({arr}, {n})) "
                            f"fail(\"{p.name}\", \"finite inputs, non-finite {arr}\", call);")
            body.append(f"{ind}}}")
        body.append(f"{ind}(void)bad;")
        body.append(f"{ind}(void)at_gain;")
        body.append("    }")
        lines += body
    lines += [
        f'    printf("hostile {name}: {len(protos)} functions x {calls} calls, %d failures\\n", '
        "failures);",
        "    return failures != 0;",
        "}",
        "",
    ]
    return "\n".join(lines)


def compilers() -> tuple[list[str], list[str]]:
    """(available, missing) of gcc and clang."""
    have = [cc for cc in ("gcc", "clang") if shutil.which(cc)]
    return have, [cc for cc in ("gcc", "clang") if cc not in have]


def run(directory: pathlib.Path, calls: int, cc: str, work: pathlib.Path,
        opt: str | None = None) -> tuple[bool, str]:
    """Build the harness for one generated directory with ``cc`` (at ``opt``, default
    :data:`OPT`) and run it."""
    name = directory.name
    header = (directory / f"{name}.h").read_text(encoding="utf-8")
    selftest_path = directory / f"test_{name}.c"
    selftest = selftest_path.read_text(encoding="utf-8") if selftest_path.exists() else ""
    scalar = "float" if re.search(r"^ \* scalar: float", header, re.M) else "double"
    src = driver(name, prototypes(header), scalar, singular_joints(selftest), calls, {},
                 gain_singularities(selftest))
    work.mkdir(parents=True, exist_ok=True)
    (work / f"hostile_{name}.c").write_text(src, encoding="utf-8")
    exe = work / f"hostile_{name}_{cc}"
    cmd = [cc, "-std=c99", opt or OPT.get(cc, "-O0"), "-g", *SANITIZE, "-I", str(directory),
           str(work / f"hostile_{name}.c"), str(directory / f"{name}.c"), "-o", str(exe), "-lm"]
    build = subprocess.run(cmd, capture_output=True, text=True)
    if build.returncode != 0:
        return False, f"{cc} failed: {(build.stdout + build.stderr)[:2000]}"
    res = subprocess.run([str(exe)], capture_output=True, text=True,
                         env={"ASAN_OPTIONS": "detect_leaks=0", "PATH": "/usr/bin:/bin"})
    return res.returncode == 0, (res.stdout + res.stderr).strip()[-3000:]


def main(argv: list[str] | None = None) -> int:
    """``python -m derive.codegen.hostile DIR... [--calls N] [--jobs J]`` (the Makefile's
    entry point; not a derive subcommand, so no argparse here). Each (directory, compiler)
    pair is one build and one run; J of them at a time (default 2)."""
    import tempfile
    import time
    from concurrent.futures import ThreadPoolExecutor
    args = list(sys.argv[1:] if argv is None else argv)
    options = {"--calls": 10_000, "--jobs": 2}
    for flag in options:
        if flag in args:
            k = args.index(flag)
            options[flag] = int(args[k + 1])
            del args[k:k + 2]
    calls, jobs = options["--calls"], options["--jobs"]
    dirs = [pathlib.Path(a) for a in args]
    if not dirs:
        print("usage: python -m derive.codegen.hostile generated/<name>... [--calls N] "
              "[--jobs J]")
        return 2
    have, missing = compilers()
    if not have:
        print("test-hostile: skipped: no C compiler (gcc or clang) found")
        return 0
    for cc in missing:
        print(f"test-hostile: {cc} skipped: `{cc}` is not installed")
    start = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        def one(job: tuple[pathlib.Path, str]) -> tuple[bool, str, float]:
            d, cc = job
            t = time.monotonic()
            good, text = run(d, calls, cc, pathlib.Path(tmp) / cc)
            return good, text, time.monotonic() - t

        pairs = [(d, cc) for d in dirs for cc in have]
        with ThreadPoolExecutor(max(1, jobs)) as pool:
            results = list(pool.map(one, pairs))
    ok = True
    for (d, cc), (good, text, seconds) in zip(pairs, results):
        print(f"{cc}: {text.splitlines()[-1] if text else d.name} ({seconds:.0f} s)")
        if not good:
            print(text)
            ok = False
    bad = sum(not good for good, _, _ in results)
    print(f"test-hostile: {len(pairs) - bad} of {len(pairs)} builds kept the contract "
          f"({', '.join(have)}; {time.monotonic() - start:.0f} s)")
    return 0 if ok else 1


assert status.OK == 0   # the driver tests the header's macros, which come from status.CODES

if __name__ == "__main__":
    sys.exit(main())
