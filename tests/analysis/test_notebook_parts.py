"""What the notebooks 03-07 are built from: the paragraphs filled in from the tables, the tables and
figures added for them, and the rollout GIFs kept under a size cap."""

import re

import numpy as np
import pandas as pd
import pytest
from test_study import REPORT, episodes, frame

from roboagent_study.analysis import captions, report, study, study_figs, videos
from roboagent_study.analysis.config import ReportConfig
from roboagent_study.analysis.training_figs import fig_training_curves
from roboagent_study.evaluation.video import write_gif
from roboagent_study.reference import paper_numbers

PAPER = paper_numbers()
PLACEHOLDER = re.compile(r"\{[^}]*\}|\bnan\b|None")


@pytest.fixture(scope="module")
def config():
    return ReportConfig.from_dict({**REPORT, "plasticity": {**REPORT["plasticity"], "original_before": "mt_act",
                                                                    "original_after": "plastic_original"}})


@pytest.fixture(scope="module")
def rows():
    return frame(episodes("mt_act", "L1", "flap_open_oven", 8), episodes("mt_act", "L1", "slide_in_bowl", 6),
                 episodes("vil", "L1", "flap_open_oven", 2),
                 episodes("plastic_original", "L1", "flap_open_oven", 7, n=6),   # 6 of mt_act's 10 seeds
                 *[episodes("mt_act_robustness", "L1", "flap_open_oven", s, condition=c)
                   for c, s in (("none", 9), ("blocked_1", 8), ("perturbed", 6))])


def test_the_l1_paragraph_quotes_the_paper_and_the_measured_rates(rows, config):
    main = study.main_by_level(rows, config)
    text = captions.caption_l1(main, PAPER)
    assert captions.claim_text(PAPER, "l1_ranking") in text
    assert "MT-ACT 70% [" in text and "(14/20)" in text, text   # 8 + 6 of 20
    assert "VIL 20% [" in text and "(2/10)" in text, text
    assert not PLACEHOLDER.search(text), text


def test_paragraphs_of_empty_tables_say_so_with_a_count(config):
    empty = study.main_by_level(study.empty_rows(), config)
    for text in (captions.caption_l1(empty, PAPER), captions.caption_l4(empty, PAPER),
                 captions.caption_robustness(study.robustness_table(study.empty_rows(), config), PAPER),
                 captions.caption_heat_soup(study.heat_soup_table(study.empty_rows(), config), PAPER)):
        assert captions.NONE_YET in text and re.search(r"\d", text) and not PLACEHOLDER.search(text), text


def test_the_robustness_paragraph_pools_the_disturbed_episodes(rows, config):
    text = captions.caption_robustness(study.robustness_table(rows, config), PAPER)
    assert "no disturbance 90%" in text and "pooled: 70% [" in text and "(14/20)" in text, text
    assert "70%" in captions.claim_text(PAPER, "robustness")   # the paper's number, quoted from the reference


def test_claim_text_names_a_missing_claim():
    with pytest.raises(KeyError, match="no claim 'nope'"):
        captions.claim_text(PAPER, "nope")


def test_plasticity_original_compares_the_same_episodes(rows, config):
    t = study.plasticity_original(rows, config).set_index("when")
    # after fine-tuning only seeds 0-5 were evaluated: before counts those 6 (of which 6 succeeded)
    assert t.loc["before", "n"] == 6 and t.loc["before", "successes"] == 6
    assert t.loc["after", "n"] == 6 and t.loc["after", "successes"] == 6
    text = captions.caption_plasticity_original(t.reset_index())
    assert "before 100% [" in text and "after 100% [" in text


def test_skill_by_level_pools_each_skills_tasks(rows, config):
    t = study.skill_by_level(rows, config)
    mt = t[(t["eval"] == "mt_act") & (t["level"] == "L1")].set_index("skill")
    assert mt.loc["Flap-Open", "successes"] == 8 and mt.loc["Slide-in", "successes"] == 6, mt
    fig = study_figs.fig_skills(t)
    assert any(ax.patches for ax in fig.axes)
    assert "lowest is Slide-in" in captions.caption_skills(t)


def test_training_curves_draw_every_run():
    curve = pd.DataFrame({"step": [1, 2, 3], "train_loss": [1.0, 0.5, 0.4], "val_loss": [None, 0.6, None],
                          "samples": [8, 16, 24]})
    fig = fig_training_curves({"a": curve, "b": curve.assign(train_loss=curve["train_loss"] * 2)})
    train_ax, val_ax = fig.axes[:2]
    assert len(train_ax.lines) == 2 and len(val_ax.lines) == 2
    assert list(train_ax.lines[0].get_xdata()) == [8, 16, 24], "x is samples seen"


def test_rollout_strip_shows_frames_spread_over_the_episode():
    frames = [np.full((10, 40, 3), i, np.uint8) for i in range(20)]
    fig = study_figs.fig_rollout_strip(frames, "x", n=4)
    assert [ax.get_title(loc="left") for ax in fig.axes] == ["frame 0", "frame 6", "frame 13", "frame 19"]


# --- the kept GIFs -------------------------------------------------------------------------
def _noisy_gif(path, frames=12, hw=(40, 320), seed=0):
    """A GIF that hardly compresses (random pixels): large for its size."""
    rng = np.random.default_rng(seed)
    write_gif(path, [rng.integers(0, 255, (*hw, 3), np.uint8) for _ in range(frames)])
    return path


def test_keep_videos_downsizes_to_fit_the_cap(tmp_path):
    src = tmp_path / "eval" / "videos"
    sources = [_noisy_gif(src / lv / f"ep{i}.gif", seed=i) for lv in ("L1", "L2") for i in range(2)]
    total_in = sum(p.stat().st_size for p in sources)
    cap = total_in // 3
    kept = videos.keep_videos(sources, tmp_path / "videos", cap)
    assert [p.name for p in kept] == ["L1_ep0.gif", "L1_ep1.gif", "L2_ep0.gif", "L2_ep1.gif"]
    assert sum(p.stat().st_size for p in kept) <= cap < total_in
    assert all(len(videos.read_gif(p)) >= 4 for p in kept), "a downsized GIF keeps its episode"


def test_keep_videos_refuses_what_cannot_fit_and_leaves_nothing(tmp_path):
    sources = [_noisy_gif(tmp_path / "L1" / f"ep{i}.gif", seed=i) for i in range(2)]
    out = tmp_path / "videos"
    with pytest.raises(ValueError, match="over its share 500 of the size cap"):
        videos.keep_videos(sources, out, 1000)
    assert not list(out.iterdir())


def test_keep_videos_removes_gifs_it_no_longer_keeps(tmp_path):
    out = tmp_path / "videos"
    out.mkdir()
    (out / "L3_old.gif").write_bytes(b"GIF89a")
    kept = videos.keep_videos([_noisy_gif(tmp_path / "L1" / "ep0.gif", frames=3, hw=(8, 16))], out, 10**6)
    assert sorted(out.iterdir()) == kept


def test_choose_videos_takes_a_few_per_level(tmp_path):
    for lv in ("L1", "L2"):
        for i in range(3):
            (tmp_path / lv).mkdir(exist_ok=True)
            (tmp_path / lv / f"t_none_ep{i}.gif").write_bytes(b"")
    chosen = videos.choose_videos(tmp_path, 2)
    assert [f"{p.parent.name}/{p.name}" for p in chosen] == ["L1/t_none_ep0.gif", "L1/t_none_ep1.gif",
                                                             "L2/t_none_ep0.gif", "L2/t_none_ep1.gif"]
    assert videos.choose_videos(tmp_path / "absent", 2) == []


def test_report_config_checks_the_video_settings():
    for bad in ({"videos_per_level": -1}, {"videos_per_level": 1.5}, {"videos_max_mb": 0}, {"videos_max_mb": True}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            ReportConfig.from_dict(bad)


def test_report_shows_the_kept_gifs(config):
    tables = study.study_tables(study.empty_rows(), config, PAPER)
    text = report.render_report(tables, [], config, "smoke", {}, generated="2024-01-01", package_versions={},
                                videos=["videos/L1_ep0.gif"])
    assert "## Rollout videos" in text and "![L1_ep0](videos/L1_ep0.gif)" in text


def test_the_training_paragraph_leaves_out_what_old_curves_did_not_log():
    training = pd.DataFrame({"run": ["mt_act", "vil"], "steps": [10, 20], "epochs": [1, 2],
                             "samples": [float("nan")] * 2, "epochs_seen": [float("nan")] * 2,
                             "wall_s": [60.0, 120.0], "best_val_loss": [0.5, 0.7]})
    text = captions.caption_training_curves(training, PAPER)
    assert "10-20 optimiser steps" in text and "1.0-2.0 minutes" in text and "0.5000" in text, text
    assert not PLACEHOLDER.search(text), text
    assert str(PAPER["hyperparameters"]["mt_act"]["epochs"]) in text


def test_the_activity_paragraph_counts_where_augmentation_helps(config):
    rows = frame(episodes("mt_act", "L1", "flap_open_oven", 8), episodes("mt_act_noaug", "L1", "flap_open_oven", 3),
                 episodes("mt_act", "L1", "pick_butter_drawer", 2),
                 episodes("mt_act_noaug", "L1", "pick_butter_drawer", 5))
    t = study.activity_by_level(rows, config)
    text = captions.caption_activities(t, PAPER)
    pairs = t[t["eval"] == "mt_act"][["activity"]].drop_duplicates()
    # flap_open_oven counts in Heat Soup and Serve Soup (augmentation above), pick_butter in Baking Prep (below)
    assert f"above MT-ACT without in 2 of {len(pairs)} (activity, level) pairs" in text, text


def test_rollout_success_reads_the_kept_gifs_episode(rows):
    rows = rows.assign(eval=rows["eval"])
    assert videos.rollout_success(rows, "mt_act", "L1_flap_open_oven_none_ep7.gif") is True     # 8 of 10: ep 0-7
    assert videos.rollout_success(rows, "mt_act", "L1_flap_open_oven_none_ep8.gif") is False
    assert videos.rollout_success(rows, "mt_act_robustness", "L1_flap_open_oven_blocked_1_ep9.gif") is False
    assert videos.rollout_success(rows, "mt_act", "L2_flap_open_oven_none_ep0.gif") is None     # not evaluated
    assert videos.rollout_success(rows, "mt_act", "odd.gif") is None
