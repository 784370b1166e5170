"""Figures of the augmentation step (paper Fig. "Illustration of the data augmentations").

Each function takes saved results (a gallery from ``augment.gallery``, the metrics rows or the
summary of ``augment.metrics``) and returns a matplotlib Figure; nothing here runs the augmenter.
"""

from __future__ import annotations

import textwrap

import numpy as np
from matplotlib.figure import Figure  # no pyplot: no global figure state, any backend


def fig_augmentation(gallery: dict, cameras: list[str] | None = None):
    """(a) the scene around the robot changing, (b) the interaction object changing.

    For each mode (background, then object) one row per camera; columns: the original frame,
    then one column per prompt, titled with the prompt. ``cameras``: which of the gallery's
    cameras (default all).
    """
    cams = list(cameras or gallery["cameras"])
    missing = [c for c in cams if c not in gallery["original"]]
    if missing:
        raise ValueError(f"the gallery has no camera {missing}; it has {gallery['cameras']}")
    rows = [(f"({'ab'[i]}) {label}, {cam}", items, cam)
            for i, (label, items) in enumerate((("scene around the robot", gallery["background"]),
                                                 ("interaction object", gallery["object"])))
            for cam in cams]
    ncol = 1 + max(len(r[1]) for r in rows)
    h, w = gallery["original"][cams[0]].shape[:2]
    fig = Figure(figsize=(1.9 * ncol * w / h, 1.9 * len(rows) + 0.5))
    axes = fig.subplots(len(rows), ncol, squeeze=False)
    for r, (label, items, cam) in enumerate(rows):
        cells = [("original", gallery["original"][cam])] + [(p, ims[cam]) for p, ims in items]
        for c in range(ncol):
            ax = axes[r, c]
            ax.set_xticks([])
            ax.set_yticks([])
            for sp in ax.spines.values():
                sp.set_visible(False)
            if c < len(cells):
                title, img = cells[c]
                ax.imshow(img)
                if r in (0, len(cams)):   # prompts over the first row of each mode
                    ax.set_title("\n".join(textwrap.wrap(f'"{title}"' if c else title, 24)), fontsize=7)
        axes[r, 0].set_ylabel("\n".join(textwrap.wrap(label, 18)), fontsize=7)
    fig.suptitle(f"Semantic augmentations, frame {gallery['frame']}", fontsize=9)
    fig.tight_layout()
    return fig


def fig_mask_quality(mask_rows: list[dict]):
    """Robot and interaction-object mask IoU per camera (mean over trajectories, with the spread)."""
    cams = list(dict.fromkeys(r["camera"] for r in mask_rows))
    fig = Figure(figsize=(4.2, 2.6))
    ax = fig.subplots()
    x = np.arange(len(cams))
    for i, (key, label) in enumerate((("robot_iou", "robot (FK)"), ("object_iou", "interaction object"))):
        vals = [[r[key] for r in mask_rows if r["camera"] == c and np.isfinite(r[key])] for c in cams]
        mean = [np.mean(v) if v else np.nan for v in vals]
        std = [np.std(v) if v else 0.0 for v in vals]
        ax.bar(x + (i - 0.5) * 0.38, mean, 0.38, yerr=std, label=label, capsize=2)
    ax.set_xticks(x, cams)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("IoU vs simulator segmentation")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig
