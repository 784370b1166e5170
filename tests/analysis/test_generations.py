"""The report's generation check (analysis/generations.py) on a small DVC project of the study's shape:
train@<run> -> eval@<run> -> report, run for real with `dvc repro`."""
import dataclasses
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from roboagent_study.analysis import generations
from roboagent_study.analysis.config import ReportConfig

DVC = shutil.which("dvc") or str(Path(sys.executable).with_name("dvc"))

PIPELINE = """\
stages:
  train:
    foreach: [a, b]
    do:
      cmd: mkdir -p runs/${item} && cat data.txt > runs/${item}/best.pt
      deps: [data.txt]
      outs: ["runs/${item}"]
  eval:
    foreach: [a, b]
    do:
      cmd: mkdir -p results/evaluation/${item} && cat runs/${item}/best.pt code.txt > results/evaluation/${item}/episodes.csv
      deps: ["runs/${item}", code.txt]
      params: [evaluation]
      outs:
        - results/evaluation/${item}/episodes.csv:
            cache: false
  report:
    cmd: %s -c "from roboagent_study.analysis import generations as g; r = g.check('.'); open('report.txt', 'w').write(repr(sorted(r.stale)) + repr(r.orphans))"
    deps: [results/evaluation]
    outs: [report.txt]
""" % sys.executable


def _dvc(root: Path, *args: str) -> str:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    env.pop("DVC_STAGE", None)
    out = subprocess.run([DVC, *args], cwd=root, env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The project after one `dvc repro` (built once; each test edits a copy)."""
    root = tmp_path_factory.mktemp("generations")
    subprocess.run(["git", "init", "-q"], cwd=root, check=True)
    _dvc(root, "init", "-q")
    (root / "dvc.yaml").write_text(PIPELINE)
    (root / "params.yaml").write_text("evaluation: {episodes: 1}\n")
    (root / "data.txt").write_text("demos v1\n")
    (root / "code.txt").write_text("code v1\n")
    _dvc(root, "repro", "-q")
    return root


@pytest.fixture()
def project(built, tmp_path):
    shutil.copytree(built, tmp_path / "p", symlinks=True)
    shutil.rmtree(tmp_path / "p" / ".dvc" / "tmp", ignore_errors=True)   # DVC's state db is per place
    return tmp_path / "p"


def test_one_generation_is_not_mixed_and_the_check_runs_inside_the_report_stage(project):
    gens = generations.check(project)
    assert gens.checked and not gens.mixed and gens.markdown() == ""
    assert gens.upstream["a"] == {"train@a"}
    assert gens.summary().startswith("**One generation:** all 4 stages upstream") and "2 evaluation folders" in gens.summary()
    # the report stage ran the same check while DVC ran it (DVC's locks let it read the upstream stages)
    assert (project / "report.txt").read_text() == "[][]"
    assert generations.enforce(gens, "refuse") == {}


def test_edited_code_or_params_makes_the_evaluations_stale_and_refuse_lists_them(project):
    (project / "code.txt").write_text("code v2\n")
    gens = generations.check(project)
    assert set(gens.stale) == {"eval@a", "eval@b"}
    assert any("code.txt modified" in why for why in gens.stale["eval@a"])
    assert gens.stale_evals() == {"a": ["eval@a"], "b": ["eval@b"]}
    with pytest.raises(RuntimeError, match=r"(?s)stale evaluations:.*a: eval@a.*b: eval@b"):
        generations.enforce(gens, "refuse")
    (project / "code.txt").write_text("code v1\n")
    (project / "params.yaml").write_text("evaluation: {episodes: 2}\n")
    gens = generations.check(project)
    assert "param evaluation modified" in gens.stale["eval@a"]


def test_an_evaluation_of_an_earlier_run_is_stale_through_the_lock_chain(project):
    """New data, only run a re-trained: eval@a still holds rows of the old run; b is untouched."""
    (project / "data.txt").write_text("demos v2\n")
    _dvc(project, "repro", "-q", "--single-item", "train@a")
    gens = generations.check(project)
    assert "eval@a" in gens.stale and "train@b" in gens.stale and "eval@b" not in gens.stale
    assert any("is not train@a's current output" in why for why in gens.stale["eval@a"])
    # b's rows rest on train@b, which recorded the old data: stale too, through its upstream stage
    assert gens.stale_evals() == {"a": ["eval@a"], "b": ["train@b"]}
    # the runs: a was re-trained on the new data, b still rests on the old (the training figures dash it)
    assert gens.stale_runs() == {"b": ["train@b"]} and set(gens.run_upstream) == {"a", "b"}
    marked = generations.enforce(gens, "mark")
    assert set(marked) == {"a", "b"}
    banner = gens.markdown()
    assert banner.startswith("> **MIXED GENERATIONS") and "`eval@a`" in banner and "`train@b`" in banner


def test_rows_rewritten_by_hand_and_orphan_folders_are_caught(project):
    rows = project / "results" / "evaluation" / "a" / "episodes.csv"
    rows.write_text(rows.read_text() + "a typed-in row\n")
    (project / "results" / "evaluation" / "old_eval").mkdir()
    gens = generations.check(project)
    assert list(gens.stale) == ["eval@a"] and gens.orphans == ["old_eval"]
    assert gens.stale_evals()["old_eval"] == ["no stage of dvc.yaml writes it"]


def test_outputs_not_checked_out_are_no_change_of_generation(project):
    shutil.rmtree(project / "runs")      # no DVC cache on this machine: the runs are not here
    assert not generations.check(project).mixed


def test_outside_a_dvc_project_nothing_is_refused_and_the_banner_says_unchecked(tmp_path):
    gens = generations.check(tmp_path)
    assert not gens.checked and not gens.mixed
    assert generations.enforce(gens, "refuse") == {}
    assert "not checked" in gens.markdown()
    with pytest.raises(ValueError, match="no stage 'nope'"):
        (tmp_path / "dvc.yaml").write_text(textwrap.dedent("""\
            stages:
              report: {cmd: "true"}
            """))
        subprocess.run(["git", "init", "-q"], cwd=tmp_path, check=True)
        _dvc(tmp_path, "init", "-q")
        generations.check(tmp_path, stage="nope")


def test_the_report_marks_stale_labels_and_rejects_an_unknown_mode():
    cfg = ReportConfig.from_dict({"main": {"mt_act": "MT-ACT"}, "generations": "mark"})
    cfg = dataclasses.replace(cfg, stale=("mt_act",))
    assert cfg.label("mt_act") == "MT-ACT (stale)" and cfg.label("vil") == "vil"
    with pytest.raises(ValueError, match="report.generations must be one of"):
        ReportConfig.from_dict({"generations": "ignore"})
    with pytest.raises(ValueError, match="report.generations must be one of"):
        generations.enforce(generations.Generations(), "ignore")
