# JupyterLab for the study (`make lab`): the jupytext scripts of notebooks/ open as notebooks, their
# executed copies (results/notebooks, linked as notebooks/executed) beside them, and kernels start at
# the repository root, where the notebooks' relative paths (params.yaml, results/) point, as they do
# when papermill runs them from the pipeline. Exploring never destroys: a study notebook whose stage
# lacks some of its inputs here (a fresh clone: no data sets, runs or recorded rollouts) gets its
# kernel in a scratch copy, build/scratch/NN_name/ (roboagent_study.notebooks.kernel_cwd), and the
# committed results/ refuse to be saved over from the browser.
from pathlib import Path

from jupyter_server.services.contents.largefilemanager import AsyncLargeFileManager
from jupyter_server.services.kernels.kernelmanager import AsyncMappingKernelManager
from tornado.web import HTTPError

from roboagent_study.notebooks import kernel_cwd

REPO = Path(__file__).resolve().parents[2]
#: Pipeline outputs kept in git: `dvc repro` writes them, the browser does not.
COMMITTED = ("results/", "notebooks/executed/")


class StudyContentsManager(AsyncLargeFileManager):
    async def get_kernel_path(self, path, model=None):
        return path   # the document itself, so that the kernel manager knows which notebook it runs

    async def save(self, model, path=""):
        if path.strip("/").startswith(COMMITTED):
            raise HTTPError(403, f"{path} is a pipeline output kept in git (dvc repro writes it); "
                                 "save a copy under build/ instead")
        return await super().save(model, path)


class RepoRootKernelManager(AsyncMappingKernelManager):
    def cwd_for_path(self, path, **kwargs):
        return str(kernel_cwd(path or "", REPO))


c = get_config()  # noqa: F821 (defined by Jupyter when it loads this file)
c.ServerApp.root_dir = str(REPO)
c.ServerApp.contents_manager_class = StudyContentsManager   # jupytext derives its own from it
c.ServerApp.kernel_manager_class = RepoRootKernelManager
c.ServerApp.open_browser = False
c.LabServerApp.app_settings_dir = str(Path(__file__).parent)  # overrides.json: .py opens as a notebook
c.LabApp.default_url = "/lab/tree/notebooks"
c.ServerApp.allow_root = True  # containers and CI run as root
