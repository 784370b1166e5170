"""Window policies through run_training (obs_history reaches the data) and the grid search."""

import csv

import pytest

from roboagent_study.training.checkpoint import load_policy
from roboagent_study.training.datasets import build_datasets
from roboagent_study.training.search import (
    PAPER_GRIDS,
    apply_point,
    grid_points,
    grid_search,
    run_name,
)
from roboagent_study.training.train import run_training

WINDOW = dict(backbone_widths=[8, 8, 16, 16], backbone_blocks=[1, 1, 1, 1], dim_model=32, n_heads=2,
              dim_feedforward=64, n_layers=1, image_hw=[32, 56], obs_history=2)
PARAMS = {"rt1": dict(WINDOW, n_bins=16), "bet": dict(WINDOW, n_clusters=3, kmeans_iters=5)}


def _config(name, **trainer):
    return {
        "policy": {"name": name, "params": dict(PARAMS[name])},
        "trainer": {"max_steps": 2, "batch_size": 4, "lr": 1e-3, "progress": False, "device": "cpu", **trainer},
        "data": {"kind": "synthetic", "val_fraction": 0.25, "n_samples": 12},
    }


@pytest.mark.parametrize("name", ["rt1", "bet"])
def test_run_training_builds_the_window_the_policy_declares(name, tmp_path):
    result = run_training(_config(name), None, tmp_path / "run")
    assert result.global_step == 2 and result.best_metric is not None
    policy = load_policy(result.last_checkpoint, expected_name=name)
    assert policy.config.obs_history == 2
    if name == "bet":  # the trainer fitted the clusters on the training data before step 1
        assert bool(policy.clusters_fitted) and policy.cluster_centers.abs().sum() > 0


def test_data_with_another_history_is_refused():
    with pytest.raises(ValueError, match="data obs_history=3 differs from the policy's obs_history=2"):
        build_datasets({"kind": "synthetic", "obs_history": 3}, None, chunk_size=1, obs_history=2)
    bundle = build_datasets({"kind": "synthetic", "n_samples": 4, "val_fraction": 0.0}, None,
                            chunk_size=1, obs_history=2)
    assert bundle.train[1]["history_images"].shape[0] == 2 and bundle.train[1]["history_pad"].tolist() == [True, False]
    assert "history_images" not in build_datasets({"kind": "synthetic", "n_samples": 4}, None, chunk_size=1).train[0]


def test_grid_points_and_overrides():
    points = grid_points({"policy.n_bins": [16, 32], "trainer.lr": [1e-3, 1e-4]})
    assert points == [{"policy.n_bins": 16, "trainer.lr": 1e-3}, {"policy.n_bins": 16, "trainer.lr": 1e-4},
                      {"policy.n_bins": 32, "trainer.lr": 1e-3}, {"policy.n_bins": 32, "trainer.lr": 1e-4}]
    base = _config("rt1")
    cfg = apply_point(base, points[3])
    assert cfg["policy"]["params"]["n_bins"] == 32 and cfg["trainer"]["lr"] == 1e-4
    assert base["policy"]["params"]["n_bins"] == 16  # the base config is left alone
    assert run_name(3, points[3]) == "03_n_bins-32_lr-0.0001"
    with pytest.raises(ValueError, match="grid key 'lr' must be '<section>.<name>'"):
        grid_points({"lr": [1e-3]})
    with pytest.raises(ValueError, match="needs a non-empty list"):
        grid_points({"trainer.lr": []})


def test_grid_search_picks_the_lowest_validation_loss_and_resumes(tmp_path):
    grid = {"policy.n_bins": [16, 64], "trainer.weight_decay": [1e-2, 1e-4]}
    result = grid_search(_config("rt1"), grid, tmp_path / "search")
    assert len(result.rows) == 4 and all(r["global_step"] == 2 for r in result.rows)
    assert result.best["val_loss"] == min(r["val_loss"] for r in result.rows)
    with result.table.open() as f:
        table = list(csv.DictReader(f))
    assert [r["run"] for r in table] == [r["run"] for r in result.rows]
    assert float(table[0]["val_loss"]) == pytest.approx(result.rows[0]["val_loss"])
    best_files = [tmp_path / "search" / r["run"] / "best.pt" for r in result.rows]
    stamps = [f.stat().st_mtime_ns for f in best_files]
    again = grid_search(_config("rt1"), grid, tmp_path / "search")  # finished runs are not retrained
    assert [r["val_loss"] for r in again.rows] == [r["val_loss"] for r in result.rows]
    assert [f.stat().st_mtime_ns for f in best_files] == stamps


def test_grid_search_over_bet_clusters(tmp_path):
    result = grid_search(_config("bet", max_steps=1), {"policy.n_clusters": [2, 4]}, tmp_path / "search")
    assert [r["policy.n_clusters"] for r in result.rows] == [2, 4] and result.best in result.rows


def test_grid_search_checks_every_point_first_and_needs_validation(tmp_path):
    with pytest.raises(ValueError, match="n_bins must be >= 2, got 1"):
        grid_search(_config("rt1"), {"policy.n_bins": [16, 1]}, tmp_path / "a")
    assert not (tmp_path / "a" / "00_n_bins-16").exists()
    cfg = _config("rt1")
    cfg["data"]["val_fraction"] = 0.0
    with pytest.raises(ValueError, match="needs a validation split"):
        grid_search(cfg, {"trainer.lr": [1e-3]}, tmp_path / "b")


def test_paper_grids_are_the_papers():
    from roboagent_study.reference import paper_numbers

    try:
        search = paper_numbers()["hyperparameters"]["baseline_search"]
    except FileNotFoundError:
        pytest.skip("paper_numbers.yaml is absent")
    for name, size_key in (("rt1", "policy.n_bins"), ("bet", "policy.n_clusters")):
        grid = PAPER_GRIDS[name]
        assert grid["trainer.lr"] == search["learning_rates"]
        assert grid["trainer.weight_decay"] == search["adamw_weight_decay"]
    assert PAPER_GRIDS["rt1"]["policy.n_bins"] == search["discrete_action_sizes"]
    assert PAPER_GRIDS["bet"]["policy.n_clusters"] == search["bet_action_clusters"]
    assert len(grid_points(PAPER_GRIDS["rt1"])) == len(grid_points(PAPER_GRIDS["bet"])) == 18


def test_bet_trains_on_roboset_files_with_a_window(tmp_path):
    import numpy as np

    from roboagent_study.constants import CAMERAS
    from roboagent_study.data.roboset import TrialData, trial_path, write_trials

    def trial(seed, n=8):
        rng = np.random.default_rng(seed)
        images = {f"rgb_{c}": rng.integers(0, 256, (n, 32, 56, 3), dtype=np.uint8) for c in CAMERAS}
        return TrialData(ctrl_arm=rng.normal(size=(n, 7)), ctrl_ee=rng.uniform(size=(n, 1)),
                         qp_arm=rng.normal(size=(n, 7)), qv_arm=rng.normal(size=(n, 7)), qp_ee=rng.uniform(size=n),
                         qv_ee=rng.normal(size=n), time=np.arange(n) / 5.0, pose_ee=rng.normal(size=(n, 7)),
                         solved=1.0, attrs={}, **images)

    def embed(sentences):
        v = np.random.default_rng(0).normal(size=(len(sentences), 384)).astype(np.float32)
        return v / np.linalg.norm(v, axis=1, keepdims=True)

    root = tmp_path / "roboset"
    write_trials(trial_path(root, "baking_prep", "pick_butter", 1, stamp="20240101-000000"),
                 [trial(k) for k in range(3)], {"task_name": "pick_butter", "instruction": "pick butter"})
    config = _config("bet")
    config["data"] = {"kind": "roboset", "val_fraction": 0.34}
    bundle = build_datasets(config["data"], root, chunk_size=1, dataset_kwargs={"embed_fn": embed}, obs_history=2)
    assert bundle.train[0]["history_pad"].tolist() == [True, False]
    result = run_training(config, root, tmp_path / "run", bundle=bundle)
    assert result.global_step == 2 and result.best_metric is not None


def _params(tmp_path, grid="paper"):
    import yaml

    params = {
        "scale": "default",
        "policies": {"rt1": dict(PARAMS["rt1"]), "vil": {}},
        "trainer": {"max_steps": 50, "batch_size": 4, "lr": 1e-4, "weight_decay": 1e-4, "progress": False,
                    "device": "cpu"},
        "training_data": {"kind": "synthetic", "val_fraction": 0.25, "n_samples": 12},
        "task_sets": {"few": ["a", "b"]},
        "runs": {"rt1": {"policy": "rt1"}, "vil": {"policy": "vil"}},
        "searches": {"rt1": {"run": "rt1", "grid": grid, "trainer": {"max_steps": 1}, "params": {"n_layers": 1}},
                     "vil": {"run": "vil"}},
    }
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(params))
    return params, path


def test_search_config_takes_the_run_and_the_search_overrides(tmp_path):
    from roboagent_study.training.search import search_config_from_params

    params, _ = _params(tmp_path)
    config, grid, used = search_config_from_params(params, "rt1")
    assert grid == PAPER_GRIDS["rt1"]
    assert config["trainer"]["max_steps"] == 1 and config["trainer"]["lr"] == 1e-4
    assert config["policy"]["params"]["n_layers"] == 1 and config["policy"]["params"]["n_bins"] == 16
    params["searches"]["rt1"]["data"] = {"tasks": ["$few"]}
    assert search_config_from_params(params, "rt1")[0]["data"]["tasks"] == ["a", "b"]
    with pytest.raises(ValueError, match="unknown search 'bet'; searches in params.yaml: \\['rt1', 'vil'\\]"):
        search_config_from_params(params, "bet")
    with pytest.raises(ValueError, match="the paper searched \\['bet', 'rt1'\\] only, not 'vil'"):
        search_config_from_params(params, "vil")
    params["searches"]["rt1"]["grid"] = [1, 2]
    with pytest.raises(ValueError, match="grid must be 'paper' or a mapping"):
        search_config_from_params(params, "rt1")


def test_search_command_writes_the_table_and_what_it_chose(tmp_path, capsys):
    import json

    from roboagent_study.cli import main

    _, path = _params(tmp_path, grid={"policy.n_bins": [8, 16], "trainer.lr": [1e-3]})
    rc = main(["search", "--from-params", "rt1", "--params", str(path), "--run-root", str(tmp_path / "runs"),
               "--out", str(tmp_path / "out")])
    assert rc == 0
    summary = json.loads((tmp_path / "out" / "rt1.json").read_text())
    with (tmp_path / "out" / "rt1.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["policy.n_bins"] for r in rows] == ["8", "16"] and "run_dir" not in rows[0]
    losses = {int(r["policy.n_bins"]): float(r["val_loss"]) for r in rows}
    assert summary["best"]["policy.n_bins"] == min(losses, key=losses.get)
    assert summary["used"] == {"policy.n_bins": 16, "trainer.lr": 1e-4}       # the run's own values
    assert summary["used_val_loss"] is None and summary["used_is_best"] is False  # lr 1e-4 is off the grid
    assert summary["points"] == 2 and summary["trainer"]["max_steps"] == 1
    assert "search rt1: 2 points" in capsys.readouterr().out
    assert not list((tmp_path / "out").glob("*.tmp"))
    # the results are functions of the search's inputs; its wall time goes apart, where the report reads it
    assert "wall_s" not in rows[0]
    times = json.loads((tmp_path / "timings" / "search_rt1.json").read_text())
    assert set(times["points"]) == {r["run"] for r in rows} and times["wall_s"] > 0
    from roboagent_study.analysis.study import search_table

    assert search_table(tmp_path / "out")["wall_s"].tolist() == [times["wall_s"]]
