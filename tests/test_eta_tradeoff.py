"""The η trade-off of agent decision (issue 25): saved models evaluated at raised thresholds, no retraining."""

import os

import yaml

from shadowrl.report import eta_tradeoff

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_the_shipped_tradeoff_counts_its_models():
    """Read from the stored evaluations beside the shipped models: one row per model and η, and the text says
    how many of the 10 planned models it rests on."""
    data = os.path.join(ROOT, "data")
    table = eta_tradeoff.tradeoff(data)
    have, total = eta_tradeoff.models_present(data)
    assert total == 10 and len(table) == have * len(eta_tradeoff.ETAS)
    text = eta_tradeoff.summary(table, data)
    if have == 0:
        assert "0 of 10 are there" in text
    elif have < total:
        assert text.startswith(f"**Interim, {have} of 10 saved models**")
    else:
        assert "Interim" not in text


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
    assert eta_tradeoff.models_present(data) == (2, 2)
    # one model gone: the trade-off rests on the other and says it is interim
    os.remove(os.path.join(data, "ad_tiny", f"{eta_tradeoff.RANKED[1]}-twin_min_invert_linear", "seed_5", "model.zip"))
    partial = eta_tradeoff.tradeoff(data, etas=(0.5,))
    assert list(partial.experiment) == [eta_tradeoff.RANKED[0]]
    assert eta_tradeoff.summary(partial, data).startswith("**Interim, 1 of 2 saved models**")
    assert sweep(str(path), workers=1, data_dir=data).ok  # the run without its model is trained again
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
