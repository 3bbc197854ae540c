"""derive report: the numbers behind every figure, the Markdown and the self-contained HTML,
the command line, and (slow) the page in headless Chromium."""
from __future__ import annotations

import json
import pathlib
import re
import shutil
import subprocess
import tempfile

import numpy as np
import pytest
import reference as ref
import sympy as sp
from test_seeds import model

from derive.analysis.manipulability import task_jacobian
from derive.cli.main import main
from derive.codegen.verify import available_compilers
from derive.report import figures, mathsvg
from derive.report.document import Code, Math

ROOT = pathlib.Path(__file__).resolve().parent.parent
PLANAR2R = str(ROOT / "robots" / "planar2r.yaml")

# robots/ specs are derived once per worker (tests/session_cache.py)
pytestmark = pytest.mark.usefixtures("derived_once")


# -- the numbers behind the figures ------------------------------------------------------------
def test_planar_ellipses_numbers():
    m = model("planar2r")
    d = figures.planar_ellipses(m).data
    for q, p, sv, sf, U, vc, fc in zip(d["q"], d["positions"], d["velocity_axes"],
                                       d["force_axes"], d["directions"],
                                       d["velocity_curves"], d["force_curves"]):
        np.testing.assert_allclose(p, ref.fk(m.spec, q)[:2, 3], atol=1e-12)
        Jfd = ref.fd_jacobian(m.spec, q)[:2]
        G = Jfd @ Jfd.T
        np.testing.assert_allclose(sv, np.sqrt(np.linalg.eigvalsh(G)[::-1]), rtol=1e-7)
        np.testing.assert_allclose(sf, 1 / sv, rtol=1e-12)
        # every drawn point is on the scaled quadric: velocity v^T G^-1 v = s^2, force f^T G f
        v = (vc - p[:, None]) / d["velocity_scale"]
        f = (fc - p[:, None]) / d["force_scale"]
        np.testing.assert_allclose(np.einsum("im,ij,jm->m", v, np.linalg.inv(G), v), 1,
                                   rtol=1e-6)
        np.testing.assert_allclose(np.einsum("im,ij,jm->m", f, G, f), 1, rtol=1e-6)
    # seed 000: the same q2 gives the same ellipse whatever q1
    by_q2: dict[float, np.ndarray] = {}
    for q, sv in zip(d["q"], d["velocity_axes"]):
        by_q2.setdefault(round(q[1], 12), sv)
        np.testing.assert_allclose(sv, by_q2[round(q[1], 12)], rtol=1e-12)
    assert len(by_q2) == 5 and len(d["q"]) == 30


def test_manipulability_map_numbers(rng):
    m = model("anthropomorphic")
    task = task_jacobian(m)
    joints = figures.choose_map_joints(m, task)
    assert joints == (1, 2)                      # w = a2 a3 |s3 (a2 c2 + a3 c23)|: q2 and q3
    d = figures.manipulability_map(m, task, joints).data
    for _ in range(6):
        a, b = rng.integers(0, len(d["qi"])), rng.integers(0, len(d["qj"]))
        q = d["fixed"].copy()
        q[1], q[2] = d["qi"][a], d["qj"][b]
        Jv = ref.fd_jacobian(m.spec, q)[:3]
        assert d["w"][b, a] == pytest.approx(abs(np.linalg.det(Jv)), abs=1e-8)
        a2, a3 = 0.5, 0.4
        closed = a2 * a3 * abs(np.sin(q[2]) * (a2 * np.cos(q[1]) + a3 * np.cos(q[1] + q[2])))
        assert d["w"][b, a] == pytest.approx(closed, abs=1e-12)


def test_singular_loci_of_the_2r_are_q2_0_and_pi():
    m = model("planar2r")
    task = task_jacobian(m)
    d = figures.singular_loci(m, task, (0, 1)).data
    pts = np.vstack(d["segments"])
    assert len(pts) > 100
    # every vertex on s2 = 0, within the grid's interpolation error
    assert np.max(np.abs(np.sin(pts[:, 1]))) < 1e-9
    covered = {round(float(v), 6) for v in pts[:, 1]}
    assert covered <= {0.0, round(np.pi, 6), round(-np.pi, 6)} and 0.0 in covered
    # the legend says what the shading and the cross mean
    assert {"shaded: det J > 0", "shaded: det J < 0", "det J = 0",
            "q1, q2 of the nominal configuration"} <= set(d["legend"])


def test_singular_loci_vertices_zero_det(rng):
    """Anthropomorphic arm over (q2, q3): each contour vertex makes det J_P (from finite
    differences of plain DH matrices) vanish to the grid's resolution."""
    m = model("anthropomorphic")
    task = task_jacobian(m)
    d = figures.singular_loci(m, task, (1, 2)).data
    pts = np.vstack(d["segments"])
    scale = np.max(np.abs(d["det"]))
    step = max(np.diff(d["qi"])[0], np.diff(d["qj"])[0])
    for k in rng.choice(len(pts), 12, replace=False):
        q = d["fixed"].copy()
        q[1], q[2] = pts[k]
        det = np.linalg.det(ref.fd_jacobian(m.spec, q)[:3])
        assert abs(det) < 2 * step * scale * 0.05
    # and the loci include the elbow singularities s3 = 0 (q3 = 0 across the q2 range)
    elbow = pts[np.abs(pts[:, 1]) < 1e-9]
    assert elbow[:, 0].min() < -3 and elbow[:, 0].max() > 3


def test_singular_loci_need_a_square_task():
    m = model("iiwa14")
    with pytest.raises(ValueError, match="square"):
        figures.singular_loci(m, task_jacobian(m), (1, 3))


def test_a_one_joint_chain_says_why_it_has_no_figures(tmp_path):
    # the figures are drawn over two joints; a 1-joint chain used to end in an IndexError
    from derive.kinematics.serial import SerialModel
    from derive.printing.progress import Progress
    from derive.report.sections import figure_section
    from derive.spec.load import load_spec
    path = tmp_path / "one.yaml"
    path.write_text("name: one\nconvention: standard\njoints:\n"
                    "  - {type: revolute, a: 0.5, alpha: 0, d: 0}\n")
    m = SerialModel(load_spec(str(path)))
    s = figure_section(m, task_jacobian(m), Progress("report", enabled=False))
    assert [b.text for b in s.blocks] == [
        "No figures: they are drawn over a grid of two joints, and this chain has one."]


# -- the report and its command line ---------------------------------------------------------------
def _write_2r(tmp_path, capsys) -> tuple[dict[str, bytes], str]:
    out = tmp_path / "r"
    assert main(["report", PLANAR2R, "-o", str(out)]) == 0
    io = capsys.readouterr()
    files = {p.name: p.read_bytes() for p in out.iterdir()}
    assert io.out.split() == [str(out / n) for n in
                              ["planar2r.md", "planar2r.html", "planar2r_ellipses.png",
                               "planar2r_manipulability.png", "planar2r_singular_loci.png"]]
    return files, io.err


def _math_count(md: str) -> int:
    """Formulas in the Markdown: $$...$$ displays and $...$ inline ones."""
    displays = md.count("$$") // 2
    return displays + md.replace("$$", "").count("$") // 2


def test_report_of_the_planar_2r(tmp_path, capsys, monkeypatch):
    """One build (they cost seconds): files, progress, sections, the seed results, the
    checks, and the self-contained HTML with every formula typeset."""
    import derive.printing.progress
    monkeypatch.setattr(derive.printing.progress, "THRESHOLD_SECONDS", 0.0)  # all stages print
    files, err = _write_2r(tmp_path, capsys)
    assert "derive report planar2r: Jacobian" in err and "isotropy conditions done" in err
    assert "is pending" not in err
    assert "derive verify (8 configurations, compile and compare) done" in err
    md = files["planar2r.md"].decode()
    titles = re.findall(r"^## (.+)$", md, re.M)
    assert titles == ["Robot", "Forward kinematics and Jacobian", "Statics", "Manipulability",
                      "Singularity conditions", "Figures", "Verification of the emitted code",
                      "Operation counts and timings"]
    # the conditions come from derive singularities
    sing = md.split("## Singularity conditions\n")[1].split("\n## ")[0]
    assert "| $s_{2} = 0$ | q2 | 0 or pi | elbow" in sing
    assert "$$\na_{1} a_{2} s_{2}\n$$" in sing
    # the verification table comes from derive verify: every emitted function, all passed
    ver = md.split("## Verification of the emitted code\n")[1].split("\n## ")[0]
    assert re.search(r"derive verify \S+planar2r.yaml: \d+ checks at 8 random configurations; "
                     "all passed.", ver)
    table = dict((r[0], r[1:]) for r in (
        [c.strip() for c in line.strip("|").split("|")] for line in ver.splitlines()
        if line.startswith("| ") and not line.startswith("| function")))
    for fn in ("fk", "jacobian", "manipulability", "joint_torques",
               "velocity_ellipsoid_linear", "velocity_ellipsoid_angular"):
        done, total = table[fn][0].split("/")
        # two Python checks, and at least two C builds (double, float) per compiler found:
        # gcc alone gives 4 (an ellipsoid) to 8 (J), gcc and clang 6 to 14
        assert done == total and int(total) >= 2 + 2 * len(available_compilers())
        assert float(table[fn][1]) < 1e-9 and float(table[fn][2]) < 2e-5
    assert "SVD (numpy) of J by casadi AD" in table["velocity_ellipsoid_linear"][3]
    assert "J^T F, J by casadi AD" in table["joint_torques"][3]
    ops = md.split("## Operation counts and timings\n")[1]
    assert "| joint_torques | 4 mul, 6 add, 0 div, 0 neg, 2 cos, 2 sin |" in ops
    assert "`q2 = 3*pi/4 (135 deg), a1 = sqrt(2)*a2`" in md
    assert "`q2 = -3*pi/4 (-135 deg), a1 = sqrt(2)*a2`" in md
    assert r"$\left\|{a_{1} a_{2} s_{2}}\right\|$" in md    # w = |a1 a2 s2| (seed 004)
    assert r"$- a_{1} s_{1} - a_{2} s_{12}$" in md           # J in seed notation
    assert r"$a_{2} f'_{y} + n'_{z}$" in md                  # tau2 by the recursion
    checks = re.findall(r"^\| (J against [^|]*|J\^T gamma against [^|]*) \| 8 \| ([^|]+) \| "
                        r"([^|]+) \|$", md, re.M)
    assert len(checks) == 2
    for _, err_value, scale in checks:
        assert float(err_value) < 1e-8 and float(scale) > 0.1
    for name in ("ellipses", "manipulability", "singular_loci"):
        assert f"](planar2r_{name}.png)" in md
        assert files[f"planar2r_{name}.png"][:8] == b"\x89PNG\r\n\x1a\n"
    page = files["planar2r.html"].decode()
    refs = re.findall(r'(?:src|href)="([^"]*)"', page)
    assert refs and all(r.startswith(("#", "data:image/png;base64,")) for r in refs)
    assert "<script" not in page and "@import" not in page and "url(" not in page
    assert "formula-text" not in page                      # nothing fell back to raw LaTeX
    assert page.count('<svg class="formula"') == _math_count(md) > 40
    ids = re.findall(r' id="([^"]+)"', page)
    assert len(ids) == len(set(ids))                       # many inline SVGs, no id clashes
    assert page.count('<img alt="') == 3


def test_cli_bad_spec_writes_nothing(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nconvention: standard\njoints:\n  - {type: revolute, a: 1}\n")
    out = tmp_path / "r"
    assert main(["report", str(bad), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.yaml:4" in err and "alpha" in err
    assert not out.exists()


def test_formula_svg_is_deterministic_and_sized():
    mathsvg.svg.cache_clear()
    a = mathsvg.svg(r"\left(a_{2} c_{2} + a_{3} c_{23}\right) s_{1}")
    mathsvg.svg.cache_clear()
    b = mathsvg.svg(r"\left(a_{2} c_{2} + a_{3} c_{23}\right) s_{1}")
    assert a == b and "<metadata>" not in a
    w, h = (float(x) for x in re.search(r'width="([\d.]+)pt" height="([\d.]+)pt"', a).groups())
    assert 50 < w < 150 and 8 < h < 30
    with pytest.raises(mathsvg.FormulaError):
        mathsvg.svg(r"\begin{bmatrix} 1 \end{bmatrix}")


def test_long_entries_become_text(monkeypatch):
    from derive.report import sections
    monkeypatch.setattr(sections, "LONG_LATEX", 200)
    m = model("iiwa14")
    cells = [sections._tex(e, m) for e in m.J]
    assert any(isinstance(c, Code) for c in cells)
    assert any(isinstance(c, Math) for c in cells)
    assert all(len(c.latex) <= 200 for c in cells if isinstance(c, Math))


# -- headless Chromium ---------------------------------------------------------------------------
MEASURE = """<script>
window.addEventListener('load', () => {
  const box = e => { const r = e.getBoundingClientRect(); return [r.width, r.height]; };
  const out = {formulas: [...document.querySelectorAll('svg.formula')].map(box),
               images: [...document.querySelectorAll('img')].map(i => [i.naturalWidth,
                                                                        i.naturalHeight])};
  const p = document.createElement('pre'); p.id = 'measure';
  p.textContent = JSON.stringify(out); document.body.appendChild(p);
});
</script>"""


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def _run_chromium(exe: str, profile: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu",
                           "--disable-background-networking", f"--user-data-dir={profile}",
                           *args], capture_output=True, text=True, timeout=120)


@pytest.mark.slow
def test_html_renders_in_headless_chromium(tmp_path, capsys):
    exe = _chromium()
    if exe is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium; .ci/run does it)")
    from PIL import Image
    files_2r, _ = _write_2r(tmp_path, capsys)
    n_formulas = _math_count(files_2r["planar2r.md"].decode())
    with tempfile.TemporaryDirectory() as tmp:
        tmpdir = pathlib.Path(tmp)
        page = tmpdir / "planar2r.html"
        page.write_bytes(files_2r["planar2r.html"])
        probe = tmpdir / "probe.html"
        probe.write_text(files_2r["planar2r.html"].decode().replace("</body>",
                                                                    MEASURE + "</body>"))
        dom = _run_chromium(exe, str(tmpdir / "profile1"), "--virtual-time-budget=5000",
                            "--dump-dom", probe.as_uri())
        found = re.search(r'<pre id="measure">(.*?)</pre>', dom.stdout, re.S)
        assert found, dom.stderr[-2000:]
        measured = json.loads(found.group(1).replace("&quot;", '"'))
        assert len(measured["formulas"]) == n_formulas
        assert all(w > 2 and h > 5 for w, h in measured["formulas"])
        assert len(measured["images"]) == 3 and all(w > 300 and h > 200
                                                     for w, h in measured["images"])
        shot = tmpdir / "shot.png"
        _run_chromium(exe, str(tmpdir / "profile2"), "--window-size=1200,1600",
                      f"--screenshot={shot}", page.as_uri())
        img = np.asarray(Image.open(shot).convert("L"), dtype=float)
        assert img.shape == (1600, 1200)
        dark = img < 128
        assert 0.005 < dark.mean() < 0.5 and img.std() > 10       # text drawn, not blank
        # the formulas of the DH table and the FK sit in the left 60% of the page
        assert dark[:, :720].mean() > dark[:, 720:].mean()


def test_urdf_chains_get_a_joint_table():
    from derive.kinematics.model import load_serial_model
    from derive.report.document import Table
    from derive.report.sections import spec_section
    m = load_serial_model(str(ROOT / "robots" / "ur5.yaml"))
    table = [b for b in spec_section(m).blocks if isinstance(b, Table)][0]
    assert table.header[:5] == ("variable", "joint", "type", "links", "axis")
    assert table.rows[1][1:5] == ("shoulder_lift_joint", "revolute",
                                  "shoulder_link -> upper_arm_link", "(0, 1, 0)")


def test_the_robot_section_shows_the_spec_as_written(monkeypatch):
    """Limits in the units the spec used, decimals as written, paths relative to where the
    report is made rather than absolute."""
    from derive.kinematics.model import load_serial_model
    from derive.report.document import Line, Table
    from derive.report.sections import spec_section
    monkeypatch.chdir(ROOT)
    m = load_serial_model(str(ROOT / "robots" / "puma560.yaml"))
    blocks = spec_section(m).blocks
    dh = [b for b in blocks if isinstance(b, Table)][-1]
    assert [r[-1] for r in dh.rows][:2] == ["[-160deg, 160deg]", "[-110deg, 110deg]"]
    lines = [" ".join(map(str, b.parts)) for b in blocks if isinstance(b, Line)]
    assert "spec file robots/puma560.yaml." in lines[0] and str(ROOT) not in lines[0]
    assert any("tool transform: xyz = (0, 0, 0.05), rpy = (0, 0, 0)" in x for x in lines)


def test_singular_loci_draw_each_factored_condition(rng):
    """PUMA 560 over (q2, q3), factors from derive singularities: every vertex of a factor's
    curve zeroes that factor and det J from finite differences of plain DH matrices; every
    vertex of the numeric det J = 0 curve lies on some factor's zero set; s5 (not in the
    plane) is listed as not drawn."""
    from derive.analysis.singularities.conditions import explain
    from derive.analysis.singularities.determinant import analyse
    from derive.kinematics.numeric import evaluator
    m = model("puma560")
    result = analyse(m)
    factors = [(c.factor.expr, c.label) for c in explain(result)]
    task = task_jacobian(m, result.rows)
    d = figures.singular_loci(m, task, (1, 2), factors).data
    assert [t for t, _, _ in d["factors"]] == ["a3*s3 + d4*c3", "a2*c2 + a3*c23 - d4*s23"]
    assert d["not_drawn"] == [("s5", "does not involve either joint of the plane")]
    values = m.spec.parameter_values()
    fs = [evaluator(sp.Matrix([e]), m.q, values) for e, _ in factors[:2]]
    for k, (_, _, segs) in enumerate(d["factors"]):
        pts = np.vstack(segs)
        for p in pts[rng.choice(len(pts), 6, replace=False)]:
            q = d["fixed"].copy()
            q[1], q[2] = p
            assert abs(fs[k](*q)[0, 0]) < 2e-3
            assert abs(np.linalg.det(ref.fd_jacobian(m.spec, q))) < 2e-5
    det_pts = np.vstack(d["segments"])
    for p in det_pts[rng.choice(len(det_pts), 12, replace=False)]:
        q = d["fixed"].copy()
        q[1], q[2] = p
        assert min(abs(f(*q)[0, 0]) for f in fs) < 2e-3


def test_ellipsoid_sections_numbers():
    """Each drawn section lies in its coordinate plane on v^T (J J^T)^-1 v = 1; the principal
    semi-axes are the singular values of a finite-difference J_v."""
    m = model("anthropomorphic")
    q = np.array([0.3, 0.8, -1.1])
    Jv = ref.fd_jacobian(m.spec, q)[:3]
    fig = figures.ellipsoid_sections(Jv, "t", "c")
    d = fig.data
    Ginv = np.linalg.inv(Jv @ Jv.T)
    for plane, pts in d["sections"].items():
        off = "xyz".replace(plane[0], "").replace(plane[1], "")
        assert np.all(pts["xyz".index(off)] == 0)
        np.testing.assert_allclose(np.einsum("im,ij,jm->m", pts, Ginv, pts), 1, rtol=1e-10)
    np.testing.assert_allclose(d["semi_axes"], np.linalg.svd(Jv, compute_uv=False))
    with pytest.raises(ValueError, match="flat"):
        figures.ellipsoid_sections(np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 0]]), "t", "c")


def test_closed_chain_report_from_j_eq():
    """3-RPS (seed 000): the report's J_eq table is the seed's [J_V]_eq and [J_w]_eq; the
    ellipsoid sections and the manipulability table are those of J_eq from an independent
    route (finite differences along the leg lengths with the R angles re-solved), and the
    actuator forces are J_eq^T F by that route too."""
    from derive.kinematics import closed_solve as solve
    from derive.report.closed import closed_sections
    from derive.report.document import Figure, Table
    from derive.printing.progress import Progress
    name, sections, _, model, (theta, phi) = closed_sections(
        str(ROOT / "robots" / "rps3.yaml"), Progress("report", "rps3", enabled=False))
    assert name == "rps3"
    titles = [s.title for s in sections]
    assert titles == ["Mechanism", "Loop closure and the equivalent Jacobian", "Statics",
                      "Manipulability", "Singularity conditions", "Figures"]
    Jfd = solve.jacobian_eq_by_resolving(model, theta, phi)
    blocks = {s.title: s.blocks for s in sections}
    jeq = [b for b in blocks["Loop closure and the equivalent Jacobian"]
           if isinstance(b, Table) and b.header[0] == "row"][0]
    table = np.array([[float(x) for x in r[1:]] for r in jeq.rows])
    seed = np.array([[-0.2313, 0.5372, 0.0114], [0.0722, -0.6758, 0.1951],
                     [1.1765, -1.6830, 0.9223], [2.1409, -6.4331, 0.4665],
                     [0.0072, -4.1216, 1.6048], [0.1565, 0.4570, -0.3285]])
    np.testing.assert_allclose(table, seed, atol=1e-4)
    fig = [b for b in blocks["Figures"] if isinstance(b, Figure)][0]
    d = fig.data
    np.testing.assert_allclose(d["semi_axes"], np.linalg.svd(Jfd[:3], compute_uv=False),
                               rtol=1e-6)
    Ginv = np.linalg.inv(Jfd[:3] @ Jfd[:3].T)
    for pts in d["sections"].values():
        np.testing.assert_allclose(np.einsum("im,ij,jm->m", pts, Ginv, pts), 1, rtol=1e-5)
    manip = [b for b in blocks["Manipulability"] if isinstance(b, Table)][0]
    lin = [float(x) for x in manip.rows[0][1].split(", ")]
    np.testing.assert_allclose(lin, np.linalg.svd(Jfd[:3], compute_uv=False), rtol=1e-5)
    forces = [b for b in blocks["Statics"] if isinstance(b, Table)][0]
    fz = [float(x) for x in forces.rows[0][1].split(", ")]
    np.testing.assert_allclose(fz, Jfd.T @ np.array([0, 0, 1.0, 0, 0, 0]), rtol=1e-4)
    sing = [b for b in blocks["Singularity conditions"] if isinstance(b, Code)][0].text
    assert "gain singularities: det K* = 0" in sing and "loss singularities" in sing
