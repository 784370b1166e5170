"""roboagent_study: a MuJoCo reproduction of the RoboAgent (MT-ACT) study."""

import os as _os

# Offscreen rendering on the CPU through Mesa's EGL unless the user chose otherwise.
_os.environ.setdefault("MUJOCO_GL", "egl")
if _os.environ["MUJOCO_GL"] == "egl":
    _os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
# Mesa's llvmpipe renders in the calling thread: the study's processes already fill the cores,
# and its own render threads only add hand-offs (19.5 vs 24.3 ms per 4-camera frame measured).
_os.environ.setdefault("LP_NUM_THREADS", "0")

__version__ = "0.1.0"


def _register() -> None:
    import gymnasium

    if "roboagent_study/RoboPenKitchen-v0" not in gymnasium.registry:
        gymnasium.register("roboagent_study/RoboPenKitchen-v0",
                           entry_point="roboagent_study.sim.env:RoboPenKitchenEnv")


_register()
