# %% [markdown]
# # 01 · The simulated RoboSet
# Generated from the demonstrations under `collect.out` (see `params.yaml`): the dataset
# landscape table, the skill distribution, the expert's failures while collecting, sample
# demonstrations and the activity table.

# %% tags=["parameters"]
scale = None          # smoke | default | paper (None: params.yaml's `scale`)
params_file = "params.yaml"

# %%
from pathlib import Path

import pandas as pd

from roboagent_study.analysis.dataset_captions import (caption_collect_failures, caption_sample_demonstration,
                                                       caption_skill_distribution)
from roboagent_study.analysis.dataset_figs import fig_collect_failures, fig_sample_demonstration, fig_skill_distribution
from roboagent_study.analysis.figures import save_and_show, save_table, show_markdown
from roboagent_study.data.report import (EXPERT_FAILURE_FLAG, collect_attempts, dataset_summary, landscape_rows,
                                         read_collect_summary, skill_distribution)
from roboagent_study.data.roboset import find_files, iter_named_trials, read_file_attrs
from roboagent_study.params import load_params
from roboagent_study.reference import paper_numbers
from roboagent_study.sim.tasks import ACTIVITIES, ACTIVITY_TITLES, SKILLS, TASKS

params = load_params(params_file, scale)
data_dir = Path(params["collect"]["out"])
out = Path(params["dataset_report"]["out"])
paper = paper_numbers()

# %%
summary = dataset_summary(data_dir)
{k: v for k, v in summary.items() if not isinstance(v, dict)}

# %% [markdown]
# ## Dataset landscape (paper's table, with our row computed from the files)

# %%
landscape = pd.DataFrame(landscape_rows(summary, paper["dataset"]["landscape_table"]))
save_table(landscape, out / "landscape")
landscape

# %% [markdown]
# ## Skill distribution

# %%
skills = pd.DataFrame(skill_distribution(summary, SKILLS))
save_table(skills, out / "skill_distribution")
save_and_show(fig_skill_distribution(skills), out / "skill_distribution", caption_skill_distribution(skills, paper))

# %% [markdown]
# ## The expert's failures while collecting
# Collect keeps only the demonstrations the scripted expert solved and replaces a failure by a
# further seed; per task, its own attempts, kept and failed (`collect_summary.json`). A task above
# the flag is one whose expert the study has to fix or explain (`roboagent-study expert-check`
# replays these attempts).

# %%
collect_run = read_collect_summary(data_dir)
failures = pd.DataFrame(collect_attempts(collect_run, {t: TASKS[t].skill for t in TASKS}) if collect_run else [])
if collect_run is None:
    show_markdown(f"No `collect_summary.json` under `{data_dir}`: these files were not collected here.")
else:
    save_table(failures, out / "collect_failures")
    save_and_show(fig_collect_failures(failures, EXPERT_FAILURE_FLAG), out / "collect_failures",
                  caption_collect_failures(failures, EXPERT_FAILURE_FLAG, collect_run))
failures

# %% [markdown]
# ## Sample demonstrations (four views across, five time steps down)

# %%
files = find_files(data_dir)
for task in params["dataset_report"]["sample_tasks"]:
    match = [f for f in files if read_file_attrs(f).get("task_name") == task]
    if not match:
        continue
    _, trial = next(iter_named_trials(match[0], load_depth=False))
    frames = {c: trial.rgb(c) for c in ("left", "right", "top", "wrist")}
    save_and_show(fig_sample_demonstration(frames, TASKS[task].instruction), out / f"sample_{task}",
                  caption_sample_demonstration(task, TASKS[task].instruction, len(frames["left"]), paper))

# %% [markdown]
# ## Activities and their tasks

# %%
rows = []
for key, names in ACTIVITIES.items():
    for i, n in enumerate(names, 1):
        rows.append({"activity": ACTIVITY_TITLES[key], "step": i, "task": n, "skill": TASKS[n].skill,
                     "instruction": TASKS[n].instruction, "trajectories": summary["per_task"].get(n, 0)})
activities = pd.DataFrame(rows)
save_table(activities, out / "activities")
activities
