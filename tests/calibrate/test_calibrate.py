"""Geometric calibration against independent numpy kinematics with known geometry errors.

The measured lengths are written here in plain numpy (``calibration_oracle``:
``|a - O' - R b| + o`` with ``R = Rx Ry Rz``), off CoGiRo's model by cm-sized anchor, attachment
and offset errors; cdpr's fit uses its own CasADi kinematics.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from calibration_oracle import cogiro_case, lengths, pulley_lengths, rotation

import cdpr
from cdpr import ConvergenceError, DataFileError, InvalidInputError
from cdpr.calibrate import GROUPS, CalibrationData, calibrate, parameter_names
from cdpr.identify import FitWarning


def test_exact_recovery_without_noise():
    robot, data, truth = cogiro_case(0)
    res = calibrate(robot, data)
    assert res.identifiable and res.checked_at == "optimum"
    assert res.names == parameter_names(data.cables, GROUPS)
    assert np.abs(res.values - truth).max() < 1e-9
    assert res.rms < 1e-9
    T = truth.reshape(8, 7)
    for i, c in enumerate(res.robot.cables):
        assert np.abs(c.anchor - T[i, :3]).max() < 1e-9
        assert np.abs(c.attachment - T[i, 3:6]).max() < 1e-9
        assert abs(res.offsets[c.name] - T[i, 6]) < 1e-9
    # the calibrated model's own kinematics gives the measured lengths (offsets added)
    kin = cdpr.Pose.from_euler(data.poses[3, :3], data.poses[3, 3:])
    own = [cdpr.robot_kinematics(res.robot, kin).lengths[i] + res.offsets[c.name]
           for i, c in enumerate(res.robot.cables)]
    assert np.abs(np.array(own) - data.lengths[3]).max() < 1e-9


def test_a_subset_is_fitted_and_the_rest_held():
    robot, data, truth = cogiro_case(1)
    T = truth.reshape(8, 7)
    true_att = tuple(dataclasses.replace(c, attachment=T[i, 3:6])
                     for i, c in enumerate(robot.cables))
    start = dataclasses.replace(robot, cables=true_att)  # attachments known, anchors off
    res = calibrate(start, data, "anchors,offsets")
    assert res.names[:4] == ("anchor[cable 1].x", "anchor[cable 1].y", "anchor[cable 1].z",
                             "offset[cable 1]")
    assert np.abs(res.values - T[:, [0, 1, 2, 6]].ravel()).max() < 1e-9
    assert all(np.array_equal(c.attachment, T[i, 3:6]) for i, c in enumerate(res.robot.cables))
    # offsets held at 0 while they are not: the anchors absorb what they can, residuals remain
    res = calibrate(start, data, ["anchors"])
    assert res.rms > 1e-4 and all(v == 0.0 for v in res.offsets.values())


@pytest.mark.parametrize("declared", [True, False])
def test_intervals_cover_the_truth_at_95_percent(declared):
    """Over 40 seeds (2240 parameters) the 95 % intervals hold the true values 95 % of the time.

    Per seed the fraction scatters by about 0.046 (7 correlated parameters per cable), so the
    mean over 40 seeds has an sd of about 0.0073: the bounds are 3.4 sd.
    """
    noise = 2e-4
    covered, sds = [], []
    for seed in range(40):
        robot, data, truth = cogiro_case(seed, noise=noise)
        res = calibrate(robot, data, noise_sd=noise if declared else None)
        lo, hi = np.array([e.ci95 for e in res.estimates]).T
        covered.append(np.mean((lo <= truth) & (truth <= hi)))
        sds.append(res.noise_sd)
    assert 0.925 <= np.mean(covered) <= 0.975
    if not declared:  # the residuals' sd estimates the noise (dof = 240 - 56 per fit)
        assert abs(np.mean(sds) / noise - 1) < 0.02


def test_too_small_declared_noise_warns():
    robot, data, _ = cogiro_case(2, noise=1e-3)
    with pytest.warns(FitWarning, match="too narrow"):
        res = calibrate(robot, data, noise_sd=1e-4)
    assert res.warnings and res.chi2 / res.dof > 50


def test_poses_without_rotation_cannot_separate_anchor_and_attachment():
    robot, data, _ = cogiro_case(3, rotate=False)
    res = calibrate(robot, data, "anchors,attachments")
    assert not res.identifiable and res.checked_at == "start" and not res.estimates
    assert res.robot is None
    bad = set(res.diagnosis.unidentifiable)
    for c in data.cables:  # only a - b enters: each anchor moves with its attachment unseen
        assert {f"anchor[{c}].{x}" for x in "xyz"} <= bad
        assert {f"attachment[{c}].{x}" for x in "xyz"} <= bad
    assert res.diagnosis.rank == 24 and "cannot separate" in res.diagnosis.message()
    with pytest.raises(InvalidInputError, match="identifiable"):
        res["anchor[cable 1].x"]
    # the same poses do determine the anchors with the attachments held
    assert calibrate(robot, data, "anchors,offsets").identifiable


def test_planar_poses_leave_the_out_of_plane_coordinates_undetermined():
    robot = cdpr.load_example("planar4")
    rng = np.random.default_rng(4)
    n = 12
    poses = np.zeros((n, 6))
    poses[:, :2] = rng.uniform(-0.3, 0.3, (n, 2))
    poses[:, 5] = rng.uniform(-0.3, 0.3, n)
    A = np.array([c.anchor for c in robot.cables])
    B = np.array([c.attachment for c in robot.cables])
    data = CalibrationData(poses, lengths(A, B, np.zeros(4), poses),
                           tuple(c.name for c in robot.cables))
    res = calibrate(robot, data, "anchors,attachments")
    assert not res.identifiable
    assert {f"anchor[{c}].z" for c in data.cables} <= set(res.diagnosis.unidentifiable)
    assert calibrate(robot, data, "offsets").identifiable


def test_a_subset_of_cables_is_calibrated():
    robot, data, truth = cogiro_case(5)
    part = CalibrationData(data.poses, data.lengths[:, [1, 4]], (data.cables[1], data.cables[4]))
    res = calibrate(robot, part)
    assert len(res.names) == 14
    assert np.abs(res.values - truth.reshape(8, 7)[[1, 4]].ravel()).max() < 1e-9
    assert np.array_equal(res.robot.cables[0].anchor, robot.cables[0].anchor)


def test_pulleys_are_in_the_model():
    """Lengths over swivel pulleys (the oracle's own pulley geometry) are recovered exactly."""
    robot, data, truth = cogiro_case(6)
    T = truth.reshape(8, 7)
    k, r = np.array([0.0, 0.0, 1.0]), 0.05
    L = pulley_lengths(T[:, :3], k, r, T[:, 3:6], T[:, 6], data.poses)
    assert np.abs(L - data.lengths).max() > 1e-3  # the pulleys change the lengths
    start = dataclasses.replace(robot, cables=tuple(
        dataclasses.replace(c, pulley_radius=r, pulley_axis=k) for c in robot.cables))
    res = calibrate(start, CalibrationData(data.poses, L, data.cables))
    assert np.abs(res.values - truth).max() < 1e-9
    assert all(c.pulley_radius == r for c in res.robot.cables)
    # the point model cannot explain them: its anchors absorb most of the 23 mm, not all
    # (0.12 mm rms left, against 1e-15 m with the pulleys)
    assert calibrate(robot, CalibrationData(data.poses, L, data.cables)).rms > 1e-5


def test_bad_requests_are_typed_errors():
    robot, data, _ = cogiro_case(7, n=8)
    with pytest.raises(InvalidInputError, match="more than 7 poses"):
        calibrate(robot, CalibrationData(data.poses[:7], data.lengths[:7], data.cables))
    assert calibrate(robot, data).identifiable  # 8 poses for 7 parameters per cable
    with pytest.raises(InvalidInputError, match="fit"):
        calibrate(robot, data, "anchors,pulleys")
    with pytest.raises(InvalidInputError, match="fit"):
        calibrate(robot, data, [])
    for bad in (-1.0, 0, np.nan, True, "1e-4"):
        with pytest.raises(InvalidInputError, match="noise_sd"):
            calibrate(robot, data, noise_sd=bad)
    with pytest.raises(InvalidInputError, match="tol"):
        calibrate(robot, data, tol=0.0)
    with pytest.raises(InvalidInputError, match="max_iter"):
        calibrate(robot, data, max_iter=0)
    with pytest.raises(ConvergenceError, match="did not converge in 1 iter"):
        calibrate(robot, data, max_iter=1)
    with pytest.raises(InvalidInputError, match="ordinary"):
        calibrate(robot, CalibrationData(data.poses, data.lengths[:, :1], ("A1",)))
    with pytest.raises(InvalidInputError, match="robot"):
        calibrate("cogiro", data)
    on_anchor = data.poses.copy()
    on_anchor[0, :3] = robot.cables[0].anchor - robot.cables[0].attachment
    on_anchor[0, 3:] = 0.0
    with pytest.raises(ConvergenceError, match="calibration: "):  # a cable of length ~0
        calibrate(robot, CalibrationData(on_anchor, data.lengths, data.cables))


@pytest.mark.parametrize(("poses", "lengths", "match"), [
    (np.full((5, 6), np.nan), np.ones((5, 2)), "finite"),
    (np.zeros((5, 6)), np.array([[1.0, np.nan]] * 5), "row 0 column 'b'"),
    (np.zeros((5, 5)), np.ones((5, 2)), r"\(N, 6\)"),
    (np.zeros((5, 6)), np.ones((4, 2)), "5 rows"),
    (np.zeros((5, 6)), np.ones((5, 3)), r"\(N, 2\)"),
    (np.zeros((0, 6)), np.ones((0, 2)), r"\(N, 6\)"),
    (np.zeros((5, 6)), -np.ones((5, 2)), "> 0"),
    (np.zeros((5, 6)), [["x", "y"]] * 5, "real numbers"),
])
def test_bad_data_are_typed_errors(poses, lengths, match):
    with pytest.raises(DataFileError, match=match):
        CalibrationData(poses, lengths, ("a", "b"))


def test_bad_cable_names_are_typed_errors():
    for cables in [("a", "a"), ("a", ""), (), "ab"]:
        with pytest.raises(DataFileError, match="each once"):
            CalibrationData(np.zeros((5, 6)), np.ones((5, 2)), cables)


def test_the_frame_is_the_one_the_poses_are_measured_in():
    """No gauge freedom: poses measured in a moved frame give the anchors in that frame.

    A rigid motion (Rg, tg) of the poses and the anchors together leaves every length as it
    is; calibrating from the moved poses recovers the moved anchors (and the same attachments
    and offsets), from the unmoved model as start.
    """
    from scipy.spatial.transform import Rotation

    robot, data, truth = cogiro_case(8)
    T = truth.reshape(8, 7)
    Rg = Rotation.from_euler("XYZ", [0.01, -0.02, 0.05]).as_matrix()
    tg = np.array([0.1, -0.05, 0.02])
    moved = np.array([[*(Rg @ p[:3] + tg), *Rotation.from_matrix(Rg @ rotation(*p[3:]))
                       .as_euler("XYZ")] for p in data.poses])  # intrinsic XYZ: Rx Ry Rz
    A = T[:, :3] @ Rg.T + tg
    L = lengths(A, T[:, 3:6], T[:, 6], moved)
    assert np.abs(L - data.lengths).max() < 1e-12
    res = calibrate(robot, CalibrationData(moved, L, data.cables))
    assert np.abs(res.values - np.column_stack([A, T[:, 3:]]).ravel()).max() < 1e-9


def test_a_model_far_off_still_converges_to_the_truth():
    """Anchors 1 m and attachments 0.33 m (sd) off the truth: the same exact answer."""
    robot, data, truth = cogiro_case(0)
    rng = np.random.default_rng(9)
    start = dataclasses.replace(robot, cables=tuple(
        dataclasses.replace(c, anchor=c.anchor + rng.normal(0, 1.0, 3),
                            attachment=c.attachment + rng.normal(0, 0.33, 3))
        for c in robot.cables))
    res = calibrate(start, data)
    assert np.abs(res.values - truth).max() < 1e-9 and res.iterations < 20
