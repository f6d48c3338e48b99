"""Measure a finished run's training counterfactual again, without training (decision 0028
(docs/decisions/0028-lander-counterfactual-noise-defect.md)).

Until that day the training logger flew π^b's counterfactual from the episode's reset seed but not in the episode's
own noise: :class:`~shadowrl.shadow.prefix.BaselinePrefix` draws ``t_train`` from the env's ``np_random``, and an
env that draws from it at every step (Gymnasium's lander: the engines' dispersion) then flew other noise. Training
never read the counterfactual, so a run's model and its other columns are right; only ``baseline_return``,
``regret``, ``cumulative_regret``, ``baseline_goal_reached`` and ``baseline_collisions`` of ``train.csv`` are not.

For a run of a task whose starts are reset seeds (:class:`~shadowrl.scenarios.SeededReset`), each episode's start
follows from the run's seed: the k-th training episode is reset number ``k - 1 + prefix_only_episodes`` of the
seed stream. :func:`remeasure` replays every episode's start and prefix draw and flies π^b as the logger now does.
It refuses to write unless, in every row, the replayed draw is the recorded ``t_train`` and the stored
``baseline_return`` is exactly either the old (seed only) or the new (seed and noise) counterfactual, so a wrong
reconstruction can never be written; and every episode in which π^b flew throughout must repeat its own return.
"""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from shadowrl.evaluation import episode_outcome
from shadowrl.experiments.cache import META, atomic_write_json, atomic_write_text, read_meta
from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.runfiles import TRAIN_CSV, env_factory, task_baseline
from shadowrl.scenarios import SEED_KEY, episode_seeds, seeded_reset_of
from shadowrl.shadow.combined import baseline_policy
from shadowrl.shadow.prefix import TTrain

COLUMNS = ("baseline_return", "regret", "cumulative_regret", "baseline_goal_reached", "baseline_collisions")
"""The columns that read the counterfactual; every other column is left byte for byte."""
PROVENANCE_KEY = "counterfactual_remeasured"
"""The ``meta.json`` entry that says when, with which code, and what the check found."""
METHOD_KEY, METHOD = "counterfactual", "reset seed and episode noise"
"""What a run trained since the mend says in its ``meta.json`` (:func:`shadowrl.experiments.execute.execute` writes it)."""
STOPPED_PROVENANCE_FILE = "remeasured.json"
"""The provenance of a record without ``meta.json`` (a run stopped early)."""
SAME_STEPS_ATOL = 1e-9
"""π^b's own episode against its counterfactual: the same steps, summed in two parts in training."""


@dataclass(frozen=True)
class Remeasured:
    """What :func:`remeasure` found in one run."""

    run: str
    episodes: int
    changed: int
    """rows whose stored counterfactual was the old one (seed only) and differs from the new"""
    baseline_flew_throughout: int
    """rows in which π^b acted in every step; each repeats its own return"""
    cumulative_regret_before: float
    cumulative_regret_after: float


def in_episode_noise(meta: Mapping[str, Any]) -> bool:
    """Whether a run's ``meta.json`` (or a stopped record's ``remeasured.json``) says its counterfactual columns
    fly in the episode's own noise: trained since the mend, or measured again."""
    return meta.get(METHOD_KEY) == METHOD or PROVENANCE_KEY in meta


def record_meta(path: str) -> dict[str, Any]:
    """What a run folder (or a stopped record) says of itself: its ``meta.json``, else its ``remeasured.json``,
    else nothing (``{}``); :func:`in_episode_noise` reads it."""
    for name in (META, STOPPED_PROVENANCE_FILE):
        if os.path.exists(os.path.join(path, name)):
            with open(os.path.join(path, name)) as f:
                return json.load(f)
    return {}


def _prefix_distribution(config: ExperimentConfig, episode: int, t_train: int) -> TTrain:
    """The prefix distribution in force at an episode's reset. Jump-start RL's curriculum sets a fixed ``h`` from
    its training start on, which comes after the first reset (SB3 resets in ``_setup_learn``)."""
    if config.peer_kind == "jsrl_curriculum" and episode > 1:
        return TTrain("uniform", t_train, t_train)
    return config.t_train_dist


def _fmt(value: Any) -> str:
    """As SB3's CSV writer puts a value: ``str``."""
    return str(value)


def remeasure(
    path: str, config: ExperimentConfig | None = None, seed: int | None = None, commit: str | None = None, write: bool = True
) -> Remeasured:
    """Measure the counterfactual columns of the run folder ``path`` again (see the module docstring); with
    ``write``, replace them atomically and record the provenance: in ``meta.json`` under :data:`PROVENANCE_KEY`,
    or for a record without one (a run stopped early: ``train.csv`` only, so ``config`` and ``seed`` are given)
    in ``remeasured.json`` beside it. Raises ``ValueError`` where the run's episodes cannot be reconstructed exactly."""
    meta_path = os.path.join(path, META)
    meta = read_meta(path) if os.path.exists(meta_path) else None
    if meta is not None:
        config, seed = ExperimentConfig.from_dict(meta["config"]), int(meta["seed"])
    elif config is None or seed is None:
        raise ValueError(f"{path} has no meta.json: give the run's config and seed")
    make_env = env_factory(config)
    env = make_env()
    if seeded_reset_of(env) is None:
        env.close()
        raise ValueError(f"{path}: task {config.task!r} has no reset seeds to replay (only SeededReset tasks can be re-measured)")
    space = env.action_space
    policy = baseline_policy(task_baseline(config), space.low.astype(np.float64), space.high.astype(np.float64))
    train_csv = os.path.join(path, TRAIN_CSV)
    with open(train_csv, newline="") as f:
        text = f.read()
    rows = list(csv.DictReader(io.StringIO(text)))
    header = text.splitlines()[0].split(",")
    resets = [int(r["episode"]) - 1 + int(r["prefix_only_episodes"]) for r in rows]
    seeds = episode_seeds(seed, max(resets) + 1) if rows else []
    cumulative, before = 0.0, float(rows[-1]["cumulative_regret"]) if rows else 0.0
    changed = flew = 0
    for row, reset in zip(rows, resets):
        start = {SEED_KEY: seeds[reset]}
        env.reset(options=start)
        drawn = _prefix_distribution(config, int(row["episode"]), int(row["t_train"])).sample(env.np_random)
        if drawn != int(row["t_train"]):
            raise ValueError(f"{path}: episode {row['episode']}: the replayed prefix draw is {drawn}, train.csv says {row['t_train']}")
        state = env.np_random.bit_generator.state
        new = episode_outcome(env, policy, options=start, rng_state=state, outcomes=config.task_spec.outcomes)
        stored = float(row["baseline_return"])
        if stored != new["return"]:
            old = episode_outcome(env, policy, options=start, outcomes=config.task_spec.outcomes)
            if stored != old["return"]:
                raise ValueError(
                    f"{path}: episode {row['episode']}: stored counterfactual {stored!r} is neither the old "
                    f"({old['return']!r}) nor the new one ({new['return']!r})"
                )
            changed += 1
        ret = float(row["return"])
        if int(row["agent_steps"]) == 0 and config.peer_kind != "residual":
            flew += 1
            if abs(new["return"] - ret) > SAME_STEPS_ATOL:
                raise ValueError(f"{path}: episode {row['episode']}: π^b flew throughout ({ret!r}) but its counterfactual is {new['return']!r}")
        regret = new["return"] - ret  # as the logger computes it
        cumulative += regret
        row.update(
            {
                "baseline_return": _fmt(new["return"]),
                "regret": _fmt(regret),
                "cumulative_regret": _fmt(cumulative),
                "baseline_goal_reached": _fmt(new["goal_reached"]),
                "baseline_collisions": _fmt(new["collisions"]),
            }
        )
    env.close()
    result = Remeasured(path, len(rows), changed, flew, before, cumulative)
    stopped_file = os.path.join(path, STOPPED_PROVENANCE_FILE)
    if write and (changed or not in_episode_noise(record_meta(path))):
        out = io.StringIO()
        out.write(",".join(header) + "\n")
        for row in rows:
            out.write(",".join(row[c] for c in header) + "\n")
        atomic_write_text(train_csv, out.getvalue())
        provenance = {
            "git_commit": commit,
            "columns": list(COLUMNS),
            "episodes": result.episodes,
            "rows_changed": result.changed,
            "baseline_flew_throughout": result.baseline_flew_throughout,
            "cumulative_regret_before": before,
        }
        if meta is not None:
            atomic_write_json(meta_path, {**meta, PROVENANCE_KEY: provenance})
        else:
            atomic_write_json(stopped_file, {PROVENANCE_KEY: provenance, "config_name": config.name, "seed": seed})
    return result
