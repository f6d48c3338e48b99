"""docs/using.md's own-system example, run as it stands on a system that is not reach-avoid (Pendulum + PD)."""

import os
import re

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest
from stable_baselines3.common.callbacks import BaseCallback

from shadowrl import (
    AgentDecisionDDPG,
    AgentDecisionTD3,
    CombinedPolicy,
    ShadowDDPG,
    make_shadow_env,
)
from shadowrl.networks import InvertingLinear

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TEST_STEPS = 5_000
"""The example's budget here. Measured with this seed (/tmp/readme_budget.py, 2026-12-17): at 3,000 steps agent decision is still
below pi^b (-1,259 against -1,134); at 5,000, pi^b -1,134, Q switch -546, agent decision -960."""


def _example() -> str:
    text = open(os.path.join(ROOT, "docs", "using.md")).read()
    block = re.search(r"<!-- BEGIN example: own-system -->\n```python\n(.*?)```\n<!-- END example: own-system -->", text, re.S)
    assert block, "docs/using.md lost its own-system example"
    return block.group(1)


def test_readme_example_ends_with_pi_c_at_or_above_pi_b_for_both_switches():
    code = _example()
    assert re.search(r"^STEPS = 10_000$", code, re.M)
    namespace: dict = {}
    exec(compile(code.replace("STEPS = 10_000", f"STEPS = {TEST_STEPS}"), "docs/using.md", "exec"), namespace)
    returns = namespace["returns"]
    assert returns["Q switch"] >= returns["baseline"], returns
    assert returns["agent decision"] >= returns["baseline"], returns
    assert namespace["q_model"].q_rule.bootstrap == "switch" and isinstance(namespace["agent_model"].actor.mu[-1], InvertingLinear)


def controller(obs):
    cos, sin, speed = obs[:, 0], obs[:, 1], obs[:, 2]
    return np.clip(-2.0 * np.arctan2(sin, cos) - 0.5 * speed, -2.0, 2.0)[:, None]


SMALL = {"learning_starts": 50, "batch_size": 32, "policy_kwargs": {"net_arch": [16, 16]}, "seed": 0}


@pytest.mark.parametrize("cls", [AgentDecisionTD3, AgentDecisionDDPG])
def test_save_load_keeps_the_bounded_decision_and_training_resumes_with_it(cls, tmp_path):
    env = make_shadow_env(gym.make("Pendulum-v1"), controller, switch="agent", eta=0.6)
    model = cls("MlpPolicy", env, **{**SMALL, "policy_kwargs": dict(SMALL["policy_kwargs"])}).learn(150)
    model.save(tmp_path / "model")
    loaded = cls.load(tmp_path / "model", env=env)
    for actor in (loaded.actor, loaded.actor_target):
        assert isinstance(actor.mu[-1], InvertingLinear)
    assert loaded.eta == 0.6 and len(loaded.critic.q_networks) == 2
    obs = np.stack([env.observation_space.sample() for _ in range(4)])
    np.testing.assert_array_equal(CombinedPolicy(loaded).predict(obs)[0], CombinedPolicy(model).predict(obs)[0])
    loaded.learn(100, reset_num_timesteps=False)
    assert loaded.num_timesteps == 250 and isinstance(loaded.actor.mu[-1], InvertingLinear)


def test_presets_name_the_paper_reading_and_the_default():
    q_env = make_shadow_env(gym.make("Pendulum-v1"), controller, switch="q")
    default, paper = ShadowDDPG("MlpPolicy", q_env, baseline=controller), ShadowDDPG("MlpPolicy", q_env, baseline=controller, preset="paper")
    assert (default.q_rule.bootstrap, default.q_rule.reduction, len(default.critic.q_networks)) == ("switch", "min", 2)
    assert (paper.q_rule.bootstrap, paper.q_rule.reduction, len(paper.critic.q_networks)) == ("actor", "q1", 1)
    agent_env = make_shadow_env(gym.make("Pendulum-v1"), controller, switch="agent")
    literal = AgentDecisionDDPG("MlpPolicy", agent_env, preset="paper")
    assert isinstance(literal.actor.mu[-1], __import__("torch").nn.Tanh) and len(literal.critic.q_networks) == 1
    with pytest.raises(ValueError, match="preset must be one of"):
        AgentDecisionTD3("MlpPolicy", agent_env, preset="tuned")
    with pytest.raises(ValueError, match="switch='agent'"):
        AgentDecisionTD3("MlpPolicy", gym.make("Pendulum-v1"))


def test_the_runner_builds_what_the_classes_build():
    """A shipped config's model is the library class with the config's settings: the runner's agent-decision runs
    and a user's AgentDecisionTD3 are one thing, parameter for parameter."""
    import torch

    from shadowrl.experiments import profiles
    from shadowrl.experiments.train import build_model, training_env

    config = profiles.load("ad_confirm").config("agent_decision_dense_eps02-td3_invert_linear").replace(total_steps=200, learning_starts=50)
    model = build_model(config, 5, training_env(config))
    assert type(model) is AgentDecisionTD3 and isinstance(model.actor.mu[-1], InvertingLinear)
    env = training_env(config)
    by_hand = AgentDecisionTD3(
        "MlpPolicy",
        env,
        seed=5,
        device="cpu",
        learning_rate=config.sb3.learning_rate,
        gamma=config.sb3.gamma,
        policy_kwargs={"net_arch": list(config.net_arch), "n_critics": 2},
        batch_size=config.sb3.batch_size,
        buffer_size=200,
        learning_starts=50,
        tau=config.sb3.tau,
        train_freq=(1, "step"),
        gradient_steps=1,
    )
    for a, b in zip(model.policy.parameters(), by_hand.policy.parameters()):
        assert torch.equal(a, b)


class _WhoActed(BaseCallback):
    """Records, per step, whether the agent's action ran (the Q switch's ``last_agent_acted``, the wrapper's info)."""

    def __init__(self) -> None:
        super().__init__()
        self.acted: list[bool] = []

    def _on_step(self) -> bool:
        acted = getattr(self.model, "last_agent_acted", None)
        self.acted.append(bool(acted[0]) if acted is not None else bool(self.locals["infos"][0]["agent_acted"]))
        return True


@pytest.mark.parametrize("switch", ["q", "agent"])
def test_warmup_baseline_keeps_the_random_warm_up_actions_off_the_system(switch):
    """With warmup="baseline", π^b acts in every one of SB3's random warm-up steps; afterwards the switch decides.
    With the default warmup="switch", the untrained switch hands some random actions to the system."""
    counts = {}
    for warmup in ("baseline", "switch"):
        env = make_shadow_env(gym.make("Pendulum-v1"), controller, switch=switch)
        cls = ShadowDDPG if switch == "q" else AgentDecisionDDPG
        extra = {"baseline": controller} if switch == "q" else {}
        # without the episode gate, whose default keeps π^b flying in any case (tests/test_earned.py)
        model = cls("MlpPolicy", env, learning_starts=300, warmup=warmup, gate=None, seed=0, device="cpu", policy_kwargs={"net_arch": [16]}, **extra)
        who = _WhoActed()
        model.learn(400, callback=who)
        counts[warmup] = (sum(who.acted[:300]), sum(who.acted[300:]))
    assert counts["baseline"][0] == 0 and counts["switch"][0] > 30
    with pytest.raises(ValueError, match="warmup"):
        ShadowDDPG("MlpPolicy", make_shadow_env(gym.make("Pendulum-v1"), controller, switch="q"), baseline=controller, warmup="never")


def _rule_inputs(ddpg_reach_avoid: list[int], ddpg_seeds: int = 5):
    """Synthetic ``per_seed`` runs (every form above π^b on Pendulum in 5 of 5) and an ``ad_confirm`` table in which
    the TD3 form is above π^b in 5 of 5 seeds and the DDPG form in the given counts, per Fig. 3 experiment (as
    ``variant_confirmation.seed_counts`` counts them)."""
    import pandas as pd

    from shadowrl.report import own_system

    runs = pd.DataFrame([{"experiment": e, "seed": s, "return": -100.0, "baseline return": -1000.0} for e in own_system.ARMS for s in range(5, 10)])
    rows = []
    for variant, counts, seeds in (("td3_invert_linear", [5, 5], 5), ("twin_min_invert_linear", ddpg_reach_avoid, ddpg_seeds)):
        for experiment, k in zip(own_system.FIG3, counts):
            rows.append({"variant": variant, "experiment": experiment, "seeds": seeds, "above": k})
    return runs, pd.DataFrame(rows)


def test_the_default_rule_says_the_fix_does_not_need_td3():
    from shadowrl.report import own_system

    _, sentence, cls = own_system.default_rule(*_rule_inputs([5, 4]))
    assert cls == "AgentDecisionDDPG" and "does not need TD3" in sentence
    # only the TD3 form serving is a state the closed studies' runs never reached (the DDPG form serves in them): an error
    with pytest.raises(ValueError, match="own_system and ad_confirm are closed"):
        own_system.default_rule(*_rule_inputs([5, 3]))
    # without the runs (a data folder without the studies), no form serves, and the rule keeps AgentDecisionTD3
    empty = own_system.per_seed("no_such_folder"), pd.DataFrame(columns=["variant", "experiment", "seeds", "above"])
    assert own_system.default_rule(*empty)[2] == "AgentDecisionTD3"


def test_readme_example_uses_the_form_the_rule_chose():
    """docs/using.md's own-system example shows the agent-decision class that the shipped runs make the default."""
    from shadowrl.report import own_system, variant_confirmation

    data_dir = os.path.join(ROOT, "data")
    _, _, confirm_runs, _ = variant_confirmation.confirmation(data_dir)
    _, _, cls = own_system.default_rule(own_system.per_seed(data_dir), variant_confirmation.seed_counts(confirm_runs))
    shown = re.search(r"^agent_model = (\w+)\(", _example(), re.M)
    assert shown and shown.group(1) == cls, (shown and shown.group(1), cls)


def test_the_reproduction_summary_reads_the_default_the_rule_chose():
    """REPRODUCTION.md's "package's default" column is the chosen form's, and a claim that form never ran says so."""
    from shadowrl.report import own_system, variant_confirmation

    data_dir = os.path.join(ROOT, "data")
    confirm, _, confirm_runs, _ = variant_confirmation.confirmation(data_dir)
    counts = variant_confirmation.seed_counts(confirm_runs)
    variant = own_system.chosen_variant(data_dir, counts)
    _, _, cls = own_system.default_rule(own_system.per_seed(data_dir), counts)
    # the numbers the rule reads are the table's "k of n"
    assert list(zip(counts.above, counts.seeds)) == list(zip(confirm["seeds above π^b"], confirm["seeds above π^b of"]))
    assert variant == own_system.CANDIDATES[cls][0]
    text = open(os.path.join(ROOT, "REPRODUCTION.md")).read()
    assert f"for agent decision, `{variant}` on held-out seeds 5-9" in " ".join(text.split())  # whatever the line wrap
    summary = pd.read_csv(os.path.join(ROOT, "figures", "tables", "reproduction_summary.csv"))
    ad = summary[summary.claim.str.startswith(("Agent decision", "λ=2"))]
    assert len(ad) == 3 and all(variant in cell for cell in ad["ours, the package's default"])
