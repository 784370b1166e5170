"""Markdown sections on what the levels and tasks measure, for ``results/REPORT.md``.

``held_out_markdown``  the looks held out for evaluation beside the augmentation's prompts
                       (they share no colour, material or thing: issue 17);
``audit_markdown``     the task audit's table (``evaluation.audit``): hold / random / expert
                       success per task and level, and the tasks that need no policy;
``mask_iou_markdown``  the augmentation's object-mask IoU per task, before and after a change.

Each function takes saved results (or the params' prompt lists) and returns Markdown text; the
report stage decides where it goes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import pandas as pd

from ..augment.config import DEFAULT_OBJECT_PROMPTS, DEFAULT_PROMPTS
from ..evaluation.audit import AUDIT_METHODS, MAX_RATE, failing
from ..sim.scenes import held_out_appearance


def _md(df: pd.DataFrame) -> str:
    return df.to_markdown(index=False, disable_numparse=True) + "\n"


def held_out_markdown(prompts: Sequence[str] = DEFAULT_PROMPTS,
                      object_prompts: Sequence[str] = DEFAULT_OBJECT_PROMPTS) -> str:
    """The held-out looks by level and the prompt banks the augmentation drew from."""
    lines = ["## Appearance held out from the augmentation", "",
             "No prompt names a colour, material or thing of these looks, so the L2-L4 gains of "
             "augmentation are not gains on looks it was told to paint.", ""]
    for group, looks in held_out_appearance().items():
        lines.append(f"- **{group}**: " + "; ".join(looks))
    lines += ["", f"- **background prompts** ({len(prompts)}): " + "; ".join(prompts),
              f"- **object prompts** ({len(object_prompts)}): " + "; ".join(object_prompts or prompts), ""]
    return "\n".join(lines)


def _cell(successes, n) -> str:
    return "" if pd.isna(n) else f"{int(successes)}/{int(n)}"


def audit_markdown(table: pd.DataFrame) -> str:
    """The audit table (``evaluation.audit.audit_table``) as Markdown: one row per task and
    level, successes / episodes of each stand-in, and a line naming the tasks that fail."""
    methods = [m for m in AUDIT_METHODS if f"{m}_n" in table]
    head = ["## Task audit", "",
            f"Stand-ins rolled out on every task at every level it is valid for: `hold` keeps still "
            f"(it must never succeed), `random` wanders (under {MAX_RATE['random']:.0%} of its episodes), "
            f"`expert` is the scripted expert (the task can be done).", ""]
    if table.empty:
        return "\n".join(head + ["No audit rows.", ""])
    out = pd.DataFrame({"task": table["task"], "level": table["level"]})
    for m in methods:
        out[m] = [_cell(s, n) for s, n in zip(table[f"{m}_successes"], table[f"{m}_n"])]
    bad = failing(table)
    verdict = ("Every task needs the policy." if bad.empty else
               "Solved without the policy: " + ", ".join(f"{r.task} at {r.level}" for r in bad.itertuples()) + ".")
    totals = []
    for m in methods:
        n, s = int(table[f"{m}_n"].sum()), int(table[f"{m}_successes"].sum())
        totals.append(f"{m} {s}/{n} ({s / n:.1%})" if n else f"{m} 0/0")
    return "\n".join(head) + "\n" + _md(out) + "\n" + f"In all: {', '.join(totals)}. {verdict}\n"


def mask_iou_markdown(before: Mapping[str, float], after: Mapping[str, float],
                      labels: tuple[str, str] = ("before", "after")) -> str:
    """Object-mask IoU per task, two measurements side by side, with their means."""
    tasks = list(dict.fromkeys([*before, *after]))
    fmt = lambda v: "" if v is None or pd.isna(v) else f"{v:.2f}"  # noqa: E731
    df = pd.DataFrame({"task": tasks, labels[0]: [fmt(before.get(t)) for t in tasks],
                       labels[1]: [fmt(after.get(t)) for t in tasks]})
    mean = lambda d: sum(d.values()) / len(d) if d else float("nan")  # noqa: E731
    df.loc[len(df)] = ["**mean**", fmt(mean(before)), fmt(mean(after))]
    return "## Object-mask IoU per task\n\n" + _md(df)
