"""Offscreen multi-camera rendering: RGB and depth of every camera from one render pass each.

``mujoco.Renderer`` renders once for RGB and again for depth; here one ``mjr_render`` per camera
fills both buffers and ``mjr_readPixels`` reads them together, halving the cost when depth is
wanted (the RoboSet layout stores depth).
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

from ..constants import CAMERAS

_EGL_HELP = (
    "offscreen rendering could not start (MUJOCO_GL={gl}): {err}. On Debian/Ubuntu install "
    "Mesa's EGL with `apt-get install libegl1 libgl1 libgles2 libegl-mesa0 libgl1-mesa-dri`, "
    "or set MUJOCO_GL=osmesa (package libosmesa6)."
)


def _gl_context(width: int, height: int):
    """A GL context for the backend MUJOCO_GL names (read now, not when mujoco was imported)."""
    backend = os.environ.setdefault("MUJOCO_GL", "egl").lower()
    if backend == "egl":
        os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
        from mujoco.egl import GLContext
    elif backend == "osmesa":
        os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
        from mujoco.osmesa import GLContext
    else:
        from mujoco import GLContext
    return GLContext(width, height)


class MultiCamRenderer:
    """Renders the named cameras of ``model`` at ``height`` x ``width``.

    ``render(data)`` returns ``{cam: (rgb uint8 (H, W, 3), depth float32 (H, W) metres or None)}``.
    """

    def __init__(self, model: mujoco.MjModel, height: int, width: int,
                 cameras: tuple[str, ...] = CAMERAS, depth: bool = True, max_geom: int = 2000):
        if height < 8 or width < 8:
            raise ValueError(f"image size must be at least 8x8, got {height}x{width}")
        self.model, self.height, self.width, self.depth = model, height, width, depth
        self.cameras = tuple(cameras)
        self._cam_ids = []
        for cam in self.cameras:
            cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, cam)
            if cid < 0:
                raise ValueError(f"unknown camera {cam!r}; the model has "
                                 f"{[model.camera(i).name for i in range(model.ncam)]}")
            self._cam_ids.append(cid)
        # The offscreen buffer must hold the image.
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        try:
            self._gl = _gl_context(width, height)
            self._gl.make_current()
        except Exception as err:  # the GL backends raise a variety of types
            raise RuntimeError(_EGL_HELP.format(gl=os.environ.get("MUJOCO_GL"), err=err)) from err
        self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._scn = mujoco.MjvScene(model, maxgeom=max_geom)
        self._opt = mujoco.MjvOption()
        self._pert = mujoco.MjvPerturb()
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), np.uint8)
        self._zbuf = np.empty((height, width), np.float32)
        extent = model.stat.extent
        self._znear = model.vis.map.znear * extent
        self._zfar = model.vis.map.zfar * extent

    def set_geomgroups(self, visible: dict[int, bool]) -> None:
        for group, on in visible.items():
            self._opt.geomgroup[group] = int(on)

    def upload_textures(self) -> None:
        """Re-send textures after the model's texture data changed."""
        for t in range(self.model.ntex):
            mujoco.mjr_uploadTexture(self.model, self._con, t)

    def render(self, data: mujoco.MjData, segmentation: bool = False) -> dict:
        self._gl.make_current()
        out = {}
        for cam, cid in zip(self.cameras, self._cam_ids):
            self._cam.fixedcamid = cid
            mujoco.mjv_updateScene(self.model, data, self._opt, self._pert, self._cam,
                                   mujoco.mjtCatBit.mjCAT_ALL, self._scn)
            if segmentation:
                self._scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 1
                self._scn.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 1
            mujoco.mjr_render(self._rect, self._scn, self._con)
            want_depth = self.depth and not segmentation
            mujoco.mjr_readPixels(self._rgb, self._zbuf if want_depth else None, self._rect, self._con)
            if segmentation:
                self._scn.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = 0
                self._scn.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = 0
                out[cam] = self._decode_segmentation(np.flipud(self._rgb))
                continue
            rgb = np.flipud(self._rgb).copy()
            depth = None
            if want_depth:
                z = np.flipud(self._zbuf)
                # OpenGL depth buffer -> metric depth along the optical axis.
                depth = (self._znear * self._zfar / (self._zfar - z * (self._zfar - self._znear))).astype(np.float32)
            out[cam] = (rgb, depth)
        return out

    def _decode_segmentation(self, rgb: np.ndarray) -> np.ndarray:
        """Per-pixel geom id (-1 for background) from an id-colour render."""
        ids = rgb[..., 0].astype(np.int32) + (rgb[..., 1].astype(np.int32) << 8) + (rgb[..., 2].astype(np.int32) << 16)
        seg = ids - 1
        objtype = np.full_like(seg, -1)
        geom_of_segid = np.full(self._scn.ngeom + 1, -1, np.int32)
        for i in range(self._scn.ngeom):
            g = self._scn.geoms[i]
            if g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                geom_of_segid[g.segid] = g.objid
        valid = (seg >= 0) & (seg < len(geom_of_segid))
        objtype[valid] = geom_of_segid[seg[valid]]
        return objtype

    def close(self) -> None:
        if getattr(self, "_gl", None) is not None:
            self._con.free()
            self._gl.free()
            self._gl = None

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
