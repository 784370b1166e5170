"""Saved figures carry no creation date or software version: an identical re-run writes the same bytes."""

from matplotlib.figure import Figure

from roboagent_study.analysis.figures import save_figure


def _figure() -> Figure:
    fig = Figure(figsize=(3, 2))
    fig.add_subplot().bar([0, 1], [40, 60], hatch="//")
    return fig


def test_a_figure_saved_at_another_time_has_the_same_bytes(tmp_path, monkeypatch):
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1000000000")   # matplotlib dates a PDF from this when set
    first = [p.read_bytes() for p in save_figure(_figure(), tmp_path / "a")]
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1700000000")
    again = [p.read_bytes() for p in save_figure(_figure(), tmp_path / "b")]
    assert first == again
    png, pdf = first
    assert png.startswith(b"\x89PNG") and pdf.startswith(b"%PDF")
    assert b"CreationDate" not in pdf and b"matplotlib" not in pdf and b"matplotlib" not in png
