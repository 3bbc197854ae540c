"""Text from inputs made inert where it lands in emitted code.

Spec paths, URDF file, link and joint names, descriptions and the documentation built from
them appear in generated files only inside comments and docstrings; identifiers (the spec
name, parameter, variable and task names) are refused at load time unless they are
identifiers. These filters (jinja2 ``c_comment`` and ``py_doc``) make sure no text can close
its comment or string, start a preprocessor line, splice lines or trip a compiler warning:
the output is printable ASCII, with every other character written as an escape.
"""
from __future__ import annotations


def _escaped(ch: str) -> str:
    code = ord(ch)
    if ch == "\n":
        return "\\n"
    if ch == "\t":
        return "\\t"
    if ch == "\r":
        return "\\r"
    if code < 0x100:
        return f"\\x{code:02x}"
    if code < 0x10000:
        return f"\\u{code:04x}"
    return f"\\U{code:08x}"


def printable_ascii(text: str) -> str:
    """``text`` with every character outside printable ASCII (newlines, NUL, U+2028, any
    non-ASCII letter) written as a Python-style escape (\\n, \\x00, \\u2028)."""
    return "".join(ch if " " <= ch <= "~" else _escaped(ch) for ch in text)


def _replace_all(text: str, pairs: tuple[tuple[str, str], ...]) -> str:
    changed = True
    while changed:
        changed = False
        for old, new in pairs:
            if old in text:
                text = text.replace(old, new)
                changed = True
    return text


def c_comment(text: str) -> str:
    """One line of a C block comment: no ``*/`` (closes it), no ``/*`` (-Wcomment), no ``??``
    (a trigraph: ``??/`` is a backslash), no line break, printable ASCII only."""
    return _replace_all(printable_ascii(text), (("*/", "* /"), ("/*", "/ *"), ("??", "? ?")))


def py_doc(text: str) -> str:
    """Text inside a ``\"\"\"`` docstring: line breaks kept, every backslash and double
    quote escaped (so nothing closes the string or forms an escape of its own), everything
    else outside printable ASCII escaped. The docstring's value is the original text."""
    return "\n".join(_py_line(line) for line in text.split("\n"))


def _py_line(line: str) -> str:
    out = []
    for ch in line:
        if ch == "\\":
            out.append("\\\\")
        elif ch == '"':
            out.append('\\"')
        elif " " <= ch <= "~":
            out.append(ch)
        else:
            out.append(_escaped(ch))
    return "".join(out)
