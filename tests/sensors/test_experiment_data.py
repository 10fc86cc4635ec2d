"""The experiment CSV/NPZ format: round trips, counts, and a typed error for every bad file."""

from __future__ import annotations

import numpy as np
import pytest

from cdpr import DataFileError, InvalidInputError
from cdpr.sensors.data import Experiment, load_experiment
from cdpr.sensors.encoder import lx_ep_40, winch_count


def _experiment(n=20, *, lE=True, poses=False):
    t = 0.025 * np.arange(n)
    lB0 = 0.63 + 4.5e-4 * np.arange(n)
    lA = 0.094 - 1e-3 * np.arange(n)
    P = np.tile([0.355, 0.447, 0.622, 0.0, 0.0, 0.0], (n, 1)) if poses else None
    return Experiment(t, lB0, lA, 0.2 + 5e-4 * np.arange(n) if lE else None, P, "synthetic")


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
@pytest.mark.parametrize("lE, poses", [(True, False), (False, True)])
def test_round_trip(tmp_path, suffix, lE, poses):
    e = _experiment(lE=lE, poses=poses)
    path = tmp_path / f"run{suffix}"
    (e.save_csv if suffix == ".csv" else e.save_npz)(path)
    back = load_experiment(path)
    assert back.n_samples == e.n_samples
    for key in ("time", "lB0", "lA", "lE", "poses"):
        a, b = getattr(e, key), getattr(back, key)
        assert (a is None) == (b is None)
        if a is not None:
            np.testing.assert_array_equal(a, b)  # 17 significant digits: exact


def test_counts_are_converted_with_the_header(tmp_path):
    path = tmp_path / "counts.csv"
    path.write_text("# cdpr-experiment 1\n# winch_zero = 0.6 [m]\n"
                    "time [s],winch [count],lA [count]\n0,0,230\n0.1,1000,229\n0.2,2000,227\n")
    e = load_experiment(path)
    np.testing.assert_allclose(e.lB0, 0.6 + winch_count() * np.array([0, 1000, 2000]), rtol=1e-15)
    np.testing.assert_allclose(e.lA, lx_ep_40().count * np.array([230, 229, 227]), rtol=1e-15)
    assert e.lE is None and e.poses is None


GOOD = "time [s],lB0 [m],lA [m]\n0,0.63,0.09\n0.1,0.631,0.089\n0.2,0.632,0.088\n0.3,0.633,0.087\n"


@pytest.mark.parametrize("text, column, row, line", [
    (GOOD.replace("0.1,0.631", "0.1,nan"), "lB0 [m]", 1, 3),
    (GOOD.replace("0.1,0.631,0.089", "0.1,0.631,"), "lA [m]", 1, 3),
    (GOOD.replace("0.2,0.632", "0.05,0.632"), "time [s]", 2, 4),  # not monotone
    (GOOD.replace("0.2,0.632", "0.1,0.632"), "time [s]", 2, 4),  # repeated time
    (GOOD.replace("0.3,0.633", "0.5,0.633"), "time [s]", 3, 5),  # a dropped sample
    (GOOD.replace("0.1,0.631,0.089", "0.1,0.631,abc"), "lA [m]", 1, 3),
    (GOOD.replace("lA [m]", "lA [mm]"), "lA [mm]", None, None),  # wrong unit
    (GOOD.replace("lB0 [m]", "lB0"), "lB0", None, None),  # no unit
    (GOOD.replace(",lA [m]", ",lB0 [m]"), "lB0 [m]", None, 1),  # duplicate column
    (GOOD.replace("time [s],", "t [s],"), "t [s]", None, None),
    ("time [s],lB0 [m]\n0,0.63\n0.1,0.64\n", "lA [m]", None, None),  # no lA
    ("time [s],winch [count],lA [m]\n0,0,0.09\n0.1,10,0.09\n", "winch [count]", None, None),
    ("time [s],winch [count],lA [m]\n# winch_zero = 0.6\n0,0.5,0.09\n0.1,10,0.09\n",
     "winch [count]", 0, 3),  # a count that is not an integer
    (GOOD.replace("0.1,0.631,0.089", "0.1,0.631,0.089,1"), None, 1, 3),  # extra cell
    (GOOD.replace("0.632", "-0.632"), "lB0 [m]", 2, 4),
    ("time [s],lB0 [m],lA [m],x [m]\n0,0.6,0.09,0.3\n", "y [m]", None, None),  # partial pose
])
def test_bad_csv_files_name_row_and_column(tmp_path, text, column, row, line):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(DataFileError) as err:
        load_experiment(path)
    assert isinstance(err.value, InvalidInputError)
    assert err.value.column == column
    assert err.value.row == row
    assert err.value.line == line
    assert str(path) in str(err.value)


def test_gaps_can_be_accepted_explicitly(tmp_path):
    path = tmp_path / "gap.csv"
    path.write_text(GOOD.replace("0.3,0.633", "0.5,0.633"))
    assert load_experiment(path, allow_gaps=True).n_samples == 4


@pytest.mark.parametrize("name", ["missing.csv", "empty.csv", "data.txt"])
def test_missing_empty_or_unknown_files(tmp_path, name):
    path = tmp_path / name
    if name != "missing.csv":
        path.write_text("# cdpr-experiment 1\n")
    with pytest.raises(DataFileError):
        load_experiment(path)


def test_bad_npz_and_arrays(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, **{"time [s]": np.array([0.0, 0.1]), "lB0 [m]": np.array([0.6, 0.6]),
                      "lA [m]": np.array([0.09, np.nan])})
    with pytest.raises(DataFileError) as err:
        load_experiment(path)
    assert (err.value.column, err.value.row) == ("lA [m]", 1)
    with pytest.raises(DataFileError) as err:
        Experiment([0.0, 0.1, 0.2], [0.6, 0.6, 0.6], [0.09, 0.09])
    assert err.value.column == "lA [m]"
    with pytest.raises(DataFileError) as err:
        Experiment([0.0, 0.1], [0.6, 0.6], [0.09, 0.09], poses=np.zeros((2, 5)))
    assert err.value.column == "pose"
