"""The figures of notebooks 03-06 mark a stale evaluation's rows as the report's tables do: hatched
bars (a hollow point on a sweep, a dashed training curve) and labels ending "(stale)"; nothing is
marked when nothing is stale."""

from pathlib import Path

import matplotlib.text
import pandas as pd
import pytest

from roboagent_study.analysis import study_figs
from roboagent_study.analysis.training_figs import fig_training_curves

TABLES = Path(__file__).resolve().parents[2] / "results" / "tables"   # the committed study's tables
DRAWN = sorted(n for n in study_figs.FIGURES if n != "run_times")


def _hatched(fig) -> int:
    """Bars, points and legend handles drawn with the stale hatch."""
    return len(fig.findobj(lambda a: hasattr(a, "get_hatch") and a.get_hatch() == study_figs.STALE_HATCH))


def _texts(fig) -> list[str]:
    return [t.get_text() for t in fig.findobj(matplotlib.text.Text)]


def _table(name: str) -> pd.DataFrame:
    table = study_figs.FIGURES[name][1]
    df = pd.read_csv(TABLES / f"{table}.csv")
    if df.empty or "eval" not in df:
        pytest.skip(f"the committed {table}.csv has no rows")
    return df


@pytest.mark.parametrize("name", DRAWN)
def test_every_figure_marks_the_rows_of_a_stale_eval(name):
    table = _table(name)
    tables = {study_figs.FIGURES[name][1]: table}
    clean = study_figs.draw(name, tables)
    assert _hatched(clean) == 0 and not [t for t in _texts(clean) if study_figs.STALE in t]
    stale = sorted(set(table["eval"]))[:1]             # one eval of the table goes stale
    marked = study_figs.draw(name, tables, stale)
    assert _hatched(marked) > 0, f"{name}: no hatched bar for stale {stale}"
    assert [t for t in _texts(marked) if t.endswith(study_figs.STALE)], f"{name}: no label marked (stale)"
    assert study_figs.STALE_NOTE in _texts(marked)


def test_only_the_stale_evals_bars_are_hatched_and_a_read_back_label_marks_too():
    rows = [{"eval": e, "label": lab, "level": lv, "n": 10, "success_rate": 0.5, "ci_low": 0.2, "ci_high": 0.8}
            for e, lab in (("mt_act", "MT-ACT"), ("vil", "VIL")) for lv in ("L1", "L2")]
    table = pd.DataFrame(rows)
    fig = study_figs.fig_levels(table, stale=["vil"])
    bars = [p for p in fig.axes[0].patches]
    assert [p.get_hatch() for p in bars] == [None, None, study_figs.STALE_HATCH, study_figs.STALE_HATCH]
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["MT-ACT", "VIL (stale)"]
    # the table as the report writes it for a stale eval (ReportConfig.label): marked without being told
    read_back = table.assign(label=table["label"].where(table["eval"] != "vil", "VIL (stale)"))
    again = study_figs.fig_levels(read_back)
    assert [t.get_text() for t in again.legends[0].get_texts()] == ["MT-ACT", "VIL (stale)"]   # not "(stale) (stale)"
    assert [p.get_hatch() for p in again.axes[0].patches] == [None, None, study_figs.STALE_HATCH, study_figs.STALE_HATCH]


def test_a_stale_runs_training_curves_are_dashed_and_labelled():
    curve = pd.DataFrame({"step": [1, 2, 3], "samples": [8, 16, 24], "train_loss": [1.0, 0.5, 0.4],
                          "val_loss": [None, 0.6, None]})
    fig = fig_training_curves({"mt_act": curve, "vil": curve}, stale={"vil"})
    train_ax = fig.axes[0]
    assert [ln.get_linestyle() for ln in train_ax.get_lines()] == ["-", "--"]
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["mt_act", "vil (stale)"]
    assert [ln.get_linestyle() for ln in fig_training_curves({"vil": curve}).axes[0].get_lines()] == ["-"]
