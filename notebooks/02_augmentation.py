# %% tags=["parameters"]
params_file = "params.yaml"   # the study's params; its `augment` section (at `scale`) drives this run
scale = None                  # None: params.yaml's own scale

# %%
from pathlib import Path

from roboagent_study.params import load_params

params = load_params(params_file, scale)
section = dict(params["augment"])
out_dir = Path(section.pop("out"))        # the augment stage's data set: read here, never written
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
# text prompts and kept consistent through each trajectory. The `augment` stage
# (`roboagent-study augment`) wrote the augmented data set; this notebook measures the masks on
# freshly recorded demonstrations, reads the stage's log and draws the figures. Its measures go to
# `metrics.json`, `details.json` and `rows.json` (the same bytes on every re-run); speeds and times
# to `timing.json`, which no stage depends on.

# %%
import json
import math

from IPython.display import Image, Markdown, display

from roboagent_study.analysis.augmentation_figs import fig_augmentation, fig_mask_quality
from roboagent_study.analysis.figures import save_figure
from roboagent_study.augment.config import AugmentConfig
from roboagent_study.augment.gallery import make_gallery, save_gallery
from roboagent_study.augment.measure import record_episode
from roboagent_study.augment.metrics import (jsonable, measure_trial, split_headline, split_timings, summarise,
                                            summarise_by)
from roboagent_study.augment.pipeline import make_backends
from roboagent_study.augment.runner import read_log, throughput
from roboagent_study.data.files import timings_path, write_json_atomic
from roboagent_study.data.roboset import iter_trials

results = Path(results_dir)
results.mkdir(parents=True, exist_ok=True)
cfg = AugmentConfig.from_dict(section)  # validated before any work starts
backends = make_backends(cfg)


def num(value, spec=".2f"):
    """A measured number for the text; "n/a" where nothing was measurable (NaN / None)."""
    return "n/a" if value is None or (isinstance(value, float) and math.isnan(value)) else format(value, spec)


# %% [markdown]
# ## The augmented data set: what the augment stage wrote, and how fast

# %%
log_path = timings_path("augment")    # the augment stage's run log (dvc.yaml: --timings)
if not log_path.is_file():
    raise FileNotFoundError(f"{log_path} is missing: the augment stage (dvc repro augment) writes the data set "
                            f"and its log before this notebook runs")
log = read_log(log_path)
speed = throughput(log_path)   # every logged run: a resumed run counts its earlier segments
# the stage's record: its runs into out_dir added up (read by the report's stage-time table)
dataset_run = {"runs": len(log), "written": sum(r["written"] for r in log), "frames": speed["frames"],
               "seconds": speed["seconds"], "frames_per_s": speed["frames_per_s"]}
copies = sorted(out_dir.rglob("*.h5"))
frames_now = sum(t.num_steps for p in copies for t in iter_trials(p, load_images=False, load_depth=False))
minutes = frames_now / speed["frames_per_s"] / 60 if speed["frames_per_s"] else 0.0
copies_word = "copy" if cfg.n == 1 else "copies"
display(Markdown(
    f"The augment stage wrote **{len(copies)} augmented files** ({frames_now} frames, {cfg.n} {copies_word} of "
    f"{cfg.fraction:.0%} of the demonstration files, modes {', '.join(cfg.modes)}) in {len(log)} logged run(s): "
    f"{num(speed['frames_per_s'], '.1f')} augmented frames per second, so "
    f"**{num(minutes, '.1f')} min** to write them on this machine (segmenter `{cfg.segmenter}`, inpainter "
    f"`{cfg.inpainter}`). The paper augments offline with SegmentAnything and a diffusion inpainter and "
    f"states no augmentation time."))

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

# %%
metrics = {**measured, "per_task": per_task, "dataset_run": dataset_run, "dataset_throughput": speed,
           "dataset_frames_per_s": speed["frames_per_s"], "dataset_frames": frames_now,
           "dataset_files": len(copies), "dataset_minutes": round(minutes, 2), "config": cfg.to_dict()}
measures, timings = split_timings(metrics)     # speeds and times: timing.json, read by no stage
headline, details = split_headline(measures)   # DVC shows metrics.json: its scalars only
write_json_atomic(results / "rows.json", jsonable({k: v for k, v in rows.items() if k != "timing"}))
write_json_atomic(results / "metrics.json", jsonable(headline))
write_json_atomic(results / "details.json", jsonable(details))
write_json_atomic(results / "timing.json", jsonable({**timings, "rows": rows["timing"]}))

# %% [markdown]
# ## How good the masks are

# %%
cams = measured["robot_mask_iou_per_camera"]
per_cam = ", ".join(f"{c} {num(v)}" for c, v in cams.items())
obj_cams = ", ".join(f"{c} {num(v)}" for c, v in measured["object_mask_iou_per_camera"].items())
display(Markdown(
    f"**Mask quality against the simulator's segmentation** ({len(recorded)} demonstration(s) recorded for this "
    f"measurement: {len(measure_tasks)} task(s) x {len(measure_seeds)} seed(s); the segmentation only scores "
    f"the masks, the augmenter never sees it). The robot mask from forward kinematics reaches a mean IoU of "
    f"**{num(measured['robot_mask_iou'])}** ({per_cam}); the interaction-object mask from the `{cfg.segmenter}` "
    f"segmenter prompted at the end-effector **{num(measured['object_mask_iou'])}** ({obj_cams}; n/a: the "
    f"object is not in that camera's view). In the "
    f"augmented copies {num(measured['robot_preservation'], '.1%')} of the robot's pixels are left unchanged, "
    f"and on the fixed cameras the painted region overlaps itself from one frame to the next with IoU "
    f"{num(measured['temporal_mask_iou'])} (colour change {num(measured['temporal_color_change'], '.1f')} "
    f"against {num(measured['temporal_color_change_original'], '.1f')} in the original images). The paper "
    f"shows its SegmentAnything masks as pictures only and reports no mask quality."))
save_figure(fig_mask_quality(rows["masks"]), results / "mask_quality")
display(Image(filename=str(results / "mask_quality.png")))

# %% [markdown]
# ## The augmentation figure: (a) the scene around the robot changing, (b) the interaction object

# %%
g_trial = recorded.get((gallery_task, measure_seeds[0])) or record_episode(gallery_task, measure_seeds[0],
                                                                         image_hw=tuple(image_hw))[0]
gallery = make_gallery(g_trial, cfg, backends, f"{gallery_task}/gallery", gallery_frame,
                       cameras=tuple(gallery_cameras))
save_gallery(results / "gallery.npz", gallery)
display(Markdown(
    f"**The paper's Fig. \"Illustration of the data augmentations\"**: (a) the scene around the robot and the "
    f"interaction object changing, (b) the interaction object alone changing. Here frame {gallery['frame']} of "
    f"`{gallery_task}` (seed {measure_seeds[0]}), cameras {', '.join(gallery['cameras'])}: "
    f"{len(gallery['background'])} background prompts (e.g. \"{gallery['background'][0][0]}\") and "
    f"{len(gallery['object'])} object prompts (e.g. \"{gallery['object'][0][0]}\"), painted by the "
    f"`{cfg.inpainter}` inpainter while the robot stays as recorded."))
save_figure(fig_augmentation(gallery), results / "augmentation")
display(Image(filename=str(results / "augmentation.png")))
