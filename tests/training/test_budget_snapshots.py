"""Snapshots by samples seen, the budget snapshot, trajectory-epochs, time-based checkpoints, threads."""

import json

import pytest
import torch

from roboagent_study.training.checkpoint import load_checkpoint
from roboagent_study.training.synthetic import SyntheticChunkDataset
from roboagent_study.training.train import apply_budget
from roboagent_study.training.trainer import BUDGET, SNAPSHOTS, Trainer, all_cores, trajectory_count


class Trajectories(SyntheticChunkDataset):
    """10 samples in 2 trajectories of 5 steps (the RoboSet dataset's ``episode_lengths``)."""

    @property
    def episode_lengths(self):
        return [5] * (len(self) // 5)


def test_samples_snapshots_and_the_budget_snapshot_are_kept_where_the_samples_pass(
        make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, val = datasets  # 10 samples, batch 4: steps see 4, 8, 10 | 14, 18, 20
    cfg = tiny_trainer_config(epochs=2, snapshot_samples=[8, 15], budget_snapshot={"samples": 10})
    Trainer(make_tiny_policy(), train, val, cfg, tmp_path).fit()
    steps = {name: load_checkpoint(tmp_path / name)["trainer_state"]["global_step"]
             for name in ("snapshot_8samples.pt", "snapshot_15samples.pt", BUDGET)}
    assert steps == {"snapshot_8samples.pt": 2, "snapshot_15samples.pt": 5, BUDGET: 3}
    record = json.loads((tmp_path / SNAPSHOTS).read_text())
    assert {k: v["samples"] for k, v in record.items()} == {"snapshot_8samples.pt": 8, "snapshot_15samples.pt": 18,
                                                           BUDGET: 10}
    assert record[BUDGET]["epochs_seen"] == 1.0 and record[BUDGET]["trajectory_epochs"] == 1.0  # no episodes: 10


def test_a_snapshot_after_the_runs_end_is_refused_at_start(make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, val = datasets  # 2 epochs of 10 samples: the run sees 20
    for bad, match in (({"snapshot_samples": [21]}, r"snapshot_samples \[21\] fall after the run's end: the run "
                                                    r"trains 20 samples"),
                       ({"snapshot_minutes": [3], "time_budget_min": 2}, r"snapshot_minutes \[3.0\] fall after the "
                                                                          "run's end: its time budget is 2 min"),
                       ({"budget_snapshot": {"epochs": 3}}, r"budget_snapshot \{'epochs': 3.0\} \(30 samples\) falls "
                                                            "after the run's end"),
                       ({"budget_snapshot": {"minutes": 5}, "time_budget_min": 1}, "falls after the run's end")):
        with pytest.raises(ValueError, match=match):
            Trainer(make_tiny_policy(), train, val, tiny_trainer_config(epochs=2, **bad), tmp_path)
    assert not (tmp_path / "last.pt").exists()
    with pytest.raises(ValueError, match="snapshot_samples must be whole numbers"):
        tiny_trainer_config(snapshot_samples=[2.5])
    with pytest.raises(ValueError, match="budget_snapshot must be one"):
        tiny_trainer_config(budget_snapshot={"steps": 3})


def test_trajectory_epochs_stop_the_run_and_are_logged(make_tiny_policy, tiny_trainer_config, tmp_path):
    train = Trajectories(n_samples=10, chunk_size=5, seed=0)
    assert trajectory_count(train) == 2 and trajectory_count(SyntheticChunkDataset(n_samples=3, chunk_size=5)) == 3
    cfg = tiny_trainer_config(epochs=100, max_trajectory_epochs=5, budget_snapshot={"trajectory_epochs": 2})
    result = Trainer(make_tiny_policy(), train, None, cfg, tmp_path).fit()
    # 5 trajectory-epochs = 10 samples: one frame-epoch of 3 steps
    assert (result.stop_reason, result.global_step, result.samples) == ("trajectory_epochs", 3, 10)
    import pandas as pd

    last = pd.read_csv(tmp_path / "metrics.csv").iloc[-1]
    assert (last["samples"], last["epochs_seen"], last["trajectory_epochs"]) == (10, 1.0, 5.0)
    assert json.loads((tmp_path / SNAPSHOTS).read_text())[BUDGET]["samples"] == 4  # 2 x 2 trajectories


def test_a_run_trained_past_its_budget_keeps_the_budget_snapshot():
    budgets = {"main": {"samples": 64}}
    spec = {"budget": "main", "train_to": {"samples": 256}}
    trainer = apply_budget({"batch_size": 8, "max_steps": 5}, "mt_act", spec, budgets)
    assert trainer["max_steps"] == 32 and trainer["budget_snapshot"] == {"samples": 64.0}
    assert apply_budget({"batch_size": 8}, "r", {"budget": "main"}, budgets).get("budget_snapshot") is None
    paper = apply_budget({"batch_size": 8}, "r", {"budget": "p"}, {"p": {"trajectory_epochs": 2000}})
    assert (paper["max_trajectory_epochs"], paper["epochs"], paper["max_steps"]) == (2000, 2000, None)
    with pytest.raises(ValueError, match=r"train_to \(samples: 32\) ends before its budget 'main' \(samples: 64\)"):
        apply_budget({"batch_size": 8}, "r", {"budget": "main", "train_to": {"samples": 32}}, budgets)
    with pytest.raises(ValueError, match=r"runs.r.train_to: must hold exactly one of"):
        apply_budget({"batch_size": 8}, "r", {"budget": "main", "train_to": {"steps": 32}}, budgets)
    with pytest.raises(ValueError, match=r"sets trainer \['budget_snapshot'\] too"):
        apply_budget({}, "r", {"budget": "main", "trainer": {"budget_snapshot": {"samples": 1}}}, budgets)


def test_last_checkpoint_every_few_minutes_survives_a_kill_mid_epoch(make_tiny_policy, datasets,
                                                                      tiny_trainer_config, tmp_path):
    train, val = datasets

    class Killed(Trainer):  # the process dies in its third step, inside the first epoch
        def _train_step(self, batch):
            if self.global_step == 2:
                raise KeyboardInterrupt
            return super()._train_step(batch)

    for every, step in ((None, None), (1e-9, 2)):
        run = tmp_path / str(every)
        with pytest.raises(KeyboardInterrupt):
            Killed(make_tiny_policy(), train, val, tiny_trainer_config(epochs=2, checkpoint_every_min=every), run).fit()
        last = run / "last.pt"
        assert (load_checkpoint(last)["trainer_state"]["global_step"] if last.exists() else None) == step
    resumed = Trainer(make_tiny_policy(), train, val, tiny_trainer_config(epochs=2, checkpoint_every_min=1e-9),
                      tmp_path / "1e-09", resume=True)
    assert resumed.global_step == 2 and resumed.fit().global_step == 6


def test_threads_default_to_every_core_and_are_recorded(make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, _ = datasets
    before = torch.get_num_threads()
    try:
        result = Trainer(make_tiny_policy(), train, None, tiny_trainer_config(max_steps=1, num_threads=None),
                         tmp_path).fit()
        assert result.num_threads == all_cores() == torch.get_num_threads()
        assert load_checkpoint(tmp_path / "last.pt")["trainer_state"]["num_threads"] == all_cores()
    finally:
        torch.set_num_threads(before)


def test_resume_refuses_another_budget_under_a_cosine_and_another_training_set(
        make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, val = datasets
    Trainer(make_tiny_policy(), train, val, tiny_trainer_config(max_steps=2), tmp_path).fit()
    with pytest.raises(ValueError, match=r"another budget .*'total_steps': 2.*'total_steps': 3.*cosine"):
        Trainer(make_tiny_policy(), train, val, tiny_trainer_config(max_steps=3), tmp_path, resume=True)
    other = SyntheticChunkDataset(n_samples=12, chunk_size=5, seed=0)
    with pytest.raises(ValueError, match="trained on 10 samples of 10 trajectories; the training set now has 12"):
        Trainer(make_tiny_policy(), other, val, tiny_trainer_config(max_steps=2), tmp_path, resume=True)
    # under a constant learning rate a run may be extended
    constant = tmp_path / "constant"
    Trainer(make_tiny_policy(), train, val, tiny_trainer_config(max_steps=2, lr_schedule="constant"), constant).fit()
    longer = Trainer(make_tiny_policy(), train, val, tiny_trainer_config(max_steps=3, lr_schedule="constant"),
                     constant, resume=True).fit()
    assert longer.global_step == 3
