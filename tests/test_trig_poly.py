"""``--trig poly``: the emitted sincos, compiled, against mpmath; and the code around it.

The sweep measures errors in ulps of the exact value (mpmath at 120 bits), at uniform points
of |x| <= 1e4, small angles, and the doubles/floats nearest multiples of pi/2 (where the
reduction cancels most). The default suite runs a few thousand points; ``-m slow`` a dense
sweep.
"""
from __future__ import annotations

import ctypes
import pathlib
import re
import shutil
import subprocess

import mpmath
import numpy as np
import pytest

from derive.codegen import trig_poly
from derive.codegen.build import build_unit
from derive.codegen.emit import emit
from derive.codegen.options import Options
from derive.codegen.unit import ExprFunction
from derive.spec.load import load_spec

ROOT = pathlib.Path(__file__).resolve().parent.parent
SPEC = str(ROOT / "robots" / "planar2r.yaml")
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wdouble-promotion", "-O2"]
DTYPE = {"double": np.float64, "float": np.float32}
CTYPE = {"double": ctypes.c_double, "float": ctypes.c_float}

HARNESS = """\
#include "{name}.c"

void sweep(const {s} *x, {s} *s, {s} *c, int n)
{{
    int i;
    for (i = 0; i < n; ++i) {{
        const {name}_sincos_pair p = {name}_sincos(x[i]);
        s[i] = p.s;
        c[i] = p.c;
    }}
}}
"""
# the two-angle sincos (double): x[i] and x[i + 1] in one call
HARNESS2 = """
void sweep2(const {s} *x, {s} *s, {s} *c, int n)
{{
    int i;
    for (i = 0; i + 1 < n; i += 2) {{
        {name}_sincos_pair a;
        {name}_sincos_pair b;
        {name}_sincos2(x[i], x[i + 1], &a, &b);
        s[i] = a.s;
        c[i] = a.c;
        s[i + 1] = b.s;
        c[i + 1] = b.c;
    }}
    if (i < n) {{
        const {name}_sincos_pair p = {name}_sincos(x[i]);
        s[i] = p.s;
        c[i] = p.c;
    }}
}}
"""
# the build as a compiler whose FLT_EVAL_METHOD is not 0 sees it (x87 doubles): k by a
# conversion to int, and the two-angle sincos as two calls
NO_EVAL_METHOD_0 = ["-U__FLT_EVAL_METHOD__", "-D__FLT_EVAL_METHOD__=2"]
# -ffast-math may reassociate (t + M) - M into t: that build takes the conversion too
FAST_MATH = ["-ffast-math"]
# what the fixture builds: name -> (scalar, the harness's sweep, extra compiler flags)
BUILDS = {"double": ("double", "sweep", []), "float": ("float", "sweep", []),
          "double2": ("double", "sweep2", []),
          "double_conv": ("double", "sweep", NO_EVAL_METHOD_0),
          "double2_conv": ("double", "sweep2", NO_EVAL_METHOD_0),
          "float_conv": ("float", "sweep", NO_EVAL_METHOD_0),
          "double2_fast": ("double", "sweep2", FAST_MATH),
          "float_fast": ("float", "sweep", FAST_MATH)}


@pytest.fixture(scope="module")
def sincos(tmp_path_factory):
    """scalar -> f(x array) -> (sin, cos) arrays, through the emitted C (gcc -O2)."""
    if not shutil.which("gcc"):
        pytest.skip("gcc not on PATH")
    unit = build_unit(load_spec(SPEC))
    libs = {}
    for scalar in ("double", "float"):
        d = tmp_path_factory.mktemp(f"sincos_{scalar}")
        files = emit(unit, Options(scalar=scalar, trig="poly"), ("c",))
        for fname, text in files.items():
            (d / fname).write_text(text)
        harness = HARNESS.format(name=unit.name, s=scalar)
        if scalar == "double":
            assert f"{unit.name}_sincos2(" in files[f"{unit.name}.c"]
            harness += HARNESS2.format(name=unit.name, s=scalar)
        (d / "harness.c").write_text(harness)
        for i, extra in enumerate(([], NO_EVAL_METHOD_0, FAST_MATH)):
            lib = d / f"lib{i}.so"
            subprocess.run(["gcc", *FLAGS, *extra, "-fPIC", "-shared", "-I", str(d),
                            str(d / "harness.c"), "-o", str(lib), "-lm"], check=True,
                           capture_output=True)
            libs[scalar, " ".join(extra)] = ctypes.CDLL(str(lib))
    return {name: _caller(libs[scalar, " ".join(extra)], scalar, fn)
            for name, (scalar, fn, extra) in BUILDS.items()}


def _caller(lib, scalar: str, fn: str = "sweep"):
    dt, ct = DTYPE[scalar], CTYPE[scalar]

    def call(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.ascontiguousarray(x, dtype=dt)
        s, c = np.empty_like(x), np.empty_like(x)
        ptr = ctypes.POINTER(ct)
        getattr(lib, fn)(x.ctypes.data_as(ptr), s.ctypes.data_as(ptr), c.ctypes.data_as(ptr),
                         ctypes.c_int(len(x)))
        return s, c
    return call


def ulp_errors(x: np.ndarray, got_s: np.ndarray, got_c: np.ndarray, scalar: str
               ) -> tuple[np.ndarray, np.ndarray]:
    """|got - exact| in units of the last place of the exact value (in the scalar type)."""
    p = trig_poly.PRECISION[scalar]
    es, ec = np.empty(len(x)), np.empty(len(x))
    with mpmath.workprec(120):
        for i, xi in enumerate(x):
            xm = mpmath.mpf(float(xi))
            for exact, got, err in ((mpmath.sin(xm), got_s[i], es), (mpmath.cos(xm), got_c[i], ec)):
                if not exact:
                    err[i] = 0.0 if got == 0 else np.inf
                    continue
                ulp = mpmath.ldexp(1, mpmath.frexp(exact)[1] - p)
                err[i] = float(abs(mpmath.mpf(float(got)) - exact) / ulp)
    return es, ec


def near_multiples(scalar: str, ks) -> np.ndarray:
    """The representable numbers nearest +-k*pi/2 and their two neighbours each side."""
    dt = DTYPE[scalar]
    out = []
    with mpmath.workprec(120):
        for k in ks:
            v = dt(float(k * mpmath.pi / 2))
            for sign in (1, -1):
                a = dt(sign) * v
                out += [a, np.nextafter(a, dt(np.inf)), np.nextafter(a, dt(-np.inf)),
                        np.nextafter(np.nextafter(a, dt(np.inf)), dt(np.inf)),
                        np.nextafter(np.nextafter(a, dt(-np.inf)), dt(-np.inf))]
    x = np.array(out, dtype=dt)
    return x[np.abs(x) <= trig_poly.X_MAX]


def sweep_points(scalar: str, n_uniform: int, ks, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    dt = DTYPE[scalar]
    parts = [rng.uniform(-trig_poly.X_MAX, trig_poly.X_MAX, n_uniform),
             rng.uniform(-4.0, 4.0, n_uniform // 4),
             np.array([0.0, -0.0, 1e-30, -1e-30, 1e-8, trig_poly.X_MAX, -trig_poly.X_MAX]),
             near_multiples(scalar, ks)]
    return np.concatenate([np.asarray(p, dtype=dt) for p in parts])


# the k whose nearest double (29) and float (161) come closest to k*pi/2 on |x| <= 1e4
HARD_K = (1, 2, 3, 29, 161, 355, 710, 6366)


def _check(sincos, build: str, x: np.ndarray) -> None:
    scalar = BUILDS[build][0]
    s, c = sincos[build](x)
    es, ec = ulp_errors(x, s, c, scalar)
    worst = max(es.max(), ec.max())
    i = int(np.argmax(np.maximum(es, ec)))
    assert worst <= trig_poly.ERROR_ULP, (
        f"{scalar}: {worst:.3f} ulp at x = {float(x[i])!r} (sin {es[i]:.3f}, cos {ec[i]:.3f})")


@pytest.mark.parametrize("build", ["double", "float", "double2"])
def test_sincos_within_two_ulp(sincos, build):
    scalar = BUILDS[build][0]
    ks = sorted(set(HARD_K) | set(range(1, 6367, 97)))
    _check(sincos, build, sweep_points(scalar, 3000, ks, seed=1))


@pytest.mark.parametrize("build", ["double_conv", "float_conv"])
def test_sincos_within_two_ulp_rounding_k_by_conversion(sincos, build):
    """The path a compiler with FLT_EVAL_METHOD != 0 takes."""
    scalar = BUILDS[build][0]
    _check(sincos, build, sweep_points(scalar, 1000, HARD_K, seed=4))


@pytest.mark.parametrize("build, tol", [("double2_fast", 1e-11), ("float_fast", 4e-3)])
def test_sincos_under_fast_math_rounds_k_by_conversion(sincos, build, tol):
    """-ffast-math may fold (t + M) - M into t (then every angle would be reduced to about
    0): the code takes the conversion there. Reassociation also spoils the Cody-Waite
    reduction's exactness (errors about ulp(x)), which the 2 ulp bound does not cover; this
    only checks nothing worse."""
    scalar = BUILDS[build][0]
    x = sweep_points(scalar, 2000, HARD_K, seed=6)
    s, c = sincos[build](x)
    np.testing.assert_allclose(s, np.sin(x.astype(np.float64)), rtol=0, atol=tol)
    np.testing.assert_allclose(c, np.cos(x.astype(np.float64)), rtol=0, atol=tol)


@pytest.mark.slow
@pytest.mark.parametrize("build", ["double", "float", "double2"])
def test_sincos_within_two_ulp_dense(sincos, build):
    scalar = BUILDS[build][0]
    x = sweep_points(scalar, 200_000, range(1, trig_poly.k_max() + 1), seed=2)
    _check(sincos, build, x)


@pytest.mark.parametrize("build", ["double", "double2", "double2_conv"])
def test_sincos_falls_back_to_libm_outside_its_range(sincos, build):
    x = np.array([1.0001e4, -2e4, 1e6, 1e300, np.inf, np.nan, -np.inf])
    s, c = sincos[build](x)
    with np.errstate(invalid="ignore"):
        np.testing.assert_array_equal(s, np.sin(x))
        np.testing.assert_array_equal(c, np.cos(x))
    # one lane in range and one not: each as by itself
    x = np.array([0.5, 2e4, np.nan, -1.0, 1e4, -1e4, -1.0001e4, 3.0])
    s, c = sincos[build](x)
    s1, c1 = sincos["double"](x)
    np.testing.assert_array_equal(s, s1)
    np.testing.assert_array_equal(c, c1)


def test_two_angle_sincos_is_the_one_angle_sincos_on_both_lanes(sincos):
    """The vector path does the scalar path's operations in the same order (bit for bit
    under these flags), in either lane."""
    x = sweep_points("double", 2000, HARD_K, seed=5)
    for got in (sincos["double2"](x), sincos["double2"](x[1:])):
        n = len(got[0])
        want = sincos["double"](x[len(x) - n:])
        np.testing.assert_array_equal(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])


def test_sincos_is_odd_and_even(sincos):
    for build in ("double", "float", "double2"):
        x = sweep_points(BUILDS[build][0], 500, HARD_K, seed=3)
        s, c = sincos[build](x)
        s2, c2 = sincos[build](-x)
        np.testing.assert_array_equal(s2, -s)
        np.testing.assert_array_equal(c2, c)


@pytest.mark.slow      # the minimax fits from scratch: 2.6 CPU-s (make test-all)
def test_committed_constants_are_what_the_script_derives():
    for scalar in ("double", "float"):
        assert trig_poly.derive_constants(scalar) == trig_poly.CONSTANTS[scalar], scalar


def test_split_parts_multiply_exactly():
    """Every part but the last has few enough bits that k*part is exact for |k| <= K_MAX."""
    for scalar, dt in DTYPE.items():
        parts = [float(dt(p)) for p in trig_poly.CONSTANTS[scalar].split]
        for part in parts[:-1]:
            m, _ = np.frexp(part)
            bits = len(bin(int(abs(m) * 2 ** 60)).rstrip("0")) - 2
            assert bits + trig_poly.k_max().bit_length() <= trig_poly.PRECISION[scalar], \
                (scalar, part)
        with mpmath.workprec(200):
            residual = abs(sum(mpmath.mpf(p) for p in parts) - mpmath.pi / 2)
        assert residual < mpmath.mpf(2) ** -(2 * trig_poly.PRECISION[scalar] + 10)


def test_poly_leaves_no_libm_sin_in_the_expression_functions():
    """Every joint angle's sin and cos comes from the sincos (the IK algorithms' Euler-angle
    sines, of atan2 results, stay libm)."""
    unit = build_unit(load_spec(str(ROOT / "robots" / "puma560.yaml")))
    names = [f.name for f in unit.functions if isinstance(f, ExprFunction)]
    cache: dict = {}
    for scalar in ("double", "float"):
        files = emit(unit, Options(scalar=scalar, trig="poly"), ("c",), cache=cache)
        f = "f" if scalar == "float" else ""
        src = re.sub(r"/\*.*?\*/", "", files["puma560.c"], flags=re.S)
        for name in names:
            body = src.split(f" puma560_{name}(", 1)[1].split("\n}\n", 1)[0]
            assert not re.search(rf"\b(sin|cos){f}\(", body), (scalar, name)
        jac = src.split(" puma560_jacobian(", 1)[1].split("\n}\n", 1)[0]
        # one per angle J needs: q3 only through q2 + q3, so that sum has its own; in
        # double two angles a call where the next reads no temporary
        calls = re.findall(r"puma560_sincos(2?)\((.*?)\);", jac)
        if scalar == "double":
            assert calls == [("2", "q[0], q[1], &sc1, &sc2"), ("2", "q[3], q[4], &sc4, &sc5"),
                             ("", "q[1] + q[2]")]
        else:
            assert calls == [("", "q[0]"), ("", "q[1]"), ("", "q[3]"), ("", "q[4]"),
                             ("", "q[1] + q[2]")]
        assert "2 ulp" in files["puma560.h"] and "|angle| <= 10000 rad" in files["puma560.h"]


def test_libm_default_is_unchanged():
    """The default is libm, and --trig libm emits exactly the default files (the committed
    generated/ is checked against the default by test_codegen_generated)."""
    unit = build_unit(load_spec(SPEC))
    assert Options().trig == "libm"
    default = emit(unit, Options(), ("c", "python"))
    assert emit(unit, Options(trig="libm"), ("c", "python")) == default
    assert "planar2r_sincos" not in default["planar2r.c"]
    # libm's sin and cos of each angle, by one sincos call where glibc has it
    assert "PLANAR2R_SINCOS(q[0], &s1, &c1);" in default["planar2r.c"]
    assert "(*(s) = sin(x), *(c) = cos(x))" in default["planar2r.c"]


def test_verify_passes_with_trig_poly():
    """derive verify --trig poly: every build (double, float, runtime parameters) with the
    sincos, its self-test and every comparison."""
    from derive.codegen import verify
    prep = verify.prepare(SPEC, trig="poly")
    assert all("planar2r_sincos(" in files["planar2r.c"] for files in prep.sources.values())
    report = verify.run_checks(prep, configs=3)
    failed = [s for s in report.scores if not s.ok]
    assert not failed, "\n" + report.table()
    assert any("test_planar2r.c runs" in s.check for s in report.scores)
