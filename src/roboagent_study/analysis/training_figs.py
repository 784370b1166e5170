"""Training curves from a run's ``metrics.csv`` (train rows and per-epoch validation rows)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def fig_training_curve(metrics: pd.DataFrame, title: str = "MT-ACT training"):
    """Train loss (per logged step) and validation loss (per epoch) against optimizer steps."""
    fig, ax = plt.subplots(figsize=(6, 3.2))
    train = metrics.dropna(subset=["train_l1"]) if "train_l1" in metrics else metrics
    ax.plot(train["step"], train["train_loss"], lw=1, label="train loss (L1 + KL)", color="#4c72b0")
    val = metrics.dropna(subset=["val_loss"])
    ax.plot(val["step"], val["val_loss"], "o-", label="validation loss", color="#dd8452")
    ax.set_yscale("log")
    ax.set_xlabel("optimizer step (batch 8)")
    ax.set_ylabel("loss")
    ax.set_title(title)
    ax.legend(frameon=False)
    ax.spines[["top", "right"]].set_visible(False)
    fig.tight_layout()
    return fig
