"""The task audit: no task is solved by standing still or by chance, and the table says so.

The slow tests audit every task. ``plunge_toaster`` succeeds without motion until the toaster's
start is randomised in ``sim/`` (issue 17, point 1, another branch): until then they fail on it.
"""

import json

import numpy as np
import pandas as pd
import pytest

from roboagent_study.cli import main
from roboagent_study.constants import ACTION_DIM, ARM_DOF, QP_ARM, QP_EE
from roboagent_study.evaluation.audit import AuditConfig, audit_table, failing, run_audit
from roboagent_study.evaluation.metrics import to_frame
from roboagent_study.evaluation.results import EPISODE_COLUMNS
from roboagent_study.evaluation.stand_ins import STAND_INS, RandomPolicy
from roboagent_study.analysis.protocol import audit_markdown

HW = (8, 12)  # the stand-ins do not look at the images


def _obs(seed: int, n: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    return {QP_ARM: rng.normal(0, 0.5, (n, ARM_DOF)).astype(np.float32), QP_EE: np.ones((n, 1), np.float32)}


def test_random_policy_wanders_reproducibly_within_reach():
    assert "random" in STAND_INS
    a, b = RandomPolicy(), RandomPolicy()
    obs = _obs(0)
    acts_a = np.stack([a.act_batch(obs) for _ in range(30)])
    acts_b = np.stack([b.act_batch(obs) for _ in range(30)])
    assert acts_a.shape == (30, 1, ACTION_DIM) and np.array_equal(acts_a, acts_b)  # same episode, same actions
    assert np.abs(acts_a[..., :ARM_DOF] - obs[QP_ARM]).max() <= 0.5 + 1e-6     # within reach of the arm
    assert np.abs(np.diff(acts_a[:, 0, :ARM_DOF], axis=0)).max() > 0.05        # it moves
    assert set(np.unique(acts_a[:, 0, ARM_DOF])) == {0.0, 1.0}                 # and works the gripper
    other = RandomPolicy()
    assert not np.array_equal(other.act_batch(_obs(1)), acts_a[0])              # another episode, other noise
    # In lockstep each env has its own stream, equal to its serial one.
    both = np.concatenate([_obs(0)[QP_ARM], _obs(1)[QP_ARM]])
    lock = RandomPolicy()
    step = lock.act_batch({QP_ARM: both, QP_EE: np.ones((2, 1), np.float32)})
    assert np.array_equal(step[0], acts_a[0, 0])
    with pytest.raises(ValueError, match="step_rad"):
        RandomPolicy(step_rad=0.0)


def _row(method, task, level, success, episode):
    r = dict.fromkeys(EPISODE_COLUMNS, "")
    r.update(method=method, run="audit", kind="task", task=task, skill="Pick", activity="", level=level,
             condition="none", episode=episode, seed=episode, success=success, steps=3, tasks_completed=success,
             n_tasks=1, wall_s=0.1, reset_s=0.0, render_s=0.0, sim_s=0.0, policy_s=0.0)
    return r


def test_audit_table_flags_tasks_solved_without_the_policy():
    rows = [_row("hold", "pick_cup_table", "L1", 0, i) for i in range(2)]
    rows += [_row("hold", "plunge_toaster", "L1", int(i == 0), i) for i in range(2)]  # one still success
    rows += [_row("random", "pick_cup_table", "L1", int(i == 0), i) for i in range(21)]  # 1/21 = 4.8%: fine
    rows += [_row("random", "plunge_toaster", "L1", int(i == 0), i) for i in range(20)]  # 1/20 = 5%: too many
    rows += [_row("expert", t, "L1", 1, 0) for t in ("pick_cup_table", "plunge_toaster")]
    t = audit_table(to_frame(rows)).set_index("task")
    assert t.loc["pick_cup_table", "hold_ok"] and t.loc["pick_cup_table", "random_ok"]
    assert not t.loc["plunge_toaster", "hold_ok"] and not t.loc["plunge_toaster", "random_ok"]
    assert t.loc["plunge_toaster", "random_n"] == 20 and t.loc["pick_cup_table", "expert_rate"] == 1.0
    assert failing(t.reset_index())["task"].tolist() == ["plunge_toaster"]
    md = audit_markdown(t.reset_index())
    line = next(ln for ln in md.splitlines() if ln.startswith("| plunge_toaster"))
    assert [c.strip() for c in line.strip("|").split("|")] == ["plunge_toaster", "L1", "1/2", "1/20", "1/1"]
    assert "Solved without the policy: plunge_toaster at L1." in md


def test_audit_config_checks_its_input():
    with pytest.raises(ValueError, match="unknown audit method"):
        AuditConfig(methods=("mt_act",))
    with pytest.raises(ValueError, match="episodes of 'random'"):
        AuditConfig(episodes={"random": 0})
    with pytest.raises(ValueError, match="unknown task"):
        AuditConfig(tasks=("fly_away",))
    with pytest.raises(ValueError, match=r"unknown skill\(s\) \['Juggle'\]"):
        AuditConfig(skill_episodes={"random": {"Juggle": 20}})
    with pytest.raises(ValueError, match=r"skill_episodes\['random'\]\['Place'\] must be a positive int"):
        AuditConfig(skill_episodes={"random": {"Place": 0}})


def test_audit_command_writes_rows_and_table(tmp_path, capsys):
    out, table = tmp_path / "audit", tmp_path / "tables" / "audit.csv"
    argv = ["audit", "--levels", "L1", "--tasks", "slide_open_drawer", "--episodes", "1",
            "--out", str(out), "--table", str(table), "--quiet", "--check"]
    assert main(argv) == 0
    t = pd.read_csv(table)
    assert len(t) == 1 and t.loc[0, "level"] == "L1"
    assert (t.loc[0, "hold_successes"], t.loc[0, "random_n"], t.loc[0, "expert_successes"]) == (0, 1, 1)
    for m in ("hold", "random", "expert"):
        assert (out / m / "episodes.csv").is_file()
    assert any(ln.startswith("| slide_open_drawer") for ln in audit_markdown(t).splitlines())
    assert main(argv) == 0  # resumes: nothing is rolled out again
    assert "0 to run" in capsys.readouterr().err
    assert json.loads((out / "hold" / "eval_config.json").read_text())["config"]["cameras"] == []  # none rendered


def test_skill_episodes_give_chance_tasks_more_random_episodes(tmp_path):
    config = AuditConfig(methods=("random",), levels=("L1",), episodes={"random": 1},
                         skill_episodes={"random": {"Slide-Open": 3}}, tasks=["$heat_soup", "slide_open_drawer"],
                         horizon=2)
    assert config.tasks[:4] == ("flap_open_oven", "pick_bowl_table", "slide_in_bowl", "flap_close_oven")
    assert config.task_groups("random") == {1: config.tasks[:4], 3: ("slide_open_drawer",)}
    assert config.eval_config("random").cameras == ()
    table = run_audit(config, tmp_path).set_index("task")
    assert table.loc["slide_open_drawer", "random_n"] == 3 and table.loc["pick_bowl_table", "random_n"] == 1
    assert (tmp_path / "random_3" / "episodes.csv").is_file()


def test_the_audit_stage_expands_params_task_sets(tmp_path, monkeypatch):
    params = tmp_path / "params.yaml"
    params.write_text("scale: default\ntask_sets: {mine: [slide_open_drawer]}\n"
                      "audit: {tasks: [$mine], levels: [L1], episodes: 1, horizon: 2, out: audit, methods: [hold]}\n")
    monkeypatch.chdir(tmp_path)
    assert main(["audit", "--from-params", "--params", str(params), "--quiet"]) == 0
    assert pd.read_csv(tmp_path / "audit" / "audit.csv")["task"].tolist() == ["slide_open_drawer"]


@pytest.mark.slow
def test_hold_succeeds_on_no_task_at_any_level(tmp_path):
    table = run_audit(AuditConfig(methods=("hold",), episodes=1, image_size=HW), tmp_path)
    assert len(table) >= 100  # every task at every level it is valid for
    solved = table[table["hold_successes"] > 0]
    assert solved.empty, f"solved by standing still: {solved[['task', 'level']].values.tolist()}"


@pytest.mark.slow
def test_random_rarely_succeeds(tmp_path):
    """One random episode per task at L1 and on the L3 / L4 / plasticity tasks: none may succeed
    (a task chance solves in under 5% of its episodes almost never shows in one)."""
    table = run_audit(AuditConfig(methods=("random",), levels=("L1", "L3", "L4"), episodes=1, image_size=HW),
                      tmp_path)
    solved = table[table["random_successes"] > 0]
    assert solved.empty, f"solved at random: {solved[['task', 'level']].values.tolist()}"


# Random-stand-in episodes of the audit that "placed" the lid on the table (train, the seeds of
# its episodes 13 and 17): a random walk lowered it onto the table and let go.
CHANCE_SEEDS = [19860328, 11448941]


@pytest.mark.parametrize("seed", CHANCE_SEEDS)
def test_the_random_stand_in_does_not_place_the_lid(seed):
    from roboagent_study.sim.env import RoboPenKitchenEnv

    env = RoboPenKitchenEnv("place_lid_table", "train", image_size=(24, 32))
    obs, _ = env.reset(seed=seed, options={"task": "place_lid_table", "level": "train"})
    policy = RandomPolicy()
    policy.reset()
    released = False
    for _ in range(env.horizon):
        obs, _, done, truncated, _ = env.step(policy.act(obs))
        released = released or "held_at" in env.state and not env.world.held("jar_lid")
        assert not done, "chance placed the lid"
        if truncated:
            break
    env.close()
    assert released, "the lid never left the hand: the episode shows nothing"
