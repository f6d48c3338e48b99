"""The checks decision 0031 (docs/decisions/0031-do-no-harm-by-design.md) ran before choosing candidate 6, on the choice test starts.

1. ``critic``: candidate 5's saved models flown as π^b; per step the critic's preference for the agent's proposal,
   ``Q(s, aᵃ) − Q(s, aᵇ)``, against the calibrated margin, and the error of the critic's mean on what ran.
2. ``offsets``: π^b plus a constant offset of ±alpha on each action entry plus N(0, 0.1) noise, in calm air and wind:
   what a bounded change to π^b's action can do, the premise of candidate 6 (``capped``).

3. ``fragile``: the training start that crashed candidates 6 and 7 (calm seed 0, episode 127) and its neighbours,
   flown by π^b with N(0, sigma) noise on every action, 20 times per sigma: does noise alone crash it?

4. ``floor``: candidate 5's saved critics flown as π^b on the first 30 choice test starts: how low ``Q(s, aᵇ)`` goes
   in episodes that land and in episodes that crash (candidate 8 opens only below zero).
5. ``floor_error``: candidate 8's saved critics flown as π^b on the first 30 choice test starts: the error its gate
   uses (the root mean square of ``Q − G`` over steps) against the error of the critic's mean over an episode (the root
   mean square of each episode's mean ``Q − G``), and the share of steps where the floor would open with each; the
   premise of candidate 9 (``floor_mean``); also on candidate 9's critics, with the critic's mean offset (bias) at 2 s.e.

    python scripts/harm_design_checks.py critic
    python scripts/harm_design_checks.py offsets --alpha 0.1
    python scripts/harm_design_checks.py fragile
    python scripts/harm_design_checks.py floor
    python scripts/harm_design_checks.py floor_error
"""

from __future__ import annotations

import argparse
import itertools

import numpy as np

from shadowrl.experiments import profiles
from shadowrl.experiments.runfiles import env_factory, task_baseline

PROFILE, TEST_OFFSET = "harm_choice", 1_000_000
CANDIDATE_5_RUNS = [("lunar_calm_harm_calibrated", 0), ("lunar_calm_harm_calibrated", 1), ("lunar_harm_calibrated", 0)]
CANDIDATE_8_RUNS = [("lunar_calm_harm_floor", 0), ("lunar_calm_harm_floor", 1), ("lunar_harm_floor", 0), ("lunar_harm_floor", 1)]
CANDIDATE_9_RUNS = [("lunar_calm_harm_floor_mean", 0), ("lunar_harm_floor_mean", 0)]


def candidate_5_models(runs=CANDIDATE_5_RUNS):
    """Candidate 5's saved models (or ``runs``'), each with its experiment, seed and a fresh env of its air (one torch thread)."""
    import torch as th

    from shadowrl.report.models import load_model

    th.set_num_threads(1)
    for exp, seed in runs:
        model, config = load_model(PROFILE, exp, seed, "data")
        yield exp, seed, model, env_factory(config)()


def returns_to_go(rewards: list, gamma: float) -> np.ndarray:
    returns, running = np.zeros(len(rewards)), 0.0
    for t in range(len(rewards) - 1, -1, -1):
        running = rewards[t] + gamma * running
        returns[t] = running
    return returns


def critic(episodes: int) -> None:
    for exp, seed, model, env in candidate_5_models():
        deltas, errors, episode_means = [], [], []
        for i in range(episodes):
            obs, _ = env.reset(seed=TEST_OFFSET + i)
            seen, actions, rewards, done = [], [], [], False
            while not done:
                ob = obs[None].astype(np.float32)
                proposal = model.actor(model.policy.obs_to_tensor(ob)[0]).detach().numpy()
                baseline = model.baseline_action(ob)
                _, q_agent, q_baseline = model.decide(ob, proposal, model.policy.scale_action(baseline))
                deltas.append(float(q_agent[0] - q_baseline[0]))
                seen.append(ob[0])
                actions.append(model.policy.scale_action(baseline)[0])
                obs, reward, terminated, truncated, _ = env.step(baseline[0])
                rewards.append(reward)
                done = terminated or truncated
            returns = returns_to_go(rewards, model.gamma)
            error = model.q_values(np.stack(seen), np.stack(actions), side="baseline") - returns
            errors.append(error)
            episode_means.append(error.mean())
        e, d, m = np.concatenate(errors), np.array(deltas), np.array(episode_means)
        print(
            f"{exp} seed {seed}: calibrated margin {model.margin():.1f}; mean(Q-G) {e.mean():.1f} "
            f"(s.e. over episodes {m.std(ddof=1) / np.sqrt(len(m)):.1f}, RMS of episode means {np.sqrt((m**2).mean()):.1f}); "
            f"Q(s,a^a)-Q(s,a^b): median {np.median(d):.2f}, 90th pct {np.quantile(d, 0.9):.2f}, max {d.max():.2f}, "
            f"share > 0 {(d > 0).mean():.2f}"
        )


def offsets(alpha: float, episodes: int) -> None:
    for exp in ("lunar_calm_harm_calibrated", "lunar_harm_calibrated"):
        config = profiles.load(PROFILE).config(exp)
        env, pilot = env_factory(config)(), task_baseline(config)
        for offset in itertools.product((-alpha, alpha), repeat=2):
            rng, returns, crashes = np.random.default_rng(0), [], 0
            for i in range(episodes):
                obs, _ = env.reset(seed=TEST_OFFSET + i)
                done, total = False, 0.0
                while not done:
                    action = np.clip(np.asarray(pilot(obs[None]))[0] + np.array(offset) + 0.1 * rng.standard_normal(2), -1, 1)
                    obs, reward, terminated, truncated, _ = env.step(action)
                    total += reward
                    done = terminated or truncated
                returns.append(total)
                crashes += reward == -100
            print(f"{exp} offset {offset}: return {np.mean(returns):.1f}, crashes {crashes}/{episodes}")


def fragile(episodes: int) -> None:
    import pandas as pd

    from shadowrl.scenarios import SEED_KEY, episode_seeds

    config = profiles.load(PROFILE).config("lunar_calm_harm_capped")
    train = pd.read_csv("data/harm_choice/stopped/lunar_calm_harm_capped/seed_0/train.csv")
    resets = [int(r.episode) - 1 + int(r.prefix_only_episodes) for r in train.itertuples()]
    seeds = episode_seeds(0, max(resets) + 1)
    env, pilot = env_factory(config)(), task_baseline(config)
    for episode in (126, 127, 128):
        for sigma in (0.0, 0.1, 0.2):
            rng, crashes = np.random.default_rng(1), 0
            for _ in range(episodes):
                obs, _ = env.reset(options={SEED_KEY: seeds[resets[episode - 1]]})
                done, info = False, {}
                while not done:
                    action = np.clip(np.asarray(pilot(obs[None]))[0] + sigma * rng.standard_normal(2), -1, 1)
                    obs, _, terminated, truncated, info = env.step(action)
                    done = terminated or truncated
                crashes += bool(info["crashed"])
            print(f"training episode {episode}, sigma {sigma}: crashes {crashes}/{episodes}")


def floor(episodes: int) -> None:
    for exp, seed, model, env in candidate_5_models():
        lowest, below, crashed = [], [], []
        for i in range(episodes):
            obs, _ = env.reset(seed=TEST_OFFSET + i)
            values, done, info = [], False, {}
            while not done:
                ob = obs[None].astype(np.float32)
                baseline = model.baseline_action(ob)
                values.append(float(model.q_values(ob, model.policy.scale_action(baseline), side="baseline")[0]))
                obs, _, terminated, truncated, info = env.step(baseline[0])
                done = terminated or truncated
            lowest.append(min(values))
            below.append(float(np.mean(np.array(values) < 0)))
            crashed.append(bool(info["crashed"]))
        for name, mask in (("landed or timed out", ~np.array(crashed)), ("crashed", np.array(crashed))):
            if mask.any():
                print(
                    f"{exp} seed {seed}, {int(mask.sum())} {name}: lowest Q(s,a^b) per episode from "
                    f"{np.min(np.array(lowest)[mask]):.1f} to {np.max(np.array(lowest)[mask]):.1f}, steps below zero "
                    f"{np.mean(np.array(below)[mask]):.2f} on average"
                )


def floor_error(episodes: int) -> None:
    for exp, seed, model, env in candidate_5_models(CANDIDATE_8_RUNS + CANDIDATE_9_RUNS):
        values, errors, episode_means = [], [], []
        for i in range(episodes):
            obs, _ = env.reset(seed=TEST_OFFSET + i)
            seen, rewards, done, terminated = [], [], False, False
            while not done:
                ob = obs[None].astype(np.float32)
                seen.append(float(model.q_values(ob, model.policy.scale_action(model.baseline_action(ob)), side="baseline")[0]))
                obs, reward, terminated, truncated, _ = env.step(model.baseline_action(ob)[0])
                rewards.append(reward)
                done = terminated or truncated
            values.append(np.array(seen))
            if terminated:
                error = np.array(seen) - returns_to_go(rewards, model.gamma)
                errors.append(error)
                episode_means.append(error.mean())
        q, e, m = np.concatenate(values), np.concatenate(errors), np.array(episode_means)
        per_step, per_episode = float(np.sqrt((e**2).mean())), float(np.sqrt((m**2).mean()))
        bias = float(abs(e.mean()) + 2 * m.std(ddof=1) / np.sqrt(len(m)))  # the critic's mean offset, at 2 s.e. over episodes
        print(
            f"  mean(Q-G) {e.mean():.1f}, s.e. over episodes {m.std(ddof=1) / np.sqrt(len(m)):.1f}: bias bound {bias:.1f}; "
            f"floor open with 2 x bias bound in {(q + 2 * bias < 0).mean():.3f} of steps; lowest Q(s,a^b) {q.min():.1f}"
        )
        print(
            f"{exp} seed {seed}: saved gate error {model.calibration.value:.1f}; here RMS over steps {per_step:.1f}, "
            f"RMS of episode means {per_episode:.1f}; floor open (Q(s,a^b) + 2 error < 0) in "
            f"{(q + 2 * model.calibration.value < 0).mean():.3f} of steps with the saved error, "
            f"{(q + 2 * per_episode < 0).mean():.3f} with the episode-mean error, {(q < 0).mean():.3f} with none"
        )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("check", choices=("critic", "offsets", "fragile", "floor", "floor_error"))
    parser.add_argument("--alpha", type=float, default=0.1)
    parser.add_argument("--episodes", type=int, default=None, help="test starts (critic: 20, offsets: 30), or flights per start (fragile: 20)")
    args = parser.parse_args()
    if args.check == "critic":
        critic(args.episodes or 20)
    elif args.check == "offsets":
        offsets(args.alpha, args.episodes or 30)
    elif args.check == "fragile":
        fragile(args.episodes or 20)
    elif args.check == "floor":
        floor(args.episodes or 30)
    else:
        floor_error(args.episodes or 30)
