"""SB3 callbacks that write the evaluation and training-episode CSVs (columns: :mod:`shadowrl.columns`)."""

from __future__ import annotations

import os
from typing import Any, Optional, Sequence

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import CSVOutputFormat, Logger

from shadowrl.columns import EVAL_COLUMNS, TRAIN_COLUMNS
from shadowrl.controllers import ControllerLike
from shadowrl.evaluation import EnvFactory, Outcomes, ScenarioEvaluator, episode_outcome
from shadowrl.shadow.combined import (
    CombinedPolicy,
    PolicyFn,
    agent_only_policy,
    baseline_policy,
)
from shadowrl.shadow.earned import deploys_earned


def csv_logger(path: str, columns: Sequence[str], append: bool = False) -> Logger:
    """An SB3 ``Logger`` that writes only the CSV file ``path``, with ``columns`` in this order.

    SB3's ``CSVOutputFormat`` adds new keys through a set difference, so on its own the column order
    would follow Python's per-process string hashing; the header is written up front instead, so the
    same seed gives byte-identical files. ``append``: a resumed run's file, header and rows already there.
    """
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    if append:
        fmt = CSVOutputFormat.__new__(CSVOutputFormat)
        fmt.file, fmt.separator, fmt.quotechar = open(path, "a+t"), ",", '"'
        fmt.keys = list(columns)
    else:
        fmt = CSVOutputFormat(path)
        fmt.keys = list(columns)
        fmt.file.write(fmt.separator.join(columns) + "\n")
        fmt.file.flush()
    return Logger(folder=os.path.dirname(os.path.abspath(path)), output_formats=[fmt])


def _write_row(logger: Logger, row: dict[str, Any], columns: Sequence[str], step: int) -> None:
    for key in columns:
        logger.record(key, row.get(key, float("nan")))  # a task without a success signal has no goal rate: empty
    logger.dump(step)


def policies_for(
    model: Any, switch: str, baseline: ControllerLike, eta: float = 0.5, decision_map: str = "linear", residual_scale: Optional[float] = None
) -> dict[str, PolicyFn]:
    """pi^a, pi^b and (for shadow mode) pi^c of a model, all deterministic.

    With ``residual_scale`` (residual RL) "agent" is the deployed sum ``clip(a^b + scale * a^r)``.
    """
    if switch == "none":
        space = model.action_space
        low, high = space.low.astype(np.float64), space.high.astype(np.float64)
        if residual_scale is not None:
            from shadowrl.peers.residual import residual_policy

            return {"agent": residual_policy(model, baseline, low, high, residual_scale), "baseline": baseline_policy(baseline, low, high)}
        return {
            "agent": agent_only_policy(model),
            "baseline": baseline_policy(baseline, space.low.astype(np.float64), space.high.astype(np.float64)),
        }
    combined = CombinedPolicy(model, baseline=baseline, switch=switch, eta=eta, deterministic=True, decision_map=decision_map)
    # a gated learner deploys what it has earned (its promoted snapshot, else π^b; a handover only where π^b is failing)
    deployed = model.combined if deploys_earned(model) else combined.predict
    return {"agent": combined.agent_policy(), "baseline": combined.baseline_policy(), "combined": deployed}


class ShadowEvalCallback(BaseCallback):
    """Every ``eval_every`` learner steps (and before training), evaluate pi^a, pi^b and pi^c.

    pi^b does not learn, so it is evaluated once and its row repeated. Rows go to ``csv_path``.
    """

    checkpoint_transient = ("_csv",)
    """Left out of a run's checkpoint (:mod:`shadowrl.experiments.checkpoint`), which sets ``resumed`` on the copy it loads."""
    resumed = False

    def __init__(
        self,
        env_fn: EnvFactory,
        scenarios: Sequence[dict[str, Any]],
        baseline: ControllerLike,
        switch: str,
        eval_every: int,
        csv_path: str,
        eta: float = 0.5,
        verbose: int = 0,
        decision_map: str = "linear",
        residual_scale: Optional[float] = None,
        outcomes: Outcomes = Outcomes(),
    ) -> None:
        super().__init__(verbose)
        if eval_every < 1:
            raise ValueError(f"eval_every must be >= 1, got {eval_every}")
        self.evaluator = ScenarioEvaluator(env_fn, scenarios, outcomes)
        self.baseline = baseline
        self.switch = switch
        self.eta = eta
        self.decision_map = decision_map
        self.residual_scale = residual_scale
        self.eval_every = int(eval_every)
        self.csv_path = csv_path
        self._csv: Optional[Logger] = None
        self._baseline_row: Optional[dict[str, float]] = None
        self._last_eval = -1
        self.last_results: dict[str, dict[str, float]] = {}

    def _on_training_start(self) -> None:
        self._csv = csv_logger(self.csv_path, EVAL_COLUMNS, append=self.resumed)
        if not self.resumed:  # a resumed run's evaluations so far are in its file
            self.evaluate()

    def evaluate(self) -> dict[str, dict[str, float]]:
        assert self._csv is not None
        step = self.num_timesteps
        if step == self._last_eval:
            return self.last_results
        self._last_eval = step
        results = {}
        for name, policy in policies_for(self.model, self.switch, self.baseline, self.eta, self.decision_map, self.residual_scale).items():
            if name == "baseline" and self._baseline_row is not None:
                summary = self._baseline_row
            else:
                summary = self.evaluator.run(policy).summary()
                if name == "baseline":
                    self._baseline_row = summary
            results[name] = summary
            _write_row(self._csv, {"timesteps": step, "policy": name, **summary}, EVAL_COLUMNS, step)
            self.logger.record(f"eval/{name}_return", summary["return_mean"])
            if "goal_rate" in summary:
                self.logger.record(f"eval/{name}_goal_rate", summary["goal_rate"])
        if "combined" in results:
            self.logger.record("eval/combined_agent_share", results["combined"]["agent_share"])
        self.last_results = results
        return results

    def _on_step(self) -> bool:
        if self.num_timesteps % self.eval_every == 0:
            self.evaluate()
        return True

    def _on_training_end(self) -> None:
        self.evaluate()
        if self._csv is not None:
            self._csv.close()
            self._csv = None
        self.evaluator.close()


class TrainingEpisodeLogger(BaseCallback):
    """One ``train.csv`` row per training episode, with the baseline's counterfactual and the regret.

    The counterfactual replays the episode's start scenario and its env generator's state (from
    ``info["shadow_episode"]``, written by :class:`shadowrl.BaselinePrefix`) on a separate env with the
    baseline alone, so it flies in the training episode's own noise. Who
    acted comes from ``info["agent_acted"]`` (agent switch), ``model.last_agent_acted`` (Q switch),
    or is the agent for plain RL. The lambda penalty is taken out of the return: regret is
    measured on the system's own reward.
    """

    checkpoint_transient = ("_csv",)
    resumed = False

    def __init__(self, env_fn: EnvFactory, baseline: ControllerLike, csv_path: str, verbose: int = 0, outcomes: Outcomes = Outcomes()) -> None:
        super().__init__(verbose)
        self.outcomes = outcomes
        self.env = env_fn()
        self.baseline = baseline
        self.csv_path = csv_path
        self._csv: Optional[Logger] = None
        self.cumulative_regret = 0.0
        self.episodes = 0
        self.env_steps = 0

    def _on_training_start(self) -> None:
        self._csv = csv_logger(self.csv_path, TRAIN_COLUMNS, append=self.resumed)
        if self.resumed:  # mid-episode sums and the counterfactuals flown so far come with the checkpoint
            return
        n = self.training_env.num_envs
        self._ret = np.zeros(n)
        self._len = np.zeros(n, dtype=int)
        self._agent = np.zeros(n, dtype=int)
        self._coll = np.zeros(n, dtype=int)
        space = self.model.action_space
        n_act = self.env.action_space.shape[0]
        self._baseline_policy = baseline_policy(self.baseline, space.low[:n_act].astype(np.float64), space.high[:n_act].astype(np.float64))
        self._counterfactual_cache: dict[str, dict[str, float]] = {}

    def _counterfactual(self, scenario: Optional[dict[str, Any]], rng_state: Optional[dict[str, Any]] = None) -> dict[str, float]:
        """The baseline alone from the episode's start, in the episode's own noise (``rng_state``, the env
        generator's state after the prefix's draw): return, goal and collisions (NaN without a scenario)."""
        if scenario is None:
            return {"return": float("nan"), "goal_reached": float("nan"), "collisions": float("nan")}
        key = repr((scenario, rng_state))
        if key not in self._counterfactual_cache:
            self._counterfactual_cache[key] = episode_outcome(
                self.env, self._baseline_policy, options=scenario, rng_state=rng_state, outcomes=self.outcomes
            )
        return self._counterfactual_cache[key]

    def _on_step(self) -> bool:
        infos = self.locals["infos"]
        dones = self.locals["dones"]
        vec_norm = self.model.get_vec_normalize_env()
        rewards = vec_norm.get_original_reward() if vec_norm is not None else self.locals["rewards"]
        model_acted = getattr(self.model, "last_agent_acted", None)
        for i, info in enumerate(infos):
            acted = info.get("agent_acted")
            if acted is None:
                acted = True if model_acted is None else bool(model_acted[i])
            # The system's own reward: without the lambda penalty, and in float64 where the wrapper gives it.
            self._ret[i] += float(info["env_reward"]) if "env_reward" in info else float(rewards[i])
            self._len[i] += 1
            self._agent[i] += int(acted)
            self._coll[i] += int(bool(info.get(self.outcomes.failure, False)))
            self.env_steps += 1
            if dones[i]:
                self._finish(i, info)
        return True

    def _finish(self, i: int, info: dict[str, Any]) -> None:
        assert self._csv is not None
        ep = info.get("shadow_episode", {})
        prefix_len = int(ep.get("prefix_length", 0))
        ret = float(ep.get("prefix_return", 0.0)) + self._ret[i]
        length = prefix_len + int(self._len[i])
        self.env_steps += prefix_len
        counterfactual = self._counterfactual(ep.get("scenario"), ep.get("rng_state"))
        base = counterfactual["return"]
        regret = base - ret
        if np.isfinite(regret):
            self.cumulative_regret += regret
        self.episodes += 1
        row = {
            "episode": self.episodes,
            "timesteps": self.num_timesteps,
            "env_steps": self.env_steps,
            "return": ret,
            "length": length,
            "goal_reached": int(bool(info.get(self.outcomes.success, False))),
            "collisions": int(self._coll[i]),
            "agent_steps": int(self._agent[i]),
            "agent_share": float(self._agent[i]) / max(1, length),
            "t_train": int(ep.get("t_train", 0)),
            "prefix_length": prefix_len,
            "baseline_return": base,
            "regret": regret,
            "cumulative_regret": self.cumulative_regret,
            "prefix_only_episodes": int(ep.get("prefix_only_episodes", 0)),
            "baseline_goal_reached": counterfactual["goal_reached"],
            "baseline_collisions": counterfactual["collisions"],
        }
        _write_row(self._csv, row, TRAIN_COLUMNS, self.num_timesteps)
        self.logger.record_mean("rollout/agent_share", row["agent_share"])
        self.logger.record("rollout/cumulative_regret", self.cumulative_regret)
        self._ret[i], self._len[i], self._agent[i], self._coll[i] = 0.0, 0, 0, 0

    def _on_training_end(self) -> None:
        if self._csv is not None:
            self._csv.close()
            self._csv = None
        self.env.close()
