"""Training reads the data layer's RoboSet files: the thin seam in ``training.datasets``."""

import numpy as np
import pytest

from roboagent_study.constants import CAMERAS, LANG_DIM
from roboagent_study.data.roboset import TrialData, trial_path, write_trials
from roboagent_study.policies import make_policy
from roboagent_study.training.datasets import build_datasets
from roboagent_study.training.trainer import Trainer


def _trial(seed, n=12, hw=(32, 56)):
    rng = np.random.default_rng(seed)
    images = {f"rgb_{c}": rng.integers(0, 256, (n, *hw, 3), dtype=np.uint8) for c in CAMERAS}
    return TrialData(
        ctrl_arm=rng.normal(size=(n, 7)), ctrl_ee=rng.uniform(size=(n, 1)), qp_arm=rng.normal(size=(n, 7)),
        qv_arm=rng.normal(size=(n, 7)), qp_ee=rng.uniform(size=n), qv_ee=rng.normal(size=n),
        time=np.arange(n) / 5.0, pose_ee=rng.normal(size=(n, 7)), solved=1.0, attrs={}, **images,
    )


def _embed(sentences):
    rng = np.random.default_rng(0)
    v = rng.normal(size=(len(sentences), LANG_DIM)).astype(np.float32)
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_trains_on_roboset_files(tiny_params, tiny_trainer_config, tmp_path):
    root = tmp_path / "roboset"
    for task, scene in (("slide_open_drawer", 1), ("pick_butter", 2)):
        write_trials(trial_path(root, "baking_prep", task, scene, stamp="20240101-000000"),
                     [_trial(scene * 10 + k) for k in range(3)],
                     {"task_name": task, "instruction": task.replace("_", " "), "activity": "baking_prep"})
    bundle = build_datasets({"kind": "roboset", "val_fraction": 0.34}, root, chunk_size=5,
                            dataset_kwargs={"embed_fn": _embed})
    assert bundle.task_names == ["pick_butter", "slide_open_drawer"] and bundle.val is not None
    assert set(bundle.norm_stats) == {"action_mean", "action_std", "qpos_mean", "qpos_std"}
    policy = make_policy("mt_act", tiny_params, bundle.norm_stats)
    result = Trainer(policy, bundle.train, bundle.val, tiny_trainer_config(max_steps=2), tmp_path / "run").fit()
    assert result.global_step == 2 and result.best_metric is not None

    with pytest.raises(ValueError, match="differs from the policy's chunk_size=5"):
        build_datasets({"chunk_size": 20}, root, chunk_size=5)
    with pytest.raises(ValueError, match=r"unknown DatasetConfig option\(s\) \['val_frac'\]"):
        build_datasets({"val_frac": 0.1}, root, chunk_size=5)


def test_loader_benchmark_runs_more_batches_than_one_epoch_holds(tmp_path):
    from roboagent_study.training.benchmark import loader_samples_per_s

    root = tmp_path / "roboset"
    write_trials(trial_path(root, "baking_prep", "slide_open_drawer", 1, stamp="20240101-000000"),
                 [_trial(k) for k in range(2)],
                 {"task_name": "slide_open_drawer", "instruction": "slide open drawer", "activity": "baking_prep"})
    study = {"training_data": {"kind": "roboset", "val_fraction": 0.0}, "policies": {"mt_act": {"chunk_size": 5}}}
    # 24 samples: 6 batches of 4 per epoch, 30 asked for
    assert loader_samples_per_s([str(root)], study, batch_size=4, batches=30,
                                dataset_kwargs={"embed_fn": _embed}) > 0
    with pytest.raises(ValueError, match="fewer than a batch of 64"):
        loader_samples_per_s([str(root)], study, batch_size=64, dataset_kwargs={"embed_fn": _embed})
