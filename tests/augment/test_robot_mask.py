"""Robot masks from forward kinematics + calibration, measured against the simulator's segmentation."""

from __future__ import annotations

import numpy as np
import pytest

from roboagent_study.augment.calibration import (
    CameraCalibration,
    backproject,
    kitchen_calibration,
    load_calibration,
    project,
    save_calibration,
    world_to_camera,
)
from roboagent_study.augment.metrics import framewise_iou
from roboagent_study.augment.robot_mask import EE_FRAME, RobotModel, project_points, raycast_convex, robot_masks
from roboagent_study.constants import CAMERAS
from roboagent_study.data.roboset import depth_to_metres

#: Robot-mask IoU each camera must reach, per frame on average. Measured on this recording
#: (64 x 112): 0.997-0.999 with the depth test, 0.981-0.994 without; a principal point off by a
#: single pixel drops it to 0.61-0.85. 0.98 leaves room for edge pixels a different OpenGL
#: rasteriser may flip, and still fails on any calibration or kinematics error.
MIN_ROBOT_IOU = 0.98


@pytest.fixture(scope="module")
def fk(recorded, backends):
    trial, _ = recorded
    return backends.robot.link_poses(trial.qp_arm, trial.qp_ee)


def test_forward_kinematics_matches_the_recorded_end_effector(recorded, fk):
    trial, _ = recorded
    # pose_ee was logged from the simulator's site: FK of the logged joints must land on it
    err = np.linalg.norm(fk[EE_FRAME][:, :3, 3] - trial.pose_ee[:, :3], axis=1)
    assert err.max() < 1e-3


@pytest.mark.parametrize("use_depth", [True, False])
def test_fk_mask_covers_the_robot(recorded, backends, use_depth):
    trial, truth = recorded
    cal = kitchen_calibration(*trial.image_hw)
    depth = {c: depth_to_metres(trial.depth(c)) for c in CAMERAS} if use_depth else None
    masks, model_depth = robot_masks(backends.robot, cal, trial.qp_arm, trial.qp_ee, depth)
    for cam in CAMERAS:
        ious = framewise_iou(masks[cam], truth.robot(cam))
        assert len(ious) >= trial.num_steps // 2, cam  # the robot is in view most of the time
        assert np.mean(ious) >= MIN_ROBOT_IOU, (cam, np.mean(ious))
        assert model_depth[cam].shape == masks[cam].shape


def test_end_effector_projection_lands_on_the_gripper(recorded, fk):
    """The projected EE site falls inside the gripper's outline (it sits between the fingers),
    or where something nearer hides it: the arm (the top camera looks down past link 6) or a
    fixture (the cabinet, as the hand reaches into the drawer)."""
    from roboagent_study.sim.kitchen import kitchen_model

    trial, truth = recorded
    model = kitchen_model()
    gripper_bodies = ("panda0_link7", "panda0_leftfinger", "panda0_rightfinger")
    gripper = np.array([model.body(int(model.geom_bodyid[g])).name in gripper_bodies for g in range(model.ngeom)])
    cal = kitchen_calibration(*trial.image_hw)
    ee = fk[EE_FRAME][:, :3, 3]
    uv = project_points(cal, ee, fk)
    checked = 0
    for cam in CAMERAS:
        seg, robot = truth.seg[cam], truth.robot(cam)
        depth = depth_to_metres(trial.depth(cam))
        T = cal[cam].world_pose(fk)
        z = np.array([world_to_camera(ee[t], T if cal[cam].fixed else T[t])[2] for t in range(len(ee))])
        for t in range(trial.num_steps):
            g = gripper[np.maximum(seg[t], 0)] & (seg[t] >= 0)
            if g.sum() < 5:
                continue
            u, v = uv[cam][t]
            ys, xs = np.nonzero(g)
            inside = xs.min() - 1 <= u <= xs.max() + 1 and ys.min() - 1 <= v <= ys.max() + 1
            iu, iv = int(round(u)), int(round(v))
            in_image = 0 <= iv < robot.shape[1] and 0 <= iu < robot.shape[2]
            hidden = in_image and (robot[t, iv, iu] or depth[t, iv, iu] < z[t] - 0.01)
            assert inside or hidden, (cam, t, (u, v))
            checked += 1
    assert checked >= 2 * trial.num_steps


def test_calibration_round_trip_and_projection(tmp_path):
    cal = kitchen_calibration(64, 112)
    back = load_calibration(save_calibration(tmp_path / "cal.json", cal))
    assert set(back) == set(CAMERAS)
    for c in CAMERAS:
        np.testing.assert_allclose(back[c].K, cal[c].K)
        np.testing.assert_allclose(back[c].T_parent_cam, cal[c].T_parent_cam)
        assert back[c].parent == cal[c].parent and back[c].near == cal[c].near
    assert cal["wrist"].parent == "panda0_link7" and cal["left"].fixed
    # depth -> points -> pixels is the identity on pixel centres
    depth = np.full((64, 112), 0.7)
    xyz = backproject(depth, cal["top"].K)
    uv = project(xyz, cal["top"].K)
    np.testing.assert_allclose(uv[10, 20], [20, 10], atol=1e-9)
    # resizing the intrinsics keeps a world point on the same relative image position
    big = cal["left"].resized(128, 224)
    p = world_to_camera(np.array([0.5, 0.0, 0.05]), cal["left"].T_parent_cam)
    np.testing.assert_allclose((project(p, big.K) + 0.5) / 2, project(p, cal["left"].K) + 0.5, atol=1e-9)
    with pytest.raises(FileNotFoundError, match="nope.json"):
        load_calibration(tmp_path / "nope.json")


def test_raycast_of_a_cube_is_exact():
    # unit cube centred 2 m in front of the camera: faces x, y, z = +-0.5 about (0, 0, 2)
    planes = []
    for axis in range(3):
        for sign in (1, -1):
            n = np.zeros(3)
            n[axis] = sign
            planes.append([*n, -0.5 - sign * (2.0 if axis == 2 else 0.0)])
    rays = np.array([[0.0, 0.0, 1.0], [0.2, 0.0, 1.0], [1.0, 0.0, 1.0]])
    d = raycast_convex(np.array(planes), rays)
    np.testing.assert_allclose(d[:2], [1.5, 1.5])
    assert np.isinf(d[2])
    # a camera inside the body sees nothing of it (a renderer culls the inside)
    assert np.isinf(raycast_convex(np.array(planes) + [0, 0, 0, 0], rays * 0 + [0, 0, 1.0], near=1.6)[0])


def test_robot_model_reads_the_simulators_panda():
    model = RobotModel()
    assert {"panda0_link0", "panda0_link7", "panda0_leftfinger", "panda0_rightfinger"} <= set(model.links)
    with pytest.raises(ValueError, match="qp_arm"):
        model.joint_vector(np.zeros((3, 6)), np.zeros(3))
    assert isinstance(kitchen_calibration(8, 8)["top"], CameraCalibration)
