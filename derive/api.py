"""The Python API: ``derive.load(path)`` and the model it returns.

Everything the command line does, for notebooks and scripts. Results are sympy matrices and
expressions in ``q1..qN`` (closed chains: their variables) and the parameter names; in Jupyter
they display in the seeds' compact notation (s1, c23) through ``_repr_latex_``. The command
line (:mod:`derive.cli`) is a layer over this module, so the two cannot disagree.
"""
from __future__ import annotations

import json
import pathlib
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from derive.errors import SpecError
from derive.printing import notation
from derive.printing.progress import Progress

_JOINT = re.compile(r"q(\d+)\Z")


def _joints_of(expr: Any) -> tuple[sp.Symbol, ...]:
    """q1..qK up to the highest joint variable an expression uses: the compact notation
    numbers s_i, c_i by position in this tuple."""
    found = {int(m.group(1)): s for s in sp.sympify(expr).free_symbols
             if (m := _JOINT.match(s.name))}
    top = max(found, default=0)
    return tuple(found.get(i, sp.Symbol(f"q{i}")) for i in range(1, top + 1))


class Matrix(sp.MutableDenseMatrix):
    """A sympy matrix that Jupyter shows in the seeds' notation (s1 = sin(q1), c23 = ...)."""

    def _repr_latex_(self) -> str:
        latex = _latex_of(self)
        rows = [" & ".join(latex(self[r, c]) for c in range(self.cols))
                for r in range(self.rows)]
        return "$\\displaystyle \\begin{bmatrix}" + " \\\\ ".join(rows) + "\\end{bmatrix}$"


def _latex_of(M: sp.Matrix) -> Callable[[sp.Expr], str]:
    joints = _joints_of(sp.Add(*[e for e in M if e.free_symbols]) if M else 0)
    return lambda e: notation.latex(e, joints)


def _matrix(M: sp.Matrix) -> Matrix:
    return Matrix(M)


@dataclass(frozen=True)
class Factor:
    """One factor of a determinant: ``expression = 0`` is a singularity condition."""

    expression: sp.Expr
    multiplicity: int
    joints: tuple[sp.Symbol, ...]
    label: str
    solutions: tuple[sp.Expr, ...] = ()

    def _repr_latex_(self) -> str:
        power = f"^{{{self.multiplicity}}}" if self.multiplicity > 1 else ""
        text = notation.latex(self.expression, _joints_of(self.expression))
        label = f" \\quad \\text{{{_latex_text(self.label)}}}" if self.label else ""
        return f"$\\left({text}\\right){power} = 0{label}$" if power else f"${text} = 0{label}$"


def _latex_text(text: str) -> str:
    return re.sub(r"([\\{}$&#%_^~])", r"\\\1", text)


@dataclass(frozen=True)
class Determinant:
    """det of the task Jacobian (or of one maximal minor): constant times the factors."""

    expression: sp.Expr
    constant: sp.Expr
    factors: tuple[Factor, ...]
    columns: tuple[sp.Symbol, ...]

    def _repr_latex_(self) -> str:
        joints = _joints_of(self.expression)
        lines = [f"\\det = {notation.latex(self.expression, joints)}"]
        lines += [f"{notation.latex(f.expression, joints)} = 0" for f in self.factors]
        return "$\\begin{aligned}" + " \\\\ ".join(lines) + "\\end{aligned}$"


@dataclass(frozen=True)
class Singularities:
    """The result of ``derive singularities`` as objects: :attr:`json` is the command's JSON
    (``--format json``), :attr:`determinant` and :attr:`minors` the same data as sympy."""

    rows: tuple[str, ...]
    determinant: Determinant
    minors: tuple[Determinant, ...]
    json: dict
    analysis: Any = field(repr=False, compare=False)      # derive.analysis.singularities
    conditions: Any = field(repr=False, compare=False)
    minor_conditions: Any = field(repr=False, compare=False)
    local: Any = field(default=None, repr=False, compare=False)

    @property
    def factors(self) -> tuple[Factor, ...]:
        return self.determinant.factors

    def _repr_latex_(self) -> str:
        return self.determinant._repr_latex_()


@dataclass(frozen=True)
class ClosedSingularities:
    """A closed chain's singularity conditions: :attr:`conditions` (gain: det K* = 0, loss,
    constraint, det K), each with ``kind``, ``constant`` and ``factors`` (``expression``,
    ``multiplicity``, ``variables``, ``label``); :attr:`json` is ``--format json``."""

    rows: tuple[str, ...]
    json: dict
    conditions: tuple[Any, ...]
    model: Any = field(repr=False, compare=False)

    def _repr_latex_(self) -> str:
        from derive.printing import closed as printing
        lines = [f"\\text{{{c.kind}}}: " + ", ".join(
            printing.latex(f.expression, self.model.spec) + " = 0" for f in c.factors)
            for c in self.conditions if c.constant is not None and c.factors]
        return "$\\begin{aligned}" + " \\\\ ".join(lines) + "\\end{aligned}$"


class NotApplicable(SpecError):
    """A quantity asked of a model it does not apply to (J-dot of a closed chain, K* of an
    open one)."""


class Model:
    """One spec file, loaded: a serial chain (DH table or URDF) or a closed chain.

    Serial chains answer :meth:`fk`, :meth:`jacobian`, :meth:`jacobian_dot`,
    :meth:`analytical_jacobian`, :meth:`singularities` and :meth:`statics`; closed chains
    answer :meth:`closed` and :meth:`singularities`; both :meth:`generate` and :meth:`verify`.
    With ``numeric=True`` the parameters' default values are substituted (``--numeric``).
    """

    def __init__(self, spec: Any, *, numeric: bool = False, base: str | None = None,
                 tip: str | None = None, snap: Any = "spec") -> None:
        self.spec = spec
        self.numeric = numeric
        # how the spec was loaded, so that generate and verify emit this very chain
        self._loaded_with = {"base_link": base, "tip_link": tip, "snap": snap}
        self.kind: str = spec.kind
        self._serial: Any = None
        self._closed: Any = None

    def __repr__(self) -> str:
        return f"<derive.Model {self.spec.name!r} ({self.kind}, {self.spec.path})>"

    # -- the symbolic models ----------------------------------------------------------------
    @property
    def serial(self):
        """The :class:`~derive.kinematics.serial.SerialModel` of a serial chain."""
        if self.kind != "serial":
            raise NotApplicable(f"{self.spec.name} is a {self.kind.replace('_', ' ')}; this "
                                "applies to serial chains (use .closed())", file=self.spec.path)
        if self._serial is None:
            from derive.kinematics.serial import SerialModel
            self._serial = SerialModel(self.spec, numeric_geometry=self.numeric)
        return self._serial

    def closed(self):
        """The :class:`~derive.kinematics.closed.ClosedChainModel` of a closed chain: its
        ``eta``, ``K``, ``Kstar``, ``J``, ``Jstar``, ``det_Kstar`` and ``Jeq_symbolic``."""
        if self.kind != "closed_chain":
            raise NotApplicable(f"{self.spec.name} is a serial chain; .closed() applies to "
                                "closed chains (kind: closed_chain)", file=self.spec.path)
        if self._closed is None:
            from derive.kinematics.closed import ClosedChainModel
            self._closed = ClosedChainModel(self.spec, numeric_geometry=self.numeric)
        return self._closed

    @property
    def q(self) -> tuple[sp.Symbol, ...]:
        """The joint variables (serial chains) or actuated then passive variables."""
        return self.serial.q if self.kind == "serial" else self.closed().variables

    # -- serial kinematics ------------------------------------------------------------------
    def fk(self, frame: str | int = "tool", wrt: str | int = "base") -> Matrix:
        """The 4 x 4 pose of ``frame`` (``tool``, ``base`` or link number) in ``wrt``."""
        return _matrix(self._located(lambda: self.serial.pose(frame, wrt)))

    def jacobian(self, frame: str | int = "base", point: str | int = "tool") -> Matrix:
        """The geometric Jacobian [v; w] (6 x N), both parts in ``frame``, v of ``point``
        (``tool``, ``wrist`` or the origin of link K)."""
        return _matrix(self._located(lambda: self.serial.jacobian(frame, point)))

    def jacobian_dot(self, frame: str | int = "base", point: str | int = "tool") -> Matrix:
        """dJ/dt in the joint rates ``qd1..qdN``."""
        return _matrix(self._located(lambda: self.serial.jacobian_dot(frame, point)))

    def analytical_jacobian(self, kind: str = "zyz") -> Matrix:
        """J_A = [I 0; 0 T(phi)^-1] J for ZYZ Euler angles or roll-pitch-yaw (``rpy``)."""
        if kind not in ("zyz", "rpy"):
            raise SpecError(f"analytical Jacobian kind must be zyz or rpy, not {kind!r}")
        return _matrix(self.serial.analytical_jacobian(kind))

    def statics(self, wrench: Sequence[Any] | None = None) -> Matrix:
        """tau = J^T [f; n] (N x 1) for a wrench at the tool origin in the base frame; symbols
        fx..nz unless ``wrench`` gives its six components. Closed chains: tau = J_eq^T F for a
        wrench at the output point, where J_eq is symbolic (m <= 3 passive variables);
        ``derive closed --at ... --wrench`` evaluates it anywhere."""
        from derive.analysis.statics import wrench_symbols
        w = sp.Matrix(wrench_symbols()) if wrench is None else \
            sp.Matrix([sp.sympify(x) for x in wrench])
        if w.shape != (6, 1):
            raise SpecError("a wrench has six components: fx, fy, fz, nx, ny, nz")
        if self.kind == "closed_chain":
            from derive.analysis.closed_statics import actuator_forces_symbolic
            JeqT = actuator_forces_symbolic(self.closed())
            if JeqT is None:
                raise NotApplicable(f"{self.spec.name}: J_eq is composed numerically (more "
                                    "than three passive variables); use derive closed --at "
                                    "... --wrench", file=self.spec.path)
            return _matrix(JeqT * w)
        from derive.analysis.statics import joint_torques
        return _matrix(joint_torques(self.serial, None if wrench is None else w))

    def _located(self, build: Callable[[], sp.Matrix]) -> sp.Matrix:
        try:
            return build()
        except ValueError as exc:
            raise SpecError(str(exc), file=self.spec.path) from None

    # -- singularities ----------------------------------------------------------------------
    def singularities(self, rows: str | None = None, at: str | Sequence[float] | None = None,
                      *, progress: Progress | None = None) -> Singularities:
        """The factored singularity conditions (``derive singularities``): det of the task
        Jacobian on ``rows`` (e.g. ``"position"``, ``"vx,vy,wz"``; default from the rank), or
        the maximal minors of a redundant arm. With ``at`` (``"q1=..,q2=.."`` or numbers) the
        rank and lost directions there too (``.local``). Closed chains give their gain, loss,
        constraint and det K conditions (:class:`ClosedSingularities`). ``progress`` (the
        command's) reports the stages that take over a second."""
        prog = progress or Progress.quiet()
        if self.kind != "serial":
            return self._closed_singularities(rows)
        from derive.analysis.singularities.conditions import explain, local
        from derive.analysis.singularities.determinant import analyse, parse_rows
        from derive.printing.singularities import parse_configuration, to_json
        model = self.serial
        try:
            chosen = parse_rows(rows) if rows is not None else None
            where = None
            if isinstance(at, str):
                where = parse_configuration(at, model)
            elif at is not None:
                where = np.asarray(at, dtype=float)
        except SpecError as exc:
            raise exc.located(file=self.spec.path) from None
        with prog.step("Jacobian, determinant and minors"):
            result = analyse(model, chosen)
        with prog.step("factoring and explaining the conditions"):
            conditions = explain(result)
        with prog.step(f"conditions of {len(result.minors)} minors"):
            minors = [(m, explain(result, m)) for m in result.minors]
        with prog.step("analysis at the --at configuration"):
            loc = local(result, where, conditions) if where is not None else None
        data = json.loads(to_json(result, conditions, minors, loc))
        q = model.q
        return Singularities(
            rows=tuple(result.rows), determinant=_determinant(result.determinant, conditions, q),
            minors=tuple(_determinant(m, c, q) for m, c in minors), json=data,
            analysis=result, conditions=conditions, minor_conditions=minors, local=loc)

    def _closed_singularities(self, rows: str | None) -> "ClosedSingularities":
        from derive.analysis.singularities.closed import conditions, parse_rows
        from derive.printing import render
        from derive.printing.closed_singularities import condition_json
        model = self.closed()
        chosen = parse_rows(rows, model)
        found = conditions(model, chosen)
        spec = self.spec
        data = {"name": spec.name, "kind": spec.kind,
                "actuated": [v.name for v in spec.actuated],
                "passive": [v.name for v in spec.passive],
                "parameters": render.parameters_json(spec.parameters),
                **{c.kind: condition_json(c) for c in found if c is not None}}
        return ClosedSingularities(rows=tuple(chosen), json=data,
                                   conditions=tuple(c for c in found if c is not None),
                                   model=model)

    # -- generated code ---------------------------------------------------------------------
    def generate(self, out: str | pathlib.Path = "generated", *,
                 lang: Sequence[str] = ("c", "python"), scalar: str = "double",
                 runtime_params: bool = False) -> list[pathlib.Path]:
        """Write ``out/<name>/`` (``derive generate``); returns the files written."""
        from derive.codegen.generate import render_spec, write_atomically
        from derive.codegen.options import LANGUAGES, Options
        langs = tuple(lang)
        bad = [x for x in langs if x not in LANGUAGES]
        if bad or not langs:
            raise SpecError(f"lang takes {', '.join(LANGUAGES)}, got {', '.join(bad) or '()'}")
        if scalar not in ("double", "float"):
            raise SpecError(f"scalar must be double or float, not {scalar!r}")
        name, files = render_spec(self.spec.path, Options(scalar=scalar,
                                                          runtime_params=runtime_params), langs,
                                  **self._loaded_with)
        root = pathlib.Path(out)
        write_atomically(root, name, files)
        return [root / name / f for f in sorted(files)]

    def verify(self, *, configs: int = 8, seed: int = 0, directory: str | None = None):
        """Compile the emitted C and prove it numerically (``derive verify``, with
        ``directory`` the files already generated there): a report whose ``table()`` is what
        the command prints and whose ``ok`` says whether all passed."""
        from derive.codegen.verify import verify_spec
        return verify_spec(self.spec.path, configs=configs, seed=seed, directory=directory,
                           **self._loaded_with)


def _determinant(det: Any, conditions: Sequence[Any], q: Sequence[sp.Symbol]) -> Determinant:
    factors = tuple(Factor(c.factor.expr, c.factor.multiplicity,
                           tuple(q[j] for j in c.joints), c.label, tuple(c.solutions))
                    for c in conditions)
    return Determinant(det.expr, det.constant, factors, tuple(q[j] for j in det.columns))


def load(path: str | pathlib.Path, *, base: str | None = None, tip: str | None = None,
         numeric: bool = False, snap: Any = "spec") -> Model:
    """Load any spec file (DH table, ``kind: urdf``, ``kind: closed_chain``) or a ``.urdf``
    file (the chain from link ``base`` to link ``tip``). Bad input raises
    :class:`derive.errors.SpecError` naming file, line and field. ``snap`` recognises URDF
    geometry (:mod:`derive.spec.snap`): a ``Tolerance``, None to read the file exactly as
    written, or "spec" (the spec's own ``snap`` field, else the default tolerances)."""
    from derive.spec.load import load_spec
    return Model(load_spec(str(path), base_link=base, tip_link=tip, snap=snap), numeric=numeric,
                 base=base, tip=tip, snap=snap)
