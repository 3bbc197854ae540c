"""The headers' resource notes (derive.codegen.footprint): the stack figures are computed from
the emitted C, every function has them, and `derive verify` fails when the compiled code
breaks the stated stack bound or calls a math function the libm line leaves out. (The
Cortex-M measurements are in tests/firmware, `make firmware-test`.)"""
from __future__ import annotations

import pathlib

import pytest
from header_notes import broken_notes

from derive.cli.main import main
from derive.codegen import footprint

ROOT = pathlib.Path(__file__).resolve().parents[1]

# robots/ specs are derived once per worker (tests/session_cache.py)
pytestmark = pytest.mark.usefixtures("derived_once")
GENERATED = ROOT / "generated"
ALL = sorted(p.name for p in GENERATED.iterdir() if (p / f"{p.name}.h").exists())
SIZES = {"X_N": 6}
NAMES = {"x_f", "x_g", "x_h"}


def test_frame_counts_every_declaration():
    body = """
    double A[3][X_N];
    double v[2 * X_N + 1];
    int perm[4];
    static const double sign[2] = {1.0, -1.0};
    const double pair[2] = {a, b};
    int i;
    const double t = q[0] * (double)i;
    {
        double acc = 0.0;
        const unsigned k = (unsigned)i;
        x_g(q, v);
        x_h(q, v);
    }
    """
    f = footprint.frame("x_f", "const double q[X_N], double lambda, int scheme, double J[36]",
                        body, SIZES, "double", "x", NAMES)
    assert f.arrays == 8 * 18 + 8 * 13 + 4 * 4 + 8 * 2        # the static array is not stack
    assert f.scalars == 4 + 8 + 8 + 4 + (8 + 8 + 4 + 8)       # locals, then parameters
    assert f.callees == ("x_g", "x_h")
    g = footprint.frame("x_f", "const float q[X_N]", "float s[2];\nfloat t = 1.0F;", SIZES,
                        "float", "x", NAMES)
    assert (g.arrays, g.scalars) == (8, 4 + 8)


def test_a_declaration_it_cannot_read_is_an_error():
    with pytest.raises(ValueError, match="cannot read"):
        footprint.frame("x_f", "const double q[X_N]", "double a, b;", SIZES, "double", "x",
                        NAMES)
    with pytest.raises(ValueError, match="not a constant"):
        footprint.frame("x_f", "const double q[X_N]", "double a[n];", SIZES, "double", "x",
                        NAMES)


def test_figures_follow_the_deepest_call_chain():
    frames = {"a": footprint.Frame(100, 16, ("b", "c")), "b": footprint.Frame(0, 400, ()),
              "c": footprint.Frame(200, 8, ())}
    got = footprint.figures(frames)
    save = footprint.SAVE_AREA
    assert got["b"] == footprint.StackFigure(0, 400 + save)
    assert got["a"] == footprint.StackFigure(100 + 200, 100 + 16 + save + 400 + save)
    with pytest.raises(ValueError, match="recursion"):
        footprint.figures({"a": footprint.Frame(0, 0, ("a",))})


@pytest.mark.parametrize("name", ALL)
def test_every_declared_function_has_stack_figures(name):
    header = (GENERATED / name / f"{name}.h").read_text()
    declared = set(footprint.declared_functions(header))
    assert len(declared) > 3
    stated = footprint.header_figures(header)
    assert set(stated) == declared
    assert all(f.bound > f.arrays for f in stated.values())


def test_puma_figures_by_hand():
    """The velocity ellipsoid declares J[6*N], A[3][N], U[3][3], norm[3] and order[3] (int)
    and calls the jacobian, an expression function without arrays."""
    stated = footprint.header_figures((GENERATED / "puma560" / "puma560.h").read_text())
    assert stated["puma560_velocity_ellipsoid_linear"].arrays == 8 * (36 + 18 + 9 + 3) + 4 * 3
    assert stated["puma560_jacobian"].arrays == 0
    assert stated["puma560_clik_step"].bound > stated["puma560_rates_pinv"].bound


def test_libm_references_read_fused_sincos():
    got = footprint.libm_references(["sincos", "sqrtf", "memset", "atan2", "__aeabi_dmul"])
    assert got == {"sin", "cos", "sqrtf", "atan2"}
    assert footprint.header_libm(" * libm: atan2, cos: every function\n") == {"atan2", "cos"}
    assert footprint.header_libm(" * libm: none: every function\n") == set()


def test_verify_fails_on_a_broken_stack_bound_or_libm_line(tmp_path, capsys):
    spec = str(ROOT / "robots" / "planar2r.yaml")
    assert main(["generate", spec, "--out", str(tmp_path), "--lang", "c", "--quiet"]) == 0
    header = tmp_path / "planar2r" / "planar2r.h"
    header.write_text(broken_notes(header.read_text(), "planar2r"))
    code = main(["verify", spec, "--configs", "2", "--quiet", "--dir", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 1
    failed = [line for line in out.splitlines() if "FAIL" in line]
    # the double build's files came from disk: its row fails, and no other
    assert len(failed) == 1, out
    assert "hold (gcc -O2" in failed[0] and "libm line lacks sin" in failed[0], out
    if "x86-64" in failed[0]:
        assert "planar2r_jacobian" in failed[0] and "bound 8" in failed[0], out
