"""The per-stage params files (stage_params.py): what each stage reads, resolved at the scale, so a
stage re-runs when that changes and not otherwise, and dvc.lock stays small."""
import json
from pathlib import Path

import pytest
import yaml

from roboagent_study import stage_params
from roboagent_study.params import SCALES, load_params

REPO = Path(__file__).resolve().parents[1]


def _write(tmp_path, params: dict) -> Path:
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(params, sort_keys=False))
    return path


@pytest.mark.parametrize("scale", SCALES)
def test_every_stage_key_resolves_at_every_scale(scale):
    raw = yaml.safe_load((REPO / "params.yaml").read_text())
    files = stage_params.stage_files(raw, load_params(REPO / "params.yaml", scale))
    assert {f"train/{k}.json" for k in raw["runs"]} <= set(files)
    assert {f"eval/{k}.json" for k in raw["evals"]} <= set(files)
    assert all(f["scale"] == scale for f in files.values())
    # the profile is merged in: the smoke trainer's steps are in the smoke files only
    train = files["train/mt_act.json"]
    assert train["trainer"] == load_params(REPO / "params.yaml", scale)["trainer"]
    assert train["policies.mt_act"] == load_params(REPO / "params.yaml", scale)["policies"]["mt_act"]


def test_a_stage_file_changes_only_with_what_that_stage_reads_at_the_scale(tmp_path):
    raw = yaml.safe_load((REPO / "params.yaml").read_text())
    raw["scale"] = "default"
    out = tmp_path / "out"
    first = stage_params.write_stage_files(_write(tmp_path, raw), out)
    assert not first["unchanged"] and "train/mt_act.json" in first["written"]
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*.json")}
    again = stage_params.write_stage_files(_write(tmp_path, raw), out)
    assert again["written"] == [] and {p: p.stat().st_mtime_ns for p in out.rglob("*.json")} == before
    # another scale's profile: nothing this scale reads changes
    raw["profiles"]["smoke"]["trainer"]["max_steps"] = 7
    assert stage_params.write_stage_files(_write(tmp_path, raw), out)["written"] == []
    # an eval spec: that eval (and the report notebooks that read every spec), no other eval, no run
    raw["evals"]["vil"]["episodes"] = episodes = raw["evals"]["vil"]["episodes"] + 2
    written = stage_params.write_stage_files(_write(tmp_path, raw), out)["written"]
    assert "eval/vil.json" in written and "report.json" in written
    assert [w for w in written if w.startswith(("eval/", "train/", "collect", "augment"))] == ["eval/vil.json"]
    assert json.loads((out / "eval/vil.json").read_text())["evals.vil"]["episodes"] == episodes
    # the trainer: every training run and the report (which tables the recipes), no eval
    raw["trainer"]["lr"] = 1.0e-4
    written = stage_params.write_stage_files(_write(tmp_path, raw), out)["written"]
    assert "train/mt_act.json" in written and "report.json" in written
    assert not [w for w in written if w.startswith(("eval/", "collect"))]
    # a run removed: its file goes
    del raw["runs"]["abl_aug1"], raw["evals"]["abl_aug1"]
    raw["report"]["ablations"]["augmentations"].pop(1)
    done = stage_params.write_stage_files(_write(tmp_path, raw), out)
    assert set(done["removed"]) == {"train/abl_aug1.json", "eval/abl_aug1.json"}


def test_bad_stage_or_key_names_what_was_expected():
    with pytest.raises(KeyError, match="no stage 'trian'"):
        stage_params.stage_file("trian", "mt_act")
    with pytest.raises(ValueError, match="needs a foreach key"):
        stage_params.stage_file("train")
    raw = yaml.safe_load((REPO / "params.yaml").read_text())
    resolved = load_params(REPO / "params.yaml")
    raw["runs"]["nope"] = {"policy": "no_such_policy"}
    resolved["runs"]["nope"] = raw["runs"]["nope"]
    with pytest.raises(KeyError, match="params.yaml has no 'policies.no_such_policy'"):
        stage_params.stage_files(raw, resolved)
