"""Automatic segmenters: the interaction object from a prompt point, and background region proposals.

The paper prompts SegmentAnything at the end-effector for the object being interacted with, and
uses it to "randomly choose a set of objects in the background". Two backends share one
interface (:class:`Segmenter`):

- :class:`RegionGrowingSegmenter` (default): needs no weights and runs on the CPU. Pixels are
  joined to a neighbour when their colours (CIE Lab) and depths are close (4-connected region
  growing, computed at once as the connected components of the similarity graph). The object is
  the region that holds the prompt point; with depth it is the region nearest the 3-D prompt and
  confined to a ball around it, so that it cannot leak over a table of a similar colour.
- :class:`SamSegmenter`: SegmentAnything (``pip install segment-anything`` and a checkpoint),
  imported only when built. It prompts with the projected point, as the paper does.

The moving part of a fixture (a drawer, an oven door, a toaster lever) is not an object a prompt
point finds: the point lands on its handle, and the part is larger than any ball around it.
:func:`moving_part_masks` finds it by what it does instead -- it moves while the robot works it
-- from depth alone (see there).

Nothing here reads simulator segmentation; the robot mask passed in comes from forward kinematics.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import cv2
import numpy as np
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


@dataclass
class SegmentationInput:
    """What a segmenter sees of one camera image.

    rgb: (H, W, 3) uint8.
    xyz: (H, W, 3) float camera-frame points (metres) from depth, NaN where no reading; or None.
    robot: (H, W) bool pixels to leave out: the robot (from forward kinematics), and for region
        proposals also the interaction object. Never part of an object mask returned.
    """

    rgb: np.ndarray
    xyz: np.ndarray | None
    robot: np.ndarray


@dataclass
class ObjectPrompt:
    """Where the interaction object is.

    point: (u, v) pixel of the prompt (the projected end-effector / grasp point).
    target: (3,) the same point in the camera frame (metres), or None without depth.
    up: (3,) the world's up direction in the camera frame (from the calibration), or None.
    """

    point: tuple[float, float]
    target: np.ndarray | None = None
    up: np.ndarray | None = None


@runtime_checkable
class Segmenter(Protocol):
    """A segmentation backend. Masks are (H, W) bool and never include robot pixels."""

    name: str

    def segment_object(self, image: SegmentationInput, prompt: ObjectPrompt) -> np.ndarray:
        """The mask of the object at the prompt (all False if none is found)."""
        ...

    def propose_regions(self, image: SegmentationInput) -> list[np.ndarray]:
        """Automatic region proposals (disjoint or not) covering the image's objects and surfaces.

        Proposals may overlap ``image.robot`` (the caller drops those that do), largest first.
        """
        ...


# --- region growing --------------------------------------------------------------------------
def _similarity_components(lab: np.ndarray, xyz: np.ndarray | None, allowed: np.ndarray,
                           color_tol: float, depth_tol: float, depth_tol_rel: float) -> np.ndarray:
    """(H, W) int labels of 4-connected regions of similar colour and depth; -1 where not allowed."""
    H, W = allowed.shape
    idx = np.arange(H * W).reshape(H, W)
    rows, cols = [], []
    for dy, dx in ((0, 1), (1, 0)):
        a = (slice(0, H - dy), slice(0, W - dx))
        b = (slice(dy, H), slice(dx, W))
        ok = allowed[a] & allowed[b]
        ok &= np.linalg.norm(lab[a] - lab[b], axis=-1) < color_tol
        if xyz is not None:
            za, zb = xyz[a][..., 2], xyz[b][..., 2]
            dz = np.abs(za - zb)
            ok &= np.where(np.isfinite(dz), dz < depth_tol + depth_tol_rel * np.fmin(za, zb), True)
        rows.append(idx[a][ok])
        cols.append(idx[b][ok])
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(r), np.int8), (r, c)), shape=(H * W, H * W))
    _, labels = connected_components(graph, directed=False)
    labels = labels.reshape(H, W)
    return np.where(allowed, labels, -1)


#: Weight of lightness against the two chroma axes: shading across one surface (a cylinder's
#: side and top) changes lightness much more than hue.
LIGHTNESS_WEIGHT = 0.4


def _attached(labels: np.ndarray, xyz: np.ndarray, start: int, eligible: np.ndarray, depth_tol: float,
              depth_tol_rel: float, hops: int = 2) -> list[int]:
    """Labels reachable from ``start`` in ``hops`` steps over depth-continuous region borders,
    through eligible labels only."""
    pairs = []
    for dy, dx in ((0, 1), (1, 0)):
        H, W = labels.shape
        a, b = labels[: H - dy, : W - dx], labels[dy:, dx:]
        za, zb = xyz[: H - dy, : W - dx, 2], xyz[dy:, dx:, 2]
        ok = (a != b) & (a >= 0) & (b >= 0) & (np.abs(za - zb) < depth_tol + depth_tol_rel * np.fmin(za, zb))
        pairs.append(np.stack([a[ok], b[ok]], 1))
    edges = np.unique(np.concatenate(pairs), axis=0)
    found = {start}
    frontier = {start}
    for _ in range(hops):
        nxt = set()
        for x, y in edges:
            for u, v in ((x, y), (y, x)):
                if u in frontier and v not in found and eligible[v]:
                    nxt.add(int(v))
        found |= nxt
        frontier = nxt
    return sorted(found)


def _lab(rgb: np.ndarray) -> np.ndarray:
    lab = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2LAB).astype(np.float32)
    return lab * np.float32([100 / 255 * LIGHTNESS_WEIGHT, 1, 1])


class RegionGrowingSegmenter:
    """Colour + depth region growing (no weights, CPU).

    color_tol: largest CIE Lab difference between joined neighbours.
    depth_tol, depth_tol_rel: largest depth step between joined neighbours,
        ``depth_tol + depth_tol_rel * depth`` metres (far pixels are larger).
    object_radius: the object region stays within this distance (metres) of the 3-D prompt.
    seed_radius: pixels within this distance (metres) beyond the visible pixel nearest the 3-D
        prompt vote for the object's region.
    max_seed_distance: no object is found when no pixel lies this close to the 3-D prompt (the
        object is hidden; tracking fills in).
    rim_width: a region with pixels this close to the ball's rim counts as a surface.
    min_height: metres above the supporting surface a region of another colour must stand to
        join the object as one of its parts.
    min_region: smallest region proposal, as a fraction of the image.
    """

    name = "region_growing"

    def __init__(self, color_tol: float = 9.0, depth_tol: float = 0.01, depth_tol_rel: float = 0.03,
                 object_radius: float = 0.12, seed_radius: float = 0.025, max_seed_distance: float = 0.05,
                 rim_width: float = 0.015, min_height: float = 0.01, min_region: float = 0.004):
        self.color_tol, self.depth_tol, self.depth_tol_rel = color_tol, depth_tol, depth_tol_rel
        self.object_radius, self.seed_radius, self.min_region = object_radius, seed_radius, min_region
        self.max_seed_distance, self.rim_width, self.min_height = max_seed_distance, rim_width, min_height

    def _allowed(self, image: SegmentationInput) -> np.ndarray:
        # one pixel of margin around the robot: its silhouette edge blends both colours
        robot = cv2.dilate(image.robot.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
        return ~robot

    def segment_object(self, image: SegmentationInput, prompt: ObjectPrompt) -> np.ndarray:
        H, W = image.robot.shape
        allowed = self._allowed(image)
        u, v = prompt.point
        empty = np.zeros((H, W), bool)
        if not (np.isfinite(u) and np.isfinite(v)):
            return empty
        if image.xyz is not None and prompt.target is not None:
            dist = np.linalg.norm(image.xyz - np.asarray(prompt.target), axis=-1)
            dist = np.where(np.isfinite(dist), dist, np.inf)
            allowed &= dist < self.object_radius
            # the nearest surface to the prompt: the fingers often hide the grasped part itself
            near = dist[allowed].min() if allowed.any() else np.inf
            if near > self.max_seed_distance:
                return empty
            seeds = allowed & (dist < near + self.seed_radius)
        else:  # no depth: a disc of pixels around the prompt point
            yy, xx = np.indices((H, W))
            dist = np.hypot(xx - u, yy - v)
            allowed &= dist < 0.25 * max(H, W)
            seeds = allowed & (dist <= 2.0)
        if not seeds.any():
            return empty
        labels = _similarity_components(_lab(image.rgb), image.xyz, allowed, self.color_tol,
                                        self.depth_tol, self.depth_tol_rel)
        # the region with the most seeds, the nearest seeds weighing most
        w = 1.0 / (dist[seeds] + 1e-3)
        votes = np.bincount(labels[seeds], weights=w, minlength=labels.max() + 1)
        touches = np.zeros(len(votes), bool)
        eligible = None
        if image.xyz is not None and prompt.target is not None:
            # A region reaching the rim of the ball around the prompt is a surface (the table
            # the object stands on), not an object: prefer regions that stay inside it, and
            # (knowing which way is up) that stand above those surfaces.
            rim = labels[(dist > self.object_radius - self.rim_width) & (labels >= 0)]
            touches[np.unique(rim)] = True
            eligible = ~touches
            surface = touches[np.maximum(labels, 0)] & (labels >= 0)
            if prompt.up is not None and surface.any():
                height = (image.xyz - prompt.target) @ np.asarray(prompt.up)
                support = np.nanpercentile(height[surface], 10)
                med = np.asarray(ndimage.median(np.nan_to_num(height, nan=-1.0), labels, np.arange(len(votes))))
                eligible = eligible & (med - support >= self.min_height)
            for keep in (eligible, ~touches):
                if (votes[keep] > 0).any():
                    votes[~keep] = 0
                    break
        best = int(np.argmax(votes))
        mask = labels == best
        if eligible is not None and prompt.up is not None and eligible[best]:
            # parts of another colour attached to it (a bowl's rim and its soup, a lid's knob):
            # eligible regions that meet it without a depth step
            parts = _attached(labels, image.xyz, best, eligible, self.depth_tol, self.depth_tol_rel)
            mask = np.isin(labels, parts)
        # holes (a bowl's inside seen from above, specular spots) belong to the object
        return ndimage.binary_fill_holes(mask) & ~image.robot

    def propose_regions(self, image: SegmentationInput) -> list[np.ndarray]:
        # no margin here: a kept one-pixel ring around the robot would show as a halo
        allowed = ~image.robot
        labels = _similarity_components(_lab(image.rgb), image.xyz, allowed, self.color_tol,
                                        self.depth_tol, self.depth_tol_rel)
        counts = np.bincount(labels[labels >= 0].ravel())
        min_px = self.min_region * labels.size
        out = []
        for k in np.argsort(-counts):
            if counts[k] < min_px:
                break
            out.append(labels == k)
        return out


# --- moving parts of fixtures --------------------------------------------------------------------
def moving_part_masks(rgb: dict[str, np.ndarray], xyz: dict[str, np.ndarray], T_world_cam: dict[str, np.ndarray],
                      robot: dict[str, np.ndarray], fixed: dict[str, bool], centre: np.ndarray,
                      radius: float = 0.5, depth_tol: float = 0.015, near: float = 0.015, min_share: float = 0.3,
                      color_tol: float = 9.0) -> dict[str, np.ndarray]:
    """(N, H, W) bool masks, per camera, of the part a trajectory moves (a fixture's drawer or door).

    rgb: camera -> (N, H, W, 3) uint8.  xyz: camera -> (N, H, W, 3) camera-frame points from
    depth (NaN or z <= 0 where no reading).  T_world_cam: camera -> (N, 4, 4) poses.
    robot: camera -> (N, H, W) bool pixels to leave out (the FK robot mask).
    fixed: camera -> whether the camera is fixed.  centre: (N, 3) the hand's position (FK).

    1. A fixed camera sees the static scene at every pixel at least once: the farthest depth a
       pixel shows through the trajectory (robot frames left out) is its background. A pixel
       nearer than that by ``depth_tol``, within ``radius`` of the hand, shows something that
       moved there: the part.
    2. Those pixels' world points, from every fixed camera, are the part's surface at frame t;
       a pixel of any camera (the wrist camera too) whose world point lies within ``near`` of
       that surface shows the part.
    3. Part pixels seed colour-and-depth regions: a region ``min_share`` of whose pixels are
       part pixels joins the mask whole (a drawer's uniform front, where it overlaps its own
       start position and so never changes depth).
    """
    cams = list(rgb)
    n = len(centre)
    world = {}
    for c in cams:
        with np.errstate(invalid="ignore"):
            p = np.where((xyz[c][..., 2:] > 0) & np.isfinite(xyz[c]), xyz[c], np.nan)
        R, t = T_world_cam[c][:, None, None, :3, :3], T_world_cam[c][:, None, None, :3, 3]
        world[c] = np.einsum("nhwij,nhwj->nhwi", np.broadcast_to(R, (*p.shape[:3], 3, 3)), p) + t
    detected: dict[str, np.ndarray] = {}
    for c in cams:
        if not fixed[c]:
            continue
        z = xyz[c][..., 2]
        with np.errstate(invalid="ignore"):
            seen = ~robot[c] & (z > 0)
        far = np.where(seen, z, -np.inf).max(axis=0)
        dist = np.linalg.norm(world[c] - np.asarray(centre)[:, None, None, :], axis=-1)
        with np.errstate(invalid="ignore"):
            detected[c] = seen & (z < far[None] - depth_tol) & (dist < radius)
    out = {c: np.zeros(robot[c].shape, bool) for c in cams}
    for t in range(n):
        pts = np.concatenate([world[c][t][detected[c][t]] for c in detected] or [np.zeros((0, 3))])
        if not len(pts):
            continue
        tree = cKDTree(pts)
        for c in cams:
            p = world[c][t]
            ok = np.isfinite(p).all(-1) & ~robot[c][t]
            hit = np.zeros(ok.shape, bool)
            if ok.any():
                d, _ = tree.query(p[ok], distance_upper_bound=near)
                hit[ok] = np.isfinite(d)
            if c in detected:
                hit |= detected[c][t]
            labels = _similarity_components(_lab(rgb[c][t]), xyz[c][t], ~robot[c][t], color_tol, 0.01, 0.03)
            cnt = np.bincount(labels[labels >= 0], minlength=labels.max() + 1)
            hits = np.bincount(labels[hit & (labels >= 0)], minlength=labels.max() + 1)
            keep = (hits > 0) & (hits >= min_share * cnt)
            out[c][t] = ((labels >= 0) & keep[np.maximum(labels, 0)]) | hit
    return out


# --- SegmentAnything ---------------------------------------------------------------------------
class SamSegmenter:
    """SegmentAnything backend (``segment-anything`` package, imported only here).

    checkpoint: path of a SAM checkpoint (e.g. ``sam_vit_b_01ec64.pth``).
    model_type: ``vit_b`` / ``vit_l`` / ``vit_h``, matching the checkpoint.
    device: torch device string.
    min_region: smallest proposal kept, as a fraction of the image.
    """

    name = "sam"

    def __init__(self, checkpoint: str | Path, model_type: str = "vit_b", device: str = "cpu",
                 min_region: float = 0.004):
        checkpoint = Path(checkpoint)
        if not checkpoint.exists():
            raise FileNotFoundError(f"SAM checkpoint not found: {checkpoint}")
        try:
            from segment_anything import SamAutomaticMaskGenerator, SamPredictor, sam_model_registry
        except ImportError as err:
            raise ImportError("the 'sam' segmenter needs the segment-anything package: "
                              "pip install segment-anything") from err
        if model_type not in sam_model_registry:
            raise ValueError(f"unknown SAM model_type {model_type!r}; valid: {sorted(sam_model_registry)}")
        sam = sam_model_registry[model_type](checkpoint=str(checkpoint)).to(device)
        self._predictor = SamPredictor(sam)
        self._generator = SamAutomaticMaskGenerator(sam)
        self.min_region = min_region

    def segment_object(self, image: SegmentationInput, prompt: ObjectPrompt) -> np.ndarray:
        u, v = prompt.point
        H, W = image.robot.shape
        if not (np.isfinite(u) and np.isfinite(v)) or not (0 <= u < W and 0 <= v < H):
            return np.zeros((H, W), bool)
        self._predictor.set_image(np.ascontiguousarray(image.rgb))
        points, labels = [[u, v]], [1]
        ys, xs = np.nonzero(image.robot)
        if len(ys):  # a few robot pixels as negative prompts: the object, not the gripper
            pick = np.linspace(0, len(ys) - 1, min(4, len(ys))).astype(int)
            points += [[xs[i], ys[i]] for i in pick]
            labels += [0] * len(pick)
        masks, scores, _ = self._predictor.predict(point_coords=np.array(points, np.float32),
                                                   point_labels=np.array(labels), multimask_output=True)
        return masks[int(np.argmax(scores))].astype(bool) & ~image.robot

    def propose_regions(self, image: SegmentationInput) -> list[np.ndarray]:
        found = self._generator.generate(np.ascontiguousarray(image.rgb))
        min_px = self.min_region * image.robot.size
        found.sort(key=lambda m: -m["area"])
        return [m["segmentation"].astype(bool) for m in found if m["area"] >= min_px]
