"""roboagent_study: a MuJoCo reproduction of the RoboAgent (MT-ACT) study."""

import os as _os

# Offscreen rendering on the CPU through Mesa's EGL unless the user chose otherwise.
_os.environ.setdefault("MUJOCO_GL", "egl")
if _os.environ["MUJOCO_GL"] == "egl":
    _os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

__version__ = "0.1.0"
