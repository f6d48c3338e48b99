import numpy as np
import pytest

from shadowrl.controllers import act
from shadowrl.tasks.reach_avoid.baseline import GoToGoal, go_to_goal
from shadowrl.tasks.reach_avoid.env import ReachAvoidEnv


def test_go_to_goal_batched_and_clipped():
    obs = np.array([[1, 1, 8, 1.5, 0, 0, 0, 0, 0], [5, 5, 5.3, 4.6, 0, 0, 0, 0, 0]], dtype=np.float32)
    np.testing.assert_allclose(go_to_goal(obs), [[1.0, 0.5], [0.3, -0.4]], atol=1e-6)
    np.testing.assert_allclose(act(go_to_goal, obs[0]), [1.0, 0.5])


def test_baseline_reaches_open_goal_and_sticks_behind_wall(open_scenario, blocked_scenario):
    env = ReachAvoidEnv(epsilon=0.02)
    obs, _ = env.reset(options=open_scenario)
    for steps in range(1, 100):
        obs, r, terminated, _, _ = env.step(act(go_to_goal, obs))
        if terminated:
            break
    assert terminated and r == 500 and steps == 7  # max(|dx|, |dy|) = 7 steps
    obs, _ = env.reset(options=blocked_scenario)
    positions = []
    for _ in range(10):
        obs, _, terminated, _, info = env.step(act(go_to_goal, obs))
        positions.append(obs[:2].copy())
    assert not terminated and info["collision"]
    np.testing.assert_allclose(positions[-1], positions[-2])  # stuck: stays behind the wall


def test_act_rejects_bad_controllers():
    with pytest.raises(ValueError, match="non-finite"):
        act(lambda o: np.full((len(o), 2), np.nan), np.zeros(9))
    with pytest.raises(ValueError, match="batch"):
        act(lambda o: np.zeros(2), np.zeros(9))
    with pytest.raises(ValueError, match="max_step"):
        GoToGoal(max_step=0)
