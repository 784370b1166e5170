"""Training entry point: ``python -m roboagent_study.training.train --config X.yaml ...``.

Works alone or under ``torchrun --nproc_per_node N`` (one process per data-parallel rank). The
``roboagent-study train`` sub-command calls the same ``run_training``.

The config file (YAML or JSON) has three sections::

    policy:  {name: mt_act, params: {chunk_size: 20, ...}}   # registry name + its config
             # (+ init_from: a checkpoint or run folder to fine-tune: its weights and its
             #  normalisation statistics are the starting point)
    trainer: {epochs: 2000, batch_size: 8, lr: 1.0e-5, ...}  # TrainerConfig
    data:    {kind: roboset, val_fraction: 0.2, ...}          # see training.datasets
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

RUN_CONFIG = "run_config.json"
CONFIG_SECTIONS = ("policy", "trainer", "data")


def load_config_file(path: str | os.PathLike) -> dict[str, Any]:
    import yaml  # YAML is a superset of JSON: one loader for both

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no config file at {path}")
    config = yaml.safe_load(path.read_text())
    if not isinstance(config, dict):
        raise ValueError(f"{path} must hold a mapping with sections {list(CONFIG_SECTIONS)}")
    return config


def _split_config(config: Mapping[str, Any]) -> tuple[str, dict, dict, dict]:
    unknown = sorted(set(config) - set(CONFIG_SECTIONS))
    if unknown:
        raise ValueError(f"unknown config section(s) {unknown}; valid sections: {list(CONFIG_SECTIONS)}")
    policy = dict(config.get("policy") or {})
    bad = sorted(set(policy) - {"name", "params", "init_from"})
    if bad:
        raise ValueError(f"unknown key(s) {bad} in the policy section; valid keys: ['init_from', 'name', 'params']")
    if "name" not in policy:
        raise ValueError("the policy section needs a `name` (e.g. mt_act)")
    return policy["name"], dict(policy.get("params") or {}), dict(config.get("trainer") or {}), dict(
        config.get("data") or {}
    )


def run_training(
    config: Mapping[str, Any],
    data_dir: str | os.PathLike | None,
    run_dir: str | os.PathLike,
    resume: bool = False,
    bundle=None,
    identity: Mapping[str, Any] | None = None,
    timings_dir: str | os.PathLike | None = None,
):
    """Validate the config, build data, policy and trainer, train; returns a ``TrainResult``.

    Every option is checked before any data is read or any step is taken. ``bundle`` (a
    ``training.datasets.DataBundle``, Python callers only) reuses datasets already built for
    this config's data section, e.g. across the runs of a grid search (``training.search``).
    ``identity`` (``run_identity``) is recorded in ``run_config.json``, before the first step,
    beside the machine, the threads and the precision the run uses. ``timings_dir``: where the
    run's wall clock goes (``Trainer``; None: the run folder)."""
    from roboagent_study.policies.registry import make_config, make_policy
    from roboagent_study.training.datasets import build_datasets
    from roboagent_study.training.trainer import Trainer, TrainerConfig, seed_everything

    name, params, trainer_params, data_params = _split_config(config)
    policy_config = make_config(name, params)
    trainer_config = TrainerConfig.from_dict(trainer_params)
    init = _load_init(config, name, policy_config) if not resume else None
    # Policies that read a window of observations (RT-1, BeT) declare it; MT-ACT has no field.
    if bundle is None:
        extra = None
        if init is not None:  # fine-tuning keeps the normalisation the weights were trained with
            from roboagent_study.data.dataset import NormStats
            from roboagent_study.policies.base import NORM_STATS_KEYS

            extra = {"norm_stats": NormStats(**{k: init["norm_stats"][k] for k in NORM_STATS_KEYS})}
        bundle = build_datasets(data_params, data_dir, chunk_size=policy_config.chunk_size,
                                obs_history=getattr(policy_config, "obs_history", 1), dataset_kwargs=extra)

    seed_everything(trainer_config.seed)  # identical initial weights on every rank
    policy = make_policy(name, params, bundle.norm_stats)
    if init is not None:
        policy.load_state_dict(init["state_dict"])
    trainer = Trainer(policy, bundle.train, bundle.val, trainer_config, run_dir, resume=resume,
                      timings_dir=timings_dir)
    if trainer.dist.main:
        from roboagent_study.machine import machine_info

        record = {"config": dict(config), "batch_size": trainer_config.batch_size,
                  "data_dir": _recorded_paths(data_dir),
                  "task_names": bundle.task_names, "n_train": len(bundle.train),
                  "n_train_trajectories": trainer.n_trajectories, "total_samples": trainer.total_samples,
                  "n_val": 0 if bundle.val is None else len(bundle.val),
                  "num_threads": trainer.num_threads, "precision": trainer.precision,
                  "world_size": trainer.dist.world_size, "machine": machine_info(),
                  "identity": None if identity is None else dict(identity)}
        _write_json(Path(run_dir) / RUN_CONFIG, record)
    return trainer.fit()


def _write_json(path: Path, obj: Any) -> None:
    from roboagent_study.data.files import write_json_atomic

    write_json_atomic(path, json.loads(json.dumps(obj, default=str)))


def recorded_path(path: str | os.PathLike) -> str:
    """``path`` as a record keeps it: relative to the working folder (the repository root, where
    the stages run) when it lies inside it, so the record does not name this machine's folders."""
    path = Path(path)
    if path.is_absolute():
        try:
            return Path(os.path.relpath(path, Path.cwd())).as_posix() if path.is_relative_to(Path.cwd()) else str(path)
        except ValueError:  # another drive
            return str(path)
    return path.as_posix()


def _recorded_paths(data_dir):
    if data_dir is None:
        return None
    if isinstance(data_dir, (str, os.PathLike)):
        return recorded_path(data_dir)
    return [recorded_path(d) for d in data_dir]


def _load_init(config: Mapping[str, Any], name: str, policy_config) -> dict | None:
    """The checkpoint ``policy.init_from`` names (file or run folder), checked against the run."""
    source = (config.get("policy") or {}).get("init_from")
    if source is None:
        return None
    from roboagent_study.policies.base import config_to_dict
    from roboagent_study.training.checkpoint import load_checkpoint, resolve_checkpoint

    ckpt = load_checkpoint(resolve_checkpoint(source))
    if ckpt["policy_name"] != name:
        raise ValueError(f"init_from {source} holds a {ckpt['policy_name']!r} policy, not {name!r}")
    mine = config_to_dict(policy_config)
    differ = sorted(k for k in mine if ckpt["policy_config"].get(k) != mine[k])
    if differ:
        raise ValueError(f"init_from {source}: its policy config differs in {differ}; a fine-tuned run keeps "
                         "the architecture of the run it starts from")
    return ckpt


#: Sections of params.yaml that hold training runs (``finetune_runs`` start from another run).
RUN_SECTIONS = ("runs", "plasticity_runs", "finetune_runs")
#: Where the study's runs live: ``init_from: <run>`` means ``runs/<run>``.
RUNS_ROOT = Path("runs")


def config_from_params(params: Mapping[str, Any], run: str) -> dict[str, Any]:
    """The training config of run ``run`` of ``params.yaml``: ``runs.<run>`` (or
    ``plasticity_runs.<run>`` / ``finetune_runs.<run>``) names a policy of ``policies`` and may override its params, the
    ``trainer`` and the ``training_data`` sections; ``data.tasks`` may name ``task_sets`` entries
    (``[$name, ...]``); ``init_from: <run>`` starts from ``runs/<run>``'s best checkpoint."""
    from roboagent_study.params import deep_merge, expand_task_sets

    runs = {}
    for section in RUN_SECTIONS:
        runs.update(dict(params.get(section) or {}))
    if run not in runs:
        raise ValueError(f"unknown run {run!r}; runs in params.yaml: {sorted(runs)}")
    spec = dict(runs[run] or {})
    policy = spec.get("policy", run)
    policies = dict(params.get("policies") or {})
    if policy not in policies:
        raise ValueError(f"run {run!r} names policy {policy!r}, not in params.yaml's policies {sorted(policies)}")
    data = deep_merge(dict(params.get("training_data") or {}), spec.get("data") or {})
    if data.get("tasks") is not None:
        data["tasks"] = expand_task_sets(data["tasks"], params.get("task_sets"), where=f"runs.{run}.data.tasks")
    trainer = deep_merge(dict(params.get("trainer") or {}), spec.get("trainer") or {})
    if spec.get("budget") is not None:
        trainer = apply_budget(trainer, run, spec, params.get("budgets"))
    seeds = run_seeds(params, run)
    trainer["seed"] = seeds[0]
    out = {
        "policy": {"name": policy, "params": deep_merge(policies[policy], spec.get("params") or {})},
        "trainer": trainer,
        "data": data,
    }
    if spec.get("init_from"):
        out["policy"]["init_from"] = str(RUNS_ROOT / spec["init_from"])
    return out


#: How a budget of params.yaml's ``budgets`` is measured: training samples seen, frame-epochs
#: (passes over every logged timestep), trajectory-epochs (samples / training trajectories: the
#: release's epoch, one random timestep per trajectory; the paper's equal 2,000 epochs) or
#: wall-clock minutes here.
BUDGET_MEASURES = ("samples", "epochs", "trajectory_epochs", "minutes")
#: Where a run's further training seeds go, inside its own folder: ``runs/<run>/seed<k>``.
SEED_DIR = "seed{seed}"


def run_seeds(params: Mapping[str, Any], run: str) -> list[int]:
    """The training seeds of run ``run``: its ``seeds`` list (several seeds of one run, each
    trained on the same data and evaluated on the same episodes), else the trainer's ``seed``."""
    spec = {}
    for section in RUN_SECTIONS:
        spec = dict((params.get(section) or {}).get(run) or spec)
    seeds = spec.get("seeds")
    if seeds is None:
        trainer = deep_merge_trainer(params, spec)
        return [int(trainer.get("seed", 0))]
    if (not isinstance(seeds, (list, tuple)) or not seeds or len(set(seeds)) != len(seeds)
            or not all(isinstance(x, int) and not isinstance(x, bool) for x in seeds)):
        raise ValueError(f"runs.{run}.seeds must be a non-empty list of distinct integers, got {seeds!r}")
    return [int(x) for x in seeds]


def deep_merge_trainer(params: Mapping[str, Any], spec: Mapping[str, Any]) -> dict[str, Any]:
    from roboagent_study.params import deep_merge

    return deep_merge(dict(params.get("trainer") or {}), dict(spec.get("trainer") or {}))


def seed_run_dir(run_dir: str | os.PathLike, seeds: Sequence[int], seed: int) -> Path:
    """Where seed ``seed`` of a run trains: the run folder itself for its first seed (so a run of
    one seed looks as before), ``<run_dir>/seed<k>`` for the others."""
    return Path(run_dir) if seed == seeds[0] else Path(run_dir) / SEED_DIR.format(seed=seed)


def budget_of(name: str, budgets: Mapping[str, Any] | None) -> tuple[str, float]:
    """``(measure, value)`` of budget ``name`` of params.yaml's ``budgets`` (one measure each;
    a measure set to null does not count)."""
    budgets = dict(budgets or {})
    if name not in budgets:
        raise ValueError(f"budget {name!r} is not in params.yaml's budgets {sorted(budgets)}")
    # a profile switches the measure by setting the other one to null (profiles merge key by key)
    spec = {k: v for k, v in dict(budgets[name] or {}).items() if v is not None}
    if len(spec) != 1 or next(iter(spec)) not in BUDGET_MEASURES:
        raise ValueError(f"budgets.{name} must hold exactly one of {list(BUDGET_MEASURES)}, got {spec!r}")
    measure, value = next(iter(spec.items()))
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value <= 0:
        raise ValueError(f"budgets.{name}.{measure} must be a positive number, got {value!r}")
    return measure, float(value)


def _stopping(trainer: dict[str, Any], measure: str, value: float) -> dict[str, Any]:
    """``trainer`` stopping at ``value`` of ``measure`` (and by nothing else)."""
    out = {**trainer, "max_steps": None, "time_budget_min": None, "max_trajectory_epochs": None}
    if measure == "samples":
        out["max_steps"] = max(1, math.ceil(value / int(out.get("batch_size", 1))))
    elif measure == "epochs":
        out["epochs"] = max(1, math.ceil(value))
    elif measure == "trajectory_epochs":
        # trajectories <= frames: `value` frame-epochs never end the run first
        out["max_trajectory_epochs"], out["epochs"] = value, max(1, math.ceil(value))
    else:
        out["time_budget_min"] = value
    return out


def apply_budget(trainer: dict[str, Any], run: str, spec: Mapping[str, Any],
                 budgets: Mapping[str, Any] | None) -> dict[str, Any]:
    """The trainer section of a run with a ``budget``: the one budget of its comparison group
    replaces the stopping rules, so the group's runs cannot differ in it (a run that also sets
    ``max_steps``, ``max_trajectory_epochs``, ``time_budget_min`` or ``budget_snapshot`` is an
    error). ``samples`` become ``max_steps`` at the run's batch size, ``epochs`` the trainer's
    ``epochs``, ``trajectory_epochs`` its ``max_trajectory_epochs``, all with no time limit;
    ``minutes`` become ``time_budget_min``.

    A run with ``train_to: {measure: value}`` (one measure, as in ``budgets``) trains on past
    its group's budget, to that length, and keeps ``budget.pt``, its weights at the group's
    budget (the trainer's ``budget_snapshot``): the group's equal-budget comparisons evaluate
    those (``checkpoint: budget.pt``), a training-time sweep the later snapshots of the same run."""
    own = sorted(set(spec.get("trainer") or {}) & {"max_steps", "max_trajectory_epochs", "time_budget_min",
                                                    "budget_snapshot"})
    if own:
        raise ValueError(f"run {run!r} has budget {spec['budget']!r} and sets trainer {own} too; the budget "
                         "decides when the group's runs stop (change budgets.<name> instead, or train_to)")
    measure, value = budget_of(str(spec["budget"]), budgets)
    if spec.get("train_to") is None:
        return _stopping(dict(trainer), measure, value)
    try:
        to_measure, to_value = budget_of("train_to", {"train_to": spec["train_to"]})
    except ValueError as err:
        raise ValueError(f"runs.{run}.train_to: {err}".replace("budgets.train_to ", "")) from None
    if to_measure == measure and to_value < value:
        raise ValueError(f"runs.{run}.train_to ({to_measure}: {to_value:g}) ends before its budget "
                         f"{spec['budget']!r} ({measure}: {value:g}); train_to trains past the budget")
    out = _stopping(dict(trainer), to_measure, to_value)
    out["budget_snapshot"] = {measure: value}
    return out


def add_train_arguments(parser: argparse.ArgumentParser) -> None:
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument("--config", help="YAML or JSON file: policy / trainer / data sections")
    src.add_argument("--from-params", metavar="RUN", help="a run of params.yaml's `runs` section (at its scale)")
    parser.add_argument("--params", default=None, help="params.yaml for --from-params (default: found upwards)")
    parser.add_argument("--scale", default=None, help="scale for --from-params (default: params.yaml's)")
    parser.add_argument("--data", nargs="+", default=None,
                        help="dataset folder(s) read as one dataset (default: the data section's `dirs`; "
                             "not needed for data kind 'synthetic')")
    parser.add_argument("--run-dir", required=True, help="output folder: checkpoints, metrics.csv")
    parser.add_argument("--timings", default=None, metavar="DIR",
                        help="folder for the run's wall clock (timings.csv, train.log, clock.json; a seed's "
                             "in DIR/seed<k>), apart from the run folder so that the run folder is a function of "
                             "the run's config, code and data (default: the run folder)")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true", help="continue the run in --run-dir from last.pt")
    again.add_argument("--continue", dest="continue_run", action="store_true",
                       help="what a DVC stage does: continue the run in --run-dir where it stopped if it is a run "
                            "of this config, code and data (a finished one is not trained again); a run folder "
                            "holding anything else is emptied, with a message, and the run starts over")


def _init_distributed(config: Mapping[str, Any]) -> bool:
    """Join the torchrun process group when launched with WORLD_SIZE > 1."""
    if int(os.environ.get("WORLD_SIZE", "1")) <= 1:
        return False
    import torch
    import torch.distributed as dist

    device = dict(config.get("trainer") or {}).get("device", "auto")
    backend = "nccl" if device != "cpu" and torch.cuda.is_available() else "gloo"
    dist.init_process_group(backend=backend)
    return True


def seed_configs(config: Mapping[str, Any], seeds: Sequence[int], run_dir: str | os.PathLike):
    """``(seed, config, run folder)`` of every training seed of one run."""
    import copy

    for seed in seeds:
        c = copy.deepcopy(dict(config))
        c["trainer"] = {**dict(c.get("trainer") or {}), "seed": int(seed)}
        yield seed, c, seed_run_dir(run_dir, seeds, seed)


def run_from_args(args: argparse.Namespace) -> int:
    seeds = None
    if getattr(args, "from_params", None):
        from roboagent_study.params import load_params

        params = load_params(args.params, args.scale)
        config = config_from_params(params, args.from_params)
        seeds = run_seeds(params, args.from_params)
    else:
        config = load_config_file(args.config)
    seeds = seeds or [int(dict(config.get("trainer") or {}).get("seed", 0))]
    distributed = _init_distributed(config)
    try:
        data = args.data[0] if args.data and len(args.data) == 1 else args.data
        results = []
        timings = getattr(args, "timings", None)
        if getattr(args, "continue_run", False):
            _drop_other_seeds(Path(args.run_dir), seeds)
            if timings is not None:
                _drop_other_seeds(Path(timings), seeds)
        for seed, c, d in seed_configs(config, seeds, args.run_dir):
            t = None if timings is None else seed_run_dir(timings, seeds, seed)
            if not getattr(args, "continue_run", False):
                results.append((seed, run_training(c, data, d, resume=args.resume, timings_dir=t)))
                continue
            identity = run_identity(c, data)
            resume = prepare_run_dir(d, identity)
            done = finished_result(d, t) if resume else None
            results.append((seed, done or run_training(c, data, d, resume=resume, identity=identity, timings_dir=t)))
    finally:
        if distributed:
            import torch.distributed as dist

            dist.destroy_process_group()
    if int(os.environ.get("RANK", "0")) == 0:
        for seed, result in results:
            best = "none" if result.best_metric is None else f"{result.best_metric:.5f}"
            print(f"seed {seed}: trained {result.global_step} steps ({result.stop_reason}) on {result.num_threads} "
                  f"threads in {result.precision}; best {best}; last checkpoint {result.last_checkpoint}")
    return 0


# --- a DVC stage's run folder (persist: true) ---------------------------------------------------
def run_identity(config: Mapping[str, Any], data_dir=None) -> dict[str, Any]:
    """What a run's weights are a function of (``training.fingerprint``): its config less the
    trainer's operational options, the training code, the data files and the checkpoint it
    starts from."""
    from roboagent_study.training.checkpoint import resolve_checkpoint
    from roboagent_study.training.fingerprint import code_fingerprint, file_sha256, files_fingerprint
    from roboagent_study.training.trainer import OPERATIONAL

    config = json.loads(json.dumps(dict(config), default=str))  # plain containers, as recorded
    config["trainer"] = {k: v for k, v in dict(config.get("trainer") or {}).items() if k not in OPERATIONAL}
    data = dict(config.get("data") or {})
    if data.get("kind", "roboset") == "roboset":
        dirs = data_dir if data_dir is not None else data.get("dirs") or []
        dirs = [dirs] if isinstance(dirs, (str, os.PathLike)) else list(dirs)
        data_fp = files_fingerprint(dirs)
    else:
        data_fp = None  # generated from the config alone
    init = (config.get("policy") or {}).get("init_from")
    return {"config": config, "code": code_fingerprint(), "data": data_fp,
            "init_from": None if init is None else file_sha256(resolve_checkpoint(init))}


def prepare_run_dir(run_dir: str | os.PathLike, identity: Mapping[str, Any]) -> bool:
    """Whether the run in ``run_dir`` continues (its ``run_config.json`` records ``identity``);
    otherwise its files are deleted, with a message naming what differs, for a fresh start
    (its sub-folders, further seeds' runs, stay)."""
    run_dir = Path(run_dir)
    if not (run_dir / LAST_CHECKPOINT).is_file():
        return False
    record = run_dir / RUN_CONFIG
    before = json.loads(record.read_text()).get("identity") if record.is_file() else None
    identity = json.loads(json.dumps(dict(identity), default=str))  # as recorded
    if before == identity:
        print(f"{run_dir}: continuing the run there (same config, code and data)", file=sys.stderr)
        return True
    from roboagent_study.training.fingerprint import differences

    what = "it records no identity" if before is None else "it differs in " + ", ".join(differences(before, identity))
    print(f"{run_dir}: holds a run of another setting ({what}); deleting it and starting over", file=sys.stderr)
    for f in run_dir.iterdir():
        if f.is_file() or f.is_symlink():
            f.unlink()
    return False


def finished_result(run_dir: str | os.PathLike, timings_dir: str | os.PathLike | None = None):
    """The ``TrainResult`` of a finished run in ``run_dir`` (None if it is not finished); its
    wall time from the checkpoint (a clocked run) or the run's ``clock.json`` (``timings_dir``)."""
    from roboagent_study.training.checkpoint import load_checkpoint
    from roboagent_study.training.trainer import BEST, TrainResult, read_clock

    run_dir = Path(run_dir)
    ts = load_checkpoint(run_dir / LAST_CHECKPOINT)["trainer_state"] or {}
    if not ts.get("finished"):
        return None
    print(f"{run_dir}: finished earlier with this config, code and data; not trained again", file=sys.stderr)
    best = run_dir / BEST
    return TrainResult(run_dir=run_dir, last_checkpoint=run_dir / LAST_CHECKPOINT,
                       best_checkpoint=best if best.exists() else None, global_step=ts["global_step"],
                       epoch=ts["epoch"], best_metric=ts["best_metric"], stop_reason="finished earlier",
                       wall_s=_finished_wall(ts, read_clock(run_dir if timings_dir is None else timings_dir)),
                       precision=ts.get("precision", "fp32"),
                       num_threads=ts.get("num_threads", 0))


def _finished_wall(ts: Mapping[str, Any], clock: Mapping[str, Any]) -> float:
    if ts.get("wall_s") is not None:
        return float(ts["wall_s"])
    last = clock.get("last") or {}
    return float(last["wall_s"]) if last.get("step") == ts["global_step"] else float("nan")


def _drop_other_seeds(run_dir: Path, seeds: Sequence[int]) -> None:
    """Delete the seed folders of ``run_dir`` that are not among ``seeds`` (a run's seed list changed)."""
    keep = {SEED_DIR.format(seed=s) for s in seeds[1:]}
    if not run_dir.is_dir():
        return
    import re
    import shutil

    for d in sorted(run_dir.iterdir()):
        if d.is_dir() and re.fullmatch(SEED_DIR.format(seed=r"\d+"), d.name) and d.name not in keep:
            print(f"{d}: a seed the run no longer has; deleting it", file=sys.stderr)
            shutil.rmtree(d)


#: The trainer's resumable checkpoint (``trainer.LAST``; named here so that no torch is imported).
LAST_CHECKPOINT = "last.pt"


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m roboagent_study.training.train", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_train_arguments(parser)
    args = parser.parse_args(argv)
    try:
        return run_from_args(args)
    except (ValueError, FileNotFoundError) as err:
        print(f"train: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
