# `make repro` runs the study, `make test` runs the tests (all of them; `make test-fast` leaves out
# the slow ones), `make lab` opens the notebooks in JupyterLab; each sets up .venv first.
PY ?= python3.11
VENV := .venv
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl
export HF_HUB_OFFLINE = 1
export TOKENIZERS_PARALLELISM = false

.PHONY: setup test test-fast repro lab clean-venv

# torch's CPU build (constraints.txt: torch==2.13.0+cpu) lies in a local wheel folder on this machine
# (pip finds it through PIP_FIND_LINKS or its config; uv is told where). Elsewhere, point FIND_LINKS at
# a folder holding that wheel, or at PyTorch's CPU wheel page: make FIND_LINKS=https://download.pytorch.org/whl/torch/
FIND_LINKS ?= $(or $(PIP_FIND_LINKS),$(wildcard /opt/wheels))

# uv installs the project (~1 min from an empty cache; pip took ~3) under constraints.txt, the versions
# the committed study ran with; it byte-compiles what it installs, on every core (with
# PYTHONDONTWRITEBYTECODE set, as on this machine, nothing is compiled later, so every process would
# compile torch from source again)
$(STAMP): pyproject.toml constraints.txt
	test -d $(VENV) || $(PY) -m venv $(VENV)
	$(VENV)/bin/pip install -q uv==0.13.15
	$(VENV)/bin/uv pip install -q --python $(VENV)/bin/python --compile-bytecode \
	  $(foreach l,$(FIND_LINKS),--find-links $(l)) -c constraints.txt -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q -n 2 --dist loadgroup --durations=15 $(PYTEST_ARGS)   # two processes (the smoke pipeline beside the rest); the slowest listed: a 15-minute budget

test-fast: $(STAMP)
	$(VENV)/bin/python -m pytest -q -n 2 --dist loadgroup -m "not slow" $(PYTEST_ARGS)

# a 30-second benchmark of this machine and the study's estimated time on it first; then dvc repro; each
# call's wall clock and machine (CPU kind, samples/s) are appended to results/repro_calls.csv: a study
# that spans sittings sums its calls from there (src/roboagent_study/repro.py)
repro: $(STAMP)
	. $(VENV)/bin/activate && python -m roboagent_study.repro $(DVC_ARGS)

# notebooks/*.py open as notebooks, their executed copies beside them (notebooks/executed -> results/notebooks);
# kernels start at the repo root, or in build/scratch/NN/ where a notebook's stage lacks inputs (a fresh clone)
lab: $(STAMP)
	$(VENV)/bin/jupyter lab --config=notebooks/lab/jupyter_lab_config.py $(LAB_ARGS)

clean-venv:
	rm -rf $(VENV)
