"""``evaluate --continue``, what the eval stages run: a killed evaluation keeps its finished episodes and
runs the rest; rows of another checkpoint, config or code are deleted first (with a message)."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import outcomes

from roboagent_study.evaluation.policy_loader import PolicySpec
from roboagent_study.evaluation.results import read_rows
from roboagent_study.evaluation.runner import evaluate
from roboagent_study.evaluation.stand_ins import HoldPolicy

REPO = Path(__file__).resolve().parents[2]
HOLD = PolicySpec("hold", None, run="hold")


class Killed:
    """Holds still; the process dies (KeyboardInterrupt) at the ``at``-th episode it starts."""

    method, run, batched, checkpoint, weights = "hold", "hold", False, None, None

    def __init__(self, at: int):
        self.at = at

    def build(self):
        at = self.at

        class Dying(HoldPolicy):
            resets = 0

            def reset(self):
                Dying.resets += 1
                if Dying.resets == at:
                    raise KeyboardInterrupt
                super().reset()

        return Dying()


def test_a_killed_evaluation_continues_and_another_setting_starts_over(tmp_path, tiny_config):
    cfg = tiny_config(episodes=2, horizon=3)          # 2 tasks x 2 episodes
    straight = evaluate(cfg, HOLD, tmp_path / "straight").rows
    out = tmp_path / "stage"
    with pytest.raises(KeyboardInterrupt):
        evaluate(cfg, Killed(at=3), out, restart_changed=True)
    assert len(read_rows(out / "episodes.csv")) == 2   # the finished episodes were kept
    said = []
    again = evaluate(cfg, HOLD, out, restart_changed=True, log=said.append)
    assert again.skipped == 2 and len(again.new_rows) == 2 and outcomes(again.rows) == outcomes(straight)
    assert any("continuing the evaluation there" in m for m in said)
    # another config: the earlier rows go (not a stale half), with a message
    said.clear()
    fewer = evaluate(tiny_config(episodes=1, horizon=3), HOLD, out, restart_changed=True, log=said.append)
    assert fewer.skipped == 0 and len(fewer.rows) == 2
    assert any("differs in identity.config.episodes); deleting them and starting over" in m for m in said)
    # other weights behind the same checkpoint path (the run was trained again): starts over too
    said.clear()
    retrained = PolicySpec("hold", None, run="hold", weights="0" * 64)
    assert evaluate(tiny_config(episodes=1, horizon=3), retrained, out, restart_changed=True,
                    log=said.append).skipped == 0
    assert any("differs in weights" in m for m in said)
    # without restart_changed (by hand) a folder of other weights is refused, as before
    with pytest.raises(ValueError, match="holds rows evaluated with other settings"):
        evaluate(tiny_config(episodes=1, horizon=3), HOLD, out)
    config = json.loads((out / "eval_config.json").read_text())
    assert set(config["identity"]) == {"config", "code"} and "workers" not in config["identity"]["config"]


def test_a_killed_evaluate_command_continues_with_progress_lines(tmp_path):
    out = tmp_path / "results" / "evaluation" / "hold_l1"
    env = {**os.environ, "PYTHONPATH": str(REPO / "src"), "PYTHONDONTWRITEBYTECODE": "1"}
    cmd = [sys.executable, "-m", "roboagent_study.cli", "evaluate", "--method", "hold", "--level", "L1",
           "--tasks", "slide_open_drawer", "plunge_toaster", "pick_butter_drawer", "--episodes", "4",
           "--horizon", "4", "--image-size", "48", "84", "--workers", "1", "--videos", "0", "--out", str(out),
           "--params", str(tmp_path / "none.yaml"), "--continue"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None and len(read_rows(out / "episodes.csv")) < 2:
        time.sleep(0.05)
    if proc.poll() is not None:
        pytest.skip("the evaluation finished before it could be killed (a very fast machine)")
    proc.kill()
    proc.wait()
    kept = len(read_rows(out / "episodes.csv"))
    assert 2 <= kept < 12
    again = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr[-3000:]
    assert "continuing the evaluation there" in again.stderr
    assert f"12 episodes planned, {kept} already in" in again.stderr
    lines = [x for x in again.stderr.splitlines() if x.startswith("evaluate hold_l1: ")]
    assert lines[-1].startswith("evaluate hold_l1: 12/12 episodes (100%)") and lines[-1].endswith("done")
    rows = read_rows(out / "episodes.csv")
    assert len(rows) == 12 and len({(r["task"], r["episode"]) for r in rows}) == 12
