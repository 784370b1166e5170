"""Bad settings fail before any work starts, naming the value; the ``augment`` sub-command."""

from __future__ import annotations

import argparse
import importlib.util
import json

import pytest

from roboagent_study.augment.config import AugmentConfig
from roboagent_study.data.roboset import read_trial, write_trials


@pytest.mark.parametrize("kwargs, error, match", [
    ({"n": -1}, ValueError, "-1"),
    ({"n": 2.5}, ValueError, "2.5"),
    ({"prompts": ()}, ValueError, "prompt bank"),
    ({"prompts": ("a wooden board", "  ")}, ValueError, "empty"),
    ({"modes": ("object", "sky")}, ValueError, "sky"),
    ({"segmenter": "watershed"}, ValueError, "watershed"),
    ({"inpainter": "paint-by-numbers"}, ValueError, "paint-by-numbers"),
    ({"segmenter": "sam"}, ValueError, "sam_checkpoint"),
    ({"segmenter": "sam", "sam_checkpoint": "/no/such/sam_vit_b.pth"}, FileNotFoundError, "sam_vit_b.pth"),
    ({"inpainter": "diffusion", "diffusion_model": "/no/such/sd-inpaint"}, FileNotFoundError, "sd-inpaint"),
    ({"calibration": "/no/such/cal.json"}, FileNotFoundError, "cal.json"),
    ({"cameras": ("left", "fisheye")}, ValueError, "fisheye"),
    ({"background_fraction": 1.5}, ValueError, "1.5"),
    ({"workers": -2}, ValueError, "-2"),
])
def test_bad_settings_are_rejected_with_the_value(kwargs, error, match):
    with pytest.raises(error, match=match):
        AugmentConfig(**kwargs)


def test_from_dict_rejects_unknown_keys_and_round_trips():
    with pytest.raises(ValueError, match="promts"):
        AugmentConfig.from_dict({"promts": ["x"]})
    cfg = AugmentConfig(n=2, prompts=("blue tiles",), modes=("both",))
    assert AugmentConfig.from_dict(cfg.to_dict()) == cfg
    assert AugmentConfig(object_prompts=(), prompts=("blue tiles",)).object_prompts == ("blue tiles",)


def test_sam_backend_is_imported_lazily(tmp_path):
    from roboagent_study.augment.pipeline import make_segmenter

    ckpt = tmp_path / "sam_vit_b.pth"
    ckpt.write_bytes(b"not a checkpoint")
    cfg = AugmentConfig(segmenter="sam", sam_checkpoint=str(ckpt))   # validation does not import SAM
    if importlib.util.find_spec("segment_anything") is None:
        with pytest.raises(ImportError, match="pip install segment-anything"):
            make_segmenter(cfg)


def test_diffusion_backend_is_imported_lazily(tmp_path):
    from roboagent_study.augment.pipeline import make_inpainter

    cfg = AugmentConfig(inpainter="diffusion", diffusion_model=str(tmp_path))
    if importlib.util.find_spec("diffusers") is None:
        with pytest.raises(ImportError, match="pip install diffusers"):
            make_inpainter(cfg)


def _parser():
    from roboagent_study.augment.commands import add_commands

    parser = argparse.ArgumentParser(prog="roboagent-study")
    add_commands(parser.add_subparsers(dest="command", required=True))
    return parser


def test_cli_rejects_bad_options_before_work(tmp_path):
    parser = _parser()
    out = tmp_path / "out"
    args = parser.parse_args(["augment", str(tmp_path), str(out), "-n", "-3"])
    with pytest.raises(ValueError, match="-3"):
        args.handler(args)
    args = parser.parse_args(["augment", str(tmp_path), str(out), "--segmenter", "sam",
                              "--sam-checkpoint", str(tmp_path / "missing.pth")])
    with pytest.raises(FileNotFoundError, match="missing.pth"):
        args.handler(args)
    with pytest.raises(SystemExit):   # argparse refuses an unknown backend name itself
        parser.parse_args(["augment", str(tmp_path), str(out), "--inpainter", "nope"])
    assert not out.exists()


def test_cli_augments_a_folder(recorded, tmp_path, capsys):
    trial, _ = recorded
    src = write_trials(tmp_path / "in" / "demo.h5", [trial.slice_steps(0, 4)])
    params = tmp_path / "params.yaml"
    params.write_text("augment:\n  n: 3\n  prompts: [blue tiles]\n")
    parser = _parser()
    args = parser.parse_args(["augment", str(src.parent), str(tmp_path / "out"), "-n", "1", "--workers", "1",
                              "--params", str(params), "--modes", "background", "--no-progress"])
    assert args.handler(args) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["written"] == 1 and summary["frames"] == 4
    out = read_trial(tmp_path / "out" / "demo_aug00.h5")
    assert out.attrs["prompt"] == "blue tiles" and out.attrs["augment_mode"] == "background"


def test_cli_registers_in_the_main_parser_when_listed():
    from roboagent_study import cli

    if "roboagent_study.augment.commands" not in cli.COMMAND_MODULES:
        pytest.skip("the augment commands are not listed in cli.COMMAND_MODULES yet")
    args = cli.build_parser().parse_args(["augment", "in", "out"])
    assert args.handler is not None
