"""Notebook 1: the task and its baseline (baseline goal rates, scenario gallery, reward examples, one episode of π^c)."""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np
import pandas as pd

import shadowrl
from shadowrl.evaluation import ScenarioEvaluator, make_test_set
from shadowrl.experiments import registry
from shadowrl.report import analysis, plots
from shadowrl.report.common import DEFAULT_HEATMAP_SCENARIO, reach_avoid_env, tables_dir, unit_policy
from shadowrl.report.models import load_model
from shadowrl.shadow.combined import CombinedPolicy
from shadowrl.tasks.reach_avoid.baseline import go_to_goal


def baseline_goal_rates(figures_dir: str, test_episodes: int = 100, epsilons: Sequence[float] = (0.02, 0.2)) -> pd.DataFrame:
    """pi^b on the default test set for each epsilon (sparse reward), as a table."""
    rows = []
    for eps in epsilons:
        scenarios = make_test_set(reach_avoid_env(eps), test_episodes)
        s = ScenarioEvaluator(reach_avoid_env(eps), scenarios).run(unit_policy()).summary()
        summary = {k: s[k] for k in ("goal_rate", "return_mean", "return_std", "collision_rate")}
        rows.append(
            {"epsilon": eps, "test_episodes": test_episodes, **summary, "obstacle_scenarios": sum(sc["obstacle"] is not None for sc in scenarios)}
        )
    df = pd.DataFrame(rows)
    analysis.write_table(df, "baseline_goal_rates", tables_dir(figures_dir), caption="Go-to-goal baseline on the fixed test set (sparse reward).")
    return df


def scenario_gallery(figures_dir: str, n: int = 8, epsilon: float = 0.02, seed_offset: int = 1_000_000):
    """The first ``n`` test scenarios with the baseline's path: where it gets stuck and why."""
    env = reach_avoid_env(epsilon)()
    scenarios, paths, outcomes = [], [], []
    for i in range(n):
        obs, _ = env.reset(seed=seed_offset + i)
        done, info = False, {}
        while not done:
            obs, r, term, trunc, info = env.step(go_to_goal(obs[None])[0].astype(np.float32))
            done = term or trunc
        scenarios.append(env.unwrapped.get_scenario())
        paths.append(np.array(env.unwrapped._path))
        outcomes.append(
            "baseline reaches goal" if info.get("is_goal_reached") else "baseline stuck at obstacle" if scenarios[-1]["obstacle"] else "no obstacle"
        )
    fig = plots.scenarios_grid(scenarios, paths, outcomes, epsilon, f"Test scenarios 0-{n - 1} with the go-to-goal baseline's path (ε={epsilon:g})")
    return plots.save_figure(fig, "env_scenarios", figures_dir)


def reward_examples(figures_dir: str) -> pd.DataFrame:
    """Both rewards on four hand-picked transitions, computed by the env itself."""
    cases = [
        ("step towards the goal", {"agent": (1.0, 1.0), "goal": (4.0, 5.0), "obstacle": None}, (1.0, 1.0)),
        ("step away from the goal", {"agent": (3.0, 3.0), "goal": (6.0, 3.0), "obstacle": None}, (-1.0, 0.0)),
        ("collision with the obstacle", {"agent": (4.0, 5.0), "goal": (8.0, 5.0), "obstacle": ((5.0, 3.0), (5.0, 7.0))}, (1.0, 0.0)),
        ("step onto the goal", {"agent": (3.5, 5.0), "goal": (4.0, 5.0), "obstacle": None}, (0.5, 0.0)),
    ]
    rows = []
    for name, scenario, action in cases:
        row: dict[str, Any] = {"transition": name, "action": action}
        for reward in ("sparse", "dense"):
            env = shadowrl.ReachAvoidEnv(epsilon=0.2, reward=reward)
            env.reset(options=scenario)
            _, r, term, _, info = env.step(np.array(action, dtype=np.float32))
            row[f"{reward} reward"] = round(r, 3)
        row["collision"] = info["collision"]
        row["terminates"] = term
        rows.append(row)
    df = pd.DataFrame(rows)
    analysis.write_table(df, "reward_examples", tables_dir(figures_dir), caption="Sparse and dense rewards (ε=0.2) for example steps.")
    return df


def combined_episode(
    profile: str, data_dir: str, figures_dir: str, seed: int = 0, scenario: Optional[dict] = None, experiment: str = registry.HEATMAP_EXPERIMENT
):
    """Paper Fig. 1b: one episode of the trained combined agent, chosen and alternative actions."""
    model, config = load_model(profile, experiment, seed, data_dir)
    policy = CombinedPolicy(model)
    scenario = scenario or DEFAULT_HEATMAP_SCENARIO
    env = reach_avoid_env(config.option("epsilon"))()
    obs, _ = env.reset(options=scenario)
    steps, done, info = [], False, {}
    while not done:
        d = policy.decision(obs)
        action = d["agent_action"] if d["agent_acted"] else d["baseline_action"]
        pos = obs[:2].copy()
        obs, r, term, trunc, info = env.step(np.asarray(action, dtype=np.float32))
        steps.append({**{k: d[k] for k in ("agent_action", "baseline_action", "agent_acted")}, "position": pos, "next_position": obs[:2].copy()})
        done = term or trunc
    outcome = "reaches the goal" if info.get("is_goal_reached") else "does not reach the goal"
    share = np.mean([s["agent_acted"] for s in steps])
    title = (
        f"One episode of $\\pi^c$ ({experiment}, seed {seed}): {outcome} in {len(steps)} steps, agent acts in {share:.0%}\n"
        f"{analysis.run_facts(profile, [experiment], data_dir)}"
    )
    return plots.save_figure(plots.episode_arrows(scenario, steps, config.option("epsilon"), title), "fig1b_combined_episode", figures_dir)
