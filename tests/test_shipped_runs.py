"""No shipped run goes stale: every run in data/ is still done under today's code and configs."""

import json
import os

import pytest

from shadowrl.experiments import cache, profiles
from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.plan import plan

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "data")
COMPLETE = ("reduced", "quick", "q_heldout", "peers", "peers_ad", "peers_jsrl_h10", "own_system", "calibration", "mountain_car", "earned_confirm")
"""Profiles that ship every run; the others (studies, follow-ups in progress) ship the runs that landed."""
IN_PROGRESS = (
    "ad_confirm",
    "harm_choice",
    "lunar_choice",
    "lunar_fix",
    "lunar_lander",
    "lunar_lander_calm",
    "paper_ddpg",
    "earned_choice",
    "paper_literal",
    "paper_literal_shadow",
    "paper_budget",
)
"""Studies whose remaining runs are planned (each says so in REPRODUCTION.md, with the command that makes them)."""


@pytest.mark.parametrize("name", profiles.available())
def test_every_shipped_run_of_the_profile_is_still_done(name):
    states = [(str(run.key), state) for run, state in plan(profiles.load(name), None, DATA)]
    present = [(key, state) for key, state in states if state != "missing"]
    assert all(state == "done" for _, state in present), f"stale or corrupt: {[kv for kv in present if kv[1] != 'done']}"
    if name in COMPLETE:
        assert states and all(state == "done" for _, state in states), f"{name} is shipped complete but misses runs"
    if name not in COMPLETE and present and not profiles.load(name).closed:
        assert name in IN_PROGRESS, f"{name} has runs but is neither complete, closed, nor a study in progress"


def test_every_shipped_meta_rebuilds_the_config_it_was_hashed_with():
    """The hash recorded at training time, recomputed from the config in meta.json through today's code
    (runs made before tasks existed carry reward/epsilon/env_kwargs fields, read as reach-avoid options)."""
    checked = 0
    walks = [os.walk(os.path.join(DATA, name)) for name in profiles.available()]
    for root, _, files in (entry for walk in walks for entry in walk):
        if cache.DONE not in files:
            continue
        meta = json.load(open(os.path.join(root, cache.META)))
        config = ExperimentConfig.from_dict(meta["config"])
        assert cache.config_hash(config) == json.load(open(os.path.join(root, cache.DONE)))["config_hash"], root
        checked += 1
    assert checked >= 250  # 264 when this test was written


def test_a_shipped_evaluation_of_a_saved_model_is_what_the_code_computes_today():
    """The stored evaluations are keyed on EVALUATION_VERSION, which a change to the evaluation must raise; this
    recomputes one of them and compares (tolerance of tests/documents.py: another CPU may round a near-tie)."""
    import numpy as np
    from documents import ATOL, RTOL

    from shadowrl.report import confirmation, models

    stored = confirmation.evaluate_models("q_heldout", [5], DATA, 2_000_000).iloc[0]
    fresh = models._one_thread(lambda: confirmation._evaluate_model("q_heldout", confirmation.EXPERIMENT, 5, DATA, 2_000_000, None))
    for column in ("goal_rate", "return_mean", "agent_share", "baseline_goal_rate", "baseline_return"):
        np.testing.assert_allclose(fresh[column], stored[column], rtol=RTOL, atol=ATOL, err_msg=column)


def test_status_all_lists_every_profile_with_runs_and_finds_nothing_stale(capsys):
    from shadowrl.cli import main

    assert main(["status", "--all", "--data-dir", DATA]) == 0
    out = capsys.readouterr().out
    assert "nothing stale or corrupt" in out and "reduced" in out and "complete" in out


def test_every_shipped_profiles_saved_models_still_load_and_predict():
    """Issue 51: code moved between modules (the switch's gates, the earned-control mixin) must not orphan a saved
    model: one saved model of every experiment of every shipped profile loads and gives a finite action of the system's width."""
    import glob

    import numpy as np

    from shadowrl.report.models import load_model

    root = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    first: dict[tuple[str, str], int] = {}
    for path in sorted(glob.glob(os.path.join(root, "*", "*", "seed_*", "model.zip"))):
        profile, experiment, seed = path.split(os.sep)[-4:-1]
        if os.path.exists(os.path.join(os.path.dirname(__file__), "..", "shadowrl", "experiments", "profiles", f"{profile}.yaml")):
            first.setdefault((profile, experiment), int(seed.split("_")[1]))
    assert len(first) >= 20, first
    for (profile, experiment), seed in first.items():
        model, _ = load_model(profile, experiment, seed, root)
        action, _ = model.predict(model.observation_space.sample()[None], deterministic=True)
        width = model.action_space.shape[0]  # agent decision's π^c drops the decision: the system's width
        assert action.shape[0] == 1 and action.shape[-1] in (width, width - 1) and np.all(np.isfinite(action)), (profile, experiment, action)
