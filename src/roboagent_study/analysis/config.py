"""The report's configuration: ``ReportConfig``, built from the ``report`` section of ``params.yaml``
(which evaluation plays which part of the study). ``study``, ``claims`` and ``report`` all read it;
it imports none of them, so the analysis package has no import circle.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..sim.tasks import TASKS
from .generations import MODES as GENERATION_MODES

#: Which main evaluation plays which method in the claims (``ReportConfig.roles``).
DEFAULT_ROLES = {"mt_act": "mt_act", "mt_act_noaug": "mt_act_noaug", "vil": "vil", "cacti": "cacti",
                 "rt1": "rt1", "bet": "bet", "universal": "mt_act"}
PLASTICITY_KEYS = ("finetuned", "single_task", "activities_before", "activities_after", "original_before",
                   "original_after", "new_task")
HEAT_SOUP_KEYS = ("single_task", "single_activity", "universal")
#: Sweeps beyond the paper (``ReportConfig`` field -> what the swept value is).
SWEEPS = {"training_time": "training samples seen", "data_size": "fraction of the training trajectories"}

#: The training-time sweep's key for a run's final weights: their minutes are the run's measured wall time.
FINAL = "final"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


@dataclass
class ReportConfig:
    """What the report compares: the ``report`` section of ``params.yaml``. Every value that
    names an evaluation is a folder of ``<out>/evaluation``.

    out: the results folder (``evaluation/``, ``training/``, ... inside; figures, tables and
        ``REPORT.md`` are written there).
    main: eval -> label of the main comparison (MT-ACT, MT-ACT without augmentation and the
        baselines), in the order the figures show them; evaluated at L1-L4.
    ablations: ablation -> {variant -> eval}. The claims read ``film`` (variants ``FiLM`` and
        ``concat``), ``chunk_size`` (chunk -> eval) and ``augmentations`` (copies -> eval).
    robustness: eval of the universal policy under conditions none / blocked_1..3 / perturbed.
    activities: eval of whole activities played by the universal policy.
    plasticity: ``finetuned`` and ``single_task`` (evals of the new task at L1-L3),
        ``original_before`` / ``original_after`` (evals of the 38 training tasks at L1 before and
        after fine-tuning, on the same episodes), ``activities_before`` / ``activities_after``
        (whole-activity evals before and after fine-tuning) and ``new_task`` (the task's name).
    heat_soup: ``single_task`` (one eval per Heat Soup task, each holding its own task),
        ``single_activity`` and ``universal`` (evals).
    hyperparameter_runs: training runs whose configuration is tabulated beside the paper's.
    training_time: training samples seen -> eval at L1 (snapshots of one run, ``snapshot_samples``):
        success against training compute (beyond the paper), in samples (the same on every
        machine) and in the run's measured minutes at that point; the key ``final`` stands for the
        run's last weights, at the run's samples.
    data_size: fraction of the training trajectories -> eval at L1: success against data size
        (beyond the paper).
    roles: role -> eval for the claims' named methods (default ``DEFAULT_ROLES``: each role is
        the eval of the same name); a role whose eval is absent makes its checks "not evaluated".
        ``mt_act`` is MT-ACT in the equal-budget comparisons (its weights at the main budget when it
        trains on past it, ``train_to``); ``universal`` is the final universal policy (the per-task
        table and the target), by default the same eval.
        Unknown roles are refused.
    target_success: the study's own goal for the universal policy (role ``universal``) at L1, a
        rate in (0, 1] (not a paper number): the report says whether its interval clears it and
        what the last doubling of training bought (``study.training_doublings``); None: no target.
    time_budget_min: the whole study's time budget at this scale (minutes), which the report
        holds the sum of the measured stages against; None: no budget.
    seeds: eval -> the evals of the same run's other training seeds (``runs.<run>.seeds``), on
        the same episodes: the report shows the spread over seeds beside the eval's intervals.
    generations: what the report does when its results are not one generation
        (``analysis.generations``): ``refuse`` (fail, listing the stale evaluations) or ``mark`` (an
        interim report: a banner lists them and every label of theirs reads "(stale)").
    stale: the evals marked stale (set by the report from ``analysis.generations``, not a param).
    videos_per_level: rollout GIFs kept in git (``<out>/videos``) per level of the universal
        policy's eval (role ``mt_act``), shown in REPORT.md and the evaluation notebook.
    videos_max_mb: the kept GIFs' size cap, all together (MB); they are downsized to fit it.
    """

    out: str = "results"
    main: dict[str, str] = field(default_factory=dict)
    ablations: dict[str, dict[str, str]] = field(default_factory=dict)
    robustness: str | None = None
    activities: str | None = None
    plasticity: dict[str, Any] = field(default_factory=dict)
    heat_soup: dict[str, Any] = field(default_factory=dict)
    hyperparameter_runs: list[str] = field(default_factory=list)
    training_time: dict[str, str] = field(default_factory=dict)
    data_size: dict[str, str] = field(default_factory=dict)
    roles: dict[str, str] = field(default_factory=lambda: dict(DEFAULT_ROLES))
    time_budget_min: float | None = None
    target_success: float | None = None
    seeds: dict[str, list[str]] = field(default_factory=dict)
    videos_per_level: int = 2
    videos_max_mb: float = 5.0
    generations: str = "refuse"
    stale: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.generations not in GENERATION_MODES:
            raise ValueError(f"report.generations must be one of {GENERATION_MODES}, got {self.generations!r}")
        self.stale = tuple(str(e) for e in self.stale)
        if isinstance(self.videos_per_level, bool) or not isinstance(self.videos_per_level, int) \
                or self.videos_per_level < 0:
            raise ValueError(f"report.videos_per_level must be an integer >= 0, got {self.videos_per_level!r}")
        if isinstance(self.videos_max_mb, bool) or not isinstance(self.videos_max_mb, (int, float)) \
                or self.videos_max_mb <= 0:
            raise ValueError(f"report.videos_max_mb must be a positive number of MB, got {self.videos_max_mb!r}")
        seeds = {}
        for ev, others in dict(self.seeds or {}).items():
            if isinstance(others, str) or not isinstance(others, Sequence) or not others:
                raise ValueError(f"report.seeds.{ev} must list the evals of the other seeds, got {others!r}")
            seeds[str(ev)] = [str(o) for o in others]
        self.seeds = seeds
        if self.time_budget_min is not None and (isinstance(self.time_budget_min, bool)
                                                 or not isinstance(self.time_budget_min, (int, float))
                                                 or self.time_budget_min <= 0):
            raise ValueError(f"report.time_budget_min must be a positive number of minutes or null, "
                             f"got {self.time_budget_min!r}")
        if self.target_success is not None and (isinstance(self.target_success, bool)
                                                or not isinstance(self.target_success, (int, float))
                                                or not 0 < self.target_success <= 1):
            raise ValueError(f"report.target_success must be a success rate in (0, 1] or null, "
                             f"got {self.target_success!r}")
        self.main = {str(k): str(v) for k, v in dict(self.main or {}).items()}
        abl = {}
        for name, variants in dict(self.ablations or {}).items():
            if not isinstance(variants, Mapping) or not variants:
                raise ValueError(f"report.ablations.{name} must map variant -> eval, got {variants!r}")
            abl[str(name)] = {str(k): str(v) for k, v in variants.items()}
        self.ablations = abl
        for name in SWEEPS:
            sweep = {str(k): str(v) for k, v in dict(getattr(self, name) or {}).items()}
            bad = [k for k in sweep if not _is_number(k) and not (name == "training_time" and k == FINAL)]
            if bad:
                raise ValueError(f"report.{name} maps numbers to evals; {bad} are not numbers")
            setattr(self, name, sweep)
        self.plasticity = dict(self.plasticity or {})
        bad = sorted(set(self.plasticity) - set(PLASTICITY_KEYS))
        if bad:
            raise ValueError(f"report.plasticity has unknown keys {bad}; valid: {list(PLASTICITY_KEYS)}")
        new_task = self.plasticity.get("new_task")
        if new_task is not None and new_task not in TASKS:
            raise ValueError(f"report.plasticity.new_task {new_task!r} is not a task of sim.tasks.TASKS")
        self.heat_soup = dict(self.heat_soup or {})
        bad = sorted(set(self.heat_soup) - set(HEAT_SOUP_KEYS))
        if bad:
            raise ValueError(f"report.heat_soup has unknown keys {bad}; valid: {list(HEAT_SOUP_KEYS)}")
        single = self.heat_soup.get("single_task") or []
        if isinstance(single, str):
            raise TypeError(f"report.heat_soup.single_task must be a list of evals, got {single!r}")
        self.heat_soup["single_task"] = [str(s) for s in single]
        if isinstance(self.hyperparameter_runs, str):
            raise TypeError(f"report.hyperparameter_runs must be a list, got {self.hyperparameter_runs!r}")
        self.hyperparameter_runs = [str(r) for r in self.hyperparameter_runs or []]
        roles = dict(DEFAULT_ROLES)
        given = {str(k): str(v) for k, v in dict(self.roles or {}).items()}
        bad = sorted(set(given) - set(DEFAULT_ROLES))
        if bad:
            raise ValueError(f"report.roles has unknown roles {bad}; valid: {sorted(DEFAULT_ROLES)}")
        roles.update(given)
        self.roles = roles

    @classmethod
    def from_dict(cls, section: Mapping[str, Any] | None) -> ReportConfig:
        section = dict(section or {})
        known = set(cls.__dataclass_fields__)
        bad = sorted(set(section) - known)
        if bad:
            raise ValueError(f"unknown key(s) {bad} in the report section; valid: {sorted(known)}")
        return cls(**section)

    def label(self, eval_name: str) -> str:
        """The figure label of an eval: its ``main`` label, else its name; "(stale)" if it is."""
        label = self.main.get(eval_name, eval_name)
        return f"{label} (stale)" if eval_name in self.stale else label

    def baselines(self) -> list[str]:
        """The main evals that are neither MT-ACT nor MT-ACT without augmentation."""
        ours = {self.roles["mt_act"], self.roles["mt_act_noaug"]}
        return [e for e in self.main if e not in ours]
