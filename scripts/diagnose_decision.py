"""Why does the agent-decision entry freeze? Train runs with a DecisionProbe attached (issue 12).

Feeds decision 0011 (docs/decisions/0011-why-the-decision-freezes.md) and notebook 09's probe table (data/diagnostics/).

    python scripts/diagnose_decision.py --profile reduced --experiments agent_decision_dense_eps02 \
        --seeds 0 1 --steps 10000
    python scripts/diagnose_decision.py --profile ad_screen --experiments agent_decision_dense_eps02-twin_min --seeds 0 1 --steps 10000

Each run is the profile's run with the same seed, cut at ``--steps`` (the probe only reads, so the
run is the same run: this script checks that its eval.csv equals the cached run's rows up to that
step, and says so). Writes data/diagnostics/decision_probe/PROFILE/NAME/seed_N/{probe,eval,train}.csv
and meta.json; notebook 09 draws them. Trains; never run by `make figures`.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time

import numpy as np
import pandas as pd
import torch as th

from shadowrl.experiments import cache, profiles
from shadowrl.experiments.cache import RunKey
from shadowrl.experiments.train import EVAL_CSV, env_factory, train_run
from shadowrl.probes import DecisionProbe
from shadowrl.tasks.reach_avoid.baseline import go_to_goal

OUT = os.path.join("data", "diagnostics", "decision_probe")
PROBE_SEED_OFFSET, PROBE_SCENARIOS, PROBE_STATES = 4_000_000, 50, 512
"""The probe's states: the baseline's own trajectories on 50 scenarios of their own seeds (not the test set)."""


def probe_states(config) -> np.ndarray:
    """States the system visits under the baseline, subsampled evenly to PROBE_STATES."""
    env = env_factory(config)()
    states = []
    for i in range(PROBE_SCENARIOS):
        obs, _ = env.reset(seed=PROBE_SEED_OFFSET + i)
        for _ in range(100):
            states.append(obs)
            obs, _, terminated, truncated, _ = env.step(go_to_goal(obs[None])[0].astype(np.float32))
            if terminated or truncated:
                break
    env.close()
    states = np.asarray(states, dtype=np.float32)
    return states[np.linspace(0, len(states) - 1, PROBE_STATES).astype(int)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", required=True)
    parser.add_argument("--experiments", nargs="+", required=True)
    parser.add_argument("--seeds", nargs="+", type=int, required=True)
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--every", type=int, default=250)
    parser.add_argument("--data-dir", default="data")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.every < 1:
        parser.error("--steps and --every must be >= 1")
    th.set_num_threads(1)
    prof = profiles.load(args.profile)
    for name in args.experiments:
        config = prof.config(name)
        if config.switch != "agent":
            parser.error(f"--experiments: {name} is not an agent-decision experiment")
        short = config.replace(total_steps=args.steps)
        states = probe_states(config)  # the same states for every seed of this experiment
        for seed in args.seeds:
            final = os.path.join(OUT, prof.name, name, f"seed_{seed}")
            out = final + ".tmp"  # moved into place when complete: an interrupted probe leaves no half run
            shutil.rmtree(out, ignore_errors=True)
            start = time.time()
            facts = train_run(
                short,
                seed,
                out,
                callback=DecisionProbe(states, os.path.join(out, "probe.csv"), every=args.every, **config.decision_options()),
            )
            same = None
            key = RunKey(prof.name, name, seed)
            if cache.status(args.data_dir, key, config) == "done":
                mine = pd.read_csv(os.path.join(out, EVAL_CSV))
                cached = pd.read_csv(os.path.join(cache.run_dir(args.data_dir, key), EVAL_CSV))
                # every evaluation before the last one (the last is written at the final step of either run)
                steps = sorted(set(mine.timesteps))[:-1]
                a = mine[mine.timesteps.isin(steps)].reset_index(drop=True)
                b = cached[cached.timesteps.isin(steps)].reset_index(drop=True)[list(a.columns)]  # older runs order columns differently
                same = bool(
                    a.shape == b.shape
                    and (a.policy == b.policy).all()
                    and np.allclose(a.select_dtypes("number"), b.select_dtypes("number"), rtol=0, atol=1e-12)
                )
            meta = {
                "profile": prof.name,
                "experiment": name,
                "seed": seed,
                "steps": args.steps,
                "every": args.every,
                "config_hash": cache.config_hash(config),
                "same_as_cached_run": same,
                "wall_time_s": time.time() - start,
                **facts,
            }
            with open(os.path.join(out, "meta.json"), "w") as f:
                json.dump(meta, f, indent=1)
            shutil.rmtree(final, ignore_errors=True)
            os.replace(out, final)
            print(f"{prof.name}/{name}/seed_{seed}: {time.time() - start:.0f} s; evaluations equal to the cached run's: {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
