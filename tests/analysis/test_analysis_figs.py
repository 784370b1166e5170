"""Figure and table functions on small hand-made tables."""

import numpy as np
import pandas as pd
from PIL import Image

from roboagent_study.analysis.dataset_figs import fig_sample_demonstration, fig_skill_distribution
from roboagent_study.analysis.figures import save_figure, save_table
from roboagent_study.analysis.training_figs import fig_training_curve


def test_skill_distribution_figure_and_table(tmp_path):
    table = pd.DataFrame({"skill": ["Pick", "Place", "Wipe"], "trajectories": [6, 3, 1],
                          "percent": [60.0, 30.0, 10.0]})
    fig = fig_skill_distribution(table)
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert labels == ["6", "3", "1"], "counts are written on top of the bars"
    paths = save_figure(fig, tmp_path / "skills")
    assert [p.suffix for p in paths] == [".png", ".pdf"]
    with Image.open(paths[0]) as im:
        assert im.size[0] > 300
    csv, md = save_table(table, tmp_path / "skills")
    assert pd.read_csv(csv).equals(table) and "| Pick" in md.read_text()
    assert not list(tmp_path.glob(".*.tmp")), "no half-written files are left"


def test_sample_demonstration_grid():
    frames = {c: np.full((9, 8, 12, 3), i * 60, np.uint8) for i, c in enumerate(["left", "right", "top", "wrist"])}
    fig = fig_sample_demonstration(frames, "Pick butter", n_steps=5)
    assert len(fig.axes) == 20
    assert fig.axes[0].get_title() == "left" and fig.axes[0].get_ylabel() == "t=0"
    assert fig.axes[-4].get_ylabel() == "t=8"


def test_training_curve_plots_train_and_validation():
    m = pd.DataFrame({"step": [10, 20, 30, 30], "train_loss": [5.0, 2.0, 1.0, 1.0],
                      "val_loss": [np.nan, np.nan, np.nan, 1.5], "train_l1": [0.5, 0.3, 0.2, np.nan]})
    fig = fig_training_curve(m)
    lines = fig.axes[0].get_lines()
    assert len(lines) == 2
    assert list(lines[0].get_xdata()) == [10, 20, 30] and list(lines[1].get_ydata()) == [1.5]
