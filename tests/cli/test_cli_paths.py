"""Command-line paths that used to surprise: each is one typed line on stderr and exit 2."""

import os
import re

import pytest

from cdpr import load
from cdpr.cli import build_parser, main
from cdpr.cli.common import text
from cdpr.io import example_text, load_example


def one_line_error(capsys, argv, *must):
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2, captured
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    assert re.match(r"cdpr \w+: \w+Error: ", lines[0]), lines[0]
    for word in must:
        assert word in lines[0], (word, lines[0])
    return lines[0]


# ---- export ----------------------------------------------------------------------------------


def test_export_to_a_missing_folder(capsys, tmp_path):
    one_line_error(capsys, ["export", "cogiro", str(tmp_path / "nope" / "c.toml")],
                   "InvalidInputError", "does not exist")


def test_export_to_a_folder_path(capsys, tmp_path):
    one_line_error(capsys, ["export", "cogiro", str(tmp_path)], "InvalidInputError")
    (tmp_path / "d.toml").mkdir()
    one_line_error(capsys, ["export", "cogiro", str(tmp_path / "d.toml")], "folder")


def test_export_refuses_to_overwrite_without_force(capsys, tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("keep me")
    one_line_error(capsys, ["export", "cogiro", str(path)], "--force")
    assert path.read_text() == "keep me"
    assert main(["export", "cogiro", str(path), "--force"]) == 0
    assert load(path) == load_example("cogiro")


def test_export_refuses_a_json_name(capsys, tmp_path):
    one_line_error(capsys, ["export", "cogiro", str(tmp_path / "c.json")], ".toml")
    assert not (tmp_path / "c.json").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_export_to_an_unwritable_folder(capsys, tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        one_line_error(capsys, ["export", "cogiro", str(ro / "c.toml")], "permission")
    finally:
        ro.chmod(0o700)


def test_export_keeps_the_examples_source_comments(tmp_path):
    path = tmp_path / "s.toml"
    assert main(["export", "sensors2018", str(path)]) == 0
    written = path.read_text(encoding="utf-8")
    assert written == example_text("sensors2018")
    assert "# Section 7" in written  # a per-value source comment
    assert load(path) == load_example("sensors2018")


def test_export_accepts_a_model_file_and_round_trips(tmp_path):
    first, second = tmp_path / "a.toml", tmp_path / "b.toml"
    assert main(["export", "eight_cable", str(first)]) == 0
    assert main(["export", str(first), str(second)]) == 0
    assert second.read_text(encoding="utf-8") == first.read_text(encoding="utf-8")
    assert load(second) == load_example("eight_cable")


def test_export_of_an_invalid_file_writes_nothing(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n')
    one_line_error(capsys, ["export", str(bad), str(tmp_path / "out.toml")], "ModelFileError")
    assert not (tmp_path / "out.toml").exists()


# ---- output folders --------------------------------------------------------------------------


@pytest.mark.parametrize("argv", [
    ["sweep", "sensors2018", "--lB0-from", "0.6", "--lB0-to", "0.62", "--samples", "3"],
    ["plan", "sensors2018", "--lE-from", "0.2", "--lE-to", "0.21", "--speed", "0.01"],
    ["demo", "--samples", "3"],
])
def test_out_at_an_existing_file(capsys, tmp_path, argv):
    f = tmp_path / "file"
    f.write_text("x")
    one_line_error(capsys, [*argv, "--out", str(f)], "InvalidInputError", "existing file")


def test_out_under_a_file_cannot_be_created(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    one_line_error(capsys, ["sweep", "sensors2018", "--lB0-from", "0.6", "--lB0-to", "0.62",
                            "--out", str(f / "sub")], "--out")


# ---- model names -----------------------------------------------------------------------------


def test_misspelt_example_suggests_the_closest(capsys):
    line = one_line_error(capsys, ["show", "sensor2018"], "unknown example")
    assert "did you mean 'sensors2018'" in line


def test_missing_model_file_says_file_not_found(capsys, tmp_path):
    line = one_line_error(capsys, ["show", str(tmp_path / "robot.toml")], "file not found")
    assert "unknown example" not in line


# ---- text output -----------------------------------------------------------------------------


def test_redundancy_of_the_fixed_prototype_is_explained(capsys):
    assert main(["show", "sensors2018"]) == 0
    out = capsys.readouterr().out
    assert "redundancy: EE1 fixed (no ordinary cables)" in out
    assert "-5" not in out


def test_text_has_no_minus_zero_and_no_python_none():
    out = text({"a": -0.0, "b": [0.0, -0.0, None], "c": None, "d": 1e-30})
    assert "-0\n" not in out + "\n" and "-0," not in out and "-0]" not in out
    assert "None" not in out
    assert "a: 0" in out and "c: n/a" in out and "d: 1e-30" in out


def test_solve_reports_iterations_not_minus_one(capsys):
    assert main(["solve", "sensors2018", "--lB0", "0.65", "--method", "kinsol"]) == 0
    out = capsys.readouterr().out
    assert "iterations: -1" not in out


def test_help_has_no_rst_markup_and_no_none():
    parser = build_parser()
    helps = [parser.format_help()]
    for action in parser._subparsers._group_actions:
        helps += [sub.format_help() for sub in action.choices.values()]
    for h in helps:
        for markup in ("``", ":func:", ":class:", ":data:", ":mod:", "None"):
            assert markup not in h, (markup, h)


def test_every_subcommand_takes_quiet():
    parser = build_parser()
    for action in parser._subparsers._group_actions:
        for name, sub in action.choices.items():
            assert "--quiet" in sub.format_help(), name


# ---- tensions --weights ----------------------------------------------------------------------


def test_weighted_objective_takes_weights(capsys):
    argv = ["tensions", "eight_cable", "--lE", "0.2", "--objective", "weighted", "--json"]
    one_line_error(capsys, argv[:-1], "--weights")
    assert main([*argv, "--weights", *["1"] * 8]) == 0
    import json

    weighted = json.loads(capsys.readouterr().out)
    assert main([*argv[:4], "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    # unit weights are the min-norm objective
    for a, b in zip(weighted["cables"], plain["cables"], strict=True):
        assert a["tension_N"] == pytest.approx(b["tension_N"], abs=1e-4)
    one_line_error(capsys, [*argv[:-1], "--weights", "1", "2"], "8 positive weights")


# ---- progress --------------------------------------------------------------------------------


class _Tty:
    def __init__(self):
        self.written = []

    def isatty(self):
        return True

    def write(self, s):
        self.written.append(s)

    def flush(self):
        pass


def _bar_output(monkeypatch, quiet, tqdm_installed=True):
    import argparse
    import sys

    from cdpr.cli.common import progress

    fake = _Tty()
    monkeypatch.setattr(sys, "stderr", fake)
    if not tqdm_installed:
        monkeypatch.setitem(sys.modules, "tqdm", None)  # import tqdm -> ImportError
    with progress(argparse.Namespace(quiet=quiet), 2, "job") as bar:
        bar.update()
        bar.set_description("job: next")
        bar.update()
    return "".join(fake.written)


def test_progress_bar_on_a_terminal_and_off_with_quiet(monkeypatch):
    pytest.importorskip("tqdm")
    assert "job" in _bar_output(monkeypatch, quiet=False)
    assert _bar_output(monkeypatch, quiet=True) == ""


def test_progress_degrades_silently_without_tqdm(monkeypatch):
    assert _bar_output(monkeypatch, quiet=False, tqdm_installed=False) == ""


def test_no_progress_output_when_stderr_is_not_a_terminal(capsys, tmp_path):
    assert main(["sweep", "sensors2018", "--lB0-from", "0.6", "--lB0-to", "0.62", "--samples",
                 "5", "--out", str(tmp_path / "s")]) == 0
    assert capsys.readouterr().err == ""


# ---- import and identify: what they read and write -------------------------------------------


def test_import_names_a_missing_file_and_a_cdpr_model(capsys, tmp_path):
    one_line_error(capsys, ["import", str(tmp_path / "missing.xml")], "model", "file not found")
    toml = tmp_path / "m.toml"
    toml.write_text(example_text("cogiro"), encoding="utf-8")
    one_line_error(capsys, ["import", str(toml)], "model", "cdpr model file already")
    bodies = tmp_path / "b.xml"
    bodies.write_text("<bodies_system/>", encoding="utf-8")
    one_line_error(capsys, ["import", str(bodies)], "--cables", "--format wirex")
    one_line_error(capsys, ["import", str(bodies), "--cables", str(tmp_path / "c.xml")],
                   "--cables", "file not found")


def test_import_and_identify_check_out_before_the_work(capsys, tmp_path):
    from cdpr.interop.wirex import write_wcrfx

    src = tmp_path / "r.wcrfx"
    src.write_text(write_wcrfx(load_example("cogiro")), encoding="utf-8")
    missing = str(tmp_path / "no" / "x.toml")
    one_line_error(capsys, ["import", str(src), "--out", missing], "--out", "existing folder")
    one_line_error(capsys, ["identify", "sensors2018_prototype", str(tmp_path / "none.csv"),
                            "--fit", "kA", "--report", str(tmp_path / "no" / "r.json")],
                   "--report", "existing folder")
