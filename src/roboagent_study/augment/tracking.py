"""Keeping masks and appearance consistent through a trajectory.

The paper tracks the inpainted object with TrackAnything. Here tracking uses what the recording
already knows -- the gripper command and forward kinematics -- plus depth:

- **Where the object is** (:func:`object_poses`): the interaction object rests where the gripper
  will close on it until the gripper closes, moves rigidly with the hand while the gripper is
  closed, and rests where it was released afterwards. Its pose is therefore a hand pose from
  the trajectory: before the first grasp, the hand pose at that grasp; while held, the current
  hand pose; after a release, the hand pose at the release. The prompt point and the object's
  texture coordinates both live in this frame, so they follow the object.
- **Mask propagation** (:func:`warp_mask`): the previous frame's mask, lifted to 3-D with its
  depth, moved by the object's rigid motion and re-projected, fills in frames where the
  segmenter loses the object (occluded by the fingers, out of reach of the prompt).
- **Background identity** (:class:`VoxelSelection`): background regions are static in the world.
  Each region proposal is lifted to world voxels; a voxel is assigned "paint" or "keep" the
  first time any camera sees it, and a proposal in a later frame (or another camera) is painted
  when most of its known voxels are "paint". This is mask-overlap matching in world space, so
  the choice stays the same through time and across the four cameras, the moving wrist camera
  included.
"""

from __future__ import annotations

import numpy as np

from .calibration import CameraCalibration, project, world_to_camera


def held_steps(ctrl_ee: np.ndarray, threshold: float = 0.5) -> np.ndarray:
    """(N,) bool: the gripper is commanded closed at step t (RoboSet ctrl_ee: 0 open ... 1 closed)."""
    return np.asarray(ctrl_ee, dtype=np.float64).reshape(len(ctrl_ee), -1)[:, 0] > threshold


def object_poses(hand_poses: np.ndarray, held: np.ndarray) -> np.ndarray:
    """(N, 4, 4) pose of the interaction object's frame in the world at every step.

    hand_poses: (N, 4, 4) end-effector poses (forward kinematics). held: (N,) bool.
    A trajectory that never closes the gripper interacts where it ends (pushing a lever, a
    door): the object frame is the final hand pose throughout.
    """
    n = len(held)
    out = np.empty((n, 4, 4))
    if not held.any():
        out[:] = hand_poses[-1]
        return out
    first = int(np.argmax(held))
    current = hand_poses[first]
    for t in range(n):
        if held[t]:
            current = hand_poses[t]
        elif t < first:
            current = hand_poses[first]
        out[t] = current  # after a release the last held pose stays
    return out


def world_points(xyz_cam: np.ndarray, T_world_cam: np.ndarray) -> np.ndarray:
    """(..., 3) camera-frame points -> world points."""
    return xyz_cam @ T_world_cam[:3, :3].T + T_world_cam[:3, 3]


def warp_mask(mask: np.ndarray, xyz_cam: np.ndarray, T_world_cam_prev: np.ndarray,
              T_world_cam: np.ndarray, motion: np.ndarray, cam: CameraCalibration,
              xyz_cam_now: np.ndarray | None = None, depth_tol: float = 0.02) -> np.ndarray:
    """Move a mask from the previous frame to this one by a known rigid motion.

    mask, xyz_cam: previous frame's mask (H, W) and camera-frame points (H, W, 3).
    motion: (4, 4) world-frame motion of the masked surface between the frames.
    xyz_cam_now: this frame's points; pixels whose observed depth is nearer than the moved
        surface by more than ``depth_tol`` are occluded and dropped.
    """
    H, W = mask.shape
    out = np.zeros((H, W), bool)
    pts = xyz_cam[mask]
    pts = pts[np.isfinite(pts).all(axis=1)]
    if len(pts) == 0:
        return out
    pw = world_points(pts, T_world_cam_prev) @ motion[:3, :3].T + motion[:3, 3]
    pc = world_to_camera(pw, T_world_cam)
    uv = np.round(project(pc, cam.K))
    ok = np.isfinite(uv).all(axis=1)
    u, v, z = uv[ok, 0].astype(int), uv[ok, 1].astype(int), pc[ok, 2]
    inside = (u >= 0) & (u < W) & (v >= 0) & (v < H)
    u, v, z = u[inside], v[inside], z[inside]
    if xyz_cam_now is not None and len(u):
        obs = xyz_cam_now[v, u, 2]
        keep = ~np.isfinite(obs) | (obs > z - depth_tol)
        u, v = u[keep], v[keep]
    out[v, u] = True
    # close the one-pixel gaps forward splatting leaves
    from scipy import ndimage

    return ndimage.binary_closing(out, iterations=1) | out


class VoxelSelection:
    """Which background surfaces to paint, decided once per world voxel (see the module doc).

    voxel: edge of the voxels, metres.
    rng: draws the paint / keep choice of each newly seen region.
    fraction: probability that a new region is painted.
    """

    def __init__(self, rng: np.random.Generator, fraction: float, voxel: float = 0.03):
        self.rng, self.fraction, self.voxel = rng, fraction, voxel
        self._choice: dict[int, bool] = {}

    def _keys(self, pw: np.ndarray) -> np.ndarray:
        ijk = np.floor(pw / self.voxel).astype(np.int64) + (1 << 20)
        return (ijk[:, 0] << 42) | (ijk[:, 1] << 21) | ijk[:, 2]

    #: Points of a region looked at (an even subsample): voxels, not pixels, carry the decision.
    MAX_POINTS = 512

    def decide(self, region_world: np.ndarray) -> bool:
        """Paint this region? region_world: (P, 3) world points of its pixels (NaN rows ignored).

        A region whose voxels are at least half known follows their majority; otherwise it is
        new and drawn with probability ``fraction``. Its unknown voxels then take its choice.
        """
        pw = region_world[np.isfinite(region_world).all(axis=1)]
        if len(pw) == 0:
            return bool(self.rng.random() < self.fraction)
        if len(pw) > self.MAX_POINTS:
            pw = pw[np.linspace(0, len(pw) - 1, self.MAX_POINTS).astype(int)]
        keys = np.unique(self._keys(pw)).tolist()
        known = [self._choice[k] for k in keys if k in self._choice]
        if len(known) >= 0.5 * len(keys):
            paint = bool(np.mean(known) >= 0.5)
        else:
            paint = bool(self.rng.random() < self.fraction)
        for k in keys:
            self._choice.setdefault(k, paint)
        return paint
