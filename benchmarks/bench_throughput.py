"""Throughput benchmark, measured side by side in one run (not a timed test: machines are noisy).

1. Shadow-mode overhead: learner steps per CPU second of each switch ÷ plain SB3 DDPG's on the same config
   (network, batch), all with one torch thread, each variant timed against plain DDPG in the order plain, variant,
   variant, plain within each repeat: each ratio is a median over repeats, with its quartiles. Target for the plain
   rule >= 0.97. Then the switch's own per-step work (π^b's action and one critic call) against a whole DDPG step,
   measured back to back: the ratio it implies.
2. Sweep scaling: aggregate steps/s of a 2-worker local sweep ÷ (2 × a 1-worker sweep). Target >= 0.9.

    python benchmarks/bench_throughput.py [--steps 200] [--repeats 20] [--net 256 256] [--out benchmarks/results/throughput.csv]

With ``--out``, each measurement is appended with its machine, commit (``+dirty`` where the tracked tree had
changes) and date: the ratios to that CSV, the switch's own work to ``switch_work.csv`` and the sweep scaling to
``sweep_scaling.csv`` in its folder."""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import tempfile
import time
from typing import Any, Callable

import gymnasium as gym
import numpy as np
import torch
import yaml
from stable_baselines3 import DDPG
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.vec_env import DummyVecEnv

import shadowrl
from shadowrl import ShadowDDPG, TTrain, go_to_goal, make_shadow_env


def _kwargs(net: list[int], n_actions: int) -> dict:
    return {
        "policy_kwargs": {"net_arch": net},
        "learning_starts": 500,
        "batch_size": 256,
        "seed": 0,
        "device": "cpu",
        "action_noise": NormalActionNoise(np.zeros(n_actions), 0.1 * np.ones(n_actions)),
    }


def _silent(model: Any) -> Any:
    """No SB3 log folder: SB3's default logger makes an empty ``SB3-<date>`` folder in the temp dir per learner."""
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


def _steps_per_cpu_s(model: Any, steps: int) -> float:
    """Learner steps per second of this process's CPU time: another process's load, or the VM's, does not count."""
    start = time.process_time()
    model.learn(total_timesteps=steps, reset_num_timesteps=False)
    return steps / (time.process_time() - start)


def _shadow_env(switch: str) -> DummyVecEnv:
    return DummyVecEnv([lambda: make_shadow_env(gym.make(shadowrl.ENV_ID, epsilon=0.02), go_to_goal, switch, TTrain("none"))])


def variants(net: list[int]) -> dict[str, Callable[[], Any]]:
    """The learners compared, each built as its name says. The Q switch's preset is named in every row: the classes
    default to ``preset="default"`` (two critics, the switch target), so a row that left it out would not be the plain
    rule (until 2026-12-22 the "plain rule" row measured the default rule's cost, 0.57-0.89 of plain DDPG)."""
    return {
        "plain DDPG": lambda: DDPG("MlpPolicy", DummyVecEnv([lambda: gym.make(shadowrl.ENV_ID, epsilon=0.02)]), **_kwargs(net, 2)),
        "agent switch (wrapper + DDPG)": lambda: DDPG("MlpPolicy", _shadow_env("agent"), **_kwargs(net, 3)),
        # The same networks and updates as plain DDPG: its extra cost is the switch's own per-step work.
        "Q switch, plain rule": lambda: ShadowDDPG("MlpPolicy", _shadow_env("q"), baseline=go_to_goal, preset="paper", **_kwargs(net, 2)),
        "Q switch, switch target + margin": lambda: ShadowDDPG(
            "MlpPolicy", _shadow_env("q"), baseline=go_to_goal, preset="paper", q_bootstrap="switch", q_margin=10.0, **_kwargs(net, 2)
        ),
        # The default rule: one more critic, so not the same config as plain DDPG (reported for its cost).
        "Q switch, default (twin min, 2 critics)": lambda: ShadowDDPG("MlpPolicy", _shadow_env("q"), baseline=go_to_goal, **_kwargs(net, 2)),
    }


def overhead(steps: int, repeats: int, net: list[int]) -> tuple[dict[str, list[float]], dict[str, list[float]]]:
    """Per variant and repeat, its learner steps per CPU second and its ratio to plain DDPG's. Every learner is built
    and warmed up once (SB3's random warm-up, no gradient step, is not timed). A repeat then times each variant against
    plain DDPG in the order plain, variant, variant, plain (``steps // 2`` steps each): a drift of the machine's speed
    that is linear over those seconds cancels in the ratio, which a variant timed once beside one plain run keeps."""
    models = {name: _silent(make()) for name, make in variants(net).items()}
    for model in models.values():
        model.learn(total_timesteps=500)
    plain, half = models["plain DDPG"], max(1, steps // 2)
    rates: dict[str, list[float]] = {k: [] for k in models}
    ratios: dict[str, list[float]] = {k: [] for k in models}
    for _ in range(repeats):
        for name, model in models.items():
            if model is plain:
                continue
            seconds = {"plain": 0.0, "variant": 0.0}
            for who, m in (("plain", plain), ("variant", model), ("variant", model), ("plain", plain)):
                seconds[who] += half / _steps_per_cpu_s(m, half)
            rates[name].append(2 * half / seconds["variant"])
            ratios[name].append(seconds["plain"] / seconds["variant"])
            rates["plain DDPG"].append(2 * half / seconds["plain"])
            ratios["plain DDPG"].append(1.0)
    return rates, ratios


def switch_work(repeats: int, net: list[int], calls: int = 500) -> tuple[list[float], list[float]]:
    """The Q switch's own work per step (π^b's action, its scaling, and ``decide``: one critic call on the stacked
    pair), against a whole learner step of plain DDPG, both in CPU microseconds, measured back to back in each repeat.
    Their ratio does not move with the machine's speed, which the throughput ratios above do."""
    variants_ = variants(net)
    ddpg, q = _silent(variants_["plain DDPG"]()), _silent(variants_["Q switch, plain rule"]())
    for model in (ddpg, q):
        model.learn(total_timesteps=600)
    obs, agent = q._last_obs, np.zeros((1, 2), dtype=np.float32)

    def the_switch() -> None:
        baseline = q.policy.scale_action(q.baseline_action(q._raw_obs(obs)))
        q.decide(obs, agent, baseline)

    step_us, switch_us = [], []
    for _ in range(repeats):
        step_us.append(1e6 / _steps_per_cpu_s(ddpg, 100))
        start = time.process_time()
        for _ in range(calls):
            the_switch()
        switch_us.append(1e6 * (time.process_time() - start) / calls)
    return step_us, switch_us


def sweep_scaling(steps: int) -> tuple[float, float]:
    from shadowrl.experiments.sweep import sweep

    tmp = tempfile.mkdtemp()
    try:
        prof = os.path.join(tmp, "bench.yaml")
        with open(prof, "w") as f:
            yaml.safe_dump({"name": "bench", "defaults": {"total_steps": steps, "eval_every": steps, "test_episodes": 20, "seeds": [0, 1]}}, f)
        exp = ["q_switch_sparse_eps002"]
        one = os.path.join(tmp, "one")
        with open(os.path.join(tmp, "bench1.yaml"), "w") as f:
            yaml.safe_dump({"name": "bench", "defaults": {"total_steps": steps, "eval_every": steps, "test_episodes": 20, "seeds": [0]}}, f)
        start = time.perf_counter()
        assert sweep(os.path.join(tmp, "bench1.yaml"), exp, workers=1, data_dir=one).ok
        single = steps / (time.perf_counter() - start)
        start = time.perf_counter()
        assert sweep(prof, exp, workers=2, data_dir=os.path.join(tmp, "two")).ok
        double = 2 * steps / (time.perf_counter() - start)
        return single, double
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _append(path: str, header: list[str], rows: list[list[Any]]) -> None:
    """Append ``rows`` to the CSV at ``path`` (its header first if it is new), each with where and when it was measured."""
    import csv
    import datetime
    import subprocess

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True).stdout.strip()
    where = [f"{platform.machine()}, {os.cpu_count()} cores", commit + ("+dirty" if dirty else ""), datetime.date.today()]
    new = not os.path.exists(path)
    with open(path, "a", newline="") as f:
        w = csv.writer(f)
        if new:
            w.writerow([*header, "machine", "commit", "date"])
        w.writerows([*row, *where] for row in rows)


def _beside(out: str, name: str) -> str:
    """The CSV called ``name`` in ``out``'s folder (the switch's own work and the sweep scaling have their own columns)."""
    return os.path.join(os.path.dirname(out), name)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=200, help="timed learner steps of each variant per repeat (in two halves)")
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--net", type=int, nargs="+", default=[256, 256])
    p.add_argument("--sweep-steps", type=int, default=6000)
    p.add_argument("--skip-overhead", action="store_true", help="skip the side-by-side ratios (the switch's own work and the sweep still run)")
    p.add_argument("--skip-sweep", action="store_true")
    p.add_argument(
        "--out",
        default=None,
        help="append each repeat's rates and ratios to this CSV (e.g. benchmarks/results/throughput.csv), the switch's own work to switch_work.csv and the sweep scaling to sweep_scaling.csv beside it",
    )
    a = p.parse_args()
    torch.set_num_threads(1)
    print(f"host: {platform.node()} {platform.machine()} {os.cpu_count()} cores, torch {torch.__version__}, 1 thread, net {a.net}")
    if not a.skip_overhead:
        rates, ratios = overhead(a.steps, a.repeats, a.net)
        print(
            f"ratios to plain DDPG, each timed plain, variant, variant, plain ({a.steps // 2} steps each) in {a.repeats} repeats: median [quartiles] (min, max)"
        )
        for name, r in rates.items():
            ratio = np.array(ratios[name])
            q1, q3 = np.percentile(ratio, [25, 75])
            print(
                f"{name:40s} {np.median(r):7.1f} steps/CPU s   ratio {np.median(ratio):.3f} [{q1:.3f}, {q3:.3f}] ({ratio.min():.3f}, {ratio.max():.3f})"
            )
        if a.out:
            net = "x".join(map(str, a.net))
            rows = [[name, i, f"{x:.2f}", f"{q:.4f}", a.steps, net] for name in rates for i, (x, q) in enumerate(zip(rates[name], ratios[name]))]
            _append(a.out, ["variant", "repeat", "steps_per_cpu_s", "ratio_to_plain_ddpg", "steps", "net"], rows)
    step_us, switch_us = switch_work(a.repeats, a.net)
    implied = np.array(step_us) / (np.array(step_us) + np.array(switch_us))
    q1, q3 = np.percentile(implied, [25, 75])
    print(
        f"the Q switch's own work per step: {np.median(switch_us):.0f} µs against a plain DDPG step's {np.median(step_us):.0f} µs"
        f" (CPU, medians of {a.repeats}): the plain rule at {np.median(implied):.3f} [{q1:.3f}, {q3:.3f}] of plain DDPG from it alone"
    )
    if a.out:
        rows = [[i, f"{w:.1f}", f"{t:.1f}", f"{r:.4f}", "x".join(map(str, a.net))] for i, (w, t, r) in enumerate(zip(switch_us, step_us, implied))]
        _append(_beside(a.out, "switch_work.csv"), ["repeat", "switch_us", "plain_ddpg_step_us", "implied_ratio", "net"], rows)
    if not a.skip_sweep:
        single, double = sweep_scaling(a.sweep_steps)
        print(f"sweep, 1 worker: {single:.1f} steps/s (wall, incl. start-up and evaluation); 2 workers: {double:.1f} steps/s")
        print(f"sweep scaling ratio (2 workers / 2 x 1 worker): {double / (2 * single):.3f}")
        if a.out:
            header = ["one_worker_steps_per_s", "two_workers_steps_per_s", "scaling_ratio", "sweep_steps"]
            _append(_beside(a.out, "sweep_scaling.csv"), header, [[f"{single:.2f}", f"{double:.2f}", f"{double / (2 * single):.4f}", a.sweep_steps]])


if __name__ == "__main__":
    main()
