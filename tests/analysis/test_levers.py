"""The lever table: each variant's success, its paired difference to the base, its cost."""

import csv
import json

import pytest

from roboagent_study.analysis.levers import lever_table, markdown

COLS = ["method", "run", "kind", "task", "activity", "level", "condition", "episode", "seed", "success"]


def _variant(root, name, successes, policy, samples=3200):
    run = root / "runs" / name
    run.mkdir(parents=True)
    (run / "run_config.json").write_text(json.dumps({
        "n_train": 1600, "config": {"policy": {"params": policy}, "trainer": {"lr": 5e-4, "max_steps": 100}}}))
    with (run / "metrics.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["step", "samples", "val_loss"])
        w.writeheader()
        w.writerow({"step": 100, "samples": samples, "val_loss": 0.25})
    ev = root / "evals" / name
    ev.mkdir(parents=True)
    with (ev / "episodes.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLS)
        w.writeheader()
        for i, s in enumerate(successes):
            w.writerow({"method": "mt_act", "run": name, "kind": "task", "task": f"t{i % 2}", "activity": "",
                        "level": "L1", "condition": "none", "episode": i // 2, "seed": 100 + i, "success": s})


def test_variants_are_paired_with_the_base_and_costed(tmp_path):
    _variant(tmp_path, "base", [1, 0, 0, 0, 1, 0, 0, 0], {"n_decoder_layers": 3})
    _variant(tmp_path, "dec1", [1, 1, 0, 1, 1, 1, 0, 0], {"n_decoder_layers": 1})
    (tmp_path / "speed.json").write_text(json.dumps({"samples_per_s": {"base": 40.0, "dec1": 50.0},
                                                     "machine": {"cpu_kind": "x"}, "threads": 2}))
    table = lever_table(tmp_path)
    rows = {v["variant"]: v for v in table["variants"]}
    assert rows["base"]["successes"] == 2 and rows["dec1"]["successes"] == 5
    assert rows["dec1"]["vs_base"] == pytest.approx(3 / 8) and rows["dec1"]["vs_base_paired"]
    assert rows["dec1"]["vs_base_low"] < rows["dec1"]["vs_base"] < rows["dec1"]["vs_base_high"]
    assert rows["dec1"]["cpu_minutes"] == pytest.approx(3200 / 50 / 60)
    assert rows["base"]["frame_epochs"] == pytest.approx(2.0)
    lines = markdown(table)
    assert any("n_decoder_layers=1" in line for line in lines)


def test_missing_base_is_a_clear_error(tmp_path):
    _variant(tmp_path, "dec1", [1, 0], {"n_decoder_layers": 1})
    with pytest.raises(ValueError, match="base"):
        lever_table(tmp_path)
