"""The synthetic example experiment shipped in cdpr/identify/data and the README's identify line.

Oracle: the truth the files were generated from (docs/scripts/make_example_experiment.py, fixed
seeds), which is not the example model the fit starts from; the fit must cover it.
"""

from __future__ import annotations

import importlib.util
import json
import re
import sys
from pathlib import Path

import pytest

import cdpr.identify
from cdpr.cli import main

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(cdpr.identify.__file__).parent / "data"
FILES = [DATA / "synthetic_prototype_up.csv", DATA / "synthetic_prototype_down.csv"]


def _script():
    spec = importlib.util.spec_from_file_location(
        "make_example_experiment", ROOT / "docs" / "scripts" / "make_example_experiment.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_files_are_labelled_synthetic_and_shipped():
    for f in FILES:
        head = f.read_text(encoding="utf-8").splitlines()[:4]
        assert "synthetic" in f.name
        assert any("SYNTHETIC DATA, not a measurement" in line for line in head)
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    assert "data/*.csv" in data["cdpr.identify"]


def test_the_script_regenerates_the_shipped_files(tmp_path):
    _script().main(tmp_path)
    for f in FILES:
        assert (tmp_path / f.name).read_text(encoding="utf-8") == f.read_text(encoding="utf-8")


def test_readme_identify_line_runs_and_covers_the_truth(capsys, tmp_path, monkeypatch):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    line = next(x for x in readme.splitlines() if x.startswith("cdpr identify "))
    argv = line.split()[1:]
    monkeypatch.chdir(ROOT)  # the README's paths are relative to the repository's root
    argv = [str(tmp_path / Path(a).name) if a.endswith((".toml", ".json")) else a for a in argv]
    assert main([*argv, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    script = _script()
    truth = {**script.TRUTH, "lA_offset": script.LA_OFFSET}
    fitted = {e["name"]: e for e in report["estimates"]}
    assert set(fitted) == set(truth) == set(re.search(r"--fit (\S+)", line).group(1).split(","))
    for name, value in truth.items():
        lo, hi = fitted[name]["ci95"]
        assert lo <= value <= hi, (name, value, lo, hi)
    assert report["warnings"] == []
    assert (tmp_path / "fitted.toml").is_file() and (tmp_path / "report.json").is_file()


@pytest.mark.parametrize("flag", ["--help"])
def test_identify_help_names_the_readme_arguments(capsys, flag):
    with pytest.raises(SystemExit):
        main(["identify", flag])
    out = capsys.readouterr().out
    for option in ("--fit", "--lA-noise", "--lE-noise", "--out", "--report"):
        assert option in out
