import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import shadowrl
from shadowrl.callbacks import ShadowEvalCallback
from shadowrl.columns import EVAL_COLUMNS, TRAIN_COLUMNS
from shadowrl.evaluation import ScenarioEvaluator, make_test_set
from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.train import train_run
from shadowrl.shadow.combined import baseline_policy

ROOT = Path(__file__).resolve().parents[1]


def env_fn():
    return gym.make(shadowrl.ENV_ID, epsilon=0.02)


def tiny(switch, **kw):
    return ExperimentConfig.from_dict(
        dict(
            name=f"t_{switch}",
            switch=switch,
            total_steps=400,
            eval_every=200,
            test_episodes=6,
            learning_starts=50,
            batch_size=16,
            net_arch=(16, 16),
            **kw,
        )
    )


def test_test_set_is_fixed_and_disjoint_from_training_seeds():
    a, b = make_test_set(env_fn, 10), make_test_set(env_fn, 10)
    assert a == b
    train = gym.make(shadowrl.ENV_ID)
    train.reset(seed=0)
    assert train.unwrapped.get_scenario() not in a


def test_evaluator_matches_single_rollouts():
    scenarios = make_test_set(env_fn, 20)
    res = ScenarioEvaluator(env_fn, scenarios).run(baseline_policy(shadowrl.go_to_goal, -np.ones(2), np.ones(2)))
    assert res.returns.shape == (20,) and res.summary()["agent_share"] == 0.0
    # Rerun scenario 3 by hand.
    env = env_fn()
    obs, _ = env.reset(options=scenarios[3])
    total, done = 0.0, False
    while not done:
        obs, r, term, trunc, _ = env.step(np.clip(obs[2:4] - obs[0:2], -1, 1))
        total += r
        done = term or trunc
    assert res.returns[3] == total


@pytest.mark.parametrize("switch, extra", [("none", {}), ("agent", {"lam": 1.0}), ("q", {"q_bootstrap": "switch", "q_margin": 5.0})])
def test_train_run_writes_documented_columns(tmp_path, switch, extra):
    meta = train_run(tiny(switch, **extra), seed=0, out_dir=str(tmp_path))
    assert meta["steps"] == 400
    ev = pd.read_csv(tmp_path / "eval.csv")
    tr = pd.read_csv(tmp_path / "train.csv")
    assert list(ev.columns) == list(EVAL_COLUMNS) and list(tr.columns) == list(TRAIN_COLUMNS)
    policies = {"none": {"agent", "baseline"}}.get(switch, {"agent", "baseline", "combined"})
    assert set(ev.policy) == policies
    assert sorted(ev.timesteps.unique()) == [0, 200, 400]
    assert (ev[ev.policy == "baseline"].agent_share == 0).all() and (ev[ev.policy == "agent"].agent_share == 1).all()
    # Regret bookkeeping is consistent row by row.
    np.testing.assert_allclose(tr.regret, tr.baseline_return - tr["return"])
    np.testing.assert_allclose(tr.cumulative_regret, np.cumsum(tr.regret))
    assert (tr.agent_share <= 1).all() and (tr.length <= 100).all()
    assert (tr.prefix_length <= tr.t_train).all()


def test_regret_is_zero_when_the_baseline_always_acts(tmp_path):
    # A huge margin means the Q switch never hands over: every episode is the baseline's own.
    train_run(tiny("q", q_margin=1e9), seed=1, out_dir=str(tmp_path))
    tr = pd.read_csv(tmp_path / "train.csv")
    assert len(tr) > 3
    assert (tr.agent_steps == 0).all()
    np.testing.assert_array_equal(tr.regret, 0.0)


def test_lambda_penalty_is_not_counted_as_regret(tmp_path):
    # eta = 1 means a_decision > 1 never holds: the baseline always acts, but lambda still penalises.
    train_run(tiny("agent", lam=4.0, eta=1.0), seed=0, out_dir=str(tmp_path))
    tr = pd.read_csv(tmp_path / "train.csv")
    assert (tr.agent_steps == 0).all()
    np.testing.assert_array_equal(tr.regret, 0.0)


def test_same_seed_same_numbers(tmp_path):
    cfg = tiny("q", q_bootstrap="switch")
    for name in ("a", "b"):
        train_run(cfg, seed=3, out_dir=str(tmp_path / name))
    for f in ("eval.csv", "train.csv"):
        pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "a" / f), pd.read_csv(tmp_path / "b" / f))
    train_run(cfg, seed=4, out_dir=str(tmp_path / "c"))
    assert not pd.read_csv(tmp_path / "a" / "train.csv").equals(pd.read_csv(tmp_path / "c" / "train.csv"))


def test_same_seed_gives_byte_identical_files_across_processes(tmp_path):
    # Separate processes with different string hashing: nothing (numbers, column order) may depend on it.
    code = (
        "import sys; sys.path.insert(0, 'tests'); from test_training_logs import tiny; "
        "from shadowrl.experiments.train import train_run; train_run(tiny('agent', lam=1.0), seed=2, out_dir=sys.argv[1])"
    )
    for name, hash_seed in (("a", "1"), ("b", "2")):
        env = {**os.environ, "PYTHONHASHSEED": hash_seed, "OMP_NUM_THREADS": "1"}
        subprocess.run([sys.executable, "-c", code, str(tmp_path / name)], cwd=ROOT, env=env, check=True)
    for f in ("eval.csv", "train.csv"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes(), f


def test_eval_every_must_be_positive():
    with pytest.raises(ValueError, match="eval_every"):
        ShadowEvalCallback(env_fn, make_test_set(env_fn, 2), shadowrl.go_to_goal, "q", 0, "x.csv")


class _NoisyWalk(gym.Env):
    """A 1-D walk whose every step draws noise from ``self.np_random``, as Gymnasium's lander draws its engines'."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (1,), np.float64)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x, self.t = float(self.np_random.uniform(-1, 1)), 0
        return np.array([self.x]), {}

    def step(self, action):
        self.x += float(np.float32(action[0])) + float(self.np_random.normal(0, 0.3))  # the action as its space holds it
        self.t += 1
        return np.array([self.x]), -abs(self.x), False, self.t >= 30, {}


def test_counterfactual_flies_in_the_training_episodes_noise():
    """π^b through the prefix and π^b's counterfactual from the recorded start and generator state are one episode;
    without the state (the defect of 2026-12-18) the counterfactual flies in other noise."""
    from shadowrl.evaluation import episode_outcome
    from shadowrl.scenarios import SeededReset
    from shadowrl.shadow.prefix import BaselinePrefix, TTrain

    def pilot(obs):
        return np.clip(-np.asarray(obs), -1, 1)

    policy = baseline_policy(pilot, -np.ones(1), np.ones(1))
    env = BaselinePrefix(SeededReset(_NoisyWalk()), pilot, TTrain("uniform", 0, 10))
    obs, info = env.reset(seed=7)
    trained, done = info["prefix_return"], False
    while not done:
        obs, r, terminated, truncated, step_info = env.step(pilot(obs[None])[0].astype(np.float32))
        trained, done = trained + r, terminated or truncated
    episode = step_info["shadow_episode"]
    replay = episode_outcome(SeededReset(_NoisyWalk()), policy, options=episode["scenario"], rng_state=episode["rng_state"])
    np.testing.assert_allclose(replay["return"], trained, rtol=0, atol=1e-9)
    without_state = episode_outcome(SeededReset(_NoisyWalk()), policy, options=episode["scenario"])
    assert abs(without_state["return"] - trained) > 1e-3


def test_the_evaluation_counts_the_outcomes_the_task_names():
    """The method knows no task: which ``info`` keys mark a success and a failure comes from the task (the lander's
    crashes are ``crashed``, not reach-avoid's ``collision``), and the columns keep their generic names."""
    from shadowrl.evaluation import Outcomes
    from shadowrl.scenarios import SeededReset
    from shadowrl.tasks import lunar_lander

    class FallsOver(gym.Env):
        observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
        action_space = gym.spaces.Box(-1.0, 1.0, (1,))

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            self.t = 0
            return np.zeros(1, dtype=np.float32), {}

        def step(self, action):
            self.t += 1
            done = self.t == 3
            return np.zeros(1, dtype=np.float32), 1.0, done, False, {"fell": done, "stood": False, "collision": True}

    env_fn = lambda: SeededReset(FallsOver())  # noqa: E731
    pi = lambda obs: (np.zeros((len(obs), 1)), np.zeros(len(obs), dtype=bool))  # noqa: E731
    named = ScenarioEvaluator(env_fn, make_test_set(env_fn, 2), Outcomes(success="stood", failure="fell")).run(pi)
    assert named.summary()["collision_rate"] == 1.0 and named.collisions.tolist() == [1, 1] and named.summary()["goal_rate"] == 0.0
    default = ScenarioEvaluator(env_fn, make_test_set(env_fn, 2)).run(pi)  # reads "collision": 3 failed steps each
    assert default.collisions.tolist() == [3, 3]
    assert lunar_lander.TASK.outcomes == Outcomes(success="is_success", failure="crashed")
