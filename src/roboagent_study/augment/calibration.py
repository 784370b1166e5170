"""Camera calibration: intrinsics and extrinsics of every camera, as a real setup would have them.

The augmenter never reads the simulator's state: it sees images, depth, joint angles and this
calibration, exactly what a real RoboPen setup records. The calibration of the simulated rig is
*derived once* from the kitchen model's cameras (:func:`calibration_from_model`) and can be saved
to / loaded from JSON like a calibration file.

Conventions (OpenCV): camera x right, y down, z forward; pixel (u, v) = (column, row) with
integer coordinates at pixel centres. A fixed camera's pose is given in the world (the robot
base frame: the Panda's base sits at the world origin); the wrist camera's pose is given in the
frame of the robot link it is mounted on (``panda0_link7``) and is composed with forward
kinematics every frame.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..constants import CAMERAS

WORLD = "world"
#: MuJoCo cameras look along -z with y up; OpenCV cameras look along +z with y down.
_MJ_TO_CV = np.diag([1.0, -1.0, -1.0])


@dataclass(frozen=True)
class CameraCalibration:
    """One camera.

    name: camera name (one of ``constants.CAMERAS``).
    K: (3, 3) intrinsic matrix for images of ``height`` x ``width`` pixels.
    T_parent_cam: (4, 4) pose of the camera (OpenCV axes) in the ``parent`` frame.
    parent: ``"world"`` for a fixed camera, else the robot link it is mounted on.
    height, width: image size the intrinsics are for.
    near: nothing closer than this (metres, along the optical axis) is imaged: a depth camera's
        minimum range; the simulated cameras' near clipping plane.
    """

    name: str
    K: np.ndarray
    T_parent_cam: np.ndarray
    parent: str
    height: int
    width: int
    near: float = 0.0

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=np.float64)
        T = np.asarray(self.T_parent_cam, dtype=np.float64)
        if K.shape != (3, 3) or T.shape != (4, 4):
            raise ValueError(f"camera {self.name!r}: K must be (3, 3) and T (4, 4), got {K.shape}, {T.shape}")
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "T_parent_cam", T)

    @property
    def fixed(self) -> bool:
        return self.parent == WORLD

    def resized(self, height: int, width: int) -> CameraCalibration:
        """The same camera for images of another size (intrinsics scaled)."""
        sx, sy = width / self.width, height / self.height
        K = self.K.copy()
        K[0, 0] *= sx
        K[1, 1] *= sy
        K[0, 2] = (K[0, 2] + 0.5) * sx - 0.5
        K[1, 2] = (K[1, 2] + 0.5) * sy - 0.5
        return CameraCalibration(self.name, K, self.T_parent_cam, self.parent, height, width, self.near)

    def world_pose(self, link_poses: dict[str, np.ndarray] | None = None) -> np.ndarray:
        """(4, 4) or (N, 4, 4) camera pose in the world; ``link_poses`` from forward kinematics."""
        if self.fixed:
            return self.T_parent_cam
        if link_poses is None or self.parent not in link_poses:
            raise ValueError(f"camera {self.name!r} is mounted on {self.parent!r}: its link pose is needed")
        return link_poses[self.parent] @ self.T_parent_cam

    def to_dict(self) -> dict:
        return {"name": self.name, "K": self.K.tolist(), "T_parent_cam": self.T_parent_cam.tolist(),
                "parent": self.parent, "height": self.height, "width": self.width, "near": self.near}

    @classmethod
    def from_dict(cls, d: dict) -> CameraCalibration:
        return cls(d["name"], np.asarray(d["K"]), np.asarray(d["T_parent_cam"]), d["parent"],
                   int(d["height"]), int(d["width"]), float(d.get("near", 0.0)))


def intrinsics(fovy_deg: float, height: int, width: int) -> np.ndarray:
    """Pinhole K of a camera with vertical field of view ``fovy_deg`` and square pixels."""
    f = 0.5 * height / np.tan(np.deg2rad(fovy_deg) / 2)
    return np.array([[f, 0.0, width / 2 - 0.5], [0.0, f, height / 2 - 0.5], [0.0, 0.0, 1.0]])


def _pose(pos, quat_wxyz) -> np.ndarray:
    import mujoco

    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat_wxyz, dtype=np.float64))
    T = np.eye(4)
    T[:3, :3] = R.reshape(3, 3) @ _MJ_TO_CV
    T[:3, 3] = pos
    return T


def calibration_from_model(model, height: int, width: int,
                           cameras: tuple[str, ...] = CAMERAS) -> dict[str, CameraCalibration]:
    """Calibration of the named cameras of a MuJoCo model (the simulated rig's "calibration file").

    A camera on the world body is fixed; a camera on a robot link keeps its pose in that link
    (the wrist camera's mount), composed with forward kinematics at use.
    """
    import mujoco

    near = float(model.vis.map.znear * model.stat.extent)  # OpenGL's near plane, as rendered
    out = {}
    for name in cameras:
        cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
        if cid < 0:
            raise ValueError(f"the model has no camera {name!r}")
        if int(model.cam_mode[cid]) != int(mujoco.mjtCamLight.mjCAMLIGHT_FIXED):
            raise ValueError(f"camera {name!r} is not fixed to its body; it has no static calibration")
        body = int(model.cam_bodyid[cid])
        parent = WORLD if body == 0 else model.body(body).name
        out[name] = CameraCalibration(name, intrinsics(float(model.cam_fovy[cid]), height, width),
                                      _pose(model.cam_pos[cid], model.cam_quat[cid]), parent, height, width,
                                      near)
    return out


def kitchen_calibration(height: int, width: int) -> dict[str, CameraCalibration]:
    """Calibration of the four RoboPen kitchen cameras for ``height`` x ``width`` images."""
    from ..sim.kitchen import kitchen_model

    return calibration_from_model(kitchen_model(), height, width)


def save_calibration(path: str | os.PathLike, calibration: dict[str, CameraCalibration]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({k: c.to_dict() for k, c in calibration.items()}, indent=1))
    return path


def load_calibration(path: str | os.PathLike) -> dict[str, CameraCalibration]:
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no calibration file at {path}")
    raw = json.loads(path.read_text())
    return {k: CameraCalibration.from_dict(v) for k, v in raw.items()}


# --- projection ----------------------------------------------------------------------------
def world_to_camera(points: np.ndarray, T_world_cam: np.ndarray) -> np.ndarray:
    """(..., 3) world points -> (..., 3) camera-frame points."""
    R, t = T_world_cam[:3, :3], T_world_cam[:3, 3]
    return (np.asarray(points) - t) @ R


def project(points_cam: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(..., 3) camera-frame points -> (..., 2) pixel coordinates (u, v); NaN behind the camera."""
    p = np.asarray(points_cam, dtype=np.float64)
    z = p[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = K[0, 0] * p[..., 0] / z + K[0, 2]
        v = K[1, 1] * p[..., 1] / z + K[1, 2]
    uv = np.stack([u, v], axis=-1)
    uv[z <= 1e-6] = np.nan
    return uv


def pixel_rays(K: np.ndarray, height: int, width: int) -> np.ndarray:
    """(H, W, 3) camera-frame ray of every pixel centre, scaled to z = 1."""
    u, v = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    return np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones_like(u)], axis=-1)


def backproject(depth_m: np.ndarray, K: np.ndarray) -> np.ndarray:
    """(H, W) depth along the optical axis (metres, 0 = none) -> (H, W, 3) camera-frame points (NaN: none)."""
    depth = np.asarray(depth_m, dtype=np.float64)
    xyz = pixel_rays(K, *depth.shape) * depth[..., None]
    xyz[depth <= 0] = np.nan
    return xyz
