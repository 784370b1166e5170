"""Running the study's notebooks with papermill (``roboagent-study notebook NAME -p key value``).

Notebooks are kept in git as jupytext percent scripts (``notebooks/NN_name.py``); running one
converts it to a notebook, executes it with papermill (parameters injected after the cell
tagged ``parameters``) and writes the executed copy under ``build/notebooks/`` (a pipeline
output, never a source).
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path


def run_notebook(name: str, parameters: dict | None = None, notebooks_dir: str = "notebooks",
                 out_dir: str = "build/notebooks", kernel: str = "python3") -> Path:
    import jupytext
    import papermill

    src = Path(notebooks_dir) / (name if name.endswith(".py") else f"{name}.py")
    if not src.exists():
        available = sorted(p.stem for p in Path(notebooks_dir).glob("*.py"))
        raise FileNotFoundError(f"no notebook {src}; available: {available}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    nb = jupytext.read(src)
    nb.metadata["kernelspec"] = {"name": kernel, "display_name": "Python 3", "language": "python"}
    source = out / f".{src.stem}.source.ipynb"
    jupytext.write(nb, source)
    executed = out / f"{src.stem}.ipynb"
    tmp = out / f".{src.stem}.running.ipynb"
    try:
        papermill.execute_notebook(str(source), str(tmp), parameters=parameters or {}, kernel_name=kernel,
                                   cwd=os.getcwd(), progress_bar=False)
        os.replace(tmp, executed)
    finally:
        source.unlink(missing_ok=True)
        tmp.unlink(missing_ok=True)
    return executed


def _parse_value(text: str):
    import yaml

    return yaml.safe_load(text)


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("notebook", help="execute a study notebook with papermill")
    p.add_argument("name", help="notebook name, e.g. 01_dataset")
    p.add_argument("-p", "--parameter", nargs=2, action="append", default=[], metavar=("KEY", "VALUE"),
                   help="notebook parameter (value parsed as YAML)")
    p.set_defaults(handler=_notebook)


def _notebook(args) -> int:
    params = {k: _parse_value(v) for k, v in args.parameter}
    print(run_notebook(args.name, params))
    return 0
