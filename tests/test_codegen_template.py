"""The template-function mechanism: a macro file per language renders, compiles warning-free
in every build, calls the unit's expression functions and verifies numerically."""
from __future__ import annotations

import numpy as np
from conftest import ROOT

from derive.codegen import template_references, verify
from derive.codegen.checks import Oracle
from derive.codegen.unit import Array, TemplateFunction

TEMPLATES = ROOT / "tests" / "data" / "templates"
# the smallest spec with a Jacobian and geometry parameters (the runtime-parameter build
# passes them on): the mechanism does not depend on the robot, and the compilers' cost
# grows with the source (planar2r.c is a quarter of planar3r.c)
SPEC = str(ROOT / "robots" / "planar2r.yaml")


@template_references.register("twist")
def _twist_reference(f, call, x):
    """V = J qd in mpmath: the self-test's reference for the test macro (generation never
    runs the emitted module, so a macro brings its own reference)."""
    J = template_references.rows_of(call(f.context["jacobian"], x)[0], len(x["q"]))
    return [template_references.matvec(J, x["qd"])]


def _twist() -> TemplateFunction:
    return TemplateFunction(
        "twist", "Tool twist [v; w] = J qd in the base frame.", "twist",
        inputs=(Array("q", (2,), "joint positions", extent="N"),
                Array("qd", (2,), "joint velocities", extent="N")),
        outputs=(Array("V", (6,), "twist [v; w]"),),
        context={"jacobian": "jacobian"}, requires=("jacobian",))


def test_template_function_renders_compiles_and_verifies():
    def j_times_qd(inputs, call):
        return [call("jacobian", inputs)[0].reshape(6, 2) @ inputs["qd"]]

    prep = verify.prepare(SPEC, template_dirs=(TEMPLATES,), extra_functions=(_twist(),))
    header = prep.files["planar2r.h"]
    assert "void planar2r_twist(const double q[PLANAR2R_N], const double qd[PLANAR2R_N], " \
           "double V[6]);" in header
    source = prep.files["planar2r.c"]
    assert source.index("void planar2r_jacobian(") < source.index("void planar2r_twist(")
    rt = prep.sources[verify.VARIANTS[2]]["planar2r.c"]
    assert "planar2r_jacobian(p, q, J);" in rt
    report = verify.run_checks(prep, configs=3, extra_oracles=(
        Oracle("twist", "J qd from the compiled jacobian", j_times_qd, 1e-14, 1e-14),))
    assert report.ok, "\n" + report.table()
    checks = {s.check for s in report.scores if s.function == "twist"}
    assert "C gcc double vs J qd from the compiled jacobian" in checks
    assert any("float" in c for c in checks) and any("clang" in c for c in checks) or \
        not verify.available_compilers()[1:]
    ns = prep.python
    q, qd = np.array([0.1, 0.2]), np.array([1.0, -1.0])
    np.testing.assert_allclose(ns["twist"](q, qd), ns["jacobian"](q) @ qd, atol=1e-15)


def test_generation_never_runs_the_emitted_module(tmp_path):
    """Self-test references come from the symbolic model: a Python macro that raises when run
    (as text from a hostile input would, were it executed) does not stop generation, and the
    C self-test still gets its references."""
    from derive.codegen.build import build_unit
    from derive.codegen.emit import emit
    from derive.spec.load import load_spec
    (tmp_path / "c").mkdir()
    (tmp_path / "python").mkdir()
    (tmp_path / "c" / "twist.jinja").write_text((TEMPLATES / "c" / "twist.jinja").read_text())
    (tmp_path / "python" / "twist.jinja").write_text(
        '{% macro body(f, u) -%}\nraise RuntimeError("the emitted module ran")\n'
        '{%- endmacro %}\n')
    unit = build_unit(load_spec(SPEC))
    unit.functions.append(_twist())
    files = emit(unit, languages=("c", "python"), template_dirs=(tmp_path,))
    assert 'raise RuntimeError("the emitted module ran")' in files["planar2r.py"]
    assert "static const double twist_V_0[6]" in files["test_planar2r.c"]


def test_template_environment_is_reused_and_its_bytecode_cache_optional(tmp_path):
    """One environment per process and template directories; a template whose file changes
    is compiled again, and an unwritable bytecode cache only costs the compile."""
    from derive.codegen import emit
    (tmp_path / "c").mkdir()
    page = tmp_path / "c" / "page.jinja"
    page.write_text("one {{ x }}\n")
    env = emit.environment((tmp_path,))
    assert emit.environment((tmp_path,)) is env
    assert emit.environment() is not env
    assert env.get_template("c/page.jinja").render(x=1) == "one 1\n"
    page.write_text("two {{ x }}\n")
    import os
    os.utime(page, (1, 1))                 # a different mtime whatever the clock's grain
    assert env.get_template("c/page.jinja").render(x=2) == "two 2\n"
    fresh = emit._new_environment((str(tmp_path),))
    if fresh.bytecode_cache is not None:
        fresh.bytecode_cache.directory = str(tmp_path / "missing" / "dir")
    assert fresh.get_template("c/page.jinja").render(x=3) == "two 3\n"


def test_providers_registry_names_each_providers_kinds():
    """build.PROVIDERS says which spec kinds each provider serves, so that a command imports
    only its kind's providers: each entry matches the module's own KINDS, and a serial
    spec's providers leave the closed-chain one unimported."""
    import importlib
    import subprocess
    import sys

    from derive.codegen.build import PROVIDERS
    for path, kinds in PROVIDERS.items():
        assert tuple(importlib.import_module(path).KINDS) == kinds, path
    code = ("import sys; from derive.codegen.build import providers_for; "
            "names = [m.__name__ for m in providers_for('serial')]; "
            "print('derive.codegen.providers.closed' in sys.modules, len(names))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["False", str(sum("serial" in k for k in PROVIDERS.values()))]
