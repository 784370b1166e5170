"""Segmenters, inpainters, prompts and tracking, on small synthetic images; stub backends."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from roboagent_study.augment.inpaint import Inpainter, ProceduralInpainter, parse_prompt, texture
from roboagent_study.augment.pipeline import Backends, analyse_trial, augment_copy, mode_offset
from roboagent_study.augment.segment import ObjectPrompt, RegionGrowingSegmenter, SegmentationInput, Segmenter
from roboagent_study.augment.tracking import VoxelSelection, held_steps, object_poses
from roboagent_study.constants import CAMERAS


def _scene():
    """A grey table (depth 1 m) with a red box (depth 0.9 m) and a 'robot' bar over it."""
    rgb = np.full((40, 60, 3), 120, np.uint8)
    rgb[10:20, 10:25] = (200, 30, 30)
    xyz = np.zeros((40, 60, 3))
    xyz[..., 2] = 1.0
    xyz[10:20, 10:25, 2] = 0.9
    robot = np.zeros((40, 60), bool)
    robot[:, 40:45] = True
    rgb[robot] = (240, 240, 240)
    return rgb, xyz, robot


@pytest.mark.parametrize("with_depth", [True, False])
def test_region_growing_finds_the_prompted_object(with_depth):
    rgb, xyz, robot = _scene()
    seg = RegionGrowingSegmenter()
    target = np.array([0.0, 0.0, 0.9]) if with_depth else None
    xyz[..., :2] = np.stack(np.meshgrid((np.arange(60) - 17) * 0.01, (np.arange(40) - 15) * 0.01), -1)
    m = seg.segment_object(SegmentationInput(rgb, xyz if with_depth else None, robot), ObjectPrompt((17, 15), target))
    truth = np.zeros_like(robot)
    truth[10:20, 10:25] = True
    assert (m & truth).sum() / (m | truth).sum() > 0.9
    props = seg.propose_regions(SegmentationInput(rgb, xyz, robot | truth))
    assert props and not any((p & robot).any() for p in props)
    # a prompt far from every surface finds nothing rather than the table
    far = seg.segment_object(SegmentationInput(rgb, xyz, robot), ObjectPrompt((17, 15), np.array([0, 0, 0.3])))
    assert not far.any()


@pytest.mark.parametrize("prompt, pattern, colour", [
    ("a wooden cutting board", "wood", None),
    ("blue tiles", "tiles", "blue"),
    ("fruits on a table", "fruit", None),
    ("a red ceramic bowl", "solid", "red"),
    ("white marble", "marble", "white"),
    ("a banana", "solid", "yellow"),
])
def test_prompts_parse_into_materials(prompt, pattern, colour):
    from roboagent_study.augment.inpaint import COLOURS

    spec = parse_prompt(prompt)
    assert spec.pattern == pattern
    if colour == "yellow":
        assert spec.primary[0] > 0.8 and spec.primary[2] < 0.3
    elif colour:
        assert spec.primary == pytest.approx(COLOURS[colour])
    with pytest.raises(ValueError, match="no words"):
        parse_prompt("  ")


def test_procedural_inpaint_stays_in_the_mask_keeps_shading_and_is_seeded():
    rgb = np.zeros((20, 30, 3), np.uint8)
    rgb[:, :15] = 80     # a dark half ...
    rgb[:, 15:] = 160    # ... and a bright half of one surface
    mask = np.zeros((20, 30), bool)
    mask[5:15, 5:25] = True
    p = ProceduralInpainter()
    a = p.inpaint(rgb, mask, "blue tiles", seed=3)
    assert isinstance(p, Inpainter)
    assert np.array_equal(a[~mask], rgb[~mask])
    assert not np.array_equal(a[mask], rgb[mask])
    assert a[5:15, 5:15].mean() < 0.8 * a[5:15, 15:25].mean()   # the dark half stays darker: shading
    assert np.array_equal(a, p.inpaint(rgb, mask, "blue tiles", seed=3))
    assert not np.array_equal(a, p.inpaint(rgb, mask, "blue tiles", seed=4))


def test_texture_is_a_function_of_the_surface_point():
    pts = np.random.default_rng(0).uniform(-0.3, 0.3, (200, 3))
    for prompt in ("a wooden cutting board", "fruits on a table", "white marble", "red checkered cloth"):
        spec = parse_prompt(prompt)
        a = texture(spec, pts, 5)
        b = texture(spec, pts[::-1], 5)[::-1]   # other pixels, same points: same colours
        np.testing.assert_allclose(a, b)
        assert a.min() >= 0 and a.max() <= 1 and a.std() > 0.01


def test_object_poses_follow_the_gripper():
    hand = np.tile(np.eye(4), (6, 1, 1))
    hand[:, 0, 3] = np.arange(6) * 0.1          # the hand moves along x
    held = np.array([0, 0, 1, 1, 0, 0], bool)   # grasp at 2, release at 4
    T = object_poses(hand, held)
    assert np.allclose(T[:, 0, 3], [0.2, 0.2, 0.2, 0.3, 0.3, 0.3])
    assert np.allclose(object_poses(hand, np.zeros(6, bool))[:, 0, 3], 0.5)
    assert held_steps(np.array([[0.0], [0.6], [1.0]])).tolist() == [False, True, True]


def test_voxel_selection_keeps_a_surface_choice():
    sel = VoxelSelection(np.random.default_rng(0), fraction=0.5)
    plane = np.stack(np.meshgrid(np.linspace(0, 0.3, 20), np.linspace(0, 0.3, 20), [0.0]), -1).reshape(-1, 3)
    first = sel.decide(plane)
    for k in range(10):   # the same surface seen again, partly, by other cameras / frames
        assert sel.decide(plane[k * 20:(k + 5) * 20]) == first


class StubSegmenter:
    """Everything left of the image centre is the object; the right half is one region."""

    name = "stub"

    def segment_object(self, image, prompt):
        m = np.zeros(image.robot.shape, bool)
        m[:, : m.shape[1] // 2] = True
        return m & ~image.robot

    def propose_regions(self, image):
        m = np.zeros(image.robot.shape, bool)
        m[:, m.shape[1] // 2:] = True
        return [m & ~image.robot]


class StubInpainter:
    """Paints the mask pure green."""

    name = "stub"

    def inpaint(self, rgb, mask, prompt, seed, coords=None, normals=None, reference_luma=None):
        out = rgb.copy()
        out[mask] = (0, 255, 0)
        return out


def test_pipeline_accepts_stub_backends(recorded, backends, cfg):
    trial, _ = recorded
    trial = trial.slice_steps(0, 3)
    assert isinstance(StubSegmenter(), Segmenter) and isinstance(StubInpainter(), Inpainter)
    stub = Backends(backends.robot, StubSegmenter(), StubInpainter())
    c = dataclasses.replace(cfg, background_fraction=1.0)
    analysis = analyse_trial(trial, stub, c)
    for k in range(len(c.modes)):
        res = augment_copy(trial, analysis, stub, c, "stub", k)
        assert res.plan.mode == c.modes[(k + mode_offset(c, "stub")) % len(c.modes)]
        assert res.trial.attrs["augment_segmenter"] == "stub"
        for cam in CAMERAS:
            img, painted = res.trial.rgb(cam), res.painted[cam]
            assert (img[painted] == (0, 255, 0)).all()
            assert np.array_equal(img[~painted], trial.rgb(cam)[~painted])
            assert not (painted & analysis.cameras[cam].robot).any()
