"""The robot's mask from its joint angles: forward kinematics + link geometry + camera calibration.

Paper (appendix, "Augmenting interaction object"): "Given the joint angle of the robot in a frame
of a trajectory, we use forward kinematics to recover the robot mask as well as the end-effector
position of the robot." Here:

1. :class:`RobotModel` builds a pytorch-kinematics chain from the Panda MJCF the simulator uses
   (``sim.robot.panda_spec``) and reads every visible link geom of that MJCF as a convex
   polyhedron in its link frame (the Panda's collision meshes are convex; capsules and boxes
   are too).
2. Per frame, FK gives every link's pose; each polyhedron is moved into the camera frame and
   ray-cast at the pixel centres (exact for convex bodies: a ray enters where it has crossed
   every front-facing plane). That gives the robot's silhouette *and* its depth.
3. With a depth camera, robot pixels whose observed depth disagrees with the model's depth by
   more than ``depth_tolerance`` are dropped: there something stands in front of the robot
   (the drawer, the oven walls), or the model's edge is off by a pixel.

Everything here takes recorded joint angles and the calibration; nothing reads simulator state.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from functools import cached_property

import cv2
import numpy as np

from .calibration import CameraCalibration, pixel_rays, project, world_to_camera

#: The end-effector frame of the chain (the MJCF site ``end_effector``).
EE_FRAME = "end_effector"
#: Geom groups MuJoCo renders by default; geoms in other groups are invisible.
VISIBLE_GROUPS = (0, 1, 2)


@dataclass(frozen=True)
class ConvexPart:
    """One convex piece of a robot link.

    link: the chain frame (body) it is attached to.
    points: (V, 3) vertices in the link frame.
    planes: (F, 4) bounding half-spaces ``n . x + b <= 0`` in the link frame, unit ``n``.
    """

    link: str
    points: np.ndarray
    planes: np.ndarray


def _hull(points: np.ndarray, max_planes: int = 96) -> np.ndarray:
    """(F, 4) half-spaces of the convex hull of ``points``.

    A hull with more than ``max_planes`` faces keeps the planes of its largest faces that point
    in distinct directions (greedily, largest first) and moves each out to its support
    distance: a circumscribed polytope that follows every large flat side exactly and exceeds
    the body only at its finely tessellated rounded parts. The ray cast costs in proportion to
    the number of planes.
    """
    from scipy.spatial import ConvexHull

    hull = ConvexHull(points)
    eq = hull.equations
    tri = points[hull.simplices]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    # coplanar triangles give the same plane: keep one, with their summed area
    _, inv = np.unique(np.round(eq, 6), axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    first = np.array([np.flatnonzero(inv == k)[0] for k in range(inv.max() + 1)])
    eq, area = eq[first], np.bincount(inv, weights=area)
    if len(eq) <= max_planes:
        return eq
    chosen: list[int] = []
    for cos_sep in (0.995, 0.98, 0.95, 0.9, 0.8):
        chosen = []
        for i in np.argsort(-area):
            if all(eq[i, :3] @ eq[j, :3] < cos_sep for j in chosen):
                chosen.append(i)
        if len(chosen) <= max_planes:
            break
    chosen = chosen[:max_planes]
    n = eq[chosen, :3]
    return np.concatenate([n, -(points @ n.T).max(axis=0)[:, None]], axis=1)


def _capsule_points(radius: float, half_length: float, n: int = 8) -> np.ndarray:
    th = np.linspace(0, np.pi / 2, n // 2 + 1)
    ph = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = []
    for sign in (1.0, -1.0):
        for t in th:
            for p in ph:
                pts.append((radius * np.cos(t) * np.cos(p), radius * np.cos(t) * np.sin(p),
                            sign * (half_length + radius * np.sin(t))))
    return np.unique(np.round(np.array(pts), 9), axis=0)


def _geom_points(model, g: int) -> np.ndarray | None:
    """Vertices of geom ``g`` in its own frame (None for a type without a convex description)."""
    import mujoco

    gt = mujoco.mjtGeom
    t, size = int(model.geom_type[g]), model.geom_size[g]
    if t == gt.mjGEOM_MESH:
        mid = int(model.geom_dataid[g])
        a, n = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
        return np.asarray(model.mesh_vert[a:a + n], dtype=np.float64)
    if t == gt.mjGEOM_BOX:
        return np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * size[:3]
    if t == gt.mjGEOM_CAPSULE:
        return _capsule_points(float(size[0]), float(size[1]))
    if t == gt.mjGEOM_SPHERE:
        return _capsule_points(float(size[0]), 0.0)
    if t == gt.mjGEOM_CYLINDER:
        ang = np.linspace(0, 2 * np.pi, 16, endpoint=False)
        ring = np.stack([size[0] * np.cos(ang), size[0] * np.sin(ang), np.zeros_like(ang)], 1)
        return np.concatenate([ring + [0, 0, size[1]], ring - [0, 0, size[1]]])
    return None


def _build_chain(xml: str):
    """pytorch-kinematics chain of an MJCF string.

    pytorch-kinematics 0.10 looks joint types up in a table keyed by mujoco enum members, and
    mujoco 4 returns plain ``np.int32`` types, which do not match: the table is keyed by int
    for the duration of the build (and restored after).
    """
    import pytorch_kinematics as pk

    mjcf = sys.modules[pk.build_chain_from_mjcf.__module__]
    saved = mjcf.JOINT_TYPE_MAP
    mjcf.JOINT_TYPE_MAP = {int(k): v for k, v in saved.items()}
    try:
        return pk.build_chain_from_mjcf(xml)
    finally:
        mjcf.JOINT_TYPE_MAP = saved


class RobotModel:
    """The Panda as the augmenter knows it: a kinematic chain and convex link geometry.

    ``xml``: a standalone MJCF of the robot; default the simulator's own
    (``sim.robot.panda_spec().to_xml()``), i.e. "the same robot model" a real setup would get
    from the manufacturer's description.
    ``merge_bodies``: bodies whose geoms are replaced by their joint convex hull. The Panda's
    fingers carry 12 capsule pads and a box on the finger mesh; their hull covers the same pixels
    (measured: robot-mask IoU unchanged to 1e-3) at a third of the cost.
    """

    def __init__(self, xml: str | None = None, finger_open: float | None = None,
                 merge_bodies: tuple[str, ...] = ("panda0_leftfinger", "panda0_rightfinger")):
        import mujoco

        from ..sim.robot import ARM_JOINTS, FINGER_JOINTS, FINGER_OPEN, panda_spec

        self.xml = xml if xml is not None else panda_spec().to_xml()
        self.finger_open = FINGER_OPEN if finger_open is None else float(finger_open)
        self.arm_joints, self.finger_joints = ARM_JOINTS, FINGER_JOINTS
        model = mujoco.MjModel.from_xml_string(self.xml)
        parts = []
        merged: dict[str, list[np.ndarray]] = {}
        for g in range(model.ngeom):
            if int(model.geom_group[g]) not in VISIBLE_GROUPS or model.geom_rgba[g, 3] == 0:
                continue
            body = model.body(int(model.geom_bodyid[g])).name
            pts = _geom_points(model, g)
            if pts is None or int(model.geom_bodyid[g]) == 0:
                continue
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, model.geom_quat[g])
            pts = pts @ R.reshape(3, 3).T + model.geom_pos[g]
            if body in merge_bodies:
                merged.setdefault(body, []).append(pts)
            else:
                parts.append(ConvexPart(body, pts, _hull(pts)))
        for body, pts in merged.items():
            pts = np.concatenate(pts)
            parts.append(ConvexPart(body, pts, _hull(pts)))
        if not parts:
            raise ValueError("the robot MJCF has no visible geoms")
        self.parts: tuple[ConvexPart, ...] = tuple(parts)

    @cached_property
    def chain(self):
        import torch

        return _build_chain(self.xml).to(dtype=torch.float64)

    @property
    def links(self) -> tuple[str, ...]:
        return tuple(sorted({p.link for p in self.parts}))

    def joint_vector(self, qp_arm: np.ndarray, qp_ee: np.ndarray) -> np.ndarray:
        """(N, J) chain joint values from (N, 7) arm angles and (N,) gripper opening (1 = open).

        The gripper opening is split evenly between the two fingers (the Panda's fingers are
        coupled).
        """
        qp_arm = np.atleast_2d(np.asarray(qp_arm, dtype=np.float64))
        qp_ee = np.asarray(qp_ee, dtype=np.float64).reshape(-1)
        if qp_arm.shape[1] != len(self.arm_joints) or qp_ee.shape[0] != qp_arm.shape[0]:
            raise ValueError(f"qp_arm must be (N, {len(self.arm_joints)}) and qp_ee (N,), "
                             f"got {qp_arm.shape} and {qp_ee.shape}")
        values = {j: qp_arm[:, i] for i, j in enumerate(self.arm_joints)}
        for j in self.finger_joints:
            values[j] = np.clip(qp_ee, 0.0, 1.0) * self.finger_open
        names = self.chain.get_joint_parameter_names()
        return np.stack([values.get(n, np.zeros(len(qp_arm))) for n in names], axis=1)

    def link_poses(self, qp_arm: np.ndarray, qp_ee: np.ndarray) -> dict[str, np.ndarray]:
        """Forward kinematics: frame name -> (N, 4, 4) pose in the robot base (= world) frame."""
        import torch

        th = torch.as_tensor(self.joint_vector(qp_arm, qp_ee), dtype=torch.float64)
        with torch.no_grad():
            fk = self.chain.forward_kinematics(th)
        return {k: v.get_matrix().numpy() for k, v in fk.items()}

    def ee_point(self, link_poses: dict[str, np.ndarray], offset: float = 0.0) -> np.ndarray:
        """(N, 3) world point ``offset`` metres beyond the end-effector site along its approach axis."""
        T = link_poses[EE_FRAME]
        return T[:, :3, 3] + offset * T[:, :3, 2]


def raycast_convex(planes: np.ndarray, rays: np.ndarray, near: float = 0.0) -> np.ndarray:
    """Depth (z along each ray of z = 1) where rays from the origin enter a convex body; inf = miss.

    planes: (F, 4) half-spaces ``n . x + b <= 0`` in the ray frame; rays: (P, 3). A ray that
    enters before ``near`` sees the body's inside, which a renderer culls: a miss.
    """
    n, b = planes[:, :3], planes[:, 3]
    nd = rays @ n.T
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -b / nd
    enter = np.where(nd < 0, t, -np.inf).max(axis=1)
    leave = np.where(nd > 0, t, np.inf).min(axis=1)
    outside = ((nd == 0) & (b > 0)).any(axis=1)
    hit = (enter <= leave) & (enter >= max(near, 1e-9)) & ~outside
    return np.where(hit, enter, np.inf)


def _clip_near(pts: np.ndarray, near: float) -> np.ndarray:
    """Vertices of (convex hull of ``pts``) cut by the plane z = near, the part with z >= near."""
    front, back = pts[pts[:, 2] >= near], pts[pts[:, 2] < near]
    if len(back) == 0 or len(front) == 0:
        return front
    a, b = front[:, None, :], back[None, :, :]
    s = (near - a[..., 2]) / (b[..., 2] - a[..., 2])
    cut = (a + s[..., None] * (b - a)).reshape(-1, 3)
    return np.concatenate([front, cut])


def render_robot(model: RobotModel, link_poses_t: dict[str, np.ndarray], cam: CameraCalibration,
                 T_world_cam: np.ndarray, rays: np.ndarray | None = None) -> np.ndarray:
    """Model depth (H, W) float32 of the robot seen by ``cam`` at one instant; inf where not robot.

    ``link_poses_t``: frame -> (4, 4) pose at that instant.
    """
    H, W = cam.height, cam.width
    near = max(cam.near, 1e-3)
    rays = (pixel_rays(cam.K, H, W) if rays is None else rays).astype(np.float32, copy=False)
    depth = np.full((H, W), np.inf, np.float32)
    T_cam_world = np.linalg.inv(T_world_cam)
    for part in model.parts:
        T = T_cam_world @ link_poses_t[part.link]          # link -> camera
        R, p = T[:3, :3], T[:3, 3]
        n = part.planes[:, :3] @ R.T
        planes = np.concatenate([n, (part.planes[:, 3] - n @ p)[:, None]], axis=1)
        pts = _clip_near(part.points @ R.T + p, near)
        if len(pts) < 3:
            continue
        uv = project(pts, cam.K)
        lo = np.floor(uv.min(0)).astype(int) - 1
        hi = np.ceil(uv.max(0)).astype(int) + 2
        x0, y0 = max(lo[0], 0), max(lo[1], 0)
        x1, y1 = min(hi[0], W), min(hi[1], H)
        if x0 >= x1 or y0 >= y1:
            continue
        # candidate pixels: the projected hull, grown by a pixel (integer maths in 1/16 pixel)
        local = np.clip((uv - [x0, y0]) * 16, -2**20, 2**20)
        poly = cv2.convexHull(np.round(local).astype(np.int32))
        cand = np.zeros((y1 - y0, x1 - x0), np.uint8)
        cv2.fillConvexPoly(cand, poly, 1, lineType=cv2.LINE_8, shift=4)
        ys, xs = np.nonzero(cv2.dilate(cand, np.ones((3, 3), np.uint8)))
        if len(ys) == 0:
            continue
        ys, xs = ys + y0, xs + x0
        d = raycast_convex(planes.astype(np.float32), rays[ys, xs], near)
        np.minimum.at(depth, (ys, xs), d)
    return depth.astype(np.float32)


def robot_masks(model: RobotModel, calibration: dict[str, CameraCalibration], qp_arm: np.ndarray,
                qp_ee: np.ndarray, depth_m: dict[str, np.ndarray | None] | None = None,
                depth_tolerance: float = 0.015, link_poses: dict[str, np.ndarray] | None = None,
                ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Robot masks of a trajectory in every calibrated camera.

    qp_arm: (N, 7); qp_ee: (N,) gripper opening. depth_m: camera -> (N, H, W) observed depth in
    metres (0 = no reading), or None to skip the occlusion test.

    Returns ``(masks, model_depth)``: camera -> (N, H, W) bool visible robot pixels, and
    camera -> (N, H, W) float32 model depth of the robot (inf elsewhere, occluded parts included).
    """
    poses = link_poses if link_poses is not None else model.link_poses(qp_arm, qp_ee)
    n = len(np.atleast_2d(qp_arm))
    masks, depths = {}, {}
    for name, cam in calibration.items():
        rays = pixel_rays(cam.K, cam.height, cam.width).astype(np.float32)
        T_wc = cam.world_pose(poses)
        md = np.empty((n, cam.height, cam.width), np.float32)
        for t in range(n):
            md[t] = render_robot(model, {k: v[t] for k, v in poses.items()}, cam,
                                 T_wc if cam.fixed else T_wc[t], rays)
        m = np.isfinite(md)
        obs = None if depth_m is None else depth_m.get(name)
        if obs is not None:
            obs = np.asarray(obs, dtype=np.float32)
            m &= (obs <= 0) | (np.abs(obs - md) <= depth_tolerance)
        masks[name], depths[name] = m, md
    return masks, depths


def project_points(calibration: dict[str, CameraCalibration], points_world: np.ndarray,
                   link_poses: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """(N, 3) world points (one per frame) -> camera -> (N, 2) pixels (u, v); NaN behind the camera."""
    out = {}
    for name, cam in calibration.items():
        T = cam.world_pose(link_poses)
        if cam.fixed:
            pc = world_to_camera(points_world, T)
        else:
            pc = np.stack([world_to_camera(p, Tt) for p, Tt in zip(points_world, T)])
        out[name] = project(pc, cam.K)
    return out
