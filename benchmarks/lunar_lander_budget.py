"""What one learner step of each lunar-lander arm costs, to choose the study's budget (issue 27).

Each wind arm of ``shadowrl.experiments.registry.LUNAR_LANDER_EXPERIMENTS`` trains ``--steps`` learner steps
(5,000 by default) in its own one-thread process, with learning from step 1,000 (the study's own warm-up is
10,000 steps, all random actions: timing those would say nothing of the gradient steps). The networks are
timed at rl-baselines3-zoo's [400, 300] and at the package's [256, 256]. One evaluation (π^c, π^a and π^b on
the test set) is timed separately. CPU seconds are what the budget is made of; wall seconds are recorded
beside them, with the load the machine had (a sweep beside it stretches wall time, not CPU time).

    python benchmarks/lunar_lander_budget.py [--steps 5000] [--test-episodes 50] [--out benchmarks/results/lunar_lander_budget.csv]

The study's budget follows from the CSV: ``python benchmarks/lunar_lander_budget.py --plan`` prints the core-hours
of the whole study at a few budgets (decision 0021 (docs/decisions/0021-lunar-lander.md)).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time

import pandas as pd

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_OUT = os.path.join(ROOT, "benchmarks", "results", "lunar_lander_budget.csv")
WIND_ARMS = ("lunar_agent_only", "lunar_q_switch", "lunar_agent_decision", "lunar_residual", "lunar_jsrl_curriculum")
CALM_ARMS = ("lunar_calm_agent_only", "lunar_calm_q_switch", "lunar_calm_agent_decision")
NETS = ((400, 300), (256, 256))

_CHILD = r"""
import json, os, sys, time, resource
import torch
torch.set_num_threads(1)
from shadowrl.experiments import registry
from shadowrl.experiments.train import train_run
name, net, steps, episodes, out = sys.argv[1], tuple(json.loads(sys.argv[2])), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
config = registry.get(name).replace(total_steps=steps, eval_every=steps, learning_starts=1000, test_episodes=episodes,
                                    seeds=(0,), net_arch=net, save_model=False)
cpu, wall = time.process_time(), time.perf_counter()
train_run(config, 0, out)
print(json.dumps({"cpu_s": time.process_time() - cpu, "wall_s": time.perf_counter() - wall}))
"""

_EVAL_CHILD = r"""
import json, sys, time
import torch
torch.set_num_threads(1)
from shadowrl.experiments import registry
from shadowrl.experiments.train import build_model, training_env
from shadowrl.experiments.runfiles import env_factory, task_baseline
from shadowrl.callbacks import policies_for
from shadowrl.evaluation import ScenarioEvaluator, make_test_set
name, net, episodes = sys.argv[1], tuple(json.loads(sys.argv[2])), int(sys.argv[3])
config = registry.get(name).replace(test_episodes=episodes, seeds=(0,), net_arch=net)
make_env = env_factory(config)
model = build_model(config, 0, training_env(config))
evaluator = ScenarioEvaluator(make_env, make_test_set(make_env, episodes, seed_offset=config.test_seed_offset), config.task_spec.outcomes)
cpu, wall = time.process_time(), time.perf_counter()
for label, policy in policies_for(model, config.switch, task_baseline(config), **config.decision_options()).items():
    evaluator.run(policy)
print(json.dumps({"cpu_s": time.process_time() - cpu, "wall_s": time.perf_counter() - wall}))
"""


def _run(code: str, *args: str) -> dict:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=env, cwd=ROOT)
    if done.returncode:
        raise RuntimeError(f"{args[0]} failed:\n{done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def measure(steps: int, episodes: int, out: str) -> pd.DataFrame:
    rows = []
    for net in NETS:
        for name in WIND_ARMS if net == NETS[0] else ("lunar_q_switch",):
            with tempfile.TemporaryDirectory() as tmp:
                load = os.getloadavg()[0]
                r = _run(_CHILD, name, json.dumps(list(net)), str(steps), str(episodes), tmp)
            rows.append(
                {
                    "what": "train",
                    "experiment": name,
                    "net_arch": "x".join(map(str, net)),
                    "steps": steps,
                    **r,
                    "cpu_steps_per_s": steps / r["cpu_s"],
                    "load_before": load,
                }
            )
            print(rows[-1], flush=True)
        load = os.getloadavg()[0]
        r = _run(_EVAL_CHILD, "lunar_q_switch", json.dumps(list(net)), str(episodes))
        rows.append(
            {
                "what": "one evaluation",
                "experiment": "lunar_q_switch",
                "net_arch": "x".join(map(str, net)),
                "steps": 0,
                **r,
                "cpu_steps_per_s": float("nan"),
                "load_before": load,
            }
        )
        print(rows[-1], flush=True)
    table = pd.DataFrame(rows)
    table["test_episodes"] = episodes
    table["machine"] = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores"
    table["date"] = time.strftime("%Y-%m-%d")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    table.to_csv(out, index=False)
    return table


def plan(table: pd.DataFrame, budgets=(100_000, 150_000, 200_000), eval_every: int = 10_000, choice_runs: int = 6) -> pd.DataFrame:
    """Core-hours of the whole study at each budget: the choice runs, wind (5 arms x 5 seeds), calm (3 x 5).

    A timed run holds 1,000 warm-up steps, ``steps - 1000`` learning steps and two evaluations (at 0 and at the
    end). Its CPU seconds less the two evaluations, over its learning steps, is the cost of one learner step; every
    step of the study is charged that (its 10^4 warm-up steps too: an upper bound), plus ``budget / eval_every + 1``
    evaluations per run. The calm arms cost as their wind twins; an arm not timed costs the mean of those timed."""
    rows = []
    for net, t in table.groupby("net_arch"):
        train = t[t.what == "train"].set_index("experiment")
        one_eval = float(t[t.what == "one evaluation"].cpu_s.iloc[0])
        per_step = (train.cpu_s - 2 * one_eval) / (train.steps - 1000)
        mean_step = float(per_step.mean())
        for budget in budgets:
            evals = (budget // eval_every + 1) * one_eval
            per_arm = {e: budget * float(per_step.get(e, mean_step)) + evals for e in WIND_ARMS}
            wind = 5 * sum(per_arm.values())
            calm = 5 * sum(per_arm[e.replace("calm_", "")] for e in CALM_ARMS)
            choice = choice_runs * sum(per_arm.values()) / len(per_arm)
            rows.append(
                {
                    "net_arch": net,
                    "budget": budget,
                    "core_hours_wind": wind / 3600,
                    "core_hours_calm": calm / 3600,
                    "core_hours_choice": choice / 3600,
                    "core_hours_total": (wind + calm + choice) / 3600,
                    "hours_on_2_cores": (wind + calm + choice) / 3600 / 2,
                }
            )
    return pd.DataFrame(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--test-episodes", type=int, default=50)
    parser.add_argument("--out", default=DEFAULT_OUT)
    parser.add_argument("--plan", action="store_true", help="only print the study's core-hours from an existing --out")
    args = parser.parse_args()
    table = pd.read_csv(args.out) if args.plan else measure(args.steps, args.test_episodes, args.out)
    print(table.to_string(index=False))
    print(plan(table).round(2).to_string(index=False))


if __name__ == "__main__":
    main()
