"""Sub-command of the augmentation step: ``roboagent-study augment IN_DIR OUT_DIR``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``augment`` sub-command on the CLI's sub-parsers."""
    from .config import INPAINTERS, MODES, SEGMENTERS  # light: no heavy imports

    p = subparsers.add_parser(
        "augment",
        help="multiply RoboSet trajectories with semantic augmentations (new object / background looks)",
        description="Write N augmented copies of every trajectory under IN_DIR to OUT_DIR (same "
        "layout, <stem>_augKK.h5; OUT_DIR may equal IN_DIR). Robot masks come from forward "
        "kinematics, the object from a segmenter prompted at the end-effector, the new looks from "
        "text prompts. Existing outputs are skipped, so an interrupted run resumes.",
    )
    p.add_argument("in_dir", type=Path, help="folder of RoboSet .h5 files (searched recursively) or one file")
    p.add_argument("out_dir", type=Path, help="where the augmented files go")
    p.add_argument("-n", "--n", type=int, default=None, help="augmented copies per trajectory (default 4)")
    p.add_argument("--prompts", nargs="+", default=None, metavar="TEXT", help="background prompt bank")
    p.add_argument("--object-prompts", nargs="+", default=None, metavar="TEXT", help="object prompt bank")
    p.add_argument("--modes", nargs="+", default=None, choices=MODES, help="modes cycled over the copies")
    p.add_argument("--segmenter", default=None, choices=SEGMENTERS, help="segmentation backend")
    p.add_argument("--sam-checkpoint", default=None, help="SegmentAnything checkpoint (--segmenter sam)")
    p.add_argument("--inpainter", default=None, choices=INPAINTERS, help="inpainting backend")
    p.add_argument("--diffusion-model", default=None, help="local diffusers inpainting model (--inpainter diffusion)")
    p.add_argument("--calibration", default=None, help="camera calibration JSON (default: the simulated kitchen)")
    p.add_argument("--seed", type=int, default=None, help="base seed (default 0)")
    p.add_argument("--workers", type=int, default=None, help="processes (default: every CPU core)")
    p.add_argument("--overwrite", action="store_true", help="recompute outputs that already exist")
    p.add_argument("--params", type=Path, default=None,
                   help="params.yaml whose 'augment' section gives the defaults (options override it)")
    p.add_argument("--section", default=None, metavar="DOTTED",
                   help="with --params: a section merged over `augment` (e.g. plasticity.augment)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--timings", type=Path, default=None, metavar="JSON",
                   help="append this run's frames and seconds to this log (outside OUT_DIR, whose files "
                        "depend on the inputs and settings alone)")
    p.set_defaults(handler=_augment)


#: Keys of params.yaml's augment section that belong to the pipeline stage, not to AugmentConfig.
PIPELINE_KEYS = ("out", "results", "measure")


def config_from_args(args: argparse.Namespace):
    """The :class:`AugmentConfig` of the options (over the params file's section, if given)."""
    from .config import AugmentConfig

    section: dict = {}
    if args.params is not None:
        from ..params import load_params, section_over

        if not args.params.is_file():
            raise FileNotFoundError(f"params file does not exist: {args.params}")
        section = section_over(load_params(args.params), "augment", args.section)  # at the params' scale
        for key in PIPELINE_KEYS:  # where the study's stage reads / writes, not augmenter settings
            section.pop(key, None)
    overrides = {"n": args.n, "prompts": args.prompts, "object_prompts": args.object_prompts,
                 "modes": args.modes, "segmenter": args.segmenter, "sam_checkpoint": args.sam_checkpoint,
                 "inpainter": args.inpainter, "diffusion_model": args.diffusion_model,
                 "calibration": args.calibration, "seed": args.seed, "workers": args.workers}
    section.update({k: v for k, v in overrides.items() if v is not None})
    if args.overwrite:
        section["overwrite"] = True
    return AugmentConfig.from_dict(section)


def _augment(args: argparse.Namespace) -> int:
    from .runner import augment_dataset  # lazy: keeps --help fast

    cfg = config_from_args(args)  # validated before any work starts
    if not args.in_dir.exists():
        raise FileNotFoundError(f"input does not exist: {args.in_dir}")
    summary = augment_dataset(args.in_dir, args.out_dir, cfg, progress=not args.no_progress, log=args.timings)
    print(json.dumps(summary.to_dict()))
    return 0
