"""The same inputs regenerate the same outputs, byte for byte: a small `collect`, an `augment` of
it and the dataset notebook, and a tiny train stage and eval stage, each run twice into separate
folders and compared file by file.

The executed notebook (``build/notebooks/*.ipynb``) is left out: papermill records when each cell
ran in it, and no stage depends on it. So are the timing files (``--timings``: the data stages'
``timings/<stage>.json``, a run's ``runs/timings/<run>`` and ``timings/train_<run>.json``, an
evaluation's ``timings/eval_<name>.json``), which hold the wall times on purpose, outside the
outputs other stages depend on.
"""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
TASKS = ["pick_butter_drawer", "flap_open_oven"]   # the dataset notebook's sample tasks: it draws both


def _files(root: Path) -> dict[str, bytes]:
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def assert_same_files(a: Path, b: Path) -> dict[str, bytes]:
    fa, fb = _files(a), _files(b)
    assert sorted(fa) == sorted(fb), f"different files: {sorted(set(fa) ^ set(fb))}"
    differ = [name for name in fa if fa[name] != fb[name]]
    assert not differ, f"files that differ between two runs on the same inputs: {differ}"
    return fa


def _study(root: Path, workers: int) -> Path:
    """One fresh copy of the study's inputs at ``root``, its data collected, augmented and reported."""
    from roboagent_study.augment.config import AugmentConfig
    from roboagent_study.augment.runner import augment_dataset
    from roboagent_study.data.collect import CollectConfig, collect
    from roboagent_study.notebooks import run_notebook

    shutil.copytree(REPO / "notebooks", root / "notebooks", ignore=shutil.ignore_patterns("lab"), symlinks=True)
    shutil.copy(REPO / "params.yaml", root / "params.yaml")
    data = root / "data" / "roboset_sim"      # the params' collect.out, relative to the study's root
    collect(CollectConfig(out=str(data), tasks=TASKS, demos_per_task=1, scenes=[1], image_size=(16, 24),
                          depth=True, workers=workers), progress=False, timings=root / "timings" / "collect.json")
    augment_dataset(data, root / "data" / "augmented", AugmentConfig(n=1, workers=1), progress=False,
                    log=root / "timings" / "augment.json")
    run_notebook("01_dataset", {"params_file": "params.yaml"}, root=root)   # no DVC project there: in place
    return root


def _study_in(root: Path, workers: int) -> None:  # a spawned process's entry: the study from a fresh start
    import os

    os.environ.pop("ROBOAGENT_SCALE", None)
    os.chdir(root)
    _study(root, workers)


@pytest.mark.slow  # two small collections, augmentations and dataset notebooks (about a minute)
def test_collect_augment_and_the_dataset_notebook_regenerate_the_same_bytes(tmp_path):
    # Each run in a fresh process, as a stage runs: in a test process that had run other rendering tests,
    # an in-process collect once rendered other images (a fresh process, as every stage is, did not).
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    roots = []
    for name, workers in (("a", 1), ("b", 2)):   # the worker count is not an input of the data either
        root = tmp_path / name
        root.mkdir()
        p = ctx.Process(target=_study_in, args=(root, workers))
        p.start()
        p.join(timeout=600)
        assert p.exitcode == 0, f"the study run {name} failed (exit {p.exitcode})"
        roots.append(root)
    a, b = roots

    data = assert_same_files(a / "data" / "roboset_sim", b / "data" / "roboset_sim")
    assert sum(name.endswith(".h5") for name in data) == 2 and "collect_summary.json" in data
    augmented = assert_same_files(a / "data" / "augmented", b / "data" / "augmented")
    assert sum(name.endswith(".h5") for name in augmented) == 2 and "augment_settings.json" in augmented
    report = assert_same_files(a / "results" / "dataset", b / "results" / "dataset")
    assert {"skill_distribution.pdf", "sample_pick_butter_drawer.pdf", "sample_flap_open_oven.png"} <= set(report)
    # the times went to the timing files, and they did differ: the comparison above is not vacuous
    assert (a / "timings" / "collect.json").read_bytes() != (b / "timings" / "collect.json").read_bytes()


# --- a train stage and an eval stage, each run twice -----------------------------------------------
TINY_MT_ACT = dict(backbone_widths=[8, 8, 16, 16], backbone_blocks=[1, 1, 1, 1], dim_model=32, n_heads=2,
                   dim_feedforward=64, n_encoder_layers=1, n_decoder_layers=2, n_vae_encoder_layers=1,
                   chunk_size=5, image_hw=[32, 56])


def _train_stage(root: Path, run: str = "tiny") -> None:
    """What a train stage runs (dvc.yaml), in ``root``: ``train --continue`` into ``runs/<run>`` with its
    clock in ``runs/timings/<run>``, then ``train-summary`` into ``results/training``. A step budget, so
    the run's files are a function of its config, code and data; a last.pt by the clock mid-run too."""
    import yaml

    from roboagent_study.cli import main

    config = {"policy": {"name": "mt_act", "params": TINY_MT_ACT},
              "trainer": {"max_steps": 6, "batch_size": 4, "device": "cpu", "num_threads": 1, "log_every_steps": 1,
                          "progress_every_s": 0.01, "checkpoint_every_min": 1e-6, "snapshot_samples": [8],
                          "lr_schedule": "cosine", "warmup_steps": 1, "lr": 1e-3},
              "data": {"kind": "synthetic", "val_fraction": 0.25, "n_samples": 12}}
    (root / "config.yaml").write_text(yaml.safe_dump(config))
    assert main(["train", "--config", "config.yaml", "--run-dir", f"runs/{run}", "--timings", f"runs/timings/{run}",
                 "--continue"]) == 0
    assert main(["train-summary", run, "--metrics", f"runs/{run}/metrics.csv", "--timings", f"runs/timings/{run}",
                 "--out", "results/training"]) == 0


def _eval_stage(root: Path, name: str = "tiny_l1") -> None:
    """What an eval stage runs: the run's best.pt rolled out by two workers (rows come back in any
    order), one video per level, its times to ``results/timings/eval_<name>.json``."""
    from roboagent_study.evaluation.config import EvalConfig
    from roboagent_study.evaluation.policy_loader import policy_spec
    from roboagent_study.evaluation.runner import evaluate
    from roboagent_study.sim.tasks import get_task

    tasks = ("slide_open_drawer", "plunge_toaster")
    config = EvalConfig(levels=("L1",), episodes=2, tasks=tasks, image_size=(32, 56), horizon=4, workers=2,
                        videos_per_level=1)
    source, _ = policy_spec("mt_act", "runs/tiny", "cpu", "tiny")
    rng = np.random.default_rng(0)   # fixed instruction embeddings (no sentence model here)
    embeddings = {get_task(t).instruction: rng.normal(size=384).astype(np.float32) for t in tasks}
    result = evaluate(config, source, f"results/evaluation/{name}", embeddings=embeddings, restart_changed=True,
                      timings=f"results/timings/eval_{name}.json")
    assert not result.errors and len(result.rows) == 4


@pytest.mark.slow  # two tiny trainings and two tiny evaluations (about a minute)
def test_a_train_and_an_eval_stage_regenerate_the_same_bytes(tmp_path, monkeypatch):
    monkeypatch.delenv("ROBOAGENT_SCALE", raising=False)
    roots = []
    for name in ("a", "b"):
        root = tmp_path / name
        root.mkdir()
        monkeypatch.chdir(root)
        _train_stage(root)
        _eval_stage(root)
        roots.append(root)
    a, b = roots

    run = assert_same_files(a / "runs" / "tiny", b / "runs" / "tiny")   # what the eval stages depend on
    assert {"last.pt", "best.pt", "snapshot_8samples.pt", "metrics.csv", "snapshots.json", "run_config.json"} \
        <= set(run)
    assert not {"train.log", "timings.csv", "clock.json"} & set(run)
    training = assert_same_files(a / "results" / "training", b / "results" / "training")
    assert set(training) == {"tiny_metrics.csv", "tiny_summary.json", "tiny_run.json"}
    summary = training["tiny_summary.json"].decode()   # the DVC metrics: deterministic numbers only, keys sorted
    assert list(json.loads(summary)) == ["samples_seen", "val_loss"] and json.loads(summary)["samples_seen"] == 18
    evaluation = assert_same_files(a / "results" / "evaluation", b / "results" / "evaluation")
    assert {"tiny_l1/episodes.csv", "tiny_l1/summary.json", "tiny_l1/tables.json", "tiny_l1/eval_config.json"} \
        <= set(evaluation) and any(n.startswith("tiny_l1/videos/") for n in evaluation)
    assert "timing.json" not in {Path(n).name for n in evaluation}
    record = json.loads(evaluation["tiny_l1/eval_config.json"])
    assert record["checkpoint"] == "runs/tiny/best.pt"   # relative: the record names no folder of this machine
    # the times went apart, and they did differ: the comparisons above are not vacuous
    for clock in ("runs/timings/tiny/clock.json", "results/timings/train_tiny.json",
                  "results/timings/eval_tiny_l1.json"):
        assert (a / clock).read_bytes() != (b / clock).read_bytes(), clock
    assert (a / "runs" / "timings" / "tiny" / "train.log").is_file()
