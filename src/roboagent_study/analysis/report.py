"""REPORT.md: the study's tables, every claim's verdict (``analysis.claims``) with its rule, the
paper's numbers beside ours, the power of each comparison, the training budgets, and the run
time per stage. ``config.ReportConfig`` (the ``report`` section of ``params.yaml``) says which
evaluation plays which part.
"""

from __future__ import annotations

import os
import platform
from collections.abc import Mapping, Sequence
from importlib import metadata
from pathlib import Path

import pandas as pd

from ..evaluation.results import write_text_atomic
from .config import ReportConfig
from .claims import GENERAL_RULES, NOT_EVALUATED, VERDICTS, Verdict, fmt, paper_vs_ours, power_table, rate_of
from .stats import Rate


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
    out = {what: [f"{v:,.0f}" if v >= 100 else f"{v:g}" for v in table["value"]]}
    if "minutes" in table and table["minutes"].notna().any():
        out["minutes"] = [f"{m:.1f}" for m in table["minutes"]]
    return pd.DataFrame({**out, "eval": table["eval"], "tasks": table["tasks"].astype(int).astype(str),
                         "success": _rate_cells(table)})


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
    target, ev = float(cfg.target_success), cfg.roles["universal"]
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
    L += [f"The last step of the training sweep, {d['from_samples']:,.0f} -> {d['to_samples']:,.0f} samples "
          f"({d['from_min']:.1f} -> {d['to_min']:.1f} minutes, x{d['ratio']:.1f} the compute), changed {level} success by {100 * d['gain']:+.1f} points "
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
    # No clock time unless a caller passes one: the report is a function of the result files (a
    # re-run of the same results writes the same bytes); the machine and wall clock are in SUMMARY.
    vers = dict(package_versions or versions())
    counts = pd.Series([v.verdict for v in verdicts]).value_counts() if verdicts else pd.Series(dtype=int)
    L = ["# RoboAgent / MT-ACT in simulation: the study report", "", *([banner] if banner else []),
         f"Generated{f' {generated}' if generated else ''} at scale `{scale}`; " + ", ".join(f"{k} {v}" for k, v in vers.items()) + ".", "",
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
          "### Success against training time (L1)", "", _md(_sweep_md(tables.get("training_time"), "samples")),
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
