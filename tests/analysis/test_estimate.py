"""The study's time on this machine: committed stage times scaled by work and by speed; the calls file."""

import csv
import json
from pathlib import Path

import pandas as pd
import pytest

from roboagent_study.analysis import estimate as est
from roboagent_study.repro import COLUMNS, append_call


def test_append_call_upgrades_an_old_header_and_keeps_the_rows(tmp_path):
    path = tmp_path / "calls.csv"
    path.write_text("start_utc,end_utc,wall_s,rc,args\n2026-01-01T00:00:00Z,2026-01-01T01:00:00Z,3600,0,\n")
    append_call(path, {"start_utc": "a", "end_utc": "b", "wall_s": 5, "rc": 1, "args": "train@x",
                       "cpu_kind": "AMD EPYC (AVX-512 BF16)", "train_samples_per_s": 101.5})
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == COLUMNS
    assert rows[0]["wall_s"] == "3600" and rows[0]["cpu_kind"] == ""
    assert rows[1]["rc"] == "1" and rows[1]["train_samples_per_s"] == "101.5"
    assert not list(tmp_path.glob("*.tmp"))


@pytest.mark.parametrize("reruns_collect", [False, True])
def test_a_call_that_reruns_collect_starts_a_new_generation_of_calls(tmp_path, monkeypatch, reruns_collect):
    import roboagent_study.repro as repro

    monkeypatch.chdir(tmp_path)
    Path("dvc.lock").write_text("schema: '2.0'\nstages:\n  collect:\n    outs: [{path: data, md5: old}]\n")
    append_call(repro.CALLS, {"start_utc": "earlier", "wall_s": 4000, "rc": 0})

    def fake_dvc(cmd):
        assert cmd[:2] == ["dvc", "repro"]
        if reruns_collect:
            Path("dvc.lock").write_text("schema: '2.0'\nstages:\n  collect:\n    outs: [{path: data, md5: new}]\n")
        return 0

    monkeypatch.setattr(repro.subprocess, "call", fake_dvc)
    assert repro.main(["--no-estimate"]) == 0
    with repro.CALLS.open(newline="") as f:
        starts = [r["start_utc"] for r in csv.DictReader(f)]
    assert len(starts) == (1 if reruns_collect else 2) and ("earlier" in starts) != reruns_collect


def test_reference_speeds_from_calls_else_benchmarks(tmp_path):
    calls = tmp_path / "calls.csv"
    for sps in (100.0, 120.0, 110.0):
        append_call(calls, {"wall_s": 1, "rc": 0, "cpu_kind": "Xeon (AMX)", "train_samples_per_s": sps,
                            "env_steps_per_s": 70.0})
    ref = est.reference_speeds(calls, tmp_path / "none")
    assert ref["train_samples_per_s"] == 110.0 and ref["env_steps_per_s"] == 70.0
    bench = tmp_path / "bench"
    bench.mkdir()
    (bench / "training.json").write_text(json.dumps({"threads": 2, "samples_per_s": 90.0}))
    (bench / "sim.json").write_text(json.dumps({"env_steps_per_s": 60.0}))
    ref = est.reference_speeds(tmp_path / "missing.csv", bench)
    assert ref["train_samples_per_s"] == 90.0 and "training" in ref["source"]
    assert est.reference_speeds(tmp_path / "missing.csv", tmp_path / "none") is None


def test_estimate_scales_by_work_and_speed(monkeypatch):
    monkeypatch.setattr(est, "_planned_samples", lambda params: {"mt_act": 40000.0, "vil": 20000.0})
    monkeypatch.setattr(est, "_planned_episodes", lambda f: {"mt_act": 200})
    monkeypatch.setattr(est, "TRAINING", est.Path("/nonexistent"))
    rt = pd.DataFrame([
        {"stage": "train", "name": "mt_act", "seconds": 200.0, "note": "625 steps"},
        {"stage": "evaluate", "name": "mt_act", "seconds": 100.0, "note": "100 episodes, 60/min"},
        {"stage": "collect", "name": "demonstrations", "seconds": 60.0, "note": ""},
        {"stage": "total", "name": "", "seconds": 360.0, "note": ""}])
    # no summaries: every run takes the per-sample time of... none known -> runs without estimate
    out = est.estimate("params.yaml", {"train_samples_per_s": 50.0, "env_steps_per_s": 35.0},
                       {"train_samples_per_s": 100.0, "env_steps_per_s": 70.0}, rt, committed_wall_s=420.0,
                       eval_timings={"mt_act": {"episodes": 100, "elapsed_s": 100.0}})
    assert out["train_ratio"] == 2.0 and out["env_ratio"] == 2.0
    assert out["minutes"]["evaluate"] == pytest.approx(200 * 1.0 * 2 / 60)
    assert out["minutes"]["collect"] == pytest.approx(60 * 2 / 60)
    assert out["overhead_minutes"] == pytest.approx(60 * 2 / 60)
    assert sorted(out["runs_without_estimate"]) == ["mt_act", "vil"]


def test_estimate_uses_each_runs_committed_seconds_per_sample(monkeypatch, tmp_path):
    (tmp_path / "mt_act_summary.json").write_text(json.dumps({"samples_seen": 20000}))
    monkeypatch.setattr(est, "TRAINING", tmp_path)
    monkeypatch.setattr(est, "_planned_samples", lambda params: {"mt_act": 40000.0, "mt_act_noaug": 20000.0})
    monkeypatch.setattr(est, "_planned_episodes", lambda f: {})
    rt = pd.DataFrame([{"stage": "train", "name": "mt_act", "seconds": 200.0, "note": "625 steps"}])
    out = est.estimate("params.yaml", {"train_samples_per_s": 100.0, "env_steps_per_s": 70.0},
                       {"train_samples_per_s": 100.0, "env_steps_per_s": 70.0}, rt, committed_wall_s=None)
    # mt_act: 40k x 0.01 s; mt_act_noaug (same policy): the policy's median, 20k x 0.01 s
    assert out["minutes"]["train"] == pytest.approx((400 + 200) / 60)
    assert out["runs_without_estimate"] == []
