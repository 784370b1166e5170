"""The benchmark note is rendered from the result files: change a file, the note changes."""

import json

import pytest

from roboagent_study.evaluation.benchmark_note import eval_speed_record, main, render_note

TIMING = {"episodes": 8, "steps": 400, "episode_s_total": 100.0, "render_s": 40.0, "policy_s": 30.0,
          "sim_s": 10.0, "elapsed_s": 60.0, "episodes_per_min": 8.0}


def _write(folder, name, record):
    (folder / name).write_text(json.dumps(record))


@pytest.fixture()
def folder(tmp_path):
    _write(tmp_path, "training.json", {
        "baseline_samples_per_s": 30.25, "samples_per_s": 90.75, "ratio": 3.0, "threads": 2,
        "recipe": {"precision_resolved": "bf16", "batch_size": 32, "channels_last": True},
        "flops_per_sample": 1.78e9, "loader_samples_per_s": 150.5, "baseline_peak_fraction": 0.1, "recipe_peak_fraction": 0.15,
        "peak_definition": "threads x clock", "clock_ghz": 2.6,
        "load": ["12:00:00 up 1:00,  0 user,  load average: 1.25, 2.00, 3.00"]})
    _write(tmp_path, "sim.json", {"env_steps_per_s": 41.5, "stock_steps_per_s": 20.75, "ratio": 2.0,
                                  "render_ms_per_step": 12.0, "stock_render_ms_per_step": 40.0,
                                  "mean_abs_pixel_diff": {"left": 0.0177, "wrist": 0.2231}})
    for label, code, rate in (("b1", "before", 4.0), ("a1", "after", 7.0), ("a2", "after", 9.0), ("b2", "before", 4.0)):
        d = tmp_path / label
        d.mkdir()
        _write(d, "timing.json", {**TIMING, "episodes_per_min": rate})
    return tmp_path


def test_note_shows_the_figures_of_the_files(folder):
    text = render_note(folder)
    assert "| `training.json` | not recorded | 2 | bf16, batch 32, channels_last | 30.2 | 90.8 | **3.00** | 1.78 |" in text
    assert "| 1.25 |" in text  # the load average recorded with the run
    assert "150.5 samples/s, against the recipe's 90.8" in text
    assert "**2.00**" in text and "wrist 0.2231" in text
    _write(folder, "sim.json", {"env_steps_per_s": 30.0, "stock_steps_per_s": 20.0, "ratio": 1.5})
    assert "**1.50**" in render_note(folder) and "**2.00**" not in render_note(folder)


def test_eval_speed_ratio_is_computed_from_the_runs(folder):
    runs = [(n, c, folder / n) for n, c in (("b1", "before"), ("a1", "after"), ("a2", "after"), ("b2", "before"))]
    main([str(folder), *sum((["--eval-run", n, c, str(d)] for n, c, d in runs), []), "--eval-design", "same ckpt"])
    record = json.loads((folder / "eval_speed.json").read_text())
    assert [r["episodes_per_min"] for r in record["runs"]] == [4.0, 7.0, 9.0, 4.0]
    note = (folder / "NOTE.md").read_text()
    assert "**2.00x**" in note and "same ckpt" in note  # (7 + 9) / 2 over (4 + 4) / 2
    assert not (folder / "NOTE.md.tmp").exists()


def test_bad_files_are_named(folder):
    _write(folder, "training_bad.json", {"ratio": 2.0})
    with pytest.raises(ValueError, match="training_bad.json lacks"):
        render_note(folder)
    with pytest.raises(ValueError, match="'later'"):
        eval_speed_record([("x", "later", folder / "b1")], "")


def test_a_recipe_comparison_is_built_from_runs_and_evaluations_and_rendered(tmp_path):
    from roboagent_study.evaluation.benchmark_note import recipe_record, render_note

    variants = []
    for name, lr, wins in (("lr 2e-4", 2e-4, 4), ("lr 5e-4", 5e-4, 18)):
        run, ev = tmp_path / "runs" / name, tmp_path / "eval" / name
        run.mkdir(parents=True), ev.mkdir(parents=True)
        (run / "run_config.json").write_text(json.dumps({"config": {
            "trainer": {"precision": "auto", "batch_size": 32, "lr": lr, "warmup_steps": 100},
            "policy": {"name": "mt_act", "params": {}}}}))
        (run / "metrics.csv").write_text("epoch,step,val_loss,samples\n1,250,,8000\n2,458,0.24,14614\n")
        (ev / "episodes.csv").write_text("level,success\n" + "".join(f"L1,{int(i < wins)}\n" for i in range(40)))
        variants.append((name, run, ev))
    record = recipe_record(variants, "MT-ACT's learning rate", "side by side, 9 minutes each")
    assert record["recipes"]["lr 5e-4"]["l1_success"] == 18 / 40 and record["recipes"]["lr 2e-4"]["steps"] == 458
    out = tmp_path / "bench"
    out.mkdir()
    (out / "recipe_mt_act_lr.json").write_text(json.dumps(record))
    text = render_note(out)
    assert "## MT-ACT's learning rate (`recipe_mt_act_lr.json`)" in text
    assert "| lr 5e-4 | auto, batch 32, lr 0.0005, warm-up 100 | 458 | 14,614 | 0.240 | 18/40 [" in text


def test_note_renders_the_lever_table(tmp_path):
    from roboagent_study.evaluation.benchmark_note import render_note

    variant = {"samples": 24000, "frame_epochs": 2.7, "episodes": 80, "successes": 54, "success": 0.675,
               "ci_low": 0.566, "ci_high": 0.768, "policy": {"n_decoder_layers": 3}, "trainer": {"lr": 5e-4}}
    table = {"level": "L1", "base": "base", "speed_machine": {"cpu_kind": "AMD EPYC (AVX-512 BF16)"},
             "speed_threads": 2,
             "variants": [{"variant": "base", **variant},
                          {"variant": "dec1", **variant, "policy": {"n_decoder_layers": 1}, "vs_base": -0.0375,
                           "vs_base_low": -0.118, "vs_base_high": 0.044, "gflop_per_sample": 1.47,
                           "quiet_samples_per_s": 50.0, "cpu_minutes": 8.0}]}
    (tmp_path / "levers.json").write_text(json.dumps(table))
    text = render_note(tmp_path)
    assert "## Training levers side by side" in text and "AMD EPYC (AVX-512 BF16)" in text
    assert "| dec1 | n_decoder_layers=1 | 24,000 | 2.70 | 1.47 | 50.0 | 8.0 | 67.5% [56.6, 76.8] (54/80) | -3.8 [-11.8, +4.4] |" in text
