"""summary.json holds the success rates only (what DVC shows as metrics); tables.json holds their intervals,
episode counts and the tables."""

import json

import pytest

from roboagent_study.cli import main
from roboagent_study.evaluation import metrics
from roboagent_study.evaluation.results import EPISODE_COLUMNS, read_rows, write_rows_atomic
from roboagent_study.evaluation.summary import METRIC_FIELDS, rewrite_summaries


def _row(task="slide_open_drawer", success=1, kind="task", level="L1", condition="none", episode=0, activity=""):
    r = dict.fromkeys(EPISODE_COLUMNS, "")
    r.update(method="m", run="r", kind=kind, task=task, skill="Slide-Open" if task else "", activity=activity,
             level=level, condition=condition, episode=episode, seed=10_000_000 + episode, success=success, steps=5,
             tasks_completed=success, n_tasks=1, wall_s=1.0, reset_s=0.1, render_s=0.5, sim_s=0.2, policy_s=0.1)
    return r


def _leaves(d, prefix=""):
    """DVC's view of a metrics file: dotted key -> value, lists and all."""
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaves(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


def test_flat_summary_one_condition_is_per_level():
    rows = [_row(success=s, episode=i) for i, s in enumerate([1] * 8 + [0] * 2)]
    rows += [_row(level="L2", success=0, episode=i) for i in range(4)]
    flat = dict(_leaves(metrics.flat_summary(rows)))
    assert set(flat) == {f"{lv}.{f}" for lv in ("L1", "L2") for f in metrics.FLAT_FIELDS}
    assert flat["L1.success"] == 0.8 and flat["L1.n"] == 10 and flat["L2.n"] == 4
    assert (round(flat["L1.ci_low"], 3), round(flat["L1.ci_high"], 3)) == (0.490, 0.943)   # Wilson, 8/10


def test_flat_summary_several_conditions_and_whole_activities():
    rows = [_row(condition=c, success=int(c == "none"), episode=i) for c in ("none", "blocked_1") for i in range(2)]
    rows += [_row(task="", kind="activity", activity="heat_soup", success=0, episode=i) for i in range(3)]
    flat = dict(_leaves(metrics.flat_summary(rows)))
    assert flat["L1.none.success"] == 1.0 and flat["L1.blocked_1.success"] == 0.0 and flat["L1.none.n"] == 2
    assert flat["activities.L1.n"] == 3 and flat["activities.L1.success"] == 0.0   # not pooled with task rows
    assert all(isinstance(v, (int, float)) for v in flat.values())


def test_evaluate_writes_scalar_metrics_and_the_tables_beside(tmp_path):
    out = tmp_path / "run"
    rc = main(["evaluate", "--method", "expert", "--level", "L1", "--tasks", "plunge_toaster", "--episodes", "1",
               "--horizon", "3", "--image-size", "48", "84", "--workers", "1", "--videos", "0", "--out", str(out),
               "--quiet", "--params", str(tmp_path / "none.yaml")])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    leaves = dict(_leaves(summary))
    # One number per success rate (DVC drops lists: the old by_level / by_task lists showed no success rate;
    # intervals and episode counts were three more columns per rate).
    assert set(leaves) == {"L1.success"}, leaves
    assert leaves["L1.success"] in (0.0, 1.0)
    tables = json.loads((out / "tables.json").read_text())
    assert tables["by_task"][0]["task"] == "plunge_toaster"
    assert tables["levels"]["L1"]["n"] == 1 and tables["levels"]["L1"]["success"] == leaves["L1.success"]
    assert set(tables["levels"]["L1"]) == set(metrics.FLAT_FIELDS)


def test_rewrite_from_rows_and_cli(tmp_path, capsys):
    rows = [_row(success=s, episode=i) for i, s in enumerate([1, 0, 1])]
    write_rows_atomic(tmp_path / "episodes.csv", rows)
    (tmp_path / "summary.json").write_text(json.dumps({"by_level": [{"success_rate": 1}]}))   # the old form
    assert main(["eval-summary", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary == {"L1": {"success": pytest.approx(2 / 3)}}
    tables = json.loads((tmp_path / "tables.json").read_text())
    assert tables["levels"] == metrics.flat_summary(read_rows(tmp_path / "episodes.csv"))
    assert tables["by_level"][0]["n"] == 3 and tables["levels"]["L1"]["n"] == 3
    assert not list(tmp_path.glob(".*.tmp"))


def test_rewrite_refuses_a_folder_without_rows(tmp_path, capsys):
    with pytest.raises(FileNotFoundError, match=r"no episodes.csv in .*evaluation's results folder"):
        rewrite_summaries(tmp_path)
    (tmp_path / "episodes.csv").write_text(",".join(EPISODE_COLUMNS) + "\n")
    with pytest.raises(ValueError, match="holds no rows"):
        rewrite_summaries(tmp_path)
    other = tmp_path / "ok"
    write_rows_atomic(other / "episodes.csv", [_row()])
    # the CLI checks every folder before writing any (nothing half-done)
    assert main(["eval-summary", str(other), str(tmp_path / "missing")]) == 2
    assert "missing" in capsys.readouterr().err and not (other / "summary.json").exists()


def test_summary_json_keeps_only_the_success_of_every_entry_and_tables_json_the_rest(tmp_path):
    rows = [_row(condition=c, success=int(c == "none"), episode=i) for c in ("none", "blocked_1") for i in range(2)]
    rows += [_row(task="", kind="activity", activity="heat_soup", success=1, episode=i) for i in range(3)]
    write_rows_atomic(tmp_path / "episodes.csv", rows)
    rewrite_summaries(tmp_path)
    summary = dict(_leaves(json.loads((tmp_path / "summary.json").read_text())))
    tables = dict(_leaves(json.loads((tmp_path / "tables.json").read_text())["levels"]))
    assert summary == {"L1.none.success": 1.0, "L1.blocked_1.success": 0.0, "activities.L1.success": 1.0}
    assert METRIC_FIELDS == ("success",)
    assert {k for k in tables if k.endswith(".success")} == set(summary)   # every rate, with its interval beside
    assert tables["L1.blocked_1.n"] == 2 and tables["activities.L1.n"] == 3 and "L1.none.ci_low" in tables
