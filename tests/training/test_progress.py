"""Progress lines: one every few seconds (the first and the last always), the same in the stage's log."""

import io

import pytest

from roboagent_study.training.progress import ProgressLine, format_duration
from roboagent_study.training.trainer import TRAIN_LOG, Trainer


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_a_line_every_few_seconds_with_speed_and_time_left(tmp_path):
    clock, out = Clock(), io.StringIO()
    line = ProgressLine("train mt_act", 60_000, "samples", every_s=15, stream=out, log_path=tmp_path / "log",
                        clock=clock)
    line.start(0)
    clock.t = 1.0
    assert line.update(100, "loss 0.500")             # the first update prints
    clock.t = 10.0
    assert not line.update(1_000)                      # 9 s later: not yet
    clock.t = 126.3
    assert line.update(12_000, "loss 0.312")
    line.close(60_000, "best 0.2")
    lines = out.getvalue().splitlines()
    assert lines[1] == "train mt_act: 12,000/60,000 samples (20%), loss 0.312, 95.0 samples/s, ~8 min left"
    assert lines[-1].startswith("train mt_act: 60,000/60,000 samples (100%), best 0.2") and lines[-1].endswith("done")
    assert len(lines) == 3 and (tmp_path / "log").read_text().splitlines() == lines   # the same in the log
    assert [format_duration(s) for s in (40, 8 * 60, 2.5 * 3600)] == ["~40 s", "~8 min", "~2.5 h"]


def test_a_resumed_call_counts_its_own_speed_and_a_time_budget_caps_the_estimate():
    clock, out = Clock(), io.StringIO()
    line = ProgressLine("evaluate mt_act", 690, "episodes", stream=out, rate="min", clock=clock)
    line.start(90)                      # 90 episodes were done before this call
    clock.t = 60.0
    line.update(190)
    assert out.getvalue().strip() == "evaluate mt_act: 190/690 episodes (28%), 100.0 episodes/min, ~5 min left"
    capped = ProgressLine("train x", 1000, "samples", stream=io.StringIO(), clock=clock)
    clock.t = 70.0                      # 10 s after start: 1 sample/s would need 900 s, the budget has 30 left
    assert capped.line(100, left_s=30.0) .endswith("~30 s left")
    with pytest.raises(ValueError, match="every_s must be > 0"):
        ProgressLine("x", 1, "samples", every_s=0)


def test_the_trainer_prints_progress_lines_and_keeps_them_in_train_log(make_tiny_policy, datasets,
                                                                       tiny_trainer_config, tmp_path, capsys):
    train, val = datasets
    cfg = tiny_trainer_config(epochs=2, progress=True, progress_every_s=3600)
    Trainer(make_tiny_policy(), train, val, cfg, tmp_path / "mt_act_x").fit()
    err = capsys.readouterr().err.splitlines()
    lines = [x for x in err if x.startswith("train mt_act_x (mt_act): ")]
    assert len(lines) == 2                                  # the first step and the end (the hour never passes)
    assert lines[0].startswith("train mt_act_x (mt_act): 4/20 samples (20%), loss ")
    assert lines[1].startswith("train mt_act_x (mt_act): 20/20 samples (100%), best ") and "stopped by epochs" in lines[1]
    assert (tmp_path / "mt_act_x" / TRAIN_LOG).read_text().splitlines() == lines
