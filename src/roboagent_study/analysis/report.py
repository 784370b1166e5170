"""REPORT.md: the study's tables, every claim's verdict (``analysis.claims``) with its rule, the
paper's numbers beside ours, the power of each comparison, the training budgets, and the run
time per stage. ``ReportConfig`` (the ``report`` section of ``params.yaml``) says which
evaluation plays which part.
"""

from __future__ import annotations

import os
import platform
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import pandas as pd

from ..evaluation.results import write_text_atomic
from ..sim.tasks import TASKS
from .claims import GENERAL_RULES, NOT_EVALUATED, VERDICTS, Verdict, fmt, paper_vs_ours, power_table, rate_of
from .generations import MODES as GENERATION_MODES
from .stats import Rate
from .study import DEFAULT_ROLES, FINAL, HEAT_SOUP_KEYS, PLASTICITY_KEYS, SWEEPS


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# --------------------------------------------------------------------------------------
# configuration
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
    training_time: minutes of training -> eval at L1 (snapshots of one run): success against
        training time (beyond the paper); the key ``final`` stands for the run's last weights, at
        the run's measured minutes.
    data_size: fraction of the training trajectories -> eval at L1: success against data size
        (beyond the paper).
    roles: role -> eval for the claims' named methods (default ``DEFAULT_ROLES``: each role is
        the eval of the same name); a role whose eval is absent makes its checks "not evaluated".
    target_success: the study's own goal for the universal policy (role ``mt_act``) at L1, a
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
        roles.update({str(k): str(v) for k, v in dict(self.roles or {}).items()})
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



# --------------------------------------------------------------------------------------
# REPORT.md
def versions() -> dict[str, str]:
    """Python and the versions of the packages the results depend on (without importing them)."""
    out = {"python": platform.python_version()}
    for pkg in ("torch", "mujoco", "numpy", "pandas"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _md(df: pd.DataFrame) -> str:
    if df is None or df.empty:
        return f"_{NOT_EVALUATED}_\n"
    return df.to_markdown(index=False, disable_numparse=True) + "\n"


def _rate_cells(table: pd.DataFrame) -> list[str]:
    return [fmt(Rate(int(r.n), int(r.successes), float(r.success_rate), float(r.ci_low), float(r.ci_high)))
            if r.n else NOT_EVALUATED for r in table.itertuples()]


def _main_grid(main: pd.DataFrame, cfg: ReportConfig, seeds: pd.DataFrame | None = None) -> pd.DataFrame:
    """The main comparison by level; where a method has several training seeds, their spread
    stands beside the interval (``study.seed_table``)."""
    recs = []
    for ev, label in cfg.main.items():
        rec = {"method": label, "eval": ev}
        for lv in ("L1", "L2", "L3", "L4"):
            rec[lv] = fmt(rate_of(main, eval=ev, level=lv))
            spread = _spread(seeds, ev, lv)
            if spread:
                rec[lv] += f"; seeds {spread}"
        recs.append(rec)
    return pd.DataFrame(recs)


def _spread(seeds: pd.DataFrame | None, ev: str, level: str) -> str:
    if seeds is None or seeds.empty:
        return ""
    sub = seeds[(seeds["eval"] == ev) & (seeds["level"] == level)]
    return str(sub["spread"].iloc[0]) if len(sub) else ""


def _universal_md(table: pd.DataFrame) -> pd.DataFrame:
    if table.empty:
        return table
    paper_in = table["paper_in_ci"].map({True: "yes", False: "no"}).fillna("-")
    return pd.DataFrame({"activity": table["title"], "paper task": table["paper_name"], "our task": table["task"],
                         "paper": [f"{100 * p:.0f}%" for p in table["paper_success"]], "ours (L1)": _rate_cells(table),
                         "paper in our interval": paper_in})


def _ablation_md(table: pd.DataFrame) -> pd.DataFrame:
    if table.empty:
        return table
    return pd.DataFrame({"ablation": table["ablation"], "variant": table["variant"], "eval": table["eval"],
                         "level": table["level"], "tasks": table["tasks"].astype(int).astype(str),
                         "success": _rate_cells(table)})


def _sweep_md(table: pd.DataFrame | None, what: str) -> pd.DataFrame:
    if table is None or table.empty:
        return pd.DataFrame()
    return pd.DataFrame({what: [f"{v:g}" for v in table["value"]], "eval": table["eval"],
                         "tasks": table["tasks"].astype(int).astype(str), "success": _rate_cells(table)})


def _whole_md(table: pd.DataFrame | None) -> pd.DataFrame:
    if table is None or table.empty:
        return pd.DataFrame()
    return pd.DataFrame({"eval": table["eval"], "level": table["level"], "condition": table["condition"],
                         "activity": table["title"], "full success": _rate_cells(table),
                         "progress": [f"{100 * p:.0f}%" for p in table["progress"]]})


def _run_times_md(table: pd.DataFrame) -> pd.DataFrame:
    if table is None or table.empty:
        return pd.DataFrame()
    return table.assign(seconds=table["seconds"].map(lambda s: f"{s:,.0f}"),
                        hours=table["seconds"].map(lambda s: f"{s / 3600:.2f}"))


def _budget_lines(table: pd.DataFrame | None, budget_min: float | None) -> list[str]:
    """A sentence holding the sum of the measured stages against the scale's time budget."""
    if table is None or table.empty or budget_min is None:
        return []
    total_min = float(table["seconds"].iloc[-1]) / 60
    verdict = "within" if total_min <= budget_min else f"over, by {total_min - budget_min:.0f} min"
    return [(f"The measured stages add up to {total_min:.0f} min against this scale's budget of "
             f"{budget_min:.0f} min for the whole study: **{verdict}**. The sum leaves out what no stage "
             "records (process start-up, DVC's hashing and the stages whose time is not logged)."), ""]


def target_lines(main: pd.DataFrame | None, doublings: pd.DataFrame | None, cfg: ReportConfig,
                 level: str = "L1") -> list[str]:
    """REPORT.md's section on the universal policy against ``cfg.target_success``: met when the
    whole 95% interval is at or above it, not met when it is below, else inconclusive; then
    what the last step of the training-time sweep bought, the measured basis for the next."""
    if cfg.target_success is None:
        return []
    target, ev = float(cfg.target_success), cfg.roles["mt_act"]
    L = ["## The universal policy against the study's target", ""]
    row = main[(main["eval"] == ev) & (main["level"] == level)] if main is not None and len(main) else pd.DataFrame()
    if row.empty or not int(row.iloc[0]["n"]):
        return [*L, f"_{NOT_EVALUATED}_: no {level} episodes of `{ev}`.", ""]
    r = row.iloc[0]
    rate = Rate(int(r["n"]), int(r["successes"]), float(r["success_rate"]), float(r["ci_low"]), float(r["ci_high"]))
    verdict = "met" if rate.lo >= target else "not met" if rate.hi < target else "inconclusive"
    why = {"met": "the whole interval is at or above it", "not met": "the whole interval is below it",
           "inconclusive": "the interval contains it"}[verdict]
    L += [f"`{ev}` at {level}: {fmt(rate)} against the target of {100 * target:.0f}% (the study's goal, not the "
          f"paper's number): **{verdict}** ({why}).", ""]
    if doublings is None or doublings.empty:
        return [*L, "No training-time sweep was evaluated: what more compute would buy is not measured.", ""]
    d = doublings.iloc[-1]
    L += [f"The last step of the training-time sweep, {d['from_min']:.1f} -> {d['to_min']:.1f} minutes "
          f"(x{d['ratio']:.1f} the compute), changed {level} success by {100 * d['gain']:+.1f} points "
          f"[{100 * d['ci_low']:+.1f}, {100 * d['ci_high']:+.1f}] on the {int(d['episodes'])} episodes both "
          f"evaluated ({100 * d['from_rate']:.1f}% -> {100 * d['to_rate']:.1f}%). That is the measured basis for "
          "what the next doubling of training would buy; success against training time is in the table "
          "\"Success against training time\" below.", ""]
    return L


def _first_sentence(rule: str) -> str:
    return rule.split(". ")[0].rstrip(".") + "."


def _budget_section(table: pd.DataFrame | None) -> list[str]:
    """The training budgets: each run's samples, epochs, steps and wall time by comparison group,
    the measure held equal, and a flag where a group's runs did not get the same budget."""
    if table is None or table.empty:
        return []
    L = ["## Training budgets", "",
         ("Every run of a comparison group trains under one budget (params.yaml `budgets`, by the measure named "
          "there); `samples` are training samples seen, `epochs` frame-epochs (samples / training samples) and "
          "`trajectory epochs` samples / training trajectories, the epochs the paper counts (its release draws one "
          "timestep per trajectory; the paper trains 2,000). A run that trains on past its budget is counted at its "
          "`budget.pt`, the weights the comparisons evaluate. A group whose runs "
          "differ by more than 2% in the measure held equal is flagged **unequal**: its comparisons then measure "
          "compute as well as the methods."), ""]
    for group, sub in table.groupby("group", sort=False):
        if group == "(none)":
            L += [f"- no budget: {', '.join(sub['run'])}, compared in {', '.join(sorted(set(sub['compared_in'])))}: "
                  "**unequal**"]
            continue
        flag = "**unequal**" if bool(sub["unequal"].any()) else "equal"
        L += [f"- `{group}`: {sub['measure'].iloc[0]} held equal; {flag}"]
    def count(x):
        return f"{x:,.0f}" if pd.notna(x) else "-"

    traj = table["trajectory_epochs"] if "trajectory_epochs" in table else pd.Series(float("nan"), index=table.index)
    shown = table.assign(epochs=table["epochs"].map(lambda x: f"{x:.2f}" if pd.notna(x) else "-"),
                         **{"trajectory epochs": traj.map(lambda x: f"{x:.1f}" if pd.notna(x) else "-")},
                         minutes=table["wall_s"].map(lambda x: f"{x / 60:.1f}" if pd.notna(x) else "-"),
                         samples=table["samples"].map(count), steps=table["steps"].map(count),
                         unequal=table["unequal"].map({True: "**unequal**", False: ""}))
    if "checkpoint" not in shown:
        shown["checkpoint"] = "final"
    cols = ["group", "run", "compared_in", "measure", "budget", "checkpoint", "samples", "epochs", "trajectory epochs",
            "steps", "minutes", "unequal"]
    return [*L, "", _md(shown[cols].astype(str)), ""]


def render_report(tables: Mapping[str, pd.DataFrame], verdicts: Sequence[Verdict], cfg: ReportConfig, scale: str,
                  figures: Mapping[str, str] | None = None, generated: str | None = None,
                  package_versions: Mapping[str, str] | None = None, protocol: Sequence[str] = (),
                  videos: Sequence[str] = (), banner: str = "") -> str:
    """REPORT.md's text. ``tables``: ``study.study_tables`` plus, where available,
    ``hyperparameters`` and ``run_times``; ``figures``: name -> path relative to the report;
    ``protocol``: Markdown sections on what the tasks and levels measure (``analysis.protocol``),
    placed before the claims; ``videos``: rollout GIFs, paths relative to the report; ``banner``:
    Markdown put first (``Generations.markdown``: mixed results)."""
    generated = generated or datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    vers = dict(package_versions or versions())
    counts = pd.Series([v.verdict for v in verdicts]).value_counts() if verdicts else pd.Series(dtype=int)
    L = ["# RoboAgent / MT-ACT in simulation: the study report", "", *([banner] if banner else []),
         f"Generated {generated} at scale `{scale}`; " + ", ".join(f"{k} {v}" for k, v in vers.items()) + ".", "",
         "Every number below is computed from the saved per-episode rows (`evaluation/<eval>/episodes.csv`); a "
         "success rate is written `rate [95% Wilson interval] (successes/episodes)`. Claims: "
         + ", ".join(f"{counts.get(v, 0)} {v}" for v in VERDICTS) + ".", "",
         "## How claims are judged", "", *[f"- {r}" for r in GENERAL_RULES], "",
         "## Evaluations", "", _md(tables.get("evaluations")), *protocol,
         "## Claims", "", _md(pd.DataFrame([{"claim": v.claim, "verdict": f"**{v.verdict}**", "paper": v.text}
                                            for v in verdicts]))]
    for v in verdicts:
        L += [f"### `{v.claim}`: {v.verdict}", "", f"> {v.text}", "", f"**Rule.** {v.rule}", ""]
        if v.measured:
            L += ["**Measured.**", "", *[f"- {m}" for m in v.measured], ""]
        if v.checks:
            L += ["**Parts.**", "", *[f"- {c.what}: **{c.verdict}**"
                                      + (f" ({c.detail})" if c.detail and c.verdict != NOT_EVALUATED else "")
                                      for c in v.checks], ""]
        if v.power:
            L += ["**Power** (the smallest difference these episodes detect, 80% power, alpha 0.05).", "",
                  _md(pd.DataFrame(v.power))]
        L += [f"**Verdict: {v.verdict}.** _Rule: {_first_sentence(v.rule)}_", ""]
    L += ["## The paper's numbers beside ours", "", "### Numbers stated in the claims", "",
          _md(paper_vs_ours(verdicts)),
          "### Power of every comparison", "",
          ("Where a verdict is inconclusive, a detectable difference larger than the paper's effect means the "
           "episodes are too few to tell, not that there is no effect."), "", _md(power_table(verdicts)),
          "### Main comparison by level", "", _md(_main_grid(tables["main_by_level"], cfg, tables.get("seeds"))),
          "### Universal policy per task (the paper's table of the universal policy's results per task)", "",
          ("Our task names are matched to the paper's by their position in the activity; a task shared by two "
           "activities is evaluated once, so it has one number in both."), "",
          _md(_universal_md(tables["universal_per_task"])),
          "### Ablations", "", _md(_ablation_md(tables["ablations"]))]
    L += target_lines(tables.get("main_by_level"), tables.get("training_doublings"), cfg)
    L += ["## Beyond the paper", "",
          "### Whole activities played in one episode", "", _md(_whole_md(tables.get("whole_activities"))),
          "### Success against training time (L1)", "", _md(_sweep_md(tables.get("training_time"), "minutes")),
          "### Success against data size (L1)", "", _md(_sweep_md(tables.get("data_size"), "fraction"))]
    hp = tables.get("hyperparameters")
    if hp is not None:
        paper_rows = hp[(hp["paper"] != "") | (hp["ours"] == "not configured")] if len(hp) else hp
        L += ["### Hyper-parameters (the paper's tables beside ours as used)", "",
              "Only the paper's rows; every other setting is in `tables/hyperparameters.csv`.", "", _md(paper_rows)]
    search = tables.get("search")
    if search is not None and len(search):
        L += ["### Hyper-parameter searches (by validation loss, as the paper chose RT-1's and BeT's)", "",
              ("Each grid point is trained the same short fixed number of steps on the same data; `best` has the "
               "lowest validation loss, `used` is what the study's run trains with. Validation losses of "
               "different action sizes are not on one scale (a cross-entropy over more bins starts higher); "
               "the paper compared them all the same."), "", _md(search)]
    if figures:
        L += ["## Figures", ""]
        for name, path in figures.items():
            L += [f"### {name}", "", f"![{name}]({path})", ""]
    if videos:
        L += ["## Rollout videos", "", "A few recorded evaluation episodes of the universal policy (the four views "
              "it received; the outcome on the last frames).", ""]
        L += [f"![{Path(v).stem}]({v})" for v in videos] + [""]
    L += [*_budget_section(tables.get("budgets")),
          "## Run time per stage", "", _md(_run_times_md(tables.get("run_times"))),
          *_budget_lines(tables.get("run_times"), cfg.time_budget_min),
          "## Deviations from the paper", "",
          ("- Held-out (L3) tasks belong to no activity here, so an activity's L3 success averages the held-out "
           "tasks of the skills the activity uses."),
          ("- Whole-activity episodes (`whole_activities`) go beyond the paper, which evaluates tasks one at a "
           "time."), ""]
    return "\n".join(L)


def write_report(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file renamed into place."""
    return write_text_atomic(path, text)
