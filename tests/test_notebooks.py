"""The notebook runner (``roboagent_study.notebooks``): the committed copy (scrubbed of this machine's
paths and timings, images downsized to its cap) and the scratch run by hand where a stage's inputs are
missing, on small synthetic notebooks and a tiny DVC project."""

import base64
import io
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import nbformat
import numpy as np
import pytest
from PIL import Image

from roboagent_study import notebooks

REPO = Path(__file__).resolve().parents[1]


def _png(width: int, height: int, seed: int = 0) -> bytes:
    buf = io.BytesIO()
    Image.fromarray(np.random.default_rng(seed).integers(0, 255, (height, width, 3), dtype=np.uint8)).save(buf, "PNG")
    return buf.getvalue()


def _gif(width: int, height: int, frames: int = 6) -> bytes:
    rng = np.random.default_rng(1)
    imgs = [Image.fromarray(rng.integers(0, 255, (height, width, 3), dtype=np.uint8)) for _ in range(frames)]
    buf = io.BytesIO()
    imgs[0].save(buf, "GIF", save_all=True, append_images=imgs[1:], duration=200, loop=0)
    return buf.getvalue()


def _image_output(mime: str, data: bytes):
    return nbformat.v4.new_output("display_data", data={mime: base64.b64encode(data).decode(), "text/plain": "<img>"})


def _notebook(*outputs, metadata=None):
    nb = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell("show()", execution_count=1)
    cell.outputs = list(outputs)
    cell.metadata.update(metadata or {})
    nb.cells = [nbformat.v4.new_markdown_cell("# title"), cell]
    return nb


def test_the_caps_split_over_the_notebooks():
    assert notebooks.max_notebook_bytes(1) == notebooks.MAX_NOTEBOOK_BYTES == 3_000_000
    assert notebooks.max_notebook_bytes(7) * 7 <= notebooks.MAX_TOTAL_BYTES == 15_000_000
    with pytest.raises(ValueError, match="count must be >= 1, got 0"):
        notebooks.max_notebook_bytes(0)


def test_images_are_downsized_until_the_notebook_fits_and_stay_images():
    nb = _notebook(_image_output("image/png", _png(900, 600)), _image_output("image/gif", _gif(400, 300)))
    before = len(nbformat.writes(nb))
    scale = notebooks.fit_images(nb, before // 3)
    assert scale < 1 and len(nbformat.writes(nb).encode()) <= before // 3
    png, gif = (Image.open(io.BytesIO(base64.b64decode(o["data"][m]))) for o, m in
                zip(nb.cells[1].outputs, ("image/png", "image/gif")))
    assert png.format == "PNG" and png.width == round(900 * scale)
    assert gif.format == "GIF" and gif.n_frames == 6 and gif.width == round(400 * scale)   # still animated
    small = _notebook(_image_output("image/png", _png(40, 30)))
    assert notebooks.fit_images(small, 10**6) == 1.0   # under the cap: left as it is
    with pytest.raises(ValueError, match=r"over its cap of 100 bytes"):
        notebooks.fit_images(_notebook(_image_output("image/png", _png(300, 200))), 100)


def test_a_path_under_this_machines_own_top_folder_is_found(monkeypatch):
    # a checkout (and its virtual environment) under a folder no list names, as CI keeps it under /check;
    # a made-up name, so that the folder this test itself runs in (CI's /check) does not find it anyway
    monkeypatch.setattr(sys, "prefix", "/ckout7/work/main/.venv")
    text = "/ckout7/work/main/.venv/lib/python3.11/site-packages/torch/x.py:1: UserWarning: x\n"
    nb = _notebook(nbformat.v4.new_output("stream", name="stderr", text=text))
    assert notebooks.absolute_paths(nb) == ["cell 1: /ckout7/work"]
    monkeypatch.setattr(sys, "prefix", "/usr")
    assert notebooks.absolute_paths(nb) == []


def test_the_committed_copy_holds_no_path_of_the_machine_and_no_timing(tmp_path):
    root = tmp_path / "repo"
    here = str(root.resolve())
    site_file = f"{sys.prefix}/lib/python3.11/site-packages/torch/nn/modules/module.py"
    nb = _notebook(nbformat.v4.new_output("stream", name="stderr", text=f"{site_file}:12: UserWarning: x\n"),
                   nbformat.v4.new_output("execute_result", data={"text/plain": f"'{here}/results/REPORT.md'"},
                                          execution_count=1),
                   nbformat.v4.new_output("display_data", data={"text/markdown": f"see `{Path.home()}/notes`"}),
                   metadata={"execution": {"iopub.execute_input": "2024-01-01T00:00:00"},
                             "papermill": {"duration": 1.5, "status": "completed"}})
    nb.metadata["papermill"] = {"parameters": {"scale": "smoke"}, "start_time": "2024", "duration": 3.0,
                                "input_path": f"{here}/build/notebooks/.x.source.ipynb"}
    assert len(notebooks.absolute_paths(nb)) >= 3
    executed = tmp_path / "executed.ipynb"
    nbformat.write(nb, str(executed))
    dest = notebooks.committed_copy(executed, tmp_path / "results" / "notebooks" / "x.ipynb", 10**6, roots=[root])
    copy = nbformat.read(str(dest), as_version=4)
    assert notebooks.absolute_paths(copy) == []
    outs = copy.cells[1].outputs
    assert outs[0]["text"] == "<site-packages>/torch/nn/modules/module.py:12: UserWarning: x\n"
    assert outs[1]["data"]["text/plain"] == "'./results/REPORT.md'" and outs[2]["data"]["text/markdown"] == "see `~/notes`"
    assert copy.metadata["papermill"] == {"parameters": {"scale": "smoke"}}
    assert "execution" not in copy.cells[1].metadata and "papermill" not in copy.cells[1].metadata
    again = notebooks.committed_copy(executed, tmp_path / "again.ipynb", 10**6, roots=[root])
    assert again.read_bytes() == dest.read_bytes()   # a function of the executed notebook
    nbformat.write(_notebook(nbformat.v4.new_output("stream", name="stdout", text="/srv/data/x.h5\n")), str(executed))
    with pytest.raises(ValueError, match=r"absolute paths of this machine.*/srv/data"):
        notebooks.committed_copy(executed, tmp_path / "refused.ipynb", 10**6)
    assert not (tmp_path / "refused.ipynb").exists()


# --- a tiny DVC project: a notebook stage reading a folder another stage writes into ----------
NOTEBOOK = '''# %% tags=["parameters"]
label = "x"

# %%
from pathlib import Path

import numpy as np
from IPython.display import Image, display
from PIL import Image as PILImage

kept = sorted(Path("results/evaluation/a/videos").glob("*.txt"))
Path("results/figures").mkdir(parents=True, exist_ok=True)
for old in Path("results/figures").glob("*.txt"):
    old.unlink()   # like the evaluation notebook's keep_videos: what it does not write now goes
Path("results/figures/kept.txt").write_text(f"{label}: {len(kept)} recorded\\n")
PILImage.fromarray(np.zeros((20, 30, 3), np.uint8)).save("results/figures/strip.png")
display(Image(filename="results/figures/strip.png"))
print(Path("results/figures/kept.txt").resolve())
'''
DVC_YAML = '''stages:
  evaluate:
    cmd: mkdir -p results/evaluation/a/videos && echo v > results/evaluation/a/videos/L1.txt
    outs: [results/evaluation/a/videos]
  report_x:
    cmd: roboagent-study notebook 09_x
    deps: [results/evaluation, notebooks/09_x.py]
    outs:
      - results/figures/kept.txt: {cache: false}
      - results/notebooks/09_x.ipynb: {cache: false}
'''


@pytest.fixture
def project(tmp_path, monkeypatch):
    pytest.importorskip("dvc")
    root = tmp_path / "repo"
    (root / "notebooks").mkdir(parents=True)
    (root / "notebooks" / "09_x.py").write_text(NOTEBOOK)
    (root / "dvc.yaml").write_text(DVC_YAML)
    (root / ".gitignore").write_text("/build/\n/results/evaluation/*/videos/\n")
    (root / "results" / "evaluation" / "a").mkdir(parents=True)
    (root / "results" / "evaluation" / "a" / "episodes.csv").write_text("success\n1\n")
    (root / "results" / "figures").mkdir()
    (root / "results" / "figures" / "kept.txt").write_text("x: 1 recorded\n")   # what the full run wrote
    (root / "results" / "figures" / "old.txt").write_text("kept\n")
    env = {**os.environ, "PATH": os.pathsep.join([os.path.dirname(sys.executable), os.environ.get("PATH", "")])}
    for cmd in (["git", "init", "-q"], ["git", "config", "user.name", "t"], ["git", "config", "user.email", "t@x"],
                [sys.executable, "-m", "dvc", "init", "-q"], ["git", "add", "-A"], ["git", "commit", "-qm", "c"]):
        subprocess.run(cmd, cwd=root, env=env, check=True, capture_output=True)
    monkeypatch.chdir(root)
    monkeypatch.delenv("DVC_STAGE", raising=False)
    return root


def _git_status(root: Path) -> str:
    return subprocess.run(["git", "status", "--porcelain"], cwd=root, capture_output=True, text=True,
                          check=True).stdout


def test_the_inputs_a_stage_lacks_include_other_stages_outputs_inside_its_dep_folders(project, monkeypatch):
    assert notebooks.stage_inputs("09_x", project) == ("report_x", ["results/evaluation/a/videos"])
    where = notebooks.workdir("09_x", project)
    assert where.scratch and where.path == project / "build" / "scratch" / "09_x" and where.stage == "report_x"
    assert (where.path / "results" / "figures" / "old.txt").read_text() == "kept\n"   # a copy of results/
    assert (where.path / "notebooks").is_symlink() and not (where.path / "dvc.yaml").exists()
    assert (where.path / "notebooks" / "09_x.py").read_text() == NOTEBOOK
    assert "`results/evaluation/a/videos`" in where.note("09_x") and "dvc repro report_x" in where.note("09_x")
    monkeypatch.setenv("DVC_STAGE", "report_x")
    assert notebooks.workdir("09_x", project) == notebooks.Workdir(project)   # DVC ran it: in place
    monkeypatch.delenv("DVC_STAGE")
    (project / "results" / "evaluation" / "a" / "videos").mkdir()
    assert notebooks.workdir("09_x", project) == notebooks.Workdir(project, "report_x")
    # every input here, but settings other than the stage's: a scratch run too
    where = notebooks.workdir("09_x", project, {"label": "y"})
    assert where.scratch and where.changed == ("label='y'",) and "settings other than the stage's" in where.note("09_x")
    monkeypatch.setenv("ROBOAGENT_SCALE", "smoke")
    assert notebooks.workdir("09_x", project).changed == ("$ROBOAGENT_SCALE=smoke",)
    monkeypatch.delenv("ROBOAGENT_SCALE")
    with pytest.raises(ValueError, match="0 stages of .* run notebook '10_y'"):
        notebooks.stage_inputs("10_y", project)
    assert notebooks.stage_inputs("09_x", project / "notebooks") == (None, [])   # no DVC project there


@pytest.mark.slow  # starts a kernel twice (about 20 s)
def test_a_run_by_hand_without_the_inputs_writes_to_scratch_and_says_so(project):
    executed = notebooks.run_notebook("09_x", {"label": "scratch"})
    scratch = project / "build" / "scratch" / "09_x"
    assert executed.resolve() == scratch / "build" / "notebooks" / "09_x.ipynb"
    assert _git_status(project) == "", "a run by hand changed committed files"
    assert (project / "results" / "figures" / "kept.txt").read_text() == "x: 1 recorded\n"
    assert (scratch / "results" / "figures" / "kept.txt").read_text() == "scratch: 0 recorded\n"
    committed = nbformat.read(str(scratch / "results" / "notebooks" / "09_x.ipynb"), as_version=4)
    first = committed.cells[0]
    assert notebooks.SCRATCH_TAG in first.metadata["tags"]
    assert "A scratch run" in first.outputs[0]["data"]["text/markdown"]
    assert "results/evaluation/a/videos" in first.outputs[0]["data"]["text/markdown"]
    assert notebooks.absolute_paths(committed) == []
    printed = [o["text"] for c in committed.cells for o in c.get("outputs", []) if o.get("name") == "stdout"]
    assert printed == ["./results/figures/kept.txt\n"], printed   # relative to where it ran, as under DVC
    assert sum("image/png" in o.get("data", {}) for c in committed.cells for o in c.get("outputs", [])) == 1

    (project / "results" / "evaluation" / "a" / "videos").mkdir()
    (project / "results" / "evaluation" / "a" / "videos" / "L1.txt").write_text("v\n")
    executed = notebooks.run_notebook("09_x")   # every input here: in place, as the stage would
    assert executed.resolve() == project / "build" / "notebooks" / "09_x.ipynb"
    assert (project / "results" / "figures" / "kept.txt").read_text() == "x: 1 recorded\n"
    committed = json.loads((project / "results" / "notebooks" / "09_x.ipynb").read_text())
    assert not [c for c in committed["cells"] if notebooks.SCRATCH_TAG in c["metadata"].get("tags", [])]
    assert all(c["execution_count"] for c in committed["cells"] if c["cell_type"] == "code")


def test_a_failing_notebook_leaves_no_committed_copy(tmp_path, monkeypatch):
    pytest.importorskip("papermill")
    (tmp_path / "notebooks").mkdir()
    (tmp_path / "notebooks" / "01_fail.py").write_text(textwrap.dedent('''\
        # %%
        raise RuntimeError("no data set")
        '''))
    monkeypatch.chdir(tmp_path)
    with pytest.raises(Exception, match="no data set"):
        notebooks.run_notebook("01_fail")
    assert not (tmp_path / "results" / "notebooks" / "01_fail.ipynb").exists()
    assert not list((tmp_path / "build" / "notebooks").glob("*.ipynb"))


def test_make_labs_kernels_start_where_the_runner_would_run(project):
    scratch = project / "build" / "scratch" / "09_x"
    assert notebooks.kernel_cwd("notebooks/09_x.py", project) == scratch   # an input is missing here
    assert notebooks.kernel_cwd("notebooks/executed/09_x.ipynb", project) == scratch
    assert notebooks.kernel_cwd("notes/untitled.ipynb", project) == project
    assert notebooks.kernel_cwd("", project) == project
    (project / "results" / "evaluation" / "a" / "videos").mkdir()
    assert notebooks.kernel_cwd("notebooks/09_x.py", project) == project
