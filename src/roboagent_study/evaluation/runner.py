"""The evaluation harness: plan the episodes, run them in worker processes, keep every row.

::

    EvalConfig ─► plan_episodes ─► drop those already in episodes.csv (resume) ─► group_jobs
                                                                                    │
      parent: embeds every instruction once, checks the policy, starts W workers    ▼
      worker (spawned): builds its policy once and its env(s) once, then per job:
          one episode (run_episode) or a lockstep batch (run_lockstep, act_batch)
                                                                                    │
      parent: appends each job's rows to episodes.csv atomically, errors to errors.csv
              ─► rows in plan order, summary.json (DVC metrics), tables.json; the timing file ─► EvalResult

The results folder is a function of the evaluation's inputs (the same policy, config and code
write the same bytes; the report stages depend on it): its rows hold no timing, sit in plan order,
and ``eval_config.json`` names the checkpoint relative to the working folder. Where the time went
(``metrics.timing_summary`` of this call's episodes, the workers, the device) goes to the
*timing file* (``timings``; the DVC stages give ``results/timings/eval_<name>.json``, which no
stage depends on; by hand it defaults to ``timing.json`` in the results folder).

Rows of a folder are of one setting: ``eval_config.json`` records the policy (its checkpoint and
a digest of its weights), the config and a fingerprint of the evaluation's code
(``identity``). A rerun resumes only rows of the same policy (else it refuses); with
``restart_changed`` (the DVC stages, whose folder persists across a kill) a folder of any other
setting is emptied, with a message, and the evaluation starts over. A progress line every few
seconds (episodes done of the total, episodes/min, time left) goes to stderr.

A *policy source* is plain data that builds the policy in the worker: ``policy_loader.PolicySpec``
(attributes ``method``, ``run``, ``batched`` and a ``build()`` method). An episode that raises
(the policy's actions, the simulator under them) is a *failure*: a row with success 0 and the
exception in its ``error`` column, so no outcome leaves the rows; its traceback also goes to
``errors.csv``. What is not the episode's doing is not a row, only an ``errors.csv`` entry that
a rerun (resume) retries: envs that cannot be built (no GL context) and a worker process that
dies (segfault, ``os._exit``; detected, and a fresh worker takes over the remaining jobs).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import queue
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..sim.env import DEFAULT_IMAGE_HW
from ..sim.tasks import get_task
from .conditions import blocked_views
from .config import EvalConfig
from .metrics import timing_summary
from .plan import EpisodeSpec, condition_seed, group_jobs, plan_episodes
from .results import EPISODES_CSV, ERRORS_CSV, EpisodeLog, write_json_atomic
from .rollout import LangFn, make_env, run_episode, run_lockstep, zero_lang
from .summary import write_summaries
from .video import VideoRecorder

#: Worker replacements allowed per original worker before the run gives up.
MAX_RESTARTS_PER_WORKER = 3


@dataclass
class EvalResult:
    """What ``evaluate`` did.

    out_dir: the results folder.  rows: every row in ``episodes.csv`` (resumed and new).
    new_rows: rows of this call (an episode that raised is a failure row with its ``error``), with
        their ``TIMING_COLUMNS``.
    errors: every episode that raised or could not run (``errors.csv``, with tracebacks).
    skipped: episodes already in ``episodes.csv``.  timing: ``metrics.timing_summary`` of the
    new rows over this call's elapsed time.  videos: files written.
    """

    out_dir: Path
    rows: list[dict[str, Any]]
    new_rows: list[dict[str, Any]]
    errors: list[dict[str, Any]]
    skipped: int
    timing: dict[str, Any]
    videos: list[Path] = field(default_factory=list)


@dataclass(frozen=True)
class _WorkerSetup:
    """Everything a worker needs besides its jobs (plain data: it is pickled to spawned workers)."""

    image_size: tuple[int, int]
    cameras: tuple[str, ...] | None
    horizon: int | None
    torch_threads: int
    video_dir: str
    video_scale: int
    embeddings: Mapping[str, np.ndarray] | None


def instruction_embeddings(specs: list[EpisodeSpec], cache_path: str | os.PathLike | None = None) -> dict:
    """{instruction: (384,) embedding} of every task the planned episodes issue, computed once
    in the parent (workers never load the sentence model)."""
    from ..data.language import InstructionEncoder

    sentences = sorted({get_task(t).instruction for s in specs for t in s.tasks})
    if not sentences:
        return {}
    return dict(zip(sentences, InstructionEncoder(cache_path).encode_many(sentences)))


def _lang_fn(embeddings: Mapping[str, np.ndarray] | None) -> LangFn:
    if embeddings is None:
        return zero_lang

    def lang_of(sentence: str) -> np.ndarray:
        try:
            return embeddings[sentence]
        except KeyError:
            raise KeyError(f"no embedding for instruction {sentence!r}") from None

    return lang_of


def _error(source, spec: EpisodeSpec, err: str, tb: str = "") -> dict[str, Any]:
    return dict(method=source.method, run=source.run, kind=spec.kind, unit=spec.unit, level=spec.level,
                condition=spec.condition, episode=spec.episode, seed=spec.seed, error=err, traceback=tb)


def failure_row(spec: EpisodeSpec, error: str) -> dict[str, Any]:
    """The row of an episode that raised: a failure (nothing completed), the error kept."""
    if spec.kind == "task":
        task = get_task(spec.unit)
        names = dict(task=task.name, skill=task.skill, activity=";".join(task.activities))
    else:
        names = dict(task="", skill="", activity=spec.unit)
    views = blocked_views(spec.condition, np.random.default_rng(condition_seed(spec.seed, spec.condition)))
    return dict(kind=spec.kind, **names, level=spec.level, condition=spec.condition, episode=spec.episode,
                seed=spec.seed, success=0, steps=0, tasks_completed=0, n_tasks=len(spec.tasks),
                blocked_views=";".join(views), perturbation="", wall_s=0.0, reset_s=0.0, render_s=0.0, sim_s=0.0,
                policy_s=0.0, error=error)


class _JobRunner:
    """Runs jobs with one policy and reusable envs (one per lockstep slot); used by the workers
    and by the in-process path alike."""

    def __init__(self, source, setup: _WorkerSetup):
        import torch

        torch.set_num_threads(setup.torch_threads)
        self.source, self.setup = source, setup
        self.policy = source.build()
        self.lang_of = _lang_fn(setup.embeddings)
        self.envs: list = []

    def _envs(self, specs: list[EpisodeSpec]):
        while len(self.envs) < len(specs):
            self.envs.append(make_env(specs[len(self.envs)], self.setup.image_size, self.setup.horizon,
                                      self.setup.cameras))
        return self.envs[:len(specs)]

    def _label(self, row: dict[str, Any]) -> dict[str, Any]:
        return {"method": self.source.method, "run": self.source.run, "error": "", **row}

    def run(self, job: list[EpisodeSpec]) -> tuple[list[dict], list[dict]]:
        rows: list[dict] = []
        errors: list[dict] = []
        try:
            envs = self._envs(job)
        except Exception as err:  # noqa: BLE001 -- e.g. no GL context: every episode of the job fails
            return [], [_error(self.source, s, repr(err), traceback.format_exc()) for s in job]
        if len(job) == 1:
            spec = job[0]
            recorder = None
            if spec.video:
                stem = Path(self.setup.video_dir) / spec.level / f"{spec.unit}_{spec.condition}_ep{spec.episode}"
                title = f"{self.source.method} | {self.source.run} | {spec.level} | {spec.condition} | seed {spec.seed}"
                recorder = VideoRecorder(stem, title, self.setup.video_scale)
            try:
                rows.append(self._label(run_episode(envs[0], self.policy, spec, self.lang_of, recorder)))
            except Exception as err:  # noqa: BLE001 -- a failure, reported with the episode
                errors.append(_error(self.source, spec, repr(err), traceback.format_exc()))
                rows.append(self._label(failure_row(spec, repr(err))))
            return rows, errors

        failed: list[dict] = []

        def on_error(spec, err):
            errors.append(_error(self.source, spec, repr(err), "".join(traceback.format_exception(err))))
            failed.append(self._label(failure_row(spec, repr(err))))

        try:
            rows = [self._label(r) for r in run_lockstep(envs, self.policy, job, self.lang_of, on_error)]
        except Exception as err:  # noqa: BLE001 -- the policy itself failed: the whole batch fails
            done = {e["episode"] for e in errors}
            rest = [s for s in job if s.episode not in done]
            errors += [_error(self.source, s, repr(err), traceback.format_exc()) for s in rest]
            failed += [self._label(failure_row(s, repr(err))) for s in rest]
            rows = []
        # plan order: the batch's rows, each failure in its slot
        order = {s.key: i for i, s in enumerate(job)}
        rows = sorted(rows + failed, key=lambda r: order.get(_key_of(r), len(order)))
        return rows, errors


def _key_of(row: Mapping[str, Any]) -> tuple:
    unit = row["task"] if row["kind"] == "task" else row["activity"]
    return (row["kind"], unit, row["level"], row["condition"], int(row["episode"]))


def _worker_main(wid: int, source, setup: _WorkerSetup, jobs: "mp.Queue", results: "mp.Queue") -> None:
    """A worker: build the policy once, then run the jobs the parent sends until it sends None."""
    try:
        runner = _JobRunner(source, setup)
    except BaseException as err:  # noqa: BLE001 -- the parent stops the run with this message
        results.put(("fatal", wid, None, f"{err!r}\n{traceback.format_exc()}"))
        return
    while True:
        item = jobs.get()
        if item is None:
            break
        jid, job = item
        results.put(("done", wid, jid, runner.run(job)))


class _Progress:
    """Episodes done of the planned total, as ``training.progress`` lines."""

    def __init__(self, label: str, total: int, done: int, enabled: bool):
        from ..training.progress import ProgressLine

        self.line = ProgressLine(label, total, "episodes", enabled=enabled, rate="min")
        self.line.start(done)
        self.done = done

    def update(self, n: int) -> None:
        self.done += n
        self.line.update(self.done)

    def close(self) -> None:
        self.line.close(self.done)


#: EvalConfig fields that change how an evaluation is carried out, never its rows.
OPERATIONAL = frozenset({"workers", "resume"})
#: What ``evaluate`` writes into a results folder (a restart deletes these, and ``videos/``).
OUTPUT_FILES = (EPISODES_CSV, ERRORS_CSV, "summary.json", "tables.json", "timing.json", "eval_config.json")


def eval_identity(config: EvalConfig) -> dict[str, Any]:
    """The config (less ``OPERATIONAL``) and the code fingerprint the rows are a function of."""
    from ..training.fingerprint import EVAL_CODE, code_fingerprint

    return {"config": {k: v for k, v in json.loads(json.dumps(config.to_dict())).items() if k not in OPERATIONAL},
            "code": code_fingerprint(EVAL_CODE)}


def _restart_if_changed(out_dir: Path, record: Mapping[str, Any], identity: Mapping[str, Any],
                        log: Callable[[str], None]) -> None:
    """Empty ``out_dir`` of an earlier evaluation unless its rows are of ``record`` (the policy)
    and ``identity`` (config, code): a DVC stage's persisted folder never keeps a stale half."""
    from ..training.fingerprint import differences

    path = out_dir / "eval_config.json"
    if not (out_dir / EPISODES_CSV).is_file():
        return
    before = json.loads(path.read_text()) if path.is_file() else {}
    old = {**{k: before.get(k) for k in record}, "identity": before.get("identity")}
    new = json.loads(json.dumps({**record, "identity": dict(identity)}))
    if old == new:
        log(f"{out_dir}: continuing the evaluation there (same policy, config and code)")
        return
    what = differences(old, new) if path.is_file() else ["it has no eval_config.json"]
    log(f"{out_dir}: holds rows of another setting (differs in {', '.join(what)}); deleting them and starting over")
    for name in OUTPUT_FILES:
        (out_dir / name).unlink(missing_ok=True)
    import shutil

    shutil.rmtree(out_dir / "videos", ignore_errors=True)


#: The timing file of an evaluation by default: beside its rows (``evaluate``'s ``timings``).
TIMING_JSON = "timing.json"


def recorded_path(path: str | os.PathLike | None) -> str | None:
    """``path`` as ``eval_config.json`` records it: relative to the working folder (the repository
    root, where the stages run) when it lies inside it, so the record names no folder of this machine."""
    if path is None:
        return None
    path, here = Path(path), Path.cwd()
    if path.is_absolute() and path.is_relative_to(here):
        return path.relative_to(here).as_posix()
    return path.as_posix()


def evaluate(config: EvalConfig, source, out_dir: str | os.PathLike, *,
             embeddings: Mapping[str, np.ndarray] | None | str = "auto",
             embedding_cache: str | os.PathLike | None = None, progress: bool = False,
             log: Callable[[str], None] | None = None, restart_changed: bool = False,
             timings: str | os.PathLike | None = None) -> EvalResult:
    """Evaluate ``source``'s policy as ``config`` says; rows go to ``out_dir/episodes.csv``.

    embeddings: ``{instruction: (384,)}``; ``"auto"`` embeds the instructions with
        all-MiniLM-L6-v2 (once, in this process) unless the policy is a stand-in, which gets
        zeros; None gives zeros.
    progress: a progress line every few seconds to stderr.
    restart_changed: rows of another setting in ``out_dir`` are deleted (with a message through
        ``log``) rather than refused; rows of this one are resumed (``config.resume`` allowing).
    timings: the timing file (JSON: where this call's time went); None: ``out_dir/timing.json``.
    """
    log = log or (lambda msg: None)
    t_start = time.perf_counter()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    image_size = config.image_size or DEFAULT_IMAGE_HW
    record = {"method": source.method, "run": source.run,
              "checkpoint": recorded_path(getattr(source, "checkpoint", None)),
              "weights": getattr(source, "weights", None), "image_size": list(image_size), "horizon": config.horizon}
    identity = eval_identity(config)
    if restart_changed:
        _restart_if_changed(out_dir, record, identity, log)
    for stale in (out_dir / "videos").rglob("*.tmp.*") if (out_dir / "videos").is_dir() else ():
        stale.unlink()  # a video cut short by a kill (its episode has no row: it runs again)
    log_file = EpisodeLog(out_dir, resume=config.resume)
    plan = plan_episodes(config)
    batch = config.envs_per_worker if getattr(source, "batched", False) else 1
    jobs = [[s for s in job if not log_file.done(source.method, source.run, s)] for job in group_jobs(plan, batch)]
    jobs = [j for j in jobs if j]
    todo = [s for j in jobs for s in j]
    skipped = len(plan) - len(todo)
    if embeddings == "auto":
        from .stand_ins import STAND_INS

        embeddings = None if source.method in STAND_INS else instruction_embeddings(todo, embedding_cache)
    setup = _WorkerSetup(image_size, config.cameras, config.horizon,
                         config.torch_threads, str(out_dir / "videos"), config.video_scale, embeddings)
    _check_resume(out_dir / "eval_config.json", record, bool(log_file.rows))
    write_json_atomic(out_dir / "eval_config.json",
                      {**record, "config": config.to_dict(), "episodes_planned": len(plan), "identity": identity})
    log(f"{len(plan)} episodes planned, {skipped} already in {log_file.path}, {len(todo)} to run "
        f"in {len(jobs)} jobs")
    n_workers = min(config.n_workers(), len(jobs))
    bar = _Progress(f"evaluate {out_dir.name}", len(plan), skipped, progress)
    if n_workers <= 1:
        _run_serial(jobs, source, setup, log_file, bar)
    elif jobs:
        _run_parallel(jobs, source, setup, log_file, bar, n_workers, log)
    bar.close()  # (not after a crash: "done" would say otherwise)
    elapsed = time.perf_counter() - t_start
    new_rows = log_file.new_rows
    timing = {**timing_summary(new_rows, wall_s=elapsed if new_rows else None), "workers": n_workers,
              "envs_per_worker": batch, "image_size": list(setup.image_size),
              "device": getattr(source, "device", "cpu")}
    write_json_atomic(out_dir / TIMING_JSON if timings is None else timings, timing)
    log_file.sort({(source.method, source.run, *s.key): i for i, s in enumerate(plan)})
    write_summaries(out_dir, log_file.rows)
    (out_dir / "videos").mkdir(exist_ok=True)  # present even when no video was asked for (a stage output)
    videos = sorted((out_dir / "videos").rglob("*.mp4")) + sorted((out_dir / "videos").rglob("*.gif"))
    return EvalResult(out_dir, log_file.rows, new_rows, log_file.errors, skipped, timing, videos)


def _check_resume(path: Path, record: Mapping[str, Any], has_rows: bool) -> None:
    """Rows of a folder must all come from one setting: refuse to resume with another one."""
    if not has_rows or not path.is_file():
        return
    before = json.loads(path.read_text())
    changed = {k: (before.get(k), v) for k, v in record.items() if before.get(k, v) != v}
    if changed:
        diff = ", ".join(f"{k}: {a!r} -> {b!r}" for k, (a, b) in changed.items())
        raise ValueError(f"{path.parent} holds rows evaluated with other settings ({diff}); "
                         "use another --out folder")


def _run_serial(jobs, source, setup, log_file: EpisodeLog, bar) -> None:
    runner = _JobRunner(source, setup)
    for job in jobs:
        rows, errors = runner.run(job)
        log_file.append(rows)
        for e in errors:
            log_file.add_error(e)
        bar.update(len(job))


def _run_parallel(jobs, source, setup, log_file: EpisodeLog, bar, n_workers: int, log) -> None:
    """Each worker gets one job at a time from the parent, so the parent always knows which job a
    worker that dies was running."""
    ctx = mp.get_context("spawn")  # no fork: GL contexts and torch threads do not survive it
    res_q = ctx.Queue()
    procs: dict[int, tuple[mp.Process, Any]] = {}
    running: dict[int, int] = {}        # worker -> job id it is running
    finished: set[int] = set()
    pending = list(range(len(jobs)))[::-1]  # stack: pop() gives the next job in plan order
    next_wid = 0
    crashes = 0

    def assign(wid: int) -> None:
        p, q = procs[wid]
        if pending:
            jid = pending.pop()
            running[wid] = jid
            q.put((jid, jobs[jid]))
        else:
            q.put(None)

    def start_worker() -> None:
        nonlocal next_wid
        q = ctx.Queue()
        p = ctx.Process(target=_worker_main, args=(next_wid, source, setup, q, res_q), daemon=True)
        p.start()
        procs[next_wid] = (p, q)
        assign(next_wid)
        next_wid += 1

    def record(jid: int, rows, errors) -> None:
        if jid in finished:  # already reported as crashed; its late message changes nothing
            return
        finished.add(jid)
        log_file.append(rows)
        for e in errors:
            log_file.add_error(e)
        bar.update(len(jobs[jid]))

    def handle(msg) -> None:
        kind, wid, jid, payload = msg
        if kind == "fatal":
            raise RuntimeError(f"a worker could not build the policy: {payload}")
        running.pop(wid, None)
        record(jid, *payload)
        if wid in procs:
            assign(wid)

    for _ in range(n_workers):
        start_worker()
    try:
        while len(finished) < len(jobs):
            try:
                handle(res_q.get(timeout=0.2))
                continue
            except queue.Empty:
                pass
            for wid, (p, _) in list(procs.items()):
                if p.exitcode is None:
                    continue
                del procs[wid]
                jid = running.pop(wid, None)
                if p.exitcode == 0 or jid is None:
                    continue
                while True:  # the dead worker's last messages may still be in the queue
                    try:
                        handle(res_q.get(timeout=0.2))
                    except queue.Empty:
                        break
                if jid not in finished:
                    errors = [_error(source, spec, f"worker crashed (exit code {p.exitcode})") for spec in jobs[jid]]
                    record(jid, [], errors)
                    log(f"worker {wid} crashed (exit code {p.exitcode}) in {jobs[jid][0].describe()}")
                crashes += 1
                if crashes > MAX_RESTARTS_PER_WORKER * n_workers:
                    raise RuntimeError(f"{crashes} worker crashes: giving up (see {log_file.errors_path})")
                if pending:
                    start_worker()
            if not procs and len(finished) < len(jobs):
                raise RuntimeError("every worker exited before the jobs were done")
    finally:
        for p, q in procs.values():
            if p.is_alive():
                q.put(None)
        for p, _ in procs.values():
            p.join(timeout=5)
            if p.is_alive():
                p.terminate()
