"""How long the guide's episodes are, and which jump-start horizons the agent can matter at (issue 14).

Feeds decision 0015 (docs/decisions/0015-jump-start-rl.md) ("What H = 50 means on this task").

    python scripts/guide_horizon.py [--experiment peer_jsrl_curriculum_sparse_eps002] [--episodes 500]

Prints, for the experiment's env:
- the baseline's goal rate and its steps to the goal (median, 90th, 99th percentile, max) on the
  curriculum's own evaluation scenarios and on a larger set drawn the same way (seeds 3,000,000+);
- the jump-start return on the curriculum's scenarios at every curriculum horizon ``h``, with an agent
  that never moves: where it equals the guide's own return, the stage is decided before any training.

Reads no runs and trains nothing; the numbers are quoted in decision 0015 (docs/decisions/0015-jump-start-rl.md).
"""

from __future__ import annotations

import argparse

import numpy as np

from shadowrl.experiments import profiles
from shadowrl.experiments.train import (
    JSRL_EVAL_EPISODES,
    JSRL_EVAL_SEED_OFFSET,
    env_factory,
    make_test_set,
)
from shadowrl.peers.jump_start import horizons, jump_start_return
from shadowrl.tasks.reach_avoid.baseline import go_to_goal


class StandStill:
    """An agent whose every action is zero: after the guide's ``h`` steps nothing moves."""

    def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
        return np.zeros((len(obs), 2)), None


def steps_to_goal(make_env, scenarios) -> list[int | None]:
    """The baseline's steps to the goal per scenario (None: not reached within the time limit)."""
    env, out = make_env(), []
    for scenario in scenarios:
        obs, _ = env.reset(options=scenario)
        t, info, done = 0, {}, False
        while not done:
            obs, _, terminated, truncated, info = env.step(go_to_goal(obs[None])[0].astype(np.float32))
            t, done = t + 1, terminated or truncated
        out.append(t if info["is_goal_reached"] else None)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="peer_jsrl_curriculum_sparse_eps002")
    parser.add_argument("--profile", default="peers")
    parser.add_argument("--episodes", type=int, default=500, help="size of the larger scenario set (default: %(default)s)")
    args = parser.parse_args()
    config = profiles.load(args.profile).config(args.experiment)
    make_env = env_factory(config)
    curriculum_set = make_test_set(make_env, JSRL_EVAL_EPISODES, seed_offset=JSRL_EVAL_SEED_OFFSET)
    for name, scenarios in (
        ("curriculum scenarios", curriculum_set),
        (f"{args.episodes} scenarios", make_test_set(make_env, args.episodes, seed_offset=JSRL_EVAL_SEED_OFFSET)),
    ):
        steps = steps_to_goal(make_env, scenarios)
        reached = [s for s in steps if s is not None]
        q = np.percentile(reached, [50, 90, 99, 100])
        print(
            f"{name}: baseline goal rate {len(reached) / len(steps):.2f}; steps to the goal: median {q[0]:.0f}, "
            f"90th {q[1]:.0f}, 99th {q[2]:.0f}, max {q[3]:.0f}"
        )
    guide_alone = jump_start_return(StandStill(), go_to_goal, make_env, curriculum_set, 10**6)
    print(f"jump-start return on the curriculum scenarios, guide alone: {guide_alone:.2f}")
    for h in horizons(config.peer.jsrl_max_horizon, config.peer.jsrl_stages):
        ret = jump_start_return(StandStill(), go_to_goal, make_env, curriculum_set, h)
        print(f"  h = {h:3d}, then an agent that stands still: {ret:8.2f}" + ("  (= the guide alone)" if ret == guide_alone else ""))


if __name__ == "__main__":
    main()
