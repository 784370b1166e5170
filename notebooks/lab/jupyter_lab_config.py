# JupyterLab for the study (`make lab`): the jupytext scripts of notebooks/ open as notebooks, and
# kernels start at the repository root, where the notebooks' relative paths (params.yaml,
# results/) point, as they do when papermill runs them from the pipeline.
from pathlib import Path

from jupyter_server.services.kernels.kernelmanager import AsyncMappingKernelManager

REPO = Path(__file__).resolve().parents[2]


class RepoRootKernelManager(AsyncMappingKernelManager):
    def cwd_for_path(self, path, **kwargs):
        return str(REPO)


c = get_config()  # noqa: F821 (defined by Jupyter when it loads this file)
c.ServerApp.root_dir = str(REPO)
c.ServerApp.kernel_manager_class = RepoRootKernelManager
c.ServerApp.open_browser = False
c.LabServerApp.app_settings_dir = str(Path(__file__).parent)  # overrides.json: .py opens as a notebook
c.LabApp.default_url = "/lab/tree/notebooks"
c.ServerApp.allow_root = True  # containers and CI run as root
