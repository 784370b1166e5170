"""The study's params.yaml sets its comparisons up fairly: one training budget per comparison
group, the same episodes for the methods compared, L2 wide enough to speak for the tasks."""

from pathlib import Path

import pytest

from roboagent_study.params import expand_task_sets, load_params
from roboagent_study.sim.task_sets import builtin_task_sets
from roboagent_study.sim.tasks import ACTIVITIES, TASKS
from roboagent_study.training.train import config_from_params

PARAMS_FILE = Path(__file__).resolve().parents[2] / "params.yaml"


@pytest.fixture(scope="module", params=["default", "smoke", "paper"])
def params(request):
    return load_params(PARAMS_FILE, request.param)


def _run(params, ev):
    return params["evals"][ev]["run"]


def _groups(params):
    rep = params["report"]
    groups = {"main": list(rep["main"])}
    groups.update({f"ablation {k}": list(v.values()) for k, v in rep["ablations"].items()})
    groups["heat soup"] = [*rep["heat_soup"]["single_task"], rep["heat_soup"]["single_activity"]]
    groups["plasticity"] = [rep["plasticity"]["finetuned"], rep["plasticity"]["single_task"]]
    return groups


def test_every_comparison_group_trains_under_one_budget(params):
    runs = {**params["runs"], **params["plasticity_runs"], **params["finetune_runs"]}
    for group, evals in _groups(params).items():
        names = {_run(params, ev) for ev in evals}
        budgets = {runs[r].get("budget") for r in names}
        assert len(budgets) == 1 and None not in budgets, (group, {r: runs[r].get("budget") for r in names})
        # and what the trainer gets agrees: the same stopping rule for every run of the group (a run that
        # trains on past its budget, train_to, is compared at its budget.pt: the budget snapshot's rule)
        def stop(t):  # (measure, value) of where the compared weights were taken
            snap = t.get("budget_snapshot")
            if snap and "samples" in snap:  # kept once the samples seen pass it: at the step that does
                return ("samples", -(-int(snap["samples"]) // t["batch_size"]) * t["batch_size"])
            if snap:
                ((measure, value),) = snap.items()
                return (measure, float(value))
            if t["max_steps"]:
                return ("samples", t["max_steps"] * t["batch_size"])
            if t.get("max_trajectory_epochs"):
                return ("trajectory_epochs", float(t["max_trajectory_epochs"]))
            return ("minutes", t["time_budget_min"]) if t["time_budget_min"] else ("epochs", t["epochs"])
        stops = {stop(config_from_params(params, r)["trainer"]) for r in names}
        assert len(stops) == 1, (group, stops)
        for ev in evals:  # a run trained past its budget enters the group at its budget.pt
            if config_from_params(params, _run(params, ev))["trainer"].get("budget_snapshot"):
                assert params["evals"][ev].get("checkpoint") == "budget.pt", (group, ev)


def _episodes(params, ev) -> int:
    return params["evals"][ev].get("episodes", params["evaluation"]["episodes"])


def test_the_main_methods_are_evaluated_on_the_same_tasks(params):
    """Same levels and tasks; a method on fewer episodes (the default's baselines, its time budget)
    plays the first of the universal policy's, so every comparison pairs on common episodes."""
    main = params["report"]["main"]
    specs = [params["evals"][ev] for ev in main]
    keys = {repr({k: v for k, v in s.items() if k not in ("run", "episodes", "checkpoint")}) for s in specs}
    assert len(keys) == 1, keys
    counts = {ev: _episodes(params, ev) for ev in main}
    universal = counts[(params["report"].get("roles") or {}).get("mt_act", "mt_act")]
    assert all(n <= universal for n in counts.values()), counts
    if params["scale"] != "default":  # the paper's and the smoke's: every method on every episode
        assert len(set(counts.values())) == 1, counts


def test_fewer_episodes_are_the_first_of_more():
    from roboagent_study.evaluation.config import EvalConfig
    from roboagent_study.evaluation.plan import plan_episodes

    def seeds(n):
        cfg = EvalConfig(levels=("L1", "L3"), episodes=n, tasks=("pick_butter_drawer", "pick_banana_drawer"))
        return {(s.unit, s.level, s.episode): s.seed for s in plan_episodes(cfg)}

    five, ten = seeds(5), seeds(10)
    assert len(five) == 10 and len(ten) == 20
    assert all(ten[k] == v for k, v in five.items())


def test_main_l2_covers_half_the_training_tasks_and_every_skill():
    params = load_params(PARAMS_FILE, "default")
    l2 = expand_task_sets(params["evals"]["mt_act_budget"]["tasks_by_level"]["L2"], params["task_sets"],
                          builtin_task_sets())
    train = [t for t, spec in TASKS.items() if spec.split == "train"]
    assert set(l2) <= set(train) and len(set(l2)) >= len(train) / 2
    assert {TASKS[t].skill for t in l2} == {TASKS[t].skill for t in train}


def test_plasticity_reads_the_original_tasks_before_and_after_on_the_same_episodes():
    params = load_params(PARAMS_FILE, "default")
    p = params["report"]["plasticity"]
    before, after = params["evals"][p["original_before"]], params["evals"][p["original_after"]]
    assert after["run"] == params["evals"][p["finetuned"]]["run"] and before["run"] == "mt_act"
    assert "L1" in after["levels"] and after.get("tasks") is None
    # the first of the universal policy's episodes of every task, or all of them
    assert _episodes(params, p["original_after"]) <= _episodes(params, p["original_before"])


def test_the_report_flags_no_comparison_of_the_study_as_unequal_by_design(params):
    import pandas as pd

    from roboagent_study.analysis import study

    t = study.budget_table(params, pd.DataFrame(columns=["run"]))
    assert not t["unequal"].any() and "(none)" not in set(t["group"])
    assert set(study.compared_runs(params)["main"]) == {"mt_act", "mt_act_noaug", "vil", "cacti", "rt1", "bet"}


def test_the_heat_soup_runs_train_on_the_activity_the_evals_name(params):
    """heat_soup_multi lists its tasks (training knows params.yaml's task_sets only, not the
    registry's $heat_soup): they are the activity's, and the single-task runs cover each once."""
    rep = params["report"]["heat_soup"]
    multi = config_from_params(params, params["evals"][rep["single_activity"]]["run"])["data"]["tasks"]
    singles = [t for ev in rep["single_task"]
               for t in config_from_params(params, params["evals"][ev]["run"])["data"]["tasks"]]
    assert multi == list(ACTIVITIES["heat_soup"]) == singles
    assert params["evals"]["heat_soup_multi"]["tasks"] == ["$heat_soup"]
