"""Progress of long commands: one stderr line per stage over the threshold, never on stdout,
none with --quiet; one mechanism (derive.printing.progress) for generate, verify,
singularities and report."""
from __future__ import annotations

import io
import json
import pathlib
import re

import pytest

import derive.printing.progress
from derive.cli.main import main
from derive.printing.progress import Progress

ROOT = pathlib.Path(__file__).resolve().parent.parent
PLANAR2R = str(ROOT / "robots" / "planar2r.yaml")
LINE = re.compile(r"^derive (\w+) (\S+): (.+) done in \d+\.\d\d s$")
# derived_once: a stage that prints (the threshold lowered to 0) always runs; what runs
# without a Progress of its own (the report's verification section) is derived once
pytestmark = pytest.mark.usefixtures("derived_once")


def progress_lines(text: str, command: str) -> list[str]:
    return [m.group(3) for m in map(LINE.match, text.splitlines())
            if m and m.group(1) == command]


def test_only_stages_over_the_threshold_print(monkeypatch):
    out = io.StringIO()
    prog = Progress("generate", "puma560", stream=out)
    monkeypatch.setattr(derive.printing.progress, "THRESHOLD_SECONDS", 3600.0)
    with prog.step("quick"):
        pass
    assert out.getvalue() == "" and "quick" in prog.seconds
    monkeypatch.setattr(derive.printing.progress, "THRESHOLD_SECONDS", 0.0)
    with prog.step("slow"):
        pass
    assert progress_lines(out.getvalue(), "generate") == ["slow"]
    quiet = io.StringIO()
    off = Progress("generate", "puma560", enabled=False, stream=quiet)
    with off.step("slow"):
        pass
    assert quiet.getvalue() == "" and "slow" in off.seconds


def _run(argv: list[str], capsys) -> tuple[int, str, str]:
    code = main(argv)
    res = capsys.readouterr()
    return code, res.out, res.err


COMMANDS = {
    "generate": lambda tmp: ["generate", PLANAR2R, "--out", str(tmp)],
    "singularities": lambda tmp: ["singularities", PLANAR2R, "--format", "json"],
    "report": lambda tmp: ["report", PLANAR2R, "--no-verify", "-o", str(tmp)],
    "verify": lambda tmp: ["verify", PLANAR2R, "--configs", "2"],
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_progress_goes_to_stderr_only_and_quiet_silences_it(command, tmp_path, capsys,
                                                             monkeypatch, gcc_only):
    # gcc_only: the stages are the same with one compiler; the planar 2R's full matrix is
    # test_codegen_generated's
    monkeypatch.setattr(derive.printing.progress, "THRESHOLD_SECONDS", 0.0)  # all stages print
    code, out, err = _run(COMMANDS[command](tmp_path / "a"), capsys)
    assert code == 0, err
    stages = progress_lines(err, command)
    assert stages, err
    assert all(line.startswith(f"derive {command} planar2r: ") for line in err.splitlines()
               if LINE.match(line))
    assert " done in " not in out and "derive " + command + " planar2r:" not in out
    if command == "singularities":
        assert json.loads(out)["name"] == "planar2r"        # stdout is the JSON, nothing else
    code, out_quiet, err_quiet = _run(COMMANDS[command](tmp_path / "b") + ["--quiet"], capsys)
    assert code == 0
    assert progress_lines(err_quiet, command) == [] and " done in " not in err_quiet
    if command in ("singularities", "verify"):
        assert out_quiet == out                            # the output does not change
