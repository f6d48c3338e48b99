"""Notebooks 2-5 and 7: learning curves beside the paper's (Figs. 2-4, the λ sweep) and the training-time regret."""

from __future__ import annotations

from typing import Optional

import pandas as pd

from shadowrl.experiments import registry
from shadowrl.report import analysis, plots
from shadowrl.report.common import paper_curves_or_none, tables_dir


def _evaluations(profile: str, exps: list[str], data_dir: str, name: str, variant: Optional[str]) -> tuple[pd.DataFrame, str, str]:
    """The evaluations of ``exps`` in ``profile``, their run facts and the figure's ``name``; with ``variant``, those of
    that confirmed agent-decision variant (the ``ad_confirm`` profile: its runs only), the name followed by it."""
    if variant is None:
        return analysis.load_eval(profile, exps, data_dir), analysis.run_facts(profile, exps, data_dir), name
    from shadowrl.report import variant_confirmation

    df, facts = variant_confirmation.variant_eval(data_dir, variant)
    return df, facts, f"{name}_{variant}"


def _learning(
    name: str,
    title: str,
    metrics: tuple[str, ...],
    curves: list,
    baselines: list,
    profile: str,
    data_dir: str,
    figures_dir: str,
    variant: Optional[str] = None,
):
    """The paper's figure ``name`` (its experiments: ``registry.FIGURES[name]``) as learning curves
    (:func:`shadowrl.report.plots.learning_curves`), the curves of experiments without runs left out."""
    df, facts, file_name = _evaluations(profile, list(registry.FIGURES[name]), data_dir, name, variant)
    fig = plots.learning_curves(
        df,
        [c for c in curves if c[0] in set(df.experiment)],
        f"{title}: mean (bold), seeds (thin); {facts}",
        metrics=metrics,
        paper=paper_curves_or_none(data_dir),
        baseline_from=baselines,
    )
    return plots.save_figure(fig, file_name, figures_dir)


def fig2_agent_only(profile: str, data_dir: str, figures_dir: str):
    exps = registry.FIGURES["fig2_agent_only"]
    curves = [(e, "agent", e.replace("agent_only_", "").replace("_eps002", ", ε=0.02").replace("_eps02", ", ε=0.2")) for e in exps]
    baselines = [("agent_only_sparse_eps002", r"$\pi^b$, sparse reward"), ("agent_only_dense_eps002", r"$\pi^b$, dense reward")]
    metrics = ("return_mean", "goal_rate", "final_distance")
    return _learning("fig2_agent_only", "Fig. 2: DDPG without shadow mode ($\\pi^a$)", metrics, curves, baselines, profile, data_dir, figures_dir)


def fig3_agent_decision(profile: str, data_dir: str, figures_dir: str, variant: Optional[str] = None):
    """Fig. 3 from ``profile``; with ``variant``, from that confirmed agent-decision variant (the ``ad_confirm``
    profile: no agent-only curve there, since its runs are the agent-decision experiments only)."""
    curves = [
        ("agent_decision_dense_eps02", "combined", r"$\pi^c$, dense, ε=0.2"),
        ("agent_decision_sparse_eps002_lam2", "combined", r"$\pi^c_{reg}$, sparse, ε=0.02, λ=2"),
        ("agent_decision_sparse_eps002", "combined", r"$\pi^c$, sparse, ε=0.02, λ=0"),
        ("agent_only_dense_eps02", "agent", r"$\pi^a$ (no shadow mode), dense, ε=0.2"),
    ]
    baselines = [
        ("agent_decision_dense_eps02", r"$\pi^b$, dense reward (ε=0.2)"),
        ("agent_decision_sparse_eps002", r"$\pi^b$, sparse reward (ε=0.02)"),
    ]
    metrics = ("return_mean", "goal_rate", "agent_share")
    return _learning("fig3_agent_decision", "Fig. 3: control authority by agent", metrics, curves, baselines, profile, data_dir, figures_dir, variant)


def lambda_sweep(profile: str, data_dir: str, figures_dir: str, variant: Optional[str] = None):
    """The λ sweep from ``profile``; with ``variant``, from that confirmed agent-decision variant (``ad_confirm``)."""
    exps = list(registry.FIGURES["lambda_sweep"])
    df, facts, name = _evaluations(profile, exps, data_dir, "lambda_sweep", variant)
    table = analysis.lambda_sweep_table(df[df.experiment.isin(exps)])
    fig = plots.lambda_sweep(table, f"Regularisation sweep, agent decision, sparse ε=0.02 (final, mean ± std); {facts}")
    plots.save_figure(fig, name, figures_dir)
    analysis.write_table(table.round(3), name, tables_dir(figures_dir), caption=f"Final pi^c against lambda; {facts}.")
    return fig, table


def fig4_q_switch(profile: str, data_dir: str, figures_dir: str):
    """Fig. 4, and the agent share of training steps of both Q switches beside the agent decision's."""
    curves = [
        ("q_switch_sparse_eps002", "combined", r"$\pi^c$ Q switch (our default rule)"),
        ("q_switch_plain_sparse_eps002", "combined", r"$\pi^c$ Q switch (paper's plain rule)"),
        ("agent_only_sparse_eps002", "agent", r"$\pi^a$ (no shadow mode)"),
    ]
    baselines = [("q_switch_sparse_eps002", r"$\pi^b$ (baseline)")]
    title = "Fig. 4: control authority by Q-value, sparse ε=0.02"
    fig = _learning("fig4_q_switch", title, ("return_mean", "goal_rate", "agent_share"), curves, baselines, profile, data_dir, figures_dir)
    exps = list(registry.FIGURES["fig4_q_switch"])
    share = plots.training_curves(
        analysis.load_train(profile, exps, data_dir),
        [
            ("q_switch_sparse_eps002", "Q switch (default rule)"),
            ("q_switch_plain_sparse_eps002", "Q switch (plain rule)"),
            ("agent_decision_sparse_eps002_lam2", "agent decision, λ=2"),
        ],
        "agent_share",
        f"Agent share of training steps, sparse ε=0.02; {analysis.run_facts(profile, exps, data_dir)}",
        share_window=True,
    )
    return fig, plots.save_figure(share, "fig4_agent_share_training", figures_dir)


def regret(profile: str, data_dir: str, figures_dir: str):
    """The training-time regret of the experiments of ``registry.FIGURES["regret"]``, as curves and a table of its final values."""
    exps = list(registry.FIGURES["regret"])
    tr = analysis.load_train(profile, exps, data_dir)
    fig = plots.training_curves(
        tr,
        [(e, e) for e in exps],
        "cumulative_regret",
        f"Training-time regret against the baseline on the same scenarios; {analysis.run_facts(profile, exps, data_dir)}",
    )
    plots.save_figure(fig, "regret", figures_dir)
    final = tr.sort_values("episode").groupby(["experiment", "seed"]).tail(1)
    table = (
        final.groupby("experiment")
        .agg(
            cumulative_regret_mean=("cumulative_regret", "mean"),
            cumulative_regret_std=("cumulative_regret", "std"),
            episodes_mean=("episode", "mean"),
            seeds=("seed", "nunique"),
        )
        .reset_index()
        .round(1)
    )
    analysis.write_table(table, "regret", tables_dir(figures_dir), caption="Cumulative regret at the end of training (reward lost vs. baseline).")
    return fig, table
