import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import DDPG
from stable_baselines3.common.vec_env import DummyVecEnv

import shadowrl
from shadowrl import (
    CombinedPolicy,
    ShadowDDPG,
    ShadowSAC,
    ShadowTD3,
    TTrain,
    go_to_goal,
    make_shadow_env,
)
from shadowrl.shadow import q_switch
from shadowrl.shadow.q_switch import combined_target_values


def small(**overrides):
    """Fresh tiny-model kwargs each time (SB3's SAC writes into policy_kwargs). These tests read the per-step switch
    itself, so without the episode gate that keeps π^b flying until the learner has earned control (test_earned.py)."""
    return {
        "gate": None,
        "policy_kwargs": {"net_arch": [16, 16]},
        "learning_starts": 20,
        "batch_size": 16,
        "buffer_size": 2000,
        "seed": 0,
        "device": "cpu",
        **overrides,
    }


def sb3_small(**overrides):
    """:func:`small` for SB3's own classes, which have no gate."""
    kwargs = small(**overrides)
    kwargs.pop("gate")
    return kwargs


def vec_env(switch="q", t_train=TTrain("none")):
    return DummyVecEnv([lambda: make_shadow_env(gym.make(shadowrl.ENV_ID), go_to_goal, switch, t_train)])


class HandSetCritic(th.nn.Module):
    """Q(s, a) = w . a: prefers actions along ``w``, whatever the state."""

    def __init__(self, w, n_critics=1):
        super().__init__()
        self.w = th.tensor(w, dtype=th.float32)
        self.n_critics = n_critics

    def forward(self, obs, actions):
        q = (actions * self.w).sum(dim=1, keepdim=True)
        return tuple(q for _ in range(self.n_critics))


@pytest.mark.parametrize("w, agent_should_act", [([0.0, 1.0], True), ([1.0, 0.0], False)])
def test_buffer_stores_the_executed_action(w, agent_should_act):
    env = DummyVecEnv([lambda: gym.make(shadowrl.ENV_ID)])
    model = ShadowDDPG("MlpPolicy", env, baseline=go_to_goal, **small(learning_starts=0))
    model._setup_learn(total_timesteps=10)
    model.critic = HandSetCritic(w)  # the agent's action is forced to (0, 1): straight up
    model.actor.forward = lambda obs: th.tensor([[0.0, 1.0]]).repeat(obs.shape[0], 1)
    obs = np.array([[1, 1, 8, 1, 0, 0, 0, 0, 0]], dtype=np.float32)  # baseline says (1, 0): right
    model._last_obs = obs
    executed, buffer_action = model._sample_action(learning_starts=0, action_noise=None, n_envs=1)
    assert model.last_agent_acted.tolist() == [agent_should_act]
    expected = [0.0, 1.0] if agent_should_act else [1.0, 0.0]
    np.testing.assert_allclose(executed[0], expected, atol=1e-6)
    np.testing.assert_allclose(buffer_action[0], expected, atol=1e-6)
    # And through the real rollout path: what the env ran is what the buffer holds.
    new_obs, reward, dones, infos = env.step(executed)
    model._store_transition(model.replay_buffer, buffer_action, new_obs, reward, dones, infos)
    np.testing.assert_allclose(model.replay_buffer.actions[model.replay_buffer.pos - 1, 0], expected, atol=1e-6)


def test_the_floor_opens_only_where_the_critic_is_sure_the_baseline_is_headed_below_it():
    """``q_floor``: the agent's better proposal runs only where ``Q(s, a^b) + 2 * error < q_floor``; before the critic
    has been checked the error is infinite and nothing is handed over. The TD target reads the same gate."""
    env = DummyVecEnv([lambda: gym.make(shadowrl.ENV_ID)])
    model = ShadowDDPG("MlpPolicy", env, baseline=go_to_goal, q_floor=0.0, **small())
    model.critic = HandSetCritic([0.0, 1.0], n_critics=2)  # prefers the agent's (0, 1): Q = 1 against the baseline's 0
    obs = np.array([[1, 1, 8, 1, 0, 0, 0, 0, 0]] * 2, dtype=np.float32)
    agent, baseline = np.array([[0.0, 1.0], [0.0, 1.0]]), np.array([[1.0, 0.0], [1.0, -3.0]])  # Q(s, a^b) = 0 and -3
    assert model.calibration is not None and model.calibration.value == float("inf")
    assert model.decide(obs, agent, baseline)[0].tolist() == [False, False]  # unchecked critic: closed
    model.calibration.value = 1.0  # open only where Q(s, a^b) + 2 < 0
    acted, q_agent, q_baseline = model.decide(obs, agent, baseline)
    assert acted.tolist() == [False, True] and q_baseline.tolist() == [0.0, -3.0]
    assert model.floor_open(th.tensor([[0.0], [-3.0]])).flatten().tolist() == [False, True]  # the target's branch, as tensors
    model.q_floor = None
    assert model.decide(obs, agent, baseline)[0].tolist() == [True, True]


def test_the_episode_error_is_the_error_of_the_critics_mean_over_each_episode():
    """``per="episode"`` (candidate 9's gate): the root mean square of each episode's mean ``Q - G``, so errors that
    cancel within an episode do not count; ``per="step"`` counts every step's. Truncated episodes are not checked."""
    from shadowrl.shadow.calibration import CriticCalibration

    steps, episodes = CriticCalibration(gamma=1.0, window=100), CriticCalibration(gamma=1.0, window=100, per="episode")
    for calibration in (steps, episodes):
        for reward, end in ((0.0, False), (1.0, True), (0.0, False), (0.0, True), (5.0, False)):
            calibration.record(np.zeros(1), np.zeros(1), reward, terminated=end, truncated=False)
        calibration.record(np.zeros(1), np.zeros(1), 0.0, terminated=False, truncated=True)  # dropped: cut short
    # returns-to-go: episode 1 (1, 1), episode 2 (0, 0); the critic predicts (2, 0) and (1, -1)
    predictions = iter([np.array([2.0, 0.0, 1.0, -1.0])] * 2)
    assert steps.update(lambda obs, actions: next(predictions)) == 1.0  # errors (1, -1, 1, -1)
    assert episodes.update(lambda obs, actions: next(predictions)) == 0.0  # episode means (0, 0)
    with pytest.raises(ValueError, match="per"):
        CriticCalibration(gamma=1.0, window=100, per="batch")


def test_the_floors_error_measure_is_checked_and_needs_a_floor():
    env = DummyVecEnv([lambda: gym.make(shadowrl.ENV_ID)])
    model = ShadowDDPG("MlpPolicy", env, baseline=go_to_goal, q_floor=0.0, q_floor_error="episode", **small())
    assert model.calibration is not None and model.calibration.per == "episode"
    with pytest.raises(ValueError, match="q_floor_error"):
        ShadowDDPG("MlpPolicy", env, baseline=go_to_goal, q_floor=0.0, q_floor_error="batch", **small())
    with pytest.raises(ValueError, match="q_floor_error"):
        ShadowDDPG("MlpPolicy", env, baseline=go_to_goal, q_floor_error="episode", **small())


def test_margin_gives_ties_to_the_baseline():
    env = DummyVecEnv([lambda: gym.make(shadowrl.ENV_ID)])
    model = ShadowDDPG("MlpPolicy", env, baseline=go_to_goal, q_margin=0.5, **small())
    model.critic = HandSetCritic([0.0, 1.0])
    obs = np.array([[1, 1, 8, 1, 0, 0, 0, 0, 0]], dtype=np.float32)
    # Q(agent (0, 1)) = 1 vs Q(baseline (1, 0)) = 0: better, but not by more than 0.5 + 0.6 ...
    assert model.decide(obs, np.array([[0.0, 1.0]]), np.array([[1.0, 0.0]]))[0].tolist() == [True]
    acted, q_agent, q_baseline = model.decide(obs, np.array([[0.0, 0.4]]), np.array([[1.0, 0.0]]))
    assert acted.tolist() == [False]
    np.testing.assert_allclose([q_agent[0], q_baseline[0]], [0.4, 0.0], atol=1e-6)


def test_twin_critic_reduction():
    env = DummyVecEnv([lambda: gym.make(shadowrl.ENV_ID)])
    model = ShadowTD3("MlpPolicy", env, baseline=go_to_goal, q_reduction="min", **small())

    class Twin(th.nn.Module):
        def forward(self, obs, actions):
            return actions[:, :1] * 1.0, actions[:, :1] * -1.0

    model.critic = Twin()
    obs = np.zeros((1, 9), dtype=np.float32)
    assert model.q_values(obs, np.array([[0.5, 0.0]])).tolist() == [-0.5]


def test_switch_target_values_the_combined_policy():
    env = DummyVecEnv([lambda: gym.make(shadowrl.ENV_ID)])
    model = ShadowDDPG("MlpPolicy", env, baseline=go_to_goal, q_bootstrap="switch", **small())
    next_obs = th.tensor([[1, 1, 8, 1, 0, 0, 0, 0, 0], [5, 5, 1, 5, 0, 0, 0, 0, 0]], dtype=th.float32)
    next_actions = th.tensor([[0.5, 0.0], [0.5, 0.0]])
    (q,) = combined_target_values(model, HandSetCritic([1.0, 0.0]), next_obs, next_actions)
    # Row 0: baseline (1, 0) has Q 1 > 0.5: the target uses it. Row 1: baseline (-1, 0) has Q -1: the actor's.
    assert q[:, 0].tolist() == [1.0, 0.5]
    model.critic_target = HandSetCritic([1.0, 0.0])
    y = q_switch.td_target(model, th.tensor([[1.0], [1.0]]), th.tensor([[0.0], [1.0]]), 0.5, next_obs, next_actions)
    assert y[:, 0].tolist() == [1.5, 1.0]  # r + (1 - d) * gamma * Q'(s', c(s')); a terminal row bootstraps nothing


@pytest.mark.parametrize("cls", [ShadowDDPG, ShadowTD3, ShadowSAC])
@pytest.mark.parametrize("bootstrap", ["actor", "switch"])
def test_tiny_learn_each_algorithm(cls, bootstrap):
    model = cls("MlpPolicy", vec_env(t_train=TTrain("uniform", 0, 5)), baseline=go_to_goal, q_bootstrap=bootstrap, **small())
    model.learn(total_timesteps=120)
    assert model.num_timesteps == 120 and model.last_agent_acted is not None
    pi_c = CombinedPolicy(model)
    action, acted = pi_c.predict(np.zeros((4, 9), dtype=np.float32) + 3)
    assert action.shape == (4, 2) and acted.shape == (4,)


def test_save_and_load_keep_the_switch(tmp_path):
    model = ShadowDDPG("MlpPolicy", vec_env(), baseline=go_to_goal, q_margin=3.0, q_bootstrap="switch", **small())
    model.learn(total_timesteps=60)
    model.save(tmp_path / "m.zip")
    loaded = ShadowDDPG.load(tmp_path / "m.zip", device="cpu")
    assert loaded.q_rule == model.q_rule and loaded.baseline is not None
    obs = np.random.default_rng(0).uniform(0, 10, (8, 9)).astype(np.float32)
    np.testing.assert_array_equal(CombinedPolicy(loaded).predict(obs)[0], CombinedPolicy(model).predict(obs)[0])


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"q_margin": -1.0}, "q_margin"),
        ({"q_k": -1.0}, "q_k"),
        ({"residual": 0.0}, "residual"),
        ({"q_bc": -2.5}, "q_bc"),
        ({"q_calibrated": float("nan")}, "q_calibrated"),
        ({"q_floor": float("inf")}, "q_floor"),
        ({"warmup": "never"}, "warmup"),
        ({"q_bootstrap": "mean"}, "q_bootstrap"),
        ({"q_reduction": "max"}, "q_reduction"),
        ({"q_critic": "old"}, "q_critic"),
        ({"baseline": None}, "baseline"),
    ],
)
def test_bad_arguments(kwargs, field):
    args = {"baseline": go_to_goal, **kwargs}
    with pytest.raises(ValueError, match=field):
        ShadowDDPG("MlpPolicy", vec_env(), **args, **small())


def test_the_q_switch_has_no_switch_keyword():
    """The switch is the class (issue 41): a ``switch`` argument is SB3's unknown keyword, not a one-value option."""
    with pytest.raises(TypeError, match="switch"):
        ShadowDDPG("MlpPolicy", vec_env(), baseline=go_to_goal, switch="q", **small())


def test_agent_switch_with_plain_sb3_and_combined_policy():
    env = vec_env(switch="agent")
    model = DDPG("MlpPolicy", env, **sb3_small())
    model.learn(total_timesteps=60)
    pi_c = CombinedPolicy(model, baseline=go_to_goal, switch="agent", eta=0.5)
    d = pi_c.decision(np.full(9, 2.0, dtype=np.float32))
    assert d["agent_action"].shape == (2,) and 0 <= d["a_decision"] <= 1
    action, acted = pi_c.predict(np.full(9, 2.0, dtype=np.float32))
    np.testing.assert_allclose(action, d["agent_action"] if acted else d["baseline_action"])
    with pytest.raises(ValueError, match="switch='q'"):
        CombinedPolicy(model, baseline=go_to_goal, switch="q")


def test_store_prefix_puts_baseline_transitions_in_the_buffer():
    def run(store):
        env = DummyVecEnv([lambda: make_shadow_env(gym.make(shadowrl.ENV_ID), go_to_goal, "q", TTrain("uniform", 5, 5), record_prefix=store)])
        model = ShadowDDPG("MlpPolicy", env, baseline=go_to_goal, store_prefix=store, **small(learning_starts=500))
        model.learn(total_timesteps=300)
        return model

    plain, stored = run(False), run(True)
    assert plain.replay_buffer.size() == 300
    assert stored.replay_buffer.size() > 300  # every episode after the first adds up to 5 prefix steps
    # Every extra transition is a baseline step: its stored action is go_to_goal(obs).
    extra = stored.replay_buffer.size() - 300
    n = stored.replay_buffer.size()
    obs, actions = stored.replay_buffer.observations[:n, 0], stored.replay_buffer.actions[:n, 0]
    is_baseline = np.all(np.abs(actions - go_to_goal(obs)) < 1e-5, axis=1)
    assert is_baseline.sum() >= extra > 0


@pytest.mark.parametrize("algo", ["ppo", "td3", "sac"])
def test_agent_switch_wrapper_works_with_plain_sb3(algo):
    from stable_baselines3 import PPO, SAC, TD3

    env = vec_env(switch="agent", t_train=TTrain("uniform", 0, 3))
    if algo == "ppo":
        model = PPO("MlpPolicy", env, n_steps=64, batch_size=32, policy_kwargs={"net_arch": [16]}, seed=0, device="cpu")
    else:
        model = {"td3": TD3, "sac": SAC}[algo]("MlpPolicy", env, **sb3_small())
    model.learn(total_timesteps=128)
    action, acted = CombinedPolicy(model, baseline=go_to_goal, switch="agent").predict(np.full((3, 9), 4.0, dtype=np.float32))
    assert action.shape == (3, 2) and acted.shape == (3,)


def test_learn_with_progress_bar():
    model = ShadowDDPG("MlpPolicy", vec_env(), baseline=go_to_goal, **small())
    model.learn(total_timesteps=40, progress_bar=True)
    assert model.num_timesteps == 40


@pytest.mark.parametrize("cls", [ShadowDDPG, ShadowTD3, ShadowSAC])
def test_sb3_train_goes_through_the_combined_policy_target(cls, monkeypatch):
    """Every gradient step's TD target goes through combined_target_values, on the minibatch (the explicit train() of
    DDPG and TD3, and SAC's own train() through its stand-in for critic_target), and the real module is back afterwards.

    Without this, a change inside SB3 (another name for the target critic, a cached reference) would
    silently turn the default rule into the plain one.
    """
    model = cls("MlpPolicy", vec_env(), baseline=go_to_goal, q_bootstrap="switch", **small(policy_kwargs={"net_arch": [16, 16], "n_critics": 2}))
    real = model.critic_target
    calls = []
    original = q_switch.combined_target_values

    def counting(algo, critic_target, next_obs, next_actions):
        calls.append(next_obs.shape[0])
        return original(algo, critic_target, next_obs, next_actions)

    monkeypatch.setattr(q_switch, "combined_target_values", counting)
    model.learn(total_timesteps=60)
    assert calls and all(n == 16 for n in calls), calls  # one call per gradient step, on the minibatch
    assert model.critic_target is real and isinstance(model.critic_target, th.nn.Module)
    # the plain rule never goes through it
    calls.clear()
    plain = cls("MlpPolicy", vec_env(), baseline=go_to_goal, q_bootstrap="actor", **small())
    plain.learn(total_timesteps=60)
    assert calls == []


def test_target_branch_uses_the_twin_minimum_sb3_applies():
    """With twin critics that disagree, the branch follows min(Q1, Q2), whatever reduction the rollout decision uses."""

    class Twin(th.nn.Module):
        def forward(self, obs, actions):
            # critic 1 prefers the actor's action (+x), critic 2 strongly the baseline's
            q1 = actions[:, :1] * 1.0
            q2 = -actions[:, :1] * 3.0
            return q1, q2

    env = DummyVecEnv([lambda: gym.make(shadowrl.ENV_ID)])
    model = ShadowTD3("MlpPolicy", env, baseline=go_to_goal, q_bootstrap="switch", q_reduction="q1", **small())
    next_obs = th.tensor([[5, 5, 1, 5, 0, 0, 0, 0, 0]], dtype=th.float32)  # baseline goes (-1, 0)
    next_actions = th.tensor([[1.0, 0.0]])
    q1, q2 = combined_target_values(model, Twin(), next_obs, next_actions)
    # actor: (q1, q2) = (1, -3), min -3; baseline: (-1, 3), min -1 -> the baseline's branch, though Q1 prefers the actor
    assert (q1.item(), q2.item()) == (-1.0, 3.0)


class SplitTwin(th.nn.Module):
    """Twin critics that value an action by one coordinate each: Q1 = a_x, Q2 = a_y."""

    n_critics = 2

    def forward(self, obs, actions):
        return actions[:, :1] * 1.0, actions[:, 1:2] * 1.0


def test_agree_needs_both_critics_to_prefer_the_agent():
    env = DummyVecEnv([lambda: gym.make(shadowrl.ENV_ID)])
    obs = np.zeros((3, 9), dtype=np.float32)
    agent = np.array([[1.0, 0.2], [1.0, 0.2], [1.0, -0.2]])
    baseline = np.array([[0.0, 0.0], [0.5, 0.1], [0.0, 0.0]])
    # row 0: both critics prefer the agent; row 1: its lower value (0.2) beats the baseline's lower (0.1) but not
    # its higher (0.5); row 2: critic 2 prefers the baseline
    decisions = {}
    for reduction in ("min", "agree"):
        model = ShadowTD3("MlpPolicy", env, baseline=go_to_goal, q_reduction=reduction, **small())
        model.critic = SplitTwin()
        decisions[reduction] = model.decide(obs, agent, baseline)[0].tolist()
    assert decisions == {"min": [True, True, False], "agree": [True, False, False]}
    # the pair it decides on is the agent's lower value and the baseline's higher one
    q_agent, q_baseline = model.q_pair(obs, agent, baseline)
    np.testing.assert_allclose(q_agent, [0.2, 0.2, -0.2], atol=1e-6)
    np.testing.assert_allclose(q_baseline, [0.0, 0.5, 0.0], atol=1e-6)


def test_agree_target_values_the_policy_that_runs():
    """Under "agree" the TD target's branch follows the rollout rule, not SB3's min of both sides."""
    env = DummyVecEnv([lambda: gym.make(shadowrl.ENV_ID)])
    model = ShadowTD3("MlpPolicy", env, baseline=go_to_goal, q_bootstrap="switch", q_reduction="agree", **small())
    next_obs = th.tensor([[1, 1, 8, 1, 0, 0, 0, 0, 0]], dtype=th.float32)  # baseline goes (1, 0): (Q1, Q2) = (1, 0)
    q1, q2 = combined_target_values(model, SplitTwin(), next_obs, th.tensor([[0.9, 0.5]]))
    # actor (0.9, 0.5): its min 0.5 beats the baseline's min 0 (SB3's choice: the actor), not its max 1: the baseline runs
    assert (q1.item(), q2.item()) == (1.0, 0.0)
    q1, q2 = combined_target_values(model, SplitTwin(), next_obs, th.tensor([[1.0, 1.0]]))
    assert (q1.item(), q2.item()) == (1.0, 0.0)  # min 1 > max 1 fails too: a tie goes to the baseline
    q1, _ = combined_target_values(model, SplitTwin(), next_obs, th.tensor([[1.0, 1.0]]) * 1.5)
    assert q1.item() == 1.5


def test_agree_with_one_critic_is_an_error_that_names_the_field():
    with pytest.raises(ValueError, match="q_reduction='agree' needs two or more critics"):
        ShadowDDPG(
            "MlpPolicy",
            vec_env(),
            baseline=go_to_goal,
            q_reduction="agree",
            policy_kwargs={"net_arch": [16, 16], "n_critics": 1},
            learning_starts=20,
            batch_size=16,
            buffer_size=2000,
            seed=0,
            device="cpu",
        )


def test_shadow_sacs_update_is_sb3s_line_for_line_and_checks_its_calibration():
    """ShadowSAC writes SAC's update out, with :func:`q_switch.td_target` in view (no stand-in for the target critics):
    with SB3's actor target it must give SB3's SAC update to the bit, from the same model, buffer and random state. And
    like DDPG and TD3 it re-checks the critic's calibration after each update, which ``q_floor`` reads."""
    import copy

    from stable_baselines3 import SAC

    model = ShadowSAC("MlpPolicy", vec_env(), baseline=go_to_goal, q_bootstrap="actor", **small())
    model.learn(60)
    twin = copy.deepcopy(model)
    th.manual_seed(7), np.random.seed(7)  # the actor's samples, and the buffer's draws
    model.train(gradient_steps=5, batch_size=16)
    th.manual_seed(7), np.random.seed(7)
    SAC.train(twin, gradient_steps=5, batch_size=16)
    for mine, sb3 in zip(model.policy.parameters(), twin.policy.parameters()):
        assert th.equal(mine, sb3)
    assert th.equal(model.log_ent_coef, twin.log_ent_coef)

    floored = ShadowSAC("MlpPolicy", vec_env(), baseline=go_to_goal, q_floor=0.0, **small())
    floored.learn(400)  # episodes end within 400 steps of the reach-avoid task, so some have been checked
    assert floored.calibration is not None and np.isfinite(floored.calibration.value)
