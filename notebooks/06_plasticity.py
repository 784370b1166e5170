# %% [markdown]
# # 06 · Plasticity: a new task, the old tasks and activities before and after, and Heat Soup
# The universal policy fine-tuned on the held-out new task beside a single-task policy; the 38
# original tasks and the six activities before and after the fine-tuning; single-task against
# multi-task policies on Heat Soup. Which evals: `params.yaml`'s `report.plasticity` / `heat_soup`.

# %% tags=["parameters"]
scale = None          # smoke | default | paper (None: params.yaml's `scale`)
params_file = "params.yaml"

# %%
from pathlib import Path

from roboagent_study.analysis import captions, generations, outputs, study, study_figs
from roboagent_study.analysis.figures import save_and_show, save_table
from roboagent_study.analysis.config import ReportConfig
from roboagent_study.params import load_params
from roboagent_study.reference import paper_numbers

params = load_params(params_file, scale)
config = ReportConfig.from_dict(params["report"])
# a stale evaluation's rows (data, code or params changed upstream) are marked, as the report marks them
config, gens = generations.mark(config, "plasticity_report")
out = Path(config.out)
figures = out / "figures"
paper = paper_numbers()
rows = study.load_rows(out / "evaluation")
tables = {"plasticity_new_task": study.plasticity_new_task(rows, config),
          "plasticity_original": study.plasticity_original(rows, config),
          "plasticity_activities": study.plasticity_activities(rows, config),
          "heat_soup": study.heat_soup_table(rows, config)}
for name, table in tables.items():
    save_table(table, out / "tables" / name)

# %% [markdown]
# ## The new task at L1-L3

# %%
save_and_show(study_figs.draw("plasticity_new_task", tables, config.stale), figures / "plasticity_new_task",
              captions.caption_plasticity_new_task(tables["plasticity_new_task"], paper))
tables["plasticity_new_task"]

# %% [markdown]
# ## The original tasks, and the activities, before and after fine-tuning

# %%
save_and_show(study_figs.draw("plasticity_original", tables, config.stale), figures / "plasticity_original",
              captions.caption_plasticity_original(tables["plasticity_original"]))
save_and_show(study_figs.draw("plasticity_activities", tables, config.stale), figures / "plasticity_activities",
              captions.caption_plasticity_activities(tables["plasticity_activities"]))

# %% [markdown]
# ## Heat Soup: single-task against multi-task

# %%
save_and_show(study_figs.draw("heat_soup_single_vs_multi", tables, config.stale), figures / "heat_soup_single_vs_multi",
              captions.caption_heat_soup(tables["heat_soup"], paper))
tables["heat_soup"]

# %%
outputs.check_written("06_plasticity", out);
