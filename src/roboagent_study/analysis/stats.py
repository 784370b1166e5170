"""The statistics behind the verdicts: success rates with Wilson intervals, differences of two
methods paired by episode, and the smallest difference a comparison's episodes can detect.

Two evaluations of the same episodes (task, level, condition and scene seed) are *paired*: a
difference of their success rates then has Newcombe's interval for paired proportions (method
10 of Newcombe 1998, "Improved confidence intervals for the difference between binomial
proportions based on paired data"), built from the two Wilson intervals and the correlation of
the outcomes. Episodes that only one side has are left out of a paired comparison; with no
episode in common the sides are compared unpaired (the same formula with no correlation,
Newcombe's hybrid score interval).

The detectable difference is the usual two-proportion power calculation in Cohen's arcsine
scale: the smallest change from the baseline's rate that a two-sided test at ``ALPHA`` finds
with probability ``POWER`` at the comparison's episode counts. It ignores the pairing, so it is
a conservative (larger) figure for paired comparisons.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np
import pandas as pd

from ..evaluation.metrics import wilson_interval

#: The columns that identify one episode across evaluations (its scene seed included).
EPISODE_KEY = ("kind", "task", "activity", "level", "condition", "seed")
ALPHA = 0.05
POWER = 0.80


@dataclass(frozen=True)
class Rate:
    """A success rate with its 95% Wilson interval."""

    n: int
    successes: int
    rate: float
    lo: float
    hi: float

    @classmethod
    def of(cls, successes: int, n: int) -> Rate:
        lo, hi = wilson_interval(int(successes), int(n))
        return cls(int(n), int(successes), successes / n if n else float("nan"), lo, hi)

    def __str__(self) -> str:
        return f"{100 * self.rate:.0f}% [{100 * self.lo:.0f}, {100 * self.hi:.0f}] ({self.successes}/{self.n})"

    def above(self, other: Rate) -> bool:
        """Higher than ``other`` with non-overlapping intervals."""
        return self.lo > other.hi


@dataclass(frozen=True)
class Difference:
    """Success of ``a`` minus success of ``b`` (rates in [0, 1]) with its 95% interval.

    paired: True when computed on the episodes both sides have (``n_a == n_b`` pairs).
    detectable: the smallest difference these episode counts detect (``detectable_difference``).
    """

    a: Rate
    b: Rate
    diff: float
    lo: float
    hi: float
    paired: bool
    detectable: float

    @property
    def both_zero(self) -> bool:
        """Neither side has a success: nothing can be said about a difference."""
        return self.a.successes == 0 and self.b.successes == 0

    def __str__(self) -> str:
        how = f"paired on {self.a.n} episodes" if self.paired else f"unpaired, {self.a.n} vs {self.b.n} episodes"
        return (f"{100 * self.diff:+.1f} points [{100 * self.lo:+.1f}, {100 * self.hi:+.1f}] ({how}: "
                f"{self.a.successes}/{self.a.n} vs {self.b.successes}/{self.b.n})")


def newcombe_interval(a: int, b: int, c: int, d: int) -> tuple[float, float]:
    """95% interval of p1 - p2 from a 2x2 table of paired outcomes: ``a`` both succeed, ``b``
    only the first, ``c`` only the second, ``d`` neither (Newcombe's method 10)."""
    n = a + b + c + d
    if n == 0 or min(a, b, c, d) < 0:
        raise ValueError(f"need non-negative counts with a positive total, got {(a, b, c, d)}")
    p1, p2 = (a + b) / n, (a + c) / n
    l1, u1 = wilson_interval(a + b, n)
    l2, u2 = wilson_interval(a + c, n)
    denom = (a + b) * (c + d) * (a + c) * (b + d)
    phi = (a * d - b * c) / math.sqrt(denom) if denom > 0 else 0.0
    return _combine(p1, p2, (l1, u1), (l2, u2), phi)


def unpaired_interval(s1: int, n1: int, s2: int, n2: int) -> tuple[float, float]:
    """95% interval of p1 - p2 of two independent samples (Newcombe's hybrid score interval)."""
    if n1 <= 0 or n2 <= 0:
        raise ValueError(f"both samples need episodes, got n1={n1}, n2={n2}")
    return _combine(s1 / n1, s2 / n2, wilson_interval(s1, n1), wilson_interval(s2, n2), 0.0)


def _combine(p1: float, p2: float, w1: tuple[float, float], w2: tuple[float, float], phi: float):
    (l1, u1), (l2, u2), d = w1, w2, p1 - p2
    lo = d - math.sqrt(max(0.0, (p1 - l1) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2) ** 2))
    hi = d + math.sqrt(max(0.0, (u1 - p1) ** 2 - 2 * phi * (u1 - p1) * (p2 - l2) + (p2 - l2) ** 2))
    return max(-1.0, lo), min(1.0, hi)


def detectable_difference(n1: int, n2: int, base: float, alpha: float = ALPHA, power: float = POWER) -> float:
    """The smallest rise above a baseline rate ``base`` (or fall below it, whichever is larger:
    near 100% only falls are possible) that ``n1`` vs ``n2`` episodes detect, two-sided at
    ``alpha`` with probability ``power`` (Cohen's h); NaN without episodes.

    >>> round(detectable_difference(40, 40, 0.0), 3)
    0.095
    """
    if n1 <= 0 or n2 <= 0:
        return float("nan")
    z = NormalDist().inv_cdf(1 - alpha / 2) + NormalDist().inv_cdf(power)
    h = z * math.sqrt(1 / n1 + 1 / n2)
    phi0 = math.asin(math.sqrt(min(1.0, max(0.0, base))))
    up = math.sin(min(math.pi / 2, phi0 + h / 2)) ** 2 - base
    down = base - math.sin(max(0.0, phi0 - h / 2)) ** 2
    return max(up, down)


def outcomes(rows: pd.DataFrame) -> pd.Series:
    """Success per episode, indexed by ``EPISODE_KEY`` (a repeated key keeps its first row)."""
    if rows is None or rows.empty:
        return pd.Series(dtype=float, index=pd.MultiIndex.from_tuples([], names=list(EPISODE_KEY)))
    keyed = rows.assign(seed=rows["seed"].astype(int)).drop_duplicates(list(EPISODE_KEY))
    return keyed.set_index(list(EPISODE_KEY))["success"].astype(int)


def difference(a_rows: pd.DataFrame, b_rows: pd.DataFrame) -> Difference | None:
    """Success of ``a_rows`` minus ``b_rows`` (episode rows), paired on the episodes both have,
    unpaired when they have none in common; None when a side has no episodes."""
    a, b = outcomes(a_rows), outcomes(b_rows)
    if a.empty or b.empty:
        return None
    common = a.index.intersection(b.index)
    if len(common):
        x, y = a.loc[common].to_numpy(), b.loc[common].to_numpy()
        both, only_a, only_b = int((x & y).sum()), int((x & (1 - y)).sum()), int(((1 - x) & y).sum())
        lo, hi = newcombe_interval(both, only_a, only_b, len(x) - both - only_a - only_b)
        ra, rb = Rate.of(int(x.sum()), len(x)), Rate.of(int(y.sum()), len(y))
        paired = True
    else:
        ra, rb = Rate.of(int(a.sum()), len(a)), Rate.of(int(b.sum()), len(b))
        lo, hi = unpaired_interval(ra.successes, ra.n, rb.successes, rb.n)
        paired = False
    return Difference(ra, rb, ra.rate - rb.rate, lo, hi, paired, detectable_difference(ra.n, rb.n, rb.rate))


def seed_spread(rates: Sequence[float]) -> str:
    """The spread of one comparison's rates over training seeds: ``min-max (sd)``, '' for one seed."""
    if len(rates) < 2:
        return ""
    r = np.asarray(rates, float)
    return f"{100 * r.min():.0f}-{100 * r.max():.0f}% over {len(r)} seeds (sd {100 * r.std(ddof=1):.1f} points)"
