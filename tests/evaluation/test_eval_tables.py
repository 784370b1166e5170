"""Tables and figures from saved rows only."""

from matplotlib.figure import Figure
from test_metrics import _row

from roboagent_study.analysis import eval_tables
from roboagent_study.evaluation import metrics
from roboagent_study.evaluation.results import write_rows_atomic


def test_tables_and_figures_from_saved_rows(tmp_path):
    rows = [_row(success=i % 2, episode=i, condition=c, level=lv) for i in range(4)
            for c in ("none", "blocked_1") for lv in ("L1", "L2")]
    rows += [_row(task="", kind="activity", activity="stow_bowl", success=0, tasks_completed=2, n_tasks=4)]
    write_rows_atomic(tmp_path / "r" / "episodes.csv", rows)
    df = eval_tables.load_episodes(tmp_path / "r")
    paths = eval_tables.write_tables(df, tmp_path / "tables")
    assert set(paths) == set(eval_tables.TABLES) and all(p.stat().st_size > 0 for p in paths.values())
    figs = [eval_tables.fig_success_by_level(metrics.method_table(df)),
            eval_tables.fig_success_by_condition(metrics.condition_table(df)),
            eval_tables.fig_activity_progress(metrics.activity_progress_table(df)),
            eval_tables.fig_time_split(metrics.timing_summary(rows, wall_s=10.0))]   # in memory: the files hold no time
    assert all(isinstance(f, Figure) for f in figs)
    bars = figs[0].axes[0].patches
    assert [round(b.get_height()) for b in bars] == [50, 50]  # L1, L2: 2 of 4 each
