"""The study tables and figures (analysis.study, analysis.study_figs) on small hand-made rows."""

import math

import pandas as pd
import pytest
from PIL import Image

from roboagent_study.analysis import report, study, study_figs
from roboagent_study.analysis.config import ReportConfig
from roboagent_study.analysis.figures import save_figure
from roboagent_study.evaluation.metrics import wilson_interval
from roboagent_study.evaluation.results import write_rows_atomic
from roboagent_study.reference import paper_numbers
from roboagent_study.sim.tasks import ACTIVITIES, TASKS

REPORT = {
    "out": "results",
    "main": {"mt_act": "MT-ACT", "mt_act_noaug": "MT-ACT (no aug)", "vil": "VIL", "bet": "BeT-like"},
    "ablations": {"film": {"FiLM": "abl_base", "concat": "abl_film_off"},
                  "chunk_size": {10: "abl_chunk10", 20: "abl_base", 40: "abl_chunk40"}},
    "robustness": "mt_act_robustness",
    "activities": "mt_act_activities",
    "plasticity": {"finetuned": "plastic_new_task", "single_task": "plastic_single",
                   "activities_before": "mt_act_activities", "activities_after": "plastic_activities",
                   "new_task": "place_toast_oven"},
    "heat_soup": {"single_task": ["sta_flap_open_oven", "sta_slide_in_bowl"], "single_activity": "heat_soup_multi",
                  "universal": "mt_act"},
    "hyperparameter_runs": ["mt_act", "rt1"],
    "training_time": {5: "mt_act_5min", 25: "mt_act"},
    "data_size": {0.25: "abl_frac25", 1.0: "abl_aug0"},
}


def episodes(ev, level, task, successes, n=10, condition="none"):
    """``n`` task episodes of ``task`` by eval ``ev``, the first ``successes`` of them successful."""
    t = TASKS[task]
    return [{"method": ev, "run": ev, "kind": "task", "task": task, "skill": t.skill,
             "activity": ";".join(t.activities), "level": level, "condition": condition, "episode": i, "seed": i,
             "success": int(i < successes), "steps": 10, "tasks_completed": int(i < successes), "n_tasks": 1,
             "blocked_views": "", "perturbation": "push cup 3.0cm" if condition == "perturbed" else "",
             "wall_s": 1.0, "reset_s": 0.1, "render_s": 0.4, "sim_s": 0.2, "policy_s": 0.3, "eval": ev}
            for i in range(n)]


def activity_episodes(ev, activity, completed, level="L1"):
    """Whole-activity episodes, one per entry of ``completed`` (tasks done in order)."""
    n_tasks = len(ACTIVITIES[activity])
    return [{"method": ev, "run": ev, "kind": "activity", "task": "", "skill": "", "activity": activity,
             "level": level, "condition": "none", "episode": i, "seed": i, "success": int(c == n_tasks),
             "steps": 50, "tasks_completed": c, "n_tasks": n_tasks, "blocked_views": "", "perturbation": "",
             "wall_s": 5.0, "reset_s": 0.1, "render_s": 2.0, "sim_s": 1.0, "policy_s": 1.5, "eval": ev}
            for i, c in enumerate(completed)]


def frame(*parts):
    return pd.DataFrame([r for p in parts for r in p])


@pytest.fixture(scope="module")
def config():
    return ReportConfig.from_dict(REPORT)


@pytest.fixture(scope="module")
def rows():
    parts = [episodes("mt_act", "L1", "flap_open_oven", 8), episodes("mt_act", "L1", "slide_in_bowl", 6),
             episodes("mt_act", "L2", "flap_open_oven", 5), episodes("mt_act", "L3", "pick_banana_drawer", 3),
             episodes("mt_act", "L3", "place_banana_table", 1), episodes("mt_act", "L4", "l4_flap_open_oven", 2),
             episodes("vil", "L1", "flap_open_oven", 2), episodes("vil", "L2", "flap_open_oven", 0),
             episodes("abl_base", "L1", "flap_open_oven", 8), episodes("abl_film_off", "L1", "flap_open_oven", 7),
             episodes("abl_chunk40", "L1", "flap_open_oven", 4),
             *[episodes("mt_act_robustness", "L1", "flap_open_oven", s, condition=c)
               for c, s in (("none", 9), ("blocked_1", 8), ("blocked_2", 7), ("perturbed", 6))],
             episodes("plastic_new_task", "L1", "place_toast_oven", 7),
             episodes("plastic_new_task", "L2", "place_toast_oven", 5),
             episodes("plastic_single", "L1", "place_toast_oven", 8),
             episodes("plastic_single", "L1", "flap_open_oven", 1),   # not the new task: left out
             episodes("sta_flap_open_oven", "L1", "flap_open_oven", 9),
             episodes("sta_slide_in_bowl", "L1", "slide_in_bowl", 2),
             episodes("heat_soup_multi", "L1", "flap_open_oven", 10),
             episodes("heat_soup_multi", "L1", "slide_in_bowl", 4),
             activity_episodes("mt_act_activities", "heat_soup", [4, 4, 2, 0]),
             activity_episodes("mt_act_activities", "making_tea", [6, 3]),
             activity_episodes("plastic_activities", "heat_soup", [4, 1, 1, 0]),
             episodes("mt_act_5min", "L1", "flap_open_oven", 2), episodes("mt_act_5min", "L1", "slide_in_bowl", 1),
             episodes("abl_frac25", "L1", "flap_open_oven", 3)]
    return frame(*parts)


@pytest.fixture(scope="module")
def tables(rows, config):
    t = study.study_tables(rows, config, paper_numbers())
    t["run_times"] = study.stage_times(pd.DataFrame([{"run": "mt_act", "steps": 100, "epochs": 2, "wall_s": 3600.0,
                                                      "best_val_loss": 0.1}]),
                                       {"mt_act": {"elapsed_s": 600.0, "episodes": 30, "episodes_per_min": 3.0}})
    return t


def test_load_rows_adds_the_eval_column_and_skips_what_is_missing(tmp_path):
    write_rows_atomic(tmp_path / "a" / "episodes.csv", episodes("a", "L1", "flap_open_oven", 3, n=4))
    write_rows_atomic(tmp_path / "b" / "episodes.csv", episodes("b", "L2", "slide_in_bowl", 1, n=2))
    (tmp_path / "no_rows").mkdir()
    rows = study.load_rows(tmp_path)
    assert sorted(rows["eval"].unique()) == ["a", "b"] and len(rows) == 6
    assert rows["success"].sum() == 4 and rows["success"].dtype.kind == "i"
    assert list(study.load_rows(tmp_path, evals=["b", "missing"])["eval"].unique()) == ["b"]
    empty = study.load_rows(tmp_path / "nowhere")
    assert empty.empty and "eval" in empty.columns


def test_main_by_level_has_one_row_per_evaluated_method_and_level(tables):
    main = tables["main_by_level"]
    assert list(zip(main["eval"], main["level"])) == [("mt_act", "L1"), ("mt_act", "L2"), ("mt_act", "L3"),
                                                      ("mt_act", "L4"), ("vil", "L1"), ("vil", "L2")]
    l1 = main.iloc[0]
    assert (l1["label"], l1["tasks"], l1["n"], l1["successes"]) == ("MT-ACT", 2, 20, 14)
    assert (l1["ci_low"], l1["ci_high"]) == pytest.approx(wilson_interval(14, 20))
    assert list(tables["l1_comparison"]["eval"]) == ["mt_act", "vil"]
    assert list(tables["l4_by_task"]["task"]) == ["l4_flap_open_oven"]


def test_activity_rates_average_the_activity_tasks_and_heldout_tasks_count_by_skill(tables):
    act = tables["activity_by_level"]
    l1 = act[(act["eval"] == "mt_act") & (act["level"] == "L1")].set_index("activity")
    # flap_open_oven (8/10) belongs to Heat Soup and Serve Soup, slide_in_bowl (6/10) to Heat Soup only
    assert l1.loc["heat_soup", ["tasks", "n", "successes"]].tolist() == [2, 20, 14]
    assert l1.loc["serve_soup", ["tasks", "n", "successes"]].tolist() == [1, 10, 8]
    l3 = act[(act["eval"] == "mt_act") & (act["level"] == "L3")].set_index("activity")
    # pick_banana_drawer (Pick) counts in every activity; place_banana_table (Place) only where a Place is
    assert set(l3.index) == set(ACTIVITIES)
    assert l3.loc["heat_soup", "n"] == 10 and l3.loc["baking_prep", "n"] == 20
    assert l3.loc["baking_prep", "successes"] == 4


def test_ablation_robustness_plasticity_and_heat_soup_tables(tables):
    abl = tables["ablations"]
    assert list(zip(abl["ablation"], abl["variant"], abl["eval"])) == [
        ("film", "FiLM", "abl_base"), ("film", "concat", "abl_film_off"), ("chunk_size", "20", "abl_base"),
        ("chunk_size", "40", "abl_chunk40")]      # abl_chunk10 was not evaluated
    rob = tables["robustness"].set_index("condition")
    assert list(rob.index) == ["none", "blocked_1", "blocked_2", "perturbed", study.ANY_DISTURBANCE]
    assert rob.loc[study.ANY_DISTURBANCE, ["n", "successes"]].tolist() == [30, 21]
    new = tables["plasticity_new_task"]
    assert list(zip(new["policy"], new["level"], new["successes"])) == [("finetuned", "L1", 7), ("finetuned", "L2", 5),
                                                                        ("single_task", "L1", 8)]
    acts = tables["plasticity_activities"]
    assert list(zip(acts["when"], acts["activity"])) == [("before", "heat_soup"), ("before", "making_tea"),
                                                        ("after", "heat_soup")]
    before = acts.iloc[0]
    assert before["successes"] == 2 and before["progress"] == pytest.approx(10 / 16)
    heat = tables["heat_soup"]
    assert list(zip(heat["task"], heat["policy"])) == [
        ("flap_open_oven", "single_task"), ("flap_open_oven", "single_activity"), ("flap_open_oven", "universal"),
        ("slide_in_bowl", "single_task"), ("slide_in_bowl", "single_activity"), ("slide_in_bowl", "universal")]


def test_sweeps_against_training_time_and_data_size(tables):
    t = tables["training_time"]
    assert list(zip(t["value"], t["eval"], t["successes"], t["n"])) == [(5.0, "mt_act_5min", 3, 20),
                                                                        (25.0, "mt_act", 14, 20)]
    d = tables["data_size"]
    assert list(d["eval"]) == ["abl_frac25"]          # abl_aug0 was not evaluated
    assert d["sweep"].iloc[0] == study.SWEEPS["data_size"]


def test_universal_per_task_matches_the_paper_names_by_position(tables):
    u = tables["universal_per_task"]
    assert len(u) == sum(len(v) for v in ACTIVITIES.values())
    heat = u[u["activity"] == "heat_soup"]
    assert list(heat["paper_name"]) == ["Flap-Open Oven", "Pick Bowl", "Slide-In Bowl", "Flap-Close Oven"]
    assert list(heat["task"]) == list(ACTIVITIES["heat_soup"])
    first = heat.iloc[0]
    assert (first["paper_success"], first["successes"], first["n"]) == (0.8, 8, 10) and first["paper_in_ci"]
    tea = u[(u["activity"] == "making_tea") & (u["paper_name"] == "Pick Tea")].iloc[0]
    assert tea["task"] == "pick_teabag_jar" and tea["n"] == 0 and math.isnan(tea["success_rate"])


def test_whole_activities_give_success_and_progress(tables):
    w = tables["whole_activities"]
    assert set(w["eval"]) == {"mt_act_activities", "plastic_activities"}
    tea = w[(w["eval"] == "mt_act_activities") & (w["activity"] == "making_tea")].iloc[0]
    assert (tea["n"], tea["successes"], tea["progress"]) == (2, 1, pytest.approx(0.75))
    prog = tables["activity_progress"]
    heat = prog[(prog["eval"] == "mt_act_activities") & (prog["activity"] == "heat_soup")]
    assert list(heat["successes"]) == [3, 3, 2, 2]


def test_stage_times_end_with_the_total(tables):
    t = tables["run_times"]
    assert list(t["stage"]) == ["train", "evaluate", "total"] and t["seconds"].iloc[-1] == 4200.0
    t2 = study.stage_times(pd.DataFrame(columns=["run", "steps", "epochs", "wall_s", "best_val_loss"]), {},
                           {"dataset_run": {"seconds": 12.5, "frames": 10}}, {"wall_s_now": 7.5})
    assert list(t2["stage"]) == ["collect", "augment", "total"] and t2["seconds"].iloc[-1] == 20.0


def test_training_times_from_metrics_csv(tmp_path):
    pd.DataFrame({"epoch": [0, 0, 1], "step": [50, 100, 100], "train_loss": [2.0, 1.0, 1.0],
                  "val_loss": [None, None, 0.5], "wall_s": [10.0, 20.0, 25.0]}).to_csv(tmp_path / "x_metrics.csv")
    t = study.training_times(tmp_path)
    rec = t.to_dict("records")[0]
    assert {k: rec[k] for k in ("run", "steps", "epochs", "wall_s", "best_val_loss")} == {
        "run": "x", "steps": 100, "epochs": 2, "wall_s": 25.0, "best_val_loss": 0.5}
    assert math.isnan(rec["samples"]) and math.isnan(rec["epochs_seen"])     # metrics from before the columns
    pd.DataFrame({"epoch": [0, 0], "step": [50, 100], "train_loss": [2.0, 1.0], "val_loss": [None, 0.5],
                  "wall_s": [10.0, 20.0], "samples": [400, 800], "epochs_seen": [0.4, 0.8]}).to_csv(
        tmp_path / "x_metrics.csv")
    rec = study.training_times(tmp_path).to_dict("records")[0]
    assert rec["samples"] == 800 and rec["epochs_seen"] == 0.8 and rec["epochs"] == 1


BUDGET_PARAMS = {"budgets": {"main": {"samples": 800}, "abl": {"minutes": 2}},
                 "runs": {"a": {"policy": "mt_act", "budget": "main"}, "b": {"policy": "vil", "budget": "main"},
                          "c": {"policy": "mt_act", "budget": "abl"}, "d": {"policy": "mt_act", "budget": "abl"},
                          "e": {"policy": "mt_act"}}}


def _training(**per_run):
    return pd.DataFrame([{"run": r, "steps": s // 8, "epochs": 1, "samples": s, "epochs_seen": s / 1000, "wall_s": w,
                          "best_val_loss": 0.1} for r, (s, w) in per_run.items()])


def test_budget_table_lists_each_runs_budget_and_flags_an_unequal_one():
    t = study.budget_table(BUDGET_PARAMS, _training(a=(800, 60.0), b=(800, 20.0), c=(400, 120.0), d=(200, 121.0)))
    assert list(t["run"]) == ["a", "b", "c", "d"]                       # e names no budget
    assert t.set_index("run").loc["a", ["group", "measure", "budget", "samples", "steps"]].tolist() == [
        "main", "samples", "800", 800.0, 100.0]
    assert not t[t["group"] == "main"]["unequal"].any()                 # same samples, different minutes
    assert not t[t["group"] == "abl"]["unequal"].any()                  # minutes held equal (within 2%)
    # a run that stopped early (a time cap, a crash) breaks its group's equal budget
    t = study.budget_table(BUDGET_PARAMS, _training(a=(800, 60.0), b=(560, 20.0)))
    assert t[t["group"] == "main"]["unequal"].all()
    with pytest.raises(ValueError, match="budget 'nope' is not in params.yaml's budgets"):
        study.budget_table({**BUDGET_PARAMS, "runs": {"x": {"policy": "mt_act", "budget": "nope"}}}, _training())


def test_hyperparameter_table_gives_the_epochs_seen_not_the_cap():
    params = {"policies": {"mt_act": {}}, "trainer": {"epochs": 1000}, "runs": {"mt_act": {"policy": "mt_act"}}}
    t = study.hyperparameter_table(params, ["mt_act"], paper_numbers()["hyperparameters"],
                                   _training(mt_act=(800, 60.0)), complete=False).set_index("hyperparameter")
    assert t.loc["epochs", "ours"] == "0.80 seen (cap 1000)"


def test_hyperparameter_table_puts_the_paper_beside_ours():
    params = {"policies": {"mt_act": {"chunk_size": 20, "dim_feedforward": 1024, "n_heads": 8, "dim_model": 256}},
              "trainer": {"lr": 1.0e-4, "batch_size": 8}, "runs": {"mt_act": {"policy": "mt_act"}}}
    paper = paper_numbers()["hyperparameters"]
    t = study.hyperparameter_table(params, ["mt_act", "rt1"], paper, complete=False).set_index("hyperparameter")
    assert t.loc["feedforward_size", ["paper", "ours", "where"]].tolist() == ["3200", "1024", "policy.dim_feedforward"]
    assert t.loc["learning_rate", "ours"] == "0.0001" and t.loc["language_embedding_size", "ours"] == "default"
    assert t.loc["dim_model", "paper"] == "" and t.loc["dim_model", "ours"] == "256"
    assert t.loc["", "ours"] == "not configured"      # rt1 is configured nowhere
    full = study.hyperparameter_table(params, ["mt_act"], paper, complete=True).set_index("hyperparameter")
    assert full.loc["language_embedding_size", "ours"] == "384"     # the config dataclass's default


def test_config_rejects_what_it_does_not_know():
    with pytest.raises(ValueError, match="unknown key"):
        ReportConfig.from_dict({**REPORT, "mian": {}})
    with pytest.raises(ValueError, match="plasticity"):
        ReportConfig.from_dict({**REPORT, "plasticity": {"fine_tuned": "x"}})
    with pytest.raises(ValueError, match="new_task"):
        ReportConfig.from_dict({**REPORT, "plasticity": {"new_task": "toast_the_bread"}})
    with pytest.raises(ValueError, match="not numbers"):
        ReportConfig.from_dict({**REPORT, "data_size": {"a quarter": "abl_frac25"}})
    with pytest.raises(ValueError, match="ablations"):
        ReportConfig.from_dict({**REPORT, "ablations": {"film": "abl_base"}})
    cfg = ReportConfig.from_dict(REPORT)
    assert cfg.baselines() == ["vil", "bet"] and cfg.ablations["chunk_size"] == {"10": "abl_chunk10", "20": "abl_base",
                                                                                 "40": "abl_chunk40"}


def _assert_png(paths, formats=(".png", ".pdf")):
    assert [p.suffix for p in paths] == list(formats)
    with Image.open(paths[0]) as im:
        im.verify()
    with Image.open(paths[0]) as im:
        assert im.format == "PNG" and im.size[0] > 100


def _png(fig, path):
    """A quick low-resolution PNG (``save_figure`` itself is checked once, below)."""
    fig.savefig(path, format="png", dpi=40)
    return [path]


def test_every_figure_saves_a_png(tables, tmp_path):
    for name, (fn, table_name) in study_figs.FIGURES.items():
        fig = fn(tables[table_name])
        assert fig.axes, name
        _assert_png(_png(fig, tmp_path / f"{name}.png"), (".png",))
    _assert_png(save_figure(study_figs.fig_l1_comparison(tables["main_by_level"]), tmp_path / "pdf_too"))


def test_figures_of_missing_evaluations_say_so(config, tmp_path):
    empty = study.study_tables(study.empty_rows(), config, paper_numbers())
    empty["run_times"] = study.stage_times(pd.DataFrame(columns=["run", "steps", "epochs", "wall_s",
                                                                 "best_val_loss"]), {})
    for name, (fn, table_name) in study_figs.FIGURES.items():
        fig = fn(empty[table_name])
        texts = [t.get_text() for ax in fig.axes for t in ax.texts]
        assert any(t in ("not evaluated", "no timings") for t in texts), name
        _assert_png(_png(fig, tmp_path / f"{name}.png"), (".png",))


def test_figures_redraw_from_saved_csv(tables, tmp_path):
    """Figures read saved tables: a CSV round trip (variants come back as numbers) still draws."""
    for name in ("ablations", "universal_per_task"):
        fn, table_name = study_figs.FIGURES[name]
        path = tmp_path / f"{table_name}.csv"
        tables[table_name].to_csv(path, index=False)
        _assert_png(_png(fn(pd.read_csv(path)), tmp_path / f"{name}.png"), (".png",))
    fig = study_figs.fig_l1_comparison(tables["main_by_level"])
    assert [t.get_text() for t in fig.axes[0].get_xticklabels()] == ["MT-ACT", "VIL"]


def _write_search(root, name="rt1"):
    import json
    root.mkdir(parents=True, exist_ok=True)
    pd.DataFrame([{"policy.n_bins": 64, "trainer.lr": 1e-3, "val_loss": 2.0, "run": "00", "wall_s": 10.0},
                  {"policy.n_bins": 256, "trainer.lr": 1e-3, "val_loss": 3.0, "run": "01", "wall_s": 12.5}]
                 ).to_csv(root / f"{name}.csv", index=False)
    (root / f"{name}.json").write_text(json.dumps({
        "search": name, "policy": "rt1", "grid": {"policy.n_bins": [64, 256], "trainer.lr": [1e-3]}, "points": 2,
        "best": {"policy.n_bins": 64, "trainer.lr": 1e-3}, "best_val_loss": 2.0,
        "used": {"policy.n_bins": 256, "trainer.lr": 1e-3}, "used_val_loss": 3.0, "used_is_best": False,
        "trainer": {"max_steps": 50}}))


def test_search_table_reads_what_the_search_chose_and_times_it(tmp_path):
    _write_search(tmp_path / "search")
    table = study.search_table(tmp_path / "search")
    row = table.iloc[0]
    assert (row["best"], row["used"], bool(row["used_is_best"])) == ("n_bins=64, lr=0.001", "n_bins=256, lr=0.001", False)
    assert row["grid"] == "n_bins: 64/256; lr: 0.001" and row["steps_per_point"] == 50
    assert study.search_times(table) == [{"stage": "search", "name": "rt1", "seconds": 22.5, "note": "2 runs"}]
    assert study.search_table(tmp_path / "missing").empty


def test_stage_times_count_the_plasticity_data_and_extra_stages():
    extra = study.plasticity_times({"wall_s_now": 30.0, "units_written_now": 10},
                                   [{"seconds": 80.0, "frames": 100}, {"seconds": 20.0, "frames": 50}])
    assert [(r["stage"], r["seconds"]) for r in extra] == [("collect", 30.0), ("augment", 100.0)]
    assert extra[1]["note"] == "150 augmented frames"
    empty_training = pd.DataFrame(columns=["run", "steps", "epochs", "wall_s", "best_val_loss"])
    t = study.stage_times(empty_training, {}, extra=extra)
    assert list(t["stage"]) == ["collect", "augment", "total"] and t["seconds"].iloc[-1] == 130.0
    assert study.plasticity_times(None, None) == []


def test_the_spread_over_training_seeds_stands_beside_the_intervals():
    cfg = ReportConfig.from_dict({**REPORT, "seeds": {"mt_act": ["mt_act_seed1", "mt_act_seed2"]}})
    rows = frame(episodes("mt_act", "L1", "flap_open_oven", 8), episodes("mt_act_seed1", "L1", "flap_open_oven", 6),
                 episodes("mt_act_seed2", "L1", "flap_open_oven", 4), episodes("mt_act", "L2", "flap_open_oven", 5))
    t = study.seed_table(rows, cfg)
    assert t.to_dict("records") == [{"eval": "mt_act", "level": "L1", "seeds": 3, "rates": "80% / 60% / 40%",
                                     "spread": "40-80% over 3 seeds (sd 20.0 points)"}]   # L2 has one seed only
    grid = report._main_grid(study.main_by_level(rows, cfg), cfg, t).set_index("eval")
    assert grid.loc["mt_act", "L1"].endswith("; seeds 40-80% over 3 seeds (sd 20.0 points)")
    assert "seeds" not in grid.loc["mt_act", "L2"]
    with pytest.raises(ValueError, match="report.seeds.mt_act must list the evals of the other seeds"):
        ReportConfig.from_dict({**REPORT, "seeds": {"mt_act": "mt_act_seed1"}})


def test_the_final_weights_of_the_training_time_sweep_take_the_runs_samples_and_minutes():
    cfg = ReportConfig.from_dict({**REPORT, "training_time": {10000: "mt_act_10k", "final": "mt_act"}})
    rows = frame([dict(r, run="mt_act") for r in episodes("mt_act_10k", "L1", "flap_open_oven", 2)],
                 [dict(r, run="mt_act") for r in episodes("mt_act", "L1", "flap_open_oven", 8)])
    training = pd.DataFrame([{"run": "mt_act", "steps": 5000, "epochs": 2, "samples": 40000, "epochs_seen": 1.4,
                              "wall_s": 870.0, "best_val_loss": 0.2}])
    t = study.sweep_table(rows, cfg, "training_time", training=training)
    assert list(zip(t["value"], t["eval"])) == [(10000.0, "mt_act_10k"), (40000.0, "mt_act")]
    assert list(t["minutes"]) == pytest.approx([870 / 4 / 60, 870 / 60])
    with pytest.raises(ValueError, match=r"report.data_size maps numbers to evals; \['final'\] are not numbers"):
        ReportConfig.from_dict({**REPORT, "data_size": {"final": "abl_aug0"}})


def test_a_comparison_of_runs_with_different_budgets_is_flagged():
    params = {**BUDGET_PARAMS, "evals": {"ea": {"run": "a"}, "ee": {"run": "e"}, "ec": {"run": "c"}},
              "report": {"main": {"ea": "A", "ee": "E"}, "ablations": {"x": {"1": "ea", "2": "ec"}}}}
    t = study.budget_table(params, _training(a=(800, 60.0), b=(800, 20.0), c=(400, 120.0), e=(9000, 60.0)))
    rows = t.set_index("run")
    assert rows.loc["e", "group"] == "(none)" and rows.loc["e", "compared_in"] == "main"   # listed although budgetless
    assert rows.loc[["a", "c", "e"], "unequal"].all()             # main: a budget vs none; ablation x: main vs abl
    assert not rows.loc["b", "unequal"] and rows.loc["a", "compared_in"] == "main; ablation x"


def test_budget_samples_of_old_metrics_come_from_the_steps():
    params = {**BUDGET_PARAMS, "policies": {"mt_act": {}, "vil": {}}, "trainer": {"batch_size": 8}}
    old = _training(a=(800, 60.0), b=(400, 20.0)).assign(samples=float("nan"), epochs_seen=float("nan"))
    t = study.budget_table(params, old).set_index("run")
    assert t.loc["a", "samples"] == 800 and t.loc["b", "samples"] == 400 and t.loc["a", "unequal"]


def test_what_each_doubling_of_training_bought_is_paired_on_common_episodes():
    cfg = ReportConfig.from_dict({**REPORT, "training_time": {7200: "mt_act_2min", 14400: "mt_act_4min",
                                                                     "final": "mt_act"}, "target_success": 0.6})
    rows = frame([dict(r, run="mt_act") for r in episodes("mt_act_2min", "L1", "flap_open_oven", 1, n=5)],
                 [dict(r, run="mt_act") for r in episodes("mt_act_4min", "L1", "flap_open_oven", 2, n=5)],
                 [dict(r, run="mt_act") for r in episodes("mt_act", "L1", "flap_open_oven", 8)])
    training = pd.DataFrame([{"run": "mt_act", "steps": 900, "epochs": 1, "samples": 28800, "epochs_seen": 0.5,
                              "wall_s": 480.0, "best_val_loss": 0.3}])
    t = study.training_doublings(rows, cfg, training)
    # samples 7,200 / 14,400 / the run's 28,800, at its 1/60 s a sample: 2 / 4 / 8 minutes
    assert list(zip(t["from_samples"], t["to_samples"], t["ratio"])) == [(7200, 14400, 2.0), (14400, 28800, 2.0)]
    assert list(zip(t["from_min"], t["to_min"])) == [(2.0, 4.0), (4.0, 8.0)]
    last = t.iloc[-1]
    # paired on the 5 episodes the 4-minute weights were evaluated on: 2/5 -> 5/5
    assert (last["episodes"], last["from_rate"], last["to_rate"]) == (5, 0.4, 1.0)
    assert last["gain"] == pytest.approx(0.6) and last["ci_low"] < 0.6 < last["ci_high"]
    main = study.main_by_level(rows, cfg)
    text = "\n".join(report.target_lines(main, t, cfg))
    # 8/10 at L1: the Wilson interval [49.0, 94.3] contains 60%
    assert "against the target of 60%" in text and "**inconclusive**" in text
    assert "14,400 -> 28,800 samples (4.0 -> 8.0 minutes, x2.0 the compute), changed L1 success by +60.0 points" in text
    met = ReportConfig.from_dict({**REPORT, "target_success": 0.4})
    assert "**met**" in "\n".join(report.target_lines(main, t, met))
    assert report.target_lines(main, t, ReportConfig.from_dict(REPORT)) == []
    with pytest.raises(ValueError, match=r"report.target_success must be a success rate in \(0, 1\]"):
        ReportConfig.from_dict({**REPORT, "target_success": 60})


def test_the_universal_table_reads_the_final_weights_while_comparisons_read_the_budget_snapshot():
    cfg = ReportConfig.from_dict({**REPORT, "roles": {"mt_act": "mt_act_budget"}})
    assert cfg.roles["mt_act"] == "mt_act_budget" and cfg.roles["universal"] == "mt_act"
    task = ACTIVITIES["heat_soup"][0]
    rows = frame(episodes("mt_act_budget", "L1", task, 2), episodes("mt_act", "L1", task, 9))
    table = study.universal_per_task(rows, cfg, paper_numbers()["universal_per_task"])
    row = table[table["task"] == task].iloc[0]
    assert (row["successes"], row["n"]) == (9, 10)
    with pytest.raises(ValueError, match=r"report.roles has unknown roles \['mt_act_final'\]"):
        ReportConfig.from_dict({**REPORT, "roles": {"mt_act_final": "mt_act"}})
