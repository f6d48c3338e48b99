import hashlib
import json

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from shadowrl.experiments import cache
from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.train import build_model, training_env
from shadowrl.networks import BoxRescaleExtractor
from shadowrl.tasks.reach_avoid.baseline import go_to_goal


def test_extractor_maps_the_bounds_to_plus_minus_one():
    space = gym.spaces.Box(low=np.array([0.0, -2.0, 3.0], dtype=np.float32), high=np.array([10.0, 2.0, 3.0], dtype=np.float32))
    ext = BoxRescaleExtractor(space)
    obs = th.tensor([[0.0, -2.0, 3.0], [10.0, 2.0, 3.0], [5.0, 0.0, 3.0]])
    np.testing.assert_allclose(ext(obs).numpy(), [[-1, -1, 0], [1, 1, 0], [0, 0, 0]], atol=1e-6)
    assert ext.features_dim == 3


def test_extractor_refuses_unbounded_spaces():
    with pytest.raises(ValueError, match="finite observation_space bounds"):
        BoxRescaleExtractor(gym.spaces.Box(low=-np.inf, high=np.inf, shape=(2,)))


def test_default_is_left_out_of_the_hash():
    # Runs shipped before obs_rescale existed must stay valid: their hash is that of the dict without it.
    cfg = ExperimentConfig(name="x")
    d = cfg.to_dict()
    for key in ("seeds", "description", "preset", *cache.HASH_OMITTED_AT_DEFAULT):
        d.pop(key)
    # ... and a reach-avoid config hashes as before tasks existed: reward and epsilon as fields, no task
    options = d.pop("task_options")
    assert d.pop("task") == "reach_avoid"
    d.update(reward=options["reward"], epsilon=options["epsilon"], env_kwargs={})
    assert cache.config_hash(cfg) == hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]
    assert cache.config_hash(cfg.replace(obs_rescale=True)) != cache.config_hash(cfg)
    # every field added after the shipped runs changes the hash when it leaves its default
    for name, other in (
        ("decision_rule", "bernoulli"),
        ("decision_map", "clip"),
        ("decision_noise", 0.3),
        ("train_freq", 2),
        ("train_freq_unit", "episode"),
        ("gradient_steps", -1),
        ("test_seed_offset", 2_000_000),
        ("q_residual", 1.0),
        ("q_bc", 2.5),
        ("q_calibrated", 2.0),
    ):
        base = cfg.replace(switch="agent") if name.startswith("decision") else cfg
        assert cache.config_hash(base.replace(**{name: other})) != cache.config_hash(base), name


@pytest.mark.parametrize("switch", ["none", "agent", "q"])
def test_networks_see_rescaled_input_and_the_baseline_the_raw_one(switch):
    seen = []

    def recording_baseline(obs):
        seen.append(np.array(obs, copy=True))
        return go_to_goal(obs)

    cfg = ExperimentConfig.from_dict(
        dict(name="x", switch=switch, obs_rescale=True, total_steps=200, learning_starts=50, batch_size=32, net_arch=(16,))
    )
    env = training_env(cfg, recording_baseline)
    model = build_model(cfg, 0, env, baseline=recording_baseline)
    assert isinstance(model.actor.features_extractor, BoxRescaleExtractor)
    model.learn(200)
    obs = env.reset()
    features = model.actor.features_extractor(th.as_tensor(obs))
    assert float(features.abs().max()) <= 1.0 + 1e-6
    if switch != "none":
        raw = np.concatenate([np.atleast_2d(o) for o in seen])
        assert raw.max() > 1.5  # coordinates in [0, 10], not in [-1, 1]


def test_inverting_tanh_fades_gradients_at_the_bound_and_keeps_the_forward_pass():
    from shadowrl.networks import InvertingTanh

    x = th.tensor([[0.0, 3.0], [0.0, -3.0]], requires_grad=True)
    out = InvertingTanh((1,))(x)
    np.testing.assert_allclose(out.detach().numpy(), th.tanh(x).detach().numpy())
    p = out.detach()[:, 1]
    # loss -out pushes every output up: entry 1 is scaled by (1 - p) / 2, entry 0 untouched
    (-out).sum().backward()
    dtanh = 1 - th.tanh(x.detach()) ** 2
    np.testing.assert_allclose(x.grad[:, 0].numpy(), -dtanh[:, 0].numpy(), rtol=1e-6)
    np.testing.assert_allclose(x.grad[:, 1].numpy(), (-dtanh[:, 1] * (1 - p) / 2).numpy(), rtol=1e-5)
    # near the upper bound (p ~ 1) the upward push all but vanishes; near the lower bound it is nearly whole
    assert abs(x.grad[0, 1]) < abs(x.grad[1, 1]) * 0.01


def test_agent_decision_with_inverting_gradients_trains():
    from shadowrl.experiments import registry
    from shadowrl.experiments.train import build_model, training_env
    from shadowrl.networks import InvertingTanh

    config = registry.get("agent_decision_dense_eps02").replace(
        decision_gradient="inverting", total_steps=150, learning_starts=50, batch_size=16, net_arch=(16, 16)
    )
    model = build_model(config, 0, training_env(config))
    assert isinstance(model.actor.mu[-1], InvertingTanh) and model.actor.mu[-1].indices == (2,)
    model.learn(150)
    with pytest.raises(ValueError, match="decision_gradient"):
        config.replace(algo="sac")


def test_inverting_linear_bounds_the_decision_without_saturating():
    from shadowrl.networks import InvertingLinear

    x = th.tensor([[0.5, 3.0], [0.5, -0.5], [0.5, 0.2]], requires_grad=True)
    out = InvertingLinear((1,))(x)
    np.testing.assert_allclose(out.detach().numpy()[:, 0], th.tanh(x[:, 0]).detach().numpy(), rtol=1e-6)
    np.testing.assert_allclose(out.detach().numpy()[:, 1], [1.0, -0.5, 0.2])  # clamped, not squashed
    (-out).sum().backward()  # pushes every output up
    dtanh0 = 1 - th.tanh(x.detach()[:, 0]) ** 2
    np.testing.assert_allclose(x.grad[:, 0].numpy(), -dtanh0.numpy(), rtol=1e-6)
    # decision entry: -1 * (1 - x) / 2: inside the bounds a push up that fades towards +1 ...
    np.testing.assert_allclose(x.grad[1:, 1].numpy(), [-(1 + 0.5) / 2, -(1 - 0.2) / 2], rtol=1e-6)
    # ... and past the bound (x = 3) the step points back inside instead of vanishing as tanh's would
    assert x.grad[0, 1].item() == pytest.approx((3.0 - 1) / 2)


def test_agent_decision_with_the_papers_inverting_gradients_trains():
    from shadowrl.experiments import registry
    from shadowrl.experiments.train import build_model, training_env
    from shadowrl.networks import InvertingLinear

    config = registry.get("agent_decision_dense_eps02").replace(
        decision_gradient="inverting_linear", algo="td3", total_steps=150, learning_starts=50, batch_size=16, net_arch=(16, 16)
    )
    model = build_model(config, 0, training_env(config))
    assert isinstance(model.actor.mu[-1], InvertingLinear) and isinstance(model.actor_target.mu[-1], InvertingLinear)
    model.learn(150)
    action, _ = model.predict(np.zeros(9, dtype=np.float32) + 5, deterministic=True)
    assert np.all(np.abs(action[-1]) <= 1.0)


@pytest.mark.parametrize("algo, critics", [("td3", None), ("ddpg", 2)])
def test_the_learner_classes_train_exactly_as_the_shipped_runs_were_built(algo, critics):
    """Shipped agent-decision runs were built as plain SB3 models whose final tanh was then swapped for the bounded
    layer (``invert_decision_gradients``). The runner now builds AgentDecisionTD3/DDPG, which put the layer in at
    construction: after the same training, every parameter agrees, so a rerun of a shipped run gives its numbers."""
    import torch as th
    from stable_baselines3 import DDPG, TD3

    from shadowrl.experiments import registry
    from shadowrl.experiments.train import build_model, training_env
    from shadowrl.networks import invert_decision_gradients

    config = registry.get("agent_decision_dense_eps02").replace(
        decision_gradient="inverting_linear", algo=algo, n_critics=critics, total_steps=300, learning_starts=50, batch_size=16, net_arch=(16, 16)
    )
    new = build_model(config, 3, training_env(config)).learn(300)
    old_kwargs = {
        "seed": 3,
        "device": "cpu",
        "learning_rate": config.sb3.learning_rate,
        "gamma": config.sb3.gamma,
        "batch_size": 16,
        "buffer_size": 300,
        "learning_starts": 50,
        "tau": config.sb3.tau,
        "train_freq": (1, "step"),
        "gradient_steps": 1,
        "policy_kwargs": {"net_arch": [16, 16], **({"n_critics": critics} if critics else {})},
        "action_noise": new.action_noise.__class__(np.zeros(3), np.full(3, config.sb3.action_noise)),
    }
    old = {"td3": TD3, "ddpg": DDPG}[algo]("MlpPolicy", training_env(config), **old_kwargs)
    invert_decision_gradients(old, "inverting_linear")
    old.learn(300)
    new_state, old_state = new.policy.state_dict(), old.policy.state_dict()
    assert list(new_state) == list(old_state)
    for name in new_state:
        assert th.equal(new_state[name], old_state[name]), name


def test_a_decision_that_starts_on_the_baseline_hands_over_nothing_until_it_learns(tmp_path):
    """decision_init='baseline': the untrained decision says "the baseline acts" (raw -1) in every state, in the actor and its
    target, the agent's own action entries keep SB3's initialisation, and the decision row still learns."""
    from shadowrl import CombinedPolicy
    from shadowrl.experiments import registry
    from shadowrl.shadow.agent_decision import AgentDecisionTD3

    config = registry.get("agent_decision_dense_eps02").replace(
        decision_gradient="inverting_linear", algo="td3", total_steps=200, learning_starts=50, batch_size=16, net_arch=(16, 16)
    )
    random_start = build_model(config, 0, training_env(config))
    model = build_model(config.replace(decision_init="baseline"), 0, training_env(config))
    obs = np.random.default_rng(0).uniform(0, 10, (64, 9)).astype(np.float32)
    for actor in (model.actor, model.actor_target):
        with th.no_grad():
            raw = actor(th.as_tensor(obs)).numpy()
        np.testing.assert_array_equal(raw[:, -1], -1.0)
    with th.no_grad():
        np.testing.assert_array_equal(model.actor(th.as_tensor(obs))[:, :-1].numpy(), random_start.actor(th.as_tensor(obs))[:, :-1].numpy())
    assert not CombinedPolicy(model).predict(obs)[1].any() and CombinedPolicy(random_start).predict(obs)[1].any()
    last = [m for m in model.actor.mu.modules() if isinstance(m, th.nn.Linear)][-1]
    model.learn(200)
    assert th.count_nonzero(last.weight[-1]) > 0  # the decision row learns
    model.save(tmp_path / "m.zip")
    assert AgentDecisionTD3.load(tmp_path / "m.zip", device="cpu").decision_init == "baseline"


def test_a_decision_with_tanh_cannot_start_on_the_baseline():
    from shadowrl.shadow.agent_decision import AgentDecisionTD3
    from shadowrl.shadow.wrap import make_shadow_env

    env = make_shadow_env(gym.make("shadowrl/ReachAvoid-v0"), go_to_goal, "agent")
    with pytest.raises(ValueError, match="decision_init='baseline' needs the decision entry bounded"):
        AgentDecisionTD3("MlpPolicy", env, decision_gradient="plain", decision_init="baseline", policy_kwargs={"net_arch": [8]}, device="cpu")
    with pytest.raises(ValueError, match="decision_init"):
        AgentDecisionTD3("MlpPolicy", env, decision_init="zero", policy_kwargs={"net_arch": [8]}, device="cpu")
