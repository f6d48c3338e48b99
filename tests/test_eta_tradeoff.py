"""The η trade-off of agent decision (issue 25): saved models evaluated at raised thresholds, no retraining."""

import os

import yaml

from shadowrl.report import eta_tradeoff

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_the_shipped_tradeoff_reads_every_model():
    """Read from the stored evaluations beside the shipped models: one row per model and η, all 10 of them (5 seeds of
    each Fig. 3 experiment); without the runs, the text is their progress line."""
    data = os.path.join(ROOT, "data")
    table = eta_tradeoff.tradeoff(data)
    assert len(table) == 10 * len(eta_tradeoff.ETAS) and table.groupby("experiment").seed.nunique().tolist() == [5, 5]
    text = eta_tradeoff.summary(table, data)
    assert all(f"{e}: " in text for e in eta_tradeoff.RANKED) and "Interim" not in text
    empty = eta_tradeoff.tradeoff(os.path.join(ROOT, "no_such_folder"))
    assert empty.empty and eta_tradeoff.summary(empty, "no_such_folder").startswith("`ad_confirm`: 0 of 40 runs done; ")


def test_a_raised_threshold_hands_the_agent_a_subset_of_any_states(tmp_path, monkeypatch):
    from shadowrl.experiments.sweep import sweep

    path = tmp_path / "ad_tiny.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "ad_tiny",
                "experiments": list(eta_tradeoff.RANKED),
                "defaults": {
                    "total_steps": 400,
                    "eval_every": 400,
                    "test_episodes": 6,
                    "seeds": [5],
                    "learning_starts": 100,
                    "batch_size": 16,
                    "net_arch": [8],
                    "test_seed_offset": 2000000,
                },
                "variants": {"twin_min_invert_linear": {"n_critics": 2, "decision_gradient": "inverting_linear", "save_model": True}},
            }
        )
    )
    data = str(tmp_path / "data")
    monkeypatch.setattr(eta_tradeoff, "PROFILE", str(path))
    assert sweep(str(path), workers=1, data_dir=data).ok
    table = eta_tradeoff.tradeoff(data, etas=(0.0, 0.5, 0.9, 1.0))
    assert len(table) == 8
    for _, g in table.groupby("experiment"):
        # At η = 1 the agent never acts. Between, the test-set share need not fall: a raised η changes where the
        # closed loop goes (a saved reach-avoid model gave 0.089 at η = 0.7 and 0.104 at η = 0.8).
        assert g.sort_values("eta").agent_share.iloc[-1] == 0.0
    # What does hold: on any fixed set of states, a raised η hands the agent a subset of them.
    import numpy as np

    from shadowrl.report.models import load_model
    from shadowrl.shadow.combined import CombinedPolicy

    model, _ = load_model(str(path), f"{eta_tradeoff.RANKED[0]}-twin_min_invert_linear", 5, data)
    states = np.random.default_rng(0).uniform(0, 10, size=(500, model.observation_space.shape[0])).astype(np.float32)
    acted = [CombinedPolicy(model, eta=eta).predict(states)[1] for eta in (0.0, 0.3, 0.5, 0.7, 0.9, 1.0)]
    assert acted[0].any() and not acted[-1].any()
    assert all((later <= earlier).all() for earlier, later in zip(acted, acted[1:]))
    assert "π^b" in eta_tradeoff.summary(table, data)
    assert eta_tradeoff.figure(table, None) is not None and not (tmp_path / "fig").exists()  # notebook 09: shown, not saved
    assert eta_tradeoff.figure(table, str(tmp_path / "fig")) is not None
    assert os.path.getsize(tmp_path / "fig" / "eta_tradeoff.png") > 1000
    again = eta_tradeoff.tradeoff(data, etas=(0.0, 0.5, 0.9, 1.0))  # read back from the stored evaluations
    assert again.equals(table)
