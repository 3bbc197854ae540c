"""Task rows: which rows of the twist [vx, vy, vz, wx, wy, wz] an inverse-kinematics function
controls.

A spec may name them explicitly::

    tasks:
      pose: [vx, vy, wz]        # the first task's functions are unsuffixed: <name>_rates_pinv
      position: [vx, vy]        # later tasks add their name: <name>_rates_pinv_position

Without ``tasks`` there is one task: the rows of the base-frame Jacobian that are not
identically zero (a planar arm gets vx, vy, wz; a SCARA vx, vy, vz, wz; a 6R arm all six).
The header of the generated code states the rows each function uses.
"""
from __future__ import annotations

from collections.abc import Callable

import sympy as sp
import yaml

from derive.spec.yamlnodes import Doc

ROWS = ("vx", "vy", "vz", "wx", "wy", "wz")
_NAME_OK = set("abcdefghijklmnopqrstuvwxyz0123456789_")


def load_tasks(doc: Doc, node: yaml.Node) -> tuple[tuple[str, tuple[int, ...]], ...]:
    """``tasks:`` of a spec: name -> list of row names, validated (file, line, field)."""
    fields = doc.mapping(node, "tasks")
    if not fields:
        raise doc.error(node, "tasks", "empty task mapping (omit it for the default rows)")
    out = []
    for name, (knode, vnode) in fields.items():
        where = f"tasks.{name}"
        if not name or not set(name) <= _NAME_OK or not name[0].isalpha():
            raise doc.error(knode, where, f"task name {name!r} must be lower-case letters, "
                            "digits and underscores, starting with a letter")
        items = doc.sequence(vnode, where)
        rows = []
        for it in items:
            text = doc.string(it, where)
            if text not in ROWS:
                raise doc.error(it, where, f"unknown twist row {text!r} (vx, vy, vz, wx, wy, "
                                "wz: [v; w] in the base frame)")
            if ROWS.index(text) in rows:
                raise doc.error(it, where, f"row {text!r} listed twice")
            rows.append(ROWS.index(text))
        if not rows:
            raise doc.error(vnode, where, "a task needs at least one row")
        out.append((name, tuple(sorted(rows))))
    return tuple(out)


def default_rows(J: sp.Matrix, nonzero: Callable[[sp.Expr], bool]) -> tuple[int, ...]:
    """Rows of the Jacobian that are not identically zero. ``nonzero(entry)``: whether an
    entry is (:func:`derive.kinematics.numeric.expands_nonzero`, which answers as
    ``sp.expand(entry) != 0`` does; this module comes before the kinematics)."""
    return tuple(r for r in range(6) if any(nonzero(e) for e in J.row(r)))


def tasks_of(spec, J: sp.Matrix, nonzero: Callable[[sp.Expr], bool]
             ) -> tuple[tuple[str, tuple[int, ...], bool], ...]:
    """(name, rows, explicit) for every task of a spec; the first one is the primary
    (``nonzero`` as for :func:`default_rows`)."""
    given = getattr(spec, "tasks", ())
    if given:
        return tuple((name, rows, True) for name, rows in given)
    return (("task", default_rows(J, nonzero), False),)


def row_names(rows: tuple[int, ...]) -> str:
    return ", ".join(ROWS[r] for r in rows)
