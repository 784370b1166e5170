"""Measuring the augmenter against the simulator's ground truth.

Rows first, aggregates after (every mean is computed from the rows):

- mask quality, per trajectory and camera: IoU of the FK robot mask and of the interaction-object
  mask with the simulator's segmentation (per-frame IoU, averaged over frames where the true
  region is visible);
- robot preservation, per copy and camera: fraction of true robot pixels left unchanged;
- temporal consistency, per copy and camera: IoU of the painted region between consecutive
  frames, and the mean colour change of pixels painted in both frames (beside the same change
  in the original images: a consistent augmentation changes no more than the scene did);
- throughput: augmented frames (one time step of every camera) per second.

The ground truth comes from :mod:`augment.measure` and is read here only.
"""

from __future__ import annotations

import time

import numpy as np

from .config import AugmentConfig
from .measure import GroundTruth
from .pipeline import Backends, TrajectoryAnalysis, analyse_trial, augment_copy

#: Fixed cameras: temporal consistency is measured where the background does not move.
FIXED_CAMERAS = ("left", "right", "top")


def mask_iou(pred: np.ndarray, truth: np.ndarray) -> float:
    """IoU of two bool masks; NaN when both are empty."""
    union = np.logical_or(pred, truth).sum()
    return float(np.logical_and(pred, truth).sum() / union) if union else float("nan")


def framewise_iou(pred: np.ndarray, truth: np.ndarray, min_pixels: int = 1) -> list[float]:
    """IoU per frame of (N, H, W) masks, for frames whose true mask has ``min_pixels`` or more."""
    return [mask_iou(p, t) for p, t in zip(pred, truth) if t.sum() >= min_pixels]


def mask_quality_rows(analysis: TrajectoryAnalysis, truth: GroundTruth, min_object_pixels: int = 10,
                      **keys) -> list[dict]:
    """One row per camera: ``robot_iou``, ``object_iou`` (NaN if the object is never visible)."""
    rows = []
    for cam, tr in analysis.cameras.items():
        r = framewise_iou(tr.robot, truth.robot(cam))
        o = framewise_iou(tr.obj, truth.object(cam), min_object_pixels)
        rows.append({**keys, "camera": cam,
                     "robot_iou": float(np.mean(r)) if r else float("nan"),
                     "object_iou": float(np.mean(o)) if o else float("nan"),
                     "robot_frames": len(r), "object_frames": len(o)})
    return rows


def robot_preservation(original: np.ndarray, augmented: np.ndarray, robot: np.ndarray) -> float:
    """Fraction of true robot pixels whose colour is unchanged; NaN without robot pixels."""
    n = robot.sum()
    if not n:
        return float("nan")
    same = (original == augmented).all(axis=-1)
    return float((same & robot).sum() / n)


def temporal_consistency(original: np.ndarray, augmented: np.ndarray, painted: np.ndarray) -> dict:
    """Consistency of a painted region through consecutive frames of one camera.

    original, augmented: (N, H, W, 3) uint8; painted: (N, H, W) bool.
    Returns ``mask_iou`` (mean IoU of the painted masks of frames t, t+1), ``color_change``
    (mean absolute change, 0-255, of pixels painted at both t and t+1) and
    ``color_change_original`` (the same pixels in the original images).
    """
    ious, aug, orig = [], [], []
    for t in range(len(painted) - 1):
        a, b = painted[t], painted[t + 1]
        if a.any() or b.any():
            ious.append(mask_iou(a, b))
        both = a & b
        if both.any():
            aug.append(np.abs(augmented[t + 1][both].astype(np.int16) - augmented[t][both]).mean())
            orig.append(np.abs(original[t + 1][both].astype(np.int16) - original[t][both]).mean())
    nan = float("nan")
    return {"mask_iou": float(np.mean(ious)) if ious else nan,
            "color_change": float(np.mean(aug)) if aug else nan,
            "color_change_original": float(np.mean(orig)) if orig else nan}


def measure_trial(trial, truth: GroundTruth, cfg: AugmentConfig, backends: Backends, trajectory_id: str,
                  copies=None, **keys) -> dict[str, list[dict]]:
    """Analyse and augment one recorded trial; rows of every measurement.

    Returns ``{"masks": [...], "copies": [...], "timing": [...]}`` (see the module docstring);
    ``keys`` (e.g. task, seed) are added to every row.
    """
    copies = range(cfg.n) if copies is None else copies
    t0 = time.perf_counter()
    analysis = analyse_trial(trial, backends, cfg)
    t1 = time.perf_counter()
    results = [augment_copy(trial, analysis, backends, cfg, trajectory_id, k) for k in copies]
    t2 = time.perf_counter()
    copy_rows = []
    for res in results:
        for cam in analysis.cameras:
            orig, aug = trial.rgb(cam), res.trial.rgb(cam)
            tc = temporal_consistency(orig, aug, res.painted[cam])
            copy_rows.append({**keys, "copy": res.plan.copy, "mode": res.plan.mode, "prompt": res.plan.prompt,
                              "camera": cam, "robot_preservation": robot_preservation(orig, aug, truth.robot(cam)),
                              "painted_fraction": float(res.painted[cam].mean()),
                              "temporal_mask_iou": tc["mask_iou"], "color_change": tc["color_change"],
                              "color_change_original": tc["color_change_original"]})
    timing = [{**keys, "frames": trial.num_steps, "copies": len(results), "analyse_s": t1 - t0,
               "paint_s": t2 - t1}]
    return {"masks": mask_quality_rows(analysis, truth, **keys), "copies": copy_rows, "timing": timing}


def _mean(rows: list[dict], key: str, where=lambda r: True) -> float:
    v = [r[key] for r in rows if where(r) and np.isfinite(r[key])]
    return float(np.mean(v)) if v else float("nan")


def summarise(rows: dict[str, list[dict]], cameras=None) -> dict:
    """Aggregate rows (as :func:`measure_trial` returns, concatenated over trials) into the
    headline numbers: ``robot_mask_iou``, ``object_mask_iou`` (each also per camera),
    ``robot_preservation``, ``temporal_mask_iou``, ``temporal_color_change`` (and the original's),
    ``frames_per_s``."""
    masks, copies, timing = rows.get("masks", []), rows.get("copies", []), rows.get("timing", [])
    cams = cameras or sorted({r["camera"] for r in masks}, key=str)
    out = {
        "robot_mask_iou": _mean(masks, "robot_iou"),
        "object_mask_iou": _mean(masks, "object_iou"),
        "robot_mask_iou_per_camera": {c: _mean(masks, "robot_iou", lambda r, c=c: r["camera"] == c) for c in cams},
        "object_mask_iou_per_camera": {c: _mean(masks, "object_iou", lambda r, c=c: r["camera"] == c) for c in cams},
        "robot_preservation": _mean(copies, "robot_preservation"),
        "temporal_mask_iou": _mean(copies, "temporal_mask_iou", lambda r: r["camera"] in FIXED_CAMERAS),
        "temporal_color_change": _mean(copies, "color_change", lambda r: r["camera"] in FIXED_CAMERAS),
        "temporal_color_change_original": _mean(copies, "color_change_original",
                                                lambda r: r["camera"] in FIXED_CAMERAS),
    }
    seconds = sum(r["analyse_s"] + r["paint_s"] for r in timing)
    frames = sum(r["frames"] * r["copies"] for r in timing)
    out["frames_per_s"] = frames / seconds if seconds > 0 else float("nan")
    return out


def summarise_by(rows: dict[str, list[dict]], key: str) -> dict:
    """:func:`summarise` of the rows of each value of ``key`` (e.g. per task)."""
    values = sorted({r[key] for part in rows.values() for r in part if key in r}, key=str)
    return {v: summarise({k: [r for r in part if r.get(key) == v] for k, part in rows.items()}) for v in values}


def jsonable(obj):
    """``obj`` with NaN / inf floats as None and numpy scalars as Python ones (strict JSON)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not np.isfinite(obj):
        return None
    return obj


#: Keys of the augmentation's metrics that are speeds or times: they go to a timing file of their
#: own (``split_timings``), so the metrics the report reads are the same on every re-run.
TIMING_KEYS = ("frames_per_s", "dataset_run", "dataset_throughput", "dataset_frames_per_s", "dataset_minutes")


def split_timings(metrics: dict) -> tuple[dict, dict]:
    """(measures, timings): ``TIMING_KEYS`` moved out of ``metrics``, at the top level and in each
    entry of ``per_task``; the rest is a function of the data and settings alone."""
    measures = {k: v for k, v in metrics.items() if k not in TIMING_KEYS}
    timings = {k: metrics[k] for k in TIMING_KEYS if k in metrics}
    if isinstance(metrics.get("per_task"), dict):
        measures["per_task"] = {t: {k: v for k, v in m.items() if k not in TIMING_KEYS}
                                for t, m in metrics["per_task"].items()}
        timings["per_task"] = {t: {k: m[k] for k in TIMING_KEYS if k in m} for t, m in metrics["per_task"].items()}
    return measures, timings


def split_headline(metrics: dict) -> tuple[dict, dict]:
    """(headline, details) of the augment stage's results: the top-level scalars (mask IoUs,
    preservation, temporal consistency, frames/s, the dataset's size and speed) for
    ``metrics.json``, the DVC metrics; everything nested (per camera, per task, the run's record,
    the config) for ``details.json``, which DVC does not show: hundreds of columns otherwise."""
    headline = {k: v for k, v in metrics.items() if v is None or isinstance(v, (bool, int, float, np.generic))}
    return headline, {k: v for k, v in metrics.items() if k not in headline}
