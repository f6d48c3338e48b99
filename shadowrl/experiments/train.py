"""Train one (experiment, seed) and write its CSVs: the unit of work the runner schedules."""

from __future__ import annotations

import os
import sys
import time
from typing import Any, Optional

import numpy as np
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import HumanOutputFormat, Logger
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.vec_env import DummyVecEnv

from shadowrl.callbacks import ShadowEvalCallback, TrainingEpisodeLogger
from shadowrl.controllers import ControllerLike
from shadowrl.evaluation import make_test_set
from shadowrl.experiments import checkpoint
from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.runfiles import (
    EVAL_CSV,
    JSRL_CSV,
    JSRL_EVAL_EPISODES,
    JSRL_EVAL_SEED_OFFSET,
    MODEL_FILE,
    PLAIN_ALGOS,
    TRAIN_CSV,
    env_factory,
    task_baseline,
)
from shadowrl.networks import BoxRescaleExtractor
from shadowrl.shadow.earned import MEASURED, EpisodeGate
from shadowrl.shadow.q_switch import SHADOW_ALGOS
from shadowrl.shadow.risk import RiskHandover
from shadowrl.shadow.wrap import make_shadow_env

RUN_CSVS = (EVAL_CSV, TRAIN_CSV, JSRL_CSV)
"""The files a run writes while it trains; a checkpoint keeps each as far as it was written."""

__all__ = [
    "EVAL_CSV",
    "JSRL_CSV",
    "JSRL_EVAL_EPISODES",
    "JSRL_EVAL_SEED_OFFSET",
    "MODEL_FILE",
    "TRAIN_CSV",
    "build_model",
    "env_factory",
    "task_baseline",
    "train_run",
    "training_env",
]


def training_env(config: ExperimentConfig, baseline: Optional[ControllerLike] = None) -> DummyVecEnv:
    """The config's env wrapped for training: baseline prefix and switch (one env, as the runs use).

    Peers: residual RL wraps the prefixed env in :class:`ResidualWrapper` (the prefix runs the baseline
    itself, the agent's steps add a residual); jump-start RL records the prefix (the guide's steps) so
    :class:`JumpStartDDPG` stores it.
    """
    from stable_baselines3.common.monitor import Monitor

    from shadowrl.peers.residual import ResidualWrapper
    from shadowrl.shadow.prefix import BaselinePrefix

    make_env = env_factory(config)
    baseline = baseline if baseline is not None else task_baseline(config)
    if config.peer_kind == "residual":
        scale = config.peer.residual_scale  # type: ignore[union-attr]
        return DummyVecEnv([lambda: Monitor(ResidualWrapper(BaselinePrefix(make_env(), baseline, config.t_train_dist), baseline, scale))])
    record = stores_prefix(config)
    agent = config.agent
    agent_options = (
        {"eta": agent.eta, "lam": agent.lam, "decision_rule": agent.decision_rule, "decision_map": agent.decision_map} if agent is not None else {}
    )
    return DummyVecEnv([lambda: make_shadow_env(make_env(), baseline, config.switch, config.t_train_dist, record_prefix=record, **agent_options)])


def exploration_sigma(config: ExperimentConfig, n_actions: int) -> np.ndarray:
    """Per-entry std of the Gaussian exploration noise; the agent switch's decision entry may have its own."""
    sigma = np.full(n_actions, float(config.sb3.action_noise))
    if config.agent is not None and config.agent.decision_noise is not None:
        sigma[-1] = float(config.agent.decision_noise)
    return sigma


def stores_prefix(config: ExperimentConfig) -> bool:
    """Does the learner put the baseline-prefix (guide) transitions into its replay buffer?"""
    return config.store_prefix or (config.peer is not None and config.peer.jump_start)


def resolved_critics(config: ExperimentConfig) -> int:
    """The config's critics for DDPG/TD3, with SB3's defaults (DDPG 1, TD3 2) spelled out: the package's
    learners default to twin critics, and a config that names none ran with SB3's."""
    if config.sb3.n_critics is not None:
        return int(config.sb3.n_critics)
    return 1 if config.algo == "ddpg" else 2


def run_gate(config: ExperimentConfig) -> dict[str, Any]:
    """The config's earned-control candidate as the learner's ``gate`` and ``handover``, each reading failures off the
    task's failure signal; neither where the config names none (every run before issue 49, and what their hashes say)."""
    failure = config.task_spec.outcomes.failure
    gate = EpisodeGate(worst_return=MEASURED, failure=failure) if config.gate in ("episode", "episode_risk") else None
    handover = RiskHandover(failure=failure, every_state=config.gate == "evidence") if config.gate in ("risk", "episode_risk", "evidence") else None
    return {"gate": gate, "handover": handover}


def build_model(config: ExperimentConfig, seed: int, env: Any, baseline: Optional[ControllerLike] = None, verbose: int = 0) -> BaseAlgorithm:
    """The SB3 model a config describes, on an already wrapped training env."""
    baseline = baseline if baseline is not None else task_baseline(config)
    sb3 = config.sb3
    kwargs: dict[str, Any] = {"seed": seed, "verbose": verbose, "device": "cpu", "learning_rate": sb3.learning_rate, "gamma": sb3.gamma}
    extractor = {"features_extractor_class": BoxRescaleExtractor} if config.obs_rescale else {}
    if config.algo == "ppo":
        kwargs["policy_kwargs"] = {"net_arch": {"pi": list(config.net_arch), "vf": list(config.net_arch)}, **extractor}
        kwargs["batch_size"] = min(sb3.batch_size, 2048)
    else:
        kwargs.update(
            policy_kwargs={
                "net_arch": list(config.net_arch),
                **(
                    {"n_critics": resolved_critics(config)}
                    if config.algo in ("ddpg", "td3")
                    else {}
                    if sb3.n_critics is None
                    else {"n_critics": sb3.n_critics}
                ),
                **extractor,
            },
            batch_size=sb3.batch_size,
            # room for every learner step, and for the prefix transitions where they are stored too (at most one
            # per learner step while the prefix is at most half the horizon)
            buffer_size=min(sb3.buffer_size, config.total_steps * (2 if stores_prefix(config) else 1)),
            learning_starts=sb3.learning_starts,
            tau=sb3.tau,
            train_freq=(sb3.train_freq, sb3.train_freq_unit),
            gradient_steps=sb3.gradient_steps,
        )
        if config.algo in ("ddpg", "td3"):
            sigma = exploration_sigma(config, env.action_space.shape[0])
            # always explicit: the package's learners fill a missing action_noise from their preset
            kwargs["action_noise"] = NormalActionNoise(np.zeros_like(sigma), sigma) if np.any(sigma > 0) else None
    if config.q is not None:
        q, rule = config.q, config.q.rule
        return SHADOW_ALGOS[config.algo](
            "MlpPolicy",
            env,
            baseline=baseline,
            q_margin=rule.margin,
            q_bootstrap=rule.bootstrap,
            q_reduction=rule.reduction,
            q_critic=rule.critic,
            q_k=rule.k,
            residual=q.residual,
            q_bc=q.bc,
            q_calibrated=q.calibrated,
            q_floor=q.floor,
            q_floor_error=q.floor_error,
            store_prefix=config.store_prefix,
            warmup=config.warmup,
            **run_gate(config),
            **kwargs,
        )
    if config.agent is not None:
        from shadowrl.shadow.agent_decision import AGENT_DECISION_ALGOS
        from shadowrl.shadow.agent_switch import labelled_baseline_learner

        if config.algo in AGENT_DECISION_ALGOS:
            kwargs["decision_gradient"] = config.agent.decision_gradient
            kwargs["warmup"] = config.warmup
            kwargs["decision_init"] = config.agent.decision_init
            kwargs.update(run_gate(config))
            base = AGENT_DECISION_ALGOS[config.algo]
        else:
            base = PLAIN_ALGOS[config.algo]
        cls = labelled_baseline_learner(base) if config.store_prefix else base
        return cls("MlpPolicy", env, **kwargs)
    if config.peer is not None and config.peer.jump_start:
        from shadowrl.peers.jump_start import JUMP_START_ALGOS

        return JUMP_START_ALGOS[config.algo]("MlpPolicy", env, **kwargs)
    model = PLAIN_ALGOS[config.algo]("MlpPolicy", env, **kwargs)
    if config.peer is not None and config.peer.kind == "residual" and config.peer.residual_init == "zero":
        from shadowrl.peers.residual import zero_residual

        zero_residual(model)
    return model


def train_run(
    config: ExperimentConfig,
    seed: int,
    out_dir: str,
    baseline: Optional[ControllerLike] = None,
    progress_bar: bool = False,
    callback: Optional[BaseCallback] = None,
    verbose: int = 0,
    checkpoint_dir: Optional[str] = None,
    stop_at: Optional[float] = None,
    checkpoint_every_s: float = checkpoint.EVERY_S,
) -> dict[str, Any]:
    """Train ``config`` with ``seed``, writing ``eval.csv``, ``train.csv`` (and ``model.zip``) to ``out_dir``.

    Returns timing facts for ``meta.json``. The caller owns atomicity (see :mod:`shadowrl.experiments.cache`).
    ``checkpoint_dir``: save the training state there every ``checkpoint_every_s`` and resume from a checkpoint
    found there that this code, config and machine wrote (:mod:`shadowrl.experiments.checkpoint`); at ``stop_at``
    (epoch seconds) save and raise :class:`~shadowrl.experiments.checkpoint.RunPaused`.
    """
    os.makedirs(out_dir, exist_ok=True)
    fingerprint = checkpoint.fingerprint(config)
    resumable = checkpoint_dir is not None and checkpoint.matches(checkpoint_dir, fingerprint)
    if resumable:
        assert checkpoint_dir is not None
        model, owned, info = checkpoint.load(checkpoint_dir, out_dir)
        return _learn(config, out_dir, model, owned, callback, verbose, checkpoint_dir, stop_at, checkpoint_every_s, info, resumed=True)
    baseline = baseline if baseline is not None else task_baseline(config)
    make_env = env_factory(config)
    train_env = training_env(config, baseline)
    model = build_model(config, seed, train_env, baseline=baseline, verbose=verbose)
    scenarios = make_test_set(make_env, config.test_episodes, seed_offset=config.test_seed_offset)
    callbacks: list[BaseCallback] = [
        TrainingEpisodeLogger(make_env, baseline, os.path.join(out_dir, TRAIN_CSV), outcomes=config.task_spec.outcomes),
        ShadowEvalCallback(
            make_env,
            scenarios,
            baseline,
            config.switch,
            config.eval_every,
            os.path.join(out_dir, EVAL_CSV),
            **config.decision_options(),
            residual_scale=config.peer.residual_scale if config.peer_kind == "residual" else None,  # type: ignore[union-attr]
            outcomes=config.task_spec.outcomes,
        ),
    ]
    if config.peer is not None and config.peer.kind == "jsrl_curriculum":
        from shadowrl.peers.jump_start import JumpStartCurriculum

        # the curriculum decides on its own scenarios, never on the test set
        curriculum_set = make_test_set(make_env, JSRL_EVAL_EPISODES, seed_offset=JSRL_EVAL_SEED_OFFSET)
        callbacks.append(
            JumpStartCurriculum(
                make_env,
                curriculum_set,
                baseline,
                config.peer.jsrl_max_horizon,
                config.peer.jsrl_stages,
                config.peer.jsrl_tolerance,
                config.eval_every,
                os.path.join(out_dir, JSRL_CSV),
            )
        )
    info: dict[str, Any] = {"fingerprint": fingerprint, "segments": []}
    return _learn(config, out_dir, model, callbacks, callback, verbose, checkpoint_dir, stop_at, checkpoint_every_s, info, progress_bar)


def _learn(
    config: ExperimentConfig,
    out_dir: str,
    model: BaseAlgorithm,
    owned: list[BaseCallback],
    callback: Optional[BaseCallback],
    verbose: int,
    checkpoint_dir: Optional[str],
    stop_at: Optional[float],
    checkpoint_every_s: float,
    info: dict[str, Any],
    progress_bar: bool = False,
    resumed: bool = False,
) -> dict[str, Any]:
    """SB3's ``learn`` from wherever ``model`` stands (step 0, or a checkpoint's when ``resumed``) to the config's total
    steps, with the run's own callbacks ``owned`` (the ones a checkpoint keeps), the caller's ``callback``, and the
    checkpointer. A resumed ``learn`` keeps SB3's counters and its last observation (``reset_num_timesteps=False``)."""
    callbacks = owned + ([callback] if callback is not None else [])
    segment = {"from_step": int(model.num_timesteps), "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), **checkpoint.machine()}
    if checkpoint_dir is not None:
        callbacks.append(
            checkpoint.Checkpointer(
                checkpoint_dir, owned, out_dir, RUN_CSVS, info["fingerprint"], info["segments"], segment, checkpoint_every_s, stop_at
            )
        )
    # SB3's own logger would make an empty tempdir/SB3-<date> folder per run (logger.configure); this one writes nothing
    # but the console at verbose >= 1, and the run's own files are its CSVs
    model.set_logger(Logger(folder=None, output_formats=[HumanOutputFormat(sys.stdout)] if verbose else []))
    start = time.time()
    model.learn(
        total_timesteps=config.total_steps - model.num_timesteps,
        callback=CallbackList(callbacks),
        progress_bar=progress_bar,
        reset_num_timesteps=not resumed,
    )
    wall = time.time() - start
    if config.save_model:
        model.save(os.path.join(out_dir, MODEL_FILE))
    model.get_env().close()
    earlier = list(info["segments"])
    total_wall = wall + sum(s["wall_time_s"] for s in earlier)
    timing = {"wall_time_s": total_wall, "steps": int(model.num_timesteps), "steps_per_s": model.num_timesteps / max(total_wall, 1e-9)}
    if resumed:  # where each part of the run trained, in order (a run that ran through has no such record)
        timing["segments"] = earlier + [{**segment, "wall_time_s": wall}]
    return timing
