"""Why the Q switch hands control to an untrained agent in calm air (issue 27; the diagnostic written before the fix runs).

The hypothesis (decision 0024 (docs/decisions/0024-lander-choice-runs-and-fix-rule.md)): after a warm-up of π^b's actions only, the critics have
never seen an action like the agent's, so ``Q(s, a^a)`` is an extrapolation and the default rule's comparison with
``Q(s, a^b)`` is close to a coin toss. This trains a choice run of ``lunar_choice`` again from the start to the first
``--learner-steps`` learner steps (runs repeat exactly on one machine: the script checks its training episodes against
the shipped ``train.csv``), records every decision the switch takes in those steps, and asks:

- *novelty*: how far is the agent's proposal ``(s, a^a)`` from every transition already in the replay buffer, against
  π^b's ``(s, a^b)`` (nearest neighbour; observations in units of the buffer's standard deviation, actions scaled to
  [-1, 1])? Does the switch pick the agent as often where its action is far from everything buffered as where it is near?
- *disagreement*: how far apart are the two critics' values at ``a^a``, against at ``a^b``?
- *the candidates*, on the very same states: how often the agent would have acted under candidate 1 (both critics
  agree, ``min_i Q_i(s, a^a) > max_i Q_i(s, a^b)``) and candidate 2 (``q_margin`` = 5 % of π^b's mean return on the
  choice test set). Counterfactual shares, on states the default rule reached, so a first reading only: the runs decide.

    python scripts/lunar_switch_diagnostic.py [--seeds 0 1] [--learner-steps 2000] [--out benchmarks/results/lunar_switch_diagnostic.csv]
"""

from __future__ import annotations

import argparse
import os
import tempfile
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd
import torch
from stable_baselines3.common.callbacks import BaseCallback

from shadowrl.experiments import profiles
from shadowrl.experiments.train import train_run

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROFILE = "lunar_choice"
EXPERIMENT = "lunar_calm_q_switch"
MARGIN_SHARE = 0.05
"""Candidate 2's margin, as a share of π^b's mean test return (docs/decisions.md)."""


class DecisionRecorder(BaseCallback):
    """Records, at every training step from learning start on, what the Q switch saw and chose.

    It wraps the model's ``decide`` on the instance, so the run itself is unchanged; evaluation calls at a step
    already recorded are skipped.
    """

    def __init__(self, learning_starts: int, steps: int) -> None:
        super().__init__()
        self.learning_starts, self.steps = learning_starts, steps
        self.rows: list[dict] = []
        self._seen: set[int] = set()

    def _on_training_start(self) -> None:
        model = self.model
        decide = model.decide

        def recording_decide(obs, agent_scaled, baseline_scaled):  # type: ignore[no-untyped-def]
            acted = decide(obs, agent_scaled, baseline_scaled)
            t = model.num_timesteps
            if self.learning_starts <= t < self.learning_starts + self.steps and t not in self._seen:
                self._seen.add(t)
                q_a = torch.cat(model.critic_values(obs, agent_scaled), dim=1).numpy()[0]
                q_b = torch.cat(model.critic_values(obs, baseline_scaled), dim=1).numpy()[0]
                self.rows.append(
                    {
                        "timesteps": t,
                        "buffer_pos": int(model.replay_buffer.pos),
                        "obs": np.asarray(obs)[0].copy(),
                        "agent": np.asarray(agent_scaled)[0].copy(),
                        "baseline": np.asarray(baseline_scaled)[0].copy(),
                        "q_agent": q_a,
                        "q_baseline": q_b,
                        "acted": bool(acted[0]),
                    }
                )
            return acted

        model.decide = recording_decide

    def _on_step(self) -> bool:
        return True


def nearest_distance(
    queries_obs: np.ndarray, queries_act: np.ndarray, limits: np.ndarray, buffer_obs: np.ndarray, buffer_act: np.ndarray, obs_scale: np.ndarray
) -> np.ndarray:
    """Per query i, the distance from ``(s_i, a_i)`` to the nearest of the first ``limits[i]`` buffered transitions."""
    q = np.hstack([queries_obs / obs_scale, queries_act])
    b = np.hstack([buffer_obs / obs_scale, buffer_act])
    out = np.empty(len(q))
    for start in range(0, len(q), 256):
        block = q[start : start + 256]
        d2 = (block**2).sum(1)[:, None] + (b**2).sum(1)[None, :] - 2 * block @ b.T
        mask = np.arange(len(b))[None, :] >= limits[start : start + 256, None]
        d2[mask] = np.inf
        out[start : start + 256] = np.sqrt(np.maximum(d2.min(1), 0.0))
    return out


def diagnose(seed: int, learner_steps: int) -> pd.DataFrame:
    torch.set_num_threads(1)
    config = profiles.load(PROFILE).config(EXPERIMENT)
    shipped = os.path.join(ROOT, "data", PROFILE, EXPERIMENT, f"seed_{seed}")
    baseline_return = pd.read_csv(os.path.join(shipped, "eval.csv")).query("policy == 'baseline'").return_mean.iloc[0]
    margin = MARGIN_SHARE * baseline_return
    steps = config.sb3.learning_starts + learner_steps
    run = config.replace(total_steps=steps, eval_every=steps, save_model=False)
    recorder = DecisionRecorder(config.sb3.learning_starts, learner_steps)
    with tempfile.TemporaryDirectory() as out:
        train_run(run, seed, out, callback=recorder)
        buffer = recorder.model.replay_buffer
        buffer_obs, buffer_act = buffer.observations[: buffer.pos, 0].copy(), buffer.actions[: buffer.pos, 0].copy()
        train = pd.read_csv(os.path.join(out, "train.csv"))
    reference = pd.read_csv(os.path.join(shipped, "train.csv"))
    done = reference[reference.timesteps <= train.timesteps.max()]
    same = len(train) >= len(done) and np.allclose(train["return"].iloc[: len(done)], done["return"])
    rows = pd.DataFrame(recorder.rows)
    obs, agent, base = np.stack(rows.obs), np.stack(rows.agent), np.stack(rows.baseline)
    q_a, q_b = np.stack(rows.q_agent), np.stack(rows.q_baseline)
    scale = buffer_obs[: config.sb3.learning_starts].std(0) + 1e-6
    limits = rows.buffer_pos.to_numpy()
    table = pd.DataFrame(
        {
            "seed": seed,
            "timesteps": rows.timesteps,
            "acted": rows.acted,
            "novelty_agent": nearest_distance(obs, agent, limits, buffer_obs, buffer_act, scale),
            "novelty_baseline": nearest_distance(obs, base, limits, buffer_obs, buffer_act, scale),
            "action_gap": np.linalg.norm(agent - base, axis=1),
            "critic_gap_agent": np.abs(q_a[:, 0] - q_a[:, 1]),
            "critic_gap_baseline": np.abs(q_b[:, 0] - q_b[:, 1]),
            "default_rule": q_a.min(1) > q_b.min(1),
            "agree": q_a.min(1) > q_b.max(1),
            "margin": q_a.min(1) > q_b.min(1) + margin,
            "margin_value": margin,
            "repeats_shipped_run": same,
        }
    )
    return table


def summary(table: pd.DataFrame) -> pd.DataFrame:
    table = table.copy()
    table["novelty quartile"] = table.groupby("seed").novelty_agent.transform(lambda x: pd.qcut(x, 4, labels=["near", "2", "3", "far"]))
    return (
        table.groupby(["seed", "novelty quartile"], observed=True)
        .agg(
            steps=("acted", "size"),
            novelty_agent=("novelty_agent", "median"),
            novelty_baseline=("novelty_baseline", "median"),
            critic_gap_agent=("critic_gap_agent", "median"),
            critic_gap_baseline=("critic_gap_baseline", "median"),
            share_default=("default_rule", "mean"),
            share_agree=("agree", "mean"),
            share_margin=("margin", "mean"),
        )
        .round(3)
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--learner-steps", type=int, default=2000)
    parser.add_argument("--out", default=os.path.join(ROOT, "benchmarks", "results", "lunar_switch_diagnostic.csv"))
    args = parser.parse_args()
    # one one-thread process per seed, as the sweeps run
    with ProcessPoolExecutor(max_workers=min(len(args.seeds), os.cpu_count() or 1)) as pool:
        table = pd.concat(pool.map(diagnose, args.seeds, [args.learner_steps] * len(args.seeds)), ignore_index=True)
    if not (table.default_rule == table.acted).all():
        raise SystemExit("the recomputed default rule disagrees with the switch's own decisions: the recording is wrong")
    table.to_csv(args.out, index=False)
    print(f"repeats the shipped run's episodes: {table.groupby('seed').repeats_shipped_run.first().to_dict()}")
    print(summary(table).to_markdown())


if __name__ == "__main__":
    main()
