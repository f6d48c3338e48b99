"""Shadow mode's peers: who acts when (env semantics), and that each deploys the policy its paper describes."""

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

import shadowrl
from shadowrl import TTrain, go_to_goal
from shadowrl.callbacks import policies_for
from shadowrl.experiments import profiles, registry
from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.train import build_model, train_run, training_env
from shadowrl.peers import (
    JumpStartCurriculum,
    JumpStartDDPG,
    JumpStartTD3,
    ResidualWrapper,
    residual_policy,
)
from shadowrl.peers.jump_start import horizons
from shadowrl.shadow.prefix import BaselinePrefix

TINY = {"total_steps": 300, "eval_every": 150, "test_episodes": 4, "seeds": (0,), "learning_starts": 50, "batch_size": 16, "net_arch": (16, 16)}


def test_residual_zero_is_the_baseline(blocked_scenario):
    env = ResidualWrapper(gym.make(shadowrl.ENV_ID), go_to_goal)
    ref = gym.make(shadowrl.ENV_ID)
    obs, _ = env.reset(options=blocked_scenario)
    ref_obs, _ = ref.reset(options=blocked_scenario)
    for _ in range(5):
        obs, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
        ref_obs, *_ = ref.step(go_to_goal(ref_obs[None])[0].astype(np.float32))
        np.testing.assert_allclose(obs, ref_obs)
        assert info["agent_acted"] and np.allclose(info["executed_action"], info["baseline_action"])


def test_residual_adds_and_clips(open_scenario):
    env = ResidualWrapper(gym.make(shadowrl.ENV_ID), go_to_goal, scale=0.5)
    env.reset(options=open_scenario)  # agent (1, 1), goal (8, 2): baseline (1, 1)
    _, _, _, _, info = env.step(np.array([1.0, -1.0], dtype=np.float32))
    np.testing.assert_allclose(info["baseline_action"], [1.0, 1.0])
    np.testing.assert_allclose(info["executed_action"], [1.0, 0.5])  # clip(1 + 0.5) = 1; 1 - 0.5 = 0.5
    with pytest.raises(ValueError, match="scale"):
        ResidualWrapper(gym.make(shadowrl.ENV_ID), go_to_goal, scale=0)


def test_residual_deploys_baseline_plus_residual():
    class Constant:
        def predict(self, obs, deterministic=True):
            return np.tile([0.5, -2.0], (len(obs), 1)), None

    obs = np.array([[1, 1, 8, 2, 0, 0, 0, 0, 0], [5, 5, 5.2, 5, 0, 0, 0, 0, 0]], dtype=np.float32)
    action, acted = residual_policy(Constant(), go_to_goal, -np.ones(2), np.ones(2))(obs)
    np.testing.assert_allclose(action, [[1.0, 0.0], [0.7, -1.0]], atol=1e-6)
    assert acted.all()


def test_the_untrained_residual_agent_runs_the_baseline():
    """residual_init 'zero' (Silver et al. 2018): before any update the deployed policy is pi^b exactly; SB3's own
    initialisation ('default') is not; and after updates the zeroed layer learns."""
    config = registry.get("peer_residual_sparse_eps002").replace(**TINY)
    obs = np.array([[1, 1, 8, 2, 0, 0, 0, 0, 0], [5, 5, 5.2, 5, 0, 0, 0, 0, 0], [3, 7, 9, 1, 1, 0, 0, 1, 0]], dtype=np.float32)
    model = build_model(config, 0, training_env(config))
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], 0.0)
    np.testing.assert_array_equal(model.actor_target(model.actor.obs_to_tensor(obs)[0]).detach().numpy(), 0.0)
    pols = policies_for(model, "none", go_to_goal, residual_scale=1.0)
    np.testing.assert_allclose(pols["agent"](obs)[0], np.clip(go_to_goal(obs), -1, 1), atol=1e-7)
    default = build_model(config.replace(residual_init="default"), 0, training_env(config))
    assert np.abs(default.predict(obs, deterministic=True)[0]).max() > 1e-3
    model.learn(200)
    assert np.abs(model.predict(obs, deterministic=True)[0]).max() > 0  # the residual moved off zero


def test_residual_init_is_checked():
    with pytest.raises(ValueError, match="residual_init"):
        ExperimentConfig.from_dict(dict(name="x", switch="none", peer="residual", residual_init="ones"))
    with pytest.raises(ValueError, match="residual_init"):
        ExperimentConfig.from_dict(dict(name="x", switch="agent", residual_init="default"))  # only the residual peer has one
    with pytest.raises(ValueError, match="residual_init"):
        ExperimentConfig.from_dict(dict(name="x", switch="none", peer="residual", algo="sac"))  # zero needs a deterministic actor
    ExperimentConfig.from_dict(dict(name="x", switch="none", peer="residual", algo="sac", residual_init="default"))


@pytest.mark.parametrize("algo, cls", [("ddpg", JumpStartDDPG), ("td3", JumpStartTD3)])
def test_jump_start_stores_the_guides_steps(algo, cls):
    """The guide's first h steps of every episode go into the buffer, beside the agent's own."""
    config = registry.get("peer_jsrl_random_sparse_eps002").replace(**TINY, jsrl_max_horizon=5, algo=algo)
    env = training_env(config)
    model = build_model(config, 0, env)
    assert type(model) is cls
    model.learn(200)
    prefix = env.envs[0].get_wrapper_attr("t_train")
    assert prefix == TTrain("uniform", 0, 5)
    assert model.replay_buffer.size() > 200  # the agent's 200 steps and the guide's


def test_curriculum_shortens_the_horizon_to_zero(monkeypatch):
    """With evaluations that never get worse, every evaluation after the first moves one stage down."""
    import shadowrl.peers.jump_start as js

    monkeypatch.setattr(js, "jump_start_return", lambda *a, **k: 1.0)
    env = DummyVecEnv([lambda: BaselinePrefix(gym.make(shadowrl.ENV_ID), go_to_goal, TTrain("none"), record=True)])
    model = JumpStartDDPG("MlpPolicy", env, learning_starts=10, batch_size=8, policy_kwargs={"net_arch": [8]}, seed=0, device="cpu")
    cb = JumpStartCurriculum(lambda: gym.make(shadowrl.ENV_ID), [{}], go_to_goal, max_horizon=4, n_stages=2, tolerance=0.1, eval_every=20)
    model.learn(100, callback=cb)
    assert cb.horizons == [4, 2, 0] and cb.h == 0
    assert [r["h"] for r in cb.history] == [4, 4, 2]
    assert [r["next_h"] for r in cb.history] == [4, 2, 0]  # the horizon used after each evaluation
    assert env.envs[0].get_wrapper_attr("t_train") == TTrain("uniform", 0, 0)


def test_curriculum_waits_while_the_return_drops(monkeypatch):
    import shadowrl.peers.jump_start as js

    returns = iter([100.0, 50.0, 40.0, 99.0, 99.0])
    monkeypatch.setattr(js, "jump_start_return", lambda *a, **k: next(returns))
    env = DummyVecEnv([lambda: BaselinePrefix(gym.make(shadowrl.ENV_ID), go_to_goal, TTrain("none"), record=True)])
    model = JumpStartDDPG("MlpPolicy", env, learning_starts=10, batch_size=8, policy_kwargs={"net_arch": [8]}, seed=0, device="cpu")
    cb = JumpStartCurriculum(lambda: gym.make(shadowrl.ENV_ID), [{}], go_to_goal, max_horizon=4, n_stages=4, tolerance=0.05, eval_every=20)
    model.learn(100, callback=cb)
    # 100 sets the best; 50 and 40 are not within 5 % of it; 99 is: one stage down
    assert [r["h"] for r in cb.history] == [4, 4, 4, 4, 3]


def test_horizons_and_bad_settings():
    assert horizons(50, 10) == [50, 45, 40, 35, 30, 25, 20, 15, 10, 5, 0]
    with pytest.raises(ValueError, match="max_horizon"):
        horizons(0, 3)
    with pytest.raises(ValueError, match="peer"):
        ExperimentConfig.from_dict(dict(name="x", switch="q", peer="residual"))
    with pytest.raises(ValueError, match="peer"):
        ExperimentConfig.from_dict(dict(name="x", switch="none", peer="imitation"))
    with pytest.raises(ValueError, match="jsrl_tolerance"):
        ExperimentConfig.from_dict(dict(name="x", switch="none", peer="jsrl_curriculum", jsrl_tolerance=2))


@pytest.mark.parametrize("peer", ["jsrl_curriculum", "jsrl_random", "residual"])
def test_each_peer_trains_and_deploys_its_policy(peer, tmp_path):
    config = registry.get(f"peer_{peer}_sparse_eps002").replace(**TINY, jsrl_max_horizon=3, jsrl_stages=1)
    train_run(config, 0, str(tmp_path))
    ev = pd.read_csv(tmp_path / "eval.csv")
    assert set(ev.policy) == {"agent", "baseline"}  # the deployed policy and pi^b
    train = pd.read_csv(tmp_path / "train.csv")
    assert len(train) and (train.agent_share <= 1).all()
    if peer.startswith("jsrl"):
        assert (train.prefix_length <= 3).all()  # the guide acts for at most H steps
    if peer == "jsrl_curriculum":
        schedule = pd.read_csv(tmp_path / "jsrl.csv")
        assert list(schedule.columns) == ["timesteps", "h", "return", "best", "next_h"] and set(schedule.h) <= {3, 0}
    # what is deployed: the agent alone for jump-start RL, baseline + residual for residual RL
    env = training_env(config)
    model = build_model(config, 0, env)
    obs = np.array([[1, 1, 8, 2, 0, 0, 0, 0, 0]], dtype=np.float32)
    pols = policies_for(model, "none", go_to_goal, residual_scale=1.0 if peer == "residual" else None)
    a_agent = np.clip(model.predict(obs, deterministic=True)[0], -1, 1)
    expected = np.clip(a_agent + go_to_goal(obs), -1, 1) if peer == "residual" else a_agent
    np.testing.assert_allclose(pols["agent"](obs)[0], expected, atol=1e-6)


@pytest.mark.parametrize("peer", ["jsrl_curriculum", "jsrl_random", "residual"])
def test_each_peer_gives_the_same_numbers_for_the_same_seed(peer, tmp_path):
    """The random horizon, the curriculum's schedule and the residual's exploration all come from the seed."""
    config = registry.get(f"peer_{peer}_dense_eps02").replace(**TINY, jsrl_max_horizon=3, jsrl_stages=1)
    for name in ("a", "b"):
        train_run(config, 0, str(tmp_path / name))
    files = ["eval.csv", "train.csv"] + (["jsrl.csv"] if peer == "jsrl_curriculum" else [])
    for f in files:
        pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "a" / f), pd.read_csv(tmp_path / "b" / f))
    if peer == "jsrl_random":  # the horizon really is drawn: not every episode has the same prefix
        assert pd.read_csv(tmp_path / "a" / "train.csv").prefix_length.nunique() > 1


def test_peers_profile_covers_the_peer_set():
    prof = profiles.load("peers")
    assert set(prof.names()) == set(registry.PEER_EXPERIMENTS)
    assert all(c.total_steps == 100_000 and len(c.seeds) == 5 for c in prof.configs())
    assert set(profiles.load("reduced").names()) == set(registry.EXPERIMENTS)  # the shipped profile is unchanged


def test_without_every_arms_runs_the_peers_report_is_their_progress_lines(tmp_path):
    """The peers notebook never trains: before every arm's runs are in, the report writes nothing and says how far each
    profile is, with the command that resumes it."""
    from shadowrl.report import comparison

    peer_report = comparison.report(str(tmp_path / "data"), str(tmp_path / "figures"))
    assert peer_report.table.empty and comparison.render_table(peer_report.table).empty and peer_report.followup.empty
    lines = peer_report.summary.split("\n\n")
    assert [line.split("`")[1] for line in lines] == [*comparison.PROFILES, comparison.HORIZON_FOLLOWUP_PROFILE]
    assert lines[0] == "`reduced`: 0 of 60 runs done; `python -m shadowrl sweep --profile reduced` resumes."
    assert not (tmp_path / "figures").exists()


def test_winners_sentence_counts_seeds_and_names_tied_arms():
    """The README sentence: the best arm with its seed count against pi^b; tied arms joined by "and" (labels hold commas)."""
    from shadowrl.report import comparison

    setting = comparison.ARMS[0].setting
    labels = [a.label for a in comparison.ARMS if a.setting == setting]
    seeds = {
        f"{setting}|{labels[0]}": pd.DataFrame(
            {
                "goal_rate": [0.9, 0.1, 0.8],
                "baseline_goal_rate": [0.5] * 3,
                "cumulative_regret": [1.0, 2.0, 3.0],
                "worse_than_baseline": [0.1, 0.2, 0.3],
                "training_collisions": [10, 20, 30],
            }
        ),
        f"{setting}|{labels[1]}": pd.DataFrame(
            {
                "goal_rate": [0.2, 0.2, 0.2],
                "baseline_goal_rate": [0.5] * 3,
                "cumulative_regret": [-5.0, -5.0, -5.0],
                "worse_than_baseline": [0.3, 0.3, 0.3],
                "training_collisions": [20, 20, 20],
            }
        ),
    }
    line = comparison.winners(seeds).splitlines()[0]
    assert f"highest deployed goal rate: {labels[0]} (0.60, above π^b in 2 of 3 seeds)" in line
    assert f"lowest cumulative regret while learning: {labels[1]} (-5)" in line
    assert f"fewest training episodes worse than π^b: {labels[0]} (0.20)" in line
    assert f"fewest training collision steps: {labels[0]} and {labels[1]} (20)" in line  # a tie names both
    assert line.startswith(f"- {setting}: ")
    # A tie on goal rate gives each leader its own count of seeds above pi^b, in the order they are named.
    seeds[f"{setting}|{labels[1]}"] = seeds[f"{setting}|{labels[1]}"].assign(goal_rate=[0.6, 0.6, 0.6])
    assert (
        f"highest deployed goal rate: {labels[0]} and {labels[1]} (0.60, above π^b in 2 of 3 and 3 of 3 seeds, in that order)"
        in comparison.winners(seeds)
    )
    seeds[f"{setting}|{labels[1]}"] = seeds[f"{setting}|{labels[1]}"].assign(goal_rate=[0.9, 0.1, 0.8])
    assert f"{labels[0]} and {labels[1]} (0.60, above π^b in 2 of 3 seeds each)" in comparison.winners(seeds)


def test_winners_lists_every_arm_by_seeds_above_the_baseline_and_names_the_best_peer():
    """Under each setting: arms grouped by k of n seeds above pi^b (most first), and the best arm that is not shadow mode."""
    from shadowrl.report import comparison

    setting = comparison.ARMS[0].setting
    arms = [a for a in comparison.ARMS if a.setting == setting]
    peers = [a.label for a in arms if a.method != "shadow mode"]
    shadow = [a.label for a in arms if a.method == "shadow mode"]

    def frame(goal_rates):
        n = len(goal_rates)
        return pd.DataFrame(
            {
                "goal_rate": goal_rates,
                "baseline_goal_rate": [0.5] * n,
                "cumulative_regret": [0.0] * n,
                "worse_than_baseline": [0.1] * n,
                "training_collisions": [1] * n,
            }
        )

    seeds = {
        f"{setting}|{shadow[0]}": frame([0.9, 0.9, 0.9]),
        f"{setting}|{peers[0]}": frame([0.6, 0.7, 0.1]),
        f"{setting}|{peers[1]}": frame([0.6, 0.4, 0.3]),
    }
    lines = comparison.winners(seeds).splitlines()
    assert lines[1:4] == [
        f"  - above π^b in 3 of 3 seeds: {shadow[0]}.",
        f"  - above π^b in 2 of 3 seeds: {peers[0]}.",
        f"  - above π^b in 1 of 3 seeds: {peers[1]}.",
    ]
    # the shadow-mode arm has the highest goal rate, but the best peer is the best arm of the other methods
    assert lines[4] == f"  - best peer (not shadow mode) by deployed goal rate: {peers[0]} (0.47, above π^b in 2 of 3 seeds)."
    seeds[f"{setting}|{peers[1]}"] = frame([0.0, 0.0, 0.0])
    seeds[f"{setting}|{peers[0]}"] = frame([0.0, 0.0, 0.0])
    lines = comparison.winners(seeds).splitlines()
    assert lines[2] == f"  - above π^b in 0 of 3 seeds: {peers[0]}; {peers[1]}."
    assert lines[3] == "  - best peer (not shadow mode) by deployed goal rate: all 2 peers tie (0.00, above π^b in 0 of 3 seeds each)."
    seeds[f"{setting}|{peers[1]}"] = frame([0.6, 0.0, 0.0])  # tied on the mean, split differently: named, in order
    seeds[f"{setting}|{peers[0]}"] = frame([0.2, 0.2, 0.2])
    assert f"by deployed goal rate: {peers[0]} and {peers[1]} (0.20, above π^b in 0 of 3 and 1 of 3 seeds, in that order)." in comparison.winners(
        seeds
    )


def test_curriculum_note_and_figure_say_whether_the_guide_horizon_reached_zero(tmp_path):
    from shadowrl.report import comparison, plots

    rows = [(0, 5000, 4, 4), (0, 10000, 4, 2), (0, 15000, 2, 0), (1, 5000, 4, 4), (1, 10000, 4, 2), (1, 15000, 2, 2)]
    horizons = pd.DataFrame(
        [
            {"arm": "jump-start RL, curriculum", "setting": "dense ε=0.2", "seed": s, "timesteps": t, "h": h, "next_h": n, "total_steps": 20000}
            for s, t, h, n in rows
        ]
    )
    assert list(horizons.columns) == list(comparison.HORIZON_COLUMNS)
    assert comparison.curriculum_note(horizons) == "guide horizon reached 0 in 1 of 2 seeds (at 15,000 steps); still guided at the end: seed 1 h = 2"
    fig = plots.jsrl_horizons(horizons, "t")
    (line,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == "seed 1"]
    assert list(line.get_xdata()) == [0, 5000, 10000, 15000, 20000] and np.allclose(line.get_ydata(), [4.8, 4.8, 2.8, 2.8, 2.8])  # offset +0.8


def test_the_curriculum_arm_end_to_end_at_a_tiny_budget(tmp_path, monkeypatch):
    """A tiny peers profile: a swept curriculum arm's schedule is read back from its run folders, and its per-seed numbers."""
    import shutil

    import yaml

    from shadowrl.experiments.sweep import sweep
    from shadowrl.report import comparison

    profile_dir = tmp_path / "profiles"
    shutil.copytree(profiles.PROFILE_DIR, profile_dir)
    spec = yaml.safe_load((profile_dir / "peers.yaml").read_text())
    spec["defaults"] = {**{k: list(v) if isinstance(v, tuple) else v for k, v in TINY.items()}, "jsrl_max_horizon": 3, "jsrl_stages": 1}
    (profile_dir / "peers.yaml").write_text(yaml.safe_dump(spec))
    monkeypatch.setattr(profiles, "PROFILE_DIR", str(profile_dir))
    data = str(tmp_path / "data")
    assert sweep("peers", ["peer_jsrl_curriculum_dense_eps02"], workers=1, data_dir=data).ok

    arm = next(a for a in comparison.ARMS if a.experiment == "peer_jsrl_curriculum_dense_eps02")
    horizons = comparison.curriculum_horizons(data, [arm])  # the one arm swept: a finished study reads every arm's
    assert set(horizons.arm) == {"jump-start RL, curriculum"} and set(horizons.setting) == {"dense ε=0.2"} and set(horizons.seed) == {0}
    assert (horizons.total_steps == TINY["total_steps"]).all() and set(horizons.h) <= {3, 0}
    assert comparison.curriculum_note(horizons).startswith("guide horizon reached 0 in ") and " of 1 seeds" in comparison.curriculum_note(horizons)
    assert comparison.per_seed(arm, data).seed.tolist() == [0]


def test_peer_table_numbers_on_the_shipped_arms():
    """The complete shipped arms: costs while learning read from train.csv, deployed numbers from eval.csv."""
    import os

    from shadowrl.report import comparison

    data = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    arm = next(a for a in comparison.ARMS if a.experiment == "q_switch_sparse_eps002")
    s = comparison.per_seed(arm, data)
    assert len(s) == 5 and s.seed.tolist() == [0, 1, 2, 3, 4]
    assert ((0 <= s.worse_than_baseline) & (s.worse_than_baseline <= 1)).all() and (s.training_collisions >= 0).all()
    assert (s.goal_rate > s.baseline_goal_rate).all()  # as the reproduction table says: 5 of 5


def test_the_agent_decision_variant_arm_has_its_own_runs_at_the_peers_budget():
    from shadowrl.report import comparison

    prof = profiles.load(comparison.AD_VARIANT_PROFILE)
    arms = [a for a in comparison.ARMS if a.profile == prof.name]
    assert {a.setting for a in arms} == {"sparse ε=0.02", "dense ε=0.2"} and len(arms) == 2 * len(prof.variants)
    for arm in arms:
        config = prof.config(arm.experiment)
        assert config.switch == "agent" and config.total_steps == 100_000 and list(config.seeds) == [0, 1, 2, 3, 4]
        assert config.test_seed_offset == profiles.load("peers").config("peer_residual_dense_eps02").test_seed_offset  # the same test set
        screened = profiles.load("ad_screen").config(arm.experiment)  # the variant is the one the screen ran
        assert (config.algo, config.agent.decision_gradient) == (screened.algo, screened.agent.decision_gradient)


def test_horizon_followup_is_judged_seed_by_seed_against_the_shipped_curriculum(monkeypatch):
    """The pre-registered follow-up (H = 10 against H = 50): paired per seed, then the majority rule (4 of 5)."""
    from shadowrl.report import comparison

    sparse, dense = dict.fromkeys(a.setting for a in comparison.ARMS)
    goal = {("peers", 0): 0.0, ("peers", 1): 0.1, ("peers", 2): 0.2, ("peers", 3): 0.3, ("peers", 4): 0.4}
    goal.update({("peers_jsrl_h10", s): g + (0.5 if s != 2 else -0.1) for (_, s), g in list(goal.items())})

    seeds = [0, 1, 2, 3, 4]  # both profiles' seeds, each run done (the follow-up is finished)

    def fake_per_seed(arm, data_dir):
        return pd.DataFrame(
            {"seed": seeds, "goal_rate": [goal[(arm.profile, s)] for s in seeds], "cumulative_regret": [-goal[(arm.profile, s)] for s in seeds]}
        )

    def fake_horizons(arm, data_dir):
        end = 0 if arm.profile == comparison.HORIZON_FOLLOWUP_PROFILE else 5
        return pd.DataFrame({"seed": seeds, "timesteps": 5000, "h": 10, "next_h": end})

    monkeypatch.setattr(comparison, "per_seed", fake_per_seed)
    monkeypatch.setattr(comparison, "_arm_horizons", fake_horizons)
    table, text = comparison.horizon_followup("unused")
    assert list(table.setting) == [sparse] * 5 + [dense] * 5 and list(table.seed) == [0, 1, 2, 3, 4] * 2
    assert table["goal rate, H = 10"].tolist()[:5] == pytest.approx([0.5, 0.6, 0.1, 0.8, 0.9])
    assert (table["final guide horizon, H = 10"] == 0).all() and (table["final guide horizon, H = 50"] == 5).all()
    first, second = text.splitlines()
    assert first.startswith(f"- {sparse}, seeds 0, 1, 2, 3, 4: ") and second.startswith(f"- {dense}, seeds 0, 1, 2, 3, 4: ")
    assert "higher goal rate in 4 of 5 (lower in 1), a lower cumulative regret in 4 of 5" in first
    assert "reached 0 in 5 of 5 (H = 50: 0 of 5). Verdict: H = 10 better." in first
    goal.update({("peers_jsrl_h10", s): goal[("peers", s)] + (0.5 if s < 2 else -0.1) for s in range(5)})
    assert "Verdict: no difference shown." in comparison.horizon_followup("unused")[1]  # higher in 2, lower in 3: neither 4 of 5


def test_arm_styles_tell_every_arm_apart_and_shadow_mode_from_its_peers():
    from shadowrl.report import comparison, plots

    labels = list(dict.fromkeys(a.label for a in comparison.ARMS))
    shadow = {a.label for a in comparison.ARMS if a.method == "shadow mode"}
    styles = plots.arm_styles(labels, shadow)
    assert len({tuple(s["color"]) for s in styles.values()}) == len(labels)  # one colour per arm
    assert {styles[a]["linestyle"] for a in shadow} == {"-"} and {styles[a]["linestyle"] for a in set(labels) - shadow} == {"--"}
    assert {styles[a]["marker"] for a in shadow} == {"o"} and {styles[a]["marker"] for a in set(labels) - shadow} == {"s"}
    assert len(plots.arm_styles([f"arm {i}" for i in range(12)])) == 12  # more arms than colours: still one style each


def test_readme_peers_block_carries_the_horizon_followup(tmp_path):
    """The README's peers section ends with the follow-up's generated sentences, read from its summary file."""
    from shadowrl.report import comparison, readme

    (tmp_path / "peers_summary.md").write_text("- the peers line\n")
    (tmp_path / f"{comparison.HORIZON_FOLLOWUP_PROFILE}_summary.md").write_text("- the follow-up line. Verdict: x.\n")
    block = readme.peers_block(str(tmp_path))
    assert block.index("- the peers line") < block.index("Follow-up:") < block.index("- the follow-up line. Verdict: x.")
    assert block.endswith("- the follow-up line. Verdict: x.")
