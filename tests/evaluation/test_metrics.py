"""Aggregates are computed from rows; Wilson intervals match known values."""

import pytest

from roboagent_study.evaluation import metrics
from roboagent_study.evaluation.results import EPISODE_COLUMNS, read_rows, write_rows_atomic


def test_wilson_known_values():
    lo, hi = metrics.wilson_interval(8, 10)
    assert (round(lo, 3), round(hi, 3)) == (0.490, 0.943)
    lo, hi = metrics.wilson_interval(0, 10)
    assert lo == 0.0 and round(hi, 3) == 0.278
    lo, hi = metrics.wilson_interval(10, 10)
    assert round(lo, 3) == 0.722 and hi == pytest.approx(1.0)
    assert metrics.wilson_interval(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError, match="successes"):
        metrics.wilson_interval(3, 2)


def _row(task="slide_open_drawer", activity="baking_prep;stow_bowl", success=1, kind="task", level="L1",
         condition="none", episode=0, tasks_completed=None, n_tasks=1, method="m", run="r"):
    r = dict.fromkeys(EPISODE_COLUMNS, "")
    r.update(method=method, run=run, kind=kind, task=task, skill="Slide-Open" if task else "", activity=activity,
             level=level, condition=condition, episode=episode, seed=10_000_000 + episode, success=success, steps=5,
             tasks_completed=success if tasks_completed is None else tasks_completed, n_tasks=n_tasks,
             wall_s=1.0, reset_s=0.1, render_s=0.5, sim_s=0.2, policy_s=0.1)
    return r


def test_tables_from_rows(tmp_path):
    rows = [_row(success=s, episode=i) for i, s in enumerate([1, 1, 1, 1, 1, 1, 1, 1, 0, 0])]
    rows += [_row(task="plunge_toaster", activity="", success=0, episode=i) for i in range(2)]
    rows += [_row(task="", kind="activity", activity="baking_prep", success=int(c == 4), episode=i,
                  tasks_completed=c, n_tasks=4) for i, c in enumerate([4, 2, 0, 1])]
    timed = rows   # rows in memory carry their timing; episodes.csv does not
    # Through the CSV and back: aggregates need nothing but the rows.
    write_rows_atomic(tmp_path / "episodes.csv", rows)
    rows = read_rows(tmp_path / "episodes.csv")
    assert not set(metrics.TIMING_COLUMNS) & set(rows[0])

    by_task = metrics.task_table(rows).set_index("task")
    assert by_task.loc["slide_open_drawer", "n"] == 10 and by_task.loc["slide_open_drawer", "successes"] == 8
    assert round(by_task.loc["slide_open_drawer", "ci_low"], 3) == 0.490
    level = metrics.level_table(rows)
    assert level["n"].tolist() == [12] and level["successes"].tolist() == [8]  # activity rows kept apart
    # A task counts in each of its activities; a task of none is in no activity group.
    by_act = metrics.activity_task_table(rows).set_index("activity")
    assert sorted(by_act.index) == ["baking_prep", "stow_bowl"] and by_act.loc["stow_bowl", "n"] == 10
    acts = metrics.activity_table(rows).iloc[0]
    assert (acts["n"], acts["successes"], acts["mean_tasks_completed"]) == (4, 1, pytest.approx(7 / 4))
    prog = metrics.activity_progress_table(rows)
    assert prog["successes"].tolist() == [3, 2, 1, 1]
    assert "timing" not in metrics.summary(rows)   # tables.json: no time
    t = metrics.timing_summary(timed, wall_s=60.0)
    assert t["episodes_per_min"] == pytest.approx(len(rows))
    assert t["render_share"] == pytest.approx(0.5)
    assert sum(t[f"{p}_share"] for p in ("reset", "render", "sim", "policy", "other")) == pytest.approx(1.0)


def test_method_table_pools_runs():
    rows = [_row(run="s0", success=1), _row(run="s1", success=0, episode=1)]
    t = metrics.method_table(rows)
    assert t[["n", "successes"]].values.tolist() == [[2, 1]]


def test_episode_log_appends_whole_rows_and_drops_a_cut_line(tmp_path):
    from roboagent_study.evaluation.results import EpisodeLog

    log = EpisodeLog(tmp_path)
    log.append([_row(episode=0)])
    log.append([_row(episode=1), _row(episode=2)])
    with pytest.raises(ValueError, match="already in"):
        log.append([_row(episode=1)])
    with (tmp_path / "episodes.csv").open("a") as fh:
        fh.write("m,r,task,slide_open")  # a write cut short by a kill
    again = EpisodeLog(tmp_path)
    assert [r["episode"] for r in again.rows] == [0, 1, 2]
    again.append([_row(episode=3)])
    assert [r["episode"] for r in read_rows(tmp_path / "episodes.csv")] == [0, 1, 2, 3]
    with pytest.raises(ValueError, match="exists"):
        EpisodeLog(tmp_path, resume=False)


def test_unapplied_perturbations_are_left_out_of_the_rate():
    """A perturbed episode that was never perturbed counted in the perturbed rate before."""
    texts = ["push cup 3.0cm", "nudge drawer_slide +0.030", "skipped: object in hand, goal fixed",
             "not reached: ended at step 3"]
    rows = []
    for i, (text, success) in enumerate(zip(texts, [0, 1, 1, 1])):
        r = _row(condition="perturbed", episode=i, success=success)
        r["perturbation"] = text
        rows.append(r)
    rows.append(_row(condition="none", episode=9, success=1))
    rate = metrics.condition_table(rows).set_index("condition")
    assert rate.loc["perturbed", "n"] == 2 and rate.loc["perturbed", "successes"] == 1
    assert rate.loc["none", "n"] == 1
    assert metrics.level_table(rows).set_index("condition").loc["perturbed", "n"] == 2
    t = metrics.perturbation_table(rows).iloc[0]
    assert (t["episodes"], t["applied"], t["not_applied"]) == (4, 2, 2)
