# %% [markdown]
# # 03 · Training: every run's curves, its budget, and success against training time
# Reads the train stages' curves (`results/training/<run>_metrics.csv`), the hyper-parameter
# searches (`results/search`) and the training-time snapshot evaluations; writes its figures and
# tables under `results/figures` and `results/tables` (`analysis/outputs.py` lists them).

# %% tags=["parameters"]
scale = None          # smoke | default | paper (None: params.yaml's `scale`)
params_file = "params.yaml"

# %%
from pathlib import Path

from roboagent_study.analysis import captions, generations, outputs, study, study_figs
from roboagent_study.analysis.figures import save_and_show, save_table, show_markdown
from roboagent_study.analysis.config import ReportConfig
from roboagent_study.analysis.training_figs import fig_training_curves
from roboagent_study.params import load_params
from roboagent_study.reference import paper_numbers

params = load_params(params_file, scale)
config = ReportConfig.from_dict(params["report"])
# a stale evaluation's rows (data, code or params changed upstream) are marked, as the report marks them
config, gens = generations.mark(config, "training_report")
out = Path(config.out)
figures, tables = out / "figures", out / "tables"
paper = paper_numbers()

# %% [markdown]
# ## Every run's training and validation loss

# %%
training = study.training_times(out / "training")   # wall times from results/timings/train_<run>.json (no dep)
save_and_show(fig_training_curves(study.training_curves(out / "training"), gens.stale_runs()),
              figures / "training_curves",
              captions.caption_training_curves(training, paper))
save_table(training, tables / "training_times")
training

# %% [markdown]
# ## Equal training: samples, epochs, steps and wall time per run, by budget group

# %%
budgets = study.budget_table(params, training)
save_table(budgets, tables / "budgets")
show_markdown(captions.caption_budgets(budgets))
budgets

# %% [markdown]
# ## Hyper-parameters as used beside the paper's, and the baselines' searches

# %%
hyperparameters = study.hyperparameter_table(params, config.hyperparameter_runs, paper["hyperparameters"], training)
save_table(hyperparameters, tables / "hyperparameters")
search = study.search_table(out / "search")
save_table(search, tables / "search")
search

# %% [markdown]
# ## Success against training time (the universal policy's snapshots, L1)

# %%
rows = study.load_rows(out / "evaluation", evals=config.training_time.values())
sweep = study.sweep_table(rows, config, "training_time", training=training)
save_table(sweep, tables / "training_time")
save_and_show(study_figs.draw("training_time", {"training_time": sweep}, config.stale), figures / "training_time",
              captions.caption_training_time(sweep, paper))
sweep

# %% [markdown]
# ## What more training bought: each step of the sweep, paired on the episodes both evaluated

# %%
doublings = study.training_doublings(rows, config, training)
save_table(doublings, tables / "training_doublings")
show_markdown(captions.caption_training_doublings(doublings))
doublings

# %%
outputs.check_written("03_training", out);
