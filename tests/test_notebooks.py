"""Notebooks: clean sources, literal parameters, jupytext pairing, and a smoke regeneration."""

import ast
import glob
import json
import os

import jupytext
import pandas as pd
import pytest

from shadowrl.notebooks import NOTEBOOK_DIR, discover, regenerate, validate_parameters

NOTEBOOKS = sorted(glob.glob(os.path.join(NOTEBOOK_DIR, "[0-9][0-9]_*.ipynb")))
EXPECTED_FIGURES = [
    "env_scenarios",
    "fig1b_combined_episode",
    "fig2_agent_only",
    "fig3_agent_decision",
    "lambda_sweep",
    "fig4_q_switch",
    "fig4_agent_share_training",
    "fig5_decision_heatmap",
    "fig5_beside_paper",
    "regret",
    "final_goal_rates",
]
EXPECTED_TABLES = [
    "baseline_goal_rates",
    "reward_examples",
    "lambda_sweep",
    "heatmap_stats",
    "regret",
    "final_performance",
    "final_goal_rate_iqm",
    "reproduction",
    "learning_trend",
    "compute",
    "agent_share_definitions",
    "per_seed_final",
]


def test_there_are_eleven_figure_notebooks_and_a_tutorial():
    assert len(NOTEBOOKS) == 12 and os.path.basename(NOTEBOOKS[0]) == "00_tutorial.ipynb"
    assert os.path.basename(NOTEBOOKS[0]) not in map(os.path.basename, discover())  # make figures never trains
    assert discover(["00"]) == [NOTEBOOKS[0]]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=os.path.basename)
def test_source_notebook_is_clean_and_parameterised(path):
    nb = json.load(open(path))
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert all(not c.get("outputs") and c.get("execution_count") is None for c in code), "committed with outputs"
    params = [c for c in nb["cells"] if "parameters" in c.get("metadata", {}).get("tags", [])]
    assert len(params) == 1, "exactly one cell tagged 'parameters'"
    tree = ast.parse("".join(params[0]["source"]))
    for node in tree.body:
        assert isinstance(node, ast.Assign), "the parameters cell holds assignments only"
        ast.literal_eval(node.value)  # literals only; derived values go in the next cell
    names = {t.id for node in tree.body for t in node.targets}
    assert {"profile", "data_dir", "figures_dir", "train_missing", "workers"} <= names
    assert nb["metadata"]["kernelspec"]["name"] == "shadowrl"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=os.path.basename)
def test_paired_py_percent_file_is_in_sync(path):
    py = path[:-6] + ".py"
    assert os.path.exists(py), "each notebook is paired with a jupytext py:percent file"
    a = [(c.cell_type, c.source) for c in jupytext.read(path).cells]
    b = [(c.cell_type, c.source) for c in jupytext.read(py).cells]
    assert a == b, "run `jupytext --sync notebooks/*.ipynb`"


def test_bad_parameters_name_the_parameter():
    for kwargs, name in [
        ({"profile": "huge"}, "profile"),
        ({"workers": 0}, "workers"),
        ({"train_missing": "yes"}, "train_missing"),
        ({"data_dir": ""}, "data_dir"),
    ]:
        args = {"profile": "smoke", "data_dir": "d", "figures_dir": "f", "train_missing": True, "workers": 1, **kwargs}
        with pytest.raises(ValueError, match=name):
            validate_parameters(**args)
    with pytest.raises(ValueError, match="--notebooks"):
        discover(["99_nothing"])


def test_missing_runs_fail_with_the_command_that_makes_them(tmp_path, capfd):
    import zmq

    code = regenerate(
        profile="smoke",
        notebooks=["02"],
        data_dir=str(tmp_path / "empty"),
        build_dir=str(tmp_path / "build"),
        figures_dir=str(tmp_path / "fig"),
        train_missing=False,
        workers=1,
        timeout=300,
    )
    assert code == 1
    err = capfd.readouterr().err  # capfd: the kernel is a subprocess writing to the same stderr
    assert "FAILED 02_agent_only.ipynb in cell" in err and "MissingResultsError" in err
    if zmq.has("curve"):  # the kernel's connection is encrypted, so ipykernel has nothing to warn about
        assert "without encryption" not in err
    executed = json.load(open(tmp_path / "build" / "smoke" / "02_agent_only.ipynb"))
    text = json.dumps(executed)
    assert "python -m shadowrl sweep --profile smoke" in text  # the message names the command


def test_smoke_regeneration_writes_every_figure_and_table(tmp_path):
    figs = tmp_path / "figures"
    code = regenerate(
        profile="smoke",
        data_dir=str(tmp_path / "data"),
        build_dir=str(tmp_path / "build"),
        figures_dir=str(figs),
        train_missing=True,
        workers=2,
        timeout=600,
    )
    assert code == 0
    for name in EXPECTED_FIGURES:
        for ext in ("pdf", "png"):
            assert (figs / f"{name}.{ext}").stat().st_size > 1000, name
    for name in EXPECTED_TABLES:
        for ext in ("csv", "md", "tex"):
            assert (figs / "tables" / f"{name}.{ext}").stat().st_size > 0, name
    repro = (figs / "tables" / "reproduction.csv").read_text()
    assert repro.count("\n") >= 13  # header + 12 rows (nine claims; the three Q-switch claims with both rules)
    assert len(os.listdir(tmp_path / "build" / "smoke")) == 11


def test_main_job_never_trains_by_surprise(tmp_path, capsys):
    """Without train_missing (make figures without TRAIN=1) missing runs stop the job before any notebook runs."""
    data = tmp_path / "empty"
    code = regenerate(profile="smoke", data_dir=str(data), build_dir=str(tmp_path / "build"), figures_dir=str(tmp_path / "fig"), workers=1)
    assert code == 1
    err = " ".join(capsys.readouterr().err.split())
    assert "smoke/agent_only_sparse_eps002/seed_0 (missing)" in err and "Nothing was trained" in err and "TRAIN=1" in err
    assert not data.exists() or not any(data.rglob("DONE"))  # nothing trained
    assert not (tmp_path / "build").exists() or not any((tmp_path / "build").rglob("*.ipynb"))  # no notebook ran


def test_other_profiles_never_write_the_shipped_outputs():
    from shadowrl.notebooks import default_figures_dir
    from shadowrl.report.document import report_path, writes_readme

    assert default_figures_dir("reduced") == "figures"
    assert default_figures_dir("quick") == os.path.join("figures", "quick")
    root = os.path.dirname(NOTEBOOK_DIR)
    assert report_path("reduced", os.path.join(root, "figures")) == os.path.join(root, "REPRODUCTION.md")
    assert report_path("quick", os.path.join(root, "figures", "quick")) == os.path.join(root, "figures", "quick", "REPRODUCTION.md")
    assert writes_readme("reduced", os.path.join(root, "figures")) and not writes_readme("quick", os.path.join(root, "figures", "quick"))


TUTORIAL_EXERCISES = {
    "q switch": {"train_steps": 300},
    "agent decision, DDPG": {
        "train_steps": 300,
        "switch": "agent",
        "lam": 2.0,
        "eta": 0.9,
        "prefix_high": 0,
        "agent_critics": 2,
        "decision_gradient": "inverting_linear",
    },
    "agent decision, TD3": {"train_steps": 300, "switch": "agent", "agent_algo": "td3", "agent_critics": 2, "decision_gradient": "inverting_linear"},
    "residual": {"train_steps": 300, "switch": "residual"},
    "jump-start": {"train_steps": 300, "switch": "jsrl"},
}


@pytest.mark.parametrize("exercise", TUTORIAL_EXERCISES)
def test_tutorial_runs_top_to_bottom_at_a_tiny_budget(tmp_path, exercise):
    """The tutorial trains live; at a tiny budget it must run every cell, and its exercises' parameters work."""
    import papermill as pm

    from shadowrl.notebooks import papermill_options

    params = {**TUTORIAL_EXERCISES[exercise], "train_log": str(tmp_path / "train.csv")}  # not into the repository's build/
    out = tmp_path / "tutorial.ipynb"
    # a cell limit well inside pytest's 600 s: a stuck cell (one hung once under load, 2026-12-18) fails naming its cell
    pm.execute_notebook(NOTEBOOKS[0], str(out), parameters=params, cwd=NOTEBOOK_DIR, **papermill_options(240))
    text = json.dumps(json.load(open(out)))
    deployed = {"residual": "residual RL", "jsrl": "jump-start RL"}.get(params.get("switch"), "pi^c")
    assert f"{deployed}: goal reached" in text and "agent share" in text
    assert len(pd.read_csv(params["train_log"])) >= 1


def test_tutorial_parameters_are_checked():
    from shadowrl.notebooks import check_tutorial_parameters

    good = {"switch": "q", "train_steps": 10, "net_arch": [8], "q_margin": 0.0, "eta": 0.5, "lam": 0.0, "prefix_high": 0, "seed": 0}
    check_tutorial_parameters(**good)
    for name, bad in (
        ("switch", "both"),
        ("train_steps", 0),
        ("net_arch", []),
        ("q_margin", -1),
        ("eta", 2),
        ("lam", -0.5),
        ("prefix_high", -1),
        ("seed", 1.5),
        ("agent_critics", 3),
        ("decision_gradient", "linear"),
        ("agent_algo", "sac"),
        ("train_log", "log.txt"),
    ):
        with pytest.raises(ValueError, match=name):
            check_tutorial_parameters(**{**good, name: bad})


def test_regeneration_waits_for_a_slow_cells_output(tmp_path, monkeypatch):
    """papermill fails a cell whose output arrives more than 4 s after it finished; a busy machine gets longer."""
    import papermill as pm

    from shadowrl import notebooks

    seen = {}
    monkeypatch.setattr(pm, "execute_notebook", lambda src, out, **kw: seen.update(kw))
    code = notebooks.regenerate(notebooks=["01"], data_dir=str(tmp_path), build_dir=str(tmp_path / "build"), figures_dir=str(tmp_path / "fig"))
    assert code == 0 and seen["iopub_timeout"] == notebooks.IOPUB_TIMEOUT_S >= 60


def test_notebooks_run_side_by_side_leave_the_process_where_it_was(tmp_path, monkeypatch):
    """Two notebooks run at once (one thread each) start their kernels in notebooks/ without moving the process there.

    papermill's ``cwd=`` chdirs the whole process: with two threads the second saved the first's notebooks/ as the
    folder to return to, and a later relative path wrote below notebooks/ (a stray notebooks/data/ in a fresh clone)."""
    import threading

    import papermill as pm
    from papermill.utils import chdir

    from shadowrl import notebooks

    kernel_dirs, first_in, second_in, first_out = [], threading.Event(), threading.Event(), threading.Event()
    first = os.path.basename(NOTEBOOKS[1])

    def execute(src, out, cwd=None, resources=None, **kw):  # papermill's own order: chdir, run, chdir back
        kernel_dirs.append((resources or {}).get("metadata", {}).get("path") or cwd)
        is_first = src.endswith(first)
        if not is_first:
            first_in.wait(30)  # the order that moved the process: first in, second in, first out, second out
        with chdir(cwd):
            (first_in if is_first else second_in).set()
            (second_in if is_first else first_out).wait(30)
        if is_first:
            first_out.set()

    monkeypatch.setattr(pm, "execute_notebook", execute)
    before = os.getcwd()
    names = [os.path.basename(NOTEBOOKS[i])[:2] for i in (1, 2)]
    code = notebooks.regenerate(
        notebooks=names, data_dir=str(tmp_path), build_dir=str(tmp_path / "build"), figures_dir=str(tmp_path / "fig"), workers=2
    )
    assert code == 0 and os.getcwd() == before
    assert kernel_dirs == [NOTEBOOK_DIR, NOTEBOOK_DIR]


def test_shipping_an_executed_notebook_twice_writes_the_same_bytes(tmp_path):
    """The executed copies carry no per-run metadata, so a second `make figures` leaves git status clean (issue 40):
    scrubbing a shipped copy again changes no byte, and no shipped copy names this checkout's absolute path."""
    import glob

    from shadowrl.notebooks import EXECUTED_DIR, ship_executed

    shipped = sorted(glob.glob(os.path.join(EXECUTED_DIR, "*.ipynb")))
    assert len(shipped) == 11
    root = os.path.dirname(EXECUTED_DIR.rstrip(os.sep))
    again = ship_executed(EXECUTED_DIR, str(tmp_path), {os.path.join(root, "..", "data"): "../data"})
    for src, out in zip(shipped, again):
        text = open(src).read()
        assert open(out).read() == text, os.path.basename(src)
        assert os.path.dirname(root) not in text and '"papermill"' not in text and '"execution"' not in text
