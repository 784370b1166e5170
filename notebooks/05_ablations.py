# %% [markdown]
# # 05 · Ablations: FiLM, chunk size, number of augmentations (and data size)
# Each ablation's variants are runs of the same budget evaluated on the same episodes
# (`params.yaml`'s `report.ablations`); the data-size sweep goes beyond the paper.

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
config, gens = generations.mark(config, "ablations_report")
out = Path(config.out)
paper = paper_numbers()
evals = [*(ev for variants in config.ablations.values() for ev in variants.values()), *config.data_size.values()]
rows = study.load_rows(out / "evaluation", evals=evals)

# %% [markdown]
# ## FiLM against concatenation, chunk size, augmentations per frame

# %%
ablations = study.ablation_table(rows, config)
save_table(ablations, out / "tables" / "ablations")
save_and_show(study_figs.draw("ablations", {"ablations": ablations}, config.stale), out / "figures" / "ablations",
              captions.caption_ablations(ablations, paper))
ablations

# %% [markdown]
# ## Success against data size (beyond the paper)

# %%
data_size = study.sweep_table(rows, config, "data_size")
save_table(data_size, out / "tables" / "data_size")
save_and_show(study_figs.draw("data_size", {"data_size": data_size}, config.stale), out / "figures" / "data_size",
              captions.caption_data_size(data_size))

# %%
outputs.check_written("05_ablations", out);
