"""Claim verdicts (analysis.claims) and REPORT.md (analysis.report) on hand-made episode rows."""

import dataclasses
import math
import re

import pandas as pd
import pytest

from roboagent_study.analysis import claims, report, stats, study
from roboagent_study.analysis.config import ReportConfig
from roboagent_study.analysis.claims import FAILS, HOLDS, INCONCLUSIVE, NOT_EVALUABLE, NOT_EVALUATED, PARTLY
from roboagent_study.analysis.stats import Rate
from roboagent_study.evaluation.metrics import wilson_interval
from roboagent_study.reference import paper_numbers
from roboagent_study.sim.tasks import ACTIVITIES, TASKS

PAPER = paper_numbers()
# The reference facts state the 40-point margin of outperform_unseen only in its text; until they
# carry it as a value (the claim is then "not evaluated"), the tests give it.
PAPER["claims"] = [{**c, "values": {"margin": 0.40}} if c["id"] == "outperform_unseen" and not c.get("values") else c
                   for c in PAPER["claims"]]
CLAIM_IDS = [c["id"] for c in PAPER["claims"]]
CONFIG = ReportConfig.from_dict({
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
                   "original_before": "mt_act", "original_after": "plastic_original",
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
    df = pd.DataFrame(rows, columns=[*study.empty_rows().columns])
    tables = study.study_tables(df, CONFIG, PAPER)
    return tables, {v.claim: v for v in claims.judge_claims(tables, CONFIG, PAPER, df)}


def paper_like_rows():
    """Numbers shaped like the paper's, with episodes enough to tell: every claim but
    aug_every_activity holds. Every method is evaluated on the same episodes (task and seed)."""
    r = per_task("mt_act", "L1", {"pick_teabag_jar": 2, "pick_lid_table": 3}, 8)
    r += levels("mt_act", L2=(60, 100), L3=(50, 100), L4=(8, 30))
    r += per_task("mt_act_noaug", "L1", {}, 6) + levels("mt_act_noaug", L2=(30, 100), L3=(10, 100), L4=(0, 30))
    for ev, l1 in (("vil", 3), ("cacti", 4), ("rt1", 2), ("bet", 1)):
        r += per_task(ev, "L1", {}, l1) + levels(ev, L2=(0, 100), L3=(0, 100), L4=(0, 30))
    # the L2 task at L1 with as many episodes as at L2: the gain's growth compares the same task
    r = [x for x in r if not (x["task"] == LEVEL_TASK["L2"] and x["level"] == "L1"
                              and x["eval"] in ("mt_act", "mt_act_noaug"))]
    r += episodes("mt_act", "L1", LEVEL_TASK["L2"], 80, 100) + episodes("mt_act_noaug", "L1", LEVEL_TASK["L2"], 60, 100)
    r += levels("abl_base", L1=(80, 100), L2=(60, 100), L3=(50, 100))
    r += levels("abl_film_off", L1=(72, 100), L2=(53, 100))
    r += levels("abl_chunk10", L1=(78, 100), L2=(58, 100))
    r += levels("abl_chunk40", L1=(50, 100), L2=(30, 100))
    r += levels("abl_aug0", L1=(60, 100), L2=(20, 100), L3=(10, 100))
    r += levels("abl_aug1", L1=(70, 100), L2=(40, 100), L3=(30, 100))
    for cond, s in (("none", 16), ("blocked_1", 15), ("blocked_2", 14), ("blocked_3", 13), ("perturbed", 14)):
        r += episodes("mt_act_robustness", "L1", "flap_open_oven", s, 20, cond)
    for lv, ft, st in (("L1", 7, 8), ("L2", 9, 5), ("L3", 8, 4)):
        r += episodes("plastic_new_task", lv, "place_toast_oven", ft) + episodes("plastic_single", lv,
                                                                                 "place_toast_oven", st)
    r += [{**x, "eval": "plastic_original"} for x in r if x["eval"] == "mt_act" and x["level"] == "L1"]
    r += activity_episodes("mt_act_activities", lambda n: [n] * 5 + [n - 1] * 5)
    r += activity_episodes("plastic_activities", lambda n: [n] * 5 + [n - 1] * 5)
    for task, st, sa in zip(HEAT_SOUP, (8, 8, 2, 8), (10, 10, 9, 10)):
        r += episodes(f"sta_{task}", "L1", task, st) + episodes("heat_soup_multi", "L1", task, sa)
    return r


def contrary_rows():
    """Numbers against every claim."""
    r = per_task("mt_act", "L1", {"pick_teabag_jar": 10, "pick_lid_table": 10}, 3)
    r += levels("mt_act", L2=(5, 100), L3=(0, 100), L4=(0, 30))
    r += per_task("mt_act_noaug", "L1", {}, 4) + levels("mt_act_noaug", L2=(10, 100), L3=(5, 100), L4=(10, 30))
    for ev, l1 in (("vil", 5), ("cacti", 5), ("rt1", 6), ("bet", 7)):
        r += per_task(ev, "L1", {}, l1) + levels(ev, L2=(30, 100), L3=(20, 100), L4=(10, 30))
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
    r += [{**x, "eval": "plastic_original", "success": 0} for x in r if x["eval"] == "mt_act" and x["level"] == "L1"]
    r += activity_episodes("mt_act_activities", lambda n: [n] * 10)
    r += activity_episodes("plastic_activities", lambda n: [0] * 10)
    for task, st, sa in zip(HEAT_SOUP, (0, 0, 10, 0), (0, 0, 0, 0)):
        r += episodes(f"sta_{task}", "L1", task, st) + episodes("heat_soup_multi", "L1", task, sa)
    return r


@pytest.fixture(scope="module")
def paper_like():
    return judge(paper_like_rows())


def _d(a, b, n, paired=True):
    """A difference of a/n vs b/n successes; paired: the same seeds succeed first on both sides."""
    ra = pd.DataFrame({"kind": "task", "task": "t", "activity": "", "level": "L1", "condition": "none",
                       "seed": range(n), "success": [int(i < a) for i in range(n)]})
    rb = ra.assign(success=[int(i < b) for i in range(n)], seed=range(0 if paired else n, n if paired else 2 * n))
    return stats.difference(ra, rb)


def test_rules_on_constructed_numbers():
    def rate(s, n):
        return Rate(n, s, s / n, *wilson_interval(s, n))

    assert claims.rule_value(rate(14, 20), 0.70) == HOLDS
    assert claims.rule_value(rate(110, 200), 0.70) == PARTLY      # [48, 62]: misses 70%, but within 20 points
    assert claims.rule_value(rate(10, 100), 0.70) == FAILS
    assert claims.rule_value(None, 0.70) == NOT_EVALUATED
    # a stated effect of 5-10 points (holds in [2.5, 20] when the interval excludes 0)
    assert claims.rule_effect(_d(80, 72, 100), 0.05, 0.10) == HOLDS            # 8 points, paired
    assert claims.rule_effect(_d(4, 7, 40, paired=False), 0.05, 0.10) == INCONCLUSIVE   # covers 0 and 5
    assert claims.rule_effect(_d(20, 80, 100), 0.05, 0.10) == FAILS            # far below
    assert claims.rule_effect(_d(90, 10, 100), 0.05, 0.10) == PARTLY           # the sign, much larger
    assert claims.rule_effect(_d(0, 0, 30), 0.05, 0.10) == NOT_EVALUABLE       # 0% vs 0%
    assert claims.rule_effect(None, 0.05, 0.10) == NOT_EVALUATED
    # stated from 0 ("0-5 points worse"): holds only when a larger drop is excluded
    assert claims.rule_effect(_d(500, 490, 1000), 0.0, 0.05) == HOLDS
    assert claims.rule_effect(_d(5, 4, 10, paired=False), 0.0, 0.05) == INCONCLUSIVE
    assert claims.rule_above(_d(30, 10, 100)) == HOLDS and claims.rule_above(_d(10, 30, 100)) == FAILS
    assert claims.rule_above(_d(7, 4, 40, paired=False)) == INCONCLUSIVE
    assert claims.combine([HOLDS, HOLDS]) == HOLDS and claims.combine([HOLDS, NOT_EVALUATED]) == PARTLY
    assert claims.combine([FAILS, FAILS]) == FAILS and claims.combine([HOLDS, FAILS]) == PARTLY
    assert claims.combine([FAILS, NOT_EVALUATED]) == FAILS and claims.combine([NOT_EVALUATED]) == NOT_EVALUATED
    assert claims.combine([HOLDS, INCONCLUSIVE]) == INCONCLUSIVE and claims.combine([FAILS, INCONCLUSIVE]) == FAILS
    assert claims.combine([NOT_EVALUABLE]) == NOT_EVALUABLE and claims.combine([FAILS, NOT_EVALUABLE]) == FAILS
    assert claims.relative_gain(0.5, 0.25) == pytest.approx(1.0) and claims.relative_gain(0.2, 0.0) == math.inf
    assert rate(1, 4).above(rate(0, 4)) is False and rate(90, 100).above(rate(10, 100))


def test_differences_are_paired_by_episode_and_intervals_match_newcombe():
    # Newcombe (1998), unpaired: 56/70 - 48/80 = 0.2, 95% interval [0.0524, 0.3339]
    assert stats.unpaired_interval(56, 70, 48, 80) == pytest.approx((0.0524, 0.3339), abs=1e-4)
    paired, unpaired = _d(80, 72, 100), _d(80, 72, 100, paired=False)
    assert paired.paired and not unpaired.paired and paired.diff == unpaired.diff == pytest.approx(0.08)
    assert paired.hi - paired.lo < (unpaired.hi - unpaired.lo) / 2        # the pairing narrows it
    assert paired.lo > 0 > unpaired.lo
    # 40 vs 40 episodes from 0% detect about 9.5 points at 80% power; 10 vs 10 about 33
    assert stats.detectable_difference(40, 40, 0.0) == pytest.approx(0.095, abs=1e-3)
    assert stats.detectable_difference(10, 10, 0.0) > 0.3


def test_a_small_difference_is_inconclusive_and_zero_against_zero_not_evaluable():
    """The issue's cases: FiLM 4/40 against concatenation 7/40 does not refute a 5-10 point drop
    (its interval covers 0 and the paper's drop); the L3 augmentation gain 4/40 against 1/40 does
    not confirm +400%; activities at 0/30 before and after fine-tuning cannot show a degradation."""
    rows = [r for s, ev in ((4, "abl_base"), (7, "abl_film_off")) for r in
            episodes(ev, "L1", "flap_open_oven", s, 40)]
    rows = [dict(r, seed=r["seed"] + (100 if r["eval"] == "abl_film_off" else 0)) for r in rows]  # not paired
    rows += [dict(r, seed=r["seed"] if r["eval"] == "mt_act" else 39 - r["seed"]) for s, ev in
             ((4, "mt_act"), (1, "mt_act_noaug")) for r in episodes(ev, "L3", LEVEL_TASK["L3"], s, 40)]
    rows += activity_episodes("mt_act_activities", lambda n: [0] * 5)
    rows += activity_episodes("plastic_activities", lambda n: [0] * 5)
    _, v = judge(rows)
    assert v["film"].verdict == INCONCLUSIVE
    assert {c.what: c.verdict for c in v["aug_relative_gain"].checks}["L3 relative gain ~ +400%"] == INCONCLUSIVE
    b = next(c for c in v["plasticity"].checks if c.what.startswith("(b)"))
    assert b.verdict == NOT_EVALUABLE and v["plasticity"].verdict != HOLDS
    # the power of each comparison stands beside the paper's effect
    film = v["film"].power[0]
    assert film["episodes"] == "40 vs 40" and film["paper"] == "5-10 points" and film["detectable"].endswith("points")


def test_aug_count_with_every_gain_negative_does_not_hold():
    rows = levels("abl_aug0", L1=(60, 100), L2=(50, 100)) + levels("abl_aug1", L1=(50, 100), L2=(45, 100))
    rows += levels("abl_base", L1=(30, 100), L2=(40, 100))   # 2 copies: less negative at L2 than at L1
    _, v = judge(rows)
    checks = {c.what: c.verdict for c in v["aug_count"].checks}
    assert checks["the gain is larger at L2 and L3 than at L1"] == NOT_EVALUABLE
    assert v["aug_count"].verdict == FAILS


def test_levels_are_compared_on_the_same_tasks():
    """L1 on many tasks against L2 on one: the growth of the gain reads L1 on the L2 task only."""
    rows = per_task("mt_act", "L1", {LEVEL_TASK["L2"]: 5}, 5) + per_task("mt_act_noaug", "L1", {LEVEL_TASK["L2"]: 4}, 1)
    rows += levels("mt_act", L2=(60, 100)) + levels("mt_act_noaug", L2=(30, 100))
    _, v = judge(rows)
    grow = next(c for c in v["aug_relative_gain"].checks if c.what.startswith("the gain grows"))
    # over all L1 tasks the gain is +400% (> L2's +100%: "does not hold"); on the L2 task alone +25%
    assert grow.detail.startswith("on 1 tasks") and grow.verdict != FAILS


def test_the_paper_count_of_the_universal_table_comes_from_the_reference_facts():
    _, v = judge(per_task("mt_act", "L1", {}, 8))
    entries = [p for t in PAPER["universal_per_task"].values() for p in t.values()]
    line = next(m for m in v["universal_table"].measured if "paper:" in m)
    assert f"paper: {sum(p >= 50 for p in entries)} of its {len(entries)} entries" in line and len(entries) == 28


def test_a_claim_whose_facts_lack_a_value_is_not_evaluated_not_typed_in():
    paper = {**PAPER, "claims": [{"id": "film", "text": "FiLM helps"}]}
    rows = levels("abl_base", L1=(80, 100)) + levels("abl_film_off", L1=(70, 100))
    df = pd.DataFrame(rows, columns=[*study.empty_rows().columns])
    (v,) = claims.judge_claims(study.study_tables(df, CONFIG, paper), CONFIG, paper, df)
    assert v.verdict == NOT_EVALUATED and "state no `drop_min`" in v.checks[0].detail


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
    assert "on 1 tasks" in v["aug_relative_gain"].checks[-1].detail  # L1 and L2 on the same task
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


def test_activities_at_zero_on_both_sides_are_not_ranked():
    """0% against 0% everywhere has no relative gain: no top 3 to name, so (b) is not evaluable
    (it read "does not hold" from ranking ties at zero)."""
    _, v = judge(per_task("mt_act", "L1", {}, 0) + per_task("mt_act_noaug", "L1", {}, 0))
    b = next(c for c in v["aug_every_activity"].checks if c.what.startswith("(b)"))
    assert b.verdict == NOT_EVALUABLE and v["aug_every_activity"].verdict == NOT_EVALUABLE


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
    verdicts = claims.judge_claims(tables, CONFIG, paper)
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
    beside = claims.paper_vs_ours(list(verdicts.values()))
    assert {"l4", "film", "chunk_size", "aug_relative_gain", "robustness"} <= set(beside["claim"])
    table = claims.claims_table(list(verdicts.values()))
    assert list(table["claim"]) == CLAIM_IDS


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
        ReportConfig(time_budget_min=-1)


def test_report_tables_the_budgets_and_flags_an_unequal_one(paper_like):
    tables, verdicts = paper_like
    params = {"budgets": {"main": {"samples": 800}},
              "runs": {"mt_act": {"policy": "mt_act", "budget": "main"}, "vil": {"policy": "vil", "budget": "main"}}}
    training = pd.DataFrame([{"run": r, "steps": s // 8, "epochs": 1, "samples": s, "epochs_seen": s / 1000,
                              "wall_s": 60.0, "best_val_loss": 0.1} for r, s in (("mt_act", 800), ("vil", 400))])
    text = report.render_report({**tables, "budgets": study.budget_table(params, training)},
                                list(verdicts.values()), CONFIG, "default")
    assert "## Training budgets" in text and "- `main`: samples held equal; **unequal**" in text
    assert re.search(r"\| main +\| vil +\| +\| samples +\| 800 +\| final +\| 400 +\| 0.40 +\| - +\| 50 +\| 1.0 +"
                     r"\| \*\*unequal\*\* +\|", text)
    equal = study.budget_table(params, training.assign(samples=800))
    assert "- `main`: samples held equal; equal" in report.render_report(
        {**tables, "budgets": equal}, list(verdicts.values()), CONFIG, "default")


def test_report_prints_the_power_of_every_comparison_and_the_verdicts_rule(paper_like):
    tables, verdicts = paper_like
    text = report.render_report(tables, list(verdicts.values()), CONFIG, "default")
    assert "### Power of every comparison" in text
    assert re.search(r"\| film +\| FiLM - concatenation +\| 200 vs 200 paired +\| \+7.5 points +\| [0-9.]+ points +"
                     r"\| 5-10 points +\|", text)
    assert text.count("**Power** (the smallest difference") == sum(bool(v.power) for v in verdicts.values())
    assert "**Verdict: holds.** _Rule: drop = success with FiLM minus success with concatenation" in text
    for v in claims.VERDICTS:                                     # the summary counts every kind of verdict
        assert f" {v}" in text.split("## How claims are judged")[0]
