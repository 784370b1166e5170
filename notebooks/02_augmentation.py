# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% tags=["parameters"]
data_dir = "data/roboset"          # RoboSet files to augment; "" or missing: a small recorded set
out_dir = "data/roboset_augmented"  # where the augmented copies go (may equal data_dir)
results_dir = "results/augmentation"
n = 4                               # augmented copies per trajectory
modes = ["object", "background"]
segmenter = "region_growing"
inpainter = "procedural"
workers = 0                         # 0: every core
seed = 0
# measurement against the simulator's segmentation (recorded here; never an augmenter input)
measure_tasks = ["pick_butter_drawer", "pick_bowl_table", "place_butter_table", "pick_cup_table",
                 "wipe_counter_r2l", "uncap_jar", "slide_open_drawer", "flap_open_oven"]
measure_seeds = [0, 1]
image_hw = [96, 168]
gallery_task = "pick_bowl_table"
gallery_frame = None                # None: where the object shows most
gallery_cameras = ["left", "wrist"]

# %% [markdown]
# # Semantic augmentation (paper: "Data Augmentation", appendix "Details on Semantic Augmentations")
# Robot masks from forward kinematics and the camera calibration, the interaction object from a
# segmenter prompted at the end-effector, background regions that overlap neither, repainted from
# text prompts and kept consistent through each trajectory.

# %%
import json
from pathlib import Path

from roboagent_study.analysis.augmentation_figs import fig_augmentation, fig_mask_quality
from roboagent_study.augment.config import AugmentConfig
from roboagent_study.augment.gallery import make_gallery, save_gallery
from roboagent_study.augment.measure import record_episode
from roboagent_study.augment.metrics import jsonable, measure_trial, summarise, summarise_by
from roboagent_study.augment.pipeline import make_backends
from roboagent_study.augment.runner import augment_dataset
from roboagent_study.data.roboset import write_trials

results = Path(results_dir)
results.mkdir(parents=True, exist_ok=True)
cfg = AugmentConfig(n=n, modes=tuple(modes), segmenter=segmenter, inpainter=inpainter, workers=workers, seed=seed)
backends = make_backends(cfg)

# %% [markdown]
# ## Mask quality, robot preservation, temporal consistency (measured on recorded demonstrations)

# %%
rows = {"masks": [], "copies": [], "timing": []}
recorded = {}
for task in measure_tasks:
    for s in measure_seeds:
        trial, truth = record_episode(task, s, image_hw=tuple(image_hw))
        recorded[(task, s)] = trial
        r = measure_trial(trial, truth, cfg, backends, f"{task}/seed{s}", task=task, seed=s)
        for k in rows:
            rows[k] += r[k]
measured = summarise(rows)
per_task = summarise_by(rows, "task")
print(json.dumps(jsonable(measured), indent=1))

# %% [markdown]
# ## Augmenting a dataset (parallel, resumable): throughput

# %%
source = Path(data_dir) if data_dir else None
if source is None or not source.exists():
    source = Path(out_dir) / "_source"
    for (task, s), trial in recorded.items():
        write_trials(source / task / f"{task}_seed{s}.h5", [trial], {"task_name": task})
run = augment_dataset(source, out_dir, cfg)
print(run.to_dict())

# %%
(results / "rows.json").write_text(json.dumps(jsonable(rows), indent=1))
metrics = {**measured, "per_task": per_task, "dataset_run": run.to_dict(),
           "dataset_frames_per_s": run.frames_per_s, "config": cfg.to_dict()}
(results / "metrics.json").write_text(json.dumps(jsonable(metrics), indent=1))

# %% [markdown]
# ## The augmentation figure: (a) the scene around the robot changing, (b) the interaction object

# %%
g_trial = recorded.get((gallery_task, measure_seeds[0])) or record_episode(gallery_task, measure_seeds[0],
                                                                         image_hw=tuple(image_hw))[0]
gallery = make_gallery(g_trial, cfg, backends, f"{gallery_task}/gallery", gallery_frame,
                       cameras=tuple(gallery_cameras))
save_gallery(results / "gallery.npz", gallery)
fig = fig_augmentation(gallery)
fig.savefig(results / "augmentation.png", dpi=200)
fig.savefig(results / "augmentation.pdf")
fig = fig_mask_quality(rows["masks"])
fig.savefig(results / "mask_quality.png", dpi=200)
fig.savefig(results / "mask_quality.pdf")
