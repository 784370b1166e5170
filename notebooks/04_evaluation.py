# %% [markdown]
# # 04 · Evaluation: L1-L4 of every method, per activity and skill, robustness, whole activities
# Reads every evaluation's episode rows (`results/evaluation/<eval>/episodes.csv`; which eval
# plays which part: `params.yaml`'s `report`), the recorded rollouts of the universal policy
# and the task audit. Writes its figures and tables, and a few rollout GIFs (`results/videos`,
# kept in git under `report.videos_max_mb`).

# %% tags=["parameters"]
scale = None          # smoke | default | paper (None: params.yaml's `scale`)
params_file = "params.yaml"

# %%
from pathlib import Path

import pandas as pd
from IPython.display import Image, display

from roboagent_study.analysis import captions, generations, outputs, protocol, study, study_figs, videos
from roboagent_study.analysis.figures import save_and_show, save_table, show_markdown
from roboagent_study.analysis.config import ReportConfig
from roboagent_study.params import load_params
from roboagent_study.reference import paper_numbers

params = load_params(params_file, scale)
config = ReportConfig.from_dict(params["report"])
# a stale evaluation's rows (data, code or params changed upstream) are marked, as the report marks them
config, gens = generations.mark(config, "evaluation_report")
out = Path(config.out)
figures = out / "figures"
paper = paper_numbers()

# %% [markdown]
# ## The evaluations found, and the tables computed from their rows

# %%
rows = study.load_rows(out / "evaluation")
tables = study.study_tables(rows, config, paper)
for name in outputs.NOTEBOOK_OUTPUTS["04_evaluation"]["tables"]:
    save_table(tables[name], out / "tables" / name)
tables["evaluations"]

# %% [markdown]
# ## L1: MT-ACT and the baselines

# %%
main = tables["main_by_level"]
save_and_show(study_figs.draw("l1_comparison", tables, config.stale), figures / "l1_comparison",
              captions.caption_l1(main, paper))

# %% [markdown]
# ## L1-L3, and the new kitchen (L4)

# %%
save_and_show(study_figs.draw("levels_l1_l3", tables, config.stale), figures / "levels_l1_l3",
              captions.caption_levels(main, paper))
save_and_show(study_figs.draw("l4", tables, config.stale), figures / "l4", captions.caption_l4(main, paper))

# %% [markdown]
# ## Per activity, per skill, and the universal policy per task

# %%
save_and_show(study_figs.draw("activities_by_level", tables, config.stale), figures / "activities_by_level",
              captions.caption_activities(tables["activity_by_level"], paper, config.roles["mt_act"],
                                          config.roles["mt_act_noaug"]))
save_and_show(study_figs.draw("skills", tables, config.stale), figures / "skills",
              captions.caption_skills(tables["skill_by_level"]))
save_and_show(study_figs.draw("universal_per_task", tables, config.stale), figures / "universal_per_task",
              captions.caption_universal(tables["universal_per_task"], paper))

# %% [markdown]
# ## Robustness, and whole activities in one episode

# %%
save_and_show(study_figs.draw("robustness", tables, config.stale), figures / "robustness",
              captions.caption_robustness(tables["robustness"], paper))
save_and_show(study_figs.draw("whole_activities", tables, config.stale), figures / "whole_activities",
              captions.caption_whole_activities(tables["whole_activities"]))

# %% [markdown]
# ## Rollouts: the GIFs kept in git, and a strip of one of them

# %%
universal = config.roles["mt_act"]
kept = videos.keep_videos(videos.choose_videos(out / "evaluation" / universal / "videos", config.videos_per_level),
                          out / outputs.VIDEOS, int(config.videos_max_mb * videos.MB))
show_markdown(f"{len(kept)} rollout GIFs of `{universal}` kept, {sum(p.stat().st_size for p in kept) / 1e6:.2f} MB "
              f"in all (cap {config.videos_max_mb:g} MB).")
for gif in kept:
    display(Image(filename=str(gif)))
frames = videos.read_gif(kept[0]) if kept else []
level = kept[0].name.split("_")[0] if kept else "L1"
save_and_show(study_figs.fig_rollout_strip(frames, kept[0].stem if kept else ""), figures / "rollout_strip",
              captions.caption_rollout(kept[0].name if kept else None, level, len(frames),
                                       videos.rollout_success(rows, universal, kept[0].name) if kept else None))

# %% [markdown]
# ## What the tasks measure: the task audit

# %%
audit_csv = Path(params["audit"]["out"]) / "audit.csv"
show_markdown(protocol.audit_markdown(pd.read_csv(audit_csv)) if audit_csv.is_file()
              else f"No task audit at {audit_csv} (0 rows).")

# %%
outputs.check_written("04_evaluation", out);
