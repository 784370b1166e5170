import csv
import math

import pytest
import torch

from roboagent_study.training.checkpoint import load_checkpoint, load_policy
from roboagent_study.training.synthetic import SyntheticChunkDataset
from roboagent_study.training.trainer import CLOCK, METRIC_COLUMNS, TIMINGS, Trainer, TrainerConfig, read_clock


def _rows(run_dir):
    with (run_dir / "metrics.csv").open() as f:
        return list(csv.DictReader(f))


def test_trains_and_writes_checkpoints_and_metrics(make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, val = datasets
    run, clock = tmp_path / "run", tmp_path / "timings"
    result = Trainer(make_tiny_policy(), train, val, tiny_trainer_config(epochs=2), run, timings_dir=clock).fit()
    assert result.stop_reason == "epochs" and result.epoch == 2
    assert result.global_step == 2 * 3  # 10 samples, batch 4 -> 3 steps per epoch
    assert (run / "last.pt").exists() and (run / "best.pt").exists()
    rows = _rows(run)
    assert tuple(rows[0])[: len(METRIC_COLUMNS)] == METRIC_COLUMNS
    assert "train_l1" in rows[0] and "train_kld" in rows[0]
    assert not {"wall_s", "samples_per_s"} & set(rows[0])   # the clock goes to the timings folder
    val_rows = [r for r in rows if r["val_loss"]]
    assert [int(r["epoch"]) for r in val_rows] == [0, 1]
    with (clock / TIMINGS).open() as f:
        times = list(csv.DictReader(f))
    assert [r["step"] for r in times] == [r["step"] for r in rows]   # the same rows, timed
    assert all(float(r["samples_per_s"]) > 0 for r, m in zip(times, rows) if not m["val_loss"])
    assert sorted(p.name for p in clock.iterdir()) == [CLOCK, TIMINGS]   # (no progress lines asked for)
    state = load_checkpoint(run / "last.pt")["trainer_state"]
    assert state["finished"] and state["global_step"] == 6
    # the run's budget is steps, not minutes: no checkpoint holds the clock, clock.json does
    assert state["wall_s"] is None and load_checkpoint(run / "best.pt")["trainer_state"]["wall_s"] is None
    assert read_clock(clock)["last"] == {"step": 6, "wall_s": result.wall_s} and result.wall_s > 0
    tmp_path = run
    assert result.best_metric == min(float(r["val_loss"]) for r in val_rows)
    best = load_checkpoint(tmp_path / "best.pt")
    assert "optimizer" not in best["trainer_state"] and best["trainer_state"]["best_metric"] == result.best_metric
    assert load_policy(tmp_path / "best.pt", expected_name="mt_act").act is not None


@pytest.mark.parametrize("stop_at", [3, 4])  # at an epoch boundary and mid-epoch
def test_resume_reaches_the_same_weights(stop_at, make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, val = datasets
    cfg = tiny_trainer_config(epochs=2)
    Trainer(make_tiny_policy(), train, val, cfg, tmp_path / "straight").fit()

    class Interrupted(Trainer):
        def _out_of_time(self):  # the time-budget path, triggered at a chosen step
            return self.global_step >= stop_at

    part = Interrupted(make_tiny_policy(), train, val, cfg, tmp_path / "resumed").fit()
    assert part.stop_reason == "time_budget" and part.global_step == stop_at
    result = Trainer(make_tiny_policy(seed=99), train, val, cfg, tmp_path / "resumed", resume=True).fit()
    assert result.global_step == 6
    # the clock is not in the checkpoints (a step budget): the resumed run continues it from clock.json
    assert load_checkpoint(tmp_path / "resumed" / "last.pt")["trainer_state"]["wall_s"] is None
    assert result.wall_s > part.wall_s > 0 and read_clock(tmp_path / "resumed")["last"]["wall_s"] == result.wall_s

    a = load_checkpoint(tmp_path / "straight" / "last.pt")["state_dict"]
    b = load_checkpoint(tmp_path / "resumed" / "last.pt")["state_dict"]
    assert a.keys() == b.keys()
    assert all(torch.equal(a[k], b[k]) for k in a), [k for k in a if not torch.equal(a[k], b[k])]
    steps = [int(r["step"]) for r in _rows(tmp_path / "resumed") if not r["val_loss"]]
    assert steps == sorted(set(steps))  # no duplicated rows after the resume


def test_time_budget_stops_cleanly(make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, val = datasets
    result = Trainer(make_tiny_policy(), train, val, tiny_trainer_config(epochs=50, time_budget_min=0.0), tmp_path).fit()
    assert result.stop_reason == "time_budget" and result.global_step == 1
    assert (tmp_path / "best.pt").exists()
    state = load_checkpoint(tmp_path / "last.pt")["trainer_state"]
    assert state["global_step"] == 1
    assert state["wall_s"] == result.wall_s > 0   # a time budget: the weights follow the clock, which resume needs


def test_max_steps_and_backbone_lr(make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, _ = datasets
    policy = make_tiny_policy()
    before = {n: p.detach().clone() for n, p in policy.named_parameters()}
    cfg = tiny_trainer_config(max_steps=2, backbone_lr=0.0, weight_decay=0.1)
    result = Trainer(policy, train, None, cfg, tmp_path).fit()
    assert result.global_step == 2 and result.stop_reason == "max_steps"
    for n, p in policy.named_parameters():
        frozen = n.startswith("model.backbone.")
        assert torch.equal(p.detach(), before[n]) == frozen, n


def test_data_that_does_not_fit_is_refused_before_training(make_tiny_policy, tiny_trainer_config, tmp_path):
    cfg = tiny_trainer_config()
    short = SyntheticChunkDataset(n_samples=4, chunk_size=4)
    with pytest.raises(ValueError, match=r"training data does not fit.*chunk_size=5"):
        Trainer(make_tiny_policy(), short, None, cfg, tmp_path)
    seven = SyntheticChunkDataset(n_samples=4, chunk_size=5, action_dim=7)
    with pytest.raises(ValueError, match=r"action_dim=8"):
        Trainer(make_tiny_policy(), seven, None, cfg, tmp_path)
    with pytest.raises(ValueError, match="empty"):
        Trainer(make_tiny_policy(), SyntheticChunkDataset(n_samples=0, chunk_size=5), None, cfg, tmp_path)


def test_resuming_another_model_or_config_is_refused(make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, _ = datasets
    cfg = tiny_trainer_config(max_steps=1)
    Trainer(make_tiny_policy(), train, None, cfg, tmp_path).fit()
    with pytest.raises(ValueError, match="already holds a run"):
        Trainer(make_tiny_policy(), train, None, cfg, tmp_path)
    with pytest.raises(ValueError, match=r"another mt_act config; differing options: \['dim_model'\]"):
        Trainer(make_tiny_policy(dim_model=16), train, None, cfg, tmp_path, resume=True)
    with pytest.raises(ValueError, match=r"different trainer options \['lr'\]"):
        Trainer(make_tiny_policy(), train, None, tiny_trainer_config(max_steps=1, lr=0.5), tmp_path, resume=True)
    ckpt = torch.load(tmp_path / "last.pt", weights_only=True)
    ckpt["policy_name"] = "rt1"
    torch.save(ckpt, tmp_path / "last.pt")
    with pytest.raises(ValueError, match="checkpoint of a 'rt1' policy, not 'mt_act'"):
        Trainer(make_tiny_policy(), train, None, cfg, tmp_path, resume=True)


def test_trainer_config_errors():
    with pytest.raises(ValueError, match=r"unknown TrainerConfig option\(s\) \['learning_rate'\]; valid options"):
        TrainerConfig.from_dict({"learning_rate": 1e-4})
    with pytest.raises(ValueError, match="lr_schedule must be one of"):
        TrainerConfig(lr_schedule="step")
    with pytest.raises(ValueError, match="batch_size must be >= 1, got 0"):
        TrainerConfig(batch_size=0)


def test_snapshots_keep_the_weights_at_the_given_minutes(make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, val = datasets
    cfg = tiny_trainer_config(epochs=2, snapshot_minutes=[1e-9, 600])   # due at once / never
    Trainer(make_tiny_policy(), train, val, cfg, tmp_path).fit()
    snap = load_checkpoint(tmp_path / "snapshot_1e-09min.pt")
    assert snap["trainer_state"]["global_step"] == 1       # written when the first step passed it
    assert not (tmp_path / "snapshot_600min.pt").exists()
    with pytest.raises(ValueError, match="snapshot_minutes must be > 0"):
        tiny_trainer_config(snapshot_minutes=[0])


def test_cosine_follows_the_time_budget_when_it_ends_the_run_first(make_tiny_policy, datasets,
                                                                     tiny_trainer_config, tmp_path):
    train, val = datasets
    cfg = tiny_trainer_config(epochs=1000, warmup_steps=0, min_lr_ratio=0.0, time_budget_min=10.0)
    trainer = Trainer(make_tiny_policy(), train, val, cfg, tmp_path)
    factor = trainer.scheduler.lr_lambdas[0]
    assert factor(1) == pytest.approx(1.0, abs=1e-4)  # no time spent, step 1 of 3,000
    trainer._budget_clock = 300.0  # half the budget: the cosine is half-way down
    assert factor(1) == pytest.approx(0.5, abs=1e-3)
    trainer._budget_clock = 600.0
    assert factor(1) == pytest.approx(0.0, abs=1e-9)
    # Without a budget the steps alone decide.
    plain = Trainer(make_tiny_policy(), train, val, tiny_trainer_config(epochs=2, warmup_steps=0),
                    tmp_path / "plain")
    assert plain.scheduler.lr_lambdas[0](3) == pytest.approx(0.5, abs=1e-9)  # step 3 of 6


def test_time_budgeted_run_ends_at_the_minimum_lr(make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, val = datasets

    class Clock(Trainer):  # one budget minute per step: the cosine reaches 0 at step 4
        def _out_of_time(self):
            self._budget_clock = 60.0 * self.global_step
            return self.global_step >= 4

    cfg = tiny_trainer_config(epochs=1000, warmup_steps=0, time_budget_min=4.0)
    result = Clock(make_tiny_policy(), train, val, cfg, tmp_path).fit()
    assert result.stop_reason == "time_budget" and result.global_step == 4
    lrs = [float(r["lr"]) for r in _rows(tmp_path) if not r["val_loss"]]
    assert lrs[0] == pytest.approx(1e-3) and lrs[-1] == pytest.approx(1e-3 * 0.5 * (1 + math.cos(math.pi * 0.75)))
    assert lrs == sorted(lrs, reverse=True)


def test_validation_is_capped_to_evenly_spaced_samples(make_tiny_policy, tiny_trainer_config, tmp_path):
    train = SyntheticChunkDataset(n_samples=10, chunk_size=5, seed=0)
    seen = []

    class Counting(SyntheticChunkDataset):
        def __getitem__(self, i):
            seen.append(i)
            return super().__getitem__(i)

    val = Counting(n_samples=9, chunk_size=5, seed=1)
    trainer = Trainer(make_tiny_policy(), train, val, tiny_trainer_config(val_max_samples=3), tmp_path)
    seen.clear()
    capped = trainer.validate()
    assert sorted(seen) == [0, 4, 8]
    assert trainer.validate() == capped  # the same samples every time
    with pytest.raises(ValueError, match="val_max_samples must be >= 1"):
        tiny_trainer_config(val_max_samples=0)
