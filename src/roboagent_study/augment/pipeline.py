"""Augmenting one trajectory: analyse it once, then paint N copies.

Per trajectory (:func:`analyse_trial`, shared by all copies)::

    joint angles --FK--> link poses --calibration--> robot mask + depth, per camera and frame
    gripper command --> held steps --> object frame (tracking.object_poses) --> 3-D prompt point
    image + depth + robot mask + prompt --segmenter--> interaction-object mask (tracked)
      (a fixture skill's part -- drawer, oven door, lever: depth through time + FK hand
       --segment.moving_part_masks--> the part that moved)
    image + depth - robot - object --segmenter--> background region proposals

Per copy ``k`` (:func:`augment_copy`)::

    mode = modes[(k + per-trajectory offset) % len(modes)]; prompt(s) drawn per trajectory; seeds from (seed, id, k)
    object mode:     paint the object mask, texture in the object's frame
    background mode: choose background regions (tracking.VoxelSelection), texture in the world
    robot pixels (FK mask, dilated) are never painted; actions and proprioception are the
    source's own arrays, untouched.

Only recorded data are read: images, depth, joint angles, gripper command and the calibration.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import cv2
import numpy as np

from ..data.roboset import (
    ATTR_AUGMENT_COPY,
    ATTR_AUGMENTED,
    ATTR_PROMPT,
    ATTR_SKILL,
    ATTR_SOURCE_TRAJECTORY,
    ATTR_TRAJECTORY_ID,
    TrialData,
    depth_to_metres,
)
from .calibration import CameraCalibration, backproject, kitchen_calibration, load_calibration, project, \
    world_to_camera
from .config import AugmentConfig
from .inpaint import DiffusionInpainter, Inpainter, ProceduralInpainter, luminance, prompt_seed
from .robot_mask import EE_FRAME, RobotModel, robot_masks
from .segment import ObjectPrompt, RegionGrowingSegmenter, SamSegmenter, SegmentationInput, Segmenter, \
    moving_part_masks
from .tracking import VoxelSelection, held_steps, object_poses, warp_mask, world_points

ATTR_MODE = "augment_mode"
ATTR_COPY = ATTR_AUGMENT_COPY  # (defined with the other RoboSet attributes)
ATTR_SEED = "augment_seed"
ATTR_SEGMENTER = "augment_segmenter"
ATTR_INPAINTER = "augment_inpainter"
#: A proposal sharing more than this fraction of its pixels with the robot or the object is
#: not a background region (paper: regions "that do not overlap with the robot mask, and the
#: mask of the object being interacted with").
MAX_PROPOSAL_OVERLAP = 0.05
#: A fresh object mask this many times larger than the tracked one has leaked into a surface.
MAX_OBJECT_GROWTH = 4.0
#: A fresh mask and the tracked one agree when they share this fraction of the smaller one.
TRACK_AGREEMENT = 0.3


@dataclass
class Backends:
    """The models one worker builds once and reuses for every trajectory."""

    robot: RobotModel
    segmenter: Segmenter
    inpainter: Inpainter


def make_segmenter(cfg: AugmentConfig) -> Segmenter:
    if cfg.segmenter == "sam":
        return SamSegmenter(cfg.sam_checkpoint, cfg.sam_model_type, cfg.device, cfg.min_region)
    return RegionGrowingSegmenter(color_tol=cfg.color_tol, object_radius=cfg.object_radius,
                                  min_region=cfg.min_region)


def make_inpainter(cfg: AugmentConfig) -> Inpainter:
    if cfg.inpainter == "diffusion":
        return DiffusionInpainter(cfg.diffusion_model, cfg.device)
    return ProceduralInpainter(shading=cfg.shading)


def make_backends(cfg: AugmentConfig) -> Backends:
    return Backends(RobotModel(), make_segmenter(cfg), make_inpainter(cfg))


def trial_calibration(cfg: AugmentConfig, height: int, width: int) -> dict[str, CameraCalibration]:
    """The calibration of ``cfg.cameras`` for images of ``height`` x ``width``."""
    cal = load_calibration(cfg.calibration) if cfg.calibration else kitchen_calibration(height, width)
    missing = [c for c in cfg.cameras if c not in cal]
    if missing:
        raise ValueError(f"the calibration has no camera {missing}; it has {sorted(cal)}")
    return {c: cal[c] if (cal[c].height, cal[c].width) == (height, width) else cal[c].resized(height, width)
            for c in cfg.cameras}


# --- pass 1: the trajectory's masks ---------------------------------------------------------------
@dataclass
class CameraTrack:
    """Masks of one camera through a trajectory of N frames of H x W.

    T_world_cam: (N, 4, 4) camera poses. robot, obj: (N, H, W) bool. regions: (N, H, W) int16
    background region labels (-1: none). prompt_px: (N, 2) projected prompt point.
    obj_luma: the object's median lightness over the trajectory (NaN if never seen).
    """

    cam: CameraCalibration
    T_world_cam: np.ndarray
    robot: np.ndarray
    obj: np.ndarray
    regions: np.ndarray
    prompt_px: np.ndarray
    obj_luma: float


@dataclass
class TrajectoryAnalysis:
    """Everything the copies of one trajectory share.

    cameras: camera -> :class:`CameraTrack`. held: (N,) gripper closed. T_obj: (N, 4, 4)
    object frame. prompt_world: (N, 3) prompt point in the world.
    """

    cameras: dict[str, CameraTrack]
    held: np.ndarray
    T_obj: np.ndarray
    prompt_world: np.ndarray


def _depth(trial: TrialData, cam: str) -> np.ndarray | None:
    d = trial.depth(cam)
    return None if d is None else depth_to_metres(d)


def _dilate(mask: np.ndarray, px: int) -> np.ndarray:
    if px <= 0:
        return mask
    k = np.ones((2 * px + 1, 2 * px + 1), np.uint8)
    return cv2.dilate(mask.astype(np.uint8), k).astype(bool)


def _colour_match(rgb: np.ndarray, where: np.ndarray, ref_rgb: np.ndarray, ref_mask: np.ndarray,
                  tol: float, prototypes: int = 8) -> np.ndarray:
    """(H, W) bool: pixels of ``where`` whose Lab colour is within ``tol`` of a colour of
    ``ref_mask`` in ``ref_rgb`` (a few prototypes taken along the sorted lightness)."""
    from .segment import _lab

    ref = _lab(ref_rgb)[ref_mask]
    if len(ref) == 0:
        return np.zeros_like(where)
    ref = ref[np.argsort(ref[:, 0])][np.linspace(0, len(ref) - 1, min(prototypes, len(ref))).astype(int)]
    lab = _lab(rgb)[where]
    ok = np.zeros_like(where)
    ok[where] = (np.linalg.norm(lab[:, None, :] - ref[None], axis=-1).min(axis=1) < tol)
    return ok


def _background_regions(backends: Backends, rgb: np.ndarray, xyz, rob: np.ndarray, obj: np.ndarray,
                        lab: np.ndarray, cfg: AugmentConfig) -> None:
    """Label (in place, ``lab``) the background proposals: everything neither robot nor object."""
    H, W = rob.shape
    exclude = rob | _dilate(obj, cfg.object_margin)
    props = backends.segmenter.propose_regions(SegmentationInput(rgb, xyz, exclude))
    k = 0
    for p in props:
        if (p & exclude).sum() > MAX_PROPOSAL_OVERLAP * p.sum():
            continue
        free = p & ~exclude & (lab < 0)
        if free.sum() >= cfg.min_region * H * W:
            lab[free] = k
            k += 1


def fixture_part_masks(trial: TrialData, cal: dict[str, CameraCalibration], poses: dict[str, np.ndarray],
                       depths: dict[str, np.ndarray | None], rmasks: dict[str, np.ndarray],
                       cfg: AugmentConfig) -> dict[str, np.ndarray] | None:
    """The moving part's masks (``segment.moving_part_masks``) of a fixture trajectory; None
    without depth in every camera or without a fixed camera (the part is then segmented from
    the prompt)."""
    if any(depths[c] is None for c in cal) or not any(cam.fixed for cam in cal.values()):
        return None
    n = trial.num_steps
    xyz, Twc, robot = {}, {}, {}
    for c, cam in cal.items():
        T = cam.world_pose(poses)
        Twc[c] = np.broadcast_to(T, (n, 4, 4)) if T.ndim == 2 else T
        xyz[c] = np.stack([backproject(depths[c][t], cam.K) for t in range(n)])
        # one pixel of margin around the robot: its silhouette edge blends both depths
        robot[c] = np.stack([_dilate(m, 1) for m in rmasks[c]])
    return moving_part_masks({c: trial.rgb(c) for c in cal}, xyz, Twc, robot, {c: cal[c].fixed for c in cal},
                             poses[EE_FRAME][:, :3, 3], radius=cfg.fixture_radius, color_tol=cfg.color_tol)


def analyse_trial(trial: TrialData, backends: Backends, cfg: AugmentConfig,
                  calibration: dict[str, CameraCalibration] | None = None) -> TrajectoryAnalysis:
    """Robot, object and background masks of every frame and camera (see the module docstring)."""
    if trial.rgb_left is None:
        raise ValueError("the trial was read without images")
    H, W = trial.image_hw
    cal = calibration or trial_calibration(cfg, H, W)
    robot = backends.robot
    poses = robot.link_poses(trial.qp_arm, trial.qp_ee)
    held = held_steps(trial.ctrl_ee, cfg.gripper_threshold)
    T_obj = object_poses(poses[EE_FRAME], held)
    prompt_world = T_obj[:, :3, 3] + cfg.grasp_offset * T_obj[:, :3, 2]
    depths = {c: _depth(trial, c) for c in cal}
    rmasks, _ = robot_masks(robot, cal, trial.qp_arm, trial.qp_ee, depths, cfg.depth_tolerance, poses)
    n = trial.num_steps
    parts = None
    if trial.attrs.get(ATTR_SKILL) in cfg.fixture_skills:
        parts = fixture_part_masks(trial, cal, poses, depths, rmasks, cfg)
    tracks = {}
    for name, cam in cal.items():
        Twc = cam.world_pose(poses)
        Twc = np.broadcast_to(Twc, (n, 4, 4)) if Twc.ndim == 2 else Twc
        rgb, depth, rob = trial.rgb(name), depths[name], rmasks[name]
        obj = np.zeros((n, H, W), bool)
        regions = np.full((n, H, W), -1, np.int16)
        prompt_px = np.full((n, 2), np.nan)
        xyz_prev, gap = None, 0
        for t in range(n):
            xyz = None if depth is None else backproject(depth[t], cam.K)
            target = world_to_camera(prompt_world[t], Twc[t])
            uv = project(target, cam.K)
            prompt_px[t] = uv
            if parts is not None:   # a fixture's moving part, found by its motion
                obj[t] = parts[name][t] & ~rob[t]
                _background_regions(backends, rgb[t], xyz, rob[t], obj[t], regions[t], cfg)
                continue
            image = SegmentationInput(rgb[t], xyz, rob[t])
            up = Twc[t][2, :3]   # the world's +z in the camera frame
            seg = backends.segmenter.segment_object(
                image, ObjectPrompt(tuple(uv), None if xyz is None else target, up))
            # tracking: carry the last mask by the object's known motion
            warped = np.zeros_like(seg)
            if t > 0 and obj[t - 1].any():
                if xyz_prev is not None and xyz is not None:
                    motion = T_obj[t] @ np.linalg.inv(T_obj[t - 1])
                    warped = warp_mask(obj[t - 1], xyz_prev, Twc[t - 1], Twc[t], motion, cam, xyz) & ~rob[t]
                elif cam.fixed and not held[t]:
                    warped = obj[t - 1] & ~rob[t]   # no depth: a resting object stays put
            if warped.any():  # keep only carried pixels that still look like the object
                warped &= _colour_match(rgb[t], warped, rgb[t - 1], obj[t - 1], 2 * cfg.color_tol)
            leaked = warped.sum() >= 20 and seg.sum() > MAX_OBJECT_GROWTH * warped.sum()
            if seg.any() and not leaked:
                # a fresh mask that agrees with the track is completed by it (the parts the
                # segmenter lost behind a finger); one that disagrees starts a new track
                agree = (seg & warped).sum() > TRACK_AGREEMENT * min(seg.sum(), warped.sum())
                obj[t], gap = (seg | warped if agree else seg), 0
            elif warped.any() and gap < cfg.max_track_gap:
                obj[t], gap = warped, gap + 1
            else:  # lost: nothing rather than a leak into the table
                obj[t], gap = (np.zeros_like(seg) if leaked else seg), 0
            xyz_prev = xyz
            _background_regions(backends, rgb[t], xyz, rob[t], obj[t], regions[t], cfg)
        luma = [luminance(rgb[t])[obj[t]] for t in range(n) if obj[t].any()]
        obj_luma = float(np.median(np.concatenate(luma))) if luma else float("nan")
        tracks[name] = CameraTrack(cam, np.array(Twc), rob, obj, regions, prompt_px, obj_luma)
    return TrajectoryAnalysis(tracks, held, T_obj, prompt_world)


# --- pass 2: one augmented copy -----------------------------------------------------------------
@dataclass
class CopyPlan:
    """What copy ``k`` of a trajectory paints (drawn from the seed, the trajectory id and k)."""

    copy: int
    mode: str
    object_prompt: str
    background_prompt: str
    object_seed: int
    background_seed: int
    selection_seed: int

    @property
    def prompt(self) -> str:
        """The prompt(s) used, as stored in the output's ``prompt`` attribute."""
        if self.mode == "object":
            return self.object_prompt
        if self.mode == "background":
            return self.background_prompt
        return f"{self.object_prompt} | {self.background_prompt}"


def plan_copy(cfg: AugmentConfig, trajectory_id: str, copy: int) -> CopyPlan:
    """The prompt, mode and seeds of copy ``copy``; copies of one trajectory cycle through a
    per-trajectory shuffle of each prompt bank, so N <= bank size copies all differ.

    The modes cycle from a per-trajectory start (``mode_offset``), not from copy 0: so every copy
    index mixes the modes the same way over the same files, and training on copies 0..k-1 (the
    augmentation-count ablation) changes how many copies there are, not which kind."""
    base = prompt_seed(cfg.seed, trajectory_id)
    rng = np.random.default_rng([base, 0])
    bg = rng.permutation(len(cfg.prompts))
    ob = rng.permutation(len(cfg.object_prompts))
    return CopyPlan(
        copy=copy,
        mode=cfg.modes[(copy + mode_offset(cfg, trajectory_id)) % len(cfg.modes)],
        object_prompt=cfg.object_prompts[ob[copy % len(ob)]],
        background_prompt=cfg.prompts[bg[copy % len(bg)]],
        object_seed=prompt_seed(cfg.seed, trajectory_id, copy, "object"),
        background_seed=prompt_seed(cfg.seed, trajectory_id, copy, "background"),
        selection_seed=prompt_seed(cfg.seed, trajectory_id, copy, "selection"),
    )


def mode_offset(cfg: AugmentConfig, trajectory_id: str) -> int:
    """Where a trajectory's copies start in ``cfg.modes`` (a stable hash of the seed and the id)."""
    return prompt_seed(cfg.seed, trajectory_id, "mode") % len(cfg.modes)


def surface_normals(points: np.ndarray) -> np.ndarray:
    """(H, W, 3) unit normals of an organised point map (NaN where unknown)."""
    dx = np.gradient(points, axis=1)
    dy = np.gradient(points, axis=0)
    n = np.cross(dx, dy)
    with np.errstate(invalid="ignore", divide="ignore"):
        return n / np.linalg.norm(n, axis=-1, keepdims=True)


@dataclass
class CopyResult:
    """An augmented copy: the trial, and per camera the (N, H, W) bool pixels that were painted."""

    trial: TrialData
    painted: dict[str, np.ndarray]
    plan: CopyPlan


def augment_copy(trial: TrialData, analysis: TrajectoryAnalysis, backends: Backends, cfg: AugmentConfig,
                 trajectory_id: str, copy: int, frames=None) -> CopyResult:
    """Copy ``copy`` of ``trial``: new images, every other array the source's own.

    ``frames``: paint only these steps (a preview; the others keep the original images).
    """
    plan = plan_copy(cfg, trajectory_id, copy)
    paint_obj = plan.mode in ("object", "both")
    paint_bg = plan.mode in ("background", "both")
    n = trial.num_steps
    selection = VoxelSelection(np.random.default_rng(plan.selection_seed), cfg.background_fraction)
    images = {c: trial.rgb(c).copy() for c in analysis.cameras}
    painted = {c: np.zeros(tr.robot.shape, bool) for c, tr in analysis.cameras.items()}
    prev_choice: dict[str, np.ndarray] = {}   # no depth: image-space decisions of the last frame
    depths = {c: _depth(trial, c) for c in analysis.cameras}
    for t in (range(n) if frames is None else sorted(frames)):
        T_obj_inv = np.linalg.inv(analysis.T_obj[t])
        for name, tr in analysis.cameras.items():
            depth = depths[name]
            rgb = images[name][t]
            pw = None
            if depth is not None:
                pw = world_points(backproject(depth[t], tr.cam.K), tr.T_world_cam[t])
            keep_out = _dilate(tr.robot[t], cfg.robot_margin)
            out = rgb
            if paint_obj and tr.obj[t].any():
                m = tr.obj[t] & ~keep_out
                coords = normals = None
                if pw is not None:
                    coords = pw @ T_obj_inv[:3, :3].T + T_obj_inv[:3, 3]
                    normals = surface_normals(coords)
                ref = tr.obj_luma if np.isfinite(tr.obj_luma) else None
                out = backends.inpainter.inpaint(out, m, plan.object_prompt, plan.object_seed, coords, normals, ref)
                painted[name][t] |= m
            if paint_bg:
                lab = tr.regions[t]
                m = np.zeros(lab.shape, bool)
                ref = np.zeros(lab.shape, np.float32)
                luma = luminance(rgb)
                choice = np.full(lab.shape, -1, np.int8)
                for k in range(int(lab.max()) + 1):
                    region = lab == k
                    if not region.any():
                        continue
                    if pw is not None:
                        paint = selection.decide(pw[region])
                    else:
                        prev = prev_choice.get(name)
                        seen = prev[region] if prev is not None else np.zeros(0)
                        seen = seen[seen >= 0]
                        paint = (bool(seen.mean() >= 0.5) if len(seen) >= 0.5 * region.sum()
                                 else bool(selection.rng.random() < selection.fraction))
                    choice[region] = int(paint)
                    if paint:
                        m |= region
                        ref[region] = np.median(luma[region])
                prev_choice[name] = choice
                m &= ~keep_out & ~_dilate(tr.obj[t], cfg.object_margin)
                if m.any():
                    normals = None if pw is None else surface_normals(pw)
                    out = backends.inpainter.inpaint(out, m, plan.background_prompt, plan.background_seed, pw,
                                                     normals, ref)
                    painted[name][t] |= m
            images[name][t] = out
    attrs = dict(trial.attrs)
    attrs.update({
        ATTR_AUGMENTED: True,
        ATTR_PROMPT: plan.prompt,
        ATTR_SOURCE_TRAJECTORY: trajectory_id,
        ATTR_TRAJECTORY_ID: f"{trajectory_id}#aug{copy:02d}",
        ATTR_MODE: plan.mode,
        ATTR_COPY: int(copy),
        ATTR_SEED: int(cfg.seed),
        ATTR_SEGMENTER: backends.segmenter.name,
        ATTR_INPAINTER: backends.inpainter.name,
    })
    new = dataclasses.replace(trial, **{f"rgb_{c}": images[c] for c in images}, attrs=attrs)
    return CopyResult(new, painted, plan)


def augment_trial(trial: TrialData, cfg: AugmentConfig, trajectory_id: str, backends: Backends | None = None,
                  copies: range | list[int] | None = None) -> list[CopyResult]:
    """Every copy (default ``range(cfg.n)``) of one trajectory."""
    backends = backends or make_backends(cfg)
    copies = range(cfg.n) if copies is None else copies
    if not len(copies):
        return []
    analysis = analyse_trial(trial, backends, cfg)
    return [augment_copy(trial, analysis, backends, cfg, trajectory_id, k) for k in copies]
