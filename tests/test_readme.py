"""Every Python block of README.md and docs/**/*.md runs ALONE in a fresh interpreter.

Each block gets its own subprocess (cwd: a fresh tmp_path), so a block that leans on a name
another block defined fails here, as it would for a reader who copies that one block. The links
of the README are absolute (it is also the package index's page) and those into this repository
name files that exist.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
PAGES = [p for p in PAGES if "_build" not in p.parts]
FENCE = re.compile(r"^```python\n(.*?)^```", re.M | re.S)
REPO = "https://github.com/cdpr-dev/cdpr/"
RAW = "https://raw.githubusercontent.com/cdpr-dev/cdpr/main/"


def _blocks() -> list[tuple[str, int, str]]:
    out = []
    for page in PAGES:
        text = page.read_text(encoding="utf-8")
        for m in FENCE.finditer(text):
            line = text[: m.start()].count("\n") + 2
            out.append((str(page.relative_to(ROOT)), line, m.group(1)))
    return out


BLOCKS = _blocks()


def test_readme_and_guide_have_python_blocks():
    pages = {page for page, _, _ in BLOCKS}
    assert "README.md" in pages
    assert sum(page == "README.md" for page, _, _ in BLOCKS) >= 3
    assert len(pages) >= 5


@pytest.mark.parametrize(("page", "line", "code"), BLOCKS,
                         ids=[f"{p}:{n}" for p, n, _ in BLOCKS])
def test_block_runs_alone_in_a_fresh_interpreter(page, line, code, tmp_path):
    script = tmp_path / "block.py"
    script.write_text(code, encoding="utf-8")
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    env["MPLBACKEND"] = "Agg"
    out = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600, env=env)
    assert out.returncode == 0, f"{page} line {line}, run alone:\n{code}\n{out.stderr[-4000:]}"


def test_readme_links_are_absolute_and_point_at_files_that_exist():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)\s]+)\)", text)
    assert links
    for link in links:
        assert link.startswith(("https://", "#")), f"relative link {link!r} breaks on the package index"
        for base, sep in ((REPO + "blob/main/", ""), (REPO + "tree/main/", ""), (RAW, "")):
            if link.startswith(base):
                rel = link[len(base):].split("#")[0] + sep
                assert (ROOT / rel).exists(), f"README links to {rel}, which does not exist"


def test_readme_keeps_the_ci_command_verbatim():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    ci = [line for line in (ROOT / ".ci" / "run").read_text().splitlines()
          if line.startswith("python3 -m venv")]
    assert len(ci) == 1
    assert ci[0] in readme.splitlines()
    first = "python3 -m venv .venv && . .venv/bin/activate && pip install -e . && cdpr demo"
    assert first in readme.splitlines()


def test_readme_mechanism_sketch_comes_before_the_letters_are_used():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert (ROOT / "docs" / "mechanism.png").is_file()
    sketch = text.index("docs/mechanism.png")
    for letters in ("EE1", "EE2", "B-C", "lE"):
        assert text.index(letters) > text.rindex("\n", 0, sketch), letters


PATH_MENTION = re.compile(r"(?<![\w/.-])((?:tests|notebooks|benchmarks|docs|cdpr)/[\w/.-]*\w)")


def test_every_repository_path_the_pages_mention_exists():
    missing, seen = [], 0
    for page in PAGES:
        for path in PATH_MENTION.findall(page.read_text(encoding="utf-8")):
            seen += 1
            if not (ROOT / path).exists() and not path.startswith("docs/_build"):
                missing.append(f"{page.relative_to(ROOT)}: {path}")
    assert seen > 20
    assert not missing, missing
    old = "cited as in the former README: tests/test_equilibrium.py"
    assert PATH_MENTION.findall(old) == ["tests/test_equilibrium.py"]  # the check would see it
