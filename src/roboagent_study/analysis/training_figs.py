"""Training curves from a run's ``metrics.csv`` (train rows and per-epoch validation rows)."""

from __future__ import annotations

from collections.abc import Collection, Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402  (no pyplot: no global figure state)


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


def fig_training_curves(curves: Mapping[str, pd.DataFrame], stale: Collection[str] = ()) -> Figure:
    """Every run's training loss (lines) and validation loss (points) against training samples
    seen (``step`` where a curve predates the samples column). ``curves``: run -> metrics.csv.
    The runs in ``stale`` (``analysis.generations``: trained on data, code or params other than
    the current ones) are drawn dashed, their legend entries marked "(stale)", as the report marks them."""
    from .study_figs import STALE_NOTE, stale_label

    fig = Figure(figsize=(11, 3.8), layout="constrained")
    if not curves:
        ax = fig.add_subplot()
        ax.text(0.5, 0.5, "no training curves", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        return fig
    train_ax, val_ax = fig.subplots(1, 2)
    for i, (run, m) in enumerate(curves.items()):
        x = "samples" if "samples" in m and m["samples"].notna().any() else "step"
        color, is_stale = f"C{i % 10}", run in stale
        ls = "--" if is_stale else "-"
        train = m.dropna(subset=["train_loss"]) if "train_loss" in m else m.iloc[:0]
        # markers too: a short run logs a single training point
        train_ax.plot(train[x], train["train_loss"], lw=1, ls=ls, marker=".", ms=3, color=color,
                      label=stale_label(run, is_stale))
        val = m.dropna(subset=["val_loss"]) if "val_loss" in m else m.iloc[:0]
        val_ax.plot(val[x], val["val_loss"], marker="o", ms=3, lw=0.8, ls=ls, color=color,
                    mfc="white" if is_stale else color)
    for ax, what in ((train_ax, "training loss"), (val_ax, "validation loss")):
        ax.set_yscale("log")
        ax.set_xlabel("training samples seen")
        ax.set_ylabel(what)
        ax.spines[["top", "right"]].set_visible(False)
    train_ax.set_title("Training loss, every run")
    val_ax.set_title("Validation loss (once an epoch)")
    fig.legend(*train_ax.get_legend_handles_labels(), loc="outside right upper", frameon=False, fontsize=7)
    if set(stale) & set(curves):
        fig.supxlabel(STALE_NOTE.replace("hatched", "dashed"), fontsize=7, color="0.3", x=0.01, ha="left")
    return fig
