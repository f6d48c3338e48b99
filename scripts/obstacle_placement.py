"""How often the go-to-goal baseline reaches the goal under different obstacle placements.

Feeds decision 0001 (docs/decisions/0001-obstacle-placement.md).

    python scripts/obstacle_placement.py [--scenarios 300]

Used to choose ReachAvoidEnv's default placement (docs/decisions.md): the obstacle should block
the baseline in a good share of scenarios, not in nearly all of them.
"""

import argparse
import itertools

import gymnasium as gym
import numpy as np

import shadowrl
from shadowrl.evaluation import ScenarioEvaluator, make_test_set
from shadowrl.shadow.combined import baseline_policy


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenarios", type=int, default=300)
    a = p.parse_args()
    policy = baseline_policy(shadowrl.go_to_goal, -np.ones(2), np.ones(2))
    print("obstacle_length  obstacle_shift  baseline goal rate")
    for length, shift in itertools.product([(1.0, 3.0), (1.5, 3.5), (2.0, 4.0), (2.0, 5.0)], [0.5, 1.0, 1.5]):

        def env_fn(length=length, shift=shift):
            return gym.make(shadowrl.ENV_ID, epsilon=0.02, obstacle_length=length, obstacle_shift=shift)

        rate = ScenarioEvaluator(env_fn, make_test_set(env_fn, a.scenarios)).run(policy).summary()["goal_rate"]
        print(f"{str(length):16s} {shift:<15g} {rate:.3f}")


if __name__ == "__main__":
    main()
