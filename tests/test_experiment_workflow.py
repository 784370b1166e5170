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
#: smoke pipeline): the experiment, the success rates and the params.
COMPARE = ("--only-changed", "--drop",
           re.search(r"dvc exp show --only-changed --drop '([^']+)'", (REPO / "README.md").read_text()).group(1))

STAGE = '''import json, os, sys, yaml
run = sys.argv[1]
rate = yaml.safe_load(open("params.yaml"))["runs"][run]["rate"]
os.makedirs(f"results/evaluation/{run}", exist_ok=True)
os.makedirs("runs", exist_ok=True)
open(f"runs/{run}.pt", "w").write(str(rate))
json.dump({"L1": {"success": rate, "ci_low": 0.0, "ci_high": 1.0, "n": 10}},
          open(f"results/evaluation/{run}/summary.json", "w"))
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
    # The changed param beside the success of the evaluation it re-ran; `a` (not re-run) drops out.
    assert [c for c in header if "/" in c] == ["results/evaluation/b/summary.json:L1.success"], header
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


def test_the_comparison_keeps_every_section_of_params_yaml():
    import yaml

    sections = set(yaml.safe_load((REPO / "params.yaml").read_text())) - {"profiles"}   # merged into the rest
    kept = set(COMPARE[2].split("(scale|")[1].split(")")[0].split("|")) | {"scale"}
    assert sections <= kept, sorted(sections - kept)


def test_the_readme_documents_this_path():
    readme = (REPO / "README.md").read_text()
    for text in ("dvc exp run --temp", "dvc exp run --queue", "dvc queue start", f"--drop '{COMPARE[2]}'",
                 "dvc exp apply", "git restore . && dvc checkout"):
        assert text in readme, text
