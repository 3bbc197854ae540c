"""Op counts of every emitted function, to compare the optimiser before and after a change
(a tool, not a test).

    python benchmarks/opcounts.py --out FILE.json [--set robots,runtime,dh,urdf]
    python benchmarks/opcounts.py --compare OLD.json NEW.json

The first form lowers every ExprFunction as ``derive generate`` does (one DAG per function
family, the baked build's strategy choices for the runtime-parameter build) and writes
``{"spec/build": {function: arithmetic ops}}`` with the CPU seconds of each spec's lowering
(``"_cpu"``; a runtime build's leaves out the baked build it takes its choices from).
Sets: ``robots`` (robots/*, baked, what generated/ holds), ``runtime`` (robots/* with
runtime parameters), ``dh`` (benchmarks/dh_tables/*) and ``urdf`` (the vendor arms of
benchmarks/bench_urdf.py, where example-robot-data is installed). The second form prints
every function whose count differs and exits 1 when any got worse.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


LOWERING: list[float] = []      # CPU seconds of each spec's lowering (after its build)


def lowered_counts(path: str, runtime: bool) -> dict[str, int]:
    from derive.codegen.build import NoProvider, build_unit
    from derive.codegen.emit import lowered
    from derive.codegen.generate import baked_choices
    from derive.codegen.options import Options
    from derive.codegen.straightline import lower
    from derive.codegen.unit import ExprFunction
    from derive.spec.load import load_spec
    spec = load_spec(path)
    options = Options()
    try:
        unit = build_unit(spec, runtime_params=runtime)
    except NoProvider:
        return {}
    if runtime and not unit.runtime_params:
        return {}
    choice = baked_choices(spec, options) if runtime else {}
    options = dataclasses.replace(options, runtime_params=unit.runtime_params)
    params = tuple(unit.parameters) if unit.runtime_params else ()
    dags: dict = {}
    out = {}
    t0 = time.process_time()
    for fn in unit.functions:
        if isinstance(fn, ExprFunction):
            out[fn.name] = lower(lowered(fn), params, options, choice, dags).ops.arithmetic
    LOWERING.append(time.process_time() - t0)
    return out


def specs(which: set[str], tmp: pathlib.Path) -> list[tuple[str, str, bool]]:
    """(label, spec path, runtime parameters)."""
    robots = sorted(str(p) for p in (ROOT / "robots").glob("*.yaml"))
    out = []
    if "robots" in which:
        out += [(pathlib.Path(p).stem, p, False) for p in robots]
    if "runtime" in which:
        out += [(pathlib.Path(p).stem + "/runtime", p, True) for p in robots]
    if "dh" in which:
        out += [(f"dh/{p.stem}", str(p), False)
                for p in sorted((ROOT / "benchmarks" / "dh_tables").glob("*.yaml"))]
    if "urdf" in which:
        sys.path.insert(0, str(ROOT / "benchmarks"))
        import bench_urdf
        base = bench_urdf.robots_dir()
        if base is not None:
            for label, file, b, t, _ in bench_urdf.ARMS:
                yaml = tmp / (label.replace(" ", "_") + ".yaml")
                yaml.write_text(f"name: arm\nkind: urdf\nurdf: {base / file}\n"
                                + (f"base_link: {b}\n" if b else "")
                                + (f"tip_link: {t}\n" if t else ""))
                out.append((f"urdf/{label}", str(yaml), False))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out")
    ap.add_argument("--set", default="robots,runtime,dh")
    ap.add_argument("--only", help="labels to run, comma-separated")
    ap.add_argument("--compare", nargs=2, metavar=("OLD", "NEW"))
    args = ap.parse_args()
    if args.compare:
        old, new = (json.loads(pathlib.Path(p).read_text()) for p in args.compare)
        worse = better = same = 0
        for spec in sorted(set(old) & set(new)):
            if spec.startswith("_"):
                continue
            for fn in sorted(set(old[spec]) | set(new[spec])):
                a, b = old[spec].get(fn), new[spec].get(fn)
                if a == b:
                    same += 1
                    continue
                if a is None or b is None or b > a:
                    worse += 1
                    print(f"WORSE  {spec:<24} {fn:<48} {a} -> {b}")
                else:
                    better += 1
                    print(f"better {spec:<24} {fn:<48} {a} -> {b}")
        t_old, t_new = old.get("_cpu", {}), new.get("_cpu", {})
        common = sorted(set(t_old) & set(t_new))
        print(f"{worse} worse, {better} better, {same} same; lowering CPU s "
              f"{sum(t_old[k] for k in common):.1f} -> {sum(t_new[k] for k in common):.1f}")
        return 1 if worse else 0
    from sympy.core.cache import clear_cache
    result: dict = {"_cpu": {}}
    only = set(args.only.split(",")) if args.only else None
    with tempfile.TemporaryDirectory() as tmp:
        for label, path, runtime in specs(set(args.set.split(",")), pathlib.Path(tmp)):
            if only and label not in only:
                continue
            clear_cache()
            t0 = time.process_time()
            counts = lowered_counts(path, runtime)
            dt = time.process_time() - t0
            if counts:
                result[label] = counts
                result["_cpu"][label] = round(LOWERING[-1], 2)
                print(f"{label:<28} {sum(counts.values()):>6} ops {dt:7.2f} s "
                      f"(lowering {LOWERING[-1]:.2f} s)", flush=True)
    if args.out:
        pathlib.Path(args.out).write_text(json.dumps(result, indent=1, sort_keys=True) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
