"""The template-function mechanism: a macro file per language renders, compiles warning-free
in every build, calls the unit's expression functions and verifies numerically."""
from __future__ import annotations

import numpy as np
from conftest import ROOT

from derive.codegen import verify
from derive.codegen.checks import Oracle
from derive.codegen.unit import Array, TemplateFunction

TEMPLATES = ROOT / "tests" / "data" / "templates"
SPEC = str(ROOT / "robots" / "planar3r.yaml")


def _twist() -> TemplateFunction:
    return TemplateFunction(
        "twist", "Tool twist [v; w] = J qd in the base frame.", "twist",
        inputs=(Array("q", (3,), "joint positions", extent="N"),
                Array("qd", (3,), "joint velocities", extent="N")),
        outputs=(Array("V", (6,), "twist [v; w]"),),
        context={"jacobian": "jacobian"}, requires=("jacobian",))


def test_template_function_renders_compiles_and_verifies():
    def j_times_qd(inputs, call):
        return [call("jacobian", inputs)[0].reshape(6, 3) @ inputs["qd"]]

    prep = verify.prepare(SPEC, template_dirs=(TEMPLATES,), extra_functions=(_twist(),))
    header = prep.files["planar3r.h"]
    assert "void planar3r_twist(const double q[PLANAR3R_N], const double qd[PLANAR3R_N], " \
           "double V[6]);" in header
    source = prep.files["planar3r.c"]
    assert source.index("void planar3r_jacobian(") < source.index("void planar3r_twist(")
    rt = prep.sources[verify.VARIANTS[2]]["planar3r.c"]
    assert "planar3r_jacobian(p, q, J);" in rt
    report = verify.run_checks(prep, configs=3, extra_oracles=(
        Oracle("twist", "J qd from the compiled jacobian", j_times_qd, 1e-14, 1e-14),))
    assert report.ok, "\n" + report.table()
    checks = {s.check for s in report.scores if s.function == "twist"}
    assert "C gcc double vs J qd from the compiled jacobian" in checks
    assert any("float" in c for c in checks) and any("clang" in c for c in checks) or \
        not verify.available_compilers()[1:]
    ns = prep.python
    q, qd = np.array([0.1, 0.2, 0.3]), np.array([1.0, -1.0, 0.5])
    np.testing.assert_allclose(ns["twist"](q, qd), ns["jacobian"](q) @ qd, atol=1e-15)
