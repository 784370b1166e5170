"""The claim rules: a verdict for every claim of the paper (``paper_numbers.yaml`` ``claims``),
computed from the episode rows and the tables of ``analysis.study`` by an explicit rule
(REPORT.md is written by ``analysis.report``).

A verdict is one of ``VERDICTS``. Every difference between two methods is computed on the
episodes both were evaluated on (same task, level, condition and scene seed; ``stats``), with
its 95% interval, and judged by the rules in ``GENERAL_RULES`` (also printed in the report).
Every number of the paper a rule uses comes from the claim's ``values`` in the reference facts;
a claim whose facts state no value for a part leaves that part "not evaluated".

A missing evaluation never raises: its part of the claim is "not evaluated".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..sim.tasks import ACTIVITIES, ACTIVITY_TITLES, TASKS
from .config import ReportConfig
from .stats import Difference, Rate, detectable_difference, difference, unpaired_interval
from .study import ANY_DISTURBANCE, CONDITIONS, GEN_LEVELS, select_rows

HOLDS, PARTLY, FAILS = "holds", "partly", "does not hold"
INCONCLUSIVE, NOT_EVALUABLE, NOT_EVALUATED = "inconclusive", "not evaluable", "not evaluated"
VERDICTS = (HOLDS, PARTLY, FAILS, INCONCLUSIVE, NOT_EVALUABLE, NOT_EVALUATED)
#: Distance (success-rate points) within which a stated rate is "partly" met.
NEAR = 0.20
#: The largest drop of the original tasks after fine-tuning that still counts as "not degraded".
DEGRADE_MARGIN = 0.10

GENERAL_RULES = (
    ("*a difference* between two methods is computed on the episodes both were evaluated on (same task, level, "
     "condition and scene seed), with Newcombe's 95% interval for paired proportions (unpaired when they share "
     "no episode)."),
    ("*a stated effect* (e.g. a drop of 5-10 points): the paper's range widened by a factor 2 ([low/2, 2 x high]). "
     "**holds** if our interval meets that range and excludes 0; **inconclusive** if it covers both 0 and the "
     "range; **partly** if it misses the range but excludes 0 on the paper's side (the sign only); **does not "
     "hold** otherwise (it excludes the paper's effect and shows none in its direction). An effect stated from 0 "
     "(\"0-5 points worse\") **holds** if our interval lies within "
     "[-2 x high, 2 x high], **does not hold** if it lies below 0, **partly** above 2 x high, else inconclusive."),
    ("*better or worse*, no size stated (\"outperforms\", \"is weaker\"): **holds** if the interval of the "
     "difference excludes 0 in the paper's direction, **does not hold** if it lies at or on the other side of 0, "
     "else **inconclusive**."),
    "*not evaluable*: both sides of a comparison have no success at all (0% against 0% can show nothing).",
    ("*a stated rate* (e.g. 70%): **holds** if our 95% Wilson interval contains it; **partly** if our rate is "
     f"within {NEAR * 100:.0f} points of it; else **does not hold**."),
    ("*compound claims*: **holds** if every part holds; **does not hold** if every judged part does not (or "
     "some do not and the rest are inconclusive); **inconclusive** if every judged part is inconclusive or the "
     "parts only hold or are inconclusive; otherwise **partly**. A part not evaluated (or not evaluable) leaves "
     "at most **partly**; nothing judged gives **not evaluated** (**not evaluable** if some part was)."),
    ("*power*: beside every comparison, the smallest difference its episode counts detect at 80% power "
     "(two-sided, alpha 0.05, from the baseline's rate; unpaired, so conservative for paired episodes), so an "
     "inconclusive verdict with a detectable difference larger than the paper's effect means too few episodes, "
     "not no effect."),
    "Differences of success rates are in points (percentage points); relative gains are ours/theirs - 1.",
)


# --------------------------------------------------------------------------------------
# formatting
def fmt(r: Rate | None) -> str:
    return str(r) if r is not None else NOT_EVALUATED


def fmt_points(x: float) -> str:
    return f"{100 * x:+.1f} points" if np.isfinite(x) else "undefined"


def fmt_rel(x: float) -> str:
    if math.isnan(x):
        return "undefined (0% vs 0%)"
    if math.isinf(x):
        return "unbounded (from 0%)"
    return f"{100 * x:+.0f}%"


def fmt_range(low: float, high: float) -> str:
    if math.isinf(high):
        return f"> {100 * low:g} points"
    return f"{100 * low:g}-{100 * high:g} points" if low != high else f"{100 * low:+.1f} points"


def relative_gain(ours: float, base: float) -> float:
    """ours / base - 1; +inf when base is 0 and ours is not, NaN when both are 0."""
    if base == 0:
        return math.inf if ours > 0 else math.nan
    return ours / base - 1.0


# --------------------------------------------------------------------------------------
# rules
def rate_of(table: pd.DataFrame, **where: Any) -> Rate | None:
    """The rate of the one row of ``table`` matching ``where``; None if absent or without episodes."""
    if table is None or table.empty:
        return None
    m = np.ones(len(table), bool)
    for k, v in where.items():
        if k not in table:
            return None
        m &= (table[k].astype(str) == str(v)).to_numpy()
    sub = table[m]
    if sub.empty or int(sub["n"].iloc[0]) == 0:
        return None
    r = sub.iloc[0]
    return Rate(int(r["n"]), int(r["successes"]), float(r["success_rate"]), float(r["ci_low"]), float(r["ci_high"]))


def rule_value(r: Rate | None, value: float) -> str:
    """A stated rate: holds if the interval contains it, partly if within ``NEAR`` of it."""
    if r is None:
        return NOT_EVALUATED
    if r.lo <= value <= r.hi:
        return HOLDS
    return PARTLY if abs(r.rate - value) <= NEAR else FAILS


def rule_effect(d: Difference | None, low: float, high: float) -> str:
    """A stated effect in [low, high] (``GENERAL_RULES``: the factor-2 range, and the fourth
    answer "inconclusive" when our interval covers both 0 and the paper's effect)."""
    if d is None:
        return NOT_EVALUATED
    if d.both_zero:
        return NOT_EVALUABLE
    top = 2 * high
    if low <= 0:
        if d.hi < 0:
            return FAILS
        if d.lo > top:
            return PARTLY
        return HOLDS if d.lo >= -top and d.hi <= top else INCONCLUSIVE
    bottom = low / 2
    meets = d.lo <= top and d.hi >= bottom
    if meets:
        return INCONCLUSIVE if d.lo <= 0 else HOLDS
    return PARTLY if d.lo > 0 else FAILS


def rule_above(d: Difference | None) -> str:
    """The first side better than the second, no size stated."""
    if d is None:
        return NOT_EVALUATED
    if d.both_zero:
        return NOT_EVALUABLE
    if d.lo > 0:
        return HOLDS
    return FAILS if d.hi <= 0 else INCONCLUSIVE


def rule_not_below(d: Difference | None, margin: float = DEGRADE_MARGIN) -> str:
    """The first side not worse than the second: holds if the interval excludes a drop of more
    than ``margin``, does not hold if it lies below 0, else inconclusive."""
    if d is None:
        return NOT_EVALUATED
    if d.both_zero:
        return NOT_EVALUABLE
    if d.hi < 0:
        return FAILS
    return HOLDS if d.lo >= -margin else INCONCLUSIVE


def combine(verdicts: Sequence[str]) -> str:
    """The compound rule (``GENERAL_RULES``)."""
    done = [v for v in verdicts if v not in (NOT_EVALUATED, NOT_EVALUABLE)]
    if not done:
        return NOT_EVALUABLE if NOT_EVALUABLE in verdicts else NOT_EVALUATED
    kinds = set(done)
    complete = len(done) == len(verdicts)
    if kinds == {HOLDS}:
        return HOLDS if complete else PARTLY
    if kinds <= {FAILS, INCONCLUSIVE} and FAILS in kinds:
        return FAILS
    if kinds <= {HOLDS, INCONCLUSIVE}:
        return INCONCLUSIVE
    return PARTLY


# --------------------------------------------------------------------------------------
# verdicts
@dataclass
class Check:
    """One part of a claim and its verdict."""

    what: str
    verdict: str
    detail: str = ""


@dataclass
class Verdict:
    """A claim, the rule it is judged by, what was measured, and the verdict.

    beside: rows ``{quantity, paper, ours}`` for the paper-vs-simulation table.
    power: rows ``{comparison, episodes, ours, detectable, paper}``: each comparison's smallest
    detectable difference beside the paper's effect.
    """

    claim: str
    text: str
    rule: str
    verdict: str
    checks: list[Check] = field(default_factory=list)
    measured: list[str] = field(default_factory=list)
    beside: list[dict[str, str]] = field(default_factory=list)
    power: list[dict[str, str]] = field(default_factory=list)


@dataclass
class _Result:
    checks: list[Check] = field(default_factory=list)
    measured: list[str] = field(default_factory=list)
    beside: list[dict[str, str]] = field(default_factory=list)
    power: list[dict[str, str]] = field(default_factory=list)

    def check(self, what: str, verdict: str, detail: str = "") -> str:
        self.checks.append(Check(what, verdict, detail))
        return verdict

    def side(self, quantity: str, paper: str, ours: str) -> None:
        self.beside.append({"quantity": quantity, "paper": paper, "ours": ours})

    def compare(self, what: str, d: Difference | None, paper: str) -> None:
        """A comparison's power beside the paper's effect (once per comparison, if parts share one)."""
        if d is None or any(p["comparison"] == what for p in self.power):
            return
        self.measured.append(f"{what}: {d}")
        self.power.append({"comparison": what, "episodes": f"{d.a.n} vs {d.b.n}" + (" paired" if d.paired else ""),
                           "ours": fmt_points(d.diff), "detectable": fmt_points(d.detectable).lstrip("+"),
                           "paper": paper})

    def rate_power(self, what: str, r: Rate | None, value: float) -> None:
        """A stated rate's power: the smallest distance from it that our episodes detect."""
        if r is None:
            return
        dd = detectable_difference(r.n, 10**9, value)
        self.power.append({"comparison": what, "episodes": str(r.n), "ours": f"{100 * r.rate:.0f}%",
                           "detectable": fmt_points(dd).lstrip("+"), "paper": f"{100 * value:.0f}%"})


@dataclass
class Evidence:
    """What the claims read: the study's tables and the episode rows they were computed from."""

    tables: Mapping[str, pd.DataFrame]
    rows: pd.DataFrame


#: claim id -> (rule text, function(evidence, config, claim values) -> _Result)
CHECKS: dict[str, tuple[str, Callable[[Evidence, ReportConfig, Mapping], _Result]]] = {}


def _claim(claim_id: str, rule: str):
    def register(fn):
        CHECKS[claim_id] = (rule, fn)
        return fn
    return register


def _eps(e: Evidence, evals: str | Sequence[str], levels: Sequence[str], tasks: Sequence[str] | None = None,
         kind: str = "task") -> pd.DataFrame:
    """The episode rows of ``evals`` at ``levels`` (condition none), optionally of ``tasks`` only."""
    rows = e.rows
    if rows is None or rows.empty:
        return rows.iloc[:0] if rows is not None else pd.DataFrame()
    df = select_rows(rows, [evals] if isinstance(evals, str) else list(evals), levels, "none", kind)
    return df[df["task"].isin(list(tasks))] if tasks is not None else df


def _diff(e: Evidence, a: str, b: str, levels: Sequence[str], tasks: Sequence[str] | None = None,
          kind: str = "task") -> Difference | None:
    return difference(_eps(e, a, levels, tasks, kind), _eps(e, b, levels, tasks, kind))


def _main(e: Evidence, ev: str, level: str) -> Rate | None:
    return rate_of(e.tables["main_by_level"], eval=ev, level=level)


def _main_line(e, cfg: ReportConfig, level: str, evals: Sequence[str]) -> str:
    return f"{level}: " + "; ".join(f"{cfg.label(x)} {fmt(_main(e, x, level))}" for x in evals)


def _value(res: _Result, values: Mapping, key: str, what: str) -> float | None:
    """A paper number from the claim's facts, or None (the part is then "not evaluated")."""
    if key in values and values[key] is not None:
        return float(values[key])
    res.check(what, NOT_EVALUATED, f"the reference facts state no `{key}` for this claim")
    return None


def _judged(verdict: str, d: Difference | None) -> str:
    return str(d) if d is not None and verdict != NOT_EVALUATED else ""


# --------------------------------------------------------------------------------------
# the claims
@_claim("outperform_unseen",
        "margin = MT-ACT's success minus the pooled success of the baselines (VIL, CACTI-like, RT-1-like, "
        "BeT-like: the main methods other than MT-ACT and MT-ACT without augmentation) over their L2 and L3 "
        "episodes, with its 95% interval (unpaired: the baselines' episodes are pooled); judged by the "
        "stated-effect rule against the paper's margin (`values.margin`, open above).")
def _outperform_unseen(e, cfg, values):
    res = _Result()
    mt, bases = cfg.roles["mt_act"], cfg.baselines()
    for level in ("L2", "L3"):
        res.measured.append(_main_line(e, cfg, level, [mt, *bases]))
    margin = _value(res, values, "margin", "margin over the baselines at L2/L3")
    if margin is None:
        return res
    a, b = _eps(e, mt, ("L2", "L3")), _eps(e, bases, ("L2", "L3"))
    d = None
    if len(a) and len(b):
        ra, rb = Rate.of(int(a["success"].sum()), len(a)), Rate.of(int(b["success"].sum()), len(b))
        lo, hi = unpaired_interval(ra.successes, ra.n, rb.successes, rb.n)
        d = Difference(ra, rb, ra.rate - rb.rate, lo, hi, False, detectable_difference(ra.n, rb.n, rb.rate))
    paper = f"> {100 * margin:g} points"
    v = rule_effect(d, margin, math.inf)
    res.check(f"margin over the baselines at L2/L3 {paper}", v, _judged(v, d))
    res.compare("MT-ACT - baselines, L2+L3", d, paper)
    res.side("MT-ACT's margin over prior methods, L2 and L3", paper, fmt_points(d.diff) if d else NOT_EVALUATED)
    return res


@_claim("l1_ranking",
        "four parts at L1, each a better-or-worse comparison per pair of methods on their common episodes, the "
        "pairs of a part combined by the compound rule. (a) MT-ACT above every baseline. (b) every next-step "
        "baseline (VIL, CACTI-like, RT-1-like, BeT-like) below both chunking policies (MT-ACT and MT-ACT without "
        "augmentation). (c) BeT-like below every other next-step baseline. (d) RT-1-like below MT-ACT. Combined "
        "by the compound rule.")
def _l1_ranking(e, cfg, values):
    res = _Result()
    roles = cfg.roles
    res.measured.append(_main_line(e, cfg, "L1", list(cfg.main)))
    mt, no = roles["mt_act"], roles["mt_act_noaug"]
    nxt = [roles[k] for k in ("vil", "cacti", "rt1", "bet")]

    def part(what: str, pairs: Sequence[tuple[str, str]]) -> None:
        verdicts, lines = [], []
        for a, b in pairs:
            d = _diff(e, a, b, ["L1"])
            verdicts.append(rule_above(d))
            res.compare(f"L1 {cfg.label(a)} - {cfg.label(b)}", d, "> 0")
            if d is not None:
                lines.append(f"{cfg.label(b)} {verdicts[-1]}")
        res.check(what, combine(verdicts) if verdicts else NOT_EVALUATED, "; ".join(lines))

    part("(a) MT-ACT above every baseline", [(mt, b) for b in cfg.baselines()])
    part("(b) next-step methods below the chunking policies", [(c, b) for c in (mt, no) for b in nxt])
    part("(c) BeT-like below the other next-step baselines", [(o, roles["bet"]) for o in nxt if o != roles["bet"]])
    part("(d) RT-1-like does poorly (below MT-ACT)", [(mt, roles["rt1"])])
    return res


def _common_tasks(e: Evidence, evals: Sequence[str], level: str) -> list[str]:
    """The tasks every eval of ``evals`` has episodes of at ``level``."""
    sets = [set(_eps(e, ev, [level])["task"]) for ev in evals]
    return sorted(set.intersection(*sets)) if sets and all(sets) else []


@_claim("aug_relative_gain",
        "at each level, the difference MT-ACT minus MT-ACT without augmentation on their common episodes, judged "
        "by the stated-effect rule against the paper's relative gain (`values`) times our rate without "
        "augmentation, i.e. the paper's gain in points at our base rate; from a base of 0% the gain is unbounded: "
        "partly if our difference excludes 0, else inconclusive. A fourth part: the gain grows from L1 to L2, "
        "on the same tasks (L1 restricted to the L2 tasks; L3's held-out tasks have no L1 episodes): relative "
        "gain intervals (difference interval / base rate) **holds** if L2's lies above L1's, **does not hold** "
        "if below, else inconclusive. Combined by the compound rule.")
def _aug_relative_gain(e, cfg, values):
    res = _Result()
    mt, no = cfg.roles["mt_act"], cfg.roles["mt_act_noaug"]
    if not values:
        res.check("relative gain of augmentation", NOT_EVALUATED, "the reference facts state no gains")
        return res
    for level, g in values.items():
        g = float(g)
        res.measured.append(f"{level}: {cfg.label(mt)} {fmt(_main(e, mt, level))}; {cfg.label(no)} "
                            f"{fmt(_main(e, no, level))}")
        d = _diff(e, mt, no, [level])
        if d is None or d.both_zero:
            v = rule_effect(d, g, g)
        elif d.b.rate == 0:
            v = PARTLY if d.lo > 0 else INCONCLUSIVE
        else:
            v = rule_effect(d, g * d.b.rate, g * d.b.rate)
        ours = fmt_rel(relative_gain(d.a.rate, d.b.rate)) if d else NOT_EVALUATED
        res.check(f"{level} relative gain ~ {fmt_rel(g)}", v, f"{ours}; {d}" if d and v != NOT_EVALUATED else "")
        res.compare(f"{level} MT-ACT - MT-ACT (no aug)", d,
                    f"{fmt_rel(g)} relative" + (f" = {fmt_points(g * d.b.rate)}" if d and d.b.rate else ""))
        res.side(f"relative gain of augmentation at {level}", fmt_rel(g), ours)
    tasks = _common_tasks(e, [mt, no], "L2")
    grow = {lv: _diff(e, mt, no, [lv], tasks) for lv in ("L1", "L2")} if tasks else {}
    if len(grow) < 2 or any(d is None for d in grow.values()):
        res.check("the gain grows from L1 to L2 (same tasks)", NOT_EVALUATED)
    elif any(d.both_zero or d.b.rate == 0 for d in grow.values()):
        res.check("the gain grows from L1 to L2 (same tasks)", NOT_EVALUABLE, "a base rate of 0%")
    else:
        (l1, h1), (l2, h2) = [(d.lo / d.b.rate, d.hi / d.b.rate) for d in (grow["L1"], grow["L2"])]
        v = HOLDS if l2 > h1 else FAILS if h2 < l1 else INCONCLUSIVE
        res.check("the gain grows from L1 to L2 (same tasks)", v,
                  f"on {len(tasks)} tasks: L1 {fmt_rel(l1)} to {fmt_rel(h1)}, L2 {fmt_rel(l2)} to {fmt_rel(h2)}")
    return res


@_claim("no_aug_baselines_fail",
        "VIL and RT-1-like of the main comparison (trained without augmentation, as in the paper), at L2 and at "
        "L3: each cell **holds** at 0 successes, **partly** at a success rate of at most 10%, else **does not "
        "hold**. Combined by the compound rule.")
def _no_aug_baselines_fail(e, cfg, values):
    res = _Result()
    for role in ("vil", "rt1"):
        ev = cfg.roles[role]
        for level in ("L2", "L3"):
            r = _main(e, ev, level)
            v = NOT_EVALUATED if r is None else HOLDS if r.successes == 0 else PARTLY if r.rate <= 0.10 else FAILS
            res.check(f"{cfg.label(ev)} fails completely at {level}", v, fmt(r))
            res.measured.append(f"{cfg.label(ev)} {level}: {fmt(r)}")
            res.side(f"{cfg.label(ev)} at {level}", "0%", fmt(r))
            res.rate_power(f"{cfg.label(ev)} at {level}", r, 0.0)
    return res


@_claim("aug_every_activity",
        "per activity, the difference MT-ACT minus MT-ACT without augmentation on their common episodes of the "
        "activity's tasks at L1-L3. (a) every activity improves: each activity a better-or-worse comparison, "
        "combined by the compound rule. (b) the three largest relative gains (point estimates) are Making Tea, "
        "Stow Bowl and Heat Soup: **holds** if all three are the top 3, **partly** if two are; only activities with a "
        "relative gain are ranked (0% against 0% has none), and fewer than 3 leave (b) not evaluable. Fewer than 6 "
        "activities evaluated leaves (b) at most partly. Combined by the compound rule.")
def _aug_every_activity(e, cfg, values):
    res = _Result()
    mt, no = cfg.roles["mt_act"], cfg.roles["mt_act_noaug"]
    gains, verdicts = {}, []
    for act, names in ACTIVITIES.items():
        tasks = [*names, *(t for t, spec in TASKS.items() if spec.split == "L3" and not spec.activities
                           and any(TASKS[n].skill == spec.skill for n in names))]
        d = _diff(e, mt, no, GEN_LEVELS, tasks)
        if d is None:
            res.measured.append(f"{ACTIVITY_TITLES[act]}: {NOT_EVALUATED}")
            continue
        verdicts.append(rule_above(d))
        gains[act] = relative_gain(d.a.rate, d.b.rate)
        res.compare(f"{ACTIVITY_TITLES[act]}, L1-L3", d, "> 0")
    if not gains:
        res.check("(a) augmentation improves every activity", NOT_EVALUATED)
        res.check("(b) largest relative gains: Making Tea, Stow Bowl, Heat Soup", NOT_EVALUATED)
        return res
    complete = len(gains) == len(ACTIVITIES)
    v = combine(verdicts)
    res.check("(a) augmentation improves every activity", PARTLY if v == HOLDS and not complete else v,
              f"{verdicts.count(HOLDS)} of {len(verdicts)} evaluated activities improve significantly")
    ranked = {a: r for a, r in gains.items() if not math.isnan(r)}  # 0% against 0% has no relative gain
    if len(ranked) < 3:
        res.check("(b) largest relative gains: Making Tea, Stow Bowl, Heat Soup", NOT_EVALUABLE,
                  f"{len(ranked)} of {len(gains)} evaluated activities have a relative gain (the rest are 0% on both "
                  "sides): no top 3 to rank")
        return res
    top = sorted(ranked, key=ranked.get, reverse=True)[:3]
    k = len(set(top) & {"making_tea", "stow_bowl", "heat_soup"})
    v = HOLDS if k == 3 else PARTLY if k == 2 else FAILS
    res.check("(b) largest relative gains: Making Tea, Stow Bowl, Heat Soup", PARTLY if v == HOLDS and not complete
              else v, "top 3: " + ", ".join(ACTIVITY_TITLES[a] for a in top))
    return res


@_claim("l4",
        "L4 pools the 3 new-kitchen tasks. (a) MT-ACT's L4 success by the stated-rate rule against the paper's "
        "rate (`values.mt_act`). (b) every other main method, MT-ACT without augmentation included, below MT-ACT: "
        "each a better-or-worse comparison on the common episodes, combined by the compound rule (all at 0% "
        "with MT-ACT at 0% too: not evaluable). Combined by the compound rule.")
def _l4(e, cfg, values):
    res = _Result()
    mt_ev = cfg.roles["mt_act"]
    mt = _main(e, mt_ev, "L4")
    others = [x for x in cfg.main if x != mt_ev]
    res.measured.append(_main_line(e, cfg, "L4", list(cfg.main)))
    value = _value(res, values, "mt_act", "(a) MT-ACT's rate at L4")
    if value is not None:
        res.check(f"(a) MT-ACT ~ {100 * value:.0f}% at L4", rule_value(mt, value), fmt(mt))
        res.rate_power("MT-ACT at L4", mt, value)
        res.side("MT-ACT, L4 (3 tasks)", f"{100 * value:.0f}%", fmt(mt))
    verdicts = []
    others_paper = f"{100 * float(values['others']):.0f}%" if values.get("others") is not None else "-"
    for x in others:
        d = _diff(e, mt_ev, x, ["L4"])
        if d is not None:
            verdicts.append(rule_above(d))
            res.compare(f"L4 MT-ACT - {cfg.label(x)}", d, f"> 0 (others at {others_paper})")
        res.side(f"{cfg.label(x)}, L4", others_paper, fmt(_main(e, x, "L4")))
    v = combine(verdicts) if verdicts else NOT_EVALUATED
    if v == HOLDS and len(verdicts) < len(others):
        v = PARTLY
    res.check("(b) every other method below MT-ACT", v, f"{len(verdicts)} of {len(others)} evaluated")
    return res


def _ablation_lines(e: Evidence, cfg: ReportConfig, name: str) -> list[str]:
    table = e.tables["ablations"]
    sub = table[table["ablation"] == name] if len(table) else table
    lines = []
    for v, ev in cfg.ablations.get(name, {}).items():
        rs = [f"{lv} {fmt(r)}" for lv in ("L1", "L2", "L3", "L4") if (r := rate_of(sub, variant=v, level=lv))]
        lines.append(f"{name}={v} ({ev}): " + ("; ".join(rs) or NOT_EVALUATED))
    return lines


def _ablation_diff(e: Evidence, cfg: ReportConfig, name: str, a: str, b: str,
                   levels: Sequence[str] = ("L1", "L2", "L3", "L4")) -> Difference | None:
    """Variant ``a`` minus variant ``b`` of ablation ``name``, over their common episodes at ``levels``."""
    evs = cfg.ablations.get(name, {})
    if a not in evs or b not in evs:
        return None
    return _diff(e, evs[a], evs[b], levels)


@_claim("film",
        "drop = success with FiLM minus success with concatenation on their common episodes over every level; "
        "judged by the stated-effect rule against the paper's drop (`values.drop_min`-`drop_max`).")
def _film(e, cfg, values):
    res = _Result()
    res.measured += _ablation_lines(e, cfg, "film")
    variants = list(cfg.ablations.get("film", {}))
    film = next((v for v in variants if v.lower() == "film"), variants[0] if variants else None)
    concat = next((v for v in variants if v != film), None)
    lo, hi = (_value(res, values, k, "FiLM -> concatenation drop") for k in ("drop_min", "drop_max"))
    if lo is None or hi is None:
        return res
    d = _ablation_diff(e, cfg, "film", film, concat) if film and concat else None
    v = rule_effect(d, lo, hi)
    res.check(f"FiLM -> concatenation drops success by {fmt_range(lo, hi)}", v, _judged(v, d))
    res.compare("FiLM - concatenation", d, fmt_range(lo, hi))
    res.side("drop from FiLM to concatenation", fmt_range(lo, hi), fmt_points(d.diff) if d else NOT_EVALUATED)
    return res


def _int_variants(cfg: ReportConfig, name: str) -> dict[int, str]:
    out = {}
    for v in cfg.ablations.get(name, {}):
        try:
            out[int(v)] = v
        except ValueError:
            continue
    return out


@_claim("chunk_size",
        "on the common episodes over every level: (a) drop from the best chunk (`values.best`) to chunk 10 by the "
        "stated-effect rule against 0-`values.drop_10_max` (an effect stated from 0); (b) drop to chunk 40 by the "
        "stated-effect rule against more than `values.drop_40_min`. Together they say the best chunk is best. "
        "Combined by the compound rule.")
def _chunk_size(e, cfg, values):
    res = _Result()
    res.measured += _ablation_lines(e, cfg, "chunk_size")
    by_int = _int_variants(cfg, "chunk_size")
    best = _value(res, values, "best", "the best chunk size")
    d10 = _value(res, values, "drop_10_max", "(a) chunk 10 drop")
    d40 = _value(res, values, "drop_40_min", "(b) chunk 40 drop")
    if best is None:
        return res
    best = int(best)
    for tag, other, low, high in (("(a)", 10, 0.0, d10), ("(b)", 40, d40, math.inf)):
        if (low if other == 40 else high) is None:
            continue
        d = (_ablation_diff(e, cfg, "chunk_size", by_int[best], by_int[other])
             if best in by_int and other in by_int else None)
        paper = fmt_range(low, high) if other == 40 else f"0-{100 * high:g} points"
        v = rule_effect(d, low, high)
        res.check(f"{tag} chunk {other} is {paper} worse", v, _judged(v, d))
        res.compare(f"chunk {best} - chunk {other}", d, paper)
        res.side(f"drop from chunk {best} to chunk {other}", paper, fmt_points(d.diff) if d else NOT_EVALUATED)
    return res


@_claim("aug_count",
        "at each level every augmentation count was evaluated at: the difference most minus fewest copies on "
        "their common episodes, a better-or-worse comparison (the correlation of count and success is printed "
        "beside it). \"More so at L2 and L3\": only judged where some level's gain holds; **holds** if the gain "
        "interval at L2 and at L3 lies above L1's, **does not hold** if one lies below, else inconclusive. "
        "Combined by the compound rule.")
def _aug_count(e, cfg, values):
    res = _Result()
    table = e.tables["ablations"]
    counts = _int_variants(cfg, "augmentations")
    sub = table[table["ablation"] == "augmentations"] if len(table) else table
    res.measured += _ablation_lines(e, cfg, "augmentations")
    gains: dict[str, Difference] = {}
    verdicts = {}
    for level in ("L1", "L2", "L3", "L4"):
        rs = {k: rate_of(sub, variant=v, level=level) for k, v in counts.items()}
        if len(rs) < 2 or any(r is None for r in rs.values()):
            continue
        ks = sorted(rs)
        y = np.array([rs[k].rate for k in ks])
        corr = float(np.corrcoef(ks, y)[0, 1]) if y.std() > 0 else 0.0
        d = _diff(e, cfg.ablations["augmentations"][counts[ks[-1]]], cfg.ablations["augmentations"][counts[ks[0]]],
                  [level])
        if d is None:
            continue
        gains[level] = d
        verdicts[level] = res.check(f"{level}: success rises with the augmentation count", rule_above(d),
                                    f"correlation {corr:+.2f}; {ks[0]} -> {ks[-1]} copies: {d}")
        res.compare(f"{level}: {ks[-1]} - {ks[0]} copies", d, "> 0")
    if not gains:
        res.check("success rises with the augmentation count", NOT_EVALUATED)
    later = [lv for lv in ("L2", "L3") if lv in gains]
    what = "the gain is larger at L2 and L3 than at L1"
    if "L1" not in gains or not later:
        res.check(what, NOT_EVALUATED)
    elif HOLDS not in verdicts.values():
        res.check(what, NOT_EVALUABLE, "no level shows a gain to grow")
    else:
        base = gains["L1"]
        above = [gains[lv].lo > base.hi for lv in later]
        below = [gains[lv].hi < base.lo for lv in later]
        v = HOLDS if all(above) and len(later) == 2 else FAILS if any(below) else INCONCLUSIVE
        res.check(what, v, ", ".join(f"{lv} {fmt_points(gains[lv].diff)}" for lv in ("L1", *later)))
    return res


@_claim("robustness",
        "the robustness eval's episodes under every blocked-camera and perturbed condition pooled, judged by the "
        "stated-rate rule against the paper's rate (`values.success`; the paper ran `values.trials` evaluations, "
        "the interval reflects our episode count).")
def _robustness(e, cfg, values):
    res = _Result()
    table = e.tables["robustness"]
    for cond in (*CONDITIONS, ANY_DISTURBANCE):
        r = rate_of(table, condition=cond)
        if r is not None:
            res.measured.append(f"{cond}: {r}")
    pooled = rate_of(table, condition=ANY_DISTURBANCE)
    if not res.measured:
        res.measured.append(f"{cfg.robustness}: {NOT_EVALUATED}")
    value = _value(res, values, "success", "success when blocked or perturbed")
    if value is None:
        return res
    res.check(f"~{100 * value:.0f}% success when blocked or perturbed", rule_value(pooled, value), fmt(pooled))
    res.rate_power("blocked or perturbed", pooled, value)
    res.side("success when blocked or perturbed", f"{100 * value:.0f}% of {values.get('trials', '?')}", fmt(pooled))
    return res


@_claim("plasticity",
        "(a) the new task is learned: the fine-tuned policy has successes at L1 and is not significantly below the "
        "single-task policy there (partly if it is, or if there is no single-task policy). (b) the original "
        "tasks are not degraded: the 38 training tasks at L1 after fine-tuning minus before, on common episodes: "
        f"**holds** if the interval excludes a drop of more than {100 * DEGRADE_MARGIN:.0f} points, **does not "
        "hold** if it lies below 0, else inconclusive; the whole activities before and after the same way (0% "
        "before and after: not evaluable). (c) slightly better at L2/L3 than the single-task policy: fine-tuned "
        "minus single-task over the new task's L2 and L3 episodes, a better-or-worse comparison. Combined by the "
        "compound rule.")
def _plasticity(e, cfg, values):
    res = _Result()
    new = e.tables["plasticity_new_task"]
    ft = {lv: rate_of(new, policy="finetuned", level=lv) for lv in GEN_LEVELS}
    st = {lv: rate_of(new, policy="single_task", level=lv) for lv in GEN_LEVELS}
    for lv in GEN_LEVELS:
        res.measured.append(f"new task {lv}: fine-tuned {fmt(ft[lv])}; single-task {fmt(st[lv])}")
    p = cfg.plasticity
    task = p.get("new_task")
    f_ev, s_ev = p.get("finetuned"), p.get("single_task")
    d1 = _diff(e, f_ev, s_ev, ["L1"], [task]) if f_ev and s_ev and task else None
    if ft["L1"] is None:
        v = NOT_EVALUATED
    elif ft["L1"].successes == 0:
        v = FAILS
    else:
        v = HOLDS if d1 is not None and d1.hi >= 0 else PARTLY
    res.check("(a) the new task is learned (L1)", v, _judged(v, d1))
    res.compare("new task L1, fine-tuned - single-task", d1, "learned (>= single-task)")
    parts = []
    before, after = p.get("original_before"), p.get("original_after")
    train_tasks = [t for t, spec in TASKS.items() if spec.split == "train"]
    d = _diff(e, after, before, ["L1"], train_tasks) if before and after else None
    parts.append(rule_not_below(d))
    res.compare("original tasks L1, after - before fine-tuning", d, "not significantly degraded")
    ab, aa = p.get("activities_before"), p.get("activities_after")
    da = _diff(e, aa, ab, ["L1"], [""], kind="activity") if ab and aa else None
    parts.append(rule_not_below(da))
    res.compare("whole activities, after - before fine-tuning", da, "not significantly degraded")
    res.check("(b) the original tasks and activities are not degraded", combine(parts),
              f"tasks {parts[0]}, activities {parts[1]}")
    dl = _diff(e, f_ev, s_ev, ["L2", "L3"], [task]) if f_ev and s_ev and task else None
    v = rule_above(dl)
    res.check("(c) fine-tuned better than single-task at L2/L3", v, _judged(v, dl))
    res.compare("new task L2+L3, fine-tuned - single-task", dl, "> 0 (slightly)")
    return res


@_claim("single_vs_multi",
        "Heat Soup at L1, the 4 tasks' common episodes pooled. (a) single-activity above single-task, a "
        "better-or-worse comparison. (b) single-task success by the stated-rate rule, each task against the "
        "paper's rate (`values.single_task_typical`, Slide-In Bowl `values.single_task_slide_in_bowl`), the tasks "
        "combined by the compound rule. (c) single-activity above universal, a better-or-worse comparison. "
        "Combined by the compound rule.")
def _single_vs_multi(e, cfg, values):
    res = _Result()
    table = e.tables["heat_soup"]
    tasks = list(ACTIVITIES["heat_soup"])
    r = {p: {task: rate_of(table, task=task, policy=p) for task in tasks}
         for p in ("single_task", "single_activity", "universal")}
    for task in tasks:
        res.measured.append(f"{task}: single-task {fmt(r['single_task'][task])}; single-activity "
                            f"{fmt(r['single_activity'][task])}; universal {fmt(r['universal'][task])}")
    hs = cfg.heat_soup
    single = hs.get("single_task", [])
    multi, universal = hs.get("single_activity"), hs.get("universal")

    def pooled(evals: Sequence[str]) -> pd.DataFrame:
        return _eps(e, evals, ["L1"], tasks)

    def above(what: str, a_rows: pd.DataFrame, b_rows: pd.DataFrame) -> None:
        d = difference(a_rows, b_rows)
        v = rule_above(d)
        res.check(what, v, _judged(v, d))
        res.compare(what, d, "> 0")

    above("(a) single-activity beats single-task", pooled([multi] if multi else []), pooled(single))
    typical = _value(res, values, "single_task_typical", "(b) single-task rates")
    slide = _value(res, values, "single_task_slide_in_bowl", "(b) single-task rates")
    if typical is not None and slide is not None:
        parts = []
        for task in tasks:
            value = slide if task == "slide_in_bowl" else typical
            parts.append(rule_value(r["single_task"][task], value))
            res.side(f"Heat Soup single-task ACT, {task}", f"~{100 * value:.0f}%", fmt(r["single_task"][task]))
        res.check(f"(b) single-task ~{100 * typical:.0f}% except Slide-In Bowl ~{100 * slide:.0f}%", combine(parts),
                  ", ".join(parts))
    above("(c) single-activity beats universal", pooled([multi] if multi else []),
          pooled([universal] if universal else []))
    return res


@_claim("universal_table",
        "the universal policy's L1 success on the distinct tasks of the 6 activities. (a) does well on most "
        "tasks: **holds** if at least half reach 50%, **partly** if at least a quarter do (the paper's share from "
        "its per-task table is printed beside). (b) Pick Tea and Pick Lid are among the hardest: **holds** if "
        "both are at or below the lower quartile of the tasks' success, **partly** if one is. Combined by the "
        "compound rule.")
def _universal_table(e, cfg, values):
    res = _Result()
    table = e.tables["universal_per_task"]
    done = table[table["n"] > 0].drop_duplicates("task") if len(table) else table
    if done.empty:
        res.measured.append(f"{cfg.roles['universal']} at L1: {NOT_EVALUATED}")
        res.check("(a) does well on most tasks", NOT_EVALUATED)
        res.check("(b) Pick Tea and Pick Lid are among the hardest", NOT_EVALUATED)
        return res
    k = int((done["success_rate"] >= 0.5).sum())
    paper = table["paper_success"].dropna() if len(table) else pd.Series(dtype=float)
    paper_line = f"paper: {int((paper >= 0.5).sum())} of its {len(paper)} entries" if len(paper) else "paper: -"
    res.measured.append(f"{k} of {len(done)} distinct activity tasks at >= 50% ({paper_line})")
    share = k / len(done)
    res.check("(a) does well on most tasks", HOLDS if share >= 0.5 else PARTLY if share >= 0.25 else FAILS,
              f"{k}/{len(done)}")
    quartile = float(done["success_rate"].quantile(0.25))
    hard = table[table["paper_name"].isin(["Pick Tea", "Pick Lid"])].drop_duplicates("task")
    below = 0
    for row in hard.itertuples():
        r = rate_of(table, task=row.task)
        below += int(r is not None and r.rate <= quartile)
        res.measured.append(f"{row.paper_name} ({row.task}): {fmt(r)}; lower quartile of the tasks "
                            f"{100 * quartile:.0f}%")
    v = NOT_EVALUATED if hard.empty else HOLDS if below == len(hard) else PARTLY if below else FAILS
    res.check("(b) Pick Tea and Pick Lid are among the hardest", v,
              f"{below} of {len(hard)} at or below the lower quartile")
    for row in table[table["paper_name"].isin(["Pick Tea", "Pick Lid"])].itertuples():
        res.side(f"universal, {row.title}: {row.paper_name}", f"{100 * row.paper_success:.0f}%",
                 fmt(rate_of(table, task=row.task)))
    return res


# --------------------------------------------------------------------------------------
# verdicts and tables of verdicts
def judge_claims(tables: Mapping[str, pd.DataFrame], cfg: ReportConfig, paper: Mapping[str, Any],
                 rows: pd.DataFrame | None = None) -> list[Verdict]:
    """One verdict per claim of ``paper["claims"]``, in its order; a claim without a rule is
    "not evaluated" (and says so). ``rows``: the episode rows the tables were computed from
    (the comparisons pair their episodes); None: no comparison is evaluated."""
    from .study import empty_rows

    evidence = Evidence(tables, empty_rows() if rows is None else rows)
    out = []
    for claim in paper.get("claims") or []:
        cid, text = claim["id"], claim.get("text", "")
        if cid not in CHECKS:
            out.append(Verdict(cid, text, "no rule is implemented for this claim", NOT_EVALUATED))
            continue
        rule, fn = CHECKS[cid]
        res = fn(evidence, cfg, dict(claim.get("values") or {}))
        out.append(Verdict(cid, text, rule, combine([c.verdict for c in res.checks]), res.checks, res.measured,
                           res.beside, res.power))
    return out


def claims_table(verdicts: Sequence[Verdict]) -> pd.DataFrame:
    """One row per claim: its verdict and the verdicts of its parts."""
    return pd.DataFrame([{"claim": v.claim, "verdict": v.verdict,
                          "parts": "; ".join(f"{c.what}: {c.verdict}" for c in v.checks), "text": v.text}
                         for v in verdicts], columns=["claim", "verdict", "parts", "text"])


def paper_vs_ours(verdicts: Sequence[Verdict]) -> pd.DataFrame:
    """Every number the claims state, the paper's beside ours."""
    return pd.DataFrame([{"claim": v.claim, **b} for v in verdicts for b in v.beside],
                        columns=["claim", "quantity", "paper", "ours"])


def power_table(verdicts: Sequence[Verdict]) -> pd.DataFrame:
    """Every comparison of every claim: episodes, our difference, the smallest difference the
    episodes detect (80% power, alpha 0.05) and the paper's effect."""
    return pd.DataFrame([{"claim": v.claim, **p} for v in verdicts for p in v.power],
                        columns=["claim", "comparison", "episodes", "ours", "detectable", "paper"])
