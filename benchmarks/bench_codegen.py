"""Benchmark (not a test): emitted C and Python against casadi and sympy baselines.

    python benchmarks/bench_codegen.py [--robots puma560,iiwa14] [--repeats 15]

For each robot the geometric Jacobian (base frame, tool origin) is emitted four ways and each
is compiled with the same compiler and flags (``-O2 -std=c99``) into its own translation unit
of one timing executable, called through a function pointer:

* derive: our emitted ``<name>_jacobian`` (sin/cos sums by identities; and, for comparison,
  the ``trig_sums="call"`` variant with one libm call per sum, and ``--trig poly``, each
  joint's sin and cos from derive's own inline sincos instead of libm);
* casadi strong: ``casadi.CodeGenerator`` output for casadi's strongest construction, SX DH
  A-matrices entry by entry with the structural zeros left out and the geometric columns
  z_i x (p_e - p_i), z_i written directly (:func:`strong_casadi_jacobian`);
* casadi (AD): the same generator on an SX Jacobian by AD of the FK for the linear rows, the
  joint axes for the angular rows;
* sympy cse: the textbook Jacobian from sympy DH matrix products, ``sympy.cse`` + ``ccode``;
* sympy simplify + cse (PUMA only; slow to derive): each entry ``sympy.simplify``-ed first.

Each timing is the median over ``--repeats`` runs of the mean over 2^16 calls cycling through
1024 random configurations. With valgrind present, callgrind instruction counts per call are
printed too, for gcc and for clang, with their ratios to casadi (repeatable where wall-clock
times are not: the figures the README quotes), and how many of them run in libm (sin, cos,
sincos; the rest is the function's own code and the timing loop's, about 20). Python: the
emitted module per call (one configuration) and batched (10^4 configurations per call).
"""
from __future__ import annotations

import argparse
import dataclasses
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time
import timeit

import numpy as np
import sympy as sp

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from derive.codegen.build import build_unit  # noqa: E402
from derive.codegen.oracles.serial import CasadiChain  # noqa: E402
from derive.codegen.emit import emit  # noqa: E402
from derive.codegen.options import Options  # noqa: E402
from derive.codegen.straightline import lower  # noqa: E402
from derive.spec.load import load_spec  # noqa: E402

CONFIGS = 1024
CALLS = 1 << 16
CFLAGS = ["-O2", "-std=c99"]


# -- baselines -------------------------------------------------------------------------------
def textbook_jacobian(spec) -> tuple[sp.Matrix, list[sp.Symbol]]:
    """J from sympy DH matrices: v_i = z_i x (p - p_i), w_i = z_i; nothing simplified."""
    q = list(spec.q)
    params = spec.parameter_values()

    def num(e):
        return sp.sympify(e).xreplace(params)

    def rz(t):
        return sp.Matrix([[sp.cos(t), -sp.sin(t), 0, 0], [sp.sin(t), sp.cos(t), 0, 0],
                          [0, 0, 1, 0], [0, 0, 0, 1]])

    def rx(t):
        return sp.Matrix([[1, 0, 0, 0], [0, sp.cos(t), -sp.sin(t), 0],
                          [0, sp.sin(t), sp.cos(t), 0], [0, 0, 0, 1]])

    def tr(x, y, z):
        return sp.Matrix([[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]])

    T = sp.eye(4)
    axes = []
    for i, j in enumerate(spec.joints):
        var = num(j.offset) + (-q[i] if j.flip else q[i])
        theta, d = (var, num(j.d)) if j.type == "revolute" else (num(j.theta), var)
        a, alpha = num(j.a), num(j.alpha)
        if spec.convention == "standard":
            before, A = T, rz(theta) * tr(0, 0, d) * tr(a, 0, 0) * rx(alpha)
        else:
            before = T * rx(alpha) * tr(a, 0, 0)
            A = rx(alpha) * tr(a, 0, 0) * rz(theta) * tr(0, 0, d)
        axes.append((j.type, before[:3, 2], before[:3, 3]))
        T = T * A
    if spec.tool is not None:
        x, y, z = (num(v) for v in spec.tool.xyz)
        T = T * tr(x, y, z)       # the benchmark robots' tools are pure translations
    p = T[:3, 3]
    cols = []
    for jtype, z, o in axes:
        if jtype == "revolute":
            cols.append(sp.Matrix.vstack(z.cross(p - o), z))
        else:
            cols.append(sp.Matrix.vstack(z, sp.zeros(3, 1)))
    return sp.Matrix.hstack(*cols), q


def sympy_c(name: str, J: sp.Matrix, q: list[sp.Symbol]) -> tuple[str, int]:
    """``sympy.cse`` + ``ccode`` as a C function; returns (source, sympy count_ops)."""
    reps, (flat,) = sp.cse([J.reshape(len(J), 1)], order="none")
    subs = {s: sp.Symbol(f"q[{i}]") for i, s in enumerate(q)}
    lines = [f"void {name}(const double *q, double *J)", "{"]
    for s, e in reps:
        lines.append(f"    const double {s} = {sp.ccode(e.xreplace(subs))};")
    for k, e in enumerate(flat):
        lines.append(f"    J[{k}] = {sp.ccode(e.xreplace(subs))};")
    lines.append("}")
    ops = sum(sp.count_ops(e) for _, e in reps) + sum(sp.count_ops(e) for e in flat)
    return "#include <math.h>\n" + "\n".join(lines) + "\n", int(ops)


def strong_casadi_jacobian(spec, x):
    """casadi's strongest construction of J, as a speed-minded casadi user writes it: SX DH
    A-matrices built entry by entry with the structural zeros and ones left out (no
    multiplications by 0 or 1 ever reach the graph), chained, then the geometric columns
    z_i x (p_e - p_i) and z_i directly; no AD."""
    import casadi as ca
    params = spec.parameter_values()

    def num(e) -> float:
        return float(sp.sympify(e).xreplace(params))

    def mul(a, b):
        if isinstance(a, float) and a == 0.0 or isinstance(b, float) and b == 0.0:
            return 0.0
        if isinstance(a, float) and a == 1.0:
            return b
        if isinstance(b, float) and b == 1.0:
            return a
        return a * b

    def add(terms):
        terms = [t for t in terms if not (isinstance(t, float) and t == 0.0)]
        if not terms:
            return 0.0
        out = terms[0]
        for t in terms[1:]:
            out = out + t
        return out

    def matmul(A, B):
        return [[add([mul(A[i][k], B[k][j]) for k in range(4)]) for j in range(4)]
                for i in range(4)]

    def trig(t):
        if isinstance(t, float):
            return float(np.cos(t)), float(np.sin(t))
        return ca.cos(t), ca.sin(t)

    def clean(v: float) -> float:       # cos(pi/2) is 6e-17: a structural zero
        return 0.0 if abs(v) < 1e-15 else (1.0 if abs(v - 1) < 1e-15 else
                                           (-1.0 if abs(v + 1) < 1e-15 else v))

    def dh(theta, d, a, alpha, modified: bool):
        ct, st = trig(theta)
        ca_, sa = (clean(float(np.cos(alpha))), clean(float(np.sin(alpha))))
        if isinstance(ct, float):
            ct, st = clean(ct), clean(st)
        if not modified:   # Rz(theta) Tz(d) Tx(a) Rx(alpha)
            return [[ct, mul(-1.0, mul(st, ca_)), mul(st, sa), mul(a, ct)],
                    [st, mul(ct, ca_), mul(-1.0, mul(ct, sa)), mul(a, st)],
                    [0.0, sa, ca_, d], [0.0, 0.0, 0.0, 1.0]]
        # Rx(alpha) Tx(a) Rz(theta) Tz(d)
        return [[ct, mul(-1.0, st), 0.0, a],
                [mul(st, ca_), mul(ct, ca_), -sa, mul(-1.0, mul(sa, d))],
                [mul(st, sa), mul(ct, sa), ca_, mul(ca_, d)], [0.0, 0.0, 0.0, 1.0]]

    T = [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]
    axes = []
    for i, j in enumerate(spec.joints):
        qi = -x[i] if j.flip else x[i]
        off = num(j.offset)
        var = qi + off if off != 0.0 else qi
        theta, d = (var, num(j.d)) if j.type == "revolute" else (num(j.theta), var)
        a, alpha = num(j.a), num(j.alpha)
        modified = spec.convention != "standard"
        if modified:     # the joint axis is z after Rx(alpha) Tx(a)
            pre = matmul(T, dh(0.0, 0.0, a, alpha, True))
            axes.append((j.type, [pre[r][2] for r in range(3)], [pre[r][3] for r in range(3)]))
        else:
            axes.append((j.type, [T[r][2] for r in range(3)], [T[r][3] for r in range(3)]))
        T = matmul(T, dh(theta, d, a, alpha, modified))
    if spec.tool is not None:
        tx, ty, tz = (num(v) for v in spec.tool.xyz)
        T = matmul(T, [[1.0, 0.0, 0.0, tx], [0.0, 1.0, 0.0, ty], [0.0, 0.0, 1.0, tz],
                       [0.0, 0.0, 0.0, 1.0]])
    p = [T[r][3] for r in range(3)]
    cols = []
    for jtype, z, o in axes:
        if jtype == "revolute":
            r = [add([p[k], mul(-1.0, o[k])]) for k in range(3)]
            v = [add([mul(z[1], r[2]), mul(-1.0, mul(z[2], r[1]))]),
                 add([mul(z[2], r[0]), mul(-1.0, mul(z[0], r[2]))]),
                 add([mul(z[0], r[1]), mul(-1.0, mul(z[1], r[0]))])]
            cols.append(v + z)
        else:
            cols.append(z + [0.0, 0.0, 0.0])
    J = ca.SX.zeros(6, spec.n)
    for c, col in enumerate(cols):
        for r, e in enumerate(col):
            J[r, c] = e
    return J


def casadi_c(name: str, spec, out: pathlib.Path, strong: bool = False
             ) -> tuple[str, int, int, int]:
    import casadi as ca
    x = ca.SX.sym("q", spec.n)
    if strong:
        f = ca.Function(name, [x], [strong_casadi_jacobian(spec, x)])
        ad = ca.Function("ad", [x], [CasadiChain(spec).geometric_jacobian(x)])
        for qv in np.random.default_rng(1).uniform(-3, 3, (5, spec.n)):
            err = np.abs(np.array(f(qv)) - np.array(ad(qv))).max()
            if err > 1e-9:
                raise RuntimeError(f"casadi strong construction disagrees with AD: {err:g}")
    else:
        f = ca.Function(name, [x], [CasadiChain(spec).geometric_jacobian(x)])
    cg = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    cg.add(f)
    cg.generate(str(out) + "/")
    wrapper = (f"\nvoid {name}_call(const double *q, double *J)\n{{\n"
               f"    const casadi_real *arg[{max(f.sz_arg(), 1)}];\n"
               f"    casadi_real *res[{max(f.sz_res(), 1)}];\n"
               f"    casadi_int iw[{max(f.sz_iw(), 1)}];\n"
               f"    casadi_real w[{max(f.sz_w(), 1)}];\n"
               f"    arg[0] = q;\n    res[0] = J;\n    {name}(arg, res, iw, w, 0);\n}}\n")
    path = out / f"{name}.c"
    path.write_text(path.read_text() + wrapper)
    return path.name, f.n_instructions(), f.sz_w(), f.n_nodes()


# -- timing harness ----------------------------------------------------------------------------
HARNESS = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void (*jac_fn)(const double *q, double *J);
%(decls)s
static const char *names[] = {%(names)s};
static jac_fn fns[] = {%(fns)s};
static const int nfns = %(count)d;

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    static double qs[%(configs)d][%(n)d];
    static double J[6 * %(n)d];
    static double times[%(count)d][64];
    double sink = 0.0;
    unsigned long long s = 88172645463325252ULL;
    int repeats = argc > 1 ? atoi(argv[1]) : 15;
    int only = argc > 2 ? atoi(argv[2]) : -1;       /* callgrind: run one function */
    int calls = argc > 3 ? atoi(argv[3]) : %(calls)d;
    int i, k, f = 0, r;
    for (i = 0; i < %(configs)d; ++i)
        for (k = 0; k < %(n)d; ++k) {
            s ^= s << 13; s ^= s >> 7; s ^= s << 17;
            qs[i][k] = -3.0 + 6.0 * (double)(s >> 11) / 9007199254740992.0;
        }
    if (repeats > 64) repeats = 64;
    /* interleaved: round r times every function once, so load changes hit all alike, and
       starts at function r mod nfns, so no function always runs first */
    for (r = 0; r < repeats; ++r) {
        int k2;
        for (k2 = 0; k2 < nfns; ++k2) {
            double t0;
            f = (k2 + r) %% nfns;
            if (only >= 0 && f != only) continue;
            t0 = now();
            for (i = 0; i < calls; ++i) {
                fns[f](qs[i & %(mask)d], J);
                sink += J[i %% (6 * %(n)d)];
            }
            times[f][r] = (now() - t0) / calls * 1e9;
        }
    }
    for (f = 0; f < nfns; ++f) {
        if (only >= 0 && f != only) continue;
        qsort(times[f], (size_t)repeats, sizeof times[f][0], cmp);
        printf("%%s %%.2f\n", names[f], times[f][repeats / 2]);
    }
    fprintf(stderr, "sink %%g\n", sink);
    return 0;
}
"""


def build_harness(tmp: pathlib.Path, n: int, entries: list[tuple[str, str]],
                  sources: list[str], cc: str) -> pathlib.Path:
    decls = "\n".join(f"void {sym}(const double *q, double *J);" for _, sym in entries)
    text = HARNESS % {"decls": decls, "names": ", ".join(f'"{lbl}"' for lbl, _ in entries),
                      "fns": ", ".join(sym for _, sym in entries), "count": len(entries),
                      "configs": CONFIGS, "n": n, "calls": CALLS, "mask": CONFIGS - 1}
    (tmp / "harness.c").write_text(text)
    exe = tmp / f"bench_{cc}"
    objs = []
    for src in ["harness.c", *sources]:
        obj = tmp / (pathlib.Path(src).stem + f".{cc}.o")
        subprocess.run([cc, *CFLAGS, "-I", str(tmp), "-c", str(tmp / src), "-o", str(obj)],
                       check=True, cwd=tmp)
        objs.append(str(obj))
    subprocess.run([cc, *objs, "-o", str(exe), "-lm"], check=True, cwd=tmp)
    return exe


def _libm_self(profile: str) -> int:
    """The instructions a callgrind profile counts in libm's own functions (self cost: the
    inclusive cost line after each ``calls=`` is skipped)."""
    objects: dict[str, str] = {}
    current, skip, libm = "", False, 0
    for line in profile.splitlines():
        if line.startswith(("ob=", "cob=")):    # "(id) name" the first time, then "(id)"
            key, _, value = line.partition("=")
            ref, _, name = value.partition(" ")
            if name:
                objects[ref] = name
            if key == "ob":
                current = objects.get(ref, ref)
        elif line.startswith("calls="):
            skip = True
        elif line[:1].isdigit() or line[:1] in "+-*":
            costs = line.split()[1:]          # a missing cost is 0
            if not skip and costs and "/libm" in current:
                libm += int(costs[0])
            skip = False
    return libm


def callgrind_ir(exe: pathlib.Path, index: int, calls: int = 2000
                 ) -> tuple[float, float] | None:
    """Instructions per call of function ``index``, and how many of them run in libm (a run of
    2 calls subtracted from one of ``calls``)."""
    if not shutil.which("valgrind"):
        return None

    def total(k: int) -> tuple[int, int]:
        out = exe.parent / f"cg.{index}.{k}.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                        str(exe), "1", str(index), str(k)], check=True,
                       capture_output=True, cwd=exe.parent)
        everything = None
        for line in out.read_text().splitlines():
            if line.startswith("summary:") or line.startswith("totals:"):
                everything = int(line.split()[1])
        if everything is None:
            raise RuntimeError("no callgrind totals")
        return everything, _libm_self(out.read_text())
    (a, la), (b, lb) = total(calls), total(2)
    return (a - b) / (calls - 2), (la - lb) / (calls - 2)


# -- the benchmark -----------------------------------------------------------------------------
def bench_robot(name: str, repeats: int, simplify_baseline: bool) -> dict:
    spec = load_spec(str(ROOT / "robots" / f"{name}.yaml"))
    unit = build_unit(spec)
    jac = next(f for f in unit.functions if f.name == "jacobian")
    ours = lower(jac)
    ours_call = lower(jac, options=Options(trig_sums="call"))
    result: dict = {"name": name, "n": spec.n, "ops": ours.ops.summary(),
                    "ops_call": ours_call.ops.summary()}
    with tempfile.TemporaryDirectory(prefix="derive-bench-") as tmpdir:
        tmp = pathlib.Path(tmpdir)
        # derive, twice (identities and calls for sums), each its own prefix and TU
        for tag, opts in (("", Options()), ("_calls", Options(trig_sums="call")),
                          ("_poly", Options(trig="poly"))):
            variant = dataclasses.replace(unit, name=name + tag)
            for fname, text in emit(variant, opts, ("c",)).items():
                (tmp / fname).write_text(text)
        cas_src, cas_instr, cas_w, cas_nodes = casadi_c(f"casadi_{name}", spec, tmp)
        result["casadi_instructions"] = cas_instr
        strong_src, strong_instr, _, _ = casadi_c(f"casadi_strong_{name}", spec, tmp, True)
        result["casadi_strong_instructions"] = strong_instr
        t0 = time.perf_counter()
        J, q = textbook_jacobian(spec)
        cse_src, cse_ops = sympy_c(f"sympy_cse_{name}", J, q)
        result["sympy_cse_s"] = time.perf_counter() - t0
        result["sympy_cse_ops"] = cse_ops
        (tmp / "sympy_cse.c").write_text(cse_src)
        entries = [("derive", f"{name}_jacobian"), ("derive_calls", f"{name}_calls_jacobian"),
                   ("derive_trig_poly", f"{name}_poly_jacobian"),
                   ("casadi_strong", f"casadi_strong_{name}_call"),
                   ("casadi", f"casadi_{name}_call"), ("sympy_cse", f"sympy_cse_{name}")]
        sources = [f"{name}.c", f"{name}_calls.c", f"{name}_poly.c", strong_src, cas_src,
                   "sympy_cse.c"]
        if simplify_baseline:
            t0 = time.perf_counter()
            Js = J.applyfunc(sp.simplify)          # entry by entry: the baseline, not derive
            simp_src, simp_ops = sympy_c(f"sympy_simplify_{name}", Js, q)
            result["sympy_simplify_s"] = time.perf_counter() - t0
            result["sympy_simplify_ops"] = simp_ops
            (tmp / "sympy_simplify.c").write_text(simp_src)
            entries.append(("sympy_simplify_cse", f"sympy_simplify_{name}"))
            sources.append("sympy_simplify.c")
        for cc in [c for c in ("gcc", "clang") if shutil.which(c)]:
            exe = build_harness(tmp, spec.n, entries, sources, cc)
            out = subprocess.run([str(exe), str(repeats)], check=True, capture_output=True,
                                 text=True).stdout
            times = {line.split()[0]: float(line.split()[1]) for line in out.splitlines()}
            result[cc] = times
            counts = {label: callgrind_ir(exe, k) for k, (label, _) in enumerate(entries)}
            result.setdefault("ir", {})[cc] = {k: v and v[0] for k, v in counts.items()}
            result.setdefault("ir_libm", {})[cc] = {k: v and v[1] for k, v in counts.items()}
        # the emitted Python
        ns: dict = {}
        exec(compile(emit(unit, Options(), ("python",))[f"{name}.py"], name, "exec"), ns)
        rng = np.random.default_rng(0)
        qv = rng.uniform(-1, 1, spec.n)
        batch = rng.uniform(-1, 1, (10_000, spec.n))
        f = ns["jacobian"]
        per_call = min(timeit.repeat(lambda: f(qv), number=2000, repeat=repeats)) / 2000
        batched = min(timeit.repeat(lambda: f(batch), number=3, repeat=max(3, repeats // 3))) \
            / 3 / len(batch)
        result["python_us"] = per_call * 1e6
        result["python_batch_us"] = batched * 1e6
    return result


def report(results: list[dict]) -> str:
    lines = []
    for r in results:
        lines.append(f"## {r['name']} jacobian ({r['n']} joints)")
        lines.append(f"derive ops: {r['ops']}")
        lines.append(f"derive ops, one call per sum: {r['ops_call']}")
        lines.append(f"casadi instructions: strong {r['casadi_strong_instructions']}, AD "
                     f"{r['casadi_instructions']}; sympy cse count_ops: "
                     f"{r['sympy_cse_ops']} ({r['sympy_cse_s']:.1f} s to derive)")
        if "sympy_simplify_ops" in r:
            lines.append(f"sympy simplify+cse count_ops: {r['sympy_simplify_ops']} "
                         f"({r['sympy_simplify_s']:.1f} s to derive)")
        for cc in ("gcc", "clang"):
            if cc not in r:
                continue
            t = r[cc]
            cells = ", ".join(f"{k} {v:.1f} ns" for k, v in t.items())
            lines.append(f"{cc} -O2: {cells}")
            ratio = t["derive"] / t["casadi"]
            strong = t["derive"] / t["casadi_strong"]
            extra = ""
            if "sympy_simplify_cse" in t:
                extra = f", derive/sympy_simplify_cse = {t['derive'] / t['sympy_simplify_cse']:.2f}"
            lines.append(f"{cc} ratios: derive/casadi_strong = {strong:.2f}, "
                         f"derive/casadi(AD) = {ratio:.2f}, derive/sympy_cse = "
                         f"{t['derive'] / t['sympy_cse']:.2f}{extra}, identities/calls = "
                         f"{t['derive'] / t['derive_calls']:.2f}, derive_trig_poly/casadi_strong = "
                         f"{t['derive_trig_poly'] / t['casadi_strong']:.2f}")
        for cc, ir in r.get("ir", {}).items():
            if ir.get("derive") is None:
                continue
            lines.append(f"callgrind instructions per call ({cc}): " + ", ".join(
                f"{k} {v:.0f}" for k, v in ir.items() if v is not None))
            strong = ir["casadi_strong"]
            libm = r["ir_libm"][cc]
            lines.append(f"of which in libm ({cc}): " + ", ".join(
                f"{k} {v:.0f}" for k, v in libm.items() if v is not None))
            lines.append(f"callgrind ratios ({cc}): derive/casadi_strong = "
                         f"{ir['derive'] / strong:.2f}, derive_trig_poly/casadi_strong = "
                         f"{ir['derive_trig_poly'] / strong:.2f}, derive/casadi(AD) = "
                         f"{ir['derive'] / ir['casadi']:.2f}")
        lines.append(f"python: {r['python_us']:.2f} us per call, "
                     f"{r['python_batch_us']:.3f} us per configuration batched (10^4)")
        lines.append("")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", default="puma560,iiwa14")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--no-simplify", action="store_true",
                    help="skip the slow sympy simplify baseline")
    args = ap.parse_args()
    results = []
    for name in args.robots.split(","):
        results.append(bench_robot(name, args.repeats,
                                   simplify_baseline=name == "puma560" and not args.no_simplify))
        print(report(results[-1:]), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
