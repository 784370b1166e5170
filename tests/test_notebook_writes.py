"""Notebooks write files only through the library's atomic writers (``analysis.figures``'s
``save_figure`` / ``save_table``, ``data.files``' ``write_json_atomic``, ...): a stage killed
mid-write never leaves half a file for the next stage to read, and JSON is one layout (sorted keys)."""

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((REPO / "notebooks").glob("*.py"))
#: calls that write a file in place (not atomically)
DIRECT_WRITES = {"write_text", "write_bytes", "open", "dump", "to_csv", "to_json", "savefig", "save", "savez",
                 "savez_compressed", "to_markdown"}


def _direct_writes(source: str) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""
            if name in DIRECT_WRITES:
                found.append(f"line {node.lineno}: {name}(...)")
    return found


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_writes_only_through_the_atomic_writers(notebook):
    assert _direct_writes(notebook.read_text()) == []


def test_the_check_sees_a_direct_write():
    assert _direct_writes('(results / "rows.json").write_text(json.dumps(rows))\nprint(1)') == [
        "line 1: write_text(...)"]
