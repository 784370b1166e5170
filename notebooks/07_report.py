# %% [markdown]
# # 07 · The study report: every claim's verdict, its power, the paper's numbers beside ours
# Judges each claim of the paper (`reference/paper_numbers.yaml`) from the episode rows and
# writes `results/REPORT.md` (linking the figures of notebooks 03-06 and the rollout GIFs) and
# `results/SUMMARY.md` (the measured figures). An evaluation that is missing shows as "not
# evaluated".

# %% tags=["parameters"]
scale = None          # smoke | default | paper (None: params.yaml's `scale`)
params_file = "params.yaml"

# %%
from pathlib import Path

import pandas as pd

import dataclasses

from roboagent_study.analysis import captions, claims, generations, outputs, protocol, report, study, study_figs, summary
from roboagent_study.analysis.config import ReportConfig
from roboagent_study.analysis.figures import save_and_show, save_table, show_markdown
from roboagent_study.augment.commands import PIPELINE_KEYS
from roboagent_study.augment.config import AugmentConfig
from roboagent_study.data.files import timings_path
from roboagent_study.params import load_params
from roboagent_study.reference import paper_numbers

params = load_params(params_file, scale)
config = ReportConfig.from_dict(params["report"])
out = Path(config.out)
paper = paper_numbers()

# %% [markdown]
# ## One generation?
# Every evaluation read here must come from the current data, code and params: DVC's records of each
# stage upstream of the report say so (`analysis/generations.py`). `report.generations: refuse` fails
# on a mixed set; `mark` writes an interim report whose banner and labels mark every stale row.

# %%
gens = generations.check(".", stage="report", evaluation_dir=out / "evaluation")
config = dataclasses.replace(config, stale=tuple(generations.enforce(gens, config.generations)))
show_markdown(gens.summary())

# %% [markdown]
# ## The study's tables, recomputed from the episode rows (as notebooks 03-06 wrote them)

# %%
rows = study.load_rows(out / "evaluation")
training = study.training_times(out / "training")   # wall times from results/timings/train_<run>.json (no dep)
tables = study.study_tables(rows, config, paper, training)
tables["search"] = study.search_table(out / "search")
tables["training_times"] = training
tables["hyperparameters"] = study.hyperparameter_table(params, config.hyperparameter_runs, paper["hyperparameters"],
                                                       training)
tables["budgets"] = study.budget_table(params, training)
plasticity = params.get("plasticity") or {}
tables["run_times"] = study.stage_times(
    training, study.load_eval_timings(out / "evaluation"),   # results/timings/eval_<eval>.json (no dep)
    study.read_json(Path(params["augment"]["results"]) / "timing.json"),   # its `dataset_run`
    study.read_json(timings_path("collect", out)),   # the data stages' times: apart from the data (no deps)
    extra=[*study.plasticity_times(study.read_json(timings_path("collect_plasticity", out)),
                                   study.read_json(timings_path("augment_plasticity", out))),
           *study.search_times(tables["search"])])

# %% [markdown]
# ## Claims and their verdicts

# %%
verdicts = claims.judge_claims(tables, config, paper, rows)
tables["claims"] = claims.claims_table(verdicts)
tables["paper_vs_ours"] = claims.paper_vs_ours(verdicts)
tables["power"] = claims.power_table(verdicts)
for name in ("claims", "paper_vs_ours", "power", "run_times"):
    save_table(tables[name], out / "tables" / name)
show_markdown(captions.caption_claims(tables["claims"]))
tables["claims"][["claim", "verdict", "parts"]]

# %% [markdown]
# ## The paper's numbers beside ours, and the power of each comparison

# %%
tables["paper_vs_ours"]

# %%
tables["power"]

# %% [markdown]
# ## Run time per stage

# %%
save_and_show(study_figs.draw("run_times", tables), out / "figures" / "run_times",
              captions.caption_run_times(tables["run_times"], config.time_budget_min, paper))

# %% [markdown]
# ## What the tasks and levels measure: held-out looks and the task audit (REPORT.md's protocol)

# %%
augment_config = AugmentConfig.from_dict({k: v for k, v in params["augment"].items()
                                          if k not in PIPELINE_KEYS})
sections = [protocol.held_out_markdown(augment_config.prompts, augment_config.object_prompts)]
audit_csv = Path(params["audit"]["out"]) / "audit.csv"
if audit_csv.is_file():
    sections.append(protocol.audit_markdown(pd.read_csv(audit_csv)))
show_markdown(sections[0])

# %% [markdown]
# ## REPORT.md and SUMMARY.md

# %%
gifs = sorted((out / outputs.VIDEOS).glob("*.gif"))
text = report.render_report(tables, verdicts, config, params["scale"], outputs.report_figures(out), protocol=sections,
                            videos=[g.relative_to(out).as_posix() for g in gifs], banner=gens.markdown())
print(report.write_report(out / "REPORT.md", text))
print(summary.write_summary(out, params))
outputs.check_written("07_report", out);
