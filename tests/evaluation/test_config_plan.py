"""Levels as the registry declares them, seeds disjoint from training, bad input refused early."""

import pytest

from roboagent_study.cli import main
from roboagent_study.evaluation.config import EvalConfig, level_tasks
from roboagent_study.evaluation.plan import EVAL_SEED_OFFSET, TRAIN_SEED_LIMIT, episode_seed, group_jobs, plan_episodes
from roboagent_study.evaluation.policy_loader import policy_spec
from roboagent_study.sim.tasks import TASKS, tasks_in_split


def test_levels_follow_the_registry():
    assert level_tasks("L1") == level_tasks("L2") == tasks_in_split("train")
    assert level_tasks("L3") == tasks_in_split("L3") and all(TASKS[t].split == "L3" for t in level_tasks("L3"))
    assert level_tasks("L4") == [t for t in TASKS if t.startswith("l4_")] and len(level_tasks("L4")) == 3
    # A named task is evaluated only where the registry allows it.
    cfg = EvalConfig(levels=("L1", "L3"), tasks=("slide_open_drawer", "pick_banana_drawer"))
    assert cfg.tasks_at("L1") == ["slide_open_drawer"] and cfg.tasks_at("L3") == ["pick_banana_drawer"]


def test_seeds_fixed_distinct_and_disjoint_from_training():
    assert episode_seed("slide_open_drawer", "L1", 0) == 17665132  # golden: seeds must never drift
    seeds = [episode_seed(t, lv, e) for t in list(TASKS)[:10] for lv in ("L1", "L2") for e in range(10)]
    assert len(set(seeds)) == len(seeds)
    assert all(EVAL_SEED_OFFSET <= s < 2 * EVAL_SEED_OFFSET and s >= TRAIN_SEED_LIMIT for s in seeds)
    assert episode_seed("heat_soup", "L1", 0, kind="activity") != episode_seed("heat_soup", "L1", 0)
    # Every condition meets the same scene.
    plan = plan_episodes(EvalConfig(tasks=("plunge_toaster",), episodes=2, conditions=("none", "blocked_1")))
    assert [s.seed for s in plan if s.condition == "none"] == [s.seed for s in plan if s.condition == "blocked_1"]


def test_jobs_do_not_depend_on_workers():
    plan = plan_episodes(EvalConfig(tasks=("plunge_toaster", "slide_open_drawer"), episodes=5, videos_per_level=1))
    jobs = group_jobs(plan, 3)
    assert sorted(s.key for j in jobs for s in j) == sorted(s.key for s in plan)
    assert [len(j) for j in jobs if j[0].video] == [1]
    assert all(len({(s.unit, s.condition) for s in j}) == 1 and len(j) <= 3 for j in jobs)


@pytest.mark.parametrize("kwargs, message", [
    (dict(levels=("L5",)), "unknown level"),
    (dict(tasks=("no_such_task",)), "unknown task"),
    (dict(episodes=0), "positive int"),
    (dict(conditions=("foggy",)), "unknown condition"),
    (dict(levels=("L4",), tasks=("slide_open_drawer",)), "cannot be evaluated"),
    (dict(levels=("L3",), activities=("heat_soup",)), "activities run at levels"),
    (dict(activities=("cooking",)), "unknown activit"),
    (dict(envs_per_worker=0), "envs_per_worker"),
])
def test_bad_config(kwargs, message):
    with pytest.raises(ValueError, match=message):
        EvalConfig(**kwargs)


def test_bad_method_and_checkpoint(tmp_path):
    with pytest.raises(ValueError, match="unknown method 'nope'"):
        policy_spec("nope", None)
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        policy_spec("mt_act", tmp_path / "missing.pt")
    with pytest.raises(FileNotFoundError, match="holds no checkpoint"):
        policy_spec(None, tmp_path)
    with pytest.raises(ValueError, match="needs --checkpoint"):
        policy_spec("mt_act", None)


@pytest.mark.parametrize("args", [
    ["--method", "expert", "--episodes", "0"],
    ["--method", "nope"],
    ["--checkpoint", "missing_run_folder"],
    ["--method", "expert", "--level", "L9"],
    ["--method", "expert", "--tasks", "no_such_task"],
])
def test_cli_refuses_bad_input_before_any_rollout(tmp_path, capsys, args):
    out = tmp_path / "out"
    assert main(["evaluate", *args, "--out", str(out), "--params", str(tmp_path / "none.yaml")]) == 2
    assert "error:" in capsys.readouterr().err
    assert not out.exists()


def test_from_params_reads_the_evaluation_section(tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text("evaluation:\n  episodes: {L1: 3, L2: 4}\n  levels: [L1, L2]\n")
    cfg = EvalConfig.from_params(p, workers=2, levels=None)
    assert (cfg.episodes_at("L1"), cfg.episodes_at("L2"), cfg.workers) == (3, 4, 2)
    p.write_text("evaluation:\n  episode: 3\n")
    with pytest.raises(ValueError, match="unknown evaluation option"):
        EvalConfig.from_params(p)


def test_task_sets_expand_in_place():
    from roboagent_study.evaluation.config import expand_tasks
    from roboagent_study.sim.tasks import ACTIVITIES

    cfg = EvalConfig(levels=("L2", "L3"), tasks=("$heat_soup", "flap_open_oven", "$L3"))
    assert cfg.tasks == (*ACTIVITIES["heat_soup"], *tasks_in_split("L3"))   # no repeats, order kept
    every = expand_tasks(["$activities"])
    assert len(every) == len(set(every)) and set(every) == {t for a in ACTIVITIES.values() for t in a}
    assert expand_tasks(["$mine", "$L4"], task_sets={"mine": ["cap_jar"]}) == ("cap_jar", *tasks_in_split("L4"))
    with pytest.raises(ValueError, match=r"unknown task set '\$soup' in tasks; known sets: \['\$L3', '\$L4', "
                                         r"'\$activities', '\$baking_prep'"):
        EvalConfig(tasks=("$soup",))
    with pytest.raises(ValueError, match=r"tasks_by_level\[L2\]: '@L3': task sets are written \$name \(write \$L3\)"):
        EvalConfig(levels=("L2",), tasks_by_level={"L2": ["@L3"]})
    with pytest.raises(ValueError, match=r"task_sets \['heat_soup'\] in params.yaml reuse the name of a built-in set"):
        expand_tasks(["cap_jar"], task_sets={"heat_soup": ["cap_jar"]})


def test_evaluate_from_params_uses_the_eval_spec(tmp_path, capsys):
    import argparse

    from roboagent_study.evaluation.commands import add_evaluate_arguments, build_run

    p = tmp_path / "params.yaml"
    p.write_text("evaluation:\n  episodes: 3\n  levels: [L1]\n"
                 "evals:\n  expert_l2: {method: expert, levels: [L2], tasks: [$stow_bowl]}\n"
                 "  broken: {levels: [L1]}\n")
    parser = argparse.ArgumentParser()
    add_evaluate_arguments(parser)
    cfg, source, out = build_run(parser.parse_args(["--from-params", "expert_l2", "--params", str(p)]))
    assert cfg.levels == ("L2",) and cfg.episodes_at("L2") == 3 and len(cfg.tasks) == 4
    assert source.method == "expert" and out.as_posix() == "results/evaluation/expert_l2"
    cfg, _, _ = build_run(parser.parse_args(["--from-params", "expert_l2", "--params", str(p), "--episodes", "1"]))
    assert cfg.episodes_at("L2") == 1                                  # the command line wins
    with pytest.raises(ValueError, match=r"unknown evaluation 'nope'; evals in .*\['broken', 'expert_l2'\]"):
        build_run(parser.parse_args(["--from-params", "nope", "--params", str(p)]))
    with pytest.raises(ValueError, match="needs a `run`"):
        build_run(parser.parse_args(["--from-params", "broken", "--params", str(p)]))
