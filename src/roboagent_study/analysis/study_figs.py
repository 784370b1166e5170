"""The study's figures, in the paper's layout where it has one. Each ``fig_*`` takes one table
of ``analysis.study`` (as computed, or read back from its CSV) and returns a Figure; bars are
success rates with their 95% Wilson intervals. A table with nothing in it gives a Figure that
says so, never an error, so the report can be drawn from whatever was evaluated.

Rows of a stale evaluation (``analysis.generations``: it rests on data, code or params other than
the current ones) are marked as the report marks them: their bars hatched and their labels ending
"(stale)". A figure marks the evals passed as ``stale`` and those whose table label already ends
"(stale)" (``ReportConfig.label``), so a table read back from its CSV is drawn the same way.

``FIGURES`` maps each figure's file name to its function and the name of the table it draws.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure  # no pyplot: no global figure state

from ..sim.tasks import ACTIVITIES, ACTIVITY_TITLES
from .study import ANY_DISTURBANCE, CONDITIONS, GEN_LEVELS

YLABEL = "success (%), 95% Wilson interval"
NOT_EVALUATED = "not evaluated"
#: How a stale row is marked: its label ends so (as in the report's tables), its bars are hatched.
STALE = "(stale)"
STALE_HATCH = "///"
STALE_NOTE = "hatched / (stale): rests on data, code or params other than the current ones"


def stale_evals(table: pd.DataFrame, stale: Collection[str] = ()) -> set[str]:
    """The evals of ``table`` to mark: those in ``stale`` and those whose label ends "(stale)"."""
    marked = set(map(str, stale))
    if "eval" in table and "label" in table:
        marked |= {str(e) for e, lab in zip(table["eval"], table["label"]) if str(lab).endswith(STALE)}
    return marked & set(map(str, table["eval"])) if "eval" in table else set()


def stale_groups(table: pd.DataFrame, group: str, stale: Collection[str] = ()) -> set:
    """The values of ``group`` (a bar group: eval, variant, policy, ...) one of whose rows is of a
    stale eval."""
    marked = stale_evals(table, stale)
    return {g for g, e in zip(table[group], table["eval"]) if str(e) in marked} if marked else set()


def stale_label(label, is_stale: bool) -> str:
    """``label`` with the "(stale)" mark when it is stale (once)."""
    label = str(label)
    return f"{label} {STALE}" if is_stale and not label.endswith(STALE) else label


def _mark_note(fig: Figure, marked) -> None:
    """The legend of the marks, under the figure, when anything is marked."""
    if marked:   # supxlabel: the layout makes room for it under the axes
        fig.supxlabel(STALE_NOTE, fontsize=7, color="0.3", x=0.01, ha="left")


def _figure(w: float, h: float) -> Figure:
    return Figure(figsize=(w, h), layout="constrained")


def _note_figure(title: str, note: str = NOT_EVALUATED) -> Figure:
    """A placeholder for a figure whose evaluations are missing."""
    fig = _figure(5, 2.2)
    ax = fig.add_subplot()
    ax.text(0.5, 0.5, note, ha="center", va="center", fontsize=11, color="0.4", transform=ax.transAxes)
    ax.set_axis_off()
    ax.set_title(title)
    return fig


def _err(rate, lo, hi) -> np.ndarray:
    """Error bars (percent) from a rate and its interval; float round-off never goes negative."""
    rate, lo, hi = (np.asarray(v, float) for v in (rate, lo, hi))
    return 100 * np.clip(np.vstack([rate - lo, hi - rate]), 0, None)


def _colors(groups: Sequence) -> dict:
    cmap = [f"C{i % 10}" for i in range(len(groups))]
    return dict(zip(groups, cmap))


def _bars(ax, table: pd.DataFrame, x: str, xs: Sequence, group: str, groups: Sequence, labels: Mapping | None = None,
          colors: Mapping | None = None, xlabels: Mapping | None = None, stale: Collection = ()) -> None:
    """Grouped bars: one cluster per value of ``x`` (in ``xs`` order), one bar per ``group``;
    absent combinations are left empty; the groups in ``stale`` hatched and labelled "(stale)"."""
    labels, colors, xlabels = labels or {}, colors or _colors(groups), xlabels or {}
    width = 0.8 / max(1, len(groups))
    for gi, g in enumerate(groups):
        sub = table[table[group] == g].drop_duplicates(subset=[x]).set_index(x)
        pos, rate, lo, hi = [], [], [], []
        for xi, v in enumerate(xs):
            if v in sub.index and sub.at[v, "n"] > 0:
                pos.append(xi + (gi - (len(groups) - 1) / 2) * width)
                rate.append(float(sub.at[v, "success_rate"]))
                lo.append(float(sub.at[v, "ci_low"]))
                hi.append(float(sub.at[v, "ci_high"]))
        rate, lo, hi = np.array(rate), np.array(lo), np.array(hi)
        err = _err(rate, lo, hi) if len(rate) else None
        marked = g in stale
        ax.bar(pos, 100 * rate, width, yerr=err, capsize=2, color=colors.get(g),
               label=stale_label(labels.get(g, g), marked), error_kw={"lw": 0.8},
               hatch=STALE_HATCH if marked else None, edgecolor="0.2" if marked else None)
    ax.set_xticks(np.arange(len(xs)), [str(xlabels.get(v, v)) for v in xs])
    ax.set_xlim(-0.6, len(xs) - 0.4)
    ax.set_ylim(0, 105)
    ax.spines[["top", "right"]].set_visible(False)


def _legend(fig: Figure, ax) -> None:
    """The legend beside the axes, clear of the bars."""
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside right upper", frameon=False, fontsize=8)


def _present(values: Sequence, order: Sequence) -> list:
    have = set(values)
    return [v for v in order if v in have] + [v for v in pd.unique(pd.Series(list(values))) if v not in set(order)]


def _labels(table: pd.DataFrame, key: str = "eval", label: str = "label") -> dict:
    return dict(zip(table[key], table[label])) if label in table else {}


def fig_l1_comparison(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """L1 success of the main methods (paper: Fig. "generalization levels", bottom-left)."""
    t = table[table["level"] == "L1"]
    if t.empty or t["n"].sum() == 0:
        return _note_figure("L1: MT-ACT and the baselines")
    fig = _figure(6, 3.2)
    ax = fig.add_subplot()
    evals = list(pd.unique(t["eval"]))
    labels = _labels(t)
    rate = 100 * t["success_rate"].to_numpy(float)
    err = _err(t["success_rate"], t["ci_low"], t["ci_high"])
    colors = list(_colors(evals).values())
    marked = stale_evals(t, stale)
    bars = ax.bar(np.arange(len(evals)), rate, 0.6, yerr=err, capsize=3, color=colors)
    for bar, e in zip(bars, evals):
        if e in marked:
            bar.set_hatch(STALE_HATCH)
            bar.set_edgecolor("0.2")
    for i, (r, hi, n) in enumerate(zip(rate, t["ci_high"], t["n"])):
        ax.text(i, 100 * hi + 1, f"{r:.0f}% (n={int(n)})", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(np.arange(len(evals)), [stale_label(labels.get(e, e), e in marked) for e in evals], rotation=20)
    _mark_note(fig, marked)
    ax.set_ylim(0, 110)
    ax.set_ylabel(YLABEL)
    ax.set_title("L1 generalization: MT-ACT and the baselines")
    ax.spines[["top", "right"]].set_visible(False)
    return fig


def fig_levels(table: pd.DataFrame, levels: Sequence[str] = GEN_LEVELS, stale: Collection[str] = ()) -> Figure:
    """Every main method at L1/L2/L3, grouped by level (paper: bottom-right)."""
    t = table[table["level"].isin(levels)]
    if t.empty:
        return _note_figure("Generalization levels L1-L3")
    fig = _figure(7, 3.4)
    ax = fig.add_subplot()
    evals = list(pd.unique(t["eval"]))
    marked = stale_groups(t, "eval", stale)
    _bars(ax, t, "level", [lv for lv in levels if lv in set(t["level"])], "eval", evals, _labels(t), stale=marked)
    ax.set_ylabel(YLABEL)
    ax.set_title("Multi-task success by generalization level")
    _mark_note(fig, marked)
    _legend(fig, ax)
    return fig


def fig_l4(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """Every main method in the unseen kitchen (L4, its 3 tasks pooled; paper: Fig. L4)."""
    t = table[table["level"] == "L4"]
    if t.empty:
        return _note_figure("L4: a new kitchen")
    fig = _figure(5, 3.2)
    ax = fig.add_subplot()
    evals = list(pd.unique(t["eval"]))
    labels = _labels(t)
    marked = stale_groups(t, "eval", stale)
    _bars(ax, t.assign(x="L4"), "x", ["L4"], "eval", evals, labels, stale=marked)
    _mark_note(fig, marked)
    ax.set_xticks([])
    ax.set_ylabel(YLABEL)
    ax.set_title("L4: success in a new kitchen (3 tasks)")
    _legend(fig, ax)
    return fig


def fig_activities(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """One panel per activity: L1/L2/L3 success over its tasks, per method (paper's main
    results figure)."""
    if table.empty:
        return _note_figure("Per-activity results")
    acts = _present(table["activity"], list(ACTIVITIES))
    evals = list(pd.unique(table["eval"]))
    labels, colors = _labels(table), _colors(evals)
    marked = stale_groups(table, "eval", stale)
    ncol = min(3, len(acts))
    nrow = int(np.ceil(len(acts) / ncol))
    fig = _figure(3.4 * ncol, 2.6 * nrow + 0.6)
    axes = fig.subplots(nrow, ncol, squeeze=False, sharey=True)
    for ax, act in zip(axes.flat, acts):
        t = table[table["activity"] == act]
        _bars(ax, t, "level", [lv for lv in GEN_LEVELS if lv in set(t["level"])], "eval", evals, labels, colors,
              stale=marked)
        ax.set_title(ACTIVITY_TITLES.get(act, act), fontsize=10)
    for ax in axes.flat[len(acts):]:
        ax.set_axis_off()
    for ax in axes[:, 0]:
        ax.set_ylabel("success (%)")
    handles, names = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=min(6, len(evals)), frameon=False, fontsize=8)
    fig.suptitle("Per activity (mean over its tasks), 95% Wilson intervals")
    _mark_note(fig, marked)
    return fig


def fig_ablations(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """One panel per ablation (FiLM vs concat, chunk size, augmentations per frame): each
    variant at each level it was evaluated at (paper: ablation figure, left three panels)."""
    if table.empty:
        return _note_figure("Ablations")
    names = list(pd.unique(table["ablation"]))
    fig = _figure(3.6 * len(names), 3.2)
    axes = fig.subplots(1, len(names), squeeze=False, sharey=True)[0]
    titles = {"film": "Language conditioning", "chunk_size": "Chunk size", "augmentations": "Augmentations per frame"}
    for ax, name in zip(axes, names):
        t = table[table["ablation"] == name]
        variants = list(pd.unique(t["variant"]))
        levels = [lv for lv in ("L1", "L2", "L3", "L4") if lv in set(t["level"])]
        _bars(ax, t, "level", levels, "variant", variants, stale=stale_groups(t, "variant", stale))
        ax.set_title(titles.get(name, name), fontsize=10)
        ax.legend(frameon=False, fontsize=8, title=name, title_fontsize=8, loc="upper center",
                  bbox_to_anchor=(0.5, -0.08), ncol=len(variants))
    axes[0].set_ylabel(YLABEL)
    _mark_note(fig, stale_evals(table, stale))
    return fig


def fig_robustness(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """The universal policy per robustness condition, and all disturbed episodes pooled."""
    if table.empty:
        return _note_figure("Robustness")
    fig = _figure(6.5, 3.2)
    ax = fig.add_subplot()
    conds = _present(table["condition"], [*CONDITIONS, ANY_DISTURBANCE])
    marked = stale_evals(table, stale)
    _bars(ax, table.assign(g="all"), "condition", conds, "g", ["all"],
          xlabels={ANY_DISTURBANCE: "blocked or\nperturbed"}, stale={"all"} if marked else ())
    for i, c in enumerate(conds):
        row = table[table["condition"] == c].iloc[0]
        ax.text(i, 100 * row["ci_high"] + 1, f"n={int(row['n'])}", ha="center", va="bottom", fontsize=7)
    ax.axhline(70, color="0.3", ls="--", lw=0.8)
    ax.text(len(conds) - 0.45, 71, "paper ~70%", ha="right", va="bottom", fontsize=7, color="0.3")
    ax.set_ylabel(YLABEL)
    ax.set_title(stale_label("Robustness: blocked camera views and perturbations", bool(marked)))
    _mark_note(fig, marked)
    return fig


def fig_plasticity_new_task(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """The new task at L1/L2/L3: fine-tuned universal policy vs single-task (paper: ablation
    figure, right)."""
    if table.empty:
        return _note_figure("Plasticity: the new task")
    fig = _figure(5, 3.2)
    ax = fig.add_subplot()
    policies = list(pd.unique(table["policy"]))
    marked = stale_groups(table, "policy", stale)
    _bars(ax, table, "level", [lv for lv in GEN_LEVELS if lv in set(table["level"])], "policy", policies,
          _labels(table, "policy"), stale=marked)
    _mark_note(fig, marked)
    ax.set_ylabel(YLABEL)
    ax.set_title(f"Plasticity: new task {table['task'].iloc[0]}")
    _legend(fig, ax)
    return fig


def fig_plasticity_activities(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """The 6 activities before and after fine-tuning: full-activity success (bars) and
    progress, the mean share of the activity's tasks done (diamonds)."""
    if table.empty:
        return _note_figure("Plasticity: the activities before and after fine-tuning")
    fig = _figure(7, 3.2)
    ax = fig.add_subplot()
    acts = _present(table["activity"], list(ACTIVITIES))
    whens = list(pd.unique(table["when"]))
    colors = _colors(whens)
    marked = stale_groups(table, "when", stale)
    _bars(ax, table, "activity", acts, "when", whens, colors=colors, xlabels=ACTIVITY_TITLES, stale=marked)
    _mark_note(fig, marked)
    width = 0.8 / len(whens)
    for gi, w in enumerate(whens):
        sub = table[table["when"] == w].drop_duplicates("activity").set_index("activity")
        xs = [i for i, a in enumerate(acts) if a in sub.index]
        ys = [100 * sub.at[a, "progress"] for a in acts if a in sub.index]
        ax.plot(np.array(xs) + (gi - (len(whens) - 1) / 2) * width, ys, "D", color="k", ms=4,
                label="progress" if gi == 0 else None)
    ax.tick_params(axis="x", labelsize=8)
    ax.set_ylabel("success / progress (%)")
    ax.set_title("Whole activities before and after fine-tuning on the new task")
    _legend(fig, ax)
    return fig


def fig_heat_soup(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """Heat Soup per task: single-task vs single-activity vs universal (paper: appendix figure)."""
    if table.empty:
        return _note_figure("Heat Soup: single-task vs multi-task")
    fig = _figure(7, 3.2)
    ax = fig.add_subplot()
    tasks = _present(table["task"], list(ACTIVITIES["heat_soup"]))
    policies = list(pd.unique(table["policy"]))
    marked = stale_groups(table, "policy", stale)
    _bars(ax, table, "task", tasks, "policy", policies, _labels(table, "policy"), stale=marked)
    _mark_note(fig, marked)
    ax.tick_params(axis="x", labelsize=8)
    ax.set_ylabel(YLABEL)
    ax.set_title(f"Heat Soup: single-task vs multi-task ({table['level'].iloc[0]})")
    _legend(fig, ax)
    return fig


def fig_universal_per_task(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """The universal policy's L1 success on every activity task (bars, Wilson intervals)
    beside the paper's per-task table (black ticks)."""
    if table.empty or table["n"].sum() == 0:
        return _note_figure("Universal policy per task")
    acts = _present(table["activity"], list(ACTIVITIES))
    marked = stale_evals(table, stale)
    fig = _figure(12, 5.6)
    axes = fig.subplots(2, 3, squeeze=False, sharey=True)
    for ax, act in zip(axes.flat, acts):
        t = table[table["activity"] == act].sort_values("step")
        xs = np.arange(len(t))
        ok = t["n"].to_numpy() > 0
        rate = t["success_rate"].to_numpy(float)
        err = _err(rate, t["ci_low"], t["ci_high"])
        is_stale = bool(set(map(str, t["eval"])) & marked)
        ax.bar(xs[ok], 100 * rate[ok], 0.6, yerr=err[:, ok], capsize=2, color="C0",
               label=stale_label("ours (sim)", is_stale), hatch=STALE_HATCH if is_stale else None,
               edgecolor="0.2" if is_stale else None)
        ax.plot(xs, 100 * t["paper_success"].to_numpy(float), "_", color="k", ms=16, mew=2, label="paper")
        names = [p or n for p, n in zip(t["paper_name"], t["task"])]
        ax.set_xticks(xs, names, rotation=30, ha="right", fontsize=7)
        ax.set_ylim(0, 105)
        ax.set_title(ACTIVITY_TITLES.get(act, act), fontsize=10)
        ax.spines[["top", "right"]].set_visible(False)
    for ax in axes.flat[len(acts):]:
        ax.set_axis_off()
    axes[0, 0].set_ylabel("success (%)")
    axes[1, 0].set_ylabel("success (%)")
    axes.flat[0].legend(frameon=False, fontsize=8)
    fig.suptitle(stale_label("Universal policy, L1 success per task (95% Wilson intervals) beside the paper",
                             bool(marked)))
    _mark_note(fig, marked)
    return fig


def fig_whole_activities(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """Whole activities played in one episode (beyond the paper): full success per activity
    and eval (bars) and progress, the mean share of tasks done (diamonds)."""
    t = table[table["condition"] == "none"] if "condition" in table else table
    if t.empty:
        return _note_figure("Whole activities")
    t = t.assign(key=t["eval"] + " " + t["level"])
    keys = list(pd.unique(t["key"]))
    acts = _present(t["activity"], list(ACTIVITIES))
    fig = _figure(7.5, 3.2)
    ax = fig.add_subplot()
    marked = stale_groups(t, "key", stale)
    _bars(ax, t, "activity", acts, "key", keys, xlabels=ACTIVITY_TITLES, stale=marked)
    _mark_note(fig, marked)
    width = 0.8 / len(keys)
    for gi, k in enumerate(keys):
        sub = t[t["key"] == k].drop_duplicates("activity").set_index("activity")
        xs = [i for i, a in enumerate(acts) if a in sub.index]
        ys = [100 * sub.at[a, "progress"] for a in acts if a in sub.index]
        ax.plot(np.array(xs) + (gi - (len(keys) - 1) / 2) * width, ys, "D", color="k", ms=4,
                label="progress" if gi == 0 else None)
    ax.tick_params(axis="x", labelsize=8)
    ax.set_ylabel("success / progress (%)")
    ax.set_title("Whole activities in one episode")
    _legend(fig, ax)
    return fig


def fig_sweep(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """Success against a swept value (training time, data size; beyond the paper), with the
    95% Wilson interval as a band."""
    if table.empty:
        return _note_figure("Success against a swept setting")
    t = table.sort_values("value")
    fig = _figure(5, 3.2)
    ax = fig.add_subplot()
    x = t["value"].to_numpy(float)
    ax.fill_between(x, 100 * t["ci_low"].to_numpy(float), 100 * t["ci_high"].to_numpy(float), color="C0", alpha=0.2,
                    lw=0)
    ax.plot(x, 100 * t["success_rate"].to_numpy(float), "o-", color="C0")
    marked = stale_evals(t, stale)
    is_stale = np.array([str(ev) in marked for ev in t["eval"]], bool)
    if is_stale.any():   # a stale point: hollow, hatched, its name marked
        ax.scatter(x[is_stale], 100 * t["success_rate"].to_numpy(float)[is_stale], s=90, facecolor="white",
                   edgecolor="C0", hatch=STALE_HATCH, zorder=3)
    for xi, ev, st in zip(x, t["eval"], is_stale):
        ax.annotate(stale_label(ev, st), (xi, 2), ha="center", fontsize=7, color="0.4")
    _mark_note(fig, marked)
    ax.set_xlabel(t["sweep"].iloc[0])
    ax.set_ylim(0, 105)
    ax.set_ylabel(f"{t['level'].iloc[0]} success (%), 95% Wilson")
    ax.set_title(f"Success against {t['sweep'].iloc[0].split(' (')[0]}")
    ax.spines[["top", "right"]].set_visible(False)
    return fig


def fig_skills(table: pd.DataFrame, level: str = "L1", stale: Collection[str] = ()) -> Figure:
    """Each main method's success per skill at ``level`` (its tasks pooled; beyond the paper)."""
    t = table[table["level"] == level] if len(table) else table
    if t.empty:
        return _note_figure(f"Per skill ({level})")
    skills = list(pd.unique(t["skill"]))
    evals = list(pd.unique(t["eval"]))
    fig = _figure(max(6.0, 0.7 * len(skills) + 2), 3.2)
    ax = fig.add_subplot()
    marked = stale_groups(t, "eval", stale)
    _bars(ax, t, "skill", skills, "eval", evals, _labels(t), stale=marked)
    _mark_note(fig, marked)
    ax.tick_params(axis="x", labelsize=8, rotation=30)
    ax.set_ylabel(YLABEL)
    ax.set_title(f"Success per skill ({level})")
    _legend(fig, ax)
    return fig


def fig_plasticity_original(table: pd.DataFrame, stale: Collection[str] = ()) -> Figure:
    """The original training tasks before and after fine-tuning, per level, same episodes."""
    if table.empty:
        return _note_figure("Plasticity: the original tasks before and after fine-tuning")
    fig = _figure(5, 3.2)
    ax = fig.add_subplot()
    whens = list(pd.unique(table["when"]))
    marked = stale_groups(table, "when", stale)
    _bars(ax, table, "level", [lv for lv in ("L1", "L2", "L3", "L4") if lv in set(table["level"])], "when", whens,
          stale=marked)
    _mark_note(fig, marked)
    ax.set_ylabel(YLABEL)
    ax.set_title("The original tasks before and after fine-tuning")
    _legend(fig, ax)
    return fig


def fig_rollout_strip(frames: Sequence[np.ndarray], title: str = "", n: int = 5) -> Figure:
    """``n`` frames of one rollout (each the four views side by side) stacked top to bottom."""
    if not len(frames):
        return _note_figure("A rollout", "no video recorded")
    idx = np.linspace(0, len(frames) - 1, min(n, len(frames))).round().astype(int)
    h, w = frames[0].shape[:2]
    fig = _figure(8, 8 * h / w * len(idx) + 0.4)
    axes = fig.subplots(len(idx), 1, squeeze=False)[:, 0]
    for ax, i in zip(axes, idx):
        ax.imshow(frames[i])
        ax.set_axis_off()
        ax.set_title(f"frame {i}", fontsize=8, loc="left")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def fig_run_times(table: pd.DataFrame) -> Figure:
    """Wall time per stage (hours), the total excluded."""
    t = table[table["stage"] != "total"]
    if t.empty:
        return _note_figure("Run time per stage", "no timings")
    fig = _figure(6, 0.4 * len(t) + 1.2)
    ax = fig.add_subplot()
    names = [f"{s}: {n}" for s, n in zip(t["stage"], t["name"])]
    stages = list(pd.unique(t["stage"]))
    colors = _colors(stages)
    ax.barh(np.arange(len(t)), t["seconds"].to_numpy(float) / 3600, color=[colors[s] for s in t["stage"]])
    ax.set_yticks(np.arange(len(t)), names, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("hours")
    ax.set_title(f"Run time per stage (total {t['seconds'].sum() / 3600:.2f} h)")
    ax.spines[["top", "right"]].set_visible(False)
    return fig


#: figure file name -> (function, name of the table of ``study`` it draws)
FIGURES = {
    "l1_comparison": (fig_l1_comparison, "main_by_level"),
    "levels_l1_l3": (fig_levels, "main_by_level"),
    "l4": (fig_l4, "main_by_level"),
    "activities_by_level": (fig_activities, "activity_by_level"),
    "ablations": (fig_ablations, "ablations"),
    "robustness": (fig_robustness, "robustness"),
    "plasticity_new_task": (fig_plasticity_new_task, "plasticity_new_task"),
    "plasticity_activities": (fig_plasticity_activities, "plasticity_activities"),
    "heat_soup_single_vs_multi": (fig_heat_soup, "heat_soup"),
    "universal_per_task": (fig_universal_per_task, "universal_per_task"),
    "whole_activities": (fig_whole_activities, "whole_activities"),
    "skills": (fig_skills, "skill_by_level"),
    "plasticity_original": (fig_plasticity_original, "plasticity_original"),
    "training_time": (fig_sweep, "training_time"),
    "data_size": (fig_sweep, "data_size"),
    "run_times": (fig_run_times, "run_times"),
}


#: The figures that draw no evaluation rows (nothing of theirs can be stale).
_NO_EVALS = ("run_times",)


def draw(name: str, tables: Mapping[str, pd.DataFrame], stale: Collection[str] = ()) -> Figure:
    """The figure ``name`` of ``FIGURES`` drawn from its table in ``tables``, the rows of the evals
    in ``stale`` (``ReportConfig.stale``) marked."""
    if name not in FIGURES:
        raise KeyError(f"no figure {name!r}; have {sorted(FIGURES)}")
    fig_fn, table = FIGURES[name]
    return fig_fn(tables[table]) if name in _NO_EVALS else fig_fn(tables[table], stale=stale)
