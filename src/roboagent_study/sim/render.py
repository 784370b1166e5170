"""Offscreen multi-camera rendering: RGB and depth of every camera from one render pass each.

``mujoco.Renderer`` renders once for RGB and again for depth; here one ``mjr_render`` per camera
fills both buffers and ``mjr_readPixels`` reads them together, halving the cost when depth is
wanted (the RoboSet layout stores depth); depth is read only when it is wanted.

On a software rasteriser (llvmpipe) a frame costs what its draw calls and triangles cost (an
empty scene renders in 0.05 ms a view), so with ``optimized=True`` (the default) the renderer
draws less of what the images do not show, as a pass over the visual scene only (physics and
the kitchen builder are untouched):

* sites (the tasks' 5 mm marker spheres, which no real camera sees) are left out;
* spheres, capsules and cylinders are tessellated 16 x 8 instead of MuJoCo's 28 x 16;
* each camera draws only the geoms whose bounding sphere meets its view frustum (exact: a
  culled geom has no pixel in that view).

At 72x128 this halves the render time; ``tests/sim/test_render.py`` bounds the mean absolute
pixel difference to the unoptimised render (``optimized=False``, the renderer as it was).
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

#: Tessellation of the optimised renderer (slices, stacks); MuJoCo's default is 28 x 16.
TESSELLATION = (16, 8)
#: The geom group culled geoms are moved to while one view is drawn (hidden in that view).
_CULL_GROUP = 5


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


class FrustumCuller:
    """Which geoms of ``model`` lie wholly outside a fixed camera's view frustum.

    A geom is kept when its bounding sphere (``geom_rbound`` about ``geom_xpos``) meets the
    frustum; planes (rbound 0: unbounded) are always kept. Conservative, so culling never
    changes a pixel.
    """

    def __init__(self, model: mujoco.MjModel, cam_ids: list[int], aspect: float):
        self.rbound = model.geom_rbound.copy()
        self.always = self.rbound <= 0
        self.cam_ids = list(cam_ids)
        # Unit normals (camera frame, pointing inward) of the four side planes of each camera.
        self.normals = []
        for cid in self.cam_ids:
            ty = np.tan(np.deg2rad(model.cam_fovy[cid]) / 2)
            tx = ty * aspect
            # In (x right, y up, depth) coordinates a point is inside when |x| <= depth * tx
            # and |y| <= depth * ty: four planes through the camera centre.
            n = np.array([[1.0, 0.0, tx], [-1.0, 0.0, tx], [0.0, 1.0, ty], [0.0, -1.0, ty]])
            self.normals.append(n / np.linalg.norm(n, axis=1, keepdims=True))

    def outside(self, data: mujoco.MjData, view: int) -> np.ndarray:
        """Boolean mask (ngeom,) of geoms outside camera ``view`` (an index into cam_ids)."""
        cid = self.cam_ids[view]
        # World -> camera frame: p_cam = R^T (p - c); camera looks along -z.
        rel = (data.geom_xpos - data.cam_xpos[cid]) @ data.cam_xmat[cid].reshape(3, 3)
        rel[:, 2] *= -1  # depth along the optical axis, positive in front
        dist = rel @ self.normals[view].T  # (ngeom, 4) signed distances to the side planes
        behind = rel[:, 2] < -self.rbound
        out = (dist < -self.rbound[:, None]).any(axis=1) | behind
        return out & ~self.always


class MultiCamRenderer:
    """Renders the named cameras of ``model`` at ``height`` x ``width``.

    ``render(data)`` returns ``{cam: (rgb uint8 (H, W, 3), depth float32 (H, W) metres or None)}``.
    ``optimized=False`` draws the visual scene as MuJoCo builds it (sites, default tessellation,
    every geom in every view): the reference the optimised images are compared with.
    """

    def __init__(self, model: mujoco.MjModel, height: int, width: int,
                 cameras: tuple[str, ...] = CAMERAS, depth: bool = True, max_geom: int = 2000,
                 optimized: bool = True):
        if height < 8 or width < 8:
            raise ValueError(f"image size must be at least 8x8, got {height}x{width}")
        self.model, self.height, self.width, self.depth = model, height, width, depth
        self.cameras, self.optimized = tuple(cameras), optimized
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
        quality = model.vis.quality
        stock = (quality.numslices, quality.numstacks)
        if optimized:  # the context builds its sphere / capsule / cylinder meshes now
            quality.numslices, quality.numstacks = TESSELLATION
        try:
            self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        finally:
            quality.numslices, quality.numstacks = stock
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._scn = mujoco.MjvScene(model, maxgeom=max_geom)
        self._opt = mujoco.MjvOption()
        if optimized:
            self._opt.sitegroup[:] = 0
        self._culler = FrustumCuller(model, self._cam_ids, width / height) if optimized else None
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
            if group == _CULL_GROUP and self.optimized:
                raise ValueError(f"geom group {_CULL_GROUP} is the optimised renderer's culling group")
            self._opt.geomgroup[group] = int(on)

    def upload_textures(self) -> None:
        """Re-send textures after the model's texture data changed."""
        for t in range(self.model.ntex):
            mujoco.mjr_uploadTexture(self.model, self._con, t)

    def _update_scene(self, data: mujoco.MjData, view: int) -> None:
        """The visual scene of camera ``view``: with culling, geoms outside its frustum sit in
        the hidden group while the scene is built (the model's groups are restored after)."""
        self._cam.fixedcamid = self._cam_ids[view]
        if self._culler is None:
            mujoco.mjv_updateScene(self.model, data, self._opt, self._pert, self._cam,
                                   mujoco.mjtCatBit.mjCAT_ALL, self._scn)
            return
        groups = self.model.geom_group
        out = self._culler.outside(data, view)
        saved = groups[out].copy()
        hidden_before = self._opt.geomgroup[_CULL_GROUP]
        groups[out] = _CULL_GROUP
        self._opt.geomgroup[_CULL_GROUP] = 0
        try:
            mujoco.mjv_updateScene(self.model, data, self._opt, self._pert, self._cam,
                                   mujoco.mjtCatBit.mjCAT_ALL, self._scn)
        finally:
            groups[out] = saved
            self._opt.geomgroup[_CULL_GROUP] = hidden_before

    def render(self, data: mujoco.MjData, segmentation: bool = False) -> dict:
        self._gl.make_current()
        out = {}
        for view, cam in enumerate(self.cameras):
            self._update_scene(data, view)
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
