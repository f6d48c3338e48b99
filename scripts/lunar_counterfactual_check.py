"""Does the lander's training counterfactual repeat π^b's own episode? (issue 27; docs/decisions.md, "Known defect").

For each start, π^b flies one episode four ways, with the wind profile's options and prefix distribution:
through ``BaselinePrefix`` as in training; from the same reset seed as the training logger's counterfactual did
before the mend (no prefix draw); from that seed with the prefix's ``t_train`` draw replayed on the env's
``np_random``; and as the logger does now (the reset seed, then the generator state the prefix recorded).
Where the first two differ and the first and third agree, the prefix draw is what moves the lander's noise; the
fourth must repeat the first.

    python scripts/lunar_counterfactual_check.py [--starts 5] [--first-seed 100]
"""

from __future__ import annotations

import argparse

import numpy as np
import pandas as pd

from shadowrl.evaluation import episode_outcome
from shadowrl.experiments import profiles
from shadowrl.shadow.combined import baseline_policy
from shadowrl.shadow.prefix import BaselinePrefix
from shadowrl.tasks import lunar_lander as task


def fly(env, obs, pilot) -> float:
    """π^b from ``obs`` to the end of the episode: the return."""
    total, done = 0.0, False
    while not done:
        obs, reward, terminated, truncated, _ = env.step(pilot(obs[None])[0].astype(np.float32))
        total += float(reward)
        done = terminated or truncated
    return total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--starts", type=int, default=5)
    parser.add_argument("--first-seed", type=int, default=100)
    args = parser.parse_args()
    config = profiles.load("lunar_lander").config("lunar_q_switch")
    pilot = task.HeuristicPilot()
    space = task.make_env(config.task_options).action_space
    low, high = space.low.astype(np.float64), space.high.astype(np.float64)
    rows = []
    for seed in range(args.first_seed, args.first_seed + args.starts):
        prefixed = BaselinePrefix(task.make_env(config.task_options), pilot, config.t_train_dist)
        obs, info = prefixed.reset(seed=seed)
        trained = info["prefix_return"] + fly(prefixed, obs, pilot)
        # the training logger's counterfactual before the mend and now: the same function, env and π^b it uses
        policy = baseline_policy(pilot, low, high)
        counterfactual = episode_outcome(task.make_env(config.task_options), policy, options=info["scenario"])["return"]
        logger_now = episode_outcome(task.make_env(config.task_options), policy, options=info["scenario"], rng_state=info["rng_state"])["return"]
        replayed_env = task.make_env(config.task_options)
        obs, _ = replayed_env.reset(options=info["scenario"])
        config.t_train_dist.sample(replayed_env.np_random)  # the draw BaselinePrefix makes after its reset
        replayed = fly(replayed_env, obs, pilot)  # the prefix's steps are π^b's too, so this flies them as well
        rows.append(
            {
                "reset seed": seed,
                "t_train": info["t_train"],
                "as in training": round(trained, 1),
                "counterfactual before the mend (no draw)": round(counterfactual, 1),
                "draw replayed": round(replayed, 1),
                "the logger now": round(logger_now, 1),
                # the same steps, summed in two parts in training: equal up to float addition
                "replayed repeats training": bool(np.isclose(replayed, trained, rtol=0, atol=1e-9)),
                "the logger now repeats training": bool(np.isclose(logger_now, trained, rtol=0, atol=1e-9)),
            }
        )
    print(pd.DataFrame(rows).to_markdown(index=False))


if __name__ == "__main__":
    main()
