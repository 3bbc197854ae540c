"""Benchmark (not a test): how long `derive generate` and `derive verify` take per arm.

    python benchmarks/bench_generate.py [--arms puma560,iiwa14,kinova_gen3,sawyer] [--no-verify]

Each command runs as its own process, exactly as a user types it (`derive generate SPEC --out
TMP --quiet`, `derive verify SPEC --quiet`), so the figures include starting Python and
importing sympy. Printed per arm: wall time and CPU time (user + system of the child, which is
what a loaded machine does not inflate much), with the target of issue 13's table where it
has one. The machine's load average is printed first: wall times mean little above about 1.5.

Python's bytecode for derive's own modules is compiled once before timing (``compileall``),
as installing a package does: where the environment sets PYTHONDONTWRITEBYTECODE (so an
editable checkout never keeps any), every command would otherwise compile the 70-odd modules
it imports again, about 0.1-0.2 CPU s that an installed derive does not spend.

Arms: the PUMA 560 and the iiwa14 from robots/, and two 7-joint DH arms kept in
benchmarks/dh_tables/ (not in robots/, so generated/ and the test suite do not grow):
the Kinova Gen3 (the user guide's classic DH table) and a Sawyer-class arm (issue 13's table:
a1 = 0.081, offsets along every axis).
"""
from __future__ import annotations

import argparse
import os
import pathlib
import resource
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
DERIVE = [sys.executable, "-m", "derive"]

ARMS = {
    "puma560": ROOT / "robots" / "puma560.yaml",
    "iiwa14": ROOT / "robots" / "iiwa14.yaml",
    "kinova_gen3": ROOT / "benchmarks" / "dh_tables" / "kinova_gen3.yaml",
    "sawyer": ROOT / "benchmarks" / "dh_tables" / "sawyer.yaml",
}
# issue 13's targets (seconds on a 2-core machine)
TARGETS = {("generate", "puma560"): 1.5, ("generate", "iiwa14"): 3.0,
           ("generate", "kinova_gen3"): 3.0, ("generate", "sawyer"): 3.0,
           ("verify", "kinova_gen3"): 10.0}


def timed(cmd: list[str]) -> tuple[float, float, int]:
    """(wall seconds, CPU seconds of the child, exit code)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    rc = subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL,
                        stderr=subprocess.DEVNULL).returncode
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, rc


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arms", default=",".join(ARMS))
    ap.add_argument("--no-verify", action="store_true", help="time generate only")
    args = ap.parse_args()
    arms = args.arms.split(",")
    # bytecode as an install leaves it (see above); stale files are recompiled, none removed
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "derive")],
                   cwd=ROOT, stdout=subprocess.DEVNULL, check=True)
    load = os.getloadavg()[0]
    print(f"derive generate / verify, one process each (load average {load:.2f} at start)")
    print(f"{'command':<10} {'arm':<13} {'wall s':>8} {'CPU s':>8} {'target s':>9}  result")
    failed = False
    for command in ("generate", "verify"):
        if command == "verify" and args.no_verify:
            continue
        for arm in arms:
            spec = str(ARMS[arm].relative_to(ROOT))
            with tempfile.TemporaryDirectory(prefix="bench-generate-") as out:
                cmd = DERIVE + ([command, spec, "--out", out, "--quiet"]
                                if command == "generate" else [command, spec, "--quiet"])
                wall, cpu, rc = timed(cmd)
            target = TARGETS.get((command, arm))
            met = "" if target is None else ("meets" if cpu <= target else "over")
            ok = "ok" if rc == 0 else f"exit {rc}"
            failed |= rc != 0
            print(f"{command:<10} {arm:<13} {wall:8.2f} {cpu:8.2f} "
                  f"{'' if target is None else f'{target:.1f}':>9}  {ok} {met}".rstrip())
    print("CPU s is compared with the target (wall time follows it on an idle machine).")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
