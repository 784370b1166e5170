"""Where the paper's reference facts live (``shared/reference`` beside the repository).

Found through ``$ROBOAGENT_REFERENCE``, else ``../shared/reference`` next to the repository this
package was installed from, else next to the current directory.
"""

from __future__ import annotations

import os
from pathlib import Path

import yaml


def reference_dir() -> Path:
    candidates = []
    if os.environ.get("ROBOAGENT_REFERENCE"):
        candidates.append(Path(os.environ["ROBOAGENT_REFERENCE"]))
    repo = Path(__file__).resolve().parents[2]
    candidates += [repo.parent / "shared" / "reference", Path.cwd().parent / "shared" / "reference"]
    for c in candidates:
        if (c / "paper_numbers.yaml").exists():
            return c
    raise FileNotFoundError(
        "the paper's reference facts (paper_numbers.yaml) were not found; set ROBOAGENT_REFERENCE to the "
        f"folder holding them (looked in {[str(c) for c in candidates]})")


def paper_numbers() -> dict:
    return yaml.safe_load((reference_dir() / "paper_numbers.yaml").read_text())
