"""The CSTR task (issue 49's process-control system): pc-gym's env, seeded starts, the time limit as a truncation, and
the SIMC-tuned PI holding the setpoint from the observation alone. Skipped without the extra ``shadowrl[cstr]``."""

import numpy as np
import pytest

from shadowrl import tasks


def test_the_task_is_registered_without_pcgym_and_names_bad_options():
    task = tasks.get("cstr")
    assert task.success is None and task.failure is None  # no goal, and no constraint the actuator could break
    with pytest.raises(ValueError, match="kc"):
        task.options({"kc": 3.0})  # the plant is reverse acting: a positive gain is wrong
    with pytest.raises(ValueError, match="tau_i"):
        task.options({"tau_i": 0})


def _episode(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    total, first = 0.0, obs.copy()
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs[None])[0])
        total += reward
        assert not terminated
        if truncated:
            return first, obs, total, info


def test_the_pi_tracks_both_setpoints_and_each_seed_replays_its_start():
    pytest.importorskip("pcgym")
    from shadowrl.tasks import cstr

    env, pi = cstr.TASK.env_factory({})(), cstr.TASK.baseline({})
    hold = lambda obs: np.full((len(obs), 1), cstr.tc_to_action(cstr.BIAS_TC))  # noqa: E731
    first, last, pi_return, info = _episode(env, pi, seed=3)
    assert abs(cstr._denormalise(last)[0] - cstr.SETPOINTS[1]) < 0.005  # the second setpoint, reached
    assert 290 < info["temperature"] < 335
    again, _, replay_return, _ = _episode(env, pi, seed=3)
    np.testing.assert_array_equal(first, again)
    assert replay_return == pi_return
    other, _, _, _ = _episode(env, pi, seed=4)
    assert not np.array_equal(first[:2], other[:2])  # seeds draw different starts
    assert pi_return > _episode(env, hold, seed=3)[2]  # the PI beats holding its own bias
    assert len(first) == 6  # [Ca, T, setpoint] and the PI's error, integral and previous error


def test_the_default_learner_trains_beside_the_pi_and_deploys_it_until_earned(tmp_path):
    """The library's default Q switch on the CSTR, tiny budget: it trains, saves and loads with the PI, and its π^c is
    the PI's (no unproven action flies), so evaluate_policy on the learner gives the PI's return."""
    pytest.importorskip("pcgym")
    from stable_baselines3.common.evaluation import evaluate_policy

    from shadowrl import ShadowDDPG, TTrain, make_shadow_env
    from shadowrl.tasks import cstr

    pi = cstr.TASK.baseline({})
    env = make_shadow_env(cstr.TASK.env_factory({})(), pi, switch="q", t_train=TTrain("none"))
    model = ShadowDDPG("MlpPolicy", env, baseline=pi, learning_starts=100, seed=0, policy_kwargs={"net_arch": [32, 32]}).learn(300)
    model.save(tmp_path / "m")
    ShadowDDPG.load(tmp_path / "m", env=env)

    class PIAlone:
        def predict(self, obs, state=None, episode_start=None, deterministic=True):
            return pi(obs), None

    def seeded():
        test_env = cstr.TASK.env_factory({})()
        test_env.reset(seed=7)  # the starts evaluate_policy's resets draw next, the same for both
        return test_env

    learner, _ = evaluate_policy(model, seeded(), n_eval_episodes=2)
    alone, _ = evaluate_policy(PIAlone(), seeded(), n_eval_episodes=2)
    assert learner == pytest.approx(alone, abs=1e-9)
