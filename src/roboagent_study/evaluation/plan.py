"""The episodes of an evaluation run, each with a seed fixed by what it evaluates.

An episode is identified by (unit, level, condition, episode index), where the unit is a task
or a whole activity. Its scene seed depends on (unit, level, episode) only, so every method,
run and robustness condition meets the same scenes (paired comparisons). Seeds lie in
``[EVAL_SEED_OFFSET, 2 * EVAL_SEED_OFFSET)``, disjoint from training data seeds
(``< TRAIN_SEED_LIMIT``), as diffusion_policy keeps its evaluation seeds apart.

The randomness of a condition (which views are blocked, when and where the scene is
perturbed) comes from a second seed of (scene seed, condition), so a condition's choices are
also the same for every method.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

from ..sim.tasks import ACTIVITIES
from .config import EvalConfig

#: Training demonstrations use seeds below this.
TRAIN_SEED_LIMIT = 1_000_000
#: Evaluation seeds start here.
EVAL_SEED_OFFSET = 10_000_000

KINDS = ("task", "activity")


def _hash(text: str) -> int:
    return int.from_bytes(hashlib.blake2b(text.encode(), digest_size=8).digest(), "little")


def episode_seed(unit: str, level: str, episode: int, kind: str = "task") -> int:
    """Scene seed of episode ``episode`` of ``unit`` (a task, or an activity) at ``level``."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    return EVAL_SEED_OFFSET + _hash(f"{kind}:{unit}|{level}|{int(episode)}") % EVAL_SEED_OFFSET


def condition_seed(seed: int, condition: str) -> int:
    """Seed of a condition's random choices in the episode with scene seed ``seed``."""
    return _hash(f"{int(seed)}|{condition}") % (2**63)


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode to run.

    kind: ``task`` or ``activity``.  unit: task name, or activity name.
    level, condition, episode: what and which; seed: the scene seed (``episode_seed``).
    video: record this episode as MP4 + GIF.
    """

    kind: str
    unit: str
    level: str
    condition: str
    episode: int
    seed: int
    video: bool = False

    @property
    def key(self) -> tuple[str, str, str, str, int]:
        """Identity within one run (what resuming matches on)."""
        return (self.kind, self.unit, self.level, self.condition, self.episode)

    @property
    def tasks(self) -> tuple[str, ...]:
        """The tasks the episode issues, in order."""
        return ACTIVITIES[self.unit] if self.kind == "activity" else (self.unit,)

    def describe(self) -> str:
        return f"{self.kind} {self.unit} level {self.level} condition {self.condition} episode {self.episode} " \
               f"seed {self.seed}"


def plan_episodes(config: EvalConfig) -> list[EpisodeSpec]:
    """Every episode of ``config``, ordered level, unit, condition, episode."""
    specs: list[EpisodeSpec] = []
    for level in config.levels:
        n = config.episodes_at(level)
        n_act = config.activity_episodes or n
        videos_left = config.videos_per_level
        units = [("task", t, n) for t in config.tasks_at(level)]
        units += [("activity", a, n_act) for a in config.activities_at(level)]
        # Videos: the first episode of successive units under the first condition, then more.
        video_keys = set()
        for ep in range(max(n, n_act)):
            for kind, unit, count in units:
                if videos_left and ep < count:
                    video_keys.add((kind, unit, ep))
                    videos_left -= 1
        for kind, unit, count in units:
            for cond in config.conditions:  # activities run under every condition too
                for ep in range(count):
                    video = cond == config.conditions[0] and (kind, unit, ep) in video_keys
                    specs.append(EpisodeSpec(kind, unit, level, cond, ep, episode_seed(unit, level, ep, kind), video))
    return specs


def group_jobs(specs: list[EpisodeSpec], batch: int) -> list[list[EpisodeSpec]]:
    """Jobs of up to ``batch`` task episodes of the same task, level and condition (stepped in
    lockstep by one worker); activity and video episodes run alone.

    Grouping depends on the plan only, never on the number of workers, so a batched policy sees
    the same batches in a serial and a parallel run.
    """
    jobs: list[list[EpisodeSpec]] = []
    open_: dict[tuple, list[EpisodeSpec]] = {}
    for s in specs:
        if batch == 1 or s.kind == "activity" or s.video:
            jobs.append([s])
            continue
        k = (s.unit, s.level, s.condition)
        cur = open_.setdefault(k, [])
        cur.append(s)
        if len(cur) == batch:
            jobs.append(cur)
            open_[k] = []
    jobs.extend(j for j in open_.values() if j)
    return jobs
