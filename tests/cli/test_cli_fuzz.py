"""Hypothesis over command lines a careless user types: every run ends with exit 0 or a typed
one-line error (exit 2), never a traceback."""

from __future__ import annotations

import contextlib
import io

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdpr.cli import main

MODELS = st.sampled_from(["sensors2018", "eight_cable", "cogiro", "planar4", "nope", "", "x.toml",
                          "/nonexistent/dir/m.toml", "sensors2O18"])
NUMBERS = st.one_of(st.sampled_from(["0.65", "0.2", "-1", "0", "nan", "inf", "1e9", "abc", "0.0709"]),
                    st.floats(-2, 2, allow_nan=False).map(lambda x: f"{x:.4g}"))
OPTIONS = {
    "solve": ["--lB0", "--lE", "--lA", "--method", "--pose", "--actuator"],
    "show": ["--pose"],
    "ik": ["--pose"],
    "tensions": ["--lE", "--lB0", "--solver", "--objective", "--weights", "--pose"],
}
WORDS = st.sampled_from(["newton", "ipopt", "paper", "kinsol", "simplex", "osqp", "clarabel",
                         "min-norm", "weighted", "reference", "compliant", "B-C", "--json"])


@st.composite
def command_lines(draw):
    cmd = draw(st.sampled_from(sorted(OPTIONS)))
    argv = [cmd, draw(MODELS)]
    for _ in range(draw(st.integers(0, 4))):
        opt = draw(st.sampled_from(OPTIONS[cmd]))
        n = 6 if opt == "--pose" else draw(st.integers(0, 2))
        argv += [opt, *[draw(st.one_of(NUMBERS, WORDS)) for _ in range(n)]]
    if draw(st.booleans()):
        argv.append("--json")
    return argv


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(argv=command_lines())
def test_careless_command_lines_never_raise(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as stop:  # argparse's own usage errors: exit 2 with a usage line
            code = stop.code
    assert code in (0, 2), (argv, code, err.getvalue()[-500:])
    assert "Traceback" not in err.getvalue() and "Traceback" not in out.getvalue(), argv
    if code == 2 and "--json" not in argv:
        lines = [ln for ln in err.getvalue().splitlines() if ln.strip()]
        assert lines, argv
        assert lines[-1].startswith("cdpr") or ": error:" in lines[-1], (argv, lines)


@pytest.mark.parametrize("argv", [["solve", "sensors2018", "--lB0", "nan"],
                                  ["solve", "sensors2018", "--lB0", "0.65", "--method", "simplex"],
                                  ["tensions", "cogiro", "--solver", "nosuchsolver"]])
def test_typed_one_line_errors(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"cdpr {argv[0]}: ")
