"""Mutated model files: never an untyped error, never a robot that differs from what the file says.

Oracles: the standard library's own TOML parser (``tomllib``) for the values a loaded robot must
hold, and the unmutated file for mutations inside a comment.
"""

from __future__ import annotations

import sys

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdpr.errors import ModelFileError
from cdpr.io.examples import example_names, example_text, load_example
from cdpr.io.model_file import load

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

PROPS = settings(max_examples=60, deadline=None,
                 suppress_health_check=[HealthCheck.function_scoped_fixture])
NAMES = st.sampled_from(example_names())
CHARS = st.sampled_from([*list("0123456789.-+e[],= \"'#xyz\n\t"), "é", "\x00", "\x7f", "\ufeff"])


def _comment_start(line: str) -> int | None:
    """Index of a line's comment ``#`` outside strings (None if no comment)."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            return i
    return None


def _holds_the_file(robot, data: dict) -> None:
    """Every number of the file's cables and actuators is the robot's (tomllib's reading)."""
    for key, items in (("cables", robot.cables), ("actuators", robot.actuators)):
        for table, item in zip(data.get(key, []), items, strict=True):
            for field, value in table.items():
                got = getattr(item, field)
                if isinstance(value, (int, float)) and not isinstance(value, bool):
                    assert float(got) == float(value), (key, field, got, value)
                elif isinstance(value, list) and field in ("anchor", "attachment", "A", "B", "E"):
                    np.testing.assert_array_equal(got, value)
    assert robot.platform.mass == data["platform"]["mass"]


@PROPS
@given(name=NAMES, line=st.integers(0, 10**4), col=st.integers(0, 200), new=CHARS,
       how=st.sampled_from(["replace", "insert", "delete"]))
def test_property_a_mutated_model_file_is_refused_typed_or_read_as_written(tmp_path, name, line,
                                                                           col, new, how):
    lines = example_text(name).split("\n")
    k = line % len(lines)
    s = lines[k]
    c = col % (len(s) + 1)
    mutated = {"replace": s[:c] + new + s[c + 1:], "insert": s[:c] + new + s[c:],
               "delete": s[:c] + s[c + 1:]}[how]
    lines[k] = mutated
    text = "\n".join(lines)
    f = tmp_path / "m.toml"
    f.write_bytes(text.encode("utf-8", errors="surrogatepass"))
    try:
        robot = load(f)
    except ModelFileError:
        return
    data = tomllib.loads(text.lstrip("\ufeff"))
    _holds_the_file(robot, data)
    hash_at = _comment_start(s)
    if hash_at is not None and c > hash_at and "\n" not in new \
            and new not in ("\x00", "\x7f"):
        assert robot == load_example(name)  # a change inside a comment changes nothing
