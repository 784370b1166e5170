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


def fig_collect_failures(table: pd.DataFrame, flag: float):
    """Share of collect's attempts the expert failed, per task (``data.report.collect_attempts``),
    the tasks above ``flag`` in red, ``flag`` as a dashed line."""
    table = table.sort_values(["failure_rate", "task"], ascending=[True, False])
    fig, ax = plt.subplots(figsize=(7, max(2.5, 0.2 * len(table) + 0.8)))
    colours = ["#c44e52" if f else "#4c72b0" for f in table["flagged"]]
    ax.barh(table["task"], 100 * table["failure_rate"], color=colours)
    for y, (rate, failed, n) in enumerate(zip(table["failure_rate"], table["failed"], table["attempts"])):
        ax.text(100 * rate + 0.4, y, f"{int(failed)}/{int(n)}", va="center", fontsize=7)
    ax.axvline(100 * flag, color="#555555", ls="--", lw=1)
    ax.set_xlabel("% of collect's attempts the expert failed")
    ax.set_title("Expert failures while collecting")
    ax.set_xlim(0, max(100 * table["failure_rate"].max() * 1.25, 100 * flag * 1.5))
    ax.tick_params(axis="y", labelsize=7)
    ax.spines[["top", "right"]].set_visible(False)
    fig.tight_layout()
    return fig
