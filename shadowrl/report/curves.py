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


def fig2_agent_only(profile: str, data_dir: str, figures_dir: str):
    exps = list(registry.FIGURES["fig2_agent_only"])
    df = analysis.load_eval(profile, exps, data_dir)
    curves = [(e, "agent", e.replace("agent_only_", "").replace("_eps002", ", ε=0.02").replace("_eps02", ", ε=0.2")) for e in exps]
    fig = plots.learning_curves(
        df,
        curves,
        f"Fig. 2: DDPG without shadow mode ($\\pi^a$): mean (bold), seeds (thin); {analysis.run_facts(profile, exps, data_dir)}",
        metrics=("return_mean", "goal_rate", "final_distance"),
        paper=paper_curves_or_none(data_dir),
        baseline_from=[("agent_only_sparse_eps002", r"$\pi^b$, sparse reward"), ("agent_only_dense_eps002", r"$\pi^b$, dense reward")],
    )
    plots.save_figure(fig, "fig2_agent_only", figures_dir)
    return fig


def fig3_agent_decision(profile: str, data_dir: str, figures_dir: str, variant: Optional[str] = None):
    """Fig. 3 from ``profile``; with ``variant``, from that confirmed agent-decision variant (the ``ad_confirm``
    profile: no agent-only curve there, since its runs are the agent-decision experiments only)."""
    exps = list(registry.FIGURES["fig3_agent_decision"])
    curves = [
        ("agent_decision_dense_eps02", "combined", r"$\pi^c$, dense, ε=0.2"),
        ("agent_decision_sparse_eps002_lam2", "combined", r"$\pi^c_{reg}$, sparse, ε=0.02, λ=2"),
        ("agent_decision_sparse_eps002", "combined", r"$\pi^c$, sparse, ε=0.02, λ=0"),
        ("agent_only_dense_eps02", "agent", r"$\pi^a$ (no shadow mode), dense, ε=0.2"),
    ]
    df, facts, name = _evaluations(profile, exps, data_dir, "fig3_agent_decision", variant)
    fig = plots.learning_curves(
        df,
        [c for c in curves if c[0] in set(df.experiment)],
        f"Fig. 3: control authority by agent: mean (bold), seeds (thin); {facts}",
        metrics=("return_mean", "goal_rate", "agent_share"),
        paper=paper_curves_or_none(data_dir),
        baseline_from=[
            ("agent_decision_dense_eps02", r"$\pi^b$, dense reward (ε=0.2)"),
            ("agent_decision_sparse_eps002", r"$\pi^b$, sparse reward (ε=0.02)"),
        ],
    )
    plots.save_figure(fig, name, figures_dir)
    return fig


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
    exps = list(registry.FIGURES["fig4_q_switch"])
    df = analysis.load_eval(profile, exps, data_dir)
    curves = [
        ("q_switch_sparse_eps002", "combined", r"$\pi^c$ Q switch (our default rule)"),
        ("q_switch_plain_sparse_eps002", "combined", r"$\pi^c$ Q switch (paper's plain rule)"),
        ("agent_only_sparse_eps002", "agent", r"$\pi^a$ (no shadow mode)"),
    ]
    fig = plots.learning_curves(
        df,
        curves,
        f"Fig. 4: control authority by Q-value, sparse ε=0.02: mean (bold), seeds (thin); {analysis.run_facts(profile, exps, data_dir)}",
        metrics=("return_mean", "goal_rate", "agent_share"),
        baseline_from="q_switch_sparse_eps002",
        paper=paper_curves_or_none(data_dir),
    )
    plots.save_figure(fig, "fig4_q_switch", figures_dir)
    tr = analysis.load_train(profile, exps, data_dir)
    share = plots.training_curves(
        tr,
        [
            ("q_switch_sparse_eps002", "Q switch (default rule)"),
            ("q_switch_plain_sparse_eps002", "Q switch (plain rule)"),
            ("agent_decision_sparse_eps002_lam2", "agent decision, λ=2"),
        ],
        "agent_share",
        f"Agent share of training steps, sparse ε=0.02; {analysis.run_facts(profile, exps, data_dir)}",
        share_window=True,
    )
    plots.save_figure(share, "fig4_agent_share_training", figures_dir)
    return fig, share


def regret(profile: str, data_dir: str, figures_dir: str):
    exps = [
        "q_switch_sparse_eps002",
        "q_switch_plain_sparse_eps002",
        "agent_decision_sparse_eps002_lam2",
        "agent_decision_sparse_eps002",
        "agent_decision_dense_eps02",
        "agent_only_sparse_eps002",
        "agent_only_dense_eps02",
    ]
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
