"""How far agent decision goes towards "over 90 % baseline steps": π^c against the deployment threshold η (issue 25).

The paper says π^c beats π^b while using the baseline in over 90 % of steps. For agent decision, the share of
agent steps at deployment is set by the threshold η on ``a_decision``: raising η after training hands fewer
steps to the agent. This evaluates saved models of the library's agent-decision form on the two experiments
the paper plots in Fig. 3 (profile ``ad_confirm``, held-out seeds 5-9 and test set) at a grid of η, evaluation
only, no retraining, and says at which η the mean agent share falls under 10 % and what goal rate π^c keeps
there. Each number is a stored evaluation beside the model (:func:`shadowrl.report.models.stored_evaluation`).

On a fixed set of states a raised η hands the agent a subset of them; the test-set agent share need not fall
with every step of η, because a changed decision changes where the closed loop goes next.
"""

from __future__ import annotations

from functools import partial
from typing import Any, Optional, Sequence

import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis
from shadowrl.report.common import tables_dir
from shadowrl.report.confirmation import EVALUATED, evaluated
from shadowrl.report.models import evaluate_combined, stored_evaluation
from shadowrl.report.paths import sentences
from shadowrl.report.screening import RANKED
from shadowrl.report.study import waiting
from shadowrl.shadow.combined import CombinedPolicy

PROFILE = "ad_confirm"
VARIANT = "twin_min_invert_linear"
"""AgentDecisionDDPG's form in ``ad_confirm``; the trade-off is drawn for the form the library makes its default."""
ETAS = (0.5, 0.6, 0.7, 0.8, 0.9, 0.95, 0.99)
SHARE_TARGET = 0.1
"""The paper's "over 90 % baseline steps": a mean agent share under this."""


def tradeoff(data_dir: str, etas: Sequence[float] = ETAS, variant: str = VARIANT) -> pd.DataFrame:
    """One row per (experiment, seed, η) for every saved model of the Fig. 3 experiments; empty without the runs in ``data_dir``."""
    prof = profiles.load(PROFILE)
    rows = []
    for name, seed, _ in analysis.done_runs(prof, data_dir, [f"{e}{profiles.VARIANT_SEP}{variant}" for e in RANKED]):
        for eta in etas:
            row = stored_evaluation(prof, name, seed, data_dir, "eta_tradeoff", {"eta": float(eta)}, partial(_evaluate, name, seed, data_dir, eta))
            rows.append({"experiment": prof.split(name)[0], "seed": seed, "eta": float(eta), **{k: float(row[k]) for k in EVALUATED}})
    return pd.DataFrame(rows)


def _evaluate(name: str, seed: int, data_dir: str, eta: float) -> dict[str, Any]:
    config = profiles.load(PROFILE).config(name)
    _, c, b = evaluate_combined(PROFILE, name, seed, data_dir, config.test_seed_offset, lambda model: CombinedPolicy(model, eta=float(eta)))
    return evaluated(c, b)


def summary(table: pd.DataFrame, data_dir: str) -> str:
    """Per experiment: the lowest η whose mean agent share is under 10 %, the goal rate π^c keeps there, and π^b's
    (without the runs in ``data_dir``, their progress line)."""
    if table.empty:
        return waiting(data_dir, PROFILE)
    parts = []
    for experiment, g in table.groupby("experiment", sort=False):
        mean = g.groupby("eta")[["goal_rate", "agent_share", "baseline_goal_rate"]].mean().reset_index()
        first = mean[mean.agent_share < SHARE_TARGET].iloc[0]  # some η does, in both experiments of the closed study
        per_seed = g[g.eta == first.eta]
        above = int((per_seed.goal_rate > per_seed.baseline_goal_rate).sum())
        fields = {**first, "baseline_goal_rate": float(mean.baseline_goal_rate.iloc[0])}
        parts.append(sentences("eta_tradeoff")["experiment"].format(**fields, experiment=experiment, above=above, seeds=len(per_seed)))
    return "; ".join(parts) + "."


def figure(table: pd.DataFrame, figures_dir: Optional[str]):
    """:func:`shadowrl.report.plots.eta_tradeoff` of ``table``, saved as ``figures_dir/eta_tradeoff.*`` (REPRODUCTION.md's
    writer does), or only returned with ``figures_dir=None`` (notebook 09 shows it: two notebooks running side by side
    never write one file)."""
    import matplotlib.pyplot as plt

    from shadowrl.report import plots

    title = f"Agent decision ({VARIANT}): η from {min(table.eta):g} to {max(table.eta):g} at deployment,\nno retraining"
    fig = plots.eta_tradeoff(table, title, SHARE_TARGET)
    if figures_dir is None:
        plt.close(fig)  # shown once, as the returned object (as save_figure does)
        return fig
    return plots.save_figure(fig, "eta_tradeoff", figures_dir)


def section(data_dir: str, figures_dir: str) -> str:
    """The agent-decision study's paragraph on the trade-off (issue 25), with ``tables/eta_tradeoff`` and the η figure
    written (notebook 09, which computes them, writes the study's file)."""
    table = tradeoff(data_dir)
    text = sentences("eta_tradeoff")["section"].format(summary=summary(table, data_dir))
    if table.empty:
        return text
    mean = table.groupby(["experiment", "eta"])[["goal_rate", "agent_share", "baseline_goal_rate"]].mean().round(3).reset_index()
    seeds = "; ".join(f"{e}: seeds {', '.join(str(v) for v in sorted(g.seed.unique()))}" for e, g in table.groupby("experiment", sort=False))
    analysis.write_table(
        mean, "eta_tradeoff", tables_dir(figures_dir), caption=f"π^c against the deployment threshold η (mean over the saved models: {seeds})."
    )
    figure(table, figures_dir)
    return text + "\n\n" + mean.to_markdown(index=False) + "\n\nPer seed: `figures/eta_tradeoff.png`."
