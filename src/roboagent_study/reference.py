"""The paper's reference facts: the repository's ``reference/`` folder (see its README).

``$ROBOAGENT_REFERENCE`` overrides the folder. Otherwise the study's own ``reference/`` is used:
the one beside the ``params.yaml`` found upwards from the current directory (the folder DVC tracks
when a stage runs), else the one of the repository this package was imported from.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import yaml

ENV_VAR = "ROBOAGENT_REFERENCE"
FOLDER = "reference"
PAPER_NUMBERS = "paper_numbers.yaml"
RELEASED_EMBEDDINGS = "released_text_embeddings.json"
#: The repository this package's source lives in (``src/roboagent_study/reference.py``).
SOURCE_REPO = Path(__file__).resolve().parents[2]


def reference_dir() -> Path:
    """The folder holding ``paper_numbers.yaml``; FileNotFoundError naming where it looked."""
    override = os.environ.get(ENV_VAR)
    if override:
        path = Path(override)
        if not (path / PAPER_NUMBERS).is_file():
            raise FileNotFoundError(f"${ENV_VAR}={override!r} holds no {PAPER_NUMBERS}; "
                                    "point it at a folder like the repository's reference/")
        return path
    from roboagent_study.params import find_params_file

    candidates = []
    try:
        candidates.append(find_params_file().parent / FOLDER)
    except FileNotFoundError:
        pass
    candidates.append(SOURCE_REPO / FOLDER)
    for c in candidates:
        if (c / PAPER_NUMBERS).is_file():
            return c
    raise FileNotFoundError(f"the paper's reference facts ({PAPER_NUMBERS}) were not found in "
                            f"{[str(c) for c in candidates]}; run from the repository, or set ${ENV_VAR}")


def paper_numbers() -> dict:
    """``paper_numbers.yaml``: the paper's numbers and claims."""
    return yaml.safe_load((reference_dir() / PAPER_NUMBERS).read_text())


def released_embeddings() -> dict:
    """``released_text_embeddings.json``: ``instructions`` (38 sentences) and ``embeddings`` (38 x 384)."""
    return json.loads((reference_dir() / RELEASED_EMBEDDINGS).read_text())
