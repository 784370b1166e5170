"""Figures and tables of the dataset report (paper: landscape table, skill distribution,
sample demonstrations, activity table). Each ``fig_*`` takes saved tables and returns a Figure."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


def fig_skill_distribution(table: pd.DataFrame):
    """% of trajectories per skill, the count on top of each bar (paper's skill histogram)."""
    fig, ax = plt.subplots(figsize=(8, 3.2))
    bars = ax.bar(table["skill"], table["percent"], color="#4c72b0")
    for b, n in zip(bars, table["trajectories"]):
        ax.text(b.get_x() + b.get_width() / 2, b.get_height() + 0.3, str(int(n)), ha="center", va="bottom",
                fontsize=8)
    ax.set_ylabel("% of trajectories")
    ax.set_title("Skills in the simulated RoboSet")
    ax.tick_params(axis="x", rotation=35)
    ax.set_ylim(0, max(table["percent"].max() * 1.2, 1))
    ax.spines[["top", "right"]].set_visible(False)
    return fig


def fig_sample_demonstration(frames: dict[str, np.ndarray], title: str = "", n_steps: int = 5):
    """Four views across, ``n_steps`` time steps down. ``frames``: camera -> (N, H, W, 3)."""
    cams = list(frames)
    n = len(next(iter(frames.values())))
    idx = np.linspace(0, n - 1, n_steps).round().astype(int)
    fig, axes = plt.subplots(n_steps, len(cams), figsize=(2.2 * len(cams), 1.35 * n_steps))
    axes = np.atleast_2d(axes)
    for r, t in enumerate(idx):
        for c, cam in enumerate(cams):
            ax = axes[r, c]
            ax.imshow(frames[cam][t])
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(cam, fontsize=9)
            if c == 0:
                ax.set_ylabel(f"t={t}", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
