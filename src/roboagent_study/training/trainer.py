"""One trainer for every registered policy.

AdamW (optionally a separate backbone learning rate), gradient clipping, a constant or
warmup + cosine learning-rate schedule, a validation loss every ``eval_every_epochs`` epochs,
``best.pt`` (lowest validation loss) and ``last.pt`` checkpoints (also every
``checkpoint_every_min`` minutes), snapshots of the weights at given samples or minutes,
``metrics.csv`` and a progress line every few seconds (``training.progress``; the same lines in
``train.log``). Seeded and deterministic on the CPU: ``resume=True`` continues an interrupted
run to the same weights an uninterrupted run reaches, also from the middle of an epoch. (With
``num_workers > 0`` and a dataset that draws random numbers, e.g. augmentation, a mid-epoch
resume restarts the workers' random streams, so it is exact only at epoch boundaries.)

Three measures of how much a run trained, each in ``metrics.csv``: ``samples`` (training
samples seen), ``epochs_seen`` (frame-epochs: samples / the training set's samples, one per
logged timestep) and ``trajectory_epochs`` (samples / the training set's trajectories: the
release's epoch, whose dataset is indexed by trajectory with one random timestep each; the
paper's 2,000 epochs are these).

The run folder holds what the run computed and nothing of how fast (so that the eval stages,
which depend on it, see the same bytes when the same run is trained again): the checkpoints,
``metrics.csv`` (losses, learning rate, samples seen), ``snapshots.json`` and the config. The
wall clock goes to the run's *timings folder* (``timings_dir``; by default the run folder itself,
the DVC train stages give one of its own): ``timings.csv`` (wall seconds and samples/s of every
logged row), ``train.log`` (the progress lines) and ``clock.json`` (the wall time at the last
``last.pt`` and at each snapshot). A resumed run continues its clock from ``clock.json``.

Where the run's weights depend on the clock (``clocked``: a ``time_budget_min``, a snapshot at
minutes), the clock is part of what the run computed: its checkpoints record ``wall_s`` as
well, and a resume reads it from there (exactly the time the checkpoint was taken at). Every
other run's checkpoints record ``wall_s: None``: a finished run's files are then a function of
its config, code and data alone.

Data parallel: run the entry point under ``torchrun --nproc_per_node N``; the trainer notices
the initialised process group, wraps the policy in ``DistributedDataParallel`` (gloo on the CPU)
and shards every epoch with a ``DistributedSampler``. ``batch_size`` is the *global* batch,
split evenly across the processes, so N processes follow the same schedule as one.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import os
import random
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
from torch.utils.data import DataLoader, Dataset, DistributedSampler, Sampler, Subset, default_collate

from roboagent_study.data.files import write_json_atomic
from roboagent_study.policies.base import QPOS, Policy, config_from_dict, config_to_dict
from roboagent_study.policies.precision import PRECISIONS, autocast, resolve_precision
from roboagent_study.training.checkpoint import (
    capture_rng_state,
    load_checkpoint,
    restore_rng_state,
    save_checkpoint,
)
from roboagent_study.training.progress import DEFAULT_EVERY_S, ProgressLine

LR_SCHEDULES = ("constant", "cosine")
LAST, BEST = "last.pt", "best.pt"
#: The weights at the run's comparison group's budget, for a run that trains on past it
#: (``budget_snapshot``): what the group's equal-budget comparisons evaluate.
BUDGET = "budget.pt"
#: How a ``budget_snapshot`` is measured (``training.train.BUDGET_MEASURES``).
SNAPSHOT_MEASURES = ("samples", "epochs", "trajectory_epochs", "minutes")


def snapshot_name(minutes: float) -> str:
    """File name of the weights kept at ``minutes`` of training: ``snapshot_5min.pt``."""
    return f"snapshot_{minutes:g}min.pt"


def samples_snapshot_name(samples: int) -> str:
    """File name of the weights kept once ``samples`` training samples were seen:
    ``snapshot_20000samples.pt``."""
    return f"snapshot_{int(samples)}samples.pt"


METRICS = "metrics.csv"
METRIC_COLUMNS = ("epoch", "step", "train_loss", "val_loss", "lr", "grad_norm", "samples", "epochs_seen",
                  "trajectory_epochs")
#: The wall clock of the logged rows (``timings.csv`` of the timings folder, one row per row of
#: ``metrics.csv``): seconds since the run began (resumed segments included) and the training
#: speed of the window the row closes (empty on validation rows).
TIMINGS = "timings.csv"
TIMING_COLUMNS = ("step", "samples", "wall_s", "samples_per_s")
#: The run's clock (timings folder): ``{"last": {"step", "wall_s"}, "snapshots": {name: {"step", "wall_s"}}}``.
CLOCK = "clock.json"
#: Every snapshot a run kept (``snapshot_*.pt``, ``budget.pt``): where it was taken (samples, step,
#: epochs; the wall seconds are in ``CLOCK``), read by ``train-summary`` without loading a checkpoint.
SNAPSHOTS = "snapshots.json"
#: The progress lines of the run (``training.progress``), appended across resumed segments (timings folder).
TRAIN_LOG = "train.log"

#: Trainer options that may differ when resuming; every other one must match the checkpoint. The
#: budget (epochs, max_steps, max_trajectory_epochs, time_budget_min) may change only under a
#: constant learning rate: a cosine follows the run's length (``Trainer._resume``).
RESUMABLE_CHANGES = frozenset({
    "epochs", "max_steps", "max_trajectory_epochs", "time_budget_min", "checkpoint_every_steps",
    "checkpoint_every_min", "snapshot_minutes", "snapshot_samples", "budget_snapshot", "log_every_steps",
    "eval_every_epochs", "num_workers", "device", "num_threads", "progress", "progress_every_s",
})
#: Options that change how a run is carried out, never what it computes.
OPERATIONAL = frozenset({"checkpoint_every_steps", "checkpoint_every_min", "num_workers", "device", "num_threads",
                         "progress", "progress_every_s"})


@dataclass
class TrainerConfig:
    """How to train (shared by every policy).

    epochs: passes over the training set, every logged timestep once (frame-epochs).
    max_steps: stop after this many optimizer steps (None: epochs decide); whichever comes
        first ends the run.
    max_trajectory_epochs: stop once the samples seen reach this many times the training set's
        trajectories (the release's epoch: one sample per trajectory; paper: 2000). None: no
        such limit.
    batch_size: global batch size, split across DDP processes (paper table: 8; release: 64).
    val_batch_size: batch size of the validation pass (None: batch_size).
    val_max_samples: validate on at most this many samples, evenly spaced over the validation
        set and the same ones every time (None: all of it; a 7k-sample pass costs ~1 min on CPU).
    lr: AdamW learning rate (paper: 1e-5).
    backbone_lr: learning rate of the policy's ``backbone_parameters()`` (None: lr).
    weight_decay: AdamW weight decay (release: 1e-4), on every parameter as in the release.
    grad_clip_norm: clip the global gradient norm to this (None: no clipping; the release does
        not clip, 10 is LeRobot's default and only bites on rare spikes).
    lr_schedule: "constant" (the release) or "cosine" (decay to ``min_lr_ratio * lr`` at the
        run's end: its last step or, under ``time_budget_min``, the end of the budget, whichever
        comes first), both after ``warmup_steps`` of linear warm-up.
    warmup_steps: optimizer steps of linear warm-up from 0.
    min_lr_ratio: the cosine schedule's final learning rate as a fraction of lr.
    num_workers: DataLoader worker processes per training process.
    seed: seeds parameters' training noise (dropout, CVAE sampling), shuffling and workers.
    eval_every_epochs: validation loss every this many epochs (and at the end of the run).
    time_budget_min: stop cleanly (validate, save) once the run's wall time, resumed segments
        included, passes this many minutes (None: no budget).
    checkpoint_every_steps: also write ``last.pt`` every this many steps (None: at epoch ends).
    checkpoint_every_min: also write ``last.pt`` every this many minutes of wall time, so a
        killed run loses at most that much (None: no time-based checkpoints; a short run's
        epoch can be longer than the whole run).
    snapshot_minutes: wall-clock minutes at which the weights are also kept as
        ``snapshot_<m>min.pt`` (success against training time, from one run). One past the
        run's time budget is refused at start.
    snapshot_samples: training samples seen at which the weights are also kept as
        ``snapshot_<n>samples.pt`` (success against training, by a measure that does not
        depend on the machine). One past the run's total samples is refused at start.
    budget_snapshot: ``{measure: value}`` (one of ``SNAPSHOT_MEASURES``: samples, epochs,
        trajectory_epochs, minutes), the budget of the run's comparison group when the run trains
        on past it: the weights there are kept as ``budget.pt``, the ones the group's
        equal-budget comparisons evaluate (None: no such snapshot).
    log_every_steps: write a training row to metrics.csv every this many steps.
    device: "auto" (CUDA when available), "cpu" or "cuda".
    num_threads: torch intra-op threads (None: every core this process may run on). The run
        records the number it used (``TrainResult.num_threads``, the checkpoints' trainer state).
    deterministic: ``torch.use_deterministic_algorithms(True, warn_only=True)`` during fit.
    progress: print a progress line (samples seen of the run's total, loss, samples/s, time
        left) every ``progress_every_s`` seconds to stderr and ``train.log`` (rank 0 only).
    progress_every_s: seconds between two progress lines.
    precision: "fp32", "bf16" (autocast of the forward pass; weights, gradients and AdamW stay
        fp32) or "auto" (bf16 where the device has it natively, else fp32;
        ``policies.precision``). The run records what it used: ``precision`` in every
        checkpoint's trainer state and in the ``TrainResult``. A run resumes in the precision it
        started in (bf16 resumes exactly, as fp32 does).
    channels_last: keep the policy's 4-D weights (convolutions) channels-last (NHWC), the
        layout oneDNN's CPU convolutions run fastest in.
    """

    epochs: int = 2000
    max_steps: int | None = None
    max_trajectory_epochs: float | None = None
    batch_size: int = 8
    val_batch_size: int | None = None
    val_max_samples: int | None = None
    lr: float = 1e-5
    backbone_lr: float | None = None
    weight_decay: float = 1e-4
    grad_clip_norm: float | None = 10.0
    lr_schedule: str = "constant"
    warmup_steps: int = 0
    min_lr_ratio: float = 0.0
    num_workers: int = 0
    seed: int = 0
    eval_every_epochs: int = 1
    time_budget_min: float | None = None
    checkpoint_every_steps: int | None = None
    checkpoint_every_min: float | None = 2.0
    snapshot_minutes: tuple[float, ...] = ()
    snapshot_samples: tuple[int, ...] = ()
    budget_snapshot: Mapping[str, float] | None = None
    log_every_steps: int = 10
    device: str = "auto"
    num_threads: int | None = None
    deterministic: bool = True
    progress: bool = True
    progress_every_s: float = DEFAULT_EVERY_S
    precision: str = "fp32"
    channels_last: bool = False

    def __post_init__(self) -> None:
        def need(cond: bool, msg: str) -> None:
            if not cond:
                raise ValueError(msg)
        self.snapshot_minutes = tuple(sorted(float(m) for m in (self.snapshot_minutes or ())))
        need(all(m > 0 for m in self.snapshot_minutes),
             f"snapshot_minutes must be > 0, got {list(self.snapshot_minutes)}")
        samples = list(self.snapshot_samples or ())
        need(all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in samples),
             f"snapshot_samples must be whole numbers of samples >= 1, got {samples}")
        self.snapshot_samples = tuple(sorted(int(n) for n in samples))
        if self.budget_snapshot is not None:
            spec = self.budget_snapshot
            need(isinstance(spec, Mapping) and len(spec) == 1 and next(iter(spec)) in SNAPSHOT_MEASURES,
                 f"budget_snapshot must be one {{measure: value}} with a measure of {list(SNAPSHOT_MEASURES)}, "
                 f"got {spec!r}")
            (measure, value), = spec.items()
            need(not isinstance(value, bool) and isinstance(value, (int, float)) and value > 0,
                 f"budget_snapshot.{measure} must be a positive number, got {value!r}")
            self.budget_snapshot = {str(measure): float(value)}
        need(self.max_trajectory_epochs is None or self.max_trajectory_epochs > 0,
             f"max_trajectory_epochs must be > 0 or null, got {self.max_trajectory_epochs}")
        need(self.checkpoint_every_min is None or self.checkpoint_every_min > 0,
             f"checkpoint_every_min must be > 0 or null, got {self.checkpoint_every_min}")
        need(self.progress_every_s > 0, f"progress_every_s must be > 0, got {self.progress_every_s}")

        need(self.epochs >= 1, f"epochs must be >= 1, got {self.epochs}")
        need(self.max_steps is None or self.max_steps >= 1, f"max_steps must be >= 1 or null, got {self.max_steps}")
        need(self.batch_size >= 1, f"batch_size must be >= 1, got {self.batch_size}")
        need(self.val_batch_size is None or self.val_batch_size >= 1,
             f"val_batch_size must be >= 1 or null, got {self.val_batch_size}")
        need(self.val_max_samples is None or self.val_max_samples >= 1,
             f"val_max_samples must be >= 1 or null, got {self.val_max_samples}")
        need(self.lr > 0, f"lr must be > 0, got {self.lr}")
        need(self.backbone_lr is None or self.backbone_lr >= 0, f"backbone_lr must be >= 0, got {self.backbone_lr}")
        need(self.weight_decay >= 0, f"weight_decay must be >= 0, got {self.weight_decay}")
        need(self.grad_clip_norm is None or self.grad_clip_norm > 0,
             f"grad_clip_norm must be > 0 or null, got {self.grad_clip_norm}")
        need(self.lr_schedule in LR_SCHEDULES, f"lr_schedule must be one of {LR_SCHEDULES}, got {self.lr_schedule!r}")
        need(self.warmup_steps >= 0, f"warmup_steps must be >= 0, got {self.warmup_steps}")
        need(0 <= self.min_lr_ratio <= 1, f"min_lr_ratio must be in [0, 1], got {self.min_lr_ratio}")
        need(self.num_workers >= 0, f"num_workers must be >= 0, got {self.num_workers}")
        need(self.eval_every_epochs >= 1, f"eval_every_epochs must be >= 1, got {self.eval_every_epochs}")
        need(self.time_budget_min is None or self.time_budget_min >= 0,
             f"time_budget_min must be >= 0 or null, got {self.time_budget_min}")
        need(self.checkpoint_every_steps is None or self.checkpoint_every_steps >= 1,
             f"checkpoint_every_steps must be >= 1 or null, got {self.checkpoint_every_steps}")
        need(self.log_every_steps >= 1, f"log_every_steps must be >= 1, got {self.log_every_steps}")
        need(self.device in ("auto", "cpu", "cuda"), f"device must be auto, cpu or cuda, got {self.device!r}")
        need(self.num_threads is None or self.num_threads >= 1, f"num_threads must be >= 1, got {self.num_threads}")
        need(self.precision in PRECISIONS, f"precision must be one of {PRECISIONS}, got {self.precision!r}")

    @classmethod
    def from_dict(cls, params: Mapping[str, Any] | None) -> TrainerConfig:
        return config_from_dict(cls, params)


@dataclass
class TrainResult:
    run_dir: Path
    last_checkpoint: Path
    best_checkpoint: Path | None
    global_step: int
    epoch: int
    best_metric: float | None
    stop_reason: str  # "epochs" | "max_steps" | "trajectory_epochs" | "time_budget"
    wall_s: float
    precision: str = "fp32"  # what the forward passes ran in ("fp32" / "bf16")
    samples: int = 0  # training samples seen
    num_threads: int = 0  # torch intra-op threads it ran with


def _append_csv_row(path: Path, columns: tuple[str, ...], row: Mapping[str, Any]) -> None:
    """Append ``row`` (its ``columns``; None as empty) to the CSV at ``path``, with a header when
    the file is new; a log begun by earlier code keeps its own columns."""
    new = not path.exists()
    if not new:
        with path.open(newline="") as f:
            columns = tuple(next(csv.reader(f), columns))
    with path.open("a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        if new:
            w.writeheader()
        w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})


def read_clock(timings_dir: str | os.PathLike) -> dict[str, Any]:
    """A run's ``clock.json`` (``CLOCK``) in ``timings_dir``; empty where there is none."""
    path = Path(timings_dir) / CLOCK
    return json.loads(path.read_text()) if path.is_file() else {}


def trajectory_count(dataset: Dataset) -> int:
    """The trajectories of a training set: its ``episode_lengths`` (the RoboSet dataset's
    trials, augmented copies included), else one per sample (a dataset without episodes)."""
    lengths = getattr(dataset, "episode_lengths", None)
    return len(lengths) if lengths is not None else len(dataset)


def all_cores() -> int:
    """The cores this process may run on (its CPU affinity; ``os.cpu_count()`` without one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # no affinity on this platform
        return os.cpu_count() or 1


def seed_everything(seed: int) -> None:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)


def _seed_worker(worker_id: int) -> None:  # DataLoader workers: numpy / random from torch's seed
    seed = torch.initial_seed() % 2**32
    np.random.seed(seed)
    random.seed(seed)


class _SkipSampler(Sampler):
    """The first ``skip`` indices of ``sampler`` left out: resumes an epoch mid-way."""

    def __init__(self, sampler: Sampler, skip: int):
        self.sampler, self.skip = sampler, skip

    def __iter__(self):
        return itertools.islice(iter(self.sampler), self.skip, None)

    def __len__(self) -> int:
        return max(0, len(self.sampler) - self.skip)


def _lr_lambda(schedule: str, warmup: int, total: int, min_ratio: float,
               time_progress: Callable[[], float] | None = None):
    """The learning-rate factor after ``step`` optimizer steps. The cosine follows the run's
    progress: steps over ``total`` or, when ``time_progress`` is given (the share of a time
    budget spent), whichever of the two is further along."""
    def factor(step: int) -> float:  # step = optimizer steps taken so far
        if warmup and step < warmup:
            return (step + 1) / warmup
        if schedule == "constant":
            return 1.0
        progress = (step - warmup) / max(1, total - warmup)
        if time_progress is not None:
            progress = max(progress, time_progress())
        progress = min(1.0, progress)
        return min_ratio + (1 - min_ratio) * 0.5 * (1 + math.cos(math.pi * progress))

    return factor


@dataclass
class _DistInfo:
    world_size: int = 1
    rank: int = 0
    local_rank: int = 0

    @classmethod
    def current(cls) -> _DistInfo:
        if dist.is_available() and dist.is_initialized():
            return cls(dist.get_world_size(), dist.get_rank(), int(os.environ.get("LOCAL_RANK", 0)))
        return cls()

    @property
    def main(self) -> bool:
        return self.rank == 0


class Trainer:
    """Train ``policy`` on ``train_dataset`` (items follow the batch contract of
    ``policies.base``), validating on ``val_dataset`` (may be None or empty), writing to
    ``run_dir``.

    ``resume=True`` continues from ``run_dir/last.pt`` (a fresh start if there is none); without
    it a run folder that already holds a checkpoint is refused rather than overwritten. The
    trainer re-seeds the global RNGs (``seed + rank``) when it is built. ``timings_dir``: where
    the wall clock goes (``TIMINGS``, ``TRAIN_LOG``, ``CLOCK``; None: ``run_dir``), a folder
    outside the run's when the run folder must be a function of the run's inputs (a DVC output).
    """

    def __init__(
        self,
        policy: Policy,
        train_dataset: Dataset,
        val_dataset: Dataset | None,
        config: TrainerConfig,
        run_dir: str | os.PathLike,
        resume: bool = False,
        timings_dir: str | os.PathLike | None = None,
    ):
        self.cfg = cfg = config
        self.dist = _DistInfo.current()
        self.run_dir = Path(run_dir)
        self.timings_dir = self.run_dir if timings_dir is None else Path(timings_dir)
        self.policy = policy
        self.train_dataset, self.val_dataset = train_dataset, val_dataset

        if cfg.batch_size % self.dist.world_size:
            raise ValueError(
                f"batch_size={cfg.batch_size} must be divisible by the number of processes "
                f"({self.dist.world_size})"
            )
        self.rank_batch = cfg.batch_size // self.dist.world_size
        val_bs = cfg.val_batch_size or cfg.batch_size
        self.rank_val_batch = max(1, val_bs // self.dist.world_size)
        if len(train_dataset) == 0:
            raise ValueError("the training set is empty")
        self._check_data(train_dataset, "training")
        if val_dataset is not None and len(val_dataset) > 0:
            self._check_data(val_dataset, "validation")

        if cfg.device == "auto":
            dev = "cuda" if torch.cuda.is_available() else "cpu"
        else:
            dev = cfg.device
        if dev == "cuda":
            if not torch.cuda.is_available():
                raise ValueError("device='cuda' but CUDA is not available")
            self.device = torch.device("cuda", self.dist.local_rank)
            torch.cuda.set_device(self.device)
        else:
            self.device = torch.device("cpu")
        torch.set_num_threads(cfg.num_threads if cfg.num_threads is not None else all_cores())
        self.num_threads = torch.get_num_threads()
        policy.to(self.device)
        if cfg.channels_last:
            policy.to(memory_format=torch.channels_last)
        self.precision = resolve_precision(cfg.precision, self.device)

        self.sampler = DistributedSampler(
            train_dataset, num_replicas=self.dist.world_size, rank=self.dist.rank,
            shuffle=True, seed=cfg.seed, drop_last=False,
        )
        self.steps_per_epoch = math.ceil(len(self.sampler) / self.rank_batch)
        self.samples_per_epoch = len(self.sampler) * self.dist.world_size
        self.n_train, self.n_trajectories = len(train_dataset), trajectory_count(train_dataset)
        self.total_steps = cfg.epochs * self.steps_per_epoch
        if cfg.max_steps is not None:
            self.total_steps = min(self.total_steps, cfg.max_steps)
        if cfg.max_trajectory_epochs is not None:
            self.total_steps = min(self.total_steps,
                                   self._steps_for(math.ceil(cfg.max_trajectory_epochs * self.n_trajectories)))
        self.total_samples = self.samples_at(self.total_steps)
        self._check_snapshots()

        backbone = {id(p) for p in policy.backbone_parameters()}
        rest = [p for p in policy.parameters() if id(p) not in backbone and p.requires_grad]
        groups = [{"params": rest, "lr": cfg.lr}]
        bb = [p for p in policy.backbone_parameters() if p.requires_grad]
        if bb:
            groups.append({"params": bb, "lr": cfg.backbone_lr if cfg.backbone_lr is not None else cfg.lr})
        # fused: one kernel per step instead of a loop over the tensors, the same update
        self.optimizer = torch.optim.AdamW(groups, lr=cfg.lr, weight_decay=cfg.weight_decay, fused=True)
        self._budget_clock = 0.0  # wall seconds the cosine follows under a time budget
        self.scheduler = torch.optim.lr_scheduler.LambdaLR(
            self.optimizer,
            _lr_lambda(cfg.lr_schedule, cfg.warmup_steps, self.total_steps, cfg.min_lr_ratio,
                       self._budget_spent if cfg.time_budget_min else None),
        )

        self.model: torch.nn.Module = policy
        if self.dist.world_size > 1:
            self.model = torch.nn.parallel.DistributedDataParallel(
                policy, device_ids=[self.device.index] if self.device.type == "cuda" else None
            )

        self.epoch = 0
        self.step_in_epoch = 0
        self.global_step = 0
        self.best_metric: float | None = None
        self.wall_s = 0.0
        # Each process its own noise stream, independent of how much RNG building the model used.
        seed_everything(cfg.seed + self.dist.rank)

        self.snapshots: dict[str, dict[str, Any]] = {}
        self.clock: dict[str, Any] = {"last": None, "snapshots": {}}  # CLOCK
        last = self.run_dir / LAST
        if resume and last.exists():
            self._resume(last)
        elif last.exists():
            raise ValueError(f"{self.run_dir} already holds a run ({LAST}); resume it or use another run folder")
        elif self.dist.main:
            self.run_dir.mkdir(parents=True, exist_ok=True)
            self.timings_dir.mkdir(parents=True, exist_ok=True)
            for name in (METRICS, SNAPSHOTS, TRAIN_LOG, BUDGET):  # a fresh run: nothing of an earlier one
                (self.run_dir / name).unlink(missing_ok=True)
            for name in (TIMINGS, TRAIN_LOG, CLOCK):
                (self.timings_dir / name).unlink(missing_ok=True)
            for old in self.run_dir.glob("snapshot_*.pt"):
                old.unlink()
        self._budget_clock = self.wall_s
        self._checkpoint_wall = self.wall_s  # wall seconds of the last time-based last.pt
        if not (resume and last.exists()):
            # Data-fitted state (BeT's action clusters) on a fresh run; a resumed run has it in
            # its checkpoint. Every rank fits on the whole training set with the policy's own
            # seed, so all ranks agree without communicating.
            policy.prepare_for_training(train_dataset)

    # --- how far a run is -------------------------------------------------------------------
    def samples_at(self, step: int) -> int:
        """Training samples seen after ``step`` optimizer steps: whole epochs plus the batches
        of the current one (an epoch's last batch may be short)."""
        epochs, rest = divmod(step, self.steps_per_epoch)
        return epochs * self.samples_per_epoch + min(self.samples_per_epoch, rest * self.cfg.batch_size)

    def _steps_for(self, samples: int) -> int:
        """The fewest optimizer steps after which ``samples`` training samples were seen."""
        epochs, rest = divmod(max(1, samples), self.samples_per_epoch)
        return epochs * self.steps_per_epoch + math.ceil(rest / self.cfg.batch_size)

    @property
    def clocked(self) -> bool:
        """Whether the run's weights depend on the wall clock: a time budget, a snapshot at
        minutes (its checkpoints then record ``wall_s``; see the module docstring)."""
        cfg = self.cfg
        return bool(cfg.time_budget_min is not None or cfg.snapshot_minutes
                    or (cfg.budget_snapshot is not None and "minutes" in cfg.budget_snapshot))

    @property
    def samples_seen(self) -> int:
        return self.epoch * self.samples_per_epoch + min(self.samples_per_epoch,
                                                         self.step_in_epoch * self.cfg.batch_size)

    def _budget_due(self) -> tuple[str, float] | None:
        """``budget_snapshot`` as ("samples", n) or ("minutes", m): epochs are samples here."""
        if self.cfg.budget_snapshot is None:
            return None
        (measure, value), = self.cfg.budget_snapshot.items()
        if measure == "minutes":
            return "minutes", value
        per = {"samples": 1, "epochs": self.n_train, "trajectory_epochs": self.n_trajectories}[measure]
        return "samples", float(math.ceil(value * per))

    def _check_snapshots(self) -> None:
        """Refuse, before any step, a snapshot the run can never reach: samples past its total
        samples, minutes past its time budget (without a time budget the minutes cannot be
        checked; ``fit`` says which snapshot never came)."""
        cfg = self.cfg
        budget_min = cfg.time_budget_min
        total = f"the run trains {self.total_samples:,} samples ({self.total_steps:,} steps of {cfg.batch_size})"
        late = [n for n in cfg.snapshot_samples if n > self.total_samples]
        if late:
            raise ValueError(f"snapshot_samples {late} fall after the run's end: {total}")
        if budget_min is not None:
            late_min = [m for m in cfg.snapshot_minutes if m > budget_min]
            if late_min:
                raise ValueError(f"snapshot_minutes {late_min} fall after the run's end: its time budget is "
                                 f"{budget_min:g} min")
        due = self._budget_due()
        if due is not None:
            kind, value = due
            if kind == "samples" and value > self.total_samples:
                raise ValueError(f"budget_snapshot {cfg.budget_snapshot} ({value:,.0f} samples) falls after the "
                                 f"run's end: {total}")
            if kind == "minutes" and budget_min is not None and value > budget_min:
                raise ValueError(f"budget_snapshot {cfg.budget_snapshot} falls after the run's end: its time "
                                 f"budget is {budget_min:g} min")

    # ----------------------------------------------------------------------------------------
    def _check_data(self, dataset: Dataset, what: str) -> None:
        try:
            self.policy.check_batch(default_collate([dataset[0]]))
        except ValueError as err:
            raise ValueError(f"the {what} data does not fit the {self.policy.name} config: {err}") from None

    def _resume(self, path: Path) -> None:
        ckpt = load_checkpoint(path)
        if ckpt["policy_name"] != self.policy.name:
            raise ValueError(
                f"{path} is a checkpoint of a {ckpt['policy_name']!r} policy, not {self.policy.name!r}"
            )
        ours = self.policy.config_dict()
        diff = sorted(k for k in set(ours) | set(ckpt["policy_config"])
                      if ours.get(k) != ckpt["policy_config"].get(k))
        if diff:
            raise ValueError(f"{path} was trained with another {self.policy.name} config; differing options: {diff}")
        if ckpt["norm_stats"] != self.policy.norm_stats:
            raise ValueError(f"{path} was trained with other normalisation statistics (did the data change?)")
        ts = ckpt["trainer_state"]
        if ts is None:
            raise ValueError(f"{path} has no trainer state to resume from")
        old = ts["trainer_config"]
        new = config_to_dict(self.cfg)
        changed = sorted(k for k in new if k not in RESUMABLE_CHANGES and old.get(k) != new[k])
        if changed:
            raise ValueError(f"cannot resume {path} with different trainer options {changed}")
        if ts.get("precision", "fp32") != self.precision:
            raise ValueError(f"{path} was trained in {ts.get('precision', 'fp32')}, but precision={self.cfg.precision!r} "
                             f"means {self.precision} here; set trainer.precision to {ts.get('precision', 'fp32')!r} to resume")
        if ts["world_size"] != self.dist.world_size:
            raise ValueError(f"{path} was written by {ts['world_size']} processes, resuming with {self.dist.world_size}")
        before = (ts.get("n_train"), ts.get("n_trajectories"))
        if before[0] is not None and before != (self.n_train, self.n_trajectories):
            raise ValueError(f"{path} was trained on {before[0]} samples of {before[1]} trajectories; the training set "
                             f"now has {self.n_train} of {self.n_trajectories} (did the data change?)")
        if self.cfg.lr_schedule == "cosine":  # the schedule follows the run's length: it must not change
            length = {"total_steps": self.total_steps, "time_budget_min": self.cfg.time_budget_min}
            old_length = {"total_steps": ts.get("total_steps", self.total_steps),
                          "time_budget_min": old.get("time_budget_min")}
            if length != old_length:
                raise ValueError(f"cannot resume {path} with another budget ({old_length} -> {length}): its cosine "
                                 "learning rate follows the run's length, so the resumed run would not be the run "
                                 "a fresh start trains; use another run folder")
        self.policy.load_state_dict(ckpt["state_dict"])
        self.optimizer.load_state_dict(ts["optimizer"])
        self.scheduler.load_state_dict(ts["scheduler"])
        self.epoch, self.step_in_epoch = ts["epoch"], ts["step_in_epoch"]
        self.global_step, self.best_metric = ts["global_step"], ts["best_metric"]
        restore_rng_state(ts["rng"][self.dist.rank])
        snaps = self.run_dir / SNAPSHOTS
        if snaps.is_file():  # the snapshots kept before the interruption (files written after last.pt stay)
            self.snapshots = {k: v for k, v in json.loads(snaps.read_text()).items() if (self.run_dir / k).is_file()}
        clock = read_clock(self.timings_dir)
        self.clock["snapshots"] = {k: v for k, v in dict(clock.get("snapshots") or {}).items() if k in self.snapshots}
        self.wall_s = ts["wall_s"] if ts.get("wall_s") is not None else self._clock_at(clock, self.global_step)
        if self.dist.main:
            self.timings_dir.mkdir(parents=True, exist_ok=True)
            self._truncate_metrics(self.global_step)

    def _clock_at(self, clock: Mapping[str, Any], step: int) -> float:
        """The wall seconds at ``step`` (the resumed checkpoint's), for a run whose checkpoints do
        not record them: ``clock.json``'s, else the last timed row at or before ``step``, else 0
        (the timings folder is gone: the run's time counts from this segment on)."""
        last = clock.get("last") or {}
        if last.get("step") == step and last.get("wall_s") is not None:
            return float(last["wall_s"])
        path = self.timings_dir / TIMINGS
        if path.is_file():
            with path.open(newline="") as f:
                rows = [r for r in csv.DictReader(f) if r.get("wall_s") and int(r["step"]) <= step]
            if rows:
                return float(rows[-1]["wall_s"])
        return 0.0

    def _trainer_state(self, finished: bool) -> dict[str, Any]:
        rng = capture_rng_state()
        if self.dist.world_size > 1:
            all_rng: list[Any] = [None] * self.dist.world_size
            dist.all_gather_object(all_rng, rng)
        else:
            all_rng = [rng]
        return {
            "epoch": self.epoch,
            "step_in_epoch": self.step_in_epoch,
            "global_step": self.global_step,
            "best_metric": self.best_metric,
            "wall_s": self._recorded_wall(),
            "world_size": self.dist.world_size,
            "finished": finished,
            "optimizer": self.optimizer.state_dict(),
            "scheduler": self.scheduler.state_dict(),
            "rng": all_rng,
            "trainer_config": config_to_dict(self.cfg),
            "precision": self.precision,
            "num_threads": self.num_threads,
            "total_steps": self.total_steps,
            "n_train": self.n_train,
            "n_trajectories": self.n_trajectories,
        }

    def _save(self, name: str, finished: bool = False) -> Path:
        """Write ``name``: last.pt with the full trainer state (to resume from), best.pt with the
        counters only (to evaluate; no optimizer moments, a third of the size)."""
        if name == LAST:
            state = self._trainer_state(finished)  # collective under DDP: every rank calls it
        else:
            state = {"epoch": self.epoch, "global_step": self.global_step, "best_metric": self.best_metric,
                     "wall_s": self._recorded_wall(), "precision": self.precision, "samples": self.samples_seen}
        path = self.run_dir / name
        if self.dist.main:
            save_checkpoint(path, self.policy, state)
            if name == LAST:
                self.clock["last"] = {"step": self.global_step, "wall_s": self.wall_s}
                self._write_clock()
        if self.dist.world_size > 1:
            dist.barrier()
        return path

    def _recorded_wall(self) -> float | None:
        """``wall_s`` as a checkpoint records it: the clock for a ``clocked`` run, else None (the
        clock is in the timings folder, outside the files the run's inputs decide)."""
        return self.wall_s if self.clocked else None

    def _write_clock(self) -> None:
        write_json_atomic(self.timings_dir / CLOCK, self.clock)

    def _agree(self, flag: bool) -> bool:
        """Rank 0's ``flag`` on every rank (a decision by its clock, taken together)."""
        if self.dist.world_size == 1:
            return flag
        t = torch.tensor([int(flag)], dtype=torch.int64)
        dist.broadcast(t, src=0)
        return bool(t.item())

    def _snapshots(self) -> None:
        """Keep the weights as ``snapshot_<m>min.pt`` once the wall time passes each ``m``, as
        ``snapshot_<n>samples.pt`` once the samples seen pass each ``n``, and as ``budget.pt``
        at the ``budget_snapshot``; each one's place goes to ``snapshots.json``."""
        seen = self.samples_seen
        due = [(snapshot_name(m), self.wall_s >= m * 60.0) for m in self.cfg.snapshot_minutes]
        due += [(samples_snapshot_name(n), seen >= n) for n in self.cfg.snapshot_samples]
        if (budget := self._budget_due()) is not None:
            kind, value = budget
            due.append((BUDGET, (self.wall_s >= value * 60.0) if kind == "minutes" else seen >= value))
        for name, now in due:
            if name not in self.snapshots and self._agree(now):
                self._save(name)
                self.snapshots[name] = {"samples": seen, "step": self.global_step, "epoch": self.epoch,
                                        "epochs_seen": seen / max(1, self.n_train),
                                        "trajectory_epochs": seen / max(1, self.n_trajectories)}
                self.clock["snapshots"][name] = {"step": self.global_step, "wall_s": self.wall_s}
                if self.dist.main:
                    write_json_atomic(self.run_dir / SNAPSHOTS, self.snapshots)
                    self._write_clock()

    # --- metrics ----------------------------------------------------------------------------
    def _write_row(self, **row: Any) -> None:
        """One row of ``metrics.csv`` and its wall clock, the same row of ``timings.csv``."""
        if not self.dist.main:
            return
        # Training samples seen so far (the report's budget measure) and the two epochs they make.
        row.setdefault("samples", self.samples_seen)
        row.setdefault("epochs_seen", row["samples"] / max(1, self.n_train))
        row.setdefault("trajectory_epochs", row["samples"] / max(1, self.n_trajectories))
        _append_csv_row(self.run_dir / METRICS, METRIC_COLUMNS + tuple(f"train_{k}" for k in self.policy.log_keys),
                        row)
        _append_csv_row(self.timings_dir / TIMINGS, TIMING_COLUMNS, row)

    def _truncate_metrics(self, step: int) -> None:
        """Drop the rows logged after ``step`` (the resumed checkpoint's), of both logs."""
        for path, columns in ((self.run_dir / METRICS, METRIC_COLUMNS), (self.timings_dir / TIMINGS, TIMING_COLUMNS)):
            if not path.exists():
                continue
            with path.open(newline="") as f:
                rows = list(csv.DictReader(f))
                fields = list(rows[0].keys()) if rows else list(columns)
            with path.open("w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=fields)
                w.writeheader()
                w.writerows(r for r in rows if int(r["step"]) <= step)

    def _all_mean(self, values: list[float]) -> list[float]:
        if self.dist.world_size == 1:
            return values
        t = torch.tensor(values, dtype=torch.float64)
        dist.all_reduce(t)
        return (t / self.dist.world_size).tolist()

    # --- loop -------------------------------------------------------------------------------
    def _train_loader(self) -> DataLoader:
        self.sampler.set_epoch(self.epoch)
        g = torch.Generator()
        g.manual_seed(self.cfg.seed * 1_000_003 + self.epoch * 1_009 + self.dist.rank)
        return DataLoader(
            self.train_dataset,
            batch_size=self.rank_batch,
            sampler=_SkipSampler(self.sampler, self.step_in_epoch * self.rank_batch),
            num_workers=self.cfg.num_workers,
            worker_init_fn=_seed_worker,
            generator=g,
            pin_memory=self.device.type == "cuda",
        )

    def _wall(self, t0: float, offset: float) -> float:
        return offset + time.monotonic() - t0

    def _budget_spent(self) -> float:
        """Share of the time budget used, by the clock ``_out_of_time`` last read (rank 0's
        under DDP, so every rank's learning rate is the same)."""
        return self._budget_clock / (self.cfg.time_budget_min * 60.0)

    def _out_of_time(self) -> bool:
        """True once the time budget is spent (all ranks agree: rank 0's clock decides)."""
        clock = self.wall_s
        if self.dist.world_size > 1:
            t = torch.tensor([clock], dtype=torch.float64)
            dist.broadcast(t, src=0)
            clock = float(t.item())
        self._budget_clock = clock
        budget = self.cfg.time_budget_min
        return budget is not None and clock >= budget * 60.0

    @torch.no_grad()
    def validate(self) -> float | None:
        """Mean validation loss (eval mode; the CVAE noise is seeded, so epochs are comparable,
        and forked, so validating does not change the training noise)."""
        ds = self.val_dataset
        if ds is None or len(ds) == 0:
            return None
        cap = self.cfg.val_max_samples
        if cap is not None and len(ds) > cap:
            ds = Subset(ds, np.linspace(0, len(ds) - 1, cap).round().astype(int).tolist())
        sampler = DistributedSampler(ds, num_replicas=self.dist.world_size, rank=self.dist.rank, shuffle=False)
        loader = DataLoader(ds, batch_size=self.rank_val_batch, sampler=sampler, num_workers=self.cfg.num_workers)
        was_training = self.policy.training
        self.policy.eval()
        devices = [self.device.index or 0] if self.device.type == "cuda" else []
        total = torch.zeros(2, dtype=torch.float64)
        with torch.random.fork_rng(devices=devices):
            torch.manual_seed(self.cfg.seed + 7919)
            for batch in loader:
                with autocast(self.precision, self.device):
                    loss, _ = self.policy.loss(batch)
                n = batch[QPOS].shape[0]
                total += torch.tensor([float(loss) * n, n], dtype=torch.float64)
        self.policy.train(was_training)
        if self.dist.world_size > 1:
            dist.all_reduce(total)
        return float(total[0] / total[1])

    def _train_step(self, batch: Mapping[str, torch.Tensor]) -> tuple[float, dict[str, float], float]:
        self.optimizer.zero_grad(set_to_none=True)
        with autocast(self.precision, self.device):
            loss, logs = self.model(batch)
        if not torch.isfinite(loss):
            raise FloatingPointError(f"non-finite loss {float(loss)} at step {self.global_step} ({logs})")
        loss.backward()
        params = [p for g in self.optimizer.param_groups for p in g["params"]]
        max_norm = self.cfg.grad_clip_norm if self.cfg.grad_clip_norm is not None else float("inf")
        grad_norm = torch.nn.utils.clip_grad_norm_(params, max_norm)
        self.optimizer.step()
        self.scheduler.step()
        return float(loss.detach()), logs, float(grad_norm)

    def fit(self) -> TrainResult:
        cfg = self.cfg
        prev_det = torch.are_deterministic_algorithms_enabled()
        prev_warn = torch.is_deterministic_algorithms_warn_only_enabled()
        if cfg.deterministic:
            torch.use_deterministic_algorithms(True, warn_only=True)
        try:
            return self._fit()
        finally:
            torch.use_deterministic_algorithms(prev_det, warn_only=prev_warn)

    def _stop_reason(self) -> str:
        """Which limit ends the run at ``total_steps``."""
        cfg = self.cfg
        if cfg.max_steps is not None and self.total_steps == cfg.max_steps:
            return "max_steps"
        if cfg.max_trajectory_epochs is not None and self.total_steps < cfg.epochs * self.steps_per_epoch:
            return "trajectory_epochs"
        return "epochs"

    def _progress(self) -> ProgressLine:
        cfg = self.cfg
        name = self.run_dir.name if self.run_dir.name and self.run_dir.name != self.policy.name else ""
        label = f"train {name} ({self.policy.name})" if name else f"train {self.policy.name}"
        return ProgressLine(label, self.total_samples, "samples", every_s=cfg.progress_every_s,
                            enabled=cfg.progress and self.dist.main, log_path=self.timings_dir / TRAIN_LOG)

    def _time_left(self) -> float | None:
        budget = self.cfg.time_budget_min
        return None if budget is None else max(0.0, budget * 60.0 - self.wall_s)

    def _fit(self) -> TrainResult:
        cfg = self.cfg
        t0, offset = time.monotonic(), self.wall_s
        bar = self._progress()
        bar.start(self.samples_seen)
        shown = [0.0, 0]  # loss sum and steps since the last progress line
        stop: str | None = None
        if self.global_step >= self.total_steps:
            stop = self._stop_reason()
        win = {"loss": 0.0, "grad": 0.0, "n": 0, "samples": 0, "busy": 0.0}  # busy: s in steps
        win_logs = {k: 0.0 for k in self.policy.log_keys}
        epoch_loss = [0.0, 0]
        self.policy.train()
        try:
            while stop is None and self.epoch < cfg.epochs:
                tick = time.monotonic()  # samples/s counts loading + steps, not validation / saving
                for batch in self._train_loader():
                    loss, logs, grad_norm = self._train_step(batch)
                    win["busy"] += time.monotonic() - tick
                    self.global_step += 1
                    self.step_in_epoch += 1
                    self.wall_s = self._wall(t0, offset)
                    self._snapshots()
                    n = int(batch[QPOS].shape[0]) * self.dist.world_size
                    win["loss"] += loss
                    win["grad"] += grad_norm
                    win["n"] += 1
                    win["samples"] += n
                    epoch_loss[0] += loss
                    epoch_loss[1] += 1
                    for k in win_logs:
                        win_logs[k] += logs.get(k, float("nan"))
                    shown[0] += loss
                    shown[1] += 1
                    if bar.update(self.samples_seen, f"loss {shown[0] / shown[1]:.4f}", self._time_left()):
                        shown = [0.0, 0]

                    if self.global_step >= self.total_steps:
                        stop = self._stop_reason()
                    elif self._out_of_time():
                        stop = "time_budget"
                    if self.global_step % cfg.log_every_steps == 0:
                        self._log_window(win, win_logs)
                    if stop is not None:
                        break
                    if cfg.checkpoint_every_steps and self.global_step % cfg.checkpoint_every_steps == 0:
                        self._save(LAST)
                        self._checkpoint_wall = self.wall_s
                    elif cfg.checkpoint_every_min and self._agree(
                            self.wall_s - self._checkpoint_wall >= cfg.checkpoint_every_min * 60.0):
                        self._save(LAST)
                        self._checkpoint_wall = self.wall_s
                    tick = time.monotonic()

                finished_epoch = self.epoch  # 0-based index of the epoch these steps belong to
                epoch_done = self.step_in_epoch >= self.steps_per_epoch
                if epoch_done:
                    self.epoch += 1
                    self.step_in_epoch = 0
                run_over = stop is not None or self.epoch >= cfg.epochs
                if run_over and win["n"]:
                    self._log_window(win, win_logs, epoch=finished_epoch)
                if run_over or (epoch_done and self.epoch % cfg.eval_every_epochs == 0):
                    train_loss = self._all_mean([epoch_loss[0] / max(1, epoch_loss[1])])[0]
                    self._end_of_epoch(finished_epoch, train_loss, t0, offset)
                    epoch_loss = [0.0, 0]
                elif epoch_done:
                    self.wall_s = self._wall(t0, offset)
                    self._save(LAST)
                    self._checkpoint_wall = self.wall_s
            if stop is None:
                stop = "epochs"
        except BaseException:
            if self.dist.main and cfg.progress:  # the line says where the run stopped, not "done"
                print(f"{bar.label}: stopped at {self.samples_seen:,}/{self.total_samples:,} samples "
                      "(interrupted or failed)", file=sys.stderr)
            raise
        best_text = "" if self.best_metric is None else f"best {self.best_metric:.4f}"
        bar.close(self.samples_seen, ", ".join(x for x in (best_text, f"stopped by {stop}") if x))
        self.wall_s = self._wall(t0, offset)
        last = self._save(LAST, finished=True)
        missing = [m for m in self.cfg.snapshot_minutes if snapshot_name(m) not in self.snapshots]
        if missing and self.dist.main:  # a minutes snapshot past the run's end (no time budget to check it by)
            print(f"warning: {', '.join(snapshot_name(m) for m in missing)} not written: the run ended after "
                  f"{self.wall_s / 60:.2f} min", file=sys.stderr)
        best = self.run_dir / BEST
        return TrainResult(
            run_dir=self.run_dir, last_checkpoint=last, best_checkpoint=best if best.exists() else None,
            global_step=self.global_step, epoch=self.epoch, best_metric=self.best_metric,
            stop_reason=stop, wall_s=self.wall_s, precision=self.precision, samples=self.samples_seen,
            num_threads=self.num_threads,
        )

    def _log_window(self, win: dict, win_logs: dict, epoch: int | None = None) -> None:
        n = max(1, win["n"])
        elapsed = max(1e-9, win["busy"])
        means = self._all_mean([win["loss"] / n, win["grad"] / n] + [v / n for v in win_logs.values()])
        sps = win["samples"] / elapsed
        row = {"epoch": self.epoch if epoch is None else epoch, "step": self.global_step, "train_loss": means[0], "grad_norm": means[1],
               "lr": self.optimizer.param_groups[0]["lr"], "samples_per_s": sps, "wall_s": self.wall_s}
        row.update({f"train_{k}": v for k, v in zip(win_logs, means[2:])})
        self._write_row(**row)
        win.update(loss=0.0, grad=0.0, n=0, samples=0, busy=0.0)
        for k in win_logs:
            win_logs[k] = 0.0

    def _end_of_epoch(self, epoch: int, train_loss: float, t0: float, offset: float) -> None:
        val = self.validate()
        self.wall_s = self._wall(t0, offset)
        # Best = lowest validation loss; without a validation set, lowest epoch training loss.
        metric = val if val is not None else train_loss
        improved = self.best_metric is None or metric < self.best_metric
        if improved:
            self.best_metric = metric
        self._write_row(epoch=epoch, step=self.global_step, train_loss=train_loss, val_loss=val,
                        lr=self.optimizer.param_groups[0]["lr"], wall_s=self.wall_s)
        if improved:
            self._save(BEST)
        self._save(LAST)
