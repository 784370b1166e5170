"""Every run resolves under every scale, the `paper` scale is the paper's recipe for all of them,
and $ROBOAGENT_SCALE cannot make a DVC stage run a scale params.yaml does not record."""

from pathlib import Path

import pytest
import yaml

from roboagent_study.params import SCALES, load_params
from roboagent_study.policies.registry import make_config
from roboagent_study.reference import paper_numbers
from roboagent_study.sim.task_sets import builtin_task_sets
from roboagent_study.training.train import RUN_SECTIONS, config_from_params
from roboagent_study.training.trainer import TrainerConfig

PARAMS = Path(__file__).resolve().parents[1] / "params.yaml"
#: Which of the paper's hyper-parameter tables each policy trains with. The paper states MT-ACT's
#: and RT-1's; BeT was searched over RT-1's grid, VIL and CACTI take MT-ACT's (params.yaml says why).
RECIPE = {"mt_act": "mt_act", "single_task_act": "mt_act", "vil": "mt_act", "cacti": "mt_act",
          "rt1": "rt1", "bet": "rt1"}


def _runs(params):
    return [run for section in RUN_SECTIONS for run in (params.get(section) or {})]


@pytest.mark.parametrize("scale", SCALES)
def test_every_run_resolves_to_valid_configs(scale, monkeypatch):
    monkeypatch.delenv("ROBOAGENT_SCALE", raising=False)
    params = load_params(PARAMS, scale)
    runs = _runs(params)
    assert len(runs) >= 15
    for run in runs:
        config = config_from_params(params, run)
        TrainerConfig.from_dict(config["trainer"])
        make_config(config["policy"]["name"], config["policy"]["params"])


def test_paper_scale_trains_every_run_with_the_papers_recipe(monkeypatch):
    monkeypatch.delenv("ROBOAGENT_SCALE", raising=False)
    paper = paper_numbers()["hyperparameters"]
    params = load_params(PARAMS, "paper")
    wrong = {}
    for run in _runs(params):
        config = config_from_params(params, run)
        policy = config["policy"]["name"]
        table = paper[RECIPE[policy]]
        t = TrainerConfig.from_dict(config["trainer"])
        got = {"trajectory_epochs": t.max_trajectory_epochs, "epochs": t.epochs, "max_steps": t.max_steps,
               "time_budget_min": t.time_budget_min, "batch_size": t.batch_size, "lr": t.lr}
        # the paper's epochs as its release counts them: one sample per training trajectory
        want = {"trajectory_epochs": paper["mt_act"]["epochs"], "epochs": paper["mt_act"]["epochs"], "max_steps": None,
                "time_budget_min": None, "batch_size": table["batch_size"], "lr": table["learning_rate"]}
        if got != want:
            wrong[run] = {k: (got[k], want[k]) for k in got if got[k] != want[k]}
    assert not wrong, f"runs not on the paper's recipe under scale=paper ((got, paper)): {wrong}"


def test_default_scale_keeps_the_cpu_budgets(monkeypatch):
    """The paper profile overrides the runs only at its own scale."""
    monkeypatch.delenv("ROBOAGENT_SCALE", raising=False)
    params = load_params(PARAMS, "default")
    abl = config_from_params(params, "abl_base")["trainer"]
    samples = params["budgets"]["ablation"]["samples"]
    assert abl["time_budget_min"] is None and abl["max_steps"] == -(-samples // abl["batch_size"])
    assert config_from_params(params, "vil")["trainer"]["lr"] == 3.0e-4


def test_scale_variable_is_refused_inside_a_dvc_stage(monkeypatch):
    monkeypatch.setenv("ROBOAGENT_SCALE", "smoke")
    assert load_params(PARAMS)["scale"] == "smoke"  # by hand: the variable picks the scale
    monkeypatch.setenv("DVC_STAGE", "train@mt_act")
    with pytest.raises(ValueError, match=r"ROBOAGENT_SCALE='smoke'.*records scale 'default'.*train@mt_act"):
        load_params(PARAMS)
    assert load_params(PARAMS, "smoke")["scale"] == "smoke"  # an explicit --scale is in the stage's cmd
    monkeypatch.setenv("ROBOAGENT_SCALE", "default")  # the recorded scale: nothing is hidden
    assert load_params(PARAMS)["scale"] == "default"


def test_every_params_mapping_has_keys_dvc_can_sort():
    """DVC sorts each params section's keys when it records them in dvc.lock: a mapping with
    both number and word keys (e.g. ``{4: a, final: b}``) fails every stage that lists it."""
    import yaml

    def walk(node, where):
        if isinstance(node, dict):
            try:
                sorted(node)
            except TypeError:
                raise AssertionError(f"params.yaml {where}: keys of mixed types {list(node)}") from None
            for k, v in node.items():
                walk(v, f"{where}.{k}" if where else str(k))
        elif isinstance(node, list):
            for i, v in enumerate(node):
                walk(v, f"{where}[{i}]")

    walk(yaml.safe_load(PARAMS.read_text()), "")


def test_aliased_sections_load_as_separate_copies(tmp_path, monkeypatch):
    """params.yaml writes the ablation recipe once (``<<: *abl``): YAML loads an alias as the very
    object it names, so a stage editing one run's dict would edit every run that shares it."""
    monkeypatch.delenv("ROBOAGENT_SCALE", raising=False)
    path = tmp_path / "params.yaml"
    path.write_text("runs:\n  a: &r {data: {tasks: [x]}}\n  b: {<<: *r, policy: p}\n  c: *r\n")
    runs = load_params(path, "default")["runs"]
    runs["a"]["data"]["tasks"].append("y")
    assert runs["b"]["data"] == {"tasks": ["x"]} and runs["c"]["data"] == {"tasks": ["x"]}


@pytest.mark.parametrize("scale", SCALES)
def test_each_ablation_run_is_abl_base_with_its_own_change(scale, monkeypatch):
    """The ablations differ from abl_base in the one setting they ablate and nothing else."""
    monkeypatch.delenv("ROBOAGENT_SCALE", raising=False)
    params = load_params(PARAMS, scale)
    base = config_from_params(params, "abl_base")
    changed = {"abl_film_off": {("policy", "film")}, "abl_chunk10": {("policy", "chunk_size")},
               "abl_chunk40": {("policy", "chunk_size")}, "abl_aug0": {("data", "augmented_copies")},
               "abl_aug1": {("data", "augmented_copies")}}
    for run, want in changed.items():
        config = config_from_params(params, run)
        got = {(part, k) for part in ("policy", "trainer", "data")
               for k in set(config[part]) | set(base[part])
               if part != "policy" and config[part].get(k) != base[part].get(k)}
        got |= {("policy", k) for k in config["policy"]["params"]
                if config["policy"]["params"][k] != base["policy"]["params"].get(k)}
        assert got == want, (run, got)


def test_task_set_references_have_one_spelling(monkeypatch):
    """A set is `$name` among a task list's entries; the string form and the old `@name` are
    refused with the value and what to write (params.expand_task_sets)."""
    from roboagent_study.params import expand_task_sets

    sets = {"ablation": ["a", "b"]}
    assert expand_task_sets(["$ablation", "c", "a"], sets) == ["a", "b", "c"]
    assert expand_task_sets("cap_jar", sets) == "cap_jar" and expand_task_sets(None, sets) is None
    with pytest.raises(ValueError, match=r"runs.x.data.tasks: '\$ablation' is a string; .* write \[\$ablation\]"):
        expand_task_sets("$ablation", sets, where="runs.x.data.tasks")
    with pytest.raises(ValueError, match=r"evals.x.tasks: '@ablation': task sets are written \$name "
                                         r"\(write \$ablation\); known sets: \['\$ablation'\]"):
        expand_task_sets(["@ablation"], sets, where="evals.x.tasks")
    raw = yaml.safe_load(PARAMS.read_text())
    text = PARAMS.read_text()
    assert '"@' not in text and "tasks: $" not in text, "params.yaml spells a task set otherwise than [$name]"
    assert set(raw["task_sets"]).isdisjoint(builtin_task_sets())
