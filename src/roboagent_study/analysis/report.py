"""The study report: a verdict for every claim of the paper (``paper_numbers.yaml`` ``claims``)
computed from the tables of ``analysis.study`` by an explicit rule, and ``REPORT.md``.

A verdict is one of ``VERDICTS``. The rules every claim's own rule is built from
(``GENERAL_RULES``, also printed in the report):

- *significantly*: two success rates differ significantly when their 95% Wilson intervals do
  not overlap.
- *a stated rate* (70% under perturbation): holds if our 95% interval contains it; partly if
  our rate is within 20 points of it; else does not hold.
- *a stated gain or drop* (a relative gain of 30%, a drop of 5-10 points): holds if ours lies
  within a factor 2 of the paper's (in [low/2, 2 high]); partly if only its sign matches; else
  does not hold.
- *compound claims* (several statements): holds if every part holds; does not hold if every
  evaluated part does not; otherwise partly. A part that was not evaluated leaves at most
  partly; nothing evaluated gives "not evaluated".

A missing evaluation never raises: its part of the claim is "not evaluated".
"""

from __future__ import annotations

import itertools
import math
import os
import platform
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..sim.tasks import ACTIVITIES, ACTIVITY_TITLES
from .study import ANY_DISTURBANCE, CONDITIONS, GEN_LEVELS, ReportConfig, pooled_rate

HOLDS, PARTLY, FAILS, NOT_EVALUATED = "holds", "partly", "does not hold", "not evaluated"
VERDICTS = (HOLDS, PARTLY, FAILS, NOT_EVALUATED)
#: Distance (success-rate points) within which a stated rate is "partly" met.
NEAR = 0.20

GENERAL_RULES = (
    "*significantly*: two success rates differ significantly when their 95% Wilson intervals do not overlap.",
    ("*a stated rate* (e.g. 70%): **holds** if our 95% interval contains it; **partly** if our rate is within "
     f"{NEAR * 100:.0f} points of it; else **does not hold**."),
    ("*a stated gain or drop* (e.g. a relative gain of 30%, a drop of 5-10 points): **holds** if ours lies within "
     "a factor 2 of the paper's (in [low/2, 2 x high]); **partly** if only its sign matches; else **does not hold**."),
    ("*compound claims*: **holds** if every part holds; **does not hold** if every evaluated part does not; "
     "otherwise **partly**. A part not evaluated leaves at most **partly**; nothing evaluated gives "
     "**not evaluated**."),
    "Differences of success rates are in points (percentage points); relative gains are ours/theirs - 1.",
)


# --------------------------------------------------------------------------------------
# rates and rules
@dataclass(frozen=True)
class Rate:
    """A success rate with its 95% Wilson interval."""

    n: int
    successes: int
    rate: float
    lo: float
    hi: float

    def __str__(self) -> str:
        return f"{100 * self.rate:.0f}% [{100 * self.lo:.0f}, {100 * self.hi:.0f}] ({self.successes}/{self.n})"

    def above(self, other: Rate) -> bool:
        """Significantly higher than ``other`` (the intervals do not overlap)."""
        return self.lo > other.hi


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


def relative_gain(ours: float, base: float) -> float:
    """ours / base - 1; +inf when base is 0 and ours is not, NaN when both are 0."""
    if base == 0:
        return math.inf if ours > 0 else math.nan
    return ours / base - 1.0


def rule_value(r: Rate | None, value: float) -> str:
    """A stated rate: holds if the interval contains it, partly if within ``NEAR`` of it."""
    if r is None:
        return NOT_EVALUATED
    if r.lo <= value <= r.hi:
        return HOLDS
    return PARTLY if abs(r.rate - value) <= NEAR else FAILS


def rule_gain(x: float | None, low: float, high: float) -> str:
    """A stated positive gain or drop in [low, high]: holds within a factor 2 of the range
    ([low/2, 2 high]), partly if only the sign is right."""
    if x is None:
        return NOT_EVALUATED
    if math.isnan(x):
        return FAILS
    if low / 2 <= x <= 2 * high:
        return HOLDS
    return PARTLY if x > 0 else FAILS


def share_rule(k: int, n: int) -> str:
    """"On most": holds if more than half, partly if exactly half, else does not hold."""
    if n == 0:
        return NOT_EVALUATED
    return HOLDS if 2 * k > n else PARTLY if 2 * k == n else FAILS


def combine(verdicts: Sequence[str]) -> str:
    """The compound rule (module docstring)."""
    done = [v for v in verdicts if v != NOT_EVALUATED]
    if not done:
        return NOT_EVALUATED
    if all(v == HOLDS for v in done):
        return HOLDS if len(done) == len(verdicts) else PARTLY
    if all(v == FAILS for v in done):
        return FAILS
    return PARTLY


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
    """

    claim: str
    text: str
    rule: str
    verdict: str
    checks: list[Check] = field(default_factory=list)
    measured: list[str] = field(default_factory=list)
    beside: list[dict[str, str]] = field(default_factory=list)


@dataclass
class _Result:
    checks: list[Check] = field(default_factory=list)
    measured: list[str] = field(default_factory=list)
    beside: list[dict[str, str]] = field(default_factory=list)

    def check(self, what: str, verdict: str, detail: str = "") -> str:
        self.checks.append(Check(what, verdict, detail))
        return verdict

    def side(self, quantity: str, paper: str, ours: str) -> None:
        self.beside.append({"quantity": quantity, "paper": paper, "ours": ours})


#: claim id -> (rule text, function(tables, config, claim) -> _Result)
CHECKS: dict[str, tuple[str, Callable[[Mapping[str, pd.DataFrame], ReportConfig, Mapping], _Result]]] = {}


def _claim(claim_id: str, rule: str):
    def register(fn):
        CHECKS[claim_id] = (rule, fn)
        return fn
    return register


def _main(t: Mapping[str, pd.DataFrame], ev: str, level: str) -> Rate | None:
    return rate_of(t["main_by_level"], eval=ev, level=level)


def _main_line(t, cfg: ReportConfig, level: str, evals: Sequence[str]) -> str:
    return f"{level}: " + "; ".join(f"{cfg.label(e)} {fmt(_main(t, e, level))}" for e in evals)


# --------------------------------------------------------------------------------------
# the claims
@_claim("outperform_unseen",
        "margin = MT-ACT's success minus the baselines' mean success (VIL, CACTI-like, RT-1-like, BeT-like: the "
        "main methods other than MT-ACT and MT-ACT without augmentation), at L2 and at L3, averaged over the two "
        "levels. **holds** if the margin is at least 40 points (both levels evaluated); **partly** if it is "
        "positive (or only one level was evaluated); **does not hold** otherwise.")
def _outperform_unseen(t, cfg, claim):
    res = _Result()
    mt, bases = cfg.roles["mt_act"], cfg.baselines()
    margins = {}
    for level in ("L2", "L3"):
        res.measured.append(_main_line(t, cfg, level, [mt, *bases]))
        r = _main(t, mt, level)
        br = [b for e in bases if (b := _main(t, e, level)) is not None]
        if r is not None and br:
            margins[level] = r.rate - float(np.mean([b.rate for b in br]))
            res.measured.append(f"{level} margin over the {len(br)} evaluated baselines: {fmt_points(margins[level])}")
    if not margins:
        res.check("margin over the baselines at L2/L3 >= 40 points", NOT_EVALUATED)
        res.side("MT-ACT's margin over prior methods, mean of L2 and L3", "> 40 points", NOT_EVALUATED)
        return res
    margin = float(np.mean(list(margins.values())))
    v = HOLDS if margin >= 0.40 else PARTLY if margin > 0 else FAILS
    if v == HOLDS and len(margins) < 2:
        v = PARTLY
    res.check("margin over the baselines, mean of L2 and L3, >= 40 points", v,
              f"{fmt_points(margin)} over {', '.join(margins)}")
    res.side("MT-ACT's margin over prior methods, mean of L2 and L3", "> 40 points", fmt_points(margin))
    return res


@_claim("l1_ranking",
        "four parts at L1. (a) MT-ACT significantly above every baseline (intervals do not overlap; partly if "
        "only its point estimate is above every baseline's). (b) next-step methods weaker: every next-step "
        "baseline (VIL, CACTI-like, RT-1-like, BeT-like) below both chunking policies, MT-ACT and MT-ACT without "
        "augmentation (partly if below MT-ACT only). (c) BeT-like significantly below every other next-step "
        "baseline (partly if merely the lowest of all methods). (d) RT-1-like does poorly: significantly below "
        "MT-ACT and at most half its success (partly if merely below it). Combined by the compound rule.")
def _l1_ranking(t, cfg, claim):
    res = _Result()
    roles = cfg.roles
    res.measured.append(_main_line(t, cfg, "L1", list(cfg.main)))
    mt, no = _main(t, roles["mt_act"], "L1"), _main(t, roles["mt_act_noaug"], "L1")
    bases = {e: r for e in cfg.baselines() if (r := _main(t, e, "L1")) is not None}
    nxt = {roles[k]: r for k in ("vil", "cacti", "rt1", "bet") if (r := _main(t, roles[k], "L1")) is not None}
    if mt is None or not bases:
        v = NOT_EVALUATED
    elif all(mt.above(b) for b in bases.values()):
        v = HOLDS
    else:
        v = PARTLY if all(mt.rate > b.rate for b in bases.values()) else FAILS
    res.check("(a) MT-ACT significantly above every baseline", v, f"{len(bases)} baselines evaluated")
    if mt is None or not nxt:
        v = NOT_EVALUATED
    elif all(b.rate < min(mt.rate, no.rate if no else mt.rate) for b in nxt.values()):
        v = HOLDS if no is not None else PARTLY
    else:
        v = PARTLY if all(b.rate < mt.rate for b in nxt.values()) else FAILS
    res.check("(b) next-step methods below the chunking policies", v)
    bet = nxt.get(roles["bet"])
    others = [r for e, r in nxt.items() if e != roles["bet"]]
    everyone = [r for e in cfg.main if e != roles["bet"] and (r := _main(t, e, "L1")) is not None]
    if bet is None or not others:
        v = NOT_EVALUATED
    elif all(o.above(bet) for o in others):
        v = HOLDS
    else:
        v = PARTLY if all(bet.rate <= o.rate for o in everyone) else FAILS
    res.check("(c) BeT-like significantly below the other next-step baselines", v)
    rt1 = nxt.get(roles["rt1"])
    if rt1 is None or mt is None:
        v = NOT_EVALUATED
    elif mt.above(rt1) and rt1.rate <= mt.rate / 2:
        v = HOLDS
    else:
        v = PARTLY if rt1.rate < mt.rate else FAILS
    res.check("(d) RT-1-like does poorly (significantly below MT-ACT, at most half of it)", v)
    return res


@_claim("aug_relative_gain",
        "relative gain = MT-ACT's success / MT-ACT-without-augmentation's - 1, at each of L1, L2, L3, each judged "
        "by the stated-gain rule against the paper's value (+30%, +100%, +400%); a gain from 0% is unbounded and "
        "counts as the sign only (partly). A fourth part: the gain grows with the level (L1 < L2 < L3 over the "
        "evaluated levels). Combined by the compound rule.")
def _aug_relative_gain(t, cfg, claim):
    res = _Result()
    mt, no = cfg.roles["mt_act"], cfg.roles["mt_act_noaug"]
    values = dict(claim.get("values") or {"L1": 0.30, "L2": 1.00, "L3": 4.00})
    gains = {}
    for level, paper_gain in values.items():
        r, r0 = _main(t, mt, level), _main(t, no, level)
        res.measured.append(f"{level}: {cfg.label(mt)} {fmt(r)}; {cfg.label(no)} {fmt(r0)}")
        if r is None or r0 is None:
            res.check(f"{level} relative gain ~ {fmt_rel(paper_gain)}", NOT_EVALUATED)
            res.side(f"relative gain of augmentation at {level}", fmt_rel(paper_gain), NOT_EVALUATED)
            continue
        gains[level] = g = relative_gain(r.rate, r0.rate)
        res.check(f"{level} relative gain ~ {fmt_rel(paper_gain)}", rule_gain(g, paper_gain, paper_gain), fmt_rel(g))
        res.side(f"relative gain of augmentation at {level}", fmt_rel(paper_gain), fmt_rel(g))
    finite = {k: (-math.inf if math.isnan(g) else g) for k, g in gains.items()}
    if len(finite) >= 2:
        seq = [finite[k] for k in values if k in finite]
        v = HOLDS if all(a < b for a, b in itertools.pairwise(seq)) else FAILS
        res.check("the gain grows with the level", v, " < ".join(fmt_rel(gains[k]) for k in values if k in gains))
    else:
        res.check("the gain grows with the level", NOT_EVALUATED)
    return res


@_claim("no_aug_baselines_fail",
        "VIL and RT-1-like of the main comparison (trained without augmentation, as in the paper), at L2 and at "
        "L3: each cell **holds** at 0 successes, **partly** at a success rate of at most 10%, else **does not "
        "hold**. Combined by the compound rule.")
def _no_aug_baselines_fail(t, cfg, claim):
    res = _Result()
    for role in ("vil", "rt1"):
        ev = cfg.roles[role]
        for level in ("L2", "L3"):
            r = _main(t, ev, level)
            v = NOT_EVALUATED if r is None else HOLDS if r.successes == 0 else PARTLY if r.rate <= 0.10 else FAILS
            res.check(f"{cfg.label(ev)} fails completely at {level}", v, fmt(r))
            res.measured.append(f"{cfg.label(ev)} {level}: {fmt(r)}")
            res.side(f"{cfg.label(ev)} at {level}", "0%", fmt(r))
    return res


@_claim("aug_every_activity",
        "per activity, the mean over L1-L3 (the levels both were evaluated at) of MT-ACT's and of "
        "MT-ACT-without-augmentation's success over the activity's tasks. (a) every activity improves: **holds** "
        "if all 6 improve, **partly** if at least half of the evaluated ones do. (b) the three largest relative "
        "gains are Making Tea, Stow Bowl and Heat Soup: **holds** if all three are the top 3, **partly** if two "
        "are. Fewer than 6 activities evaluated leaves each part at most partly. Combined by the compound rule.")
def _aug_every_activity(t, cfg, claim):
    res = _Result()
    table = t["activity_by_level"]
    mt, no = cfg.roles["mt_act"], cfg.roles["mt_act_noaug"]
    gains = {}
    for act in ACTIVITIES:
        levels = [lv for lv in GEN_LEVELS if rate_of(table, eval=mt, activity=act, level=lv)
                  and rate_of(table, eval=no, activity=act, level=lv)]
        if not levels:
            res.measured.append(f"{ACTIVITY_TITLES[act]}: {NOT_EVALUATED}")
            continue
        m = float(np.mean([rate_of(table, eval=mt, activity=act, level=lv).rate for lv in levels]))
        m0 = float(np.mean([rate_of(table, eval=no, activity=act, level=lv).rate for lv in levels]))
        gains[act] = (m - m0, relative_gain(m, m0))
        res.measured.append(f"{ACTIVITY_TITLES[act]} (mean of {', '.join(levels)}): {cfg.label(mt)} {100 * m:.0f}%, "
                            f"{cfg.label(no)} {100 * m0:.0f}%: {fmt_points(m - m0)}, relative {fmt_rel(gains[act][1])}")
    if not gains:
        res.check("(a) augmentation improves every activity", NOT_EVALUATED)
        res.check("(b) largest relative gains: Making Tea, Stow Bowl, Heat Soup", NOT_EVALUATED)
        return res
    improved = [a for a, (d, _) in gains.items() if d > 0]
    v = HOLDS if len(improved) == len(gains) else PARTLY if 2 * len(improved) >= len(gains) else FAILS
    complete = len(gains) == len(ACTIVITIES)
    res.check("(a) augmentation improves every activity", PARTLY if v == HOLDS and not complete else v,
              f"{len(improved)} of {len(gains)} evaluated activities improve")
    key = {a: (-math.inf if math.isnan(r) else r, d) for a, (d, r) in gains.items()}
    top = sorted(key, key=key.get, reverse=True)[:3]
    k = len(set(top) & {"making_tea", "stow_bowl", "heat_soup"})
    v = HOLDS if k == 3 else PARTLY if k == 2 else FAILS
    res.check("(b) largest relative gains: Making Tea, Stow Bowl, Heat Soup", PARTLY if v == HOLDS and not complete
              else v, "top 3: " + ", ".join(ACTIVITY_TITLES[a] for a in top))
    return res


@_claim("l4",
        "L4 pools the 3 new-kitchen tasks. (a) MT-ACT's L4 success by the stated-rate rule against 25%. (b) every "
        "other main method, MT-ACT without augmentation included, at 0 successes while MT-ACT has some "
        "(**holds**); **partly** if all of them are merely below MT-ACT. Combined by the compound rule.")
def _l4(t, cfg, claim):
    res = _Result()
    values = dict(claim.get("values") or {"mt_act": 0.25, "others": 0.0})
    mt_ev = cfg.roles["mt_act"]
    mt = _main(t, mt_ev, "L4")
    others = {e: _main(t, e, "L4") for e in cfg.main if e != mt_ev}
    res.measured.append(_main_line(t, cfg, "L4", list(cfg.main)))
    res.check(f"(a) MT-ACT ~ {100 * values['mt_act']:.0f}% at L4", rule_value(mt, values["mt_act"]), fmt(mt))
    done = [r for r in others.values() if r is not None]
    if mt is None or not done:
        v = NOT_EVALUATED
    elif all(r.successes == 0 for r in done) and mt.successes > 0:
        v = HOLDS if len(done) == len(others) else PARTLY
    else:
        v = PARTLY if all(r.rate < mt.rate for r in done) else FAILS
    res.check("(b) every other method at 0%", v, f"{len(done)} of {len(others)} evaluated")
    res.side("MT-ACT, L4 (3 tasks)", f"{100 * values['mt_act']:.0f}%", fmt(mt))
    for e, r in others.items():
        res.side(f"{cfg.label(e)}, L4", f"{100 * values['others']:.0f}%", fmt(r))
    return res


def _ablation_means(t, cfg: ReportConfig, name: str) -> tuple[dict[str, float], list[str], list[str]]:
    """Mean success over the levels every variant of ablation ``name`` was evaluated at."""
    table = t["ablations"]
    variants = list(cfg.ablations.get(name, {}))
    sub = table[table["ablation"] == name] if len(table) else table
    present = [v for v in variants if len(sub) and (sub["variant"] == v).any()]
    levels = [lv for lv in ("L1", "L2", "L3", "L4")
              if present and all(rate_of(sub, variant=v, level=lv) for v in present)]
    lines = []
    for v in variants:
        rs = [f"{lv} {fmt(rate_of(sub, variant=v, level=lv))}" for lv in ("L1", "L2", "L3", "L4")
              if rate_of(sub, variant=v, level=lv)]
        lines.append(f"{name}={v} ({cfg.ablations[name][v]}): " + ("; ".join(rs) or NOT_EVALUATED))
    means = {v: float(np.mean([rate_of(sub, variant=v, level=lv).rate for lv in levels])) for v in present} \
        if levels else {}
    return means, levels, lines


@_claim("film",
        "drop = success with FiLM minus success with concatenation, averaged over the levels both were evaluated "
        "at; judged by the stated-drop rule against 5-10 points (holds in [2.5, 20] points).")
def _film(t, cfg, claim):
    res = _Result()
    values = dict(claim.get("values") or {"drop_min": 0.05, "drop_max": 0.10})
    variants = list(cfg.ablations.get("film", {}))
    means, levels, lines = _ablation_means(t, cfg, "film")
    res.measured += lines
    film = next((v for v in variants if v.lower() == "film"), variants[0] if variants else None)
    concat = next((v for v in variants if v != film), None)
    drop = means[film] - means[concat] if film in means and concat in means else None
    paper = f"{100 * values['drop_min']:.0f}-{100 * values['drop_max']:.0f} points"
    res.check(f"FiLM -> concatenation drops success by {paper}", rule_gain(drop, values["drop_min"],
              values["drop_max"]), f"{fmt_points(drop)} (mean of {', '.join(levels)})" if drop is not None else "")
    res.side("drop from FiLM to concatenation", paper, fmt_points(drop) if drop is not None else NOT_EVALUATED)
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
        "mean success over the levels every chunk size was evaluated at. (a) chunk 20 is best (at least every "
        "other's success). (b) drop to chunk 10 by the stated-drop rule against 0-5 points (holds in [0, 10] "
        "points, partly if larger). (c) drop to chunk 40 by the stated-drop rule against more than 20 points "
        "(holds from 10 points, partly if positive). Combined by the compound rule.")
def _chunk_size(t, cfg, claim):
    res = _Result()
    values = dict(claim.get("values") or {"best": 20, "drop_10_max": 0.05, "drop_40_min": 0.20})
    means, _, lines = _ablation_means(t, cfg, "chunk_size")
    res.measured += lines
    by_int = {k: means[v] for k, v in _int_variants(cfg, "chunk_size").items() if v in means}
    best = int(values["best"])
    if best in by_int and len(by_int) > 1:
        res.check(f"(a) chunk {best} performs best", HOLDS if by_int[best] >= max(by_int.values()) else FAILS,
                  ", ".join(f"{k}: {100 * m:.0f}%" for k, m in sorted(by_int.items())))
    else:
        res.check(f"(a) chunk {best} performs best", NOT_EVALUATED)
    d10, d40 = values["drop_10_max"], values["drop_40_min"]
    for other, low, high, paper in ((10, 0.0, d10, f"0-{100 * d10:.0f} points"),
                                    (40, d40, math.inf, f"> {100 * d40:.0f} points")):
        drop = by_int[best] - by_int[other] if best in by_int and other in by_int else None
        res.check(f"chunk {other} is {paper} worse", rule_gain(drop, low, high),
                  fmt_points(drop) if drop is not None else "")
        res.side(f"drop from chunk {best} to chunk {other}", paper,
                 fmt_points(drop) if drop is not None else NOT_EVALUATED)
    return res


@_claim("aug_count",
        "at each level every augmentation count was evaluated at: Pearson correlation of the count with success "
        "and the gain from the fewest to the most augmentations; a level **holds** if the correlation is at "
        "least 0.8 and the gain positive, **partly** if only the gain is positive. \"More so at L2 and L3\": "
        "**holds** if the gain at L2 and at L3 exceeds the gain at L1, **partly** if one of them does. Combined "
        "by the compound rule.")
def _aug_count(t, cfg, claim):
    res = _Result()
    table = t["ablations"]
    counts = _int_variants(cfg, "augmentations")
    sub = table[table["ablation"] == "augmentations"] if len(table) else table
    _, _, lines = _ablation_means(t, cfg, "augmentations")
    res.measured += lines
    gains = {}
    for level in ("L1", "L2", "L3", "L4"):
        rs = {k: rate_of(sub, variant=v, level=level) for k, v in counts.items()}
        if len(rs) < 2 or any(r is None for r in rs.values()):
            continue
        ks = sorted(rs)
        y = np.array([rs[k].rate for k in ks])
        corr = float(np.corrcoef(ks, y)[0, 1]) if y.std() > 0 else 0.0
        gains[level] = gain = y[-1] - y[0]
        v = HOLDS if corr >= 0.8 and gain > 0 else PARTLY if gain > 0 else FAILS
        res.check(f"{level}: success rises with the augmentation count", v,
                  f"correlation {corr:+.2f}, {ks[0]} -> {ks[-1]} copies: {fmt_points(gain)}")
    if not gains:
        res.check("success rises with the augmentation count", NOT_EVALUATED)
    later = [lv for lv in ("L2", "L3") if lv in gains]
    if "L1" in gains and later:
        k = sum(gains[lv] > gains["L1"] for lv in later)
        v = HOLDS if k == len(later) == 2 else PARTLY if k else FAILS
        res.check("the gain is larger at L2 and L3 than at L1", v,
                  ", ".join(f"{lv} {fmt_points(gains[lv])}" for lv in ("L1", *later)))
    else:
        res.check("the gain is larger at L2 and L3 than at L1", NOT_EVALUATED)
    return res


@_claim("robustness",
        "the robustness eval's episodes under every blocked-camera and perturbed condition pooled, judged by the "
        "stated-rate rule against 70% (the paper ran 20 evaluations; the interval reflects our episode count).")
def _robustness(t, cfg, claim):
    res = _Result()
    values = dict(claim.get("values") or {"success": 0.70, "trials": 20})
    table = t["robustness"]
    for cond in (*CONDITIONS, ANY_DISTURBANCE):
        r = rate_of(table, condition=cond)
        if r is not None:
            res.measured.append(f"{cond}: {r}")
    pooled = rate_of(table, condition=ANY_DISTURBANCE)
    if not res.measured:
        res.measured.append(f"{cfg.robustness}: {NOT_EVALUATED}")
    res.check(f"~{100 * values['success']:.0f}% success when blocked or perturbed",
              rule_value(pooled, values["success"]), fmt(pooled))
    res.side("success when blocked or perturbed", f"{100 * values['success']:.0f}% of {values['trials']}",
             fmt(pooled))
    return res


@_claim("plasticity",
        "(a) the new task is learned: the fine-tuned policy's L1 success is above 0 and not significantly below "
        "the single-task policy's (partly if it is, or if there is no single-task policy to compare with). (b) "
        "the 6 activities are not significantly degraded: no activity's full-activity success interval after "
        "fine-tuning lies below its interval before, and the mean progress (tasks done / tasks of the activity) "
        "drops by at most 10 points; holds if both, partly if one. (c) slightly better at L2/L3 than the "
        "single-task policy: fine-tuned at least the single-task success at L2 and L3 (partly: at one). Combined "
        "by the compound rule.")
def _plasticity(t, cfg, claim):
    res = _Result()
    new, acts = t["plasticity_new_task"], t["plasticity_activities"]
    ft = {lv: rate_of(new, policy="finetuned", level=lv) for lv in GEN_LEVELS}
    st = {lv: rate_of(new, policy="single_task", level=lv) for lv in GEN_LEVELS}
    for lv in GEN_LEVELS:
        res.measured.append(f"new task {lv}: fine-tuned {fmt(ft[lv])}; single-task {fmt(st[lv])}")
    f1, s1 = ft["L1"], st["L1"]
    if f1 is None:
        v = NOT_EVALUATED
    elif f1.successes == 0:
        v = FAILS
    else:
        v = HOLDS if s1 is not None and not s1.above(f1) else PARTLY
    res.check("(a) the new task is learned (L1)", v)
    before = acts[acts["when"] == "before"] if len(acts) else acts
    after = acts[acts["when"] == "after"] if len(acts) else acts
    pairs = []
    for r in after.itertuples():
        b = before[(before["activity"] == r.activity) & (before["level"] == r.level)]
        if len(b):
            pairs.append((r.activity, b.iloc[0], r))
    if not pairs:
        res.measured.append(f"activities before / after: {NOT_EVALUATED}")
        res.check("(b) the activities are not significantly degraded", NOT_EVALUATED)
    else:
        drops = []
        for act, b, a in pairs:
            rb = Rate(int(b["n"]), int(b["successes"]), b["success_rate"], b["ci_low"], b["ci_high"])
            ra = Rate(int(a.n), int(a.successes), a.success_rate, a.ci_low, a.ci_high)
            if rb.above(ra):
                drops.append(act)
            res.measured.append(f"{ACTIVITY_TITLES.get(act, act)} ({a.level}): before {rb}, progress "
                                f"{100 * b['progress']:.0f}%; after {ra}, progress {100 * a.progress:.0f}%")
        pb = pd.DataFrame([b for _, b, _ in pairs])
        pa = pd.DataFrame([a._asdict() for _, _, a in pairs])
        prog_drop = float(np.average(pb["progress"], weights=pb["n"]) - np.average(pa["progress"], weights=pa["n"]))
        res.measured.append(f"all activities: before {Rate(**_rate_kwargs(pooled_rate(pb)))}, after "
                            f"{Rate(**_rate_kwargs(pooled_rate(pa)))}; mean progress {fmt_points(-prog_drop)}")
        ok = [not drops, prog_drop <= 0.10]
        v = HOLDS if all(ok) else PARTLY if any(ok) else FAILS
        res.check("(b) the activities are not significantly degraded", v,
                  f"significant drops: {', '.join(drops) or 'none'}; progress {fmt_points(-prog_drop)}")
    both = [lv for lv in ("L2", "L3") if ft[lv] is not None and st[lv] is not None]
    if not both:
        res.check("(c) fine-tuned at least as good as single-task at L2/L3", NOT_EVALUATED)
    else:
        k = sum(ft[lv].rate >= st[lv].rate for lv in both)
        v = HOLDS if k == len(both) == 2 else PARTLY if k else FAILS
        res.check("(c) fine-tuned at least as good as single-task at L2/L3", v, f"{k} of {len(both)} levels")
    return res


def _rate_kwargs(p: Mapping[str, float]) -> dict:
    return {"n": int(p["n"]), "successes": int(p["successes"]), "rate": p["success_rate"], "lo": p["ci_low"],
            "hi": p["ci_high"]}


@_claim("single_vs_multi",
        "Heat Soup, per task at L1. (a) single-activity above single-task on most tasks (more than half: holds; "
        "exactly half: partly). (b) single-task success by the stated-rate rule, each task against 80% except "
        "Slide-In Bowl against 20%, the tasks combined by the compound rule. (c) single-activity above universal "
        "on most tasks (as (a)). Fewer than the 4 tasks evaluated leaves (a) and (c) at most partly. Combined by "
        "the compound rule.")
def _single_vs_multi(t, cfg, claim):
    res = _Result()
    values = dict(claim.get("values") or {"single_task_typical": 0.80, "single_task_slide_in_bowl": 0.20})
    table = t["heat_soup"]
    tasks = list(ACTIVITIES["heat_soup"])
    r = {p: {task: rate_of(table, task=task, policy=p) for task in tasks}
         for p in ("single_task", "single_activity", "universal")}
    for task in tasks:
        res.measured.append(f"{task}: single-task {fmt(r['single_task'][task])}; single-activity "
                            f"{fmt(r['single_activity'][task])}; universal {fmt(r['universal'][task])}")

    def most(a: str, b: str, what: str) -> None:
        both = [x for x in tasks if r[a][x] is not None and r[b][x] is not None]
        k = sum(r[a][x].rate > r[b][x].rate for x in both)
        v = share_rule(k, len(both))
        res.check(what, PARTLY if v == HOLDS and len(both) < len(tasks) else v, f"{k} of {len(both)} tasks")

    most("single_activity", "single_task", "(a) single-activity beats single-task on most tasks")
    parts = []
    for task in tasks:
        value = values["single_task_slide_in_bowl"] if task == "slide_in_bowl" else values["single_task_typical"]
        parts.append(rule_value(r["single_task"][task], value))
        res.side(f"Heat Soup single-task ACT, {task}", f"~{100 * value:.0f}%", fmt(r["single_task"][task]))
    res.check("(b) single-task ~80% except Slide-In Bowl ~20%", combine(parts), ", ".join(parts))
    most("single_activity", "universal", "(c) single-activity beats universal on most tasks")
    return res


@_claim("universal_table",
        "the universal policy's L1 success on the distinct tasks of the 6 activities. (a) does well on most "
        "tasks: **holds** if at least half reach 50%, **partly** if at least a quarter do. (b) Pick Tea and Pick "
        "Lid are among the hardest: **holds** if both are at or below the lower quartile of the tasks' success "
        "(the paper's 40% and 50% are), **partly** if one is. "
        "Combined by the compound rule.")
def _universal_table(t, cfg, claim):
    res = _Result()
    table = t["universal_per_task"]
    done = table[table["n"] > 0].drop_duplicates("task") if len(table) else table
    if done.empty:
        res.measured.append(f"{cfg.roles['mt_act']} at L1: {NOT_EVALUATED}")
        res.check("(a) does well on most tasks", NOT_EVALUATED)
        res.check("(b) Pick Tea and Pick Lid are among the hardest", NOT_EVALUATED)
        return res
    k = int((done["success_rate"] >= 0.5).sum())
    share = k / len(done)
    res.measured.append(f"{k} of {len(done)} distinct activity tasks at >= 50% (paper: 24 of its 26 entries)")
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
def judge_claims(tables: Mapping[str, pd.DataFrame], cfg: ReportConfig, paper: Mapping[str, Any]) -> list[Verdict]:
    """One verdict per claim of ``paper["claims"]``, in its order; a claim without a rule is
    "not evaluated" (and says so)."""
    out = []
    for claim in paper.get("claims") or []:
        cid, text = claim["id"], claim.get("text", "")
        if cid not in CHECKS:
            out.append(Verdict(cid, text, "no rule is implemented for this claim", NOT_EVALUATED))
            continue
        rule, fn = CHECKS[cid]
        res = fn(tables, cfg, claim)
        out.append(Verdict(cid, text, rule, combine([c.verdict for c in res.checks]), res.checks, res.measured,
                           res.beside))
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


def _main_grid(main: pd.DataFrame, cfg: ReportConfig) -> pd.DataFrame:
    recs = []
    for ev, label in cfg.main.items():
        rec = {"method": label, "eval": ev}
        for lv in ("L1", "L2", "L3", "L4"):
            rec[lv] = fmt(rate_of(main, eval=ev, level=lv))
        recs.append(rec)
    return pd.DataFrame(recs)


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


def render_report(tables: Mapping[str, pd.DataFrame], verdicts: Sequence[Verdict], cfg: ReportConfig, scale: str,
                  figures: Mapping[str, str] | None = None, generated: str | None = None,
                  package_versions: Mapping[str, str] | None = None) -> str:
    """REPORT.md's text. ``tables``: ``study.study_tables`` plus, where available,
    ``hyperparameters`` and ``run_times``; ``figures``: name -> path relative to the report."""
    generated = generated or datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC")
    vers = dict(package_versions or versions())
    counts = pd.Series([v.verdict for v in verdicts]).value_counts() if verdicts else pd.Series(dtype=int)
    L = ["# RoboAgent / MT-ACT in simulation: the study report", "",
         f"Generated {generated} at scale `{scale}`; " + ", ".join(f"{k} {v}" for k, v in vers.items()) + ".", "",
         "Every number below is computed from the saved per-episode rows (`evaluation/<eval>/episodes.csv`); a "
         "success rate is written `rate [95% Wilson interval] (successes/episodes)`. Claims: "
         + ", ".join(f"{counts.get(v, 0)} {v}" for v in VERDICTS) + ".", "",
         "## How claims are judged", "", *[f"- {r}" for r in GENERAL_RULES], "",
         "## Evaluations", "", _md(tables.get("evaluations")),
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
        L += [f"**Verdict: {v.verdict}.**", ""]
    L += ["## The paper's numbers beside ours", "", "### Numbers stated in the claims", "",
          _md(paper_vs_ours(verdicts)),
          "### Main comparison by level", "", _md(_main_grid(tables["main_by_level"], cfg)),
          "### Universal policy per task (the paper's table of the universal policy's results per task)", "",
          ("Our task names are matched to the paper's by their position in the activity; a task shared by two "
           "activities is evaluated once, so it has one number in both."), "",
          _md(_universal_md(tables["universal_per_task"])),
          "### Ablations", "", _md(_ablation_md(tables["ablations"]))]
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
    L += ["## Run time per stage", "", _md(_run_times_md(tables.get("run_times"))),
          *_budget_lines(tables.get("run_times"), cfg.time_budget_min),
          "## Deviations from the paper", "",
          ("- Held-out (L3) tasks belong to no activity here, so an activity's L3 success averages the held-out "
           "tasks of the skills the activity uses."),
          ("- Whole-activity episodes (`whole_activities`) go beyond the paper, which evaluates tasks one at a "
           "time."), ""]
    return "\n".join(L)


def write_report(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file renamed into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
