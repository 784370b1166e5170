"""``expert-check --level train`` measures what collect does (issue 29): the same (task, scene,
seed) attempts, judged as collect keeps a demonstration, so the two cannot disagree again."""

import json

import numpy as np
import pytest

from roboagent_study import cli
from roboagent_study.data.collect import CollectConfig, attempt_seeds, collect, demo_seed, plan_units, record_demo
from roboagent_study.experts.check import Session, collect_attempt, collect_check, sample_sessions
from roboagent_study.experts.commands import collect_config, collect_sessions
from roboagent_study.sim.scenes import TRAIN_SCENES
from roboagent_study.sim.tasks import get_task
from roboagent_study.sim.world import KitchenWorld


def test_the_sessions_are_collects_units_with_the_seeds_collect_tries(tmp_path):
    cfg = CollectConfig(out=str(tmp_path), tasks=["place_lid_table", "plunge_toaster"], demos_per_task=4,
                        scenes=[1, 2, 3], seed=7, max_attempts=2)
    sessions = collect_sessions(cfg)
    units = plan_units(cfg)
    assert [(s.task, s.scene, s.n_demos) for s in sessions] == [(u.task, u.scene, u.n_demos) for u in units]
    for s, u in zip(sessions, units):
        assert s.seeds == tuple(attempt_seeds(u, 7, 2))
        assert s.seeds[:2] == (demo_seed(u.task, u.scene, 0, 7), demo_seed(u.task, u.scene, 1, 7))
        assert len(s.seeds) == u.n_demos * 2


def test_the_check_reads_the_collect_config_that_collect_runs_with(tmp_path, monkeypatch):
    """The same params.yaml section, scale and seed: capture what ``roboagent-study collect`` builds."""
    params = tmp_path / "params.yaml"
    params.write_text("seed: 5\nscale: smoke\ncollect:\n  out: data/x\n  tasks: [$heat_soup]\n  demos_per_task: 6\n"
                      "  scenes: [2, 4]\nprofiles:\n  smoke:\n    collect: {demos_per_task: 3}\n")
    seen = {}

    def fake_collect(cfg, progress=True, timings=None):   # data.collect.collect's signature
        seen["cfg"] = cfg
        return {"per_task": {}}
    monkeypatch.setattr("roboagent_study.data.collect.collect", fake_collect)
    assert cli.main(["collect", "--params", str(params)]) == 0
    assert collect_config(params) == seen["cfg"]
    assert seen["cfg"].seed == 5 and seen["cfg"].demos_per_task == 3 and seen["cfg"].scenes == [2, 4]


@pytest.fixture(scope="module")
def world():
    return KitchenWorld()


def test_an_attempt_is_collects_attempt_without_the_camera(world):
    """record_demo (with images) keeps a demonstration exactly where collect_attempt succeeds."""
    task = get_task("place_teabag_mug")
    for scene, k in ((1, 0), (1, 2), (9, 1)):
        seed = demo_seed(task.name, scene, k, 0)
        kept = record_demo(world, task, TRAIN_SCENES[scene - 1].name, seed, (16, 16), False) is not None
        row = collect_attempt(task.name, scene, seed, world)
        assert row["success"] == kept, (scene, seed)
        assert row["steps"] > 0


def test_a_full_replay_counts_what_collect_counted(tmp_path):
    cfg = CollectConfig(out=str(tmp_path), tasks=["slide_close_drawer_l2r_plate", "plunge_toaster"],
                        demos_per_task=2, scenes=[1, 4], image_size=(16, 16), depth=False, workers=1)
    summary = collect(cfg, progress=False)
    table = collect_check(collect_sessions(cfg), workers=1, progress=False)
    for row in table:
        d = summary["per_task"][row["task"]]
        assert (row["successes"], row["failed"], row["attempts"]) == (d["kept"], d["failed"], d["kept"] + d["failed"])
        assert row["level"] == "train" and row["failure_rate"] == d["failed"] / row["attempts"]


def test_a_sample_takes_only_attempts_collect_always_makes_spread_over_scenes():
    sessions = [Session("a", sc, 3, tuple(100 * sc + k for k in range(9))) for sc in (1, 2, 3)]
    sessions.append(Session("b", 1, 2, (7, 8, 9, 10)))
    picked = sample_sessions(sessions, 4)
    a = [s for s in picked if s.task == "a"]
    assert sorted(x for s in a for x in s.seeds) == [100, 101, 200, 300]   # every scene's first, then the second
    assert all(s.n_demos == len(s.seeds) for s in picked)
    assert [s.seeds for s in picked if s.task == "b"] == [(7, 8)]          # never a replacement seed
    with pytest.raises(ValueError, match="sample must be >= 1"):
        sample_sessions(sessions, 0)


def test_the_cli_defaults_to_collects_attempts(tmp_path, capsys):
    params = tmp_path / "params.yaml"
    params.write_text("seed: 0\ncollect:\n  tasks: [plunge_toaster]\n  demos_per_task: 2\n  scenes: [1, 2]\n")
    assert cli.main(["expert-check", "--params", str(params), "--workers", "1", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert rows == [{"task": "plunge_toaster", "level": "train", "attempts": rows[0]["attempts"],
                     "successes": rows[0]["successes"], "failed": rows[0]["failed"],
                     "failure_rate": rows[0]["failure_rate"]}]
    assert rows[0]["attempts"] >= 2 and rows[0]["successes"] == 2
    assert cli.main(["expert-check", "--params", str(params), "--episodes", "3"]) == 2
    assert "use --sample N" in capsys.readouterr().err
    assert cli.main(["expert-check", "--level", "L1", "--sample", "3"]) == 2


#: Every skill that sets an object down, on its training tasks: the expert succeeds on collect's
#: own attempts (the success rules it is judged by are the ones it sets objects down within).
PLACING_TRAIN_TASKS = ["place_butter_table", "place_bowl_drawer", "place_lid_table", "place_teabag_mug",
                       "place_cup_drawer", "slide_in_bowl", "slide_out_bowl", "cap_jar"]


def test_the_experts_set_down_within_their_rules_on_collects_attempts():
    cfg = CollectConfig(tasks=PLACING_TRAIN_TASKS)
    table = collect_check(collect_sessions(cfg), sample=3, workers=1, progress=False)
    assert {r["task"]: r["successes"] for r in table} == {t: 3 for t in PLACING_TRAIN_TASKS}
    assert np.all([r["attempts"] == 3 for r in table])


#: collect's slide_in_bowl attempts (scene, seed) the expert failed when it carried the bowl by its
#: lug at 0.18 m/s: the bowl slid off the fingers (twice carried, once sliding in) after the wrist
#: wound onto its limit or the pads crept to the lug's end.
SLIDE_IN_BOWL_LOST = [(4, 892337), (5, 575809), (10, 988611)]


def test_the_slide_in_expert_keeps_the_bowl_on_the_attempts_it_lost(world):
    rows = [collect_attempt("slide_in_bowl", scene, seed, world) for scene, seed in SLIDE_IN_BOWL_LOST]
    assert [r["success"] for r in rows] == [True] * len(rows), rows
