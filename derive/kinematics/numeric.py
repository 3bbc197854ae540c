"""Numeric evaluation of symbolic results, for checks, references and `--at`.

Expressions are compiled once into a straight-line program over their unique subtrees (sympy
hash-conses equal subtrees, so a subtree shared by many Jacobian entries is evaluated once)
and run with numpy or mpmath. Printing an unsimplified 7-joint Jacobian to Python source, as
``lambdify`` does, costs seconds; walking it costs milliseconds. Node kinds outside the table
below fall back to ``lambdify`` of that subtree alone.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import mpmath
import numpy as np
import sympy as sp

# sympy function class -> (numpy function, mpmath function name)
_FUNCTIONS: dict[type, tuple[Callable, str]] = {
    sp.sin: (np.sin, "sin"), sp.cos: (np.cos, "cos"), sp.tan: (np.tan, "tan"),
    sp.asin: (np.arcsin, "asin"), sp.acos: (np.arccos, "acos"), sp.atan: (np.arctan, "atan"),
    sp.exp: (np.exp, "exp"), sp.log: (np.log, "log"), sp.Abs: (np.abs, "fabs"),
    sp.sign: (np.sign, "sign"),
}

# instruction codes
_CONST, _ARG, _ADD, _MUL, _POWI, _SQRT, _RSQRT, _POW, _FUNC, _ATAN2, _OTHER = range(11)


class Program:
    """A straight-line program computing ``exprs`` from ``args``; :meth:`run` evaluates it."""

    def __init__(self, exprs: Sequence[sp.Expr], args: Sequence[sp.Symbol]):
        self.args = list(args)
        self.code: list[tuple] = []
        slot: dict[sp.Basic, int] = {}
        for k, a in enumerate(self.args):
            slot[a] = len(self.code)
            self.code.append((_ARG, k))
        self._slot = slot
        self.outputs = [self._compile(sp.sympify(e), slot) for e in exprs]
        self._mp_constants: dict[int, dict[int, Any]] = {}   # mpmath precision -> constants
        self._covered: dict[int, int] = {}     # mpmath precision -> code length converted

    def add(self, exprs: Sequence[sp.Expr]) -> list[int]:
        """Compile more expressions into this program (sharing its subtrees); their slots,
        for :class:`Reuse`. A symbol that is not an argument raises ValueError, as in the
        constructor (instructions already emitted stay, unused)."""
        return [self._compile(sp.sympify(e), self._slot) for e in exprs]

    def _emit(self, node: sp.Basic, slot: dict, instr: tuple) -> int:
        slot[node] = len(self.code)
        self.code.append(instr)
        return slot[node]

    def _compile(self, root: sp.Basic, slot: dict) -> int:
        # iterative post-order: unsimplified expressions nest deeper than the recursion limit
        stack: list[tuple[sp.Basic, bool]] = [(root, False)]
        while stack:
            node, ready = stack.pop()
            if node in slot:
                continue
            if node.is_Number or node.is_NumberSymbol:
                self._emit(node, slot, (_CONST, node, float(node)))
                continue
            if node.is_Symbol:
                raise ValueError(f"symbol {node} is not an argument")
            kind = self._kind(node)
            if kind == _OTHER:
                free = sorted(node.free_symbols, key=sp.default_sort_key)
                for s in free:
                    if s not in slot:
                        raise ValueError(f"symbol {s} is not an argument")
                # compiled here, once per program, for both precisions
                self._emit(node, slot, (_OTHER, [slot[s] for s in free],
                                        sp.lambdify(free, node, modules="numpy"),
                                        sp.lambdify(free, node, modules="mpmath")))
                continue
            children = self._children(node, kind)
            if not ready:
                stack.append((node, True))
                stack.extend((c, False) for c in children if c not in slot)
                continue
            ids = [slot[c] for c in children]
            if kind in (_ADD, _MUL):
                self._emit(node, slot, (kind, ids))
            elif kind == _POWI:
                self._emit(node, slot, (_POWI, ids[0], int(node.exp)))
            elif kind in (_SQRT, _RSQRT):
                self._emit(node, slot, (kind, ids[0]))
            elif kind == _POW:
                self._emit(node, slot, (_POW, ids[0], ids[1]))
            elif kind == _FUNC:
                self._emit(node, slot, (_FUNC, type(node), ids[0]))
            else:
                self._emit(node, slot, (_ATAN2, ids[0], ids[1]))
        return slot[root]

    @staticmethod
    def _kind(node: sp.Basic) -> int:
        if node.is_Add:
            return _ADD
        if node.is_Mul:
            return _MUL
        if node.is_Pow:
            e = node.exp
            if e.is_Integer:
                return _POWI
            if e == sp.S.Half:
                return _SQRT
            if e == -sp.S.Half:
                return _RSQRT
            return _POW
        if type(node) in _FUNCTIONS and len(node.args) == 1:
            return _FUNC
        if isinstance(node, sp.atan2):
            return _ATAN2
        return _OTHER

    @staticmethod
    def _children(node: sp.Basic, kind: int) -> list[sp.Basic]:
        if kind in (_POWI, _SQRT, _RSQRT):
            return [node.base]
        if kind == _POW:
            return [node.base, node.exp]
        return list(node.args)

    def _constants(self) -> dict[int, Any]:
        """The program's constants as mpmath numbers at the working precision, each
        evaluated by sympy to 5 more digits, once per precision (evaluating them on every
        run was a good part of a run)."""
        got = self._mp_constants.setdefault(mpmath.mp.prec, {})
        for i in range(self._covered.get(mpmath.mp.prec, 0), len(self.code)):
            instr = self.code[i]                 # the code since the last call (add grows it)
            if instr[0] == _CONST:
                got[i] = mpmath.mpmathify(sp.N(instr[1], mpmath.mp.dps + 5))
        self._covered[mpmath.mp.prec] = len(self.code)
        return got

    def run(self, values: Sequence[Any], *, precision: str = "numpy") -> list[Any]:
        """The outputs at argument ``values``: numpy arrays or scalars (broadcast like the
        arguments) with ``precision="numpy"``, mpmath numbers at the caller's working
        precision with ``precision="mpmath"``."""
        mp = precision == "mpmath"
        if len(values) != len(self.args):
            raise ValueError(f"{len(self.args)} arguments expected, {len(values)} given")
        reg: list[Any] = [None] * len(self.code)
        constants = self._constants() if mp else None
        for i, instr in enumerate(self.code):
            reg[i] = _value(instr, i, reg, values, mp, constants)
        return [reg[k] for k in self.outputs]


def _value(instr: tuple, i: int, reg: list[Any], values: Any, mp: bool,
           constants: Mapping[int, Any] | None) -> Any:
    """Slot i's value (instruction ``instr``) from the registers it reads: in mpmath at the
    working precision (``mp``; ``constants``: the program's constants converted there, by
    slot) or in numpy."""
    op = instr[0]
    if op == _ARG:
        v = values[instr[1]]
        return mpmath.mpmathify(v) if mp else v
    if op == _CONST:
        return constants[i] if mp else instr[2]  # type: ignore[index]
    if op == _ADD:
        ids = instr[1]
        acc = reg[ids[0]]
        for j in ids[1:]:
            acc = acc + reg[j]
        return acc
    if op == _MUL:
        ids = instr[1]
        acc = reg[ids[0]]
        for j in ids[1:]:
            acc = acc * reg[j]
        return acc
    if op == _POWI:
        return reg[instr[1]] ** instr[2]
    if op == _SQRT:
        return mpmath.sqrt(reg[instr[1]]) if mp else np.sqrt(reg[instr[1]])
    if op == _RSQRT:
        return 1 / (mpmath.sqrt(reg[instr[1]]) if mp else np.sqrt(reg[instr[1]]))
    if op == _POW:
        return (mpmath.power(reg[instr[1]], reg[instr[2]]) if mp
                else np.power(reg[instr[1]], reg[instr[2]]))
    if op == _FUNC:
        fnp, fmp = _FUNCTIONS[instr[1]]
        return getattr(mpmath, fmp)(reg[instr[2]]) if mp else fnp(reg[instr[2]])
    if op == _ATAN2:
        return (mpmath.atan2(reg[instr[1]], reg[instr[2]]) if mp
                else np.arctan2(reg[instr[1]], reg[instr[2]]))
    _, ids, f_np, f_mp = instr
    return (f_mp if mp else f_np)(*[reg[j] for j in ids])


def _operands(instr: tuple) -> list[int]:
    """The slots an instruction reads (an _OTHER reads its free symbols' slots)."""
    op = instr[0]
    if op in (_ADD, _MUL, _OTHER):
        return list(instr[1])
    if op in (_POWI, _SQRT, _RSQRT):
        return [instr[1]]
    if op in (_POW, _ATAN2):
        return [instr[1], instr[2]]
    if op == _FUNC:
        return [instr[2]]
    return []


class Reuse:
    """Parts of one :class:`Program` run in mpmath at changing arguments, every value kept
    while the arguments it depends on keep their values (at the same precision).

    The expression functions of a unit evaluated at one configuration share every subtree
    in q alone (FK, J, the analytical Jacobians, J-dot at each unit q-dot); compiled into
    one program they are computed once. Each value is the same operation on the same
    operands as in :meth:`Program.run`, so the results are identical."""

    def __init__(self, program: Program) -> None:
        self.program = program
        self.masks: list[int] = []        # per slot: the arguments it depends on (bits)
        self.reg: list[Any] = []
        self.version: list[int] = []      # the version of its mask the register holds
        self.current: dict[int, tuple[tuple, int]] = {}    # mask -> (argument key, version)
        self.plans: dict[tuple[int, ...], list[int]] = {}

    def _extend(self) -> None:
        code = self.program.code
        for i in range(len(self.masks), len(code)):
            instr = code[i]
            mask = 1 << instr[1] if instr[0] == _ARG else 0
            for j in _operands(instr):
                mask |= self.masks[j]
            self.masks.append(mask)
            self.reg.append(None)
            self.version.append(-1)

    def _plan(self, outputs: tuple[int, ...]) -> list[int]:
        got = self.plans.get(outputs)
        if got is None:
            code, need, stack = self.program.code, set(), list(outputs)
            while stack:
                i = stack.pop()
                if i not in need:
                    need.add(i)
                    stack.extend(_operands(code[i]))
            got = self.plans[outputs] = sorted(need)
        return got

    def run(self, outputs: Sequence[int], values: Mapping[int, Any]) -> list[Any]:
        """The values of the slots ``outputs`` with argument k at ``values[k]`` (every
        argument they depend on given), in mpmath at the working precision."""
        self._extend()
        plan = self._plan(tuple(outputs))
        code, masks, reg, version = self.program.code, self.masks, self.reg, self.version
        prec = mpmath.mp.prec
        live: dict[int, int] = {}         # mask -> its version for these arguments
        for mask in {masks[i] for i in plan}:
            key = (prec, tuple(values[k] for k in range(mask.bit_length()) if mask >> k & 1))
            old = self.current.get(mask)
            if old is None:
                old = self.current[mask] = (key, 0)
            elif old[0] != key:
                old = self.current[mask] = (key, old[1] + 1)
            live[mask] = old[1]
        constants = self.program._constants()
        for i in plan:
            v = live[masks[i]]
            if version[i] == v:
                continue
            reg[i] = _value(code[i], i, reg, values, True, constants)
            version[i] = v
        return [reg[k] for k in outputs]


PROBE = (0.5, -0.75, 1.25, -0.3, 0.9, -1.1, 0.2)   # fixed values, symbol k (by name): k % 7


def expands_nonzero(e: sp.Expr) -> bool:
    """``sp.expand(e) != 0``. An expansion keeps the value, so an entry whose value at fixed
    values of its symbols (:data:`PROBE`, 30 digits) is clearly not 0 is answered without
    expanding it (a long Jacobian entry, or a sum of squared entries of R, of a 7-joint arm
    expands for a good while); near 0 the expansion decides."""
    if e is sp.S.Zero:
        return False
    symbols = sorted(e.free_symbols, key=lambda x: x.name)
    try:
        with mpmath.workdps(30):
            v = Program([e], symbols).run([mpmath.mpf(PROBE[k % len(PROBE)])
                                           for k in range(len(symbols))], precision="mpmath")[0]
            if abs(v) > mpmath.mpf(10) ** -12:
                return True
    except (ValueError, TypeError, ZeroDivisionError, ArithmeticError):
        pass
    return sp.expand(e) != 0


def evaluator(exprs: sp.Matrix | sp.Expr, args: Sequence[sp.Symbol],
              values: Mapping[sp.Symbol, sp.Expr] | None = None) -> Callable[..., np.ndarray]:
    """f(*arg_values) -> ndarray of the matrix's shape (plus the arguments' broadcast shape),
    with geometry substituted from ``values``."""
    M = sp.Matrix(exprs) if not isinstance(exprs, sp.MatrixBase) else exprs
    if values:
        M = M.xreplace(dict(values))
    shape = M.shape
    program = Program(list(M), list(args))

    def call(*xs: object) -> np.ndarray:
        batch = np.broadcast(*xs).shape if xs else ()
        dtype = np.result_type(*xs, float) if xs else float
        arrays = [np.asarray(x, dtype=dtype) for x in xs]
        flat = [np.broadcast_to(np.asarray(v, dtype=dtype), batch)
                for v in program.run(arrays)]
        return np.stack(flat).reshape(shape + batch) if flat else np.zeros(shape, dtype)
    return call
