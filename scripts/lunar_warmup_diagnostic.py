"""What the lunar lander's shadow arms do during TD3's random warm-up (issue 27; a diagnosis on the choice seeds).

rl-baselines3-zoo's TD3 settings for the lander start with 10^4 uniformly random actions (``learning_starts``).
In shadow mode the untrained switch decides whether such an action reaches the system. This trains each arm
for exactly the warm-up (no gradient step is taken) and counts the training episodes that crashed, beside
π^b's crashes from the same reset seeds (``baseline_collisions`` in ``train.csv``).

    python scripts/lunar_warmup_diagnostic.py [--seeds 0 1 2] [--warmup switch|baseline] [--wind]
"""

from __future__ import annotations

import argparse
import tempfile

import pandas as pd
import torch

from shadowrl.experiments import registry
from shadowrl.experiments.train import train_run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--warmup", choices=("switch", "baseline"), default="switch")
    parser.add_argument("--wind", action="store_true", help="the wind arms instead of calm air")
    args = parser.parse_args()
    torch.set_num_threads(1)
    names = ("lunar_q_switch", "lunar_agent_decision") if args.wind else ("lunar_calm_q_switch", "lunar_calm_agent_decision")
    rows = []
    for seed in args.seeds:
        for name in names:
            config = registry.get(name)
            config = config.replace(
                total_steps=config.sb3.learning_starts,
                eval_every=config.sb3.learning_starts,
                test_episodes=5,
                seeds=(seed,),
                net_arch=(256, 256),
                save_model=False,
                warmup=args.warmup,
            )
            with tempfile.TemporaryDirectory() as out:
                train_run(config, seed, out)
                train = pd.read_csv(f"{out}/train.csv")
            rows.append(
                {
                    "experiment": name,
                    "seed": seed,
                    "warmup": args.warmup,
                    "episodes": len(train),
                    "crashed": int((train.collisions > 0).sum()),
                    "π^b crashed, same starts": int((train.baseline_collisions > 0).sum()),
                    "agent share": round(float(train.agent_share.mean()), 3),
                }
            )
            print(rows[-1], flush=True)
    print(pd.DataFrame(rows).to_markdown(index=False))


if __name__ == "__main__":
    main()
