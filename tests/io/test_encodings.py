"""Encodings of the text files cdpr reads: a UTF-8 byte-order mark is accepted, anything else
that is not UTF-8 is a typed error naming the file, the byte offset and the expected encoding.

Oracles: the same content without the mark (the loaded object must be equal), and the byte
offset where the test itself put the offending byte.
"""

from __future__ import annotations

import codecs
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdpr.cli.main import main
from cdpr.errors import CdprError, DataFileError, ModelFileError
from cdpr.interop.caspr import read_caspr, write_caspr
from cdpr.interop.wirex import read_wcrfx, write_wcrfx
from cdpr.io.examples import example_text, load_example, load_model
from cdpr.io.model_file import load, loads
from cdpr.robot import Robot
from cdpr.sensors.data import Experiment, load_experiment

BOM = codecs.BOM_UTF8
TEXT = example_text("sensors2018")
ROBOT = load_example("sensors2018")
COGIRO = load_example("cogiro")
FAST = settings(max_examples=40, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


def _offset(err: Exception) -> int:
    m = re.search(r"at byte offset (\d+)", str(err))
    assert m, str(err)
    return int(m.group(1))


def test_a_model_file_with_a_byte_order_mark_loads_as_without(tmp_path):
    f = tmp_path / "bom.toml"
    f.write_bytes(BOM + TEXT.encode())
    assert load(f) == ROBOT
    assert load_model(str(f)) == ROBOT
    assert loads("\ufeff" + TEXT) == ROBOT


@pytest.mark.parametrize("encoding", ["utf-16", "utf-16-be", "latin-1", "cp1252"])
def test_a_model_file_in_another_encoding_is_a_model_file_error(tmp_path, encoding):
    text = TEXT.replace("description = \"", "description = \"café ", 1)
    f = tmp_path / "other.toml"
    data = text.encode(encoding)
    f.write_bytes(data)
    with pytest.raises(ModelFileError) as info:
        load(f)
    msg = str(info.value)
    assert str(f) in msg and "UTF-8" in msg
    if encoding in ("latin-1", "cp1252"):
        assert _offset(info.value) == data.index("é".encode(encoding))


@pytest.mark.parametrize("cmd", [["show"], ["solve", "--lB0", "0.65"], ["tensions", "--lE", "0.2"]])
def test_every_subcommand_reports_a_non_utf8_model_in_one_line(tmp_path, capsys, cmd):
    f = tmp_path / "latin.toml"
    data = TEXT.replace("name = \"", "name = \"\xe9", 1).encode("latin-1")
    f.write_bytes(data)
    assert main([cmd[0], str(f), *cmd[1:]]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "ModelFileError" in err and "Traceback" not in err
    offset = data.index(b"\xe9")
    assert f"byte offset {offset}" in err and "UTF-8" in err


def _experiment(n=5):
    t = 0.025 * np.arange(n)
    return Experiment(t, 0.63 + 1e-3 * np.arange(n), 0.09 + 1e-3 * np.arange(n),
                      0.2 - 1e-3 * np.arange(n))


def test_a_csv_with_a_byte_order_mark_loads_as_without(tmp_path):
    e = _experiment()
    plain = e.save_csv(tmp_path / "plain.csv")
    marked = tmp_path / "marked.csv"
    marked.write_bytes(BOM + plain.read_bytes())
    a, b = load_experiment(plain), load_experiment(marked)
    for k, v in a.columns().items():
        np.testing.assert_array_equal(b.columns()[k], v)


def test_a_csv_in_latin1_is_a_data_file_error_with_the_offset(tmp_path):
    f = tmp_path / "latin.csv"
    data = b"# mesure du 3 f\xe9vrier\ntime [s],lB0 [m],lA [m]\n0,0.63,0.09\n0.025,0.631,0.091\n"
    f.write_bytes(data)
    with pytest.raises(DataFileError) as info:
        load_experiment(f)
    assert info.value.path == str(f) and _offset(info.value) == data.index(b"\xe9")


def test_caspr_and_wirex_files_accept_a_mark_and_refuse_other_bytes(tmp_path):
    bodies, cables = write_caspr(COGIRO)
    b, c = tmp_path / "b.xml", tmp_path / "c.xml"
    b.write_bytes(BOM + bodies.encode())
    c.write_bytes(BOM + cables.encode())
    assert read_caspr(b, c).cables == COGIRO.cables
    assert read_caspr("\ufeff" + bodies, "\ufeff" + cables).cables == COGIRO.cables
    # a file that declares Latin-1 is read as Latin-1
    b.write_bytes(bodies.replace("utf-8", "iso-8859-1").replace('name="', 'name="\xe9', 1)
                  .encode("latin-1"))
    assert read_caspr(b, c).name == "\xe9" + COGIRO.name
    # one that declares UTF-8 (or nothing) and is not: a typed error with the offset
    data = bodies.replace('name="', 'name="\xe9', 1).encode("latin-1")
    b.write_bytes(data)
    with pytest.raises(ModelFileError) as info:
        read_caspr(b, c)
    assert _offset(info.value) == data.index(b"\xe9") and str(b) in str(info.value)
    w = tmp_path / "r.wcrfx"
    text = write_wcrfx(COGIRO)
    w.write_bytes(BOM + text.encode())
    assert read_wcrfx(w).cables == read_wcrfx(text).cables
    data = text.replace('name="', 'name="\xff', 1).encode("latin-1")
    w.write_bytes(data)
    with pytest.raises(ModelFileError) as info:
        read_wcrfx(w)
    assert _offset(info.value) == data.index(b"\xff")


# ---- properties ---------------------------------------------------------------------------

@FAST
@given(cut=st.integers(0, len(TEXT)), byte=st.sampled_from([0x80, 0xC0, 0xE9, 0xF5, 0xFF]))
def test_property_one_bad_byte_anywhere_in_a_model_file_names_its_offset(tmp_path, cut, byte):
    data = TEXT[:cut].encode() + bytes([byte]) + TEXT[cut:].encode()
    f = tmp_path / "m.toml"
    f.write_bytes(data)
    with pytest.raises(ModelFileError) as info:
        load(f)
    # 0xC0..0xF5 may start a sequence the next byte breaks: the error is at that lead byte
    assert _offset(info.value) == len(TEXT[:cut].encode())


@FAST
@given(encoding=st.sampled_from(["utf-8", "utf-8-sig", "utf-16", "utf-32", "latin-1", "cp1252"]),
       accent=st.booleans(), crlf=st.booleans())
def test_property_a_model_file_in_any_encoding_is_itself_or_a_typed_error(tmp_path, encoding,
                                                                         accent, crlf):
    text = TEXT.replace("description = \"", "description = \"é ", 1) if accent else TEXT
    text = text.replace("\n", "\r\n") if crlf else text
    f = tmp_path / "m.toml"
    f.write_bytes(text.encode(encoding))
    try:
        robot = load(f)
    except ModelFileError as err:
        assert "UTF-8" in str(err)
        # only what is not UTF-8 is refused
        assert encoding not in ("utf-8", "utf-8-sig") and (accent or encoding.startswith("utf-"))
        return
    assert robot == loads(text)


@FAST
@given(n=st.integers(1, 30), bom=st.booleans(), crlf=st.booleans(),
       comment=st.sampled_from(["", "# a comment\n", "# a note with é\n"]))
def test_property_a_csv_reads_back_whatever_its_mark_and_line_ends(tmp_path, n, bom, crlf,
                                                                   comment):
    e = _experiment(n)
    body = e.save_csv(tmp_path / "x.csv").read_text(encoding="utf-8")
    head, _, rest = body.partition("\n")
    text = head + "\n" + comment + rest
    text = text.replace("\n", "\r\n") if crlf else text
    f = tmp_path / "y.csv"
    f.write_bytes((BOM if bom else b"") + text.encode())
    back = load_experiment(f)
    for k, v in e.columns().items():
        np.testing.assert_array_equal(back.columns()[k], v)


@FAST
@given(pos=st.integers(0, 10_000), value=st.integers(0, 255))
def test_property_a_mutated_byte_in_a_foreign_file_is_a_robot_or_a_typed_error(tmp_path, pos,
                                                                               value):
    data = bytearray(write_wcrfx(COGIRO).encode())
    data[pos % len(data)] = value
    f = tmp_path / "m.wcrfx"
    f.write_bytes(bytes(data))
    try:
        robot = read_wcrfx(f)
    except CdprError as err:  # typed; a decoding error names where
        if value >= 0x80:
            assert "UTF-8" in str(err) or "well-formed" in str(err)
        return
    assert isinstance(robot, Robot) and robot.m == COGIRO.m
