"""`rkarm reproduce`: the four papers' reports (issue #8).

What is tested, and against what:

- the computed columns against independent computations: the exact columns
  against the matrix exponential (scipy.linalg.expm, not rkarm's closed form),
  the numerical columns against a hand-written Runge-Kutta loop over the
  method's exact tableau (or, for LF7, the limiting-formula update written out
  here), the stability polynomials against the product A^k e computed here in
  fractions and against the printed polynomials, the real intervals against a
  bisection of |R(x)| = 1, the 2024 energy check against a finite-difference
  energy drift of the printed (min) inertia matrix built here in numpy;
- that every table and figure of each report is produced and written;
- that the recorded printed values match the papers' text: every entry of the
  data files keeps a verbatim ``quote`` of the printed text; the number must
  parse from the quote (always checked), and the quote must occur in the
  transcription of the paper *when the transcription is available*
  (``/work/shared/seeds``, outside the repository; on a machine without it
  that part is skipped, and only the internal consistency is checked);
- that the printed exact solution in the data files ([2008], [2009], [2012]) and
  ``rkarm.models.PRINTED`` agree exactly (keys, printed strings, which paper
  prints which), that [2012]'s printed model numbers are ``LinearArm.paper()``'s
  (its joint-2 A0, A1, B0 squared), and that the reports show these entries;
- that the HTML page opens in headless Chromium without errors on the console
  and shows its figures (the screenshot is not blank and holds an image
  region). Chromium is Debian's ``chromium``; when /usr/bin/chromium is missing
  the session fixture installs it with apt-get (as root), or fails with a
  message saying how to install it.
"""

from __future__ import annotations

import functools
import re
import shutil
import subprocess
import tempfile
import time
import tomllib
from collections.abc import Iterator
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

SEEDS = Path("/work/shared/seeds")
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-logging=stderr",
    "--v=0",
]


def _find_chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        exe = shutil.which(name)
        if exe:
            return exe
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None


@pytest.fixture(scope="session")
def chromium() -> str:
    """The path of a headless-capable Chromium, installed with apt-get when missing."""
    return debian_tool("chromium", _find_chromium, "the HTML tests")


def _screenshot(chromium: str, html: Path, png: Path) -> subprocess.CompletedProcess[str]:
    with tempfile.TemporaryDirectory(prefix="rkarm-chromium-") as profile:
        return subprocess.run(
            [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--screenshot={png}",
             "--window-size=1200,3000", html.resolve().as_uri()],
            capture_output=True, text=True, timeout=180,
        )  # fmt: skip


PAGE_ERRORS = re.compile(r"Uncaught|Failed to load|ERR_FILE_NOT_FOUND|net::ERR_|Not allowed to load", re.I)


def _page_errors(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if PAGE_ERRORS.search(line)]


def test_chromium_harness_sees_an_embedded_image(chromium: str, tmp_path: Path) -> None:
    """The harness itself: a page with one data-URI PNG renders to a non-blank screenshot."""
    import base64
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.new("RGB", (300, 200), (20, 60, 160)).save(buf, format="PNG")
    uri = "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()
    page = tmp_path / "p.html"
    page.write_text(f'<!doctype html><html><body style="margin:0"><img src="{uri}"></body></html>')
    png = tmp_path / "p.png"
    proc = _screenshot(chromium, page, png)
    assert png.exists(), proc.stderr[-2000:]
    img = np.asarray(Image.open(png).convert("RGB"))
    assert np.all(np.abs(img[50, 50].astype(int) - (20, 60, 160)) <= 2)
    assert not _page_errors(proc.stderr)


# -- the package ------------------------------------------------------------------------------------

import rkarm  # noqa: E402
import rkarm.cli  # noqa: E402
from conftest import debian_tool  # noqa: E402
from rkarm.reproduce import (  # noqa: E402
    _stability,
    baccouch2024,
    muthukrishnan2012,
    reproduce,
)
from rkarm.reproduce import senthilkumar2008 as s2008  # noqa: E402
from rkarm.reproduce.data import PAPER_FILES, load, printed_number  # noqa: E402
from rkarm.reproduce.report import to_markdown  # noqa: E402

ARM = rkarm.models.LinearArm.paper()


@functools.cache
def _markdown(paper: str) -> str:
    """A paper's report as Markdown, built once per test session (the reports are deterministic)."""
    from rkarm.reproduce import build

    return to_markdown(build(paper))


REPO = Path(__file__).resolve().parent.parent


def _expm_exact(t: float) -> np.ndarray:
    """The reduced arm's exact state by the matrix exponential of the augmented system (not the closed form)."""
    M = np.zeros((5, 5))
    M[:4, :4], M[:4, 4] = ARM.A, ARM.b
    return np.asarray(expm(t * M) @ np.append(ARM.y0, 1.0))[:4]


def _method_file(name: str) -> dict:  # type: ignore[type-arg]
    """The shipped method file with this name or alias, read with tomllib alone (no rkarm code), so that
    the reference loops below do not share rkarm's loader."""
    for path in sorted((REPO / "methods").rglob("*.toml")):
        if "printed" in path.parts:
            continue
        data = tomllib.loads(path.read_text())
        if name == data["name"] or name in data.get("aliases", []):
            return data
    raise AssertionError(f"no method file for {name}")


def _lower(rows: list[list[str]]) -> list[list[Fraction]]:
    """A strictly lower triangular A from a method file's rows (row i holds a_i0 .. a_i,i-1)."""
    return [[Fraction(row[j]) if j < len(row) else Fraction(0) for j in range(len(rows))] for row in rows]


def _rk_tableau(y0: np.ndarray, h: float, steps: int, name: str) -> np.ndarray:
    """A hand-written explicit RK loop over the method file's exact tableau, on e' = A e + b."""
    data = _method_file(name)
    A = np.array([[float(x) for x in row] for row in _lower(data["A"])])
    b = np.array([float(Fraction(x)) for x in data["b"]])
    f = lambda y: ARM.A @ y + ARM.b  # noqa: E731
    y = y0.copy()
    for _ in range(steps):
        k: list[np.ndarray] = []
        for i in range(len(b)):
            k.append(f(y + h * sum((A[i, j] * k[j] for j in range(i)), np.zeros(4))))
        y = y + h * sum(bi * ki for bi, ki in zip(b, k, strict=True))
    return y


def _lf_loop(y0: np.ndarray, h: float, steps: int) -> np.ndarray:
    """LF7 written out: x_i = x_n + h (sum_j a_ij f_j + h alpha_i y''), update with b and beta2; y'' = A (A y + b)."""
    data = _method_file("LF7")
    A = [[float(x) for x in row] for row in _lower(data["A"])]
    alpha, b = ([float(Fraction(x)) for x in data[key]] for key in ("alpha", "b"))
    beta2 = float(Fraction(data["beta2"]))
    f = lambda y: ARM.A @ y + ARM.b  # noqa: E731
    y = y0.copy()
    for _ in range(steps):
        f2 = ARM.A @ f(y)
        k: list[np.ndarray] = []
        for i in range(len(b)):
            k.append(f(y + h * (sum((A[i][j] * k[j] for j in range(i)), np.zeros(4)) + h * alpha[i] * f2)))
        y = y + h * (sum(bi * ki for bi, ki in zip(b, k, strict=True)) + h * beta2 * f2)
    return y


# -- printed values ---------------------------------------------------------------------------------------------


def _entries(d: dict) -> list[dict]:
    return [e for v in d.values() if isinstance(v, list) for e in v]


@pytest.mark.parametrize("paper", list(PAPER_FILES))
def test_printed_values_parse_from_their_quotes(paper: str) -> None:
    """Internal consistency (always checked): each printed string sits in its verbatim quote, and the
    recorded number is what the printed string reads as."""
    d = load(paper)
    entries = _entries(d)
    assert entries
    for e in entries:
        assert e["quote"], e
        if "printed" in e:
            assert e["printed"] in e["quote"], e
        if "value" in e and paper != "2024":
            v = printed_number(e["printed"])
            assert v == (-e["value"] if e.get("sign_from_formula") else e["value"]), e
        if paper == "2024" and "value" in e and isinstance(e["value"], float):
            assert float(re.search(r"= (\d+)\$", e["printed"]).group(1)) == e["value"], e  # type: ignore[union-attr]


def _parse_poly(tex: str) -> list[Fraction]:
    """Coefficients of a printed polynomial "1 + z + \\frac{z^2}{2} - \\frac{853z^5}{19008} + O(z^6)"."""
    rhs = tex.split("=", 1)[1].replace("O(z^6)", "")
    out: dict[int, Fraction] = {}
    for sign, num, power, den, bare in re.findall(r"([+-]?)\s*(?:\\frac\{(\d*)z\^(\d+)\}\{(\d+)\}|(z|\d+))", rhs):
        sgn = -1 if sign == "-" else 1
        if den:
            out[int(power)] = Fraction(sgn * int(num or 1), int(den))
        elif bare == "z":
            out[1] = Fraction(sgn)
        else:
            out[0] = Fraction(sgn * int(bare))
    return [out.get(k, Fraction(0)) for k in range(max(out) + 1)]


def test_printed_polynomials_parse_from_their_quotes() -> None:
    for p in load("2009")["polynomial"]:
        assert _parse_poly(p["quote"]) == [Fraction(c) for c in p["coefficients"]], p["label"]


@pytest.mark.parametrize("paper", list(PAPER_FILES))
def test_quotes_occur_in_the_paper_text(paper: str) -> None:
    """Every quote occurs verbatim in the transcription (only where /work/shared/seeds is present)."""
    d = load(paper)
    seed = SEEDS / d["paper"]["seed"]
    if not seed.exists():
        pytest.skip(f"{seed} not available (outside the repository); internal consistency is checked elsewhere")
    text = seed.read_text(encoding="utf-8")
    missing = [e["quote"] for e in _entries(d) if e["quote"] not in text]
    assert not missing, missing[:5]
    for k in ("h_quote",):
        if k in d["paper"]:
            assert d["paper"][k] in text


def _signed(e: dict) -> str:
    """The printed string with the sign the formula's operator gives it (as rkarm.models.PRINTED records it)."""
    return f"-{e['printed']}" if e.get("sign_from_formula") else e["printed"]


PRINTED_PAPERS = ("2008", "2009", "2012")


def _printed_places(where: str) -> dict[str, str]:
    """PRINTED's ``where``, "[2008] (5.9)-(5.10), [2009] (6)", as {"2008": "(5.9)-(5.10)", "2009": "(6)"}."""
    return dict(re.findall(r"\[(\d{4})\] (\([^,]*\))", where))


def test_printed_exact_solution_agrees_with_rkarm_models_printed() -> None:
    """The data files' [[exact]] entries and rkarm.models.PRINTED hold the same printed exact solution: per paper
    the same keys with the same printed strings (signed as PRINTED writes them) and notes, each entry's equation
    among those PRINTED names for that paper, no entry twice; and every PRINTED entry is printed by some paper."""
    PRINTED = rkarm.models.PRINTED
    places = [_printed_places(p.where) for p in PRINTED]
    assert all(places) and all(set(pl) <= set(PRINTED_PAPERS) for pl in places), [p.where for p in PRINTED]
    for paper in PRINTED_PAPERS:
        exact = load(paper)["exact"]
        ours = [(e["key"], _signed(e), e.get("note", "")) for e in exact]
        theirs = [(p.key, p.printed, p.note) for p, pl in zip(PRINTED, places, strict=True) if paper in pl]
        assert len(set(ours)) == len(ours) and len({k for k, _, _ in ours}) == len(ours), paper
        assert sorted(ours) == sorted(theirs), paper
        for e in exact:
            p, pl = next(
                (p, pl) for p, pl in zip(PRINTED, places, strict=True) if (p.key, p.printed) == (e["key"], _signed(e))
            )
            assert e["where"].startswith("eq. ") and e["where"][4:] in pl[paper], (paper, e["where"], p.where)
            assert e["value"] == float(p.printed), e
    assert {"2008", "2009", "2012"} == set().union(*places)
    # the per-paper variants PRINTED records are where they belong
    by = {paper: {e["key"]: _signed(e) for e in load(paper)["exact"]} for paper in PRINTED_PAPERS}
    assert [by[p]["e2.sin"] for p in PRINTED_PAPERS] == ["0.463502099", "0.463502009", "0.463502009"]
    assert [by[p]["e3.fast_rate"] for p in PRINTED_PAPERS] == ["-0.113404416", "-0.113404416", "-0.11340416"]
    assert "e4.fast_coefficient" not in by["2012"] and len(by["2008"]) == len(by["2009"]) == 14


def test_2012_printed_parameters_and_rkarm_readings() -> None:
    """[2012]'s model as printed: section 3's parameters, the matrices of (3.4), T1, T2, (3.6) and the initial
    state. Every number is LinearArm.paper()'s (negated where the matrix holds -A), except the Example's joint-2
    A0, A1, B0, whose squares rkarm uses (eq. 3.2) and the matrices print."""
    params = load("2012")["parameter"]
    assert len(params) == 24
    names = [p["name"] for p in params]
    for n in ("A10", "A11", "B10", "A20", "A21", "B20"):
        assert names.count(n) == 2, n  # the Example's text and the matrices
    assert {"T1", "T2", "q1d", "q2d", "q1(0)", "q2(0)", "q1'(0)", "q2'(0)"} | {f"e{k}(0)" for k in range(1, 5)} == {
        n for n in names if names.count(n) == 1
    }
    used = muthukrishnan2012.model_quantities_2012(ARM)
    squared = []
    for p in params:
        u = -used[p["name"]] if p.get("negated") else used[p["name"]]
        if abs(u - p["value"]) > 1e-12:
            squared.append(p["name"])
            assert p["where"] == "section 3, Example" and abs(p["value"] ** 2 - u) < 1e-15, p
    assert sorted(squared) == ["A20", "A21", "B20"]
    assert used["q1d"] == used["q2d"] == 1.0 and list(ARM.y0) == [used[f"e{k}(0)"] for k in range(1, 5)]


@pytest.mark.parametrize("paper,caption", [("2008", "Eqs. (5.9)-(5.10)"), ("2009", "Eq. (6)"), ("2012", "Eq. (3.8)")])
def test_reports_show_the_data_files_exact_solution_and_parameters(paper: str, caption: str) -> None:
    """The reports' tables are the data files' entries: the exact solution row by row, beside
    ClosedForm.values(); the parameters beside LinearArm.paper()'s."""
    from rkarm.reproduce import build

    d = load(paper)
    rep = build(paper)
    values = ARM.closed_form().values()
    table = next(t for t in rep.tables if t.caption.startswith(f"{caption}, the exact solution"))
    assert [(r[0], r[2]) for r in table.rows] == [(e["key"], _signed(e)) for e in d["exact"]]
    for r, e in zip(table.rows, d["exact"], strict=True):
        assert float(r[3]) == pytest.approx(values[e["key"]], rel=1e-10)
        assert float(r[4]) == pytest.approx(values[e["key"]] - e["value"], rel=1e-2, abs=1e-300)
    ptable = next(t for t in rep.tables if t.caption.startswith("Parameters: printed"))
    assert [r[-3] for r in ptable.rows] == [p["printed"] for p in d["parameter"]]


def test_2008_data_is_complete() -> None:
    d = load("2008")["value"]
    assert len(d) == 4 * 5 * 9
    keys = {(v["table"], v["t"], v["method"], v["kind"]) for v in d}
    assert len(keys) == len(d)


# -- computed columns against independent computations ---------------------------------------------------------


def test_2008_exact_columns_match_the_matrix_exponential() -> None:
    vals = s2008.table_values(s2008.METHODS_2008, s2008.TABLE_H)
    for j, t in enumerate(s2008.TIMES):
        np.testing.assert_allclose(vals["exact"][:, j], _expm_exact(t), rtol=0, atol=1e-13)


@pytest.mark.parametrize("label,name", s2008.METHODS_2008)
def test_2008_numerical_columns_match_a_hand_written_stepper(label: str, name: str) -> None:
    vals = s2008.table_values(s2008.METHODS_2008, s2008.TABLE_H)
    for j, t in enumerate(s2008.TIMES):
        steps = round(t / s2008.TABLE_H)
        ref = (
            _lf_loop(ARM.y0, s2008.TABLE_H, steps) if name == "LF7" else _rk_tableau(ARM.y0, s2008.TABLE_H, steps, name)
        )
        np.testing.assert_allclose(vals[label]["solution"][:, j], ref, rtol=0, atol=1e-13)
        np.testing.assert_allclose(vals[label]["error"][:, j], ref - _expm_exact(t), rtol=0, atol=1e-12)


def test_2008_printed_exact_columns_follow_from_the_model() -> None:
    """The printed exact columns agree with the exact solution to about 1e-7 (the README's finding)."""
    for v in load("2008")["value"]:
        if v["method"] == "exact":
            assert abs(_expm_exact(v["t"])[v["table"] - 1] - v["value"]) < 3e-7, v


def _poly_from_tableau(name: str) -> list[Fraction]:
    """R(z) = 1 + sum_k (b . A^(k-1) 1) z^k, exactly, from the method file."""
    data = _method_file(name)
    A, b = _lower(data["A"]), [Fraction(x) for x in data["b"]]
    s = len(b)
    coeffs, v = [Fraction(1)], [Fraction(1)] * s
    for _ in range(s):
        coeffs.append(sum((bi * vi for bi, vi in zip(b, v, strict=True)), Fraction(0)))
        v = [sum((A[i][j] * v[j] for j in range(i)), Fraction(0)) for i in range(s)]
    while coeffs[-1] == 0:
        coeffs.pop()
    return coeffs


def test_2009_stability_polynomials_exact() -> None:
    for p in load("2009")["polynomial"]:
        ours = _poly_from_tableau(p["method"])
        assert rkarm.analysis.stability_polynomial(p["method"]) == ours
        if p["label"] != "Q2":
            assert ours == [Fraction(c) for c in p["coefficients"]], p["label"]
        else:
            assert ours[4] == Fraction(1, 24) != Fraction(p["coefficients"][4])
            assert _stability.implied_order([Fraction(c) for c in p["coefficients"]]) == 3


@pytest.mark.parametrize("name", ["RK4", "RK-Butcher", "RK6"])
def test_2009_real_intervals_against_bisection(name: str) -> None:
    coeffs = [float(c) for c in _poly_from_tableau(name)]
    R = lambda x: abs(sum(c * x**k for k, c in enumerate(coeffs)))  # noqa: E731
    a, b = -1.0, -6.0  # |R(-1)| <= 1 < |R(-6)| for these three
    for _ in range(80):
        m = 0.5 * (a + b)
        a, b = (m, b) if R(m) <= 1 else (a, m)
    assert abs(rkarm.analysis.stability_interval(name)[0] - a) < 1e-9
    assert abs(_stability.real_interval_of(_poly_from_tableau(name)) - a) < 1e-6


def test_2012_columns_against_mpmath_reference() -> None:
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from reference import mean_rk4

    cols = muthukrishnan2012.computed_columns(0.01)
    A10, A11, B10, A20, A21, B20 = (ARM.A10, ARM.A11, ARM.B10, ARM.A20, ARM.A21, ARM.B20)

    def f(t, y):
        return [y[1], B10 - A11 * y[1] - A10 * y[0], y[3], B20 - A21 * y[3] - A20 * y[2]]

    for j, t in enumerate(muthukrishnan2012.TIMES_2012):
        ex = _expm_exact(t)
        np.testing.assert_allclose(cols["exact"][:, j], [ex[0] + 1, ex[2] + 1], rtol=0, atol=1e-13)
        if j in (1, 10):  # t = 0.5 and 5: 50 and 500 steps at 30 digits
            y, _ = mean_rk4.integrate("centroidal", f, 0.0, t, list(ARM.y0), round(t / 0.01), dps=30)
            ref = np.array([float(y[0]) + 1, float(y[2]) + 1])
            np.testing.assert_allclose(cols["RKCeM"][:, j], ref, rtol=0, atol=1e-12)
            np.testing.assert_allclose(cols["signed"][:, j], ref - [ex[0] + 1, ex[2] + 1], rtol=0, atol=1e-12)
            np.testing.assert_allclose(cols["error"][:, j], np.abs(ref - [ex[0] + 1, ex[2] + 1]), rtol=0, atol=1e-12)


def test_2024_printed_mass_matrix_and_energy_check() -> None:
    chain = rkarm.models.PlanarChain([1.0, 2.0, 3.0], [1.0, 0.5, 2.0])
    th = np.array([0.3, -0.4, 1.1])
    n = 3
    lit = np.array([[sum(chain.masses[i] * chain.lengths[k] * chain.lengths[q] * np.cos(th[q] - th[k])
                         for i in range(min(k, q), n)) for k in range(n)] for q in range(n)])  # fmt: skip
    np.testing.assert_allclose(baccouch2024.mass_matrix_min(chain, th), lit, rtol=1e-14)
    chk = baccouch2024.energy_check(
        rkarm.models.PlanarChain([1.0, 1.0, 1.0], [2.0, 1.0, 1.0]), np.array([0.2, 0.7, 1.2]), 1.0
    )
    assert chk["drift_max"] < 1e-8
    assert chk["drift_min_true"] > 1e-3 and chk["drift_min_printed"] > 1e-3
    assert chk["min_eig"] < 0


# -- the reports -----------------------------------------------------------------------------------------------

EXPECTED = {  # paper: (tables, figures)
    # 2008: parameters, exact solution, the printed RK6s, (3.4)-(3.5), (4.2)-(4.22), tables 1-4 (8), the search
    # and the fits (2), the printed LF, the claim, the nonlinear arm's terms and equations (2), the identified
    # reduced models
    "2008": (2 + 1 + 1 + 1 + 8 + 2 + 1 + 1 + 2 + 1, 2),
    "2009": (2 + 1 + 8 + 2 + 1, 4),  # ... the RK-Butcher tableau ...
    "2012": (2 + 2 + 1 + 1, 4),  # parameters, exact solution (3.8), tables 1-2, the search, the means; figs 1-2 + 2
    "2024": (6 + 1 + 1, 1 + 13),  # figure 1 (the schematic), then the examples' and the energy check
}


@pytest.fixture(scope="session")
def written(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, list[Path]]]:
    out = tmp_path_factory.mktemp("reproduce")
    t0 = time.perf_counter()
    files = reproduce("all", out)
    print(f"\n[test_reproduce] rkarm reproduce all: {time.perf_counter() - t0:.1f} s")
    yield files


@pytest.mark.parametrize("paper", list(EXPECTED))
def test_every_table_and_figure_is_produced(paper: str, written: dict[str, list[Path]]) -> None:
    from rkarm.reproduce import build

    n_tables, n_figs = EXPECTED[paper]
    rep = build(paper)
    assert len(rep.tables) == n_tables
    assert len(rep.figures) == n_figs
    files = written[paper]
    md, page, pngs = files[0], files[1], files[2:]
    assert md.name == "report.md" and page.name == "report.html" and len(pngs) == n_figs
    text = md.read_text()
    for p in pngs:
        assert p.stat().st_size > 5000 and f"]({p.name})" in text
    assert text.count("\n**") >= n_tables
    html = page.read_text()
    assert html.count('src="data:image/png;base64,') == 2 * n_figs  # the overview thumbnails and the figures
    assert "http://" not in html and "https://" not in html and "<script" not in html
    assert html.count("<table>") == n_tables


def test_cli_reproduce(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert rkarm.cli.main(["reproduce", "2012", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "report.html" in out and (tmp_path / "muthukrishnan2012" / "report.html").exists()
    assert rkarm.cli.main(["reproduce", "1999", "--out", str(tmp_path)]) == 2


@pytest.mark.parametrize("paper", list(EXPECTED))
def test_html_opens_in_chromium_and_shows_its_figures(paper: str, written: dict[str, list[Path]], chromium: str,
                                                      tmp_path: Path) -> None:  # fmt: skip
    from PIL import Image

    page = written[paper][1]
    png = tmp_path / "shot.png"
    proc = _screenshot(chromium, page, png)
    assert png.exists(), f"no screenshot (rc {proc.returncode}):\n{proc.stderr[-3000:]}"
    assert not _page_errors(proc.stderr), _page_errors(proc.stderr)
    img = np.asarray(Image.open(png).convert("RGB")).astype(int)
    nonwhite = np.any(img < 245, axis=2)
    assert nonwhite.mean() > 0.02, "the screenshot is (nearly) blank"
    # figure pixels: coloured (not grey) pixels, as text and table borders are grey or black; the page opens
    # with thumbnails of its figures, so they lie inside the 1200 x 3000 screenshot
    coloured = (img.max(axis=2) - img.min(axis=2)) > 40
    rows = np.flatnonzero(coloured.any(axis=1))
    assert coloured.sum() > 300 and rows[-1] - rows[0] > 80, "no image region with coloured pixels in the screenshot"


def test_the_2008_and_2009_reports_examine_the_reduced_model() -> None:
    """Issue 10's finding in both reports: the identified models are stable, the printed one is not."""
    from rkarm.reproduce import build

    for paper in ("2008", "2009"):
        rep = build(paper)
        table = next(t for t in rep.tables if t.caption.startswith("Identified reduced models"))
        assert len(table.rows) == 4
        for row in table.rows:
            a0, a1, _ = (float(x) for x in row[1].split(", "))
            assert a0 > 0 and a1 > 0  # stable, unlike the printed A11 = -0.2140
            assert float(row[-1]) > 10  # the printed model's NRMSE on the same data


def test_2012_mean_fallbacks_are_counted_where_a_slope_changes_sign() -> None:
    """[2012]'s report counts RKCeM's fallbacks instead of asserting one "at the first step" (issue 20): none in
    the first step (e2(0) = e4(0) = 0 gives zero slopes, where the means are defined), none on [0, 4.5], and the
    first in the step the bisection names, checked against the runs of one step less and of that step (their
    counts) and against the sign of e2' from the closed form (it changes sign inside that step)."""
    h = 0.01
    assert muthukrishnan2012.mean_fallbacks("RKCeM", h, 1) == 0
    assert muthukrishnan2012.mean_fallbacks("RKCeM", h, 450) == 0
    k = muthukrishnan2012.first_fallback_step("RKCeM", h, 500)
    assert k is not None
    assert muthukrishnan2012.mean_fallbacks("RKCeM", h, k - 1) == 0 < muthukrishnan2012.mean_fallbacks("RKCeM", h, k)
    delta = 1e-6  # e2' by a central difference of the closed form
    d2 = [(ARM.exact(t + delta)[1] - ARM.exact(t - delta)[1]) / (2 * delta) for t in ((k - 1) * h, k * h)]
    assert d2[0] * d2[1] < 0, d2
    text = _markdown("2012")
    assert "At the first step" not in text
    assert f"in step {k} (t = {(k - 1) * h:.2f} ... {k * h:.2f})" in text


def test_2009_reads_joint_2_squared_by_its_own_exact_solution() -> None:
    """[2009] prints A20, A21, B20 plain in eq. (5); the report justifies squaring them by the paper's own
    exact solution (6), not by [2008]'s (5.7) (issue 20). Checked here from the printed numbers alone: e3's
    exponents in (6) are the roots of s^2 + A21^2 s + A20^2 (numpy.roots) to 1e-9 (the printed fast rate is
    itself misprinted in its last digits, its data entry says), the plain parameters give complex roots, and
    (6)'s constant is B20^2 / A20^2."""
    exact = {e["key"]: e["value"] for e in load("2009")["exact"]}
    plain = {p["name"]: p["value"] for p in load("2009")["parameter"]}
    a20, a21, b20 = plain["A20"], plain["A21"], plain["B20"]
    roots = np.sort(np.roots([1.0, a21**2, a20**2]).real)
    printed = np.sort([exact["e3.fast_rate"], exact["e3.slow_rate"]])
    assert np.allclose(roots, printed, atol=1e-9), (roots, printed)
    assert np.iscomplex(np.roots([1.0, a21, a20])).all()
    assert abs(b20**2 / a20**2 - exact["e3.constant"]) < 1e-8
    text = _markdown("2009")
    assert "exact solution (6)" in text and "eq. 5.7" not in text


def test_2012_errors_keep_their_signs() -> None:
    """[2012]'s Table 2 prints magnitudes; the report shows rkarm's signed RKCeM - exact beside them and the
    signed q - ex-q of the paper's Table 1 (issue 20). The printed values are read here with tomllib (not
    rkarm's loader); rkarm's signed errors are those that test_2012_columns_against_mpmath_reference checks
    against a 30-digit RKCeM and expm. The report's count of opposite and equal signs must be this one."""
    data = tomllib.loads((REPO / "python/rkarm/reproduce/data/muthukrishnan2012.toml").read_text())
    look = {(v["table"], v["t"], v["column"]): v["value"] for v in data["value"]}
    cols = muthukrishnan2012.computed_columns(0.01)
    products = [
        float(cols["signed"][joint, j]) * (look[(1, t, f"q{joint + 1}")] - look[(1, t, f"ex-q{joint + 1}")])
        for j, t in enumerate(muthukrishnan2012.TIMES_2012)
        for joint in (0, 1)
    ]
    opposite, same = sum(p < 0 for p in products), sum(p > 0 for p in products)
    assert look[(1, 0.5, "q1")] - look[(1, 0.5, "ex-q1")] < 0 < cols["signed"][0, 1]  # the example
    text = _markdown("2012")
    assert f"opposite signs at {opposite} of the times and the same sign at {same} (" in text
    assert "| 0.50 | 1.81e-06 | 5.7240E-06 | -5.72e-06 |" in text


def test_2008_printed_errors_are_read_in_their_own_rows_convention() -> None:
    """[2008]'s error columns change sign convention between tables and inside a column (issue 20): each
    printed error is read by its own row (printed solution - printed exact, or its negative) and compared with
    its sign. Recounted here from the data file read with tomllib: table 3's RKAM column is num - ex at
    t = 0.25 and ex - num after; the errors that match neither convention are the ones the report compares in
    absolute value, and only those."""
    data = tomllib.loads((REPO / "python/rkarm/reproduce/data/senthilkumar2008.toml").read_text())
    look = {(v["table"], v["t"], v["method"], v["kind"]): v["value"] for v in data["value"]}
    neither = 0
    conventions = {}
    for (table, t, m, kind), err in look.items():
        if kind != "error":
            continue
        d = look[(table, t, m, "solution")] - look[(table, t, "exact", "solution")]
        how = "num - ex" if abs(err - d) <= 2e-10 else "ex - num" if abs(err + d) <= 2e-10 else "neither"
        conventions[(table, t, m)] = how
        neither += how == "neither"
    assert [conventions[(3, t, "RK4")] for t in (0.25, 0.5, 0.75, 1.0)] == ["num - ex"] + ["ex - num"] * 3
    assert 0 < neither < 10
    text = _markdown("2008")
    assert text.count("(of abs)") == neither
    assert "| 0.25 | 1.56e-10 | -0.0000834654 | num - ex |" in text
    assert "| -0.0000834654 | num - ex | 8.35e-05 |" in text  # computed - printed, the sign kept


# -- the 2008 report's sections 2-5 (issue 20) ------------------------------------------------------------------


def _paper_arrays(name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A limiting formula's A, b, c from its method file (tomllib), in the 2008 paper's stage numbers 1..8 as
    object arrays of Fractions (index 0 and the y'' stage 2 stay zero)."""
    data = _method_file(name)
    paper = (1, 3, 4, 5, 6, 7, 8)
    A = np.full((9, 9), Fraction(0), dtype=object)
    b = np.full(9, Fraction(0), dtype=object)
    c = np.full(9, Fraction(0), dtype=object)
    for r, i in enumerate(paper):
        b[i], c[i] = Fraction(data["b"][r]), Fraction(data["c"][r])
        for j, x in enumerate(data["A"][r]):
            A[i, paper[j]] = Fraction(x)
    return A, b, c


def _from(v: np.ndarray, lo: int) -> np.ndarray:
    """v with entries (or columns) below the paper index lo set to zero: a sum that starts at lo."""
    out = v.copy()
    if out.ndim == 1:
        out[:lo] = Fraction(0)
    else:
        out[:, :lo] = Fraction(0)
    return out


def test_2008_printed_conditions_against_matrix_products() -> None:
    """The transcribed (4.2)-(4.22) (rkarm.reproduce.conditions2008, nested loops over rkarm's Method) against
    a second algorithm: matrix-vector products over LF7's file read with tomllib, in the paper's numbering.
    Checked: the literal and read (4.15), (4.21), and (4.13), (4.18) - and every read residual of LF7 is 0,
    while a perturbed b1 breaks (4.10)."""
    import dataclasses

    from rkarm.methods import method
    from rkarm.reproduce.conditions2008 import paper_coefficients, printed_conditions

    A, b, c = _paper_arrays("LF7")
    one = np.full(9, Fraction(1), dtype=object)
    c2, c3 = c * c, c * c * c
    cum_c2 = np.array([sum(c2[4:i], Fraction(0)) for i in range(9)], dtype=object)  # sum_{k=4}^{i-1} c_k^2
    expected = {
        "(4.13)": (_from(b, 5) @ _from(A, 4) @ c2 - Fraction(1, 12), None),
        "(4.15)": (
            _from(b, 6) @ ((_from(A, 5) * _from(A, 5)) @ one * cum_c2) - Fraction(1, 60),
            _from(b, 6) @ _from(A, 5) @ _from(A, 4) @ c2 - Fraction(1, 60),
        ),
        "(4.18)": (_from(b, 7) @ _from(A, 6) @ _from(A, 5) @ _from(A, 4) @ c2 - Fraction(1, 360), None),
        "(4.21)": (
            _from(b, 7) @ _from(A, 6) @ _from(A, 5) @ (c3 * (_from(A, 4) @ one)) - Fraction(1, 840),
            _from(b, 7) @ _from(A, 6) @ _from(A, 5) @ _from(A, 4) @ c3 - Fraction(1, 840),
        ),
    }
    p = paper_coefficients(method("LF7"))
    conds = {cond.where: cond for cond in printed_conditions()}
    assert len(conds) == 21
    for where, (literal, read) in expected.items():
        assert conds[where].literal(p) == literal, where
        if read is not None:
            assert conds[where].reading is not None and conds[where].reading(p) == read, where
    assert expected["(4.15)"][0] != 0 and expected["(4.21)"][0] != 0  # the prints cannot be read literally
    for cond in conds.values():
        assert (cond.reading or cond.literal)(p) == 0, cond.where
    bad = dataclasses.replace(p, b={**p.b, 1: p.b[1] + Fraction(1, 100)})
    assert conds["(4.10)"].literal(bad) == Fraction(1, 100)


def test_2008_every_printed_condition_against_matrix_products_on_a_perturbed_formula() -> None:
    """All 21 transcribed conditions, literal and read, against matrix-vector products on LF7 with every
    coefficient perturbed (so that no condition holds and a wrong index range shows): the transcription's nested
    loops over the paper's ranges and the products over masked matrices are two ways of writing each sum."""
    from rkarm.reproduce.conditions2008 import STAGES, PaperCoefficients, printed_conditions

    A, b, c = _paper_arrays("LF7")
    alpha = np.full(9, Fraction(0), dtype=object)
    data = _method_file("LF7")
    for r, i in enumerate(STAGES):
        alpha[i] = Fraction(data["alpha"][r])
    rng = np.random.default_rng(7)
    bump = lambda: Fraction(int(rng.integers(1, 50)), 997)  # noqa: E731
    for i in STAGES:
        b[i] += bump()
        alpha[i] += bump()
        c[i] += bump() if i > 1 else 0
        for j in STAGES:
            A[i, j] += bump() if j < i else 0
    beta2 = Fraction(data["beta2"]) + bump()
    p = PaperCoefficients(
        a={i: {j: A[i, j] for j in STAGES if j < i} for i in STAGES},
        c={i: c[i] for i in STAGES},
        alpha={i: alpha[i] for i in STAGES},
        b={i: b[i] for i in STAGES},
        beta2=beta2,
    )
    one = np.full(9, Fraction(1), dtype=object)
    cp = [c**k for k in range(6)]
    worst = lambda xs: max(xs, key=abs)  # noqa: E731 (the transcription reports the largest defect, signed)
    c2 = lambda idx: worst([(_from(A, 3) @ c)[i] + alpha[i] - c[i] ** 2 / 2 for i in idx])  # noqa: E731
    c3 = lambda idx: worst([(_from(A, 3) @ cp[2])[i] - c[i] ** 3 / 3 for i in idx])  # noqa: E731
    cum_c2 = np.array([sum(cp[2][4:i], Fraction(0)) for i in range(9)], dtype=object)
    bac = lambda k, rhs: _from(b, 5) @ _from(A, 4) @ cp[k] - rhs  # noqa: E731
    baac = lambda k, rhs: _from(b, 6) @ _from(A, 5) @ _from(A, 4) @ cp[k] - rhs  # noqa: E731
    expected: dict[str, tuple[Fraction, Fraction | None]] = {
        "(4.2)": (alpha[3] - c[3] ** 2 / 2, None),
        "(4.3)": (c2((4, 5, 8)), c2(range(4, 9))),
        "(4.4)": (c3((4, 5, 8)), c3(range(4, 9))),
        "(4.5)": (worst([A[3, 1] - c[3]] + [A[i, 1] + (_from(A, 3) @ one)[i] - c[i] for i in range(4, 9)]), None),
        "(4.6)": (worst([(b @ A)[j] - b[j] * (1 - c[j]) for j in range(4, 8)]), None),
        "(4.7)": (_from(b, 4) @ A[:, 3], None),
        "(4.8)": (_from(b, 6) @ _from(A, 5) @ _from(A, 4) @ A[:, 3], None),
        "(4.9)": (_from(b, 5) @ _from(A, 4) @ (c * A[:, 3]), None),
        "(4.10)": (b[1] + sum(_from(b, 4)) - 1, None),
        "(4.11)": (_from(b, 4) @ c + beta2 - Fraction(1, 2), None),
        "(4.12)": (_from(b, 4) @ cp[2] - Fraction(1, 3), None),
        "(4.13)": (bac(2, Fraction(1, 12)), None),
        "(4.14)": (bac(3, Fraction(1, 20)), None),
        "(4.15)": (
            _from(b, 6) @ ((_from(A, 5) * _from(A, 5)) @ one * cum_c2) - Fraction(1, 60),
            baac(2, Fraction(1, 60)),
        ),
        "(4.16)": (bac(4, Fraction(1, 30)), None),
        "(4.17)": (baac(3, Fraction(1, 120)), None),
        "(4.18)": (_from(b, 7) @ _from(A, 6) @ _from(A, 5) @ _from(A, 4) @ cp[2] - Fraction(1, 360), None),
        "(4.19)": (bac(5, Fraction(1, 42)), None),
        "(4.20)": (baac(4, Fraction(1, 210)), None),
        "(4.21)": (
            _from(b, 7) @ _from(A, 6) @ _from(A, 5) @ (cp[3] * (_from(A, 4) @ one)) - Fraction(1, 840),
            _from(b, 7) @ _from(A, 6) @ _from(A, 5) @ _from(A, 4) @ cp[3] - Fraction(1, 840),
        ),
        "(4.22)": (_from(b, 6) @ _from(A, 5) @ (c * (_from(A, 4) @ cp[3])) - Fraction(1, 168), None),
    }
    conds = {cond.where: cond for cond in printed_conditions()}
    assert set(conds) == set(expected)
    for where, (literal, read) in expected.items():
        assert conds[where].literal(p) == literal != 0, where
        reading = conds[where].reading
        assert (reading is None) == (read is None), where
        if reading is not None:
            assert reading(p) == read != 0, where


def _bracket(quote: str) -> list[Fraction]:
    """The integer coefficients of the bracket P(z) after "\\frac{h\\lambda y_n}{2160}" in a printed update."""
    inner = re.sub(r"\\quad \(\d+\)", "", quote.split("}{2160}", 1)[1])
    inner = re.sub(r"[^0-9z^+-]", "", inner).replace("++", "+")
    terms = re.findall(r"([+-]?)(\d*)(z(?:\^(\d+))?)?", inner)
    parsed = {
        int(k or (1 if z else 0)): Fraction(int(n or 1) * (-1 if sgn == "-" else 1)) for sgn, n, z, k in terms if n or z
    }
    return [parsed[k] for k in range(len(parsed))]


def test_2008_stability_update_and_polynomials() -> None:
    """(3.3) as printed, 1 + z P(z)/2160, is not (3.4); P(z)/2160 is, and equals RK6's polynomial computed
    here from its tableau (b . A^(k-1) 1); (3.5) is RK-Butcher's. The bracket parses from its quote."""
    data = load("2008")
    upd = data["stability_update"][0]
    bracket = [Fraction(x) for x in upd["bracket"]]
    assert _bracket(upd["quote"]) == bracket
    assert _bracket(load("2009")["stability_update"][0]["quote"]) == bracket  # the 2009 paper's (11)
    for p in data["polynomial"]:
        assert _parse_poly(p["quote"]) == [Fraction(x) for x in p["coefficients"]], p["label"]
        assert _poly_from_tableau(p["method"]) == [Fraction(x) for x in p["coefficients"]], p["label"]
    quotient = [x / 2160 for x in bracket]
    assert quotient == _poly_from_tableau("RK6")
    text = _markdown("2008")
    assert "agrees with e^z only to order 1 and contradicts the paper's own (3.4)" in text
    assert "that is rkarm's computed polynomial of RK6, exactly" in text
    text2009 = _markdown("2009")
    assert "prints the update eq. (11)" in text2009 and "contradicts the paper's own (12)" in text2009
    # section 2: each printed RK6 with its order and the finder's single correction
    assert "| `rk6-a72-36-13.toml` | RK6 (the 2009 table) with the text's a72 only | a72 = 36/13 (22/13) | 1 |" in text
    assert "a53 = 35/48 (printed -35/48)" in text
    # section 4: the literal (4.21) misses by 19423/7087500 = 2.7e-3
    assert "2.74e-03 (= 19423/7087500)" in text


def test_2008_nonlinear_arm_section() -> None:
    """The printed terms' verdicts follow the closed forms of docs/errata.md: the printed D11 lacks M2 d2^2
    (5 at the papers' values), D211, D1, D2 have the opposite sign; the read equations reproduce the chain to
    round-off and the printed ones miss by O(1)."""
    text = _markdown("2008")
    i = text.index("## The nonlinear 2-link arm")
    section = text[i : text.index("## ", i + 3)]
    assert "| D11 | 5.00e+00 | differs by a constant, -5 |" in section
    for name in ("D211", "D1", "D2"):
        assert re.search(rf"\| {name} \| [^|]+ \| opposite sign \|", section), name
    for name in ("D12", "D22", "D112", "D122"):
        assert re.search(rf"\| {name} \| [^|]+ \| agrees \|", section), name
    residuals = dict(re.findall(r"\| (\(5\.[235]\)[^|]+) \| ([^|]+) \|", section))
    assert len(residuals) == 8
    for eq, r in residuals.items():
        assert (float(r) < 1e-12) == ("as printed" not in eq), eq


def test_2012_figures_1_2_redrawn() -> None:
    """Figures 1-2 (issue 20): the exact curves are the matrix exponential's solution (scipy expm); the RKCeM
    curves of all four states at t = 0.5 are a 30-digit centroidal-mean RK4 (tests/reference/mean_rk4.py, 50
    steps), and the error curves there its distance from expm; at the tabulated times the RKCeM curves are
    Table 1's computed columns; the markers are the printed values (tomllib)."""
    import sys

    sys.path.insert(0, str(Path(__file__).parent))
    from reference import mean_rk4

    A10, A11, B10, A20, A21, B20 = (ARM.A10, ARM.A11, ARM.B10, ARM.A20, ARM.A21, ARM.B20)

    def f(t: float, y: list) -> list:  # type: ignore[type-arg]
        return [y[1], B10 - A11 * y[1] - A10 * y[0], y[3], B20 - A21 * y[3] - A20 * y[2]]

    ref, _ = mean_rk4.integrate("centroidal", f, 0.0, 0.5, list(ARM.y0), 50, dps=30)
    data = tomllib.loads((REPO / "python/rkarm/reproduce/data/muthukrishnan2012.toml").read_text())
    look = {(v["table"], v["t"], v["column"]): v["value"] for v in data["value"]}
    h = float(data["paper"]["h"])
    f1, f2 = muthukrishnan2012.solution_figures(h, data["value"])
    cols = muthukrishnan2012.computed_columns(h)
    for k, (ax1, ax2) in enumerate(zip(f1.axes, f2.axes, strict=True)):
        (t, exact), (_, rkcem) = (line.get_xydata().T for line in ax1.lines[:2])
        offset = 1.0 if k in (0, 2) else 0.0
        for tt in (0.0, 1.3, 5.0):
            j = int(np.argmin(np.abs(t - tt)))
            assert abs(exact[j] - offset - _expm_exact(t[j])[k]) < 1e-13
        err = ax2.lines[0].get_ydata()
        np.testing.assert_allclose(err, np.maximum(np.abs(rkcem - exact)[1:], 1e-18), rtol=0, atol=2e-15)
        half = int(np.argmin(np.abs(t - 0.5)))
        assert abs(rkcem[half] - offset - float(ref[k])) < 1e-12
        assert abs(err[half - 1] - abs(float(ref[k]) - _expm_exact(0.5)[k])) < 1e-12
        if k in (0, 2):
            joint = k // 2
            at = [int(np.argmin(np.abs(t - tt))) for tt in muthukrishnan2012.TIMES_2012]
            np.testing.assert_allclose(rkcem[at], cols["RKCeM"][joint], rtol=0, atol=1e-12)
            q = f"q{joint + 1}"
            assert list(ax1.lines[2].get_ydata()) == [look[(1, tt, q)] for tt in muthukrishnan2012.TIMES_2012]
            assert list(ax2.lines[1].get_ydata()) == [look[(2, tt, q)] for tt in muthukrishnan2012.TIMES_2012[1:]]


def _pi_value(text: str) -> float:
    """ "3pi/2" -> 3 pi / 2, "0" -> 0."""
    if "pi" not in text:
        return float(text)
    num, _, den = text.partition("/")
    k = num.replace("pi", "") or "1"
    return float(k) * np.pi / float(den or 1)


def test_2024_printed_initial_conditions_and_gains_beside_the_scenarios() -> None:
    """Each example's printed gains, parsed here from their verbatim sentence (a K chain "K_{P_1} = K_{P_2} =
    30" gives 30 to each), are the data file's and the shipped scenario's (read with tomllib); the data
    file's reading of theta(0) is the scenario's; the report shows both and flags no difference."""
    data = tomllib.loads((REPO / "python/rkarm/reproduce/data/baccouch2024.toml").read_text())
    for g in data["gains"]:
        parsed: dict[str, dict[int, float]] = {"P": {}, "D": {}, "I": {}}
        for chain, value in re.findall(r"((?:K_\{[PDI]_\d\}\s*=\s*)+)(\d+)", g["quote"]):
            for kind, joint in re.findall(r"K_\{([PDI])_(\d)\}", chain):
                parsed[kind][int(joint)] = float(value)
        sc = tomllib.loads((REPO / f"python/rkarm/scenarios/baccouch2024-{g['example']}.toml").read_text())
        for kind, key in (("P", "kp"), ("D", "kd"), ("I", "ki")):
            got = [parsed[kind][j] for j in sorted(parsed[kind])]
            assert sorted(parsed[kind]) == list(range(1, len(got) + 1)), g["example"]
            assert got == [float(x) for x in g[key]] == [float(x) for x in sc["controller"][key]], (g["example"], key)
    for e in data["initial"]:
        sc = tomllib.loads((REPO / f"python/rkarm/scenarios/baccouch2024-{e['example']}.toml").read_text())
        np.testing.assert_allclose([_pi_value(x) for x in e["theta"]], sc["initial"]["theta"], rtol=0, atol=1e-15)
        assert [float(x) for x in e["dtheta"]] == sc["initial"]["dtheta"]
        assert [float(x) for x in e["integral"]] == sc["initial"]["integral"]
        assert e["quote"].count("\n") == len(e["theta"]) - 1  # one printed row per joint
    text = _markdown("2024")
    assert "DIFFERS" not in text
    assert text.count("| θ(0) |") == 6 and text.count("| K_I |") == 6
    assert "| pi/2, 0, pi/2 | the reading: pi/2, 0, pi/2; the other reading the text allows: pi/2, 0, 0 |" in text
    assert "| K_I | 20, 20, 10, 10, 5 | 20, 20, 10, 10, 5 | same |" in text


def test_2024_figure_1_schematic() -> None:
    """Figure 1 (issue 20): the drawn arm passes through the masses' positions (2.1), x_i = sum l_j cos theta_j,
    y_i = sum l_j sin theta_j, computed here from the scenario file (tomllib) at theta(0) and at the target."""
    from rkarm.scenarios import load_scenario

    ex = baccouch2024.SCHEMATIC_EXAMPLE
    sc = tomllib.loads((REPO / f"python/rkarm/scenarios/baccouch2024-{ex}.toml").read_text())
    lengths = np.asarray(sc["arm"]["lengths"])
    fig = baccouch2024.schematic_figure(load_scenario(f"baccouch2024-{ex}"))
    drawn = fig.axes[0].lines
    for line, theta in zip(drawn[0:4:2], (sc["initial"]["theta"], sc["target"]["theta"]), strict=True):
        x = np.concatenate([[0.0], np.cumsum(lengths * np.cos(theta))])
        y = np.concatenate([[0.0], np.cumsum(lengths * np.sin(theta))])
        np.testing.assert_allclose(line.get_xydata(), np.column_stack([x, y]), rtol=0, atol=1e-14)
    labels = {t.get_text() for t in fig.axes[0].texts}
    assert {"m1", "m2", "m3", "ℓ1", "ℓ2", "ℓ3", "θ1", "θ2 = 0", "θ3", "g"} <= labels


# -- the search for what produced the unreproduced columns (issue 20) -------------------------------------------


def test_search_finds_a_candidate_that_made_a_column() -> None:
    """The search is able to explain: a column made by RK4 at h = 0.125 on the paper's model (the hand-written
    stepper over the method file, rounded to the 2008 tables' 10 decimals) is explained by that candidate."""
    from rkarm.reproduce import search

    times = s2008.TIMES
    made = [_rk_tableau(ARM.y0, 0.125, round(t / 0.125), "RK4")[0] if t else ARM.y0[0] for t in times]
    result = search.search({"made": (0, [round(v, 10) for v in made])}, times, s2008.SEARCH_H, keep=50)[0]
    assert result.explained and result.best[0].residual < 1e-9
    assert any(c.method == "RK4" and c.h == 0.125 and c.residual < 1e-9 for c in result.best)


def test_fit_joint_recovers_known_parameters() -> None:
    """fit_joint (scipy least squares on the matrix exponential) recovers a joint's (A0, A1, B0) from e and e'
    columns made by rkarm's closed form (LinearArm.exact) of an arm with other parameters."""
    from rkarm.reproduce.search import fit_joint

    arm = rkarm.models.LinearArm(0.3, 0.2, 0.05, ARM.A20, ARM.A21, ARM.B20)
    ex = arm.exact(np.asarray(s2008.TIMES))
    fit = fit_joint(s2008.TIMES, [round(v, 10) for v in ex[0]], [round(v, 10) for v in ex[1]])
    assert fit["residual"] < 1e-9
    np.testing.assert_allclose(fit["params"], (0.3, 0.2, 0.05), rtol=1e-6)


def test_2008_and_2012_searches_in_the_reports() -> None:
    """No candidate explains a printed column of either paper; one best residual is recomputed by hand: the
    2008 table 4 (x4) RKAM column against explicit Euler at h = 0.25 on the paper's model."""
    d = tomllib.loads((REPO / "python/rkarm/reproduce/data/senthilkumar2008.toml").read_text())
    printed_x4 = [
        v["value"] for v in d["value"] if v["table"] == 4 and v["method"] == "RK4" and v["kind"] == "solution"
    ]
    y, euler = ARM.y0.copy(), []
    for _ in range(4):
        y = y + 0.25 * (ARM.A @ y + ARM.b)
        euler.append(y[3])
    residual = max(abs(a - b) for a, b in zip(euler, printed_x4[1:], strict=True))
    text = _markdown("2008")
    row = next(line for line in text.splitlines() if line.startswith("| table 4 (x4), RKAM |"))
    assert f"Euler, h = 0.25, rkarm's model: {residual:.2e}" in row and row.endswith("| no |")
    assert text.count("| no |") == 16 and "No candidate explains any column" in text
    text = _markdown("2012")
    assert text.count("| no |") == 2 and "No candidate explains any column" in text
