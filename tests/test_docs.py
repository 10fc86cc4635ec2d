"""The docs build with warnings as errors, and the benchmark figures they quote match the results.

* Sphinx (``docs`` extra) builds docs/ (user guide + API reference from the faces' ``__all__``)
  with ``-W``: a docstring that breaks numpydoc or a broken cross-reference fails here.
* A paragraph after a marker ``<!-- benchmarks: FILE.md [FILE2.md ...] -->`` in README.md or
  docs/**/*.md may only quote numbers that appear in those files of benchmarks/results (to the
  quoted precision), so a re-run of the benchmarks that changes them makes this test fail until
  the text follows.
"""

from __future__ import annotations

import importlib.util
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
MARKER = re.compile(r"<!-- benchmarks: ([^>]+?) -->\n(.*?)(?:\n\n|\Z)", re.S)
# A quoted number: digits with optional thousands commas, decimals, exponent and k suffix.
QUOTED = re.compile(r"(?<![\w.])(\d{1,3}(?:,\d{3})+|\d+)(\.\d+)?(e[-+]?\d+)?(k)?x?(?![\w.])")
RESULT = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _pages() -> list[Path]:
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
    return [p for p in pages if "_build" not in p.parts and "api" not in p.relative_to(ROOT).parts]


def _quoted(paragraph: str) -> list[tuple[str, float, float]]:
    """(text, value, half a unit of its last digit) of each number quoted in the paragraph."""
    text = re.sub(r"`[^`]*`", "", paragraph)  # code spans are names, not figures
    out = []
    for m in QUOTED.finditer(text):
        whole, frac, exp, k = m.group(1).replace(",", ""), m.group(2) or "", m.group(3), m.group(4)
        value = float(whole + frac + (exp or ""))
        if frac:
            unit = 10.0 ** -(len(frac) - 1)
        elif "," in m.group(1):  # 65,700: the trailing zeros are rounding, not figures
            unit = 10.0 ** (len(whole) - len(whole.rstrip("0")))
        else:
            unit = 1.0
        half = 0.5 * unit * (10.0 ** int(exp[1:]) if exp else 1.0) * (1e3 if k else 1.0)
        value *= 1e3 if k else 1.0
        out.append((m.group(0), value, half))
    return out


def _missing(paragraph: str, values: list[float]) -> list[str]:
    """The numbers quoted in the paragraph that no value of the results matches."""
    return [text for text, q, half in _quoted(paragraph)
            if not any(abs(q - v) <= half * (1 + 1e-9) or math.isclose(q, v, rel_tol=5e-3)
                       for v in values)]


def _marked() -> list[tuple[str, list[str], str]]:
    found = []
    for page in _pages():
        for m in MARKER.finditer(page.read_text(encoding="utf-8")):
            found.append((str(page.relative_to(ROOT)), m.group(1).split(), m.group(2)))
    return found


def test_benchmark_paragraphs_are_marked():
    pages = {page for page, _, _ in _marked()}
    assert "docs/guide/workspace.md" in pages
    assert "docs/guide/benchmarks.md" in pages


@pytest.mark.parametrize(("page", "files", "paragraph"), _marked(),
                         ids=[f"{p}:{'+'.join(f)}" for p, f, _ in _marked()])
def test_quoted_benchmark_numbers_match_the_results(page, files, paragraph):
    values = []
    for name in files:
        path = RESULTS / name
        assert path.is_file(), f"{page} quotes {name}, which benchmarks/results does not have"
        values += [float(v) for v in RESULT.findall(path.read_text(encoding="utf-8"))]
    assert _quoted(paragraph), f"{page}: a marked paragraph quotes no number"
    missing = _missing(paragraph, values)
    assert not missing, f"{page}: {missing} not in benchmarks/results/{', '.join(files)}"


def test_the_checker_refuses_a_number_that_is_not_in_the_results():
    quoted = {t: (q, h) for t, q, h in _quoted("65,700 poses/s, 0.74x, 95k, 1.2e-12 N, `x2`")}
    assert set(quoted) == {"65,700", "0.74x", "95k", "1.2e-12"}
    assert quoted["65,700"] == (65700.0, 50.0)
    assert quoted["0.74x"] == pytest.approx((0.74, 0.005))
    assert quoted["95k"] == (95000.0, 500.0)
    assert quoted["1.2e-12"] == pytest.approx((1.2e-12, 0.05e-12))
    results = [65692.86, 0.7412, 1.165e-12, 94624.0]
    assert _missing("65,700 poses/s, 0.74x, 95k, 1.2e-12 N", results) == []
    assert _missing("67k poses/s, 0.75x, 1.3e-12 N", results) == ["67k", "0.75x", "1.3e-12"]


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("sphinx") is None,
                    reason="sphinx is not installed: pip install -e '.[docs]'")
def test_docs_build_with_warnings_as_errors(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(ROOT / "docs", src, ignore=shutil.ignore_patterns("_build", "api"))
    out = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                          str(src), str(tmp_path / "html")],
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-6000:]
    html = tmp_path / "html"
    assert (html / "api" / "generated" / "cdpr.actuator.ActuatorSolver.html").is_file()
    assert (html / "guide" / "tensions.html").is_file()


def test_the_api_reference_covers_every_face():
    import ast

    tree = ast.parse((ROOT / "docs" / "conf.py").read_text(encoding="utf-8"))
    faces = next(ast.literal_eval(node.value) for node in ast.walk(tree)
                 if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "FACES")
    packages = {"cdpr"} | {f"cdpr.{p.parent.name}" for p in (ROOT / "cdpr").glob("*/__init__.py")}
    assert sorted(faces) == sorted(packages)
