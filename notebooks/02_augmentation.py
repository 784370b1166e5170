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
params_file = "params.yaml"   # the study's params; its `augment` section (at `scale`) drives this run
scale = None                  # None: params.yaml's own scale

# %%
from roboagent_study.params import load_params

params = load_params(params_file, scale)
section = dict(params["augment"])
data_dir = params["collect"]["out"]       # the demonstrations to augment
out_dir = section.pop("out")              # where the augmented copies go
results_dir = section.pop("results")
# measurement against the simulator's segmentation (recorded here; never an augmenter input)
measure = section.pop("measure")
measure_tasks, measure_seeds = measure["tasks"], measure["seeds"]
image_hw = params["collect"]["image_size"]
gallery_task, gallery_frame = measure["gallery_task"], measure.get("gallery_frame")
gallery_cameras = measure["gallery_cameras"]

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
from roboagent_study.augment.metrics import jsonable, measure_trial, split_headline, summarise, summarise_by
from roboagent_study.augment.pipeline import make_backends
from roboagent_study.augment.runner import augment_dataset, throughput
from roboagent_study.data.roboset import iter_trials, write_trials

results = Path(results_dir)
results.mkdir(parents=True, exist_ok=True)
cfg = AugmentConfig.from_dict(section)  # validated before any work starts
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
# throughput over every run that wrote into out_dir (a resumed run counts its earlier segments)
speed = throughput(out_dir)
copies = [p for p in Path(out_dir).rglob("*.h5")]
frames_now = sum(t.num_steps for p in copies for t in iter_trials(p, load_images=False, load_depth=False))
minutes = frames_now / speed["frames_per_s"] / 60 if speed["frames_per_s"] else 0.0
print(f"{frames_now} augmented frames in {len(copies)} files; {speed['frames_per_s']:.1f} frames/s measured "
      f"-> {minutes:.1f} min to write them on this machine")

# %%
(results / "rows.json").write_text(json.dumps(jsonable(rows), indent=1))
metrics = {**measured, "per_task": per_task, "dataset_run": run.to_dict(), "dataset_throughput": speed,
           "dataset_frames_per_s": speed["frames_per_s"], "dataset_frames": frames_now,
           "dataset_files": len(copies), "dataset_minutes": round(minutes, 2), "config": cfg.to_dict()}
headline, details = split_headline(metrics)   # DVC shows metrics.json: its scalars only
(results / "metrics.json").write_text(json.dumps(jsonable(headline), indent=1))
(results / "details.json").write_text(json.dumps(jsonable(details), indent=1))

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
