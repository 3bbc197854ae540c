"""What a factor's zero set is, geometrically: the label printed beside ``factor = 0``.

Labels are decided from numbers. The joint axes (lines in space) are evaluated at
configurations on the factor's zero set (the samples) and at generic configurations; a property
names the factor when it holds at every sample and not at every generic configuration. The
rules, most specific first; each is general (it speaks of axes, the points where axes meet and
the reference point, never of a particular robot):

1. **Two wrist axes aligned** (the wrist: the last three joints).
2. **Elbow** (the arm stretched or folded): one joint past the shoulder, parallel to the one
   before it (or a slide), at a stationary distance of the reference point from that previous
   axis; or, in general (the full twist), a joint whose axis lies in one plane with a point
   fixed before it and a point carried after it, so that their distance is stationary in
   that joint. The points are where axes meet at every configuration (the common point of
   the axes of q1 q2 q3 of a spherical shoulder, a wrist centre) and the reference point.
3. **Incidences**, the more particular first: two other axes collinear; the reference point
   on the first axis (shoulder); a point where axes meet on another axis (with three axes
   through it, four axes through one point, always dependent); the reference point in the
   plane of the first two axes (shoulder); a point in the plane of two axes that meet or are
   parallel. (Incidences of other axes than the first two, and the general elbow, are
   decided for the full twist, where the rank of J is that of the axes as lines.)
4. **Two axes parallel.**
5. **What the lost wrench is** (the full twist): the left null vector of the square
   sub-Jacobian is the one wrench (force, moment) that no joint motion works against. Of pitch
   0 it is a force along a line that every axis meets (named by the points it passes
   through); of no force, a couple, and every revolute axis is parallel to one plane;
   otherwise the axes admit a reciprocal screw of non-zero pitch, a linear complex with no
   simpler alignment ("coupled").
6. **A tall chain's row-subset minor** (fewer joints than rows): the minor without row r
   vanishes, while the arm keeps its rank, exactly where the joints give a pure twist along r
   (in the frame and at the point the minor was computed in).

Every label carries a :class:`Claim`, the same geometry in a form a test can check with its
own arithmetic (tests/test_singularity_labels.py).

Elbow conditions are workspace-boundary singularities; the others are interior.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import combinations

import numpy as np

from derive.analysis.singularities.determinant import Factor, has_wrist, random_configuration
from derive.analysis.singularities.frames import NumericChain, cross, row_indices
from derive.kinematics.serial import ROWS, SerialModel

GENERIC = 4           # configurations used to show a property is not generic
PARALLEL = 1e-6       # |a x b| of unit directions below this: parallel
NEAR = 1e-6           # distances below this times the arm's length scale: zero


@dataclass(frozen=True)
class Point:
    """A point a label names: where the axes of ``axes`` (0-based joints) meet at every
    configuration, or, with no axes, the reference point (origin of motion position
    ``position``)."""

    axes: tuple[int, ...] = ()
    position: int | None = None


@dataclass(frozen=True)
class Claim:
    """The geometry a label names, on the factor's zero set.

    ``kind`` is one of: ``collinear`` / ``parallel`` (axes ``joints`` = (a, b)); ``stationary``
    (the distance of ``points[0]`` from the axis of ``joints[1]`` is stationary in
    ``joints[0]``); ``on_axis`` (``points[0]`` on the axis of ``joints[0]``); ``in_plane``
    (``points[0]`` in the plane of the axes ``joints`` = (a, b)); ``elbow`` (``points`` =
    (X, Y) at a distance stationary in ``joints[0]``); ``line`` / ``couple`` / ``complex``
    (the lost wrench of the columns ``joints`` is a pure force, a pure couple, or of
    non-zero pitch; ``points`` lie on the force's line); ``pure_twist`` (the joints give a
    pure twist along row ``row``, in motion frame ``frame`` at ``points[0]``)."""

    kind: str
    joints: tuple[int, ...] = ()
    points: tuple[Point, ...] = ()
    row: str = ""
    frame: int = 0


@dataclass(frozen=True)
class Label:
    text: str
    claim: Claim | None = None


NO_LABEL = Label("")


@dataclass(frozen=True)
class TallMinor:
    """A tall chain's row-subset minor: its rows, and the frame and point (motion positions)
    it was computed in, with their names."""

    rows: tuple[str, ...]
    frame: int
    point: int
    where: str


# -- numbers the rules and the tests share ----------------------------------------------------
def closest_point(pa: np.ndarray, da: np.ndarray, pb: np.ndarray, db: np.ndarray) -> np.ndarray:
    """The point of line a nearest to line b (the meeting point when they meet)."""
    n = cross(da, db)
    nn = float(n @ n)
    if nn < PARALLEL ** 2:
        return pa
    t = np.dot(cross(pb - pa, db), n) / nn
    return pa + t * da


def line_distance(pa: np.ndarray, da: np.ndarray, pb: np.ndarray, db: np.ndarray) -> float:
    n = cross(da, db)
    if np.linalg.norm(n) < PARALLEL:
        return float(np.linalg.norm(cross(da, pb - pa)))
    return float(abs(np.dot(n / np.linalg.norm(n), pb - pa)))


def point_line_distance(x: np.ndarray, p: np.ndarray, d: np.ndarray) -> float:
    return float(np.linalg.norm(cross(d, x - p)))


def plane_normal(pa: np.ndarray, da: np.ndarray, pb: np.ndarray, db: np.ndarray
                 ) -> np.ndarray | None:
    """Unit normal of the plane of two lines that meet or are parallel (None if collinear)."""
    n = cross(da, db)
    if np.linalg.norm(n) < PARALLEL:
        n = cross(da, pb - pa)
    size = np.linalg.norm(n)
    return None if size < 1e-12 else n / size


def lost_wrench(model: SerialModel, dirs: np.ndarray, points: np.ndarray, p: np.ndarray,
                columns: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """(force, moment about ``p``) of unit size that does no work on any joint motion of
    ``columns`` (the left null vector of their 6 x 6 Jacobian at ``p``)."""
    J = np.zeros((6, len(columns)))
    for c, k in enumerate(columns):
        if model.axes[k].type == "revolute":
            J[:3, c] = cross(dirs[k], p - points[k])
            J[3:, c] = dirs[k]
        else:
            J[:3, c] = dirs[k]
    U = np.linalg.svd(J)[0]
    u = U[:, -1]
    return u[:3], u[3:]


# -- the geometry at configurations -----------------------------------------------------------
class Geometry:
    """Axes and the reference point at given configurations, with default geometry."""

    def __init__(self, model: SerialModel, chain: NumericChain, point_pos: int,
                 length: float) -> None:
        self.model, self.chain, self.point_pos = model, chain, point_pos
        self.length = length

    def at(self, q: np.ndarray):
        Ts = self.chain.transforms(q)
        dirs, points = self.chain.axes(q, Ts)
        return dirs, points, Ts[self.point_pos][:3, 3]

    def position(self, point: Point, g) -> np.ndarray:
        dirs, points, p = g
        if not point.axes:
            return p
        a, b = point.axes[:2]
        return closest_point(points[a], dirs[a], points[b], dirs[b])


def meeting_points(model: SerialModel, geometry: Geometry, cols: Sequence[int],
                   at_generic: list) -> list[Point]:
    """The points where two or more revolute axes of ``cols`` meet at every generic
    configuration, each with all the axes through it."""
    L = geometry.length
    rev = [k for k in cols if model.axes[k].type == "revolute"]
    groups: list[list[int]] = []
    for a, b in combinations(rev, 2):
        if not all(np.linalg.norm(cross(g[0][a], g[0][b])) > PARALLEL and
                   line_distance(g[1][a], g[0][a], g[1][b], g[0][b]) < NEAR * L
                   for g in at_generic):
            continue
        pair = Point((a, b))
        for grp in groups:
            here = Point(tuple(grp[:2]))
            if all(np.linalg.norm(geometry.position(here, g) - geometry.position(pair, g))
                   < NEAR * L for g in at_generic):
                grp.extend(k for k in (a, b) if k not in grp)
                break
        else:
            groups.append([a, b])
    return [Point(tuple(sorted(g))) for g in groups]


def _names(joints: Sequence[int]) -> str:
    return " ".join(f"q{j + 1}" for j in sorted(joints))


# -- the rules --------------------------------------------------------------------------------
def label(model: SerialModel, geometry: Geometry, factor: Factor, samples: list[np.ndarray],
          point: str, rng: np.random.Generator, columns: Sequence[int] | None = None,
          rows: Sequence[str] = ROWS, minor: "TallMinor | None" = None) -> Label:
    """What the factor's zero set is, geometrically, for the joints in ``columns`` (all by
    default; a redundant arm's minor locks the others) and the task ``rows``; ``minor`` for a
    tall chain's row-subset minor. :data:`NO_LABEL` when nothing applies."""
    if not samples:
        return NO_LABEL
    cols = list(range(model.n)) if columns is None else list(columns)
    generic = [random_configuration(model, rng) for _ in range(GENERIC)]
    at_samples = [geometry.at(q) for q in samples]
    at_generic = [geometry.at(q) for q in generic]
    L = geometry.length
    revolute = [ax.type == "revolute" for ax in model.axes]

    def holds(pred: Callable) -> bool:
        """True on the zero set and not at generic configurations."""
        return all(pred(g) for g in at_samples) and not all(pred(g) for g in at_generic)

    def parallel(a: int, b: int):
        return lambda g: np.linalg.norm(cross(g[0][a], g[0][b])) < PARALLEL

    def collinear(a: int, b: int):
        return lambda g: parallel(a, b)(g) and \
            point_line_distance(g[1][b], g[1][a], g[0][a]) < NEAR * L

    def off_axis(k: int, on: int | None = None):
        """Distance from axis k of the reference point (or of the point on axis ``on``)."""
        return lambda g: float(np.linalg.norm(cross(g[0][k], (g[2] if on is None else
                                                                 g[1][on]) - g[1][k])))

    ref = Point((), geometry.point_pos)
    where = {"wrist": "wrist centre", "tool": "tool point"}.get(point, f"origin of frame {point}")
    pairs = [(a, b) for i, a in enumerate(cols) for b in cols[i + 1:]
             if revolute[a] and revolute[b]]
    # the wrist: the last three joints (an N = 3 arm only if they meet like one)
    wrist = set(range(model.n - 3, model.n)) if model.n > 3 or has_wrist(model) else set()
    # 1. two wrist axes aligned
    aligned = [p for p in pairs if holds(parallel(*p))]
    for a, b in sorted(aligned, key=lambda p: (-p[0], p[1])):
        if {a, b} <= wrist:
            kind = "collinear" if holds(collinear(a, b)) else "parallel"
            return Label(f"wrist: axes of q{a + 1} and q{b + 1} aligned (workspace interior)",
                         Claim(kind, (a, b)))
    # 2. the classical names
    first = cols[0]
    # elbow: one joint past the shoulder (or a planar arm's second joint) at a stationary
    # distance from the previous axis of the reference point, or of the next joint's axis:
    # the arm stretched or folded
    j = factor.joints[0] if len(factor.joints) == 1 else None
    if j is not None and j in cols and cols.index(j) >= 1:
        at = cols.index(j)
        k = cols[at - 1]
        planar_pair = len(cols) > 1 and all(parallel(cols[0], cols[1])(g) for g in at_generic)
        # about an axis parallel to the previous one (or sliding) the distance from that axis
        # is stationary exactly when the arm is stretched or folded; about a skew or crossing
        # axis it is also stationary half-way (the general elbow below decides those)
        flat = not revolute[j] or all(parallel(j, k)(g) for g in at_generic)
        if (at >= 2 or planar_pair) and flat:
            def stationary(q, d) -> bool:
                h = 1e-6
                up, dn = q.copy(), q.copy()
                up[j] += h
                dn[j] -= h
                g = (d(geometry.at(up)) ** 2 - d(geometry.at(dn)) ** 2) / (2 * h)
                return abs(g) < 1e-6 * L * L
            nxt = [cols[at + 1]] if at + 1 < len(cols) else []
            for d, on in [(off_axis(k), ref)] + [(off_axis(k, n), Point((n,))) for n in nxt]:
                if all(stationary(q, d) for q in samples) and \
                        not all(stationary(q, d) for q in generic):
                    what = "arm stretched or folded" if revolute[j] else \
                        "slide retracted onto the previous axis"
                    return Label(f"elbow: {what} (workspace boundary)",
                                 Claim("stationary", (j, k), (on,)))
    full = tuple(rows) == ROWS and minor is None
    if full:
        found = _elbow(model, geometry, factor, cols, at_generic, holds, ref, where)
        if found is not None:
            return found
    # two other axes collinear, the nearest pair first
    for a, b in sorted((p for p in aligned if holds(collinear(*p))), key=lambda p: (-p[0], p[1])):
        return Label(f"axes of q{a + 1} and q{b + 1} aligned (workspace interior)",
                     Claim("collinear", (a, b)))
    if revolute[first] and all(off_axis(first)(g) < NEAR * L for g in at_samples):
        return Label(f"shoulder: {where} on the first axis (workspace interior)",
                     Claim("on_axis", (first,), (ref,)))
    if full:            # a point on an axis is more particular than a point in a plane
        found = _incidence(model, geometry, cols, at_generic, holds, ref, where, planes=False)
        if found is not None:
            return found
    if len(cols) >= 2 and revolute[first]:
        second = cols[1]

        def coplanar(g) -> bool:
            dirs, points, p = g
            return abs(np.dot(dirs[first], cross(dirs[second], p - points[first]))) < \
                NEAR * L
        if holds(coplanar):
            return Label(f"shoulder: {where} in the plane of the first two axes (workspace "
                         "interior)", Claim("in_plane", (first, second), (ref,)))
    if full:
        found = _incidence(model, geometry, cols, at_generic, holds, ref, where, planes=True)
        if found is not None:
            return found
    # 4. two axes parallel, the nearest pair first
    if aligned:
        a, b = max(aligned, key=lambda p: (p[0], -p[1]))
        return Label(f"axes of q{a + 1} and q{b + 1} aligned (workspace interior)",
                     Claim("parallel", (a, b)))
    if full and len(cols) == 6:
        return _wrench(model, geometry, cols, at_samples, at_generic, ref, where)
    if minor is not None:
        return _pure_twist(geometry, cols, samples, rows, minor)
    return NO_LABEL


def _point_name(point: Point, model: SerialModel, geometry: Geometry, ref: Point, where: str,
                at_generic: list) -> str:
    """The reference point's name when ``point`` is (or generically coincides with) it."""
    if point == ref or all(np.linalg.norm(geometry.position(point, g) - g[2])
                           < NEAR * geometry.length for g in at_generic):
        return f"the {where}"
    return f"the common point of axes {_names(point.axes)}"


def _incidence(model, geometry, cols, at_generic, holds, ref, where, planes: bool
               ) -> Label | None:
    """Rule 3: a meeting point on another axis, or (``planes``) in the plane of two axes."""
    L = geometry.length
    revolute = [ax.type == "revolute" for ax in model.axes]
    meets = meeting_points(model, geometry, cols, at_generic)
    coincides = [m for m in meets if _point_name(m, model, geometry, ref, where, at_generic)
                 == f"the {where}"]
    points = meets + ([] if coincides else [ref])

    def name(pt: Point) -> str:
        return _point_name(pt, model, geometry, ref, where, at_generic)
    # a point on another axis; with three axes through it, four axes through one point
    for pt in sorted(points, key=lambda m: -len(m.axes)):
        for k in cols if not planes else ():
            if k in pt.axes or not revolute[k]:
                continue
            if holds(lambda g, pt=pt, k=k: point_line_distance(
                    geometry.position(pt, g), g[1][k], g[0][k]) < NEAR * L):
                four = f": axes {_names(pt.axes + (k,))} through one point" \
                    if len(pt.axes) >= 3 else ""
                return Label(f"axis of q{k + 1} through {name(pt)}{four} (workspace interior)",
                             Claim("on_axis", (k,), (pt,)))
    if not planes:
        return None
    # a point in the plane of two axes that meet or are parallel
    pairs = []
    for a, b in combinations([k for k in cols if revolute[k]], 2):
        if all(plane_normal(g[1][a], g[0][a], g[1][b], g[0][b]) is not None and
               (np.linalg.norm(cross(g[0][a], g[0][b])) < PARALLEL or
                line_distance(g[1][a], g[0][a], g[1][b], g[0][b]) < NEAR * L)
               for g in at_generic):
            pairs.append((a, b))
    for pt in sorted(points, key=lambda m: -len(m.axes)):
        for a, b in pairs:
            if a in pt.axes or b in pt.axes:
                continue

            def in_plane(g, pt=pt, a=a, b=b) -> bool:
                n = plane_normal(g[1][a], g[0][a], g[1][b], g[0][b])
                return n is not None and abs(np.dot(n, geometry.position(pt, g) - g[1][a])) \
                    < NEAR * L
            if holds(in_plane):
                return Label(f"{name(pt)} in the plane of axes q{a + 1} and q{b + 1} (workspace "
                             "interior)", Claim("in_plane", (a, b), (pt,)))
    return None


def _elbow(model, geometry, factor, cols, at_generic, holds, ref, where) -> Label | None:
    """Rule 3, the elbow in general: a joint of the factor whose axis lies in one plane with a
    point fixed before it and a point carried after it; rotating about the axis keeps that
    distance stationary exactly there."""
    L = geometry.length
    revolute = [ax.type == "revolute" for ax in model.axes]
    meets = meeting_points(model, geometry, cols, at_generic)
    coincides = [m for m in meets if _point_name(m, model, geometry, ref, where, at_generic)
                 == f"the {where}"]

    def name(pt: Point) -> str:
        return _point_name(pt, model, geometry, ref, where, at_generic)
    for j in sorted(factor.joints, reverse=True):
        if j not in cols or not revolute[j]:
            continue
        before = [m for m in meets if max(m.axes) < j]
        after = [m for m in meets if min(m.axes) > j] + \
            ([ref] if not coincides and geometry.point_pos > model.axes[j].position else [])
        for x in before:
            for y in after:
                def flat(g, x=x, y=y) -> bool:
                    dirs, pts, _ = g
                    X, Y = geometry.position(x, g) - pts[j], geometry.position(y, g) - pts[j]
                    return abs(np.dot(dirs[j], cross(X, Y))) < NEAR * L * L
                if holds(flat):
                    return Label(f"elbow: the distance from {name(x)} to {name(y)} stationary "
                                 f"in q{j + 1}, the arm stretched or folded (workspace boundary)",
                                 Claim("elbow", (j,), (x, y)))
    return None


def _wrench(model, geometry, cols, at_samples, at_generic, ref, where) -> Label:
    """Rule 5: the lost wrench, a force along a line every axis meets, a couple, or a screw."""
    L = geometry.length
    kinds, lines = [], []
    for g in at_samples:
        f, m = lost_wrench(model, *g, cols)
        nf = float(np.linalg.norm(f))
        if nf * L < NEAR * float(np.linalg.norm(m)):
            kinds.append("couple")
            continue
        pitch = float(f @ m) / nf ** 2
        kinds.append("line" if abs(pitch) < NEAR * L else "complex")
        lines.append((g[2] + cross(f, m) / nf ** 2, f / nf))
    joints = _names(cols)
    if all(k == "couple" for k in kinds):
        return Label(f"the axes of {joints} all parallel to one plane (J loses a pure "
                     "moment)", Claim("couple", tuple(cols)))
    if all(k == "line" for k in kinds):
        meets = meeting_points(model, geometry, cols, at_generic)
        on = [pt for pt in meets + [ref]
              if all(point_line_distance(geometry.position(pt, g), r, d) < NEAR * L
                     for g, (r, d) in zip(at_samples, lines))]
        names = []
        for pt in on:
            text = _point_name(pt, model, geometry, ref, where, at_generic)
            if text not in names:
                names.append(text)
        through = f" through {' and '.join(names)}" if names else ""
        return Label(f"the axes of {joints} all meet one line{through} (J loses a pure "
                     "force along it)", Claim("line", tuple(cols), tuple(on)))
    return Label(f"coupled: no two axes align and no line meets them all; the axes of "
                 f"{joints} admit a reciprocal screw of non-zero pitch",
                 Claim("complex", tuple(cols)))


def _pure_twist(geometry: Geometry, cols, samples, rows, minor: TallMinor) -> Label:
    """Rule 6: a tall chain's row-subset minor vanishes where the joints give a pure twist
    along the row it leaves out (while the whole J keeps its rank)."""
    dropped = [r for r in rows if r not in minor.rows]
    if len(dropped) != 1:
        return NO_LABEL
    r = dropped[0]
    idx, k = row_indices(rows), ROWS.index(r)
    for q in samples:
        J = geometry.chain.jacobian(q, minor.frame, minor.point)[idx][:, cols]
        x = np.linalg.svd(J[[idx.index(i) for i in row_indices(minor.rows)]])[2][-1]
        t = J @ x
        if abs(t[idx.index(k)]) < 1e-6 or np.linalg.norm(np.delete(t, idx.index(k))) > 1e-7:
            return NO_LABEL
    return Label(f"only rows {' '.join(minor.rows)} lose rank: the joints give a pure {r} "
                 f"twist ({minor.where}; the arm keeps its rank)",
                 Claim("pure_twist", tuple(cols), (Point((), minor.point),), r, minor.frame))
