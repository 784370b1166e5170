"""The trainer's precision option: bf16 autocast where the CPU has it, fp32 elsewhere, recorded,
resumed exactly; channels_last weights."""

import pytest
import torch

from roboagent_study.policies import precision as precision_mod
from roboagent_study.policies.precision import autocast, resolve_precision
from roboagent_study.training.checkpoint import load_checkpoint
from roboagent_study.training.trainer import Trainer, TrainerConfig


def _no_bf16(monkeypatch):
    monkeypatch.setattr(precision_mod, "bf16_supported", lambda device="cpu": False)


def test_auto_falls_back_to_fp32_where_bf16_is_unsupported(monkeypatch, make_tiny_policy, datasets,
                                                         tiny_trainer_config, tmp_path):
    _no_bf16(monkeypatch)
    assert resolve_precision("auto", "cpu") == "fp32"
    train, val = datasets
    result = Trainer(make_tiny_policy(), train, val, tiny_trainer_config(epochs=1, precision="auto"), tmp_path).fit()
    assert result.precision == "fp32"
    assert load_checkpoint(tmp_path / "last.pt")["trainer_state"]["precision"] == "fp32"
    assert load_checkpoint(tmp_path / "best.pt")["trainer_state"]["precision"] == "fp32"


def test_auto_is_bf16_where_supported(monkeypatch):
    monkeypatch.setattr(precision_mod, "bf16_supported", lambda device="cpu": True)
    assert resolve_precision("auto", "cpu") == "bf16"
    assert resolve_precision("fp32", "cpu") == "fp32"


def test_bad_precision_is_refused():
    with pytest.raises(ValueError, match=r"precision must be one of .*'fp16'"):
        TrainerConfig(precision="fp16")
    with pytest.raises(ValueError, match="resolved precision"):
        autocast("auto")


def test_bf16_forward_runs_in_bf16_and_the_loss_in_fp32(make_tiny_policy, datasets):
    policy = make_tiny_policy()
    batch = torch.utils.data.default_collate([datasets[0][i] for i in range(4)])
    seen = []
    hook = policy.model.action_head.register_forward_hook(lambda m, i, o: seen.append(o.dtype))
    with autocast("bf16"):
        loss, _ = policy.loss(batch)
    hook.remove()
    assert seen == [torch.bfloat16] and loss.dtype == torch.float32
    loss.backward()
    assert all(p.grad.dtype == torch.float32 for p in policy.parameters() if p.grad is not None)


@pytest.mark.parametrize("stop_at", [3, 4])  # at an epoch boundary and mid-epoch
def test_a_bf16_channels_last_run_resumes_exactly(stop_at, make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, val = datasets
    cfg = tiny_trainer_config(epochs=2, precision="bf16", channels_last=True)
    straight = Trainer(make_tiny_policy(), train, val, cfg, tmp_path / "straight").fit()
    assert straight.precision == "bf16"

    class Interrupted(Trainer):
        def _out_of_time(self):
            return self.global_step >= stop_at

    Interrupted(make_tiny_policy(), train, val, cfg, tmp_path / "resumed").fit()
    resumed = Trainer(make_tiny_policy(seed=99), train, val, cfg, tmp_path / "resumed", resume=True)
    assert resumed.policy.model.backbone.stem[0].weight.is_contiguous(memory_format=torch.channels_last)
    assert resumed.fit().global_step == 6
    a = load_checkpoint(tmp_path / "straight" / "last.pt")["state_dict"]
    b = load_checkpoint(tmp_path / "resumed" / "last.pt")["state_dict"]
    assert all(torch.equal(a[k], b[k]) for k in a), [k for k in a if not torch.equal(a[k], b[k])]
    # ...and bf16 really differs from fp32 (the option is not a no-op)
    Trainer(make_tiny_policy(), train, val, tiny_trainer_config(epochs=2), tmp_path / "fp32").fit()
    c = load_checkpoint(tmp_path / "fp32" / "last.pt")["state_dict"]
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_resuming_in_another_precision_is_refused(monkeypatch, make_tiny_policy, datasets, tiny_trainer_config,
                                                  tmp_path):
    train, _ = datasets
    Trainer(make_tiny_policy(), train, None, tiny_trainer_config(max_steps=1, precision="auto"), tmp_path).fit()
    recorded = load_checkpoint(tmp_path / "last.pt")["trainer_state"]["precision"]
    monkeypatch.setattr(precision_mod, "bf16_supported", lambda device="cpu": recorded == "fp32")
    with pytest.raises(ValueError, match=f"was trained in {recorded}"):
        Trainer(make_tiny_policy(), train, None, tiny_trainer_config(max_steps=2, precision="auto"), tmp_path,
                resume=True)


def test_the_optimizer_is_fused_adamw(make_tiny_policy, datasets, tiny_trainer_config, tmp_path):
    train, val = datasets
    trainer = Trainer(make_tiny_policy(), train, val, tiny_trainer_config(epochs=1), tmp_path)
    assert isinstance(trainer.optimizer, torch.optim.AdamW) and trainer.optimizer.defaults["fused"]
