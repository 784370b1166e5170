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
checkpoint = None            # a training run folder or checkpoint file; None with a stand-in method
method = "expert"            # registered policy name (checked against the checkpoint) or expert / hold
run_name = None              # label of the run in result rows (default: its folder name)
levels = ["L1"]              # any of train, L1, L2, L3, L4
episodes = 2                 # per task and level (the paper: 10)
tasks = None                 # None: every task of each level
activities = []              # whole activities, e.g. ["heat_soup"] or ["all"]
conditions = ["none"]        # none, blocked_1, blocked_2, blocked_3, perturbed
workers = 0                  # 0: all cores
envs_per_worker = 1          # lockstep envs per batched policy call
image_size = None            # None: the policy's image_hw, else the env default
horizon = None               # None: each task's own horizon
device = "cpu"
videos_per_level = 2
out_dir = None               # None: results/evaluation/<run>
params_file = "params.yaml"        # relative to the repository root

# %% [markdown]
# # Evaluate one trained run
#
# Rolls the policy out at the requested generalization levels (L1 poses and lighting, L2 new
# backgrounds and distractors, L3 held-out tasks, L4 the unseen kitchen) and robustness
# conditions, in parallel workers. Every episode is a row of `episodes.csv`; the tables and
# figures below are computed from those rows only.

# %%
from pathlib import Path

from roboagent_study.analysis import eval_tables
from roboagent_study.evaluation import metrics
from roboagent_study.evaluation.config import EvalConfig
from roboagent_study.evaluation.policy_loader import policy_spec
from roboagent_study.evaluation.runner import evaluate

# The repository root, whether this runs from notebooks/ (papermill) or from the root.
ROOT = next(p for p in (Path.cwd(), *Path.cwd().parents) if (p / "pyproject.toml").is_file())

config = EvalConfig.from_params(
    ROOT / params_file, levels=levels, episodes=episodes, tasks=tasks, activities=activities, conditions=conditions,
    workers=workers, envs_per_worker=envs_per_worker, image_size=image_size, horizon=horizon, device=device,
    videos_per_level=videos_per_level)
source, info = policy_spec(method, checkpoint, config.device, run_name)
if info.get("image_hw") and config.image_size is None:
    config.image_size = tuple(info["image_hw"])
out = Path(out_dir) if out_dir else ROOT / "results" / "evaluation" / source.run
result = evaluate(config, source, out, progress=True, log=print)
print(f"{len(result.new_rows)} new episodes, {result.skipped} resumed, {len(result.errors)} failed")

# %% [markdown]
# ## Success by level and condition (95% Wilson intervals)

# %%
tables = eval_tables.write_tables(result.rows, out / "tables")
by_level = metrics.level_table(result.rows)
by_level

# %%
fig_dir = out / "figures"
fig_dir.mkdir(parents=True, exist_ok=True)
fig = eval_tables.fig_success_by_level(metrics.method_table(result.rows), condition=config.conditions[0])
fig.savefig(fig_dir / "success_by_level.png", dpi=150)
if len(config.conditions) > 1:
    eval_tables.fig_success_by_condition(metrics.condition_table(result.rows)).savefig(
        fig_dir / "success_by_condition.png", dpi=150)

# %% [markdown]
# ## Per task, and whole activities

# %%
metrics.task_table(result.rows)

# %%
activity_progress = metrics.activity_progress_table(result.rows)
if not activity_progress.empty:
    eval_tables.fig_activity_progress(activity_progress).savefig(fig_dir / "activity_progress.png", dpi=150)
metrics.activity_table(result.rows)

# %% [markdown]
# ## Throughput and where the time goes

# %%
eval_tables.fig_time_split(result.timing).savefig(fig_dir / "time_split.png", dpi=150)
{k: result.timing[k] for k in ("episodes_per_min", "render_share", "sim_share", "policy_share", "reset_share")
 if k in result.timing}

# %%
print("videos:", *[str(p) for p in result.videos], sep="\n  ")
