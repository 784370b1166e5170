"""The training entry points: the module's main, the CLI sub-command, early config errors."""

import argparse
import json

import pytest

from roboagent_study.training import commands
from roboagent_study.training.train import main, run_training


def _config(tiny_params, **trainer):
    return {
        "policy": {"name": "mt_act", "params": tiny_params},
        "trainer": {"max_steps": 2, "batch_size": 4, "progress": False, "device": "cpu", **trainer},
        "data": {"kind": "synthetic", "val_fraction": 0.25, "n_samples": 8},
    }


def test_train_main_runs_and_resumes(tiny_params, tmp_path, capsys):
    cfg = tmp_path / "cfg.yaml"
    cfg.write_text(json.dumps(_config(tiny_params)))  # JSON is valid YAML
    assert main(["--config", str(cfg), "--run-dir", str(tmp_path / "run")]) == 0
    assert "trained 2 steps (max_steps)" in capsys.readouterr().out
    cfg.write_text(json.dumps(_config(tiny_params, max_steps=3)))
    assert main(["--config", str(cfg), "--run-dir", str(tmp_path / "run"), "--resume"]) == 0
    assert "trained 3 steps" in capsys.readouterr().out
    assert main(["--config", str(cfg), "--run-dir", str(tmp_path / "run")]) == 2  # refuses to overwrite
    assert "already holds a run" in capsys.readouterr().err


def test_cli_sub_command_is_registered(tiny_params, tmp_path):
    parser = argparse.ArgumentParser()
    commands.add_commands(parser.add_subparsers(dest="command"))
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps(_config(tiny_params)))
    args = parser.parse_args(["train", "--config", str(cfg), "--run-dir", str(tmp_path / "run")])
    assert args.handler(args) == 0
    assert (tmp_path / "run" / "last.pt").exists()


@pytest.mark.parametrize(
    "change, message",
    [
        (lambda c: c["policy"]["params"].update(chunk_size=0), "chunk_size must be an integer >= 1, got 0"),
        (lambda c: c["policy"]["params"].update(widht=3), r"unknown MTACTConfig option\(s\) \['widht'\]"),
        (lambda c: c["trainer"].update(epoch=3), r"unknown TrainerConfig option\(s\) \['epoch'\]"),
        (lambda c: c.update(optimiser={}), r"unknown config section\(s\) \['optimiser'\]"),
        (lambda c: c["data"].update(kind="hdf5"), "data kind must be one of"),
        (lambda c: c["data"].update(kind="roboset"), "needs a data directory"),
    ],
)
def test_bad_config_fails_before_training(change, message, tiny_params, tmp_path):
    config = _config(tiny_params)
    change(config)
    with pytest.raises(ValueError, match=message):
        run_training(config, None, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_fine_tuning_starts_from_the_checkpoint_and_keeps_its_normalisation(tiny_params, tmp_path):
    import torch

    from roboagent_study.training.checkpoint import load_checkpoint

    base = run_training(_config(tiny_params), None, tmp_path / "base")
    start = load_checkpoint(base.last_checkpoint)
    cfg = _config(tiny_params, max_steps=1, lr=1e-12, weight_decay=0.0, grad_clip_norm=None)
    cfg["policy"]["init_from"] = str(tmp_path / "base")
    tuned = run_training(cfg, None, tmp_path / "tuned")
    end = load_checkpoint(tuned.last_checkpoint)
    assert end["norm_stats"] == start["norm_stats"]
    for k, v in start["state_dict"].items():   # lr ~0: the weights are the starting point's
        if v.is_floating_point() and "running" not in k:
            assert torch.allclose(end["state_dict"][k], v, atol=1e-8), k
    other = dict(tiny_params, dim_model=tiny_params["dim_model"] * 2)
    bad = {**cfg, "policy": {"name": "mt_act", "params": other, "init_from": str(tmp_path / "base")}}
    with pytest.raises(ValueError, match=r"its policy config differs in \['dim_model'\]"):
        run_training(bad, None, tmp_path / "bad")


def test_config_from_params_finds_runs_task_sets_and_init(tiny_params):
    from roboagent_study.training.train import config_from_params

    params = {
        "policies": {"mt_act": tiny_params}, "trainer": {"lr": 1e-4}, "training_data": {"kind": "roboset"},
        "task_sets": {"pair": ["a", "b"]},
        "runs": {"sub": {"policy": "mt_act", "data": {"tasks": ["$pair"]}},
                 "more": {"policy": "mt_act", "data": {"tasks": ["$pair", "c", "a"]}}},
        "finetune_runs": {"tuned": {"policy": "mt_act", "init_from": "sub", "trainer": {"lr": 1e-5}}},
    }
    assert config_from_params(params, "sub")["data"]["tasks"] == ["a", "b"]
    assert config_from_params(params, "more")["data"]["tasks"] == ["a", "b", "c"]
    tuned = config_from_params(params, "tuned")
    assert tuned["policy"]["init_from"] == "runs/sub" and tuned["trainer"]["lr"] == 1e-5
    params["runs"]["sub"]["data"]["tasks"] = ["$nope"]
    with pytest.raises(ValueError, match=r"unknown task set '\$nope' in runs.sub.data.tasks; known sets: \['\$pair'\] "
                                         r"\(the registry's sets, e.g. \$L3, are not known here"):
        config_from_params(params, "sub")
    with pytest.raises(ValueError, match=r"unknown run 'x'; runs in params.yaml: \['more', 'sub', 'tuned'\]"):
        config_from_params(params, "x")


def _budget_params(tiny_params, **runs):
    return {"policies": {"mt_act": tiny_params}, "trainer": {"batch_size": 8, "time_budget_min": 16, "seed": 0},
            "training_data": {"kind": "synthetic"},
            "budgets": {"main": {"samples": 100}, "short": {"minutes": 2}, "paper": {"epochs": 2000}},
            "runs": runs}


def test_a_budget_replaces_the_stopping_rules_of_every_run_of_its_group(tiny_params):
    from roboagent_study.training.train import config_from_params

    params = _budget_params(tiny_params, a={"policy": "mt_act", "budget": "main"},
                            b={"policy": "mt_act", "budget": "main", "trainer": {"batch_size": 4, "lr": 3e-4}},
                            c={"policy": "mt_act", "budget": "short"}, d={"policy": "mt_act", "budget": "paper"},
                            e={"policy": "mt_act"})
    a, b = (config_from_params(params, r)["trainer"] for r in "ab")
    # equal samples at any batch size, and no time limit left to cut one run short
    assert (a["max_steps"] * a["batch_size"], b["max_steps"] * b["batch_size"]) == (104, 100)
    assert a["time_budget_min"] is None and b["time_budget_min"] is None
    c = config_from_params(params, "c")["trainer"]
    assert c["time_budget_min"] == 2 and c["max_steps"] is None
    d = config_from_params(params, "d")["trainer"]
    assert d["epochs"] == 2000 and d["max_steps"] is None and d["time_budget_min"] is None
    assert config_from_params(params, "e")["trainer"]["time_budget_min"] == 16   # no budget: as before


@pytest.mark.parametrize("spec, budgets, message", [
    ({"budget": "main", "trainer": {"max_steps": 5}}, None,
     r"run 'r' has budget 'main' and sets trainer \['max_steps'\] too"),
    ({"budget": "nope"}, None, r"budget 'nope' is not in params.yaml's budgets \['main', 'paper', 'short'\]"),
    ({"budget": "main"}, {"main": {"samples": 10, "minutes": 2}}, "budgets.main must hold exactly one of"),
    ({"budget": "main"}, {"main": {"samples": -1}}, r"budgets.main.samples must be a positive number, got -1"),
    ({"seeds": [0, 0]}, None, r"runs.r.seeds must be a non-empty list of distinct integers, got \[0, 0\]"),
])
def test_bad_budgets_and_seeds_are_refused(spec, budgets, message, tiny_params):
    from roboagent_study.training.train import config_from_params

    params = _budget_params(tiny_params, r={"policy": "mt_act", **spec})
    if budgets is not None:
        params["budgets"] = budgets
    with pytest.raises(ValueError, match=message):
        config_from_params(params, "r")


def test_seeds_train_one_run_per_seed_in_its_folder(tiny_params, tmp_path, capsys):
    import yaml

    from roboagent_study.training.train import config_from_params, run_seeds

    params = {"policies": {"mt_act": tiny_params}, "budgets": {"main": {"samples": 8}},
              "trainer": {"batch_size": 4, "progress": False, "device": "cpu", "seed": 0},
              "training_data": {"kind": "synthetic", "val_fraction": 0.25, "n_samples": 8},
              "runs": {"multi": {"policy": "mt_act", "budget": "main", "seeds": [3, 5]}}}
    assert run_seeds(params, "multi") == [3, 5] and config_from_params(params, "multi")["trainer"]["seed"] == 3
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(params))
    run = tmp_path / "runs" / "multi"
    assert main(["--from-params", "multi", "--params", str(path), "--run-dir", str(run)]) == 0
    out = capsys.readouterr().out
    assert "seed 3: trained 2 steps" in out and "seed 5: trained 2 steps" in out
    assert (run / "last.pt").is_file() and (run / "seed5" / "last.pt").is_file()
    seeds = [json.loads((d / "run_config.json").read_text())["config"]["trainer"]["seed"] for d in (run, run / "seed5")]
    assert seeds == [3, 5]
    # the trainer logs the training samples seen (the report's budget measure): 2 steps of 4 over 6 samples
    import pandas as pd

    last = pd.read_csv(run / "metrics.csv").iloc[-1]
    assert (last["samples"], last["epochs_seen"]) == (6, 1.0)
