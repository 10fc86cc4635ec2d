"""``cdpr demo``: progress by default, the expected time first, the paper's tables in its files."""

import json

import pytest

from cdpr.cli.main import build_parser, main
from cdpr.paper.experiment import STAGES


def test_demo_prints_the_expected_time_then_one_line_per_stage(capsys, tmp_path):
    out = tmp_path / "demo"
    assert main(["demo", "--samples", "12", "--out", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert "expected about" in lines[0] and "12 samples" in lines[0]
    # progress on stderr without a terminal and without tqdm: one line per stage, in order
    assert [line.split("] ", 1)[1].rsplit(" done", 1)[0] for line in lines[1:]] == list(STAGES)
    assert lines[-1].strip().startswith(f"[{len(STAGES)}/{len(STAGES)}]")
    info = json.loads(captured.out)
    assert {r["method"] for r in info["summary_table"]} == {"paper", "fixed-point", "newton",
                                                            "newton-predict"}
    assert {r["method"] for r in info["dynamic_table"]} == {r["method"]
                                                            for r in info["summary_table"]}
    for f in info["files"].values():
        assert (tmp_path / "demo").joinpath(f.rsplit("/", 1)[1]).stat().st_size > 0
    summary = (out / "summary.md").read_text()
    for title in ("Table 4: signed error", "Table 5: absolute error", "Table 6: relative error"):
        assert summary.count(title) == 2  # one per reference


def test_demo_quiet_prints_no_progress(capsys, tmp_path):
    assert main(["demo", "--samples", "3", "--out", str(tmp_path / "d"), "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_demo_help_names_the_model_it_runs(capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["demo", "--help"])
    text = capsys.readouterr().out
    assert "sensors2018" in text and "prototype" not in text


def test_demo_text_output_is_a_short_table(tmp_path, capsys):
    assert main(["demo", "--samples", "4", "--out", str(tmp_path / "d"), "--quiet"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("mean |error|") and len(out) < 20
    rows = {line.split()[0] for line in out[2:] if line.startswith("  ") and " / " in line}
    assert rows == {"paper", "fixed-point", "newton", "newton-predict"}
    assert any(line.strip().startswith("summary:") for line in out)
