"""Reading XML with the line of every element, hardened against entity tricks.

URDF carries its values in attributes, so an element here is its tag, attributes, line and
children; text content is dropped. ``xml.etree`` keeps no line numbers, so the tree is built
from expat's events directly. A document type declaration is rejected outright: with no DTD
there are no entity declarations, so neither entity expansion ("billion laughs") nor external
entity reads can happen, and expat itself refuses any undefined entity reference. Processing
instructions and XML versions other than 1.0 are refused too. Nesting is bounded
(``MAX_DEPTH``).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from xml.parsers import expat

from derive.errors import SpecError
from derive.spec.inputfile import read_input

MAX_BYTES = 20_000_000
MAX_DEPTH = 100


@dataclass
class Element:
    tag: str                 # as written, namespace prefix included ("xacro:macro")
    attrib: dict[str, str]
    line: int
    children: list["Element"] = field(default_factory=list)

    def find_all(self, tag: str) -> list["Element"]:
        """Direct children with this tag."""
        return [c for c in self.children if c.tag == tag]


class _Rejected(Exception):
    def __init__(self, message: str, line: int) -> None:
        super().__init__(message)
        self.message = message
        self.line = line


def parse_xml(raw: bytes, path: str) -> Element:
    """The element tree of ``raw``; any XML error or DTD is a SpecError naming the line."""
    parser = expat.ParserCreate()
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    stack: list[Element] = []
    roots: list[Element] = []

    def start(tag: str, attrib: dict[str, str]) -> None:
        if len(stack) >= MAX_DEPTH:
            raise _Rejected(f"elements nested more than {MAX_DEPTH} levels deep",
                            parser.CurrentLineNumber)
        el = Element(tag, attrib, parser.CurrentLineNumber)
        (stack[-1].children if stack else roots).append(el)
        stack.append(el)

    def end(tag: str) -> None:
        stack.pop()

    def reject(what: str):
        def handler(*_args) -> None:
            raise _Rejected(f"{what} is not allowed in a URDF (no DTDs, entities or "
                            "processing instructions)",
                            parser.CurrentLineNumber)
        return handler

    def declaration(version: str | None, encoding: str | None, standalone: int) -> None:
        if version != "1.0":
            raise _Rejected(f"XML version {version!r} is not supported (1.0 only)",
                            parser.CurrentLineNumber)

    parser.XmlDeclHandler = declaration
    parser.ProcessingInstructionHandler = reject("a processing instruction")
    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = reject("a DOCTYPE declaration")
    parser.EntityDeclHandler = reject("an entity declaration")
    parser.UnparsedEntityDeclHandler = reject("an entity declaration")
    parser.ExternalEntityRefHandler = reject("an external entity reference")
    try:
        parser.Parse(raw, True)
    except _Rejected as exc:
        raise SpecError(exc.message, file=path, line=exc.line) from None
    except expat.ExpatError as exc:
        raise SpecError(f"invalid XML: {expat.ErrorString(exc.code)}", file=path,
                        line=exc.lineno) from None
    except (ValueError, LookupError) as exc:  # e.g. an encoding Python does not know
        raise SpecError(f"invalid XML: {exc}", file=path, line=1) from None
    if len(roots) != 1:
        raise SpecError("invalid XML: no root element", file=path)
    return roots[0]


def read_xml(path: str) -> Element:
    """Parse the file at ``path``; I/O failures are SpecErrors too."""
    raw = read_input(path, MAX_BYTES)
    return parse_xml(raw, path)
