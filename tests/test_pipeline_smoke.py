"""The DVC pipeline at the smoke scale, end to end, in a scratch copy of the repository."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import pytest
from PIL import Image
from test_experiment_workflow import COMPARE  # the README's comparison

REPO = Path(__file__).resolve().parents[1]

# the whole pipeline (about 10 minutes); one xdist worker runs the module, so its fixture runs once
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("smoke_pipeline")]


def _copy_repo(dst: Path) -> None:
    """The checkout as a clone has it: tracked and untracked files, the committed results and
    dvc.lock included (no DVC cache)."""
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO, check=True,
                           capture_output=True, text=True).stdout.split()
    for f in files:
        src = REPO / f
        if src.is_file():
            (dst / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst / f)


def _run(root: Path, env: dict, *cmd: str, timeout: float = 300, stderr: bool = False) -> str:
    proc = subprocess.run(list(cmd), cwd=root, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{cmd}:\n" + proc.stdout[-4000:] + proc.stderr[-4000:]
    return proc.stdout + proc.stderr if stderr else proc.stdout


@pytest.fixture(scope="module")
def smoke_experiment(tmp_path_factory):
    """The README's ablation path in a scratch clone: commit, ``dvc exp run --temp -S
    scale=smoke`` (the committed default results stay as they are), compare with ``dvc exp
    show``, then ``dvc exp apply`` the experiment into the working tree."""
    pytest.importorskip("dvc")
    root = tmp_path_factory.mktemp("smoke_repo")
    _copy_repo(root)
    # the stages call `roboagent-study`: put this interpreter's scripts folder on PATH
    path = os.pathsep.join([os.path.dirname(sys.executable), os.environ.get("PATH", "")])
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "MUJOCO_GL": "egl", "PATH": path}
    dvc = (sys.executable, "-m", "dvc")
    _run(root, env, "git", "init", "-q")
    _run(root, env, "git", "config", "user.name", "smoke test")
    _run(root, env, "git", "config", "user.email", "smoke@localhost")
    _run(root, env, "git", "add", "-A")
    _run(root, env, "git", "commit", "-qm", "the committed study")
    log = _run(root, env, *dvc, "exp", "run", "--temp", "-S", "scale=smoke", "-n", "smoke", timeout=3600, stderr=True)
    untouched = _run(root, env, "git", "status", "--porcelain")
    show = json.loads(_run(root, env, *dvc, "exp", "show", "--json"))
    table = _run(root, env, *dvc, "exp", "show", "--csv", *COMPARE)
    _run(root, env, *dvc, "exp", "apply", "smoke")
    return SimpleNamespace(root=root, env=env, untouched=untouched, show=show, table=table, log=log)


@pytest.fixture(scope="module")
def smoke_run(smoke_experiment):
    """The scratch clone's root, the smoke experiment's results in its working tree."""
    return smoke_experiment.root


def test_train_and_eval_stages_print_progress_lines(smoke_experiment):
    """Where a long stage is, on the terminal: samples seen of the run's total, episodes of the evaluation's."""
    import re

    log = smoke_experiment.log
    assert re.search(r"^train mt_act: [\d,]+/[\d,]+ samples \(\d+%\), .*done$", log, re.M), log[-3000:]
    assert re.search(r"^train abl_chunk40 \(mt_act\): [\d,]+/[\d,]+ samples", log, re.M)
    assert re.search(r"^evaluate mt_act: [\d,]+/[\d,]+ episodes \(\d+%\), .*done$", log, re.M), log[-3000:]


def test_dataset_report_outputs(smoke_run):
    out = smoke_run / "results" / "dataset"
    for name in ("skill_distribution", "sample_pick_butter_drawer", "sample_flap_open_oven"):
        for suffix in (".png", ".pdf"):
            assert (out / f"{name}{suffix}").stat().st_size > 1000
        with Image.open(out / f"{name}.png") as im:
            assert im.size[0] > 200 and im.size[1] > 100
    landscape = pd.read_csv(out / "landscape.csv")
    # 6 tasks x 2 demos, the Pick tasks 1.5x: 14 trajectories; ours + the paper's 10 rows
    assert landscape.iloc[0]["trajectories"] == 14 and len(landscape) == 11
    skills = pd.read_csv(out / "skill_distribution.csv")
    assert len(skills) == 12 and abs(skills["percent"].sum() - 100) < 1e-6
    activities = pd.read_csv(out / "activities.csv")
    assert len(activities) == 28 and set(activities["activity"]) >= {"Heat Soup", "Cleaning Up"}


def _params(root):
    import yaml

    return yaml.safe_load((root / "params.yaml").read_text())


def test_training_and_evaluation_outputs(smoke_run):
    params = _params(smoke_run)
    for run in [*params["runs"], *params["plasticity_runs"], *params["finetune_runs"]]:
        metrics = pd.read_csv(smoke_run / "results" / "training" / f"{run}_metrics.csv")
        assert {"step", "train_loss", "val_loss"} <= set(metrics.columns) and metrics["step"].max() >= 1, run
        assert (smoke_run / "runs" / run / "last.pt").exists(), run
    need = {"method", "run", "task", "level", "condition", "seed", "success", "steps"}
    for name, spec in params["evals"].items():
        rows = pd.read_csv(smoke_run / "results" / "evaluation" / name / "episodes.csv")
        assert need <= set(rows.columns) and len(rows) >= 1, name
        assert set(rows["run"]) == {spec["run"]}, name
        assert rows["seed"].min() >= 1_000_000, "evaluation seeds never overlap training seeds"
        assert rows["success"].isin([0, 1]).all()
    rows = pd.read_csv(smoke_run / "results" / "evaluation" / "mt_act" / "episodes.csv")
    assert set(rows["task"]) == {"slide_open_drawer_l2r", "pick_butter_drawer", "flap_open_oven"}
    assert set(rows["method"]) == {"mt_act"} and set(rows["level"]) == {"L1"}
    robust = pd.read_csv(smoke_run / "results" / "evaluation" / "mt_act_robustness" / "episodes.csv")
    assert set(robust["condition"]) == {"none", "blocked_1", "blocked_2", "blocked_3", "perturbed"}
    acts = pd.read_csv(smoke_run / "results" / "evaluation" / "mt_act_activities" / "episodes.csv")
    assert set(acts["kind"]) == {"activity"} and acts["activity"].nunique() == 6
    vil = pd.read_csv(smoke_run / "results" / "evaluation" / "vil" / "episodes.csv")
    assert set(vil["method"]) == {"vil"}


def test_augmentation_outputs(smoke_run):
    import json

    metrics = json.loads((smoke_run / "results" / "augmentation" / "metrics.json").read_text())
    assert 0.5 < metrics["robot_mask_iou"] <= 1.0 and "object_mask_iou" in metrics
    with Image.open(smoke_run / "results" / "augmentation" / "augmentation.png") as im:
        assert im.size[0] > 200
    assert list((smoke_run / "data" / "augmented").rglob("*.h5"))
    assert list((smoke_run / "data" / "plasticity_aug").rglob("*.h5"))


def test_searches_record_their_choice_and_the_report_shows_it(smoke_run):
    import json

    params = _params(smoke_run)
    for name in params["searches"]:
        summary = json.loads((smoke_run / "results" / "search" / f"{name}.json").read_text())
        rows = pd.read_csv(smoke_run / "results" / "search" / f"{name}.csv")
        assert len(rows) == summary["points"] == 2 and rows["val_loss"].notna().all(), name
        assert summary["best_val_loss"] == rows["val_loss"].min()
    report = (smoke_run / "results" / "REPORT.md").read_text()
    assert "### Hyper-parameter searches" in report and "budget of 10 min" in report


# ---------------------------------------------------------------------------------------
# Content checks (DVC already guarantees that declared outputs exist): the rows, verdicts and
# figures the smoke evaluations should produce.


def _smoke_params(root):
    from roboagent_study.params import load_params

    return load_params(root / "params.yaml")  # the smoke profile merged in


def _tables(root) -> dict:
    return {p.stem: pd.read_csv(p) for p in (root / "results" / "tables").glob("*.csv")}


def _task_episodes(params, name) -> int:
    """Task episodes per level of the smoke eval ``name``: its tasks x its episodes."""
    spec = params["evals"][name]
    tasks = spec.get("tasks", params["evaluation"]["tasks"])
    return len(tasks) * spec.get("episodes", params["evaluation"]["episodes"])


def _notebooks(root) -> list[str]:
    return sorted(p.stem for p in (root / "notebooks").glob("*.py"))


def test_executed_notebooks_ran_every_cell(smoke_run):
    for name in _notebooks(smoke_run):
        nb = json.loads((smoke_run / "build" / "notebooks" / f"{name}.ipynb").read_text())
        code = [c for c in nb["cells"] if c["cell_type"] == "code"]
        assert code and all(c.get("execution_count") for c in code), f"{name}: a cell did not run"
        errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
        assert not errors, f"{name}: {errors}"
    assert not list((smoke_run / "notebooks").glob("*.ipynb")), "notebook sources stay jupytext scripts"


def _outputs(nb: dict, mime: str) -> list[str]:
    out = []
    for c in nb["cells"]:
        for o in c.get("outputs", []):
            data = o.get("data") or {}
            if mime in data:
                out.append("".join(data[mime]) if isinstance(data[mime], list) else data[mime])
    return out


def test_executed_notebooks_show_their_figures_and_filled_in_paragraphs(smoke_run):
    """Every figure a notebook saves is shown inline (an image/png output each), and above it a
    paragraph built from the data: numbers in it, no unfilled placeholder."""
    import re

    from roboagent_study.analysis.outputs import NOTEBOOK_OUTPUTS

    for name in _notebooks(smoke_run):
        nb = json.loads((smoke_run / "build" / "notebooks" / f"{name}.ipynb").read_text())
        pngs, paragraphs = _outputs(nb, "image/png"), _outputs(nb, "text/markdown")
        want = len(NOTEBOOK_OUTPUTS.get(name, {}).get("figures", ())) or 1
        assert len(pngs) >= want, f"{name}: {len(pngs)} inline figures, expected {want}"
        assert len(paragraphs) >= want, f"{name}: {len(paragraphs)} paragraphs for {want} figures"
        for text in paragraphs:
            assert re.search(r"\d", text), f"{name}: a paragraph without a number: {text[:200]}"
            assert not re.search(r"\{[a-z_]*\}|\bnan\b|\bNone\b", text), f"{name}: unfilled: {text[:300]}"


def test_the_kept_rollout_gifs_fit_the_cap_and_the_report_shows_them(smoke_run):
    from roboagent_study.analysis.config import ReportConfig

    config = ReportConfig.from_dict(_smoke_params(smoke_run)["report"])
    gifs = sorted((smoke_run / "results" / "videos").glob("*.gif"))
    assert gifs, "the evaluation notebook kept no rollout GIF"
    assert sum(g.stat().st_size for g in gifs) <= config.videos_max_mb * 1e6
    report = (smoke_run / "results" / "REPORT.md").read_text()
    assert all(f"(videos/{g.name})" in report for g in gifs)
    nb = json.loads((smoke_run / "build" / "notebooks" / "04_evaluation.ipynb").read_text())
    assert len(_outputs(nb, "image/gif")) == len(gifs), "the evaluation notebook shows each kept GIF"


def test_every_figure_and_table_file_is_a_stage_out(smoke_run):
    """No figure or table is left over from a notebook that no longer writes it."""
    from roboagent_study.analysis.outputs import NOTEBOOK_OUTPUTS, output_files

    registered = {p for nb in NOTEBOOK_OUTPUTS for p in output_files(nb, smoke_run / "results")}
    found = {p for d in ("figures", "tables") for p in (smoke_run / "results" / d).iterdir()}
    assert found == registered, sorted(str(p) for p in found ^ registered)


def test_report_tables_hold_the_smoke_evaluations(smoke_run):
    params, t = _smoke_params(smoke_run), _tables(smoke_run)
    report = params["report"]
    inventory = t["evaluations"].set_index("eval")
    used = [*report["main"], report["robustness"], report["activities"], *report["heat_soup"]["single_task"]]
    missing = [ev for ev in used if not (inventory.loc[ev, "found"] and inventory.loc[ev, "episodes"] > 0)]
    assert not missing, f"evals the report uses but did not find: {missing}"
    main = t["main_by_level"]
    l1 = main[main["level"] == "L1"].set_index("eval")
    assert set(report["main"]) <= set(l1.index)
    for ev in report["main"]:  # one row per method at L1, holding every smoke episode
        assert l1.loc[ev, "n"] == _task_episodes(params, ev), ev
    assert set(main["level"]) <= {"L1", "L2", "L3", "L4"}
    ablations = t["ablations"]
    for name, variants in report["ablations"].items():
        got = set(ablations.loc[ablations["ablation"] == name, "variant"].astype(str))
        assert got == {str(v) for v in variants}, (name, got)
    robust = t["robustness"]
    assert {"none", "blocked_1", "blocked_2", "blocked_3", "perturbed"} <= set(robust["condition"])
    assert (robust.loc[robust["condition"] == "none", "n"] > 0).all()
    assert len(t["whole_activities"]) >= 6  # the six activities played end to end
    run_times = t["run_times"]
    assert {"collect", "augment", "train", "evaluate", "total"} <= set(run_times["stage"])
    assert run_times.loc[run_times["stage"] == "total", "seconds"].iloc[0] > 0


def test_claims_with_smoke_evaluations_are_judged(smoke_run):
    """The smoke evals cover L1 for the main methods, L1-L3 for the ablations and plasticity, the
    robustness conditions and Heat Soup: the claims about them have their evaluations and get a
    verdict (those needing L2-L4 of the main methods may read "not evaluated")."""
    from roboagent_study.analysis.report import NOT_EVALUATED, VERDICTS
    from roboagent_study.reference import paper_numbers

    claims = _tables(smoke_run)["claims"].set_index("claim")
    assert set(claims.index) == {c["id"] for c in paper_numbers()["claims"]}
    assert set(claims["verdict"]) <= set(VERDICTS)
    judged = {"l1_ranking", "film", "chunk_size", "aug_count", "robustness", "plasticity", "single_vs_multi",
              "universal_table"}
    unjudged = sorted(c for c in judged if claims.loc[c, "verdict"] == NOT_EVALUATED)
    assert not unjudged, f"claims whose evaluations exist but read '{NOT_EVALUATED}': {unjudged}"
    report = (smoke_run / "results" / "REPORT.md").read_text()
    for c in judged:
        assert claims.loc[c, "verdict"] in report


def test_figures_have_their_axes_and_data(smoke_run):
    """Each figure, drawn from the smoke run's tables, has the panels its table calls for, and
    every panel shows data (bars, lines or points), not an empty frame or a 'not evaluated' note."""
    from roboagent_study.analysis import report, study, study_figs

    params = _smoke_params(smoke_run)
    config = report.ReportConfig.from_dict(params["report"])
    from roboagent_study.reference import paper_numbers

    tables = study.study_tables(study.load_rows(smoke_run / "results" / "evaluation"), config, paper_numbers())
    tables["run_times"] = _tables(smoke_run)["run_times"]
    activities = tables["activity_by_level"]["activity"].nunique()
    expected = {"l1_comparison": 1, "levels_l1_l3": 1, "ablations": len(params["report"]["ablations"]),
                "robustness": 1, "heat_soup_single_vs_multi": 1, "activities_by_level": activities,
                "whole_activities": 1, "run_times": 1, "training_time": 1}
    for name, want in expected.items():
        fig_fn, table = study_figs.FIGURES[name]
        fig = fig_fn(tables[table])
        drawn = [ax for ax in fig.axes if ax.axison and (ax.patches or ax.lines or ax.collections)]
        assert len(drawn) == want, f"figure {name}: {len(drawn)} panels with data, expected {want}"
        assert (smoke_run / "results" / "figures" / f"{name}.png").stat().st_size > 5000, name
        with Image.open(smoke_run / "results" / "figures" / f"{name}.png") as im:
            im.verify()


def test_summary_lists_every_evaluation_and_run(smoke_run):
    from roboagent_study.training.train import config_from_params

    params = _params(smoke_run)  # the stages DVC ran (a profile may name evals that are off)
    smoke = _smoke_params(smoke_run)
    text = (smoke_run / "results" / "SUMMARY.md").read_text()
    assert "scale `smoke`" in text
    lines = [" ".join(line.split()) for line in text.splitlines()]
    for name, spec in params["evals"].items():
        if spec.get("activities"):
            continue  # whole activities: their own table
        assert any(line.startswith(f"| {name} | {spec['run']} | L1 |") for line in lines), name
    for run in [*params["runs"], *params["plasticity_runs"], *params["finetune_runs"]]:
        steps = config_from_params(smoke, run)["trainer"]["max_steps"]  # the smoke budget, in steps
        assert any(line.startswith(f"| {run} | ") and f"| {steps} |" in line for line in lines), (run, steps)
    assert "no result file" not in text.split("## Demonstrations")[1].split("##")[0]


# --- the experiment path (README "Running an ablation as an experiment") -------------------


def _experiment(show: list, name: str) -> dict:
    for row in show:
        for exp in row.get("experiments") or []:
            if exp.get("name") == name:
                return exp["revs"][0]["data"]
    raise AssertionError(f"no experiment {name!r} in dvc exp show: {[r.get('rev') for r in show]}")


def _leaves(d: dict, prefix: str = ""):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaves(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}", v


def test_the_experiment_left_the_committed_results_untouched(smoke_experiment):
    assert smoke_experiment.untouched == "", smoke_experiment.untouched


def test_exp_show_has_every_evaluations_success_and_the_comparison_fits(smoke_experiment):
    exp = _experiment(smoke_experiment.show, "smoke")
    assert exp["params"]["params.yaml"]["data"]["scale"] == "smoke"
    metrics = {f: dict(_leaves(m.get("data") or {})) for f, m in exp["metrics"].items()}
    for name in _params(smoke_experiment.root)["evals"]:
        leaves = metrics[f"results/evaluation/{name}/summary.json"]
        assert leaves and all(k.endswith("success") for k in leaves) and all(
            isinstance(v, (int, float)) for v in leaves.values()), (name, leaves)   # intervals: tables.json
    header = smoke_experiment.table.splitlines()[0].split(",")
    others = [c for c in header if not c.endswith("success")]
    assert others[:3] == ["Experiment", "rev", "typ"] and others[-1] == "scale", header
    assert len(header) < 150
    assert {f"results/evaluation/{n}/summary.json:L1.success" for n in ("mt_act", "vil", "abl_base")} <= set(header)


@pytest.mark.committed_results  # the comparison also lists the keys that only the committed (baseline) row has
def test_the_comparison_shows_only_the_changed_param_success_and_augmentation_numbers(smoke_experiment):
    exp = _experiment(smoke_experiment.show, "smoke")
    metrics = {f: dict(_leaves(m.get("data") or {})) for f, m in exp["metrics"].items()}
    header = smoke_experiment.table.splitlines()[0].split(",")
    # the param the experiment changed beside success rates (and the augmentation's headline numbers, whose
    # keys name no file); the dependencies' hashes and the runs' final numbers are dropped
    others = [c for c in header if not c.endswith("success")]
    assert set(others[3:-1]) <= set(metrics["results/augmentation/metrics.json"]), header


def test_dvc_plots_show_renders_the_experiments_results(smoke_experiment):
    out = _run(smoke_experiment.root, smoke_experiment.env, sys.executable, "-m", "dvc", "plots", "show", "--json",
               "-o", str(smoke_experiment.root / "build" / "plots"))
    plots = json.loads(out)
    assert not plots.get("errors"), plots["errors"]   # `dvc plots show` exits 0 even when a plot fails
    for name, [plot] in plots["data"].items():
        assert plot["content"]["data"]["values"], name
