# %% [markdown]
# # 05 · The study report
# Reads every evaluation under `<report.out>/evaluation` (one `episodes.csv` per eval), the
# training metrics and the stage timings, and writes the paper's figures (`figures/`, PNG +
# PDF), the tables behind them (`tables/`) and `REPORT.md`: a verdict for every claim of the
# paper, every paper number beside ours, and the run time per stage. An evaluation that is
# missing shows as "not evaluated". Which evals play which part: `params.yaml`'s `report`.

# %% tags=["parameters"]
scale = None          # smoke | default | paper (None: params.yaml's `scale`)
params_file = "params.yaml"

# %%
from pathlib import Path

import pandas as pd

import dataclasses

from roboagent_study.analysis import claims, generations, protocol, report, study, study_figs, summary
from roboagent_study.augment.commands import PIPELINE_KEYS
from roboagent_study.augment.config import AugmentConfig
from roboagent_study.analysis.dataset_figs import save_figure, save_table
from roboagent_study.params import load_params
from roboagent_study.reference import paper_numbers

params = load_params(params_file, scale)
config = report.ReportConfig.from_dict(params["report"])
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
print(gens.markdown() or "one generation: every stage upstream of the report is up to date")

# %% [markdown]
# ## Episode rows, and the tables computed from them

# %%
rows = study.load_rows(out / "evaluation")
training = study.training_times(out / "training")
tables = study.study_tables(rows, config, paper, training)
tables["search"] = study.search_table(out / "search")
plasticity = params.get("plasticity") or {}
tables["run_times"] = study.stage_times(
    training, study.load_eval_timings(out / "evaluation"),
    study.read_json(Path(params["augment"]["results"]) / "details.json"),   # its `dataset_run`
    study.read_json(Path(params["collect"]["out"]) / "collect_summary.json"),
    extra=[*study.plasticity_times(study.read_json(Path(plasticity["collect"]["out"]) / "collect_summary.json"),
                                   study.read_json(Path(plasticity["augment"]["out"]) / "augment_log.json")),
           *study.search_times(tables["search"])])
tables["training_times"] = training
tables["hyperparameters"] = study.hyperparameter_table(params, config.hyperparameter_runs, paper["hyperparameters"],
                                                       training)
tables["budgets"] = study.budget_table(params, training)
tables["evaluations"]

# %% [markdown]
# ## Claims and their verdicts

# %%
verdicts = claims.judge_claims(tables, config, paper, rows)
tables["claims"] = claims.claims_table(verdicts)
tables["paper_vs_ours"] = claims.paper_vs_ours(verdicts)
tables["power"] = claims.power_table(verdicts)
tables["claims"][["claim", "verdict", "parts"]]

# %% [markdown]
# ## Figures and tables

# %%
figures = {}
for name, (fig_fn, table_name) in study_figs.FIGURES.items():
    png = save_figure(fig_fn(tables[table_name]), out / "figures" / name)[0]
    figures[name] = png.relative_to(out).as_posix()
for name, table in tables.items():
    save_table(table, out / "tables" / name)
sorted(figures)

# %% [markdown]
# ## What the tasks and levels measure: held-out looks and the task audit

# %%
augment_config = AugmentConfig.from_dict({k: v for k, v in params["augment"].items()
                                          if k not in PIPELINE_KEYS})
sections = [protocol.held_out_markdown(augment_config.prompts, augment_config.object_prompts)]
audit_csv = Path(params["audit"]["out"]) / "audit.csv"
if audit_csv.is_file():
    sections.append(protocol.audit_markdown(pd.read_csv(audit_csv)))
print("\n".join(sections))

# %% [markdown]
# ## REPORT.md

# %%
text = report.render_report(tables, verdicts, config, params["scale"], figures, protocol=sections,
                            banner=gens.markdown())
print(report.write_report(out / "REPORT.md", text))

# %% [markdown]
# ## SUMMARY.md: the measured figures (success, run times, speeds) the README links to

# %%
print(summary.write_summary(out, params))
