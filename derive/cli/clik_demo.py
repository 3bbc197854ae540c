"""``python -m derive.cli.clik_demo [--plots DIR]`` (``make clik-demo``): seed 004's comparison
of CLIK schemes through the emitted C, as a table and plots (:mod:`derive.report.clik`)."""
from __future__ import annotations

import argparse
import pathlib


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="seed 004 CLIK comparison through the emitted C")
    p.add_argument("--plots", default="build/clik-demo", help="directory for the plots")
    args = p.parse_args(argv)
    from derive.report.clik import compare, plot, table
    runs = compare()
    print(table(runs))
    for path in plot(runs, pathlib.Path(args.plots)):
        print(f"saved {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
