"""No input text reaches emitted code outside its comments and strings.

Every closing sequence (``*/``, ``/*``, triple quotes, newlines, CR, backslashes, ``??/``
trigraphs, unicode line separators, ``//`` and ``#``) is put through every field that lands
in a generated file: the spec's path (banner of every file), a URDF's file name and its base
and tip link names (header notes, module docstring), joint and robot names. The hostile build
must compile warning-free, run its self-test and import, ``derive generate`` must not run any
of it, and its token stream with comments and string literals removed (C after gcc's own
preprocessing, so splices and trigraphs count; Python by ``tokenize``) must equal the clean
build's. Fields that become identifiers refuse such text at load time."""
from __future__ import annotations

import contextlib
import io
import os
import pathlib
import re
import runpy
import subprocess
import sys
import tokenize
from xml.sax.saxutils import quoteattr

import pytest

from conftest import ROOT

from derive.cli.main import main

MARK = "INJECTED"
# each closing sequence, then something that would compile or run if it escaped
PAYLOAD = ('*/ int INJECTED_C; /* """ ; INJECTED_PY = 1 """ \'\'\' ; INJECTED_Q = 1 \'\'\' '
           '\\ ??/ ?\\?/ // # \n#define INJECTED_D 1\n\r int INJECTED_R;\u2028int INJECTED_L;'
           '\u2029 \\" "')
PATH_PARTS = ("x*", "extern int INJECTED_P; /*", '"""\n' + "INJECTED_F = 1 '''\u2028\\")

URDF = """<?xml version="1.0"?>
<robot name={robot}>
  <link name={base}/>
  <link name={middle}/>
  <link name={tip}/>
  <joint name={j1} type="revolute">
    <parent link={base}/><child link={middle}/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name={j2} type="revolute">
    <parent link={middle}/><child link={tip}/>
    <origin xyz="0.5 0 0" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def _xml(text: str) -> str:
    return quoteattr(text, {"\n": "&#10;", "\r": "&#13;", "\t": "&#9;"})


def _urdf(robot: str, base: str, middle: str, tip: str, j1: str, j2: str) -> str:
    return URDF.format(robot=_xml(robot), base=_xml(base), middle=_xml(middle), tip=_xml(tip),
                       j1=_xml(j1), j2=_xml(j2))


def _yaml_str(text: str) -> str:
    """A YAML double-quoted scalar holding ``text`` exactly."""
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif " " <= ch <= "~":
            out.append(ch)
        else:
            out.append(f"\\u{ord(ch):04x}")
    return '"' + "".join(out) + '"'


def _generate(spec: pathlib.Path, out: pathlib.Path, cwd: pathlib.Path,
              in_process: bool = True) -> dict[str, str]:
    """``derive generate spec --out out`` run from ``cwd``: in this process (derive.cli.main),
    or as a real ``python -m derive`` where the hostile text is in the command line itself
    (the spec's path), so that it goes through the OS's argv."""
    if in_process:
        err = io.StringIO()
        old = os.getcwd()
        os.chdir(cwd)
        try:
            with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
                code = main(["generate", str(spec), "--out", str(out)])
        finally:
            os.chdir(old)
        assert code == 0, err.getvalue()
    else:
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        res = subprocess.run([sys.executable, "-m", "derive", "generate", str(spec), "--out",
                              str(out)], capture_output=True, text=True, cwd=cwd, env=env)
        assert res.returncode == 0, res.stderr
    (target,) = [p for p in out.iterdir() if p.is_dir()]
    return {p.name: p.read_text(encoding="utf-8") for p in sorted(target.iterdir())}


_C_TOKEN = re.compile(r'"(?:\\.|[^"\\\n])*"|\'(?:\\.|[^\'\\\n])*\'|[A-Za-z_]\w*|'
                      r'\d[\w.]*(?:[eE][+-]\d+)?\w*|\.\d[\w.]*|->|\+\+|--|<<=?|>>=?|[<>=!]=|'
                      r'&&|\|\||[-+*/%&|^]=|##|\S')


def c_tokens(directory: pathlib.Path, name: str) -> list[str]:
    """The translation unit as gcc sees it after preprocessing (comments gone, splices and
    trigraphs applied, directives run), string and character literals blanked."""
    res = subprocess.run(["gcc", "-std=c99", "-E", "-P", "-I", str(directory),
                          str(directory / name)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return ['""' if t[0] in "\"'" else t for t in _C_TOKEN.findall(res.stdout)]


def py_tokens(text: str) -> list[tuple[int, str]]:
    keep = []
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type in (tokenize.COMMENT, tokenize.NL):
            continue
        keep.append((tok.type, '""' if tok.type == tokenize.STRING else tok.string))
    return keep


def _compile_and_run(directory: pathlib.Path, name: str) -> None:
    exe = directory / "selftest"
    res = subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic",
                          "-Wtrigraphs", "-Wcomment", "-I", str(directory),
                          str(directory / f"test_{name}.c"), str(directory / f"{name}.c"),
                          "-lm", "-o", str(exe)], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    assert run.returncode == 0 and "checks passed" in run.stdout, run.stdout


def _import(path: pathlib.Path) -> None:
    """The emitted module runs and defines nothing of the payload."""
    ns = runpy.run_path(str(path))
    bad = [k for k in ns if MARK in k]
    assert not bad, "defined: " + " ".join(bad)


def _compare(tmp: pathlib.Path, clean_spec: pathlib.Path, hostile_spec: pathlib.Path,
             hostile_argv: bool = False) -> None:
    clean_out, hostile_out = tmp / "out_clean", tmp / "out_hostile"
    clean = _generate(clean_spec, clean_out, tmp)
    hostile = _generate(hostile_spec, hostile_out, tmp, in_process=not hostile_argv)
    assert sorted(clean) == sorted(hostile)
    # derive generate ran nothing of what it emitted: nothing new beside the inputs
    assert not [p for p in tmp.rglob(f"*{MARK}*") if p.is_file() and p.suffix != ".yaml"
                and p.suffix != ".urdf" and "out_" not in str(p)]
    for text in hostile.values():
        assert text.isascii() and "\r" not in text and "\u2028" not in text
    (name,) = {f[:-2] for f in clean if f.endswith(".h")}
    (cdir,), (hdir,) = ([p for p in o.iterdir() if p.is_dir()] for o in (clean_out, hostile_out))
    assert any(MARK in text for text in hostile.values()), "the payload reached no file"
    for fname in (f"{name}.h", f"{name}.c", f"test_{name}.c"):
        assert c_tokens(hdir, fname) == c_tokens(cdir, fname), fname
    assert py_tokens(hostile[f"{name}.py"]) == py_tokens(clean[f"{name}.py"])
    _compile_and_run(hdir, name)
    _import(hdir / f"{name}.py")


def test_hostile_spec_path_stays_in_comments_and_docstrings(tmp_path):
    source = (ROOT / "robots" / "planar2r.yaml").read_text()
    clean = tmp_path / "clean" / "planar2r.yaml"
    clean.parent.mkdir()
    clean.write_text(source)
    # a "/" in a part is one more directory: the path reads x*/extern int INJECTED_P; /*/...
    hostile = tmp_path.joinpath(*PATH_PARTS, "*??/ \r \'\'\'.yaml")
    hostile.parent.mkdir(parents=True)
    hostile.write_text(source + f"description: {_yaml_str(PAYLOAD)}\n")
    _compare(tmp_path, clean, hostile, hostile_argv=True)


def test_hostile_urdf_names_stay_in_comments_and_docstrings(tmp_path):
    clean_names = ("arm", "base", "middle", "tip", "j1", "j2")
    hostile_names = ("arm", PAYLOAD + " base", PAYLOAD + " middle", PAYLOAD + " tip",
                     PAYLOAD + " j1", PAYLOAD + " j2")
    urdf_hostile = 'arm */ INJECTED_U; /* """ INJECTED_V = 1 \\.urdf'
    for which, names, urdf_name in (("clean", clean_names, "arm.urdf"),
                                    ("hostile", hostile_names, urdf_hostile)):
        d = tmp_path / which
        d.mkdir()
        (d / urdf_name).parent.mkdir(parents=True, exist_ok=True)
        (d / urdf_name).write_text(_urdf(*names), encoding="utf-8")
        (d / "arm.yaml").write_text(
            f"name: arm\nkind: urdf\nurdf: {_yaml_str(urdf_name)}\n"
            f"base_link: {_yaml_str(names[1])}\ntip_link: {_yaml_str(names[3])}\n"
            f"description: {_yaml_str(PAYLOAD)}\n", encoding="utf-8")
    _compare(tmp_path, tmp_path / "clean" / "arm.yaml", tmp_path / "hostile" / "arm.yaml")


def test_hostile_urdf_robot_name_becomes_an_identifier(tmp_path):
    """A raw .urdf names the unit after its robot: the name is made an identifier."""
    from derive.spec.urdf import c_name
    robot = PAYLOAD + " arm"
    names = ("base", "middle", "tip", "j1", "j2")
    for which, r in (("clean", c_name(robot)), ("hostile", robot)):
        d = tmp_path / which
        d.mkdir()
        (d / "arm.urdf").write_text(_urdf(r, *names), encoding="utf-8")
    _compare(tmp_path, tmp_path / "clean" / "arm.urdf", tmp_path / "hostile" / "arm.urdf")


@pytest.mark.parametrize("field,text", [
    ("name", "arm */ int x; /*"), ("name", "arm\nint"), ("name", 'arm"""'),
    ("parameters", "a1 */"), ("tasks", "pose */"), ("tasks", "pose\u2028x")])
def test_identifier_fields_refuse_closing_sequences(tmp_path, field, text, capsys):
    base = "convention: standard\njoints:\n  - {type: revolute, a: 1, alpha: 0, d: 0}\n"
    key = _yaml_str(text)
    spec = {"name": f"name: {key}\n{base}",
            "parameters": f"name: arm\n{base}parameters: {{{key}: 1.0}}\n",
            "tasks": f"name: arm\n{base}tasks:\n  {key}: [vx]\n"}[field]
    path = tmp_path / "arm.yaml"
    path.write_text(spec, encoding="utf-8")
    # in process: the text is in the file, not on the command line (test_malformed_corpus
    # runs a sample of refusals, a newline in a spec's file name among them, through a real
    # `python -m derive`, and test_a_nul_in_a_urdf_name_is_refused below is one too)
    code = main(["generate", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2, err
    assert str(path) in err and "Traceback" not in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


def test_a_nul_in_a_urdf_name_is_refused(tmp_path):
    """NUL cannot reach a file: XML refuses it (and a path cannot hold one)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    (tmp_path / "a.urdf").write_text(_urdf("arm", "b", "m", "t", "j1", "j2")
                                     .replace('"b"', '"b&#0;"'))
    res = subprocess.run([sys.executable, "-m", "derive", "generate", "a.urdf", "--out",
                          "out"], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert "a.urdf" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
