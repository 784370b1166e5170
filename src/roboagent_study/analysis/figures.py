"""Writing and showing the study's figures and tables: the one place notebooks save them from.

Files are written atomically (a temporary file renamed into place), so an interrupted stage
never leaves half a figure, and without a creation date or software version (``FIGURE_METADATA``),
so the same table gives the same bytes and an identical re-run changes nothing in git. ``show_figure`` / ``show_markdown`` put a saved figure and a
paragraph into an executed notebook (``image/png`` and ``text/markdown`` outputs).
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


#: Metadata each format would otherwise stamp in: the PDF's creation date (it changes every run) and
#: the producing software's version (it changes the bytes of an unchanged figure on an upgrade).
FIGURE_METADATA = {
    "png": {"Software": None},
    "pdf": {"CreationDate": None, "Creator": None, "Producer": None},
}


def save_figure(fig, path_without_suffix: str | Path, formats=("png", "pdf")) -> list[Path]:
    """Write ``fig`` as PNG and PDF (atomically: temp file then rename; no date or version in
    the file, ``FIGURE_METADATA``); the paths, PNG first."""
    out = []
    base = Path(path_without_suffix)
    base.parent.mkdir(parents=True, exist_ok=True)
    for fmt in formats:
        final = base.with_suffix(f".{fmt}")
        tmp = final.with_name(f".{final.name}.tmp")
        fig.savefig(tmp, format=fmt, dpi=150, bbox_inches="tight", metadata=FIGURE_METADATA.get(fmt))
        os.replace(tmp, final)
        out.append(final)
    plt.close(fig)
    return out


def save_table(df: pd.DataFrame, path_without_suffix: str | Path) -> list[Path]:
    """Write a table as CSV and Markdown (atomically)."""
    base = Path(path_without_suffix)
    base.parent.mkdir(parents=True, exist_ok=True)
    out = []
    for suffix, text in ((".csv", df.to_csv(index=False)), (".md", df.to_markdown(index=False))):
        final = base.with_suffix(suffix)
        tmp = final.with_name(f".{final.name}.tmp")
        tmp.write_text(text)
        os.replace(tmp, final)
        out.append(final)
    return out


def paragraph(title: str, shows: str, paper: str, ours: str) -> str:
    """A figure's paragraph: what it shows, what the paper reported, what the simulation measured."""
    return f"**{title}.** {shows}\n\n*Paper:* {paper}\n\n*Simulation:* {ours}"


def show_figure(png: str | Path) -> None:
    """Display a saved PNG inline (the executed notebook keeps it as an ``image/png`` output)."""
    from IPython.display import Image, display

    display(Image(filename=str(png)))


def show_markdown(text: str) -> None:
    """Display a paragraph built from the data (a ``text/markdown`` output)."""
    from IPython.display import Markdown, display

    display(Markdown(text))


def save_and_show(fig, path_without_suffix: str | Path, caption: str | None = None) -> Path:
    """The caption (if any), then the figure, saved and shown; the PNG's path."""
    if caption:
        show_markdown(caption)
    png = save_figure(fig, path_without_suffix)[0]
    show_figure(png)
    return png
