"""Claim verdicts and REPORT.md (analysis.report) on hand-made episode rows."""

import dataclasses
import math

import pandas as pd
import pytest

from roboagent_study.analysis import report, study
from roboagent_study.analysis.report import FAILS, HOLDS, NOT_EVALUATED, PARTLY, Rate
from roboagent_study.evaluation.metrics import wilson_interval
from roboagent_study.reference import paper_numbers
from roboagent_study.sim.tasks import ACTIVITIES, TASKS

PAPER = paper_numbers()
CLAIM_IDS = [c["id"] for c in PAPER["claims"]]
CONFIG = study.ReportConfig.from_dict({
    "out": "results",
    "main": {"mt_act": "MT-ACT", "mt_act_noaug": "MT-ACT (no aug)", "vil": "VIL", "cacti": "CACTI-like",
             "rt1": "RT-1-like", "bet": "BeT-like"},
    "ablations": {"film": {"FiLM": "abl_base", "concat": "abl_film_off"},
                  "chunk_size": {10: "abl_chunk10", 20: "abl_base", 40: "abl_chunk40"},
                  "augmentations": {0: "abl_aug0", 1: "abl_aug1", 2: "abl_base"}},
    "robustness": "mt_act_robustness",
    "activities": "mt_act_activities",
    "plasticity": {"finetuned": "plastic_new_task", "single_task": "plastic_single",
                   "activities_before": "mt_act_activities", "activities_after": "plastic_activities",
                   "new_task": "place_toast_oven"},
    "heat_soup": {"single_task": ["sta_flap_open_oven", "sta_pick_bowl_table", "sta_slide_in_bowl",
                                  "sta_flap_close_oven"], "single_activity": "heat_soup_multi", "universal": "mt_act"},
    "hyperparameter_runs": ["mt_act"],
})
#: One representative task per level (a level's rate pools its tasks, so one is enough).
LEVEL_TASK = {"L1": "flap_open_oven", "L2": "flap_open_oven", "L3": "pick_banana_drawer", "L4": "l4_flap_open_oven"}
ACTIVITY_TASKS = list(dict.fromkeys(t for names in ACTIVITIES.values() for t in names))
HEAT_SOUP = ACTIVITIES["heat_soup"]


def episodes(ev, level, task, successes, n=10, condition="none"):
    t = TASKS[task]
    return [{"method": ev, "run": ev, "kind": "task", "task": task, "skill": t.skill,
             "activity": ";".join(t.activities), "level": level, "condition": condition, "episode": i, "seed": i,
             "success": int(i < successes), "steps": 10, "tasks_completed": int(i < successes), "n_tasks": 1,
             "blocked_views": "", "perturbation": "push cup 3.0cm" if condition == "perturbed" else "",
             "wall_s": 1.0, "reset_s": 0.1, "render_s": 0.4, "sim_s": 0.2, "policy_s": 0.3, "eval": ev}
            for i in range(n)]


def activity_episodes(ev, completed_of):
    """For each activity, whole-activity episodes completing ``completed_of(n_tasks)`` tasks."""
    rows = []
    for activity, names in ACTIVITIES.items():
        for i, c in enumerate(completed_of(len(names))):
            rows.append({"method": ev, "run": ev, "kind": "activity", "task": "", "skill": "", "activity": activity,
                         "level": "L1", "condition": "none", "episode": i, "seed": i,
                         "success": int(c == len(names)), "steps": 50, "tasks_completed": c, "n_tasks": len(names),
                         "blocked_views": "", "perturbation": "", "wall_s": 5.0, "reset_s": 0.1, "render_s": 2.0,
                         "sim_s": 1.0, "policy_s": 1.5, "eval": ev})
    return rows


def levels(ev, **per_level):
    """Episodes of ``ev`` at each level: ``L1=(successes, n)``."""
    return [r for lv, (s, n) in per_level.items() for r in episodes(ev, lv, LEVEL_TASK[lv], s, n)]


def per_task(ev, level, successes, default):
    return [r for t in ACTIVITY_TASKS for r in episodes(ev, level, t, successes.get(t, default))]


def judge(rows):
    tables = study.study_tables(pd.DataFrame(rows, columns=[*study.empty_rows().columns]), CONFIG, PAPER)
    return tables, {v.claim: v for v in report.judge_claims(tables, CONFIG, PAPER)}


def paper_like_rows():
    """Numbers shaped like the paper's: every claim but aug_every_activity holds."""
    r = per_task("mt_act", "L1", {"pick_teabag_jar": 2, "pick_lid_table": 3}, 8)   # 149/200 at L1
    r += levels("mt_act", L2=(60, 100), L3=(50, 100), L4=(8, 30))
    r += levels("mt_act_noaug", L1=(57, 100), L2=(30, 100), L3=(10, 100), L4=(0, 30))
    r += levels("vil", L1=(30, 100), L2=(0, 100), L3=(0, 100), L4=(0, 30))
    r += levels("cacti", L1=(40, 100), L2=(10, 100), L3=(10, 100), L4=(0, 30))
    r += levels("rt1", L1=(20, 100), L2=(0, 100), L3=(0, 100), L4=(0, 30))
    r += levels("bet", L1=(5, 100), L2=(0, 100), L3=(0, 100), L4=(0, 30))
    r += levels("abl_base", L1=(80, 100), L2=(60, 100), L3=(50, 100))
    r += levels("abl_film_off", L1=(72, 100), L2=(53, 100))
    r += levels("abl_chunk10", L1=(78, 100), L2=(58, 100))
    r += levels("abl_chunk40", L1=(50, 100), L2=(30, 100))
    r += levels("abl_aug0", L1=(60, 100), L2=(20, 100), L3=(10, 100))
    r += levels("abl_aug1", L1=(70, 100), L2=(40, 100), L3=(30, 100))
    for cond, s in (("none", 16), ("blocked_1", 15), ("blocked_2", 14), ("blocked_3", 13), ("perturbed", 14)):
        r += episodes("mt_act_robustness", "L1", "flap_open_oven", s, 20, cond)
    for lv, ft, st in (("L1", 7, 8), ("L2", 6, 5), ("L3", 5, 4)):
        r += episodes("plastic_new_task", lv, "place_toast_oven", ft) + episodes("plastic_single", lv,
                                                                                 "place_toast_oven", st)
    r += activity_episodes("mt_act_activities", lambda n: [n] * 5 + [n - 1] * 5)
    r += activity_episodes("plastic_activities", lambda n: [n] * 4 + [n - 1] * 6)
    for task, st, sa in zip(HEAT_SOUP, (8, 8, 2, 8), (9, 9, 5, 9)):
        r += episodes(f"sta_{task}", "L1", task, st) + episodes("heat_soup_multi", "L1", task, sa)
    return r


def contrary_rows():
    """Numbers against every claim."""
    r = per_task("mt_act", "L1", {"pick_teabag_jar": 10, "pick_lid_table": 10}, 1)
    r += levels("mt_act", L2=(5, 100), L3=(0, 100), L4=(0, 30))
    r += levels("mt_act_noaug", L1=(40, 100), L2=(10, 100), L3=(5, 100), L4=(3, 30))
    r += levels("vil", L1=(50, 100), L2=(30, 100), L3=(20, 100), L4=(3, 30))
    r += levels("cacti", L1=(50, 100), L2=(30, 100), L3=(20, 100), L4=(3, 30))
    r += levels("rt1", L1=(60, 100), L2=(20, 100), L3=(20, 100), L4=(3, 30))
    r += levels("bet", L1=(70, 100), L2=(30, 100), L3=(20, 100), L4=(3, 30))
    r += levels("abl_base", L1=(50, 100), L2=(20, 100))
    r += levels("abl_film_off", L1=(60, 100), L2=(30, 100))
    r += levels("abl_chunk10", L1=(80, 100), L2=(50, 100))
    r += levels("abl_chunk40", L1=(70, 100), L2=(40, 100))
    r += levels("abl_aug0", L1=(80, 100), L2=(60, 100))
    r += levels("abl_aug1", L1=(70, 100), L2=(50, 100))
    for cond in ("blocked_1", "perturbed"):
        r += episodes("mt_act_robustness", "L1", "flap_open_oven", 5, 40, cond)
    for lv, ft, st in (("L1", 0, 8), ("L2", 0, 5), ("L3", 0, 4)):
        r += episodes("plastic_new_task", lv, "place_toast_oven", ft) + episodes("plastic_single", lv,
                                                                                 "place_toast_oven", st)
    r += activity_episodes("mt_act_activities", lambda n: [n] * 10)
    r += activity_episodes("plastic_activities", lambda n: [0] * 10)
    for task, st, sa in zip(HEAT_SOUP, (0, 0, 10, 0), (0, 0, 0, 0)):
        r += episodes(f"sta_{task}", "L1", task, st) + episodes("heat_soup_multi", "L1", task, sa)
    return r


@pytest.fixture(scope="module")
def paper_like():
    return judge(paper_like_rows())


def test_rules_on_constructed_numbers():
    def rate(s, n):
        return Rate(n, s, s / n, *wilson_interval(s, n))

    assert report.rule_value(rate(14, 20), 0.70) == HOLDS
    assert report.rule_value(rate(110, 200), 0.70) == PARTLY      # [48, 62]: misses 70%, but within 20 points
    assert report.rule_value(rate(10, 100), 0.70) == FAILS
    assert report.rule_value(None, 0.70) == NOT_EVALUATED
    assert report.rule_gain(0.35, 0.30, 0.30) == HOLDS and report.rule_gain(0.16, 0.30, 0.30) == HOLDS
    assert report.rule_gain(1.0, 0.30, 0.30) == PARTLY and report.rule_gain(math.inf, 4.0, 4.0) == PARTLY
    assert report.rule_gain(-0.1, 0.30, 0.30) == FAILS and report.rule_gain(math.nan, 0.3, 0.3) == FAILS
    assert report.rule_gain(0.0, 0.0, 0.05) == HOLDS and report.rule_gain(0.12, 0.2, math.inf) == HOLDS
    assert report.combine([HOLDS, HOLDS]) == HOLDS and report.combine([HOLDS, NOT_EVALUATED]) == PARTLY
    assert report.combine([FAILS, FAILS]) == FAILS and report.combine([HOLDS, FAILS]) == PARTLY
    assert report.combine([FAILS, NOT_EVALUATED]) == FAILS and report.combine([NOT_EVALUATED]) == NOT_EVALUATED
    assert report.relative_gain(0.5, 0.25) == pytest.approx(1.0) and report.relative_gain(0.2, 0.0) == math.inf
    assert rate(1, 4).above(rate(0, 4)) is False and rate(90, 100).above(rate(10, 100))


def test_every_claim_holds_on_paper_like_numbers(paper_like):
    _, verdicts = paper_like
    assert list(verdicts) == CLAIM_IDS
    wrong = {c: (v.verdict, [(x.what, x.verdict) for x in v.checks]) for c, v in verdicts.items()
             if c != "aug_every_activity" and v.verdict != HOLDS}
    assert not wrong


def test_no_claim_holds_on_contrary_numbers():
    _, verdicts = judge(contrary_rows())
    wrong = {c: (v.verdict, [(x.what, x.verdict) for x in v.checks]) for c, v in verdicts.items()
             if c != "aug_every_activity" and v.verdict != FAILS}
    assert not wrong


def test_partly_on_numbers_with_the_right_sign_only():
    rows = levels("mt_act", L1=(80, 100), L2=(60, 100), L3=(50, 100), L4=(20, 30))
    rows += levels("mt_act_noaug", L1=(30, 100), L2=(50, 100), L3=(10, 100), L4=(0, 30))
    rows += levels("abl_base", L1=(80, 100)) + levels("abl_film_off", L1=(30, 100))
    rows += episodes("mt_act_robustness", "L1", "flap_open_oven", 110, 200, "blocked_2")
    _, v = judge(rows)
    gain = {c.what: c.verdict for c in v["aug_relative_gain"].checks}
    assert list(gain.values()) == [PARTLY, PARTLY, HOLDS, FAILS]   # +167%, +20%, +400%; not increasing
    assert v["aug_relative_gain"].verdict == PARTLY
    assert v["film"].verdict == PARTLY                               # a 50-point drop: the sign only
    assert v["robustness"].verdict == PARTLY
    assert [c.verdict for c in v["l4"].checks] == [FAILS, PARTLY] and v["l4"].verdict == PARTLY   # 1 of 5 others


def test_augmentation_helps_every_activity_most_in_the_named_three():
    low = {t for t in ACTIVITY_TASKS if set(TASKS[t].activities) <= {"making_tea", "stow_bowl", "heat_soup"}}
    rows = per_task("mt_act", "L1", {}, 8) + per_task("mt_act_noaug", "L1", {t: 2 for t in low}, 6)
    _, v = judge(rows)
    assert v["aug_every_activity"].verdict == HOLDS
    _, v = judge(per_task("mt_act", "L1", {}, 8) + per_task("mt_act_noaug", "L1", {}, 9))
    assert v["aug_every_activity"].verdict == FAILS


def test_missing_evaluations_are_not_evaluated_never_an_error():
    tables, v = judge([])
    assert all(x.verdict == NOT_EVALUATED for x in v.values())
    text = report.render_report(tables, list(v.values()), CONFIG, "smoke", package_versions={"python": "3"})
    assert text.count("not evaluated") > len(CLAIM_IDS)
    # only the universal policy: what needs another eval is not evaluated, the rest is judged
    tables, v = judge(per_task("mt_act", "L1", {}, 8) + levels("mt_act", L4=(8, 30)))
    assert v["aug_relative_gain"].verdict == NOT_EVALUATED and v["plasticity"].verdict == NOT_EVALUATED
    assert v["universal_table"].verdict != NOT_EVALUATED
    assert [c.verdict for c in v["l4"].checks] == [HOLDS, NOT_EVALUATED] and v["l4"].verdict == PARTLY


def test_a_claim_without_a_rule_is_listed_as_not_evaluated(paper_like):
    tables, _ = paper_like
    paper = {**PAPER, "claims": [*PAPER["claims"], {"id": "brand_new", "text": "something new"}]}
    verdicts = report.judge_claims(tables, CONFIG, paper)
    assert verdicts[-1].claim == "brand_new" and verdicts[-1].verdict == NOT_EVALUATED


def test_report_lists_every_claim_with_rule_numbers_and_run_times(paper_like, tmp_path):
    tables, verdicts = paper_like
    tables = {**tables, "run_times": study.stage_times(
        pd.DataFrame([{"run": "mt_act", "steps": 10, "epochs": 1, "wall_s": 7200.0, "best_val_loss": 0.1}]),
        {"mt_act": {"elapsed_s": 1800.0, "episodes": 10}})}
    text = report.render_report(tables, list(verdicts.values()), CONFIG, "default",
                                {"l1_comparison": "figures/l1_comparison.png"}, generated="2024-01-01",
                                package_versions={"python": "3.11", "torch": "2", "mujoco": "3"})
    assert "at scale `default`; python 3.11, torch 2, mujoco 3" in text
    for cid in CLAIM_IDS:
        assert f"### `{cid}`: " in text
        assert verdicts[cid].rule in text
    assert "| total    |" in text and "2.50" in text                     # 9000 s in hours
    assert "![l1_comparison](figures/l1_comparison.png)" in text
    assert "| Making Tea  | Pick Tea" in text                               # the per-task table
    path = report.write_report(tmp_path / "REPORT.md", text)
    assert path.read_text() == text and not list(tmp_path.glob(".*.tmp"))
    beside = report.paper_vs_ours(list(verdicts.values()))
    assert {"l4", "film", "chunk_size", "aug_relative_gain", "robustness"} <= set(beside["claim"])
    claims = report.claims_table(list(verdicts.values()))
    assert list(claims["claim"]) == CLAIM_IDS


def test_report_shows_the_hyper_parameter_searches_only_when_there_are_some(paper_like):
    tables, verdicts = paper_like
    search = pd.DataFrame([{"search": "rt1", "policy": "rt1", "grid": "n_bins: 64/256", "points": 2,
                            "steps_per_point": 50, "best": "n_bins=64", "best_val_loss": 2.0, "used": "n_bins=256",
                            "used_val_loss": 3.0, "used_is_best": False, "wall_s": 22.5}])
    with_search = report.render_report({**tables, "search": search}, list(verdicts.values()), CONFIG, "default")
    assert "### Hyper-parameter searches" in with_search and "| n_bins=64 " in with_search
    without = report.render_report(tables, list(verdicts.values()), CONFIG, "default")
    assert "Hyper-parameter searches" not in without


def test_report_holds_the_stage_times_against_the_budget(paper_like):
    tables, verdicts = paper_like
    times = study.stage_times(pd.DataFrame([{"run": "mt_act", "steps": 10, "epochs": 1, "wall_s": 5400.0,
                                             "best_val_loss": 0.1}]), {"mt_act": {"elapsed_s": 1800.0}})
    tables = {**tables, "run_times": times}
    within = report.render_report(tables, list(verdicts.values()), dataclasses.replace(CONFIG, time_budget_min=180), "default")
    assert "add up to 120 min against this scale's budget of 180 min for the whole study: **within**" in within
    over = report.render_report(tables, list(verdicts.values()), dataclasses.replace(CONFIG, time_budget_min=100), "default")
    assert "**over, by 20 min**" in over
    assert "budget of" not in report.render_report(tables, list(verdicts.values()), CONFIG, "default")
    with pytest.raises(ValueError, match="time_budget_min must be a positive number of minutes or null, got -1"):
        study.ReportConfig(time_budget_min=-1)
