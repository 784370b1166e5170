"""Inpainting a masked region from a text prompt.

The paper inpaints with a text-to-image diffusion model. Two backends share one interface
(:class:`Inpainter`):

- :class:`ProceduralInpainter` (default, no weights): the prompt's colour and material words are
  parsed (:func:`parse_prompt`) into a seeded procedural texture -- wood grain, tiles, marble,
  fruit blobs, checks, stripes, cloth, or a plain colour -- evaluated on the region's *surface
  coordinates* (3-D points in the object's or the world's frame, from depth, calibration and
  forward kinematics). A surface therefore keeps its pattern from frame to frame and from camera
  to camera. The original image's lightness multiplies the texture, so the paint keeps the
  scene's shading and reads as a surface rather than a sticker.
- :class:`DiffusionInpainter`: a ``diffusers`` inpainting pipeline from a local model folder,
  imported only when built. It paints each frame on its own (as the paper's pipeline does);
  its seed is fixed per trajectory and region.
"""

from __future__ import annotations

import re
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import cv2
import numpy as np

# --- prompt parsing ------------------------------------------------------------------------------
#: Colour words -> sRGB in [0, 1].
COLOURS: dict[str, tuple[float, float, float]] = {
    "red": (0.75, 0.12, 0.10), "crimson": (0.62, 0.06, 0.15), "orange": (0.95, 0.50, 0.10),
    "yellow": (0.95, 0.85, 0.20), "golden": (0.85, 0.65, 0.20), "green": (0.20, 0.55, 0.25),
    "lime": (0.55, 0.80, 0.20), "olive": (0.45, 0.45, 0.15), "teal": (0.10, 0.50, 0.50),
    "cyan": (0.20, 0.75, 0.80), "blue": (0.15, 0.30, 0.75), "navy": (0.08, 0.12, 0.40),
    "purple": (0.45, 0.20, 0.60), "violet": (0.55, 0.35, 0.75), "pink": (0.95, 0.55, 0.70),
    "magenta": (0.80, 0.15, 0.60), "brown": (0.45, 0.28, 0.15), "beige": (0.85, 0.78, 0.62),
    "cream": (0.95, 0.92, 0.80), "white": (0.93, 0.93, 0.92), "black": (0.08, 0.08, 0.09),
    "grey": (0.50, 0.50, 0.52), "gray": (0.50, 0.50, 0.52), "silver": (0.75, 0.76, 0.78),
    "turquoise": (0.25, 0.80, 0.75),
}
#: Material words -> pattern name.
MATERIALS: dict[str, str] = {
    "wood": "wood", "wooden": "wood", "oak": "wood", "walnut": "wood", "pine": "wood",
    "bamboo": "wood", "plank": "wood", "planks": "wood", "parquet": "wood",
    "tile": "tiles", "tiles": "tiles", "tiled": "tiles", "mosaic": "tiles", "brick": "tiles",
    "bricks": "tiles",
    "marble": "marble", "granite": "marble", "stone": "marble", "quartz": "marble",
    "fruit": "fruit", "fruits": "fruit", "apples": "fruit", "oranges": "fruit", "berries": "fruit",
    "vegetables": "fruit", "lemons": "fruit",
    "checkered": "checker", "checkerboard": "checker", "chequered": "checker", "plaid": "checker",
    "striped": "stripes", "stripes": "stripes", "stripe": "stripes",
    "cloth": "cloth", "fabric": "cloth", "towel": "cloth", "linen": "cloth", "cotton": "cloth",
    "carpet": "cloth", "rug": "cloth", "denim": "cloth",
    "dotted": "dots", "polka": "dots", "spotted": "dots",
    "ceramic": "solid", "porcelain": "solid", "plastic": "solid", "metal": "solid",
    "metallic": "solid", "painted": "solid", "glass": "solid", "steel": "solid",
}
#: Default colours of a material when the prompt names none: (primary, secondary).
MATERIAL_COLOURS: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "wood": ((0.62, 0.42, 0.24), (0.42, 0.26, 0.13)),
    "tiles": ((0.90, 0.90, 0.88), (0.55, 0.55, 0.55)),
    "marble": ((0.92, 0.91, 0.89), (0.45, 0.45, 0.48)),
    "fruit": ((0.45, 0.32, 0.20), (0.30, 0.50, 0.20)),
    "checker": ((0.90, 0.90, 0.90), (0.15, 0.15, 0.15)),
    "stripes": ((0.90, 0.90, 0.90), (0.20, 0.30, 0.70)),
    "cloth": ((0.70, 0.70, 0.72), (0.55, 0.55, 0.58)),
    "dots": ((0.92, 0.92, 0.90), (0.75, 0.12, 0.10)),
    "solid": ((0.70, 0.70, 0.72), (0.55, 0.55, 0.58)),
}
#: Fruit colours scattered by the "fruit" pattern.
FRUIT_COLOURS = ((0.80, 0.10, 0.08), (0.95, 0.55, 0.08), (0.95, 0.85, 0.15), (0.45, 0.75, 0.15),
                 (0.45, 0.10, 0.35))
#: Named objects whose colour is known when no colour word is given.
OBJECT_COLOURS: dict[str, tuple[float, float, float]] = {
    "banana": (0.95, 0.85, 0.15), "apple": (0.80, 0.10, 0.08), "lemon": (0.95, 0.90, 0.25),
    "orange": (0.95, 0.55, 0.08), "tomato": (0.85, 0.15, 0.10), "lime": (0.45, 0.75, 0.15),
    "watermelon": (0.85, 0.20, 0.25), "eggplant": (0.35, 0.12, 0.35), "bread": (0.80, 0.58, 0.30),
    "cheese": (0.98, 0.80, 0.30), "chocolate": (0.35, 0.20, 0.10), "sky": (0.55, 0.72, 0.90),
    "grass": (0.30, 0.60, 0.20), "sand": (0.85, 0.75, 0.55), "brick": (0.65, 0.28, 0.20),
}
PATTERNS = ("wood", "tiles", "marble", "fruit", "checker", "stripes", "cloth", "dots", "solid")


@dataclass(frozen=True)
class MaterialSpec:
    """What a prompt asks for: a pattern and its two colours (sRGB in [0, 1]), a scale in metres."""

    pattern: str
    primary: tuple[float, float, float]
    secondary: tuple[float, float, float]
    scale: float


def _words(prompt: str) -> list[str]:
    return re.findall(r"[a-z]+", prompt.lower())


def parse_prompt(prompt: str) -> MaterialSpec:
    """The pattern and colours a prompt names; unknown words are ignored.

    The first material word gives the pattern (no material word: a plain colour); the first
    two colour words give the primary and secondary colours, else the material's own, else the
    colour of a named object ("a banana"). "light" / "dark" before a colour lighten / darken it.
    """
    words = _words(prompt)
    if not words:
        raise ValueError(f"prompt {prompt!r} has no words")
    pattern = next((MATERIALS[w] for w in words if w in MATERIALS), "solid")
    colours: list[np.ndarray] = []
    for i, w in enumerate(words):
        if w in COLOURS:
            c = np.asarray(COLOURS[w])
            prev = words[i - 1] if i else ""
            if prev == "light":
                c = 1 - 0.6 * (1 - c)
            elif prev == "dark":
                c = 0.55 * c
            colours.append(c)
    # "orange" and "lime" are also fruit: in a fruit prompt they are the fruit, not a colour
    if pattern == "fruit":
        colours = []
    named = [np.asarray(OBJECT_COLOURS[w]) for w in words if w in OBJECT_COLOURS]
    p_default, s_default = MATERIAL_COLOURS[pattern]
    primary = colours[0] if colours else (named[0] if named and pattern == "solid" else np.asarray(p_default))
    if len(colours) > 1:
        secondary = colours[1]
    elif colours and pattern in ("wood", "solid", "cloth", "marble"):
        secondary = 0.65 * colours[0]   # a darker shade of the same colour: grain, veins, weave
    else:
        secondary = np.asarray(s_default)
    scale = {"wood": 0.06, "tiles": 0.08, "marble": 0.10, "fruit": 0.05, "checker": 0.05,
             "stripes": 0.03, "cloth": 0.004, "dots": 0.03, "solid": 0.05}[pattern]
    if "small" in words or "mosaic" in words:
        scale *= 0.5
    if "large" in words or "big" in words:
        scale *= 2.0
    as_t = lambda c: tuple(float(x) for x in np.clip(c, 0, 1))  # noqa: E731
    return MaterialSpec(pattern, as_t(primary), as_t(secondary), scale)


# --- procedural 3-D textures ---------------------------------------------------------------------
def prompt_seed(*parts) -> int:
    """A stable 32-bit seed from strings / ints (Python's ``hash`` is salted per process)."""
    return zlib.crc32("\x1f".join(str(p) for p in parts).encode()) & 0xFFFFFFFF


def _hash3(ix: np.ndarray, iy: np.ndarray, iz: np.ndarray, seed: int) -> np.ndarray:
    """Deterministic uniform [0, 1) per integer lattice point."""
    h = (ix.astype(np.int64) * 73856093) ^ (iy.astype(np.int64) * 19349663) ^ (iz.astype(np.int64) * 83492791)
    h = (h ^ np.int64((int(seed) * 2654435761) & 0xFFFFFFFF)) & 0xFFFFFFFF
    h = (h ^ (h >> 16)) * 0x45D9F3B & 0xFFFFFFFF
    h = (h ^ (h >> 16)) * 0x45D9F3B & 0xFFFFFFFF
    h = h ^ (h >> 16)
    return (h & 0xFFFFFF).astype(np.float64) / float(1 << 24)


def value_noise(p: np.ndarray, seed: int) -> np.ndarray:
    """Smooth value noise in [0, 1] at (P, 3) points (unit lattice)."""
    i = np.floor(p)
    f = p - i
    f = f * f * (3 - 2 * f)
    i = i.astype(np.int64)
    out = 0.0
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                w = ((f[:, 0] if dx else 1 - f[:, 0]) * (f[:, 1] if dy else 1 - f[:, 1])
                     * (f[:, 2] if dz else 1 - f[:, 2]))
                out = out + w * _hash3(i[:, 0] + dx, i[:, 1] + dy, i[:, 2] + dz, seed)
    return out


def fbm(p: np.ndarray, seed: int, octaves: int = 3) -> np.ndarray:
    """Fractal sum of value noise, in about [0, 1]."""
    total, amp, norm = 0.0, 1.0, 0.0
    for o in range(octaves):
        total = total + amp * value_noise(p * (2 ** o), seed + 101 * o)
        norm += amp
        amp *= 0.5
    return total / norm


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    return q * np.sign(np.diag(r))


def _mix(a, b, t) -> np.ndarray:
    t = np.clip(t, 0, 1)[:, None]
    return (1 - t) * np.asarray(a) + t * np.asarray(b)


def _plane_axes(normals: np.ndarray | None, n: int) -> np.ndarray:
    """(P,) index of the axis a surface faces most (tiles and checks are laid on the other two)."""
    if normals is None:
        return np.full(n, 2)
    return np.argmax(np.abs(normals), axis=1)


def texture(spec: MaterialSpec, coords: np.ndarray, seed: int, normals: np.ndarray | None = None) -> np.ndarray:
    """Albedo (P, 3) in [0, 1] of ``spec`` at surface points ``coords`` (P, 3), metres."""
    rng = np.random.default_rng(seed)
    c1, c2 = np.asarray(spec.primary), np.asarray(spec.secondary)
    # a small seeded variation of hue and brightness, so that copies of one prompt differ
    jitter = 1.0 + rng.uniform(-0.08, 0.08, 3)
    c1, c2 = np.clip(c1 * jitter, 0, 1), np.clip(c2 * jitter, 0, 1)
    p = coords / spec.scale
    P = len(coords)
    offset = rng.uniform(0, 100, 3)
    if spec.pattern == "wood":
        R = _random_rotation(rng) if rng.random() < 0.3 else np.eye(3)[rng.permutation(3)]
        q = (p + offset) @ R
        r = np.hypot(q[:, 0], q[:, 1] * 0.35) * 2.5 + 1.5 * fbm(q * 0.8, seed)
        rings = np.abs(np.sin(np.pi * r)) ** 0.6
        streak = fbm(q * np.array([1.5, 1.5, 0.15]) * 3, seed + 7)
        return _mix(c1, c2, 0.75 * rings * (0.6 + 0.6 * streak))
    if spec.pattern == "marble":
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        turb = fbm((p + offset) * 1.2, seed, octaves=4)
        veins = np.abs(np.sin(3.0 * ((p + offset) @ d) + 6.0 * turb))
        return _mix(c2, c1, veins ** 0.25)
    if spec.pattern in ("tiles", "checker"):
        axis = _plane_axes(normals, P)
        q = p + offset
        uv = np.stack([np.where(axis == 0, q[:, 1], q[:, 0]), np.where(axis == 2, q[:, 1], q[:, 2])], 1)
        cell = np.floor(uv)
        if spec.pattern == "checker":
            return _mix(c1, c2, ((cell[:, 0] + cell[:, 1]) % 2).astype(float))
        frac = uv - cell
        grout = ((frac < 0.06) | (frac > 0.94)).any(axis=1)
        tone = 0.9 + 0.2 * _hash3(cell[:, 0], cell[:, 1], axis, seed)
        out = np.clip(c1 * tone[:, None], 0, 1)
        out[grout] = c2
        return out
    if spec.pattern == "stripes":
        # stripes run across the surface: along one of the two axes in its plane
        axis = _plane_axes(normals, P)
        q = p + offset
        first = rng.random() < 0.5
        u = np.where(axis == 0, q[:, 1] if first else q[:, 2],
                     np.where(axis == 1, q[:, 0] if first else q[:, 2], q[:, 0] if first else q[:, 1]))
        return _mix(c1, c2, (np.floor(u) % 2).astype(float))
    if spec.pattern == "dots":
        q = p + offset
        cell = np.floor(q)
        centre = cell + 0.5
        inside = np.linalg.norm(q - centre, axis=1) < 0.3
        return _mix(c1, c2, inside.astype(float))
    if spec.pattern == "cloth":
        q = p + offset
        weave = 0.5 + 0.25 * np.sin(np.pi * q[:, 0]) * np.sin(np.pi * q[:, 1] + np.pi * q[:, 2])
        return _mix(c1, c2, weave * (0.7 + 0.6 * fbm(q * 0.05, seed)))
    if spec.pattern == "fruit":
        # cells of a 3-D lattice each hold one round fruit of a random colour on a base colour
        q = p + offset
        out = _mix(c1, c2, 0.3 * fbm(q * 0.5, seed))
        best = np.full(P, np.inf)
        colour = np.zeros((P, 3))
        base = np.floor(q)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    cell = base + [dx, dy, dz]
                    centre = cell + np.stack([_hash3(cell[:, 0], cell[:, 1], cell[:, 2], seed + k)
                                              for k in range(3)], 1)
                    radius = 0.35 + 0.25 * _hash3(cell[:, 0], cell[:, 1], cell[:, 2], seed + 3)
                    d = np.linalg.norm(q - centre, axis=1) / radius
                    pick = (_hash3(cell[:, 0], cell[:, 1], cell[:, 2], seed + 4) * len(FRUIT_COLOURS)).astype(int)
                    closer = d < best
                    best = np.where(closer, d, best)
                    colour[closer] = np.asarray(FRUIT_COLOURS)[pick[closer]]
        inside = best < 1.0
        rim = np.clip(1.0 - 0.45 * best ** 2, 0, 1)[:, None]   # darker at a fruit's edge: roundness
        out[inside] = (colour * rim)[inside]
        return out
    # solid: one colour with a faint mottling
    return _mix(c1, c2, 0.25 * fbm(p + offset, seed))


# --- the inpainters --------------------------------------------------------------------------------
@runtime_checkable
class Inpainter(Protocol):
    """An inpainting backend.

    ``inpaint(rgb (H, W, 3) uint8, mask (H, W) bool, prompt, seed, coords=None, normals=None,
    reference_luma=None)`` returns a new (H, W, 3) uint8 image equal to ``rgb`` outside ``mask``.
    ``coords`` (H, W, 3) are surface coordinates in metres (NaN: unknown), ``normals`` (H, W, 3)
    surface normals in the same frame, ``reference_luma`` the region's typical lightness (a
    number or an (H, W) map); a backend may ignore all three.
    """

    name: str

    def inpaint(self, rgb: np.ndarray, mask: np.ndarray, prompt: str, seed: int,
                coords: np.ndarray | None = None, normals: np.ndarray | None = None,
                reference_luma: float | np.ndarray | None = None) -> np.ndarray:
        ...


def luminance(rgb: np.ndarray) -> np.ndarray:
    """(H, W) Rec. 601 luma in [0, 1]."""
    return (np.asarray(rgb, dtype=np.float32) @ np.float32([0.299, 0.587, 0.114])) / 255.0


class ProceduralInpainter:
    """Procedural textures from the prompt's words (no weights; see the module docstring).

    shading: how much of the original lightness is kept (0: flat paint, 1: all of it).
    pixel_scale: metres per pixel used for surface coordinates where no depth is known.
    """

    name = "procedural"

    def __init__(self, shading: float = 0.85, pixel_scale: float = 0.004):
        self.shading, self.pixel_scale = shading, pixel_scale

    def inpaint(self, rgb, mask, prompt, seed, coords=None, normals=None, reference_luma=None):
        """See :class:`Inpainter`. ``reference_luma``: the region's typical lightness, a number or
        an (H, W) map (default: its median in this image); the painted surface is as bright as
        the texture where the original is this bright."""
        out = np.array(rgb, copy=True)
        mask = np.asarray(mask, bool)
        if not mask.any():
            return out
        ys, xs = np.nonzero(mask)
        if coords is not None:
            c = coords[ys, xs].astype(np.float64)
        else:
            c = np.full((len(ys), 3), np.nan)
        unknown = ~np.isfinite(c).all(axis=1)
        c[unknown] = np.stack([xs[unknown], ys[unknown], np.zeros(unknown.sum())], 1) * self.pixel_scale
        nrm = None if normals is None else normals[ys, xs]
        if nrm is not None:
            nrm = np.where(np.isfinite(nrm), nrm, [0.0, 0.0, 1.0])
        albedo = texture(parse_prompt(prompt), c, seed, nrm)
        luma = luminance(rgb)
        if reference_luma is None:
            ref = np.float32(np.median(luma[mask]))
        else:
            ref = np.broadcast_to(np.asarray(reference_luma, np.float32), mask.shape)[ys, xs]
        shade = np.clip(luma[ys, xs] / np.maximum(ref, 1e-3), 0.25, 1.8)
        shade = 1.0 + self.shading * (shade - 1.0)
        # the texture's own mean brightness sits at the region's typical lightness
        out[ys, xs] = np.clip(albedo * shade[:, None] * 255.0, 0, 255).astype(np.uint8)
        return out


class DiffusionInpainter:
    """A ``diffusers`` text-guided inpainting pipeline (e.g. Stable Diffusion inpainting).

    model: a local folder (or hub id already in the local cache) of an inpainting pipeline.
    device: torch device string. steps, guidance: sampler steps and classifier-free guidance.
    size: the square side images are resized to for the model.
    """

    name = "diffusion"

    def __init__(self, model: str | Path, device: str = "cpu", steps: int = 20, guidance: float = 7.5,
                 size: int = 512):
        try:
            import torch
            from diffusers import AutoPipelineForInpainting
        except ImportError as err:
            raise ImportError("the 'diffusion' inpainter needs the diffusers package: "
                              "pip install diffusers transformers accelerate") from err
        self._torch = torch
        self._pipe = AutoPipelineForInpainting.from_pretrained(str(model), local_files_only=True).to(device)
        self._pipe.set_progress_bar_config(disable=True)
        self.device, self.steps, self.guidance, self.size = device, steps, guidance, size

    def inpaint(self, rgb, mask, prompt, seed, coords=None, normals=None, reference_luma=None):
        from PIL import Image

        mask = np.asarray(mask, bool)
        if not mask.any():
            return np.array(rgb, copy=True)
        H, W = mask.shape
        image = Image.fromarray(cv2.resize(np.asarray(rgb), (self.size, self.size), interpolation=cv2.INTER_CUBIC))
        m = Image.fromarray(cv2.resize(mask.astype(np.uint8) * 255, (self.size, self.size),
                                       interpolation=cv2.INTER_NEAREST))
        gen = self._torch.Generator(device="cpu").manual_seed(int(seed))
        result = self._pipe(prompt=prompt, image=image, mask_image=m, num_inference_steps=self.steps,
                            guidance_scale=self.guidance, generator=gen).images[0]
        painted = cv2.resize(np.asarray(result.convert("RGB")), (W, H), interpolation=cv2.INTER_AREA)
        out = np.array(rgb, copy=True)
        out[mask] = painted[mask]
        return out
