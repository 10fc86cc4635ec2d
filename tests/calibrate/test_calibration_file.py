"""The calibration CSV format: round trip, units, byte-order mark, and every refusal typed."""

from __future__ import annotations

import codecs

import numpy as np
import pytest
from calibration_oracle import cogiro_case

from cdpr import DataFileError
from cdpr.calibrate import load_calibration_data

HEAD = "x [m],y [m],z [m],rx [rad],ry [rad],rz [rad],c1 [m],c2 [m]"
ROW = "0.1,0.2,1.5,0.01,0.02,0.03,2.5,2.6"


def _write(tmp_path, text, data=None):
    p = tmp_path / "calib.csv"
    if data is None:
        p.write_text(text, encoding="utf-8")
    else:
        p.write_bytes(data)
    return p


def test_round_trip_keeps_every_digit(tmp_path):
    _, data, _ = cogiro_case(0, n=9)
    back = load_calibration_data(data.save_csv(tmp_path / "c.csv"))
    assert back.cables == data.cables
    assert np.array_equal(back.poses, data.poses) and np.array_equal(back.lengths, data.lengths)
    assert back.n_poses == 9 and back.name.endswith("c.csv")


def test_units_optional_comments_and_byte_order_mark(tmp_path):
    text = "# measured 2026-12-20\nx,y,z,rx,ry,rz,c1,c2 [m]\n\n" + ROW + "\n"
    d = load_calibration_data(_write(tmp_path, "", codecs.BOM_UTF8 + text.encode()))
    assert d.cables == ("c1", "c2")
    assert np.array_equal(d.poses[0], [0.1, 0.2, 1.5, 0.01, 0.02, 0.03])
    assert np.array_equal(d.lengths[0], [2.5, 2.6])


@pytest.mark.parametrize(("text", "match"), [
    (HEAD.replace("x [m]", "x [mm]") + "\n" + ROW, r"unit \[m\] for the column 'x'"),
    (HEAD.replace("rz [rad]", "rz [deg]") + "\n" + ROW, r"unit \[rad\]"),
    (HEAD.replace("c2 [m]", "c2 [s]") + "\n" + ROW, r"unit \[m\]"),
    (HEAD.replace(",ry [rad]", "") + "\n" + ROW[:-4], r"missing \['ry'\]"),
    (HEAD.replace("c2 [m]", "c1") + "\n" + ROW, "each column once"),
    ("x,y,z,rx,ry,rz\n0,0,0,0,0,0", "at least one cable length column"),
    (HEAD + "\n" + ROW.replace("2.6", ""), r":2 row 0 column 'c2'.*finite"),
    (HEAD + "\n" + ROW + "\n" + ROW.replace("2.5", "nan"), r":3 row 1 column 'c1'"),
    (HEAD + "\n" + ROW.replace("0.2", "abc"), r":2 row 0 column 'y'.*a number"),
    (HEAD + "\n" + ROW + ",3.0", "8 cells as in the header"),
    (HEAD + "\n" + ROW.replace("2.5", "-2.5"), "a length > 0"),
    (HEAD + "\n", "at least one data row"),
    ("", "a header row"),
    (",x,y,z,rx,ry,rz,c1\n" + ROW, "a column name"),
])
def test_malformed_files_are_typed_errors(tmp_path, text, match):
    with pytest.raises(DataFileError, match=match):
        load_calibration_data(_write(tmp_path, text))


def test_other_encodings_and_missing_files_are_typed_errors(tmp_path):
    with pytest.raises(DataFileError, match="UTF-16"):
        load_calibration_data(_write(tmp_path, "", (HEAD + "\n" + ROW).encode("utf-16")))
    with pytest.raises(DataFileError, match="byte offset"):
        load_calibration_data(_write(tmp_path, "", (HEAD + "\n" + ROW + ",\xe9").encode("latin-1")))
    with pytest.raises(DataFileError, match="an existing calibration file"):
        load_calibration_data(tmp_path / "missing.csv")
