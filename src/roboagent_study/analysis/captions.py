"""The paragraph above each figure of the notebooks: what it shows, what the paper reported, and
what the simulation measured, every number filled in from the tables (never typed).

Each ``caption_*`` takes the table its figure draws (``analysis.study``) and the paper's facts
(``reference.paper_numbers()``) and returns Markdown. A table with nothing in it gives a
paragraph that says so (with its count of episodes, 0), never an error.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import pandas as pd

from ..sim.tasks import ACTIVITY_TITLES
from .claims import rate_of
from .figures import paragraph as _paragraph
from .study import ANY_DISTURBANCE, GEN_LEVELS, LEVELS

NONE_YET = "not evaluated here (0 episodes)"


def claim_text(paper: Mapping[str, Any], claim_id: str) -> str:
    """The paper's statement of a claim (``paper_numbers.yaml`` ``claims``)."""
    for c in paper.get("claims") or []:
        if c["id"] == claim_id:
            return str(c["text"]).strip()
    raise KeyError(f"no claim {claim_id!r} in paper_numbers.yaml; have {[c['id'] for c in paper.get('claims', [])]}")


def _rate(table: pd.DataFrame, **where: Any) -> str:
    r = rate_of(table, **where)
    return str(r) if r is not None else NONE_YET


def _per(table: pd.DataFrame, key: str, labels: Mapping[str, str], **where: Any) -> str:
    """``label rate; label rate`` for every value of ``key`` in ``table`` (in its order)."""
    if table is None or table.empty:
        return NONE_YET
    parts = [f"{labels.get(v, v)} {_rate(table, **{key: v}, **where)}" for v in pd.unique(table[key])]
    return "; ".join(parts) if parts else NONE_YET


def _labels(table: pd.DataFrame, key: str = "eval") -> dict:
    return dict(zip(table[key], table["label"])) if "label" in table and len(table) else {}


def _episodes(table: pd.DataFrame) -> int:
    return int(table["n"].sum()) if table is not None and len(table) and "n" in table else 0


# --------------------------------------------------------------------------------------
# 03 training
def caption_training_curves(training: pd.DataFrame, paper: Mapping[str, Any]) -> str:
    """``training``: ``study.training_times``."""
    hp = (paper.get("hyperparameters") or {}).get("mt_act") or {}
    said = f"MT-ACT is trained {hp.get('epochs', '?')} epochs at batch size {hp.get('batch_size', '?')}; " \
           f"compute: {hp.get('compute', 'not stated')}."
    if training.empty:
        return _paragraph("Training curves", "Training and validation loss of every run.", said,
                          "no run has written a curve yet (0 runs).")
    spans = []
    for col, what, scale, fmt in (("samples", "training samples", 1, ".0f"), ("epochs_seen", "epochs", 1, ".2f"),
                                  ("steps", "optimiser steps", 1, ".0f"), ("wall_s", "minutes", 1 / 60, ".1f")):
        x = training[col].astype(float).dropna() * scale
        if len(x):
            spans.append(f"{x.min():{fmt}}-{x.max():{fmt}} {what}")
    ours = f"{len(training)} runs, each: " + ", ".join(spans) + "."
    best = training.set_index("run")["best_val_loss"]
    if "mt_act" in best.index and math.isfinite(best["mt_act"]):
        ours += f" MT-ACT's lowest validation loss is {best['mt_act']:.4f}."
    return _paragraph("Training curves", "Training loss (lines) and validation loss (points, once an epoch) of "
                      "every run against the training samples it has seen (optimiser step x batch size).", said, ours)


def caption_budgets(budgets: pd.DataFrame) -> str:
    """``budgets``: ``study.budget_table``."""
    groups = budgets["group"].nunique() if len(budgets) else 0
    unequal = int(budgets["unequal"].astype(bool).sum()) if len(budgets) else 0
    return _paragraph("Training budgets", "Every run of a comparison group trains the same number of samples "
                      "(or epochs, or minutes), so methods are compared at equal training.",
                      "every method is trained the same number of epochs.",
                      f"{len(budgets)} runs in {groups} budget groups; {unequal} runs flagged unequal.")


def caption_training_time(table: pd.DataFrame, paper: Mapping[str, Any]) -> str:
    """``table``: ``study.sweep_table(..., "training_time")``."""
    epochs = ((paper.get("hyperparameters") or {}).get("mt_act") or {}).get("epochs", "?")
    if table.empty:
        ours = NONE_YET
    else:
        ours = "; ".join(f"{r.value:,.0f} samples ({r.minutes:.1f} min) {_rate(table, eval=r.eval)}"
                         for r in table.itertuples())
    return _paragraph("Success against training time", "L1 success of the universal policy's weights at "
                      "several points of its training, by samples seen (and the minutes they took here; "
                      "beyond the paper), with the 95% Wilson interval as a band.",
                      f"only the final weights are evaluated, after {epochs} epochs.", ours)


def caption_training_doublings(table: pd.DataFrame) -> str:
    """``table``: ``study.training_doublings``."""
    if table.empty:
        ours = NONE_YET
    else:
        ours = "; ".join(f"{r.from_samples:,.0f} -> {r.to_samples:,.0f} samples, {r.from_min:.1f} -> "
                         f"{r.to_min:.1f} min (x{r.ratio:.1f}): {100 * r.from_rate:.1f}% -> "
                         f"{100 * r.to_rate:.1f}%, {100 * r.gain:+.1f} points [{100 * r.ci_low:+.1f}, "
                         f"{100 * r.ci_high:+.1f}] on {r.episodes} episodes" for r in table.itertuples())
    return _paragraph("What more training bought", "The change of L1 success between consecutive points of "
                      "the training-time sweep, paired on the episodes both evaluated (Newcombe's 95% "
                      "interval); the last step is the measured basis for what the next doubling of "
                      "compute would buy.", "the paper trains every policy to 2,000 epochs and does not "
                      "report success against compute.", ours + ".")


# --------------------------------------------------------------------------------------
# 04 evaluation
def caption_l1(main: pd.DataFrame, paper: Mapping[str, Any]) -> str:
    """``main``: ``study.main_by_level``."""
    return _paragraph("L1: MT-ACT and the baselines", "Success of each method at L1 (new object poses and "
                      "lighting), 95% Wilson intervals.", claim_text(paper, "l1_ranking"),
                      _per(main, "eval", _labels(main), level="L1") + ".")


def caption_levels(main: pd.DataFrame, paper: Mapping[str, Any]) -> str:
    levels = [lv for lv in GEN_LEVELS if len(main) and lv in set(main["level"])]
    ours = " ".join(f"{lv}: {_per(main[main['level'] == lv], 'eval', _labels(main), level=lv)}." for lv in levels)
    return _paragraph("Generalization levels L1-L3", "Each method at L1, L2 (new backgrounds and distractors) "
                      "and L3 (held-out tasks).", claim_text(paper, "outperform_unseen"), ours or NONE_YET + ".")


def caption_l4(main: pd.DataFrame, paper: Mapping[str, Any]) -> str:
    t = main[main["level"] == "L4"] if len(main) else main
    return _paragraph("L4: a new kitchen", "Each method in the unseen kitchen (its 3 tasks pooled).",
                      claim_text(paper, "l4"), (_per(t, "eval", _labels(main), level="L4") if len(t) else NONE_YET)
                      + ".")


def caption_activities(table: pd.DataFrame, paper: Mapping[str, Any], mt_act: str = "mt_act",
                       noaug: str = "mt_act_noaug") -> str:
    """``table``: ``study.activity_by_level``; ``mt_act`` / ``noaug``: the evals of MT-ACT with and
    without augmentation (``ReportConfig.roles``)."""
    both = table[table["eval"].isin([mt_act, noaug])] if len(table) else table
    pairs = both.pivot_table(index=["activity", "level"], columns="eval", values="success_rate") if len(both) else None
    if pairs is None or not {mt_act, noaug} <= set(pairs.columns):
        ours = f"{table['activity'].nunique() if len(table) else 0} activities evaluated; MT-ACT with and " \
               f"without augmentation {NONE_YET}."
    else:
        pairs = pairs.dropna()
        better = int((pairs[mt_act] > pairs[noaug]).sum())
        ours = (f"MT-ACT with augmentation is above MT-ACT without in {better} of {len(pairs)} (activity, level) "
                f"pairs, over {_episodes(both)} task episodes.")
    return _paragraph("Per activity", "Each method's success over the tasks of each activity at L1-L3.",
                      claim_text(paper, "aug_every_activity"), ours)


def caption_skills(table: pd.DataFrame) -> str:
    """``table``: ``study.skill_by_level``."""
    t = table[table["level"] == "L1"] if len(table) else table
    if t.empty:
        ours = NONE_YET
    else:
        first = t.iloc[0]["eval"]
        mine = t[t["eval"] == first].sort_values("success_rate")
        ours = (f"{t['skill'].nunique()} skills at L1; {first}'s lowest is {mine.iloc[0]['skill']} "
                f"{_rate(mine, skill=mine.iloc[0]['skill'])}, its highest {mine.iloc[-1]['skill']} "
                f"{_rate(mine, skill=mine.iloc[-1]['skill'])}.")
    return _paragraph("Per skill", "Each method's L1 success pooled over the tasks of each skill.",
                      "no per-skill figure (the paper reports per task and per activity).", ours)


def caption_universal(table: pd.DataFrame, paper: Mapping[str, Any]) -> str:
    """``table``: ``study.universal_per_task``."""
    t = table[table["n"] > 0] if len(table) else table
    if t.empty:
        ours = NONE_YET
    else:
        low = t.sort_values("success_rate").iloc[0]
        ours = (f"{len(t)} activity tasks evaluated, {_episodes(t)} episodes, mean success "
                f"{100 * t['success_rate'].mean():.0f}%; the lowest is {low['task']} "
                f"({100 * low['success_rate']:.0f}% of {int(low['n'])}).")
    return _paragraph("Universal policy per task", "The universal policy's L1 success on every task of every "
                      "activity (bars) beside the paper's per-task table (ticks).",
                      claim_text(paper, "universal_table"), ours)


def caption_robustness(table: pd.DataFrame, paper: Mapping[str, Any]) -> str:
    """``table``: ``study.robustness_table``."""
    ours = (f"no disturbance {_rate(table, condition='none')}; blocked or perturbed, pooled: "
            f"{_rate(table, condition=ANY_DISTURBANCE)}.") if len(table) else NONE_YET
    return _paragraph("Robustness", "The universal policy with one, two or three camera views blocked (black) "
                      "and with the scene perturbed during the episode.", claim_text(paper, "robustness"), ours)


def caption_whole_activities(table: pd.DataFrame) -> str:
    """``table``: ``study.whole_activities``."""
    t = table[table["condition"] == "none"] if len(table) else table
    if t.empty:
        ours = NONE_YET
    else:
        ours = " ".join(f"`{ev}` ({e['level'].iloc[0]}): " + "; ".join(
            f"{ACTIVITY_TITLES.get(r.activity, r.activity)} {100 * r.success_rate:.0f}% of {int(r.n)} "
            f"(progress {100 * r.progress:.0f}%)" for r in e.itertuples()) + "."
            for ev, e in t.groupby("eval", sort=False))
    return _paragraph("Whole activities", "Each activity played in one episode, task after task: full success "
                      "(bars) and progress, the mean share of its tasks done (diamonds).",
                      "tasks are evaluated one at a time; no whole-activity episodes.", ours)


def caption_rollout(video: str | None, level: str, frames: int, success: bool | None) -> str:
    """``video``: the kept GIF's name (None: no rollout was recorded)."""
    shows = "Frames of one recorded evaluation episode, the four views the policy received side by side."
    if video is None:
        return _paragraph("A rollout", shows, "rollout videos on the project page.",
                          "no rollout was recorded (0 videos kept).")
    outcome = {True: "succeeds", False: "fails", None: "ends"}[success]
    return _paragraph(f"A rollout at {level}", shows, "rollout videos on the project page.",
                      f"`{video}`: {frames} frames (as kept: a downsized GIF may skip frames); the episode {outcome}.")


# --------------------------------------------------------------------------------------
# 05 ablations
ABLATION_CLAIMS = {"film": "film", "chunk_size": "chunk_size", "augmentations": "aug_count"}


def caption_ablations(table: pd.DataFrame, paper: Mapping[str, Any]) -> str:
    """``table``: ``study.ablation_table``."""
    lines = []
    names = list(pd.unique(table["ablation"])) if len(table) else list(ABLATION_CLAIMS)
    for name in names:
        t = table[table["ablation"] == name] if len(table) else table
        levels = [lv for lv in LEVELS if len(t) and lv in set(t["level"])]
        ours = " ".join(f"{lv}: " + "; ".join(f"{v} {_rate(t, variant=v, level=lv)}" for v in pd.unique(t["variant"]))
                        + "." for lv in levels) or NONE_YET + "."
        said = claim_text(paper, ABLATION_CLAIMS[name]) if name in ABLATION_CLAIMS else "no such ablation."
        lines.append(f"- `{name}`. *Paper:* {said} *Simulation:* {ours}")
    return ("**Ablations.** One panel per ablation, each variant at every level it was evaluated at (same "
            "training budget, same episodes).\n\n" + "\n".join(lines))


def caption_data_size(table: pd.DataFrame) -> str:
    ours = "; ".join(f"{r.value:g} of the trajectories {_rate(table, eval=r.eval)}" for r in table.itertuples()) \
        if len(table) else NONE_YET
    return _paragraph("Success against data size", "L1 success when trained on a fraction of the "
                      "trajectories (beyond the paper).", "no data-size sweep.", ours + ".")


# --------------------------------------------------------------------------------------
# 06 plasticity
def caption_plasticity_new_task(table: pd.DataFrame, paper: Mapping[str, Any]) -> str:
    """``table``: ``study.plasticity_new_task``."""
    ours = " ".join(f"{lv}: {_per(table[table['level'] == lv], 'policy', _labels(table, 'policy'), level=lv)}."
                    for lv in GEN_LEVELS if len(table) and lv in set(table["level"]))
    task = table["task"].iloc[0] if len(table) else "the new task"
    return _paragraph("Plasticity: the new task", f"{task} at L1-L3: the universal policy fine-tuned on it "
                      "beside a single-task policy trained on its data only.", claim_text(paper, "plasticity"),
                      ours or NONE_YET + ".")


def caption_plasticity_original(table: pd.DataFrame) -> str:
    """``table``: ``study.plasticity_original``."""
    ours = " ".join(f"{lv}: before {_rate(table, when='before', level=lv)}, after "
                    f"{_rate(table, when='after', level=lv)}." for lv in LEVELS
                    if len(table) and lv in set(table["level"]))
    return _paragraph("Plasticity: the original tasks", "The universal policy on its training tasks before and "
                      "after fine-tuning on the new task, on the same episodes.",
                      "the original tasks are not significantly degraded by the fine-tuning.", ours or NONE_YET + ".")


def caption_plasticity_activities(table: pd.DataFrame) -> str:
    """``table``: ``study.plasticity_activities``."""
    if table.empty:
        ours = NONE_YET + "."
    else:
        ours = " ".join(f"{w}: {int(t['successes'].sum())}/{int(t['n'].sum())} whole activities, mean progress "
                        f"{100 * t['progress'].mean():.0f}%." for w, t in table.groupby("when", sort=False))
    return _paragraph("Plasticity: the activities", "The six activities played whole before and after "
                      "fine-tuning: full success (bars) and progress (diamonds).",
                      "the six activities are not significantly degraded.", ours)


def caption_heat_soup(table: pd.DataFrame, paper: Mapping[str, Any]) -> str:
    """``table``: ``study.heat_soup_table``."""
    if table.empty:
        ours = NONE_YET + "."
    else:
        ours = " ".join(f"{task}: " + "; ".join(f"{r.label} {_rate(t, policy=r.policy)}" for r in t.itertuples())
                        + "." for task, t in table.groupby("task", sort=False))
    return _paragraph("Heat Soup: single-task vs multi-task", "Each Heat Soup task at L1 with a single-task "
                      "policy, the policy of the activity alone and the universal policy.",
                      claim_text(paper, "single_vs_multi"), ours)


# --------------------------------------------------------------------------------------
# 07 report
def caption_claims(claims: pd.DataFrame) -> str:
    """``claims``: ``claims.claims_table``."""
    counts = claims["verdict"].value_counts() if len(claims) else pd.Series(dtype=int)
    return _paragraph("Claims and their verdicts", "Every claim of the paper judged from the episode rows by the "
                      "rules in REPORT.md.", f"{len(claims)} claims (reference/paper_numbers.yaml).",
                      ", ".join(f"{int(n)} {v}" for v, n in counts.items()) + "." if len(counts) else "0 claims.")


def caption_run_times(table: pd.DataFrame, budget_min: float | None, paper: Mapping[str, Any]) -> str:
    """``table``: ``study.stage_times``."""
    compute = ((paper.get("hyperparameters") or {}).get("mt_act") or {}).get("compute", "not stated")
    total = float(table.loc[table["stage"] == "total", "seconds"].sum()) / 60 if len(table) else 0.0
    stages = int((table["stage"] != "total").sum()) if len(table) else 0
    budget = f"; the budget at this scale is {budget_min:g} minutes" if budget_min else ""
    return _paragraph("Run time per stage", "Wall time of every measured stage.",
                      f"MT-ACT's training compute: {compute}.",
                      f"{stages} measured stages took {total:.1f} minutes in all{budget}.")

