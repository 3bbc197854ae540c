"""generated/ is the same bytes on every machine: regenerated in a subprocess with numpy's CPU
dispatch reduced to its baseline (``NPY_DISABLE_CPU_FEATURES`` naming every dispatched
feature this CPU has) and another hash seed, a spec's files equal the committed ones.

numpy picks SIMD kernels at run time, and they round differently (another summation order in
a dot product, FMA or not), so a reference computed with numpy on an AVX-512 machine differs
in the last digit from one computed elsewhere: before the references of the template
algorithms were computed in mpmath (:mod:`derive.codegen.template_references`), five_bar's
and scara's ``test_*.c`` changed under this variable. Sets of sympy objects iterate in hash
order, so another PYTHONHASHSEED checks that no such order reaches the output either (ur5 has
sums of three joint angles whose split could tie). ``make test`` runs those three; every spec
runs under ``-m slow``."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest
from conftest import ROBOTS, ROOT

try:
    from numpy._core import _multiarray_umath as _umath
except ImportError:                                    # numpy < 2
    from numpy.core import _multiarray_umath as _umath

QUICK = ("five_bar", "scara", "ur5")
HASH_SEED = "4242"


def dispatched_features() -> list[str]:
    """The features numpy dispatches to on this CPU: all that NPY_DISABLE_CPU_FEATURES can
    turn off (numpy 2.4 on an AVX-512 machine: X86_V3 X86_V4 AVX512_ICL AVX512_SPR; the
    baseline cannot be)."""
    found = _umath.__cpu_features__
    return [f for f in _umath.__cpu_dispatch__ if found.get(f)]


# in the child: check that the features are really off, then run `derive generate --check`
CHILD = """
import sys
try:
    from numpy._core import _multiarray_umath as m
except ImportError:
    from numpy.core import _multiarray_umath as m
on = [f for f in sys.argv[1].split() if m.__cpu_features__.get(f)]
if on:
    sys.exit("still enabled: " + " ".join(on))
from derive.cli.main import main
sys.exit(main(["generate", "-q", "--check", *sys.argv[3:], "--out", sys.argv[2]]))
"""


def regenerate_reduced(*specs) -> subprocess.CompletedProcess:
    features = dispatched_features()
    env = dict(os.environ, NPY_DISABLE_CPU_FEATURES=" ".join(features),
               PYTHONHASHSEED=HASH_SEED, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-c", CHILD, " ".join(features),
                           str(ROOT / "generated"), *map(str, specs)], env=env,
                          capture_output=True, text=True, cwd=ROOT)


def _check(*specs) -> None:
    res = regenerate_reduced(*specs)
    assert res.returncode == 0, (
        f"with NPY_DISABLE_CPU_FEATURES={' '.join(dispatched_features())!r} and "
        f"PYTHONHASHSEED={HASH_SEED}:\n{res.stdout}{res.stderr}")


def test_generated_bytes_do_not_depend_on_cpu_dispatch_or_hash_seed():
    # one child for the three (`derive generate --check` names each stale spec's files): a
    # child's imports cost more than the scara or the five-bar
    _check(*(ROOT / "robots" / f"{name}.yaml" for name in QUICK))


@pytest.mark.slow
@pytest.mark.parametrize("spec", [p for p in ROBOTS if p.stem not in QUICK],
                         ids=[p.stem for p in ROBOTS if p.stem not in QUICK])
def test_every_spec_is_independent_of_cpu_dispatch_and_hash_seed(spec):
    _check(spec)
