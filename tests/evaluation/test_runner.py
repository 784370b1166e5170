"""The harness end to end: reproducible rows, serial == parallel == lockstep, activities, crashes."""

import dataclasses
import json
from pathlib import Path

import pytest
from conftest import RELIABLE, fake_embeddings, outcomes
from eval_testing import CountingExpert, CrashingSource, InProcessSource

from roboagent_study.cli import main
from roboagent_study.evaluation.policy_loader import PolicySpec
from roboagent_study.evaluation.results import read_rows
from roboagent_study.evaluation.runner import evaluate
from roboagent_study.sim.tasks import ACTIVITIES, get_task

EXPERT = PolicySpec("expert", None, run="expert")


@pytest.fixture(scope="module")
def serial_rows(tmp_path_factory):
    from roboagent_study.evaluation.config import EvalConfig

    cfg = EvalConfig(levels=("L1",), episodes=2, tasks=RELIABLE, image_size=(48, 84), horizon=6, workers=1,
                     videos_per_level=1, conditions=("none", "blocked_2"))
    return cfg, evaluate(cfg, EXPERT, tmp_path_factory.mktemp("serial"))


def test_same_seed_gives_the_same_rows(serial_rows, tmp_path):
    cfg, first = serial_rows
    again = evaluate(cfg, EXPERT, tmp_path)
    assert not first.errors and len(first.rows) == 8
    assert outcomes(again.rows) == outcomes(first.rows)
    assert outcomes(read_rows(first.out_dir / "episodes.csv")) == outcomes(first.rows)


def test_parallel_gives_the_serial_rows(serial_rows, tmp_path):
    cfg, serial = serial_rows
    cfg = dataclasses.replace(cfg, workers=2, videos_per_level=0)
    par = evaluate(cfg, EXPERT, tmp_path / "evaluation" / "par", timings=tmp_path / "timings" / "eval_par.json")
    assert par.timing["workers"] == 2
    assert outcomes(par.rows) == outcomes(serial.rows)
    # the same bytes, whatever order the workers finished in: rows in plan order, no timing column
    out = par.out_dir
    assert (out / "episodes.csv").read_bytes() == (serial.out_dir / "episodes.csv").read_bytes()
    assert (out / "tables.json").read_bytes() == (serial.out_dir / "tables.json").read_bytes()
    assert "wall_s" not in (out / "episodes.csv").read_text().splitlines()[0]
    assert not (out / "timing.json").exists()   # the times went where they were asked to go ...
    assert json.loads((tmp_path / "timings" / "eval_par.json").read_text())["workers"] == 2
    from roboagent_study.analysis.study import load_eval_timings

    assert load_eval_timings(tmp_path / "evaluation")["par"]["workers"] == 2   # ... where the run-time tables look


def test_the_rows_are_rewritten_in_plan_order(tmp_path):
    from roboagent_study.evaluation.results import EPISODE_COLUMNS, EpisodeLog, row_key

    def row(episode, task):
        return {**dict.fromkeys(EPISODE_COLUMNS, ""), "method": "m", "run": "r", "kind": "task", "task": task,
                "level": "L1", "condition": "none", "episode": episode, "seed": episode, "success": 1, "steps": 1,
                "tasks_completed": 1, "n_tasks": 1, "wall_s": 0.5}
    log = EpisodeLog(tmp_path)
    log.append([row(1, "b"), row(0, "a")])   # as two workers finished them
    log.append([row(0, "b")])
    log.sort({row_key(r): i for i, r in enumerate([row(0, "a"), row(0, "b"), row(1, "b")])})
    assert [(r["task"], r["episode"]) for r in read_rows(tmp_path / "episodes.csv")] == [("a", 0), ("b", 0), ("b", 1)]
    assert [(r["task"], r["episode"]) for r in log.rows] == [("a", 0), ("b", 0), ("b", 1)]


def test_stand_ins_give_the_same_rows_without_rendering(serial_rows, tmp_path, monkeypatch):
    """The expert does not look at the images: rendering no camera (the audit's setting) changes no
    outcome, and the envs really render none."""
    from roboagent_study.evaluation import rollout

    cfg, rendered = serial_rows
    made = []
    real = rollout.RoboPenKitchenEnv

    def spy(*args, **kwargs):
        env = real(*args, **kwargs)
        made.append(env.cameras)
        return env

    monkeypatch.setattr(rollout, "RoboPenKitchenEnv", spy)
    cfg = dataclasses.replace(cfg, workers=1, videos_per_level=0, conditions=("none",), cameras=())
    unrendered = evaluate(cfg, EXPERT, tmp_path)
    assert made and all(cams == () for cams in made)
    assert outcomes(unrendered.rows) == outcomes([r for r in rendered.rows if r["condition"] == "none"])


@pytest.mark.parametrize("kwargs, match", [
    ({"cameras": ["left", "front"]}, r"unknown camera\(s\) \['front'\]"),
    ({"cameras": [], "videos_per_level": 1}, "need them all"),
    ({"cameras": ["left"], "videos_per_level": 0, "conditions": ["blocked_1"]}, "need them all"),
])
def test_cameras_are_checked(kwargs, match):
    from roboagent_study.evaluation.config import EvalConfig

    with pytest.raises(ValueError, match=match):
        EvalConfig(tasks=("slide_open_drawer",), **kwargs)


def test_lockstep_batches_give_the_one_at_a_time_rows(tmp_path, tiny_config):
    hold = PolicySpec("hold", None, run="hold")
    cfg = tiny_config(episodes=3, horizon=4)
    one = evaluate(cfg, hold, tmp_path / "one")
    cfg.envs_per_worker = 3
    batched = evaluate(cfg, hold, tmp_path / "batched")
    assert batched.timing["envs_per_worker"] == 3 and len(batched.rows) == 6
    assert outcomes(batched.rows) == outcomes(one.rows)


def test_timing_and_videos(serial_rows):
    _, res = serial_rows
    t = res.timing
    assert t["episodes_per_min"] > 0 and 0 < t["render_share"] < 1 and 0 < t["sim_share"] < 1
    mp4 = [p for p in res.videos if p.suffix == ".mp4"]
    gif = [p for p in res.videos if p.suffix == ".gif"]
    assert len(mp4) == len(gif) == 1 and mp4[0].stat().st_size > 1000
    import imageio.v2 as imageio

    frame = imageio.get_reader(mp4[0]).get_data(0)
    assert frame.shape[1] == 4 * 84 * 2  # four views side by side, scaled x2
    assert imageio.mimread(gif[0])[0].shape[1] <= 640


def test_an_activity_with_the_expert_standing_in_completes(tmp_path, tiny_config, monkeypatch):
    # The first two tasks of Cleaning Up as an activity of its own (the experts of some later
    # tasks are still being tuned): the lid is picked from the table, then capped on the jar.
    tasks = ACTIVITIES["cleaning_up"][:2]
    assert tasks == ("pick_lid_table", "cap_jar")
    monkeypatch.setitem(ACTIVITIES, "lid_back_on", tasks)
    instructions = [get_task(t).instruction for t in tasks]
    emb = fake_embeddings(instructions)
    expert = CountingExpert()
    cfg = tiny_config(tasks=(), activities=("lid_back_on",), episodes=1, horizon=None)
    res = evaluate(cfg, InProcessSource(expert, method="expert"), tmp_path, embeddings=emb)
    row, = res.rows
    assert (row["kind"], row["activity"], row["n_tasks"]) == ("activity", "lid_back_on", 2)
    assert row["tasks_completed"] == 2 and row["success"] == 1
    assert row["steps"] <= sum(get_task(t).horizon for t in tasks)
    # One reset per task (a fresh expert from where the last one left the world), and the
    # instruction the policy conditions on switches once, from the first task's to the second's.
    assert expert.resets == 2
    switches = [i for i in range(1, len(expert.langs)) if (expert.langs[i] != expert.langs[i - 1]).any()]
    assert len(switches) == 1 and len(expert.langs) == row["steps"]
    assert (expert.langs[0] == emb[instructions[0]]).all() and (expert.langs[-1] == emb[instructions[1]]).all()


def test_an_activity_stops_at_the_first_task_out_of_time(tmp_path, tiny_config):
    cfg = tiny_config(tasks=(), activities=("baking_prep",), episodes=1, horizon=3)
    row, = evaluate(cfg, PolicySpec("hold", None, run="hold"), tmp_path).rows
    assert (row["tasks_completed"], row["success"], row["steps"], row["n_tasks"]) == (0, 0, 3, 4)


def test_a_crashing_worker_is_reported_and_a_rerun_fills_the_gap(tmp_path, tiny_config):
    cfg = tiny_config(tasks=("slide_open_drawer", "pick_cup_table", "plunge_toaster"), episodes=1, horizon=3,
                      workers=2)
    res = evaluate(cfg, CrashingSource("pick_cup_table", hard=True), tmp_path)
    err, = res.errors
    assert (err["unit"], err["seed"]) == ("pick_cup_table", 10_000_000 + err["seed"] % 10_000_000)
    assert "worker crashed" in err["error"]
    assert sorted(r["task"] for r in res.rows) == ["plunge_toaster", "slide_open_drawer"]
    assert len(read_rows(tmp_path / "errors.csv")) == 1
    # The rerun evaluates only what is missing and appends it.
    cfg.workers = 1
    again = evaluate(cfg, PolicySpec("expert", None, run="crash_test"), tmp_path)
    assert again.skipped == 2 and [r["task"] for r in again.new_rows] == ["pick_cup_table"]
    assert not again.errors and not (tmp_path / "errors.csv").exists()
    assert len(read_rows(tmp_path / "episodes.csv")) == 3


def test_a_policy_exception_is_a_failure_row_with_its_error(tmp_path, tiny_config):
    res = evaluate(tiny_config(episodes=1, horizon=3), CrashingSource("plunge_toaster", hard=False), tmp_path)
    err, = res.errors
    assert err["unit"] == "plunge_toaster" and "policy failure" in err["error"] and "Traceback" in err["traceback"]
    rows = {r["task"]: r for r in read_rows(tmp_path / "episodes.csv")}
    assert sorted(rows) == ["plunge_toaster", "slide_open_drawer"]      # the failed episode stays in the rows
    failed = rows["plunge_toaster"]
    assert failed["success"] == 0 and "policy failure" in failed["error"] and rows["slide_open_drawer"]["error"] == ""
    # a rerun does not retry a failure: it is an outcome, not a gap
    assert evaluate(tiny_config(episodes=1, horizon=3), CrashingSource("plunge_toaster", hard=False),
                    tmp_path).skipped == 2


class _FailingBatch:
    """A batched policy whose ``act_batch`` raises: every episode of the batch fails."""

    name = "failing"

    def reset(self):
        pass

    def act_batch(self, obs):
        raise RuntimeError("batch policy failure")


def test_a_lockstep_batch_that_raises_gives_failure_rows(tmp_path, tiny_config):
    cfg = tiny_config(episodes=2, horizon=3, envs_per_worker=4)
    res = evaluate(cfg, InProcessSource(_FailingBatch(), method="failing", batched=True), tmp_path, embeddings=None)
    assert len(res.errors) == 4 and len(res.rows) == 4
    assert all(r["success"] == 0 and "batch policy failure" in r["error"] for r in res.rows)
    assert [(r["task"], r["episode"]) for r in res.rows] == [(t, e) for t in RELIABLE for e in range(2)]


def test_cli_smoke(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["evaluate", "--method", "expert", "--level", "L1", "--tasks", "plunge_toaster", "--episodes", "1",
               "--horizon", "3", "--image-size", "48", "84", "--workers", "1", "--videos", "0", "--out", str(out),
               "--quiet", "--params", str(tmp_path / "none.yaml")])
    assert rc == 0
    assert len(read_rows(out / "episodes.csv")) == 1
    assert {"summary.json", "timing.json", "eval_config.json"} <= {p.name for p in out.iterdir()}
    assert "episodes/min" in capsys.readouterr().out


def test_resume_refuses_other_settings(tmp_path, tiny_config):
    cfg = tiny_config(tasks=("plunge_toaster",), episodes=1, horizon=2)
    evaluate(cfg, EXPERT, tmp_path)
    assert evaluate(cfg, EXPERT, tmp_path).skipped == 1
    cfg.horizon = 3
    with pytest.raises(ValueError, match="horizon: 2 -> 3"):
        evaluate(cfg, EXPERT, tmp_path)


def test_rollouts_take_instruction_embeddings_from_the_training_cache_without_the_model(tmp_path, monkeypatch):
    """The eval stages reuse the training runs' embedding cache: ~10 s of sentence-model loading
    per stage otherwise (most of a smoke eval)."""
    import json

    import numpy as np
    import yaml

    from roboagent_study.data import language
    from roboagent_study.data.dataset import DatasetConfig
    from roboagent_study.evaluation.commands import EMBEDDING_CACHE
    from roboagent_study.evaluation.plan import EpisodeSpec
    from roboagent_study.evaluation.runner import instruction_embeddings

    params = yaml.safe_load((Path(__file__).resolve().parents[2] / "params.yaml").read_text())
    assert EMBEDDING_CACHE == Path(params["training_data"]["cache_dir"]) / DatasetConfig().embeddings_filename
    sentence = get_task("flap_open_oven").instruction
    vec = np.zeros(language.LANG_DIM, dtype=np.float32)
    vec[3] = 1.0
    cache = tmp_path / "instruction_embeddings.json"
    cache.write_text(json.dumps({"model": language.MODEL_NAME, "dim": language.LANG_DIM,
                                 "embeddings": {sentence: vec.tolist()}}))
    monkeypatch.setattr(language, "_MEMORY", {})
    monkeypatch.setattr(language, "load_sentence_model", lambda *a, **k: pytest.fail("loaded the model"))
    spec = EpisodeSpec(kind="task", unit="flap_open_oven", level="L1", condition="none", episode=0, seed=1)
    got = instruction_embeddings([spec], cache)
    np.testing.assert_array_equal(got[sentence], vec)
