"""The dataset report shows collect's own attempts per task and flags an expert failing more
than EXPERT_FAILURE_FLAG of them (issue 29)."""

import json

import pandas as pd
import pytest

from roboagent_study.analysis.dataset_captions import caption_collect_failures
from roboagent_study.analysis.dataset_figs import fig_collect_failures
from roboagent_study.data.report import EXPERT_FAILURE_FLAG, collect_attempts, read_collect_summary

SUMMARY = {"units": 6, "units_skipped_existing": 0, "wall_s_now": 12.0,
           "per_task": {"place_teabag_mug": {"kept": 30, "failed": 15}, "cap_jar": {"kept": 20, "failed": 0},
                        "slide_in_bowl": {"kept": 20, "failed": 2}}}


def test_rows_are_collects_counts_with_the_failure_rate_and_the_flag():
    rows = collect_attempts(SUMMARY, {"place_teabag_mug": "Place", "cap_jar": "Cap", "slide_in_bowl": "Slide-in"})
    assert [r["task"] for r in rows] == ["place_teabag_mug", "slide_in_bowl", "cap_jar"]
    top = rows[0]
    assert top == {"task": "place_teabag_mug", "skill": "Place", "attempts": 45, "kept": 30, "failed": 15,
                   "failure_rate": pytest.approx(1 / 3), "flagged": True}
    assert [r["flagged"] for r in rows] == [True, False, False]   # 2/22 = 9.1% is under 10%
    assert EXPERT_FAILURE_FLAG == 0.10


def test_bad_summaries_are_refused_naming_the_value():
    with pytest.raises(ValueError, match="per_task"):
        collect_attempts({"units": 3})
    with pytest.raises(ValueError, match=r"per_task\['cap_jar'\] lacks kept / failed"):
        collect_attempts({"per_task": {"cap_jar": {"kept": 3}}})


def test_the_summary_is_read_only_where_collect_wrote_one(tmp_path):
    assert read_collect_summary(tmp_path) is None
    (tmp_path / "collect_summary.json").write_text(json.dumps(SUMMARY))
    assert read_collect_summary(tmp_path)["per_task"]["cap_jar"] == {"kept": 20, "failed": 0}


def test_figure_and_caption_name_the_flagged_tasks():
    table = pd.DataFrame(collect_attempts(SUMMARY))
    fig = fig_collect_failures(table, EXPERT_FAILURE_FLAG)
    ax = fig.axes[0]
    assert len(ax.patches) == 3
    red = [p for p in ax.patches if p.get_facecolor()[0] > 0.7]
    assert len(red) == 1 and red[0].get_width() == pytest.approx(100 / 3)
    text = caption_collect_failures(table, EXPERT_FAILURE_FLAG, SUMMARY, {"place_teabag_mug": "A note."})
    assert "87 attempts" in text and "17 (19.5%)" in text
    assert "place_teabag_mug (15/45, 33%)" in text and "slide_in_bowl (" not in text and "A note." in text
    resumed = caption_collect_failures(table, EXPERT_FAILURE_FLAG, {**SUMMARY, "units_skipped_existing": 4})
    assert "skipped 4 of 6 files" in resumed
    clean = pd.DataFrame(collect_attempts({"per_task": {"cap_jar": {"kept": 20, "failed": 0}}}))
    assert "no task's expert failed more than 10%" in caption_collect_failures(clean, EXPERT_FAILURE_FLAG, {})
