"""The README's ablation path on a two-run DVC project (seconds, not the pipeline's minutes):
``dvc exp run --temp`` keeps the committed results in the working tree, the suggested
``dvc exp show`` shows the success of what the experiment re-ran and no more, ``dvc exp apply``
brings its results in, ``git restore . && dvc checkout`` goes back."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
#: The comparison the README suggests, read from it (tests/test_pipeline_smoke.py runs it on the
#: smoke pipeline): the experiment, the success rates and the params it changed.
COMPARE = ("--only-changed", "--drop",
           re.search(r"dvc exp show --only-changed --drop '([^']+)'", (REPO / "README.md").read_text()).group(1))

STAGE = '''import json, os, sys, yaml
run = sys.argv[1]
rate = yaml.safe_load(open("params.yaml"))["runs"][run]["rate"]
os.makedirs(f"results/evaluation/{run}", exist_ok=True)
os.makedirs("runs", exist_ok=True)
open(f"runs/{run}.pt", "w").write(str(rate))
os.makedirs("results/training", exist_ok=True)
json.dump({"L1": {"success": rate}}, open(f"results/evaluation/{run}/summary.json", "w"))
json.dump({"val_loss": 1 - rate}, open(f"results/training/{run}_summary.json", "w"))
'''
DVC_YAML = '''stages:
  eval:
    foreach: ${runs}
    do:
      cmd: python stage.py ${key}
      deps: [stage.py]
      params: ["runs.${key}"]
      outs: ["runs/${key}.pt"]
      metrics:
        - results/evaluation/${key}/summary.json: {cache: false}
        - results/training/${key}_summary.json: {cache: false}
'''


@pytest.fixture
def project(tmp_path):
    pytest.importorskip("dvc")
    env = {**os.environ, "PATH": os.pathsep.join([os.path.dirname(sys.executable), os.environ.get("PATH", "")])}

    def run(*cmd):
        proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, f"{cmd}:\n{proc.stdout[-2000:]}{proc.stderr[-2000:]}"
        return proc.stdout

    (tmp_path / "stage.py").write_text(STAGE)
    (tmp_path / "dvc.yaml").write_text(DVC_YAML)
    (tmp_path / "params.yaml").write_text("runs:\n  a: {rate: 0.5}\n  b: {rate: 0.25}\n")
    for cmd in (["git", "init", "-q"], ["git", "config", "user.name", "t"], ["git", "config", "user.email", "t@x"],
                [sys.executable, "-m", "dvc", "init", "-q"], [sys.executable, "-m", "dvc", "repro"],
                ["git", "add", "-A"], ["git", "commit", "-qm", "committed study"]):
        run(*cmd)
    return tmp_path, run


def test_the_readme_experiment_path(project):
    root, run = project
    dvc = (sys.executable, "-m", "dvc")
    committed = (root / "results/evaluation/b/summary.json").read_text()
    run(*dvc, "exp", "run", "--temp", "-n", "b_up", "-S", "runs.b.rate=0.75", "eval@b")
    assert run("git", "status", "--porcelain") == ""   # the working tree keeps the committed results
    table = run(*dvc, "exp", "show", "--csv", *COMPARE).splitlines()
    header = table[0].split(",")
    # The changed param beside the success of the evaluation it re-ran; `a` (not re-run) drops out, and so
    # do the run's other metrics (its validation loss) and the dependencies' hashes.
    assert [c for c in header if "/" in c] == ["results/evaluation/b/summary.json:L1.success"], header
    assert header == ["Experiment", "rev", "typ", "results/evaluation/b/summary.json:L1.success", "runs.b.rate"]
    assert "runs.b.rate" in header and any(line.startswith("b_up,") and ",0.75," in line for line in table)
    show = json.loads(run(*dvc, "exp", "show", "--json"))
    (exp,) = [e for row in show for e in row.get("experiments") or [] if e["name"] == "b_up"]
    assert exp["revs"][0]["data"]["metrics"]["results/evaluation/b/summary.json"]["data"]["L1"]["success"] == 0.75
    run(*dvc, "exp", "apply", "b_up")
    assert json.loads((root / "results/evaluation/b/summary.json").read_text())["L1"]["success"] == 0.75
    assert (root / "runs/b.pt").read_text() == "0.75"   # cached outputs too
    run("git", "restore", ".")
    run(*dvc, "checkout")
    assert (root / "results/evaluation/b/summary.json").read_text() == committed
    assert (root / "runs/b.pt").read_text() == "0.25" and run("git", "status", "--porcelain") == ""


def _param_keys(node, prefix=""):
    for k, v in node.items():
        if isinstance(v, dict) and v:
            yield from _param_keys(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}"


def test_the_comparison_keeps_every_param_and_success_rate_and_drops_the_dependencies():
    import yaml

    drop = re.compile(COMPARE[2])   # DVC drops the columns the pattern matches (re.match)
    params = yaml.safe_load((REPO / "params.yaml").read_text())
    params.pop("profiles")          # merged into the rest
    kept = [k for k in _param_keys(params) if drop.match(k)]
    assert not kept, f"the comparison drops params {kept[:5]}"
    for col in ("results/evaluation/mt_act/summary.json:L1.success", "L1.blocked_1.success", "activities.L1.success"):
        assert not drop.match(col), col
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    deps = {d for s in stages.values() for d in s.get("do", s).get("deps", [])}
    assert deps and not [d for d in deps if not drop.match(d)], "a dependency's hash column is kept"
    for col in ("Created", "results/training/mt_act_summary.json:val_loss"):
        assert drop.match(col), col


def test_the_readme_documents_this_path():
    readme = (REPO / "README.md").read_text()
    for text in ("dvc exp run --temp", "dvc exp run --queue", "dvc queue start", f"--drop '{COMPARE[2]}'",
                 "dvc exp apply", "git restore . && dvc checkout"):
        assert text in readme, text
