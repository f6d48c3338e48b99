"""The decision probe reads and never changes the run it watches."""

from __future__ import annotations

import numpy as np
import pandas as pd

from shadowrl import probes
from shadowrl.experiments import profiles
from shadowrl.experiments.train import train_run
from shadowrl.report import diagnostics


def _tiny():
    config = profiles.load("smoke").config("agent_decision_dense_eps02")
    return config.replace(total_steps=400, eval_every=200, test_episodes=3, learning_starts=100)


def test_probe_records_the_decision_and_leaves_the_run_unchanged(tmp_path):
    config = _tiny()
    states = np.random.default_rng(0).uniform(0, 10, size=(16, 9)).astype(np.float32)
    probe = probes.DecisionProbe(states, str(tmp_path / "probed" / "probe.csv"), every=100, **config.decision_options())
    train_run(config, 0, str(tmp_path / "probed"), callback=probe)
    train_run(config, 0, str(tmp_path / "plain"))
    probed, plain = (pd.read_csv(tmp_path / d / "eval.csv") for d in ("probed", "plain"))
    pd.testing.assert_frame_equal(probed, plain)
    rows = pd.read_csv(tmp_path / "probed" / "probe.csv")
    assert tuple(rows.columns) == probes.PROBE_COLUMNS
    assert list(rows.timesteps) == [0, 100, 200, 300, 400]
    assert rows.agent_share.between(0, 1).all() and rows.saturated_share.between(0, 1).all()
    # before learning starts nothing changes; the share where the agent acts follows the pre-tanh sign (eta 0.5, linear map)
    assert rows.pre_tanh_mean.iloc[0] == rows.pre_tanh_mean.iloc[1]


def test_probe_summary_names_when_the_decision_saturated():
    probes = pd.DataFrame(
        {
            "run": "r",
            "seed": 0,
            "same_as_cached_run": True,
            "timesteps": [0, 250, 500],
            "saturated_share": [0.0, 0.95, 1.0],
            "pre_tanh_mean": [0.1, -8.0, -15.0],
            "pre_tanh_abs_mean": [0.1, 8.0, 15.0],
            "agent_share": [0.8, 0.0, 0.0],
            "q_act_preferred_share": [1.0, 0.2, 0.9],
        }
    )
    table = diagnostics.probe_summary(probes)
    row = table.iloc[0]
    assert row["first saturated at step"] == "250" and row["left saturation at step"] == "never" and row["max |pre-tanh|"] == 15.0
    assert row["agent acts (probe states)"] == 0.0 and row["critic prefers acting"] == 0.9  # numbers, shown as percentages
    shown = diagnostics.render_probe(table).iloc[0]
    assert shown["agent acts (probe states)"] == "0%" and shown["critic prefers acting"] == "90%"
    assert row["same run as the cached one"] == "yes"


def test_probe_findings_count_the_runs_held_against_the_critic():
    from shadowrl.report import findings

    base = {
        "steps": 10_000,
        "first saturated at step": "1,250",
        "left saturation at step": "never",
        "pre-tanh at the end": -20.0,
        "same run as the cached one": "yes",
    }
    table = pd.DataFrame(
        [
            {**base, "run": "a", "seed": 0, "saturated at the end": 1.0, "agent acts (probe states)": 0.0, "critic prefers acting": 0.97},
            {**base, "run": "a", "seed": 1, "saturated at the end": 1.0, "agent acts (probe states)": 0.0, "critic prefers acting": 0.10},
            {
                **base,
                "run": "b",
                "seed": 0,
                "left saturation at step": "4,000",
                "saturated at the end": 0.2,
                "agent acts (probe states)": 0.4,
                "critic prefers acting": 0.5,
                "same run as the cached one": "no cached run",
            },
        ]
    )
    text = findings.probe_findings(table).data
    assert "saturates (|pre-tanh| > 3 on at least 90 % of the states) in 3 of 3 probed runs, first at step 1,250" in text
    assert "1 of those leave saturation again" in text and "At the end 2 are saturated on every state" in text
    assert "in 1 of those the critic prefers the side" in text and "a seed 0: agent acts in 0%" in text
    assert "2 of 3 (1 without a cached run to compare)" in text


def test_probe_legend_names_variant_and_experiment_not_the_whole_path():
    from shadowrl.report.plots import _run_label

    assert _run_label("ad_screen/agent_decision_dense_eps02-td3_invert") == "td3_invert: dense_eps02"
    assert _run_label("reduced/agent_decision_sparse_eps002_lam2") == "reduced: sparse_eps002_lam2"
