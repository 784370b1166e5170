"""Interactive exploration: `make lab`'s JupyterLab (notebooks/lab/jupyter_lab_config.py) serves the
jupytext scripts as notebooks, opens .py files as notebooks by default, shows the committed executed
notebooks beside them (notebooks/executed -> results/notebooks) with their figures, refuses to save over
the committed results, and runs a notebook through its kernel API at the smoke scale, from the
repository root as the pipeline does."""

import json
import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
import uuid
from pathlib import Path

import pytest

import roboagent_study

REPO = Path(__file__).resolve().parents[1]
TOKEN = uuid.uuid4().hex
pytestmark = pytest.mark.slow  # starts a server and a kernel, runs the report notebook (about a minute)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _get(url: str, data: dict | None = None) -> dict:
    req = urllib.request.Request(url, data=None if data is None else json.dumps(data).encode(),
                                 headers={"Authorization": f"token {TOKEN}"}, method="GET" if data is None else "POST")
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    root = tmp_path_factory.mktemp("lab_repo")
    for name in ("notebooks", "reference"):
        shutil.copytree(REPO / name, root / name, symlinks=True)
    if (REPO / "results" / "notebooks").is_dir():   # what a fresh clone holds (none before the stages ran)
        shutil.copytree(REPO / "results" / "notebooks", root / "results" / "notebooks")
    params = (REPO / "params.yaml").read_text()
    (root / "params.yaml").write_text(params.replace("\nscale: default", "\nscale: smoke", 1))
    port = _free_port()
    src = str(Path(roboagent_study.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]),
           "JUPYTER_RUNTIME_DIR": str(root / ".jupyter_runtime"), "JUPYTER_CONFIG_DIR": str(root / ".jupyter"),
           "MUJOCO_GL": "egl", "HF_HUB_OFFLINE": "1"}
    env.pop("DVC_STAGE", None)
    log = open(root / "lab.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "jupyterlab", f"--config={root}/notebooks/lab/jupyter_lab_config.py",
                             f"--port={port}", "--ServerApp.port_retries=0", f"--IdentityProvider.token={TOKEN}"],
                            cwd=root, env=env, stdout=log, stderr=subprocess.STDOUT)
    url = f"http://127.0.0.1:{port}"
    try:
        for _ in range(120):
            if proc.poll() is not None:
                break
            try:
                _get(f"{url}/api/status")
                break
            except OSError:
                time.sleep(0.5)
        assert proc.poll() is None, (root / "lab.log").read_text()[-3000:]
        yield url, root
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()


def test_jupytext_scripts_open_as_notebooks(lab):
    url, _ = lab
    model = _get(f"{url}/api/contents/notebooks/07_report.py?type=notebook&content=1")
    assert model["type"] == "notebook"
    cells = model["content"]["cells"]
    assert any("parameters" in c["metadata"].get("tags", []) for c in cells)
    settings = _get(f"{url}/lab/api/settings/@jupyterlab/docmanager-extension:plugin")
    assert settings["schema"]["properties"]["defaultViewers"]["default"].get("python") == "Jupytext Notebook"


@pytest.mark.committed_results
def test_the_executed_notebooks_open_beside_the_sources_with_their_figures(lab):
    url, _ = lab
    listing = {e["name"]: e for e in _get(f"{url}/api/contents/notebooks")["content"]}
    sources = sorted(n.removesuffix(".py") for n in listing if n[:2].isdigit() and n.endswith(".py"))
    assert len(sources) == 7 and "executed" in listing, sorted(listing)
    images = {}
    for name in sources:
        try:
            model = _get(f"{url}/api/contents/notebooks/executed/{name}.ipynb?type=notebook&content=1")
        except urllib.error.HTTPError as e:
            raise AssertionError(f"notebooks/executed/{name}.ipynb (results/notebooks) does not open: {e}; "
                                 "the notebook stages write it (dvc repro)") from e
        images[name] = sum(k.startswith("image/") for c in model["content"]["cells"] for o in c.get("outputs", [])
                           for k in o.get("data", {}))
    assert all(images.values()), f"image outputs per executed notebook: {images}"


def test_the_committed_results_are_not_saved_over_from_the_browser(lab):
    url, root = lab
    for path in ("results/notebooks/07_report.ipynb", "notebooks/executed/07_report.ipynb", "results/REPORT.md"):
        with pytest.raises(urllib.error.HTTPError) as refused:
            _put(f"{url}/api/contents/{path}", {"type": "file", "format": "text", "content": "overwritten"})
        assert refused.value.code == 403, path
    assert _put(f"{url}/api/contents/notes.md", {"type": "file", "format": "text", "content": "x"})  # elsewhere: saved
    assert (root / "notes.md").read_text() == "x"


def _put(url: str, data: dict) -> dict:
    req = urllib.request.Request(url, data=json.dumps(data).encode(), method="PUT",
                                 headers={"Authorization": f"token {TOKEN}", "Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.loads(r.read())


def _execute(ws, code: str) -> tuple[str, list[str]]:
    """Run ``code`` on the kernel's shell channel: the reply's status and any error text."""
    msg_id = uuid.uuid4().hex
    ws.send(json.dumps({"header": {"msg_id": msg_id, "msg_type": "execute_request", "username": "test",
                                   "session": uuid.uuid4().hex, "version": "5.3"},
                        "parent_header": {}, "metadata": {}, "channel": "shell",
                        "content": {"code": code, "silent": False, "store_history": False,
                                    "user_expressions": {}, "allow_stdin": False}}))
    status, errors, idle = None, [], False
    while status is None or not idle:
        msg = json.loads(ws.recv())
        if msg.get("parent_header", {}).get("msg_id") != msg_id:
            continue
        kind = msg["header"]["msg_type"]
        if kind == "error":
            errors.append("\n".join(msg["content"]["traceback"])[-2000:])
        elif kind == "execute_reply":
            status = msg["content"]["status"]
        elif kind == "status" and msg["content"]["execution_state"] == "idle":
            idle = True
    return status, errors


def test_report_notebook_runs_through_the_kernel_api_at_smoke_scale(lab):
    import websocket

    url, root = lab
    model = _get(f"{url}/api/contents/notebooks/07_report.py?type=notebook&content=1")
    session = _get(f"{url}/api/sessions", {"path": "notebooks/07_report.py", "type": "notebook", "name": "",
                                            "kernel": {"name": "python3"}})
    ws = websocket.create_connection(f"{url.replace('http', 'ws')}/api/kernels/{session['kernel']['id']}/channels"
                                     f"?token={TOKEN}", timeout=300)
    try:
        status, errors = _execute(ws, "import os; print(os.getcwd())")
        assert status == "ok", errors
        for cell in model["content"]["cells"]:
            if cell["cell_type"] != "code":
                continue
            source = cell["source"]
            if "parameters" in cell["metadata"].get("tags", []):
                source += '\nscale = "smoke"'  # as papermill injects it
            status, errors = _execute(ws, source)
            assert status == "ok", f"cell failed:\n{source}\n{errors}"
    finally:
        ws.close()
    summary = (root / "results" / "SUMMARY.md").read_text()
    assert "scale `smoke`" in summary
    assert (root / "results" / "REPORT.md").stat().st_size > 1000  # written at the repository root, not notebooks/
