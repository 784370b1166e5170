"""Augmenting a whole dataset: every RoboSet file under a folder, in parallel, resumable.

For an input file ``in/<rel>/<stem>.h5`` with K trials, copy ``k`` of every trial is written to
``out/<rel>/<stem><suffix><k:02d>.h5`` (K trials, flagged ``augmented``, each with the prompt it
was painted from and its source trajectory). With ``out == in`` the copies sit beside the
originals and a dataset reading the folder sees both. Files are written atomically
(``data.roboset.write_trials``), so an existing output is complete: a rerun skips it and picks
up where an interrupted run stopped. Inputs that are themselves augmented are never augmented
again. The output folder records the settings that painted it (``augment_settings.json``): a rerun
with other settings recomputes every output instead of keeping copies painted the old way.

The output folder holds only what the inputs and settings determine (the same bytes on a re-run).
What a run took goes to a log outside it (``log``; the DVC stages use
``results/timings/<stage>.json``): one entry per run, so that the throughput of a run that was
interrupted and resumed is still known (``throughput``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import multiprocessing as mp
import os
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import h5py

from ..data.roboset import (
    ATTR_AUGMENTED,
    ATTR_TRAJECTORY_ID,
    find_files,
    iter_named_trials,
    list_trials,
    read_file_attrs,
    write_trials,
)
from ..data.files import write_json_atomic
from .config import AugmentConfig
from .pipeline import ATTR_COPY, Backends, analyse_trial, augment_copy, make_backends

ATTR_SOURCE_FILE = "augment_source_file"
#: The source file's SHA-1: a kept copy must have been painted from this very demonstration
#: (re-collected demonstrations under the same names make every old copy stale).
ATTR_SOURCE_SHA1 = "augment_source_sha1"
SETTINGS_FILE = "augment_settings.json"
#: Settings that do not change how an output is painted (``fraction`` and ``n`` choose which
#: files and copies exist; copy k is painted from the seed, the trajectory and k alone).
_NEUTRAL_SETTINGS = ("workers", "overwrite", "device", "fraction", "n")


def selected(relative: str, fraction: float) -> bool:
    """Whether the file at ``relative`` (its path under the input root) is augmented at ``fraction``."""
    if fraction >= 1.0:
        return True
    h = int.from_bytes(hashlib.sha1(relative.encode()).digest()[:8], "little") / 2.0 ** 64
    return h < fraction


def painting_settings(cfg: AugmentConfig) -> dict:
    """The settings an output depends on (everything but workers / overwrite / device)."""
    return {k: v for k, v in json.loads(json.dumps(cfg.to_dict())).items() if k not in _NEUTRAL_SETTINGS}


def settings_changed(out_root: Path, cfg: AugmentConfig) -> bool:
    """Whether ``out_root`` holds outputs painted with settings other than ``cfg``'s."""
    path = out_root / SETTINGS_FILE
    if not path.is_file():
        return any(out_root.rglob("*.h5")) if out_root.is_dir() else False
    try:
        return json.loads(path.read_text()) != painting_settings(cfg)
    except ValueError:
        return True


def _write_settings(out_root: Path, cfg: AugmentConfig) -> None:
    write_json_atomic(out_root / SETTINGS_FILE, painting_settings(cfg))


@dataclass
class FileJob:
    """One input file and the copies of it still to write."""

    source: Path
    relative: str
    outputs: dict[int, Path]
    source_sha1: str = ""


@dataclass
class AugmentSummary:
    """What a run did.

    inputs: input files considered. skipped: files whose every output already existed.
    written: output files written. trials: source trials augmented. frames: augmented frames
    written (time steps x copies). seconds: wall time of the run.
    """

    inputs: int = 0
    skipped: int = 0
    written: list[Path] = field(default_factory=list)
    trials: int = 0
    frames: int = 0
    seconds: float = 0.0

    @property
    def frames_per_s(self) -> float:
        """Augmented frames (one time step of every camera) written per second of wall time."""
        return self.frames / self.seconds if self.seconds > 0 else 0.0

    def to_dict(self) -> dict:
        return {"inputs": self.inputs, "skipped": self.skipped, "written": len(self.written),
                "trials": self.trials, "frames": self.frames, "seconds": round(self.seconds, 3),
                "frames_per_s": round(self.frames_per_s, 3)}


def output_path(source: Path, in_root: Path, out_root: Path, cfg: AugmentConfig, copy: int) -> Path:
    rel = source.relative_to(in_root) if in_root.is_dir() else Path(source.name)
    return out_root / rel.parent / f"{source.stem}{cfg.suffix}{copy:02d}.h5"


def file_sha1(path: Path) -> str:
    digest = hashlib.sha1()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def is_complete(path: Path, num_trials: int, source_sha1: str | None = None) -> bool:
    """An output that exists, opens, holds ``num_trials`` trials and (given ``source_sha1``)
    was painted from the source file with that digest."""
    if not path.is_file():
        return False
    try:
        with h5py.File(path, "r") as f:
            if source_sha1 is not None and f.attrs.get(ATTR_SOURCE_SHA1) != source_sha1:
                return False
            return len(list_trials(f)) == num_trials
    except OSError:
        return False


def _is_augmented(path: Path) -> bool:
    return bool(read_file_attrs(path).get(ATTR_AUGMENTED, False))


def plan_jobs(in_root: str | os.PathLike, out_root: str | os.PathLike,
              cfg: AugmentConfig) -> tuple[list[FileJob], int, int]:
    """(jobs, inputs, skipped): the files with copies still to write."""
    in_root, out_root = Path(in_root), Path(out_root)
    files = [f for f in find_files(in_root) if not _is_augmented(f)]
    jobs, skipped, chosen = [], 0, []
    for f in files:
        rel = f.relative_to(in_root).as_posix() if in_root.is_dir() else f.name
        if selected(rel, cfg.fraction):
            chosen.append(f)
        else:  # left out at this fraction: no copies of it stay behind from a larger one
            for old in output_path(f, in_root, out_root, cfg, 0).parent.glob(f"{f.stem}{cfg.suffix}*.h5"):
                old.unlink()
    for f in chosen:
        with h5py.File(f, "r") as h:
            k = len(list_trials(h))
        outs = {c: output_path(f, in_root, out_root, cfg, c) for c in range(cfg.n)}
        for c in range(cfg.n, 100):  # copies beyond n (from a run with a larger n) go
            output_path(f, in_root, out_root, cfg, c).unlink(missing_ok=True)
        sha1 = file_sha1(f)
        todo = {c: p for c, p in outs.items() if cfg.overwrite or not is_complete(p, k, sha1)}
        if todo:
            rel = f.relative_to(in_root).as_posix() if in_root.is_dir() else f.name
            jobs.append(FileJob(f, rel, todo, sha1))
        elif outs:
            skipped += 1
    return jobs, len(files), skipped


def augment_file(job: FileJob, cfg: AugmentConfig, backends: Backends) -> dict:
    """Write every pending copy of one file; returns its counts."""
    file_attrs = read_file_attrs(job.source)
    named = list(iter_named_trials(job.source))
    analyses = []
    for name, trial in named:
        traj_id = str(trial.attrs.get(ATTR_TRAJECTORY_ID, f"{job.relative}:{name}"))
        analyses.append((traj_id, trial, analyse_trial(trial, backends, cfg)))
    frames = 0
    written = []
    for copy, path in sorted(job.outputs.items()):
        out = [augment_copy(trial, an, backends, cfg, traj_id, copy).trial for traj_id, trial, an in analyses]
        frames += sum(t.num_steps for t in out)
        attrs = {**file_attrs, ATTR_AUGMENTED: True, ATTR_COPY: int(copy), ATTR_SOURCE_FILE: job.relative,
                 ATTR_SOURCE_SHA1: job.source_sha1 or file_sha1(job.source)}
        written.append(write_trials(path, out, attrs))
    return {"written": written, "trials": len(named), "frames": frames}


# one set of backends per worker process, built by the pool initialiser
_worker_state: dict = {}


def _init_worker(cfg: AugmentConfig, one_thread: bool = True) -> None:
    if one_thread:
        import torch

        torch.set_num_threads(1)  # one process per core; torch must not oversubscribe them
    _worker_state["cfg"] = cfg
    _worker_state["backends"] = make_backends(cfg)


def _run_job(job: FileJob) -> dict:
    return augment_file(job, _worker_state["cfg"], _worker_state["backends"])


def augment_dataset(in_root: str | os.PathLike, out_root: str | os.PathLike, cfg: AugmentConfig,
                    progress: bool = True, log: str | os.PathLike | None = None) -> AugmentSummary:
    """Augment every RoboSet file under ``in_root`` into ``out_root`` (see the module docstring);
    a run that wrote something appends its frames and seconds to the JSON list at ``log``."""
    from tqdm import tqdm

    in_root, out_root = Path(in_root), Path(out_root)
    if not in_root.exists():
        raise FileNotFoundError(f"input folder does not exist: {in_root}")
    log = Path(log) if log is not None else None
    if log is not None and log.resolve().is_relative_to(out_root.resolve()):
        raise ValueError(f"the run log {log} must lie outside the output folder {out_root}: the folder holds "
                         f"only what the inputs and settings determine")
    stale_log = out_root / LEGACY_LOG_FILE
    if stale_log.is_file():   # written by earlier versions into the data: timings live in `log` now
        warnings.warn(f"removing {stale_log}: run timings are logged outside the data folder", stacklevel=2)
        stale_log.unlink()
    start = time.perf_counter()
    summary = AugmentSummary()
    if not cfg.overwrite and settings_changed(out_root, cfg):
        cfg = dataclasses.replace(cfg, overwrite=True)  # painted another way: redo every output
    jobs, summary.inputs, summary.skipped = plan_jobs(in_root, out_root, cfg)
    if cfg.n == 0 or not jobs:
        summary.seconds = time.perf_counter() - start
        return summary
    _write_settings(out_root, cfg)
    if cfg.overwrite and log is not None:  # all painted anew: the earlier runs' log no longer describes them
        log.unlink(missing_ok=True)
    workers = min(cfg.num_workers, len(jobs))
    bar = tqdm(total=len(jobs), desc="augment", unit="file", disable=not progress)
    pool = None
    try:
        if workers == 1:  # in this process: the caller's torch settings stay as they are
            _init_worker(cfg, one_thread=False)
            results = map(_run_job, jobs)
        else:
            # the platform's default start method (fork on Linux), as torch's DataLoader uses:
            # "spawn" would re-run a calling script that has no __main__ guard in every worker
            pool = mp.get_context().Pool(workers, initializer=_init_worker, initargs=(cfg,))
            results = pool.imap_unordered(_run_job, jobs)
        for r in results:
            summary.written += r["written"]
            summary.trials += r["trials"]
            summary.frames += r["frames"]
            elapsed = time.perf_counter() - start
            bar.set_postfix(frames_per_s=f"{summary.frames / max(elapsed, 1e-9):.1f}")
            bar.update(1)
        if pool is not None:
            pool.close()
            pool.join()
            pool = None
    finally:
        bar.close()
        if pool is not None:  # an error: stop the workers
            pool.terminate()
    summary.seconds = time.perf_counter() - start
    if log is not None:
        _log_run(log, summary, workers)
    return summary


#: Where earlier versions kept the run log: inside the output folder (a rerun changed its hash).
LEGACY_LOG_FILE = "augment_log.json"


def read_log(log: str | os.PathLike) -> list[dict]:
    """The runs logged at ``log`` (``[]`` when there is none yet)."""
    path = Path(log)
    return json.loads(path.read_text()) if path.is_file() else []


def _log_run(log: Path, summary: AugmentSummary, workers: int) -> None:
    """Append this run's counts to ``log``, so that the throughput of a run that was interrupted
    and resumed is still known (``throughput``)."""
    runs = read_log(log)
    runs.append({"frames": summary.frames, "seconds": round(summary.seconds, 3), "workers": workers,
                 "written": len(summary.written), "at": time.strftime("%Y-%m-%dT%H:%M:%S")})
    write_json_atomic(log, runs)


def throughput(log: str | os.PathLike) -> dict:
    """Augmented frames written and seconds spent over every run logged at ``log``, and the
    frames per second they give (0 when nothing was written yet)."""
    runs = [r for r in read_log(log) if r["frames"]]
    frames, seconds = sum(r["frames"] for r in runs), sum(r["seconds"] for r in runs)
    return {"runs": len(runs), "frames": frames, "seconds": round(seconds, 3),
            "frames_per_s": round(frames / seconds, 3) if seconds else 0.0}
