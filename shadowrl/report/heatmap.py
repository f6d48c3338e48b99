"""Notebook 6: the Q switch's decision map (paper Fig. 5) and its statistics, stored as evaluations of the saved models."""

from __future__ import annotations

from typing import Any, Callable, Optional

import numpy as np
import pandas as pd

from shadowrl.evaluation import make_test_set
from shadowrl.experiments import profiles, registry
from shadowrl.report import analysis, plots
from shadowrl.report import paper as paper_curves
from shadowrl.report.common import DEFAULT_HEATMAP_SCENARIO, PAPER_FIG5_SCENARIO, reach_avoid_env, tables_dir
from shadowrl.report.models import load_model, stored_evaluation
from shadowrl.report.paths import template
from shadowrl.shadow.combined import CombinedPolicy
from shadowrl.tasks.reach_avoid.baseline import go_to_goal
from shadowrl.tasks.reach_avoid.decision_map import SAME_ACTION_TOL, baseline_blocked, decision_grid

HEATMAP_GRID = 81
"""Grid points per axis of the decision map; notebooks 06 and 08 share it so their numbers agree."""


def _decision_grid(profile: str, data_dir: str, seed: int, scenario: Optional[dict], grid_size: int):
    config = profiles.load(profile).config(registry.HEATMAP_EXPERIMENT)
    model = load_model(profile, registry.HEATMAP_EXPERIMENT, seed, data_dir)[0]
    return decision_grid(CombinedPolicy(model), scenario or DEFAULT_HEATMAP_SCENARIO, config.option("epsilon"), n=grid_size)


def _per_seed(
    profile: str, experiment: str, data_dir: str, kind: str, arguments: dict[str, Any], compute: Callable[[int], dict]
) -> list[tuple[int, dict[str, Any]]]:
    """Each seed's evaluation ``kind`` of its saved model, ``compute(seed)`` once and stored after
    (:func:`shadowrl.report.models.stored_evaluation`)."""
    seeds = profiles.load(profile).config(experiment).seeds
    return [(seed, stored_evaluation(profile, experiment, seed, data_dir, kind, arguments, lambda seed=seed: compute(seed))) for seed in seeds]


def heatmap_stats(profile: str, data_dir: str, scenario: Optional[dict] = None, grid_size: int = HEATMAP_GRID) -> pd.DataFrame:
    """Decision-map statistics per seed on one scenario (as in ``fig5_heatmap``)."""
    arguments = {"scenario": scenario or DEFAULT_HEATMAP_SCENARIO, "grid_size": int(grid_size), "same_action_tol": SAME_ACTION_TOL}

    def compute(seed: int) -> dict[str, float]:
        return _decision_grid(profile, data_dir, seed, scenario, grid_size).stats()

    rows = _per_seed(profile, registry.HEATMAP_EXPERIMENT, data_dir, "decision_map_scenario", arguments, compute)
    return pd.DataFrame([{"seed": seed, **{k: float(row[k]) for k in GRID_STATS}} for seed, row in rows])


GRID_STATS = (
    "agent_share_blocked",
    "agent_share_free",
    "blocked_fraction",
    "same_action_fraction",
    "same_action_max_abs_dq",
    "ratio_reading_agrees",
    "q_baseline_negative",
)
"""The columns of :meth:`DecisionGrid.stats`, in the table's order."""


HEATMAP_SCENARIOS = 5
"""Scenarios the heatmap claim is judged over: the first test scenarios in which the baseline gets stuck."""


def blocked_test_scenarios(epsilon: float, n: int = HEATMAP_SCENARIOS, seed_offset: int = 1_000_000, search: int = 100) -> list[dict]:
    """The first ``n`` test scenarios whose obstacle stops the baseline from its start position."""
    out = []
    for sc in make_test_set(reach_avoid_env(epsilon), search, seed_offset=seed_offset):
        if sc["obstacle"] is None:
            continue
        if baseline_blocked(sc, np.array([sc["agent"]]), go_to_goal, epsilon)[0]:
            out.append(sc)
        if len(out) == n:
            break
    return out


def heatmap_seed_stats(
    profile: str, data_dir: str, n_scenarios: int = HEATMAP_SCENARIOS, grid_size: int = 41, experiment: str = registry.HEATMAP_EXPERIMENT
) -> pd.DataFrame:
    """Per seed, the decision map's agent share where the baseline is stuck and elsewhere, averaged over
    ``n_scenarios`` test scenarios in which the baseline gets stuck (not one picked scenario)."""
    config = profiles.load(profile).config(experiment)
    epsilon = config.option("epsilon")

    def compute(seed: int) -> dict[str, Any]:
        scenarios = blocked_test_scenarios(epsilon, n_scenarios, seed_offset=config.test_seed_offset)
        policy = CombinedPolicy(load_model(profile, experiment, seed, data_dir)[0])
        st = pd.DataFrame([decision_grid(policy, sc, epsilon, n=grid_size).stats() for sc in scenarios])
        return {"agent_share_blocked": st.agent_share_blocked.mean(), "agent_share_free": st.agent_share_free.mean(), "scenarios": len(scenarios)}

    rows = []
    arguments = {"n_scenarios": int(n_scenarios), "grid_size": int(grid_size), "same_action_tol": SAME_ACTION_TOL}
    for seed, row in _per_seed(profile, experiment, data_dir, "decision_map", arguments, compute):
        blocked, free = float(row["agent_share_blocked"]), float(row["agent_share_free"])
        rows.append(
            {"seed": seed, "agent_share_blocked": blocked, "agent_share_free": free, "margin": blocked - free, "scenarios": int(row["scenarios"])}
        )
    return pd.DataFrame(rows)


def fig5_heatmap(profile: str, data_dir: str, figures_dir: str, seed: int = 0, scenario: Optional[dict] = None, grid_size: int = HEATMAP_GRID):
    """Decision heatmap of the Q-switch model of ``seed``; also returns stats over all seeds."""
    exp = registry.HEATMAP_EXPERIMENT
    config = profiles.load(profile).config(exp)
    if seed not in config.seeds:
        raise ValueError(f"notebook parameter 'seed' must be one of {list(config.seeds)}, got {seed!r}")
    stats = heatmap_stats(profile, data_dir, scenario, grid_size)
    fig = plots.decision_heatmap(
        _decision_grid(profile, data_dir, seed, scenario, grid_size),
        config.option("epsilon"),
        f"Fig. 5: Q-switch decision over agent positions ({exp}, seed {seed}); {analysis.run_facts(profile, [exp], data_dir)}",
    )
    analysis.write_table(
        stats.round(3),
        "heatmap_stats",
        tables_dir(figures_dir),
        caption=f"Decision map statistics per seed ({grid_size}×{grid_size} grid); the agent shares leave out the positions where both actions agree within {SAME_ACTION_TOL:g} (same_action_fraction).",
    )
    return plots.save_figure(fig, "fig5_decision_heatmap", figures_dir), stats


def ratio_reading_sentence(stats: pd.DataFrame) -> str:
    """A generated sentence on the paper's ratio reading of Fig. 5 against the switch's real rule, per seed (its text:
    ``templates/ratio_reading.md``)."""
    agree = ", ".join(f"{v:.0%}" for v in stats.ratio_reading_agrees)
    neg = ", ".join(f"{v:.0%}" for v in stats.q_baseline_negative)
    return template("ratio_reading").rstrip("\n").format(negative=neg, seeds=", ".join(map(str, stats.seed)), agrees=agree)


def fig5_beside_paper(profile: str, data_dir: str, figures_dir: str, seed: int = 0, grid_size: int = HEATMAP_GRID):
    """The paper's Fig. 5 beside our Q-switch ratio map of ``seed`` on the paper's layout (``PAPER_FIG5_SCENARIO``)."""
    exp = registry.HEATMAP_EXPERIMENT
    epsilon = profiles.load(profile).config(exp).option("epsilon")
    grid = _decision_grid(profile, data_dir, seed, PAPER_FIG5_SCENARIO, grid_size)
    title = f"Fig. 5 beside ours ({exp}, seed {seed}); {analysis.run_facts(profile, [exp], data_dir)}"
    return plots.save_figure(plots.beside_paper(grid, epsilon, paper_curves.fig5_image(data_dir), title), "fig5_beside_paper", figures_dir)
