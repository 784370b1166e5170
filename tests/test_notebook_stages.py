"""Every study notebook is one DVC stage, and every figure and table file is the out of one stage
(``analysis/outputs.py`` says which notebook writes it; ``dvc.yaml`` must agree)."""

import re
import subprocess
from collections import Counter
from pathlib import Path

import pytest
import yaml

from roboagent_study.analysis import study_figs
from roboagent_study.analysis.outputs import NOTEBOOK_OUTPUTS, VIDEOS, check_written, output_files

REPO = Path(__file__).resolve().parents[1]
NOTEBOOK_CMD = re.compile(r"roboagent-study notebook (\S+)")


def _stages() -> dict:
    return yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]


def _outs(stage: dict) -> dict[str, dict]:
    """out path -> its options."""
    items = [*stage.get("outs", []), *stage.get("metrics", [])]
    return {next(iter(o)) if isinstance(o, dict) else o: (next(iter(o.values())) if isinstance(o, dict) else {}) or {}
            for o in items}


def _notebook_stages() -> dict[str, str]:
    """notebook name -> the stage whose command runs it."""
    found = {}
    for name, stage in _stages().items():
        cmd = (stage.get("do") or stage).get("cmd", "")
        for nb in NOTEBOOK_CMD.findall(cmd):
            assert nb not in found, f"notebook {nb} is run by two stages: {found[nb]} and {name}"
            found[nb] = name
    return found


def test_every_notebook_is_exactly_one_stage():
    notebooks = sorted(p.stem for p in (REPO / "notebooks").glob("*.py"))
    stages = _notebook_stages()
    assert sorted(stages) == notebooks, f"notebooks without a stage / stages without a notebook: {stages}"
    assert [n[:2] for n in notebooks] == [f"{i:02d}" for i in range(1, len(notebooks) + 1)], \
        f"notebooks are numbered in the study's order: {notebooks}"
    for nb, stage in stages.items():
        users = [name for name, s in _stages().items() if f"notebooks/{nb}.py" in s.get("deps", [])]
        assert users == [stage], f"notebooks/{nb}.py is a dep of {users}, expected only {stage}"
        assert f"build/notebooks/{nb}.ipynb" in _outs(_stages()[stage]), f"{stage} does not output its executed copy"
    assert stages["07_report"] == "report", "the report stage keeps its name (tests and hooks know it)"


def test_each_notebook_stage_outputs_exactly_its_registered_files():
    stages = _notebook_stages()
    for nb in NOTEBOOK_OUTPUTS:
        outs = _outs(_stages()[stages[nb]])
        written = {p.as_posix() for p in output_files(nb)}
        listed = {o for o in outs if o.startswith(("results/figures/", "results/tables/"))}
        assert listed == written, f"{nb}: dvc.yaml outs differ from analysis/outputs.py: " \
                                  f"{sorted(listed ^ written)}"
        assert all(outs[o].get("cache") is False for o in written), f"{nb}: results are committed (cache: false)"


def test_no_file_is_written_by_two_stages():
    # a foreach stage's outs are per item (``${key}``): not comparable here
    outs = Counter(o for s in _stages().values() for o in _outs(s.get("do") or s) if "${" not in o)
    assert not [o for o, n in outs.items() if n > 1]
    paths = [Path(o) for o in outs]
    nested = [(a, b) for a in paths for b in paths if a != b and a in b.parents]
    assert not nested, f"an out inside another stage's out folder: {nested}"


def test_every_study_figure_is_drawn_by_one_notebook():
    registered = Counter(n for spec in NOTEBOOK_OUTPUTS.values() for n in spec["figures"])
    assert not [n for n, c in registered.items() if c > 1]
    assert set(study_figs.FIGURES) <= set(registered), set(study_figs.FIGURES) - set(registered)


def test_the_report_depends_on_every_figure_it_links():
    deps = set(_stages()["report"]["deps"])
    for nb, spec in NOTEBOOK_OUTPUTS.items():
        if nb != "07_report":
            missing = [n for n in spec["figures"] if f"results/figures/{n}.png" not in deps]
            assert not missing, f"the report links {nb}'s figures {missing} but does not depend on them"


def test_the_kept_videos_are_committed_and_the_rest_are_not():
    outs = _outs(_stages()[_notebook_stages()["04_evaluation"]])
    assert outs[f"results/{VIDEOS}"].get("cache") is False
    ignored = subprocess.run(["git", "check-ignore", "-q", f"results/{VIDEOS}/L1_x.gif"], cwd=REPO).returncode == 0
    assert not ignored, f"results/{VIDEOS} must not be git-ignored: its GIFs are committed"
    eval_videos = subprocess.run(["git", "check-ignore", "-q", "results/evaluation/mt_act/videos/L1/x.mp4"],
                                 cwd=REPO).returncode == 0
    assert eval_videos, "the evaluations' own videos stay in DVC's cache"


def test_check_written_names_what_a_notebook_forgot(tmp_path):
    files = output_files("05_ablations", tmp_path)
    for f in files[1:]:
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text("x")
    try:
        check_written("05_ablations", tmp_path)
    except FileNotFoundError as e:
        assert str(files[0]) in str(e)
    else:
        raise AssertionError("a missing figure passed check_written")
    files[0].write_text("x")
    assert check_written("05_ablations", tmp_path) == files


@pytest.mark.committed_results
def test_every_notebook_stage_commits_its_executed_copy():
    """The executed notebooks a fresh clone shows (``notebooks.committed_copy``): declared, in git, under the
    caps, every code cell run without an error, no path of the machine, figures inline.

    Until the notebook stages have been run since they declared these outs, the files are missing and this
    fails (on purpose: a declared, uncommitted copy is what a reader of a fresh clone would miss)."""
    import nbformat

    from roboagent_study.notebooks import COMMITTED_DIR, MAX_TOTAL_BYTES, absolute_paths, max_notebook_bytes

    stages = _notebook_stages()
    declared = {nb: f"{COMMITTED_DIR}/{nb}.ipynb" for nb in stages}
    for nb, path in declared.items():
        assert _outs(_stages()[stages[nb]]).get(path, {}).get("cache") is False, f"{stages[nb]} does not commit {path}"
        ignored = subprocess.run(["git", "check-ignore", "-q", path], cwd=REPO).returncode == 0
        assert not ignored, f"{path} is git-ignored"
    missing = sorted(p for p in declared.values() if not (REPO / p).is_file())
    assert not missing, f"declared in dvc.yaml but not committed: {missing} (the notebook stages write them: dvc repro)"
    cap, total = max_notebook_bytes(len(declared)), 0
    for nb, path in declared.items():
        size = (REPO / path).stat().st_size
        total += size
        assert size <= cap, f"{path}: {size} bytes, over its cap {cap}"
        book = nbformat.read(str(REPO / path), as_version=4)
        code = [c for c in book.cells if c.cell_type == "code"]
        assert code and all(c.execution_count for c in code), f"{path}: a code cell did not run"
        errors = [o for c in code for o in c.outputs if o.output_type == "error"]
        assert not errors, f"{path}: {errors[0]['ename']}: {errors[0]['evalue']}"
        assert absolute_paths(book) == [], f"{path}: {absolute_paths(book)[:3]}"
        assert any("image/png" in o.get("data", {}) for c in code for o in c.outputs), f"{path}: no figure inline"
    assert total <= MAX_TOTAL_BYTES
