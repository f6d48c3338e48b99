"""Figures: seaborn-styled, titled with their profile and seeds, saved as PDF and PNG. They share their scaffolding
(:func:`_figure`, :func:`_seed_lines`, :func:`_mean_band`, :func:`_legend_below`, ...), each helper making the same
calls in the same order wherever it is used, so a figure's bytes depend on what it draws, not on which function drew it."""

from __future__ import annotations

import os
from typing import Any, Collection, Optional, Sequence

# No matplotlib.use() here: in a Jupyter kernel it would replace the inline backend, and every figure a notebook
# returns would show as "<Figure size ...>" text. Without a display, matplotlib falls back to Agg by itself.
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns
from matplotlib.colors import ListedColormap, TwoSlopeNorm
from matplotlib.lines import Line2D
from matplotlib.patches import Circle
from matplotlib.ticker import FuncFormatter, MaxNLocator

from shadowrl.report import analysis
from shadowrl.tasks.reach_avoid.decision_map import DecisionGrid
from shadowrl.tasks.reach_avoid.env import draw_scenario

POLICY_LABEL = {"agent": r"$\pi^a$", "baseline": r"$\pi^b$", "combined": r"$\pi^c$"}
METRIC_LABEL = {
    "return_mean": "test return",
    "goal_rate": "goal-reaching rate",
    "agent_share": "agent share of steps",
    "cumulative_regret": "cumulative regret vs. baseline",
    "final_distance": "final distance to goal",
}


def style() -> None:
    sns.set_theme(context="notebook", style="whitegrid", palette="colorblind")


def _thousands(x: float, spec: str = "g") -> str:
    """A tick label in thousands ("20k"; zero as "0"), so long numbers never run into each other."""
    return f"{x / 1000:{spec}}k" if x else "0"


def steps_axis(ax: plt.Axes, label: Optional[str] = "training steps") -> None:
    """Training steps in thousands, so tick labels never run into each other (``label=None`` keeps the axis's own)."""
    ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: _thousands(x)))
    if label is not None:
        ax.set_xlabel(label)


def save_figure(fig: plt.Figure, name: str, figures_dir: str) -> plt.Figure:
    """Save ``fig`` as ``figures_dir/name.pdf`` and ``.png`` and close it, so that a notebook shows it once (as the
    figure returned here, for a figure function to return), not again from the inline backend."""
    os.makedirs(figures_dir, exist_ok=True)
    for ext in ("pdf", "png"):
        # No creation date in the PDF, so regenerating an unchanged figure leaves the file unchanged.
        metadata = {"CreationDate": None} if ext == "pdf" else None
        fig.savefig(os.path.join(figures_dir, f"{name}.{ext}"), bbox_inches="tight", dpi=150, metadata=metadata)
    plt.close(fig)
    return fig


def titled(fig: plt.Figure, title: str, ax: Optional[plt.Axes] = None, fontsize: int = 11, rect: Optional[tuple] = None) -> plt.Figure:
    """``title`` over the figure (over ``ax`` at 10 pt, for a figure of one panel), the panels then laid out tight
    (within ``rect`` where a legend below needs room)."""
    if ax is None:
        fig.suptitle(title, fontsize=fontsize)
    else:
        ax.set_title(title, fontsize=10)
    fig.tight_layout(rect=rect)
    return fig


def _legend_below(
    fig: plt.Figure, handles: list, labels: list[str], title: str, ncol: int, bottom: float = 0.0, per_row: float = 0.0, **legend: Any
) -> plt.Figure:
    """The figure's legend under its panels, ``ncol`` entries to a row, and its title: the panels keep ``bottom`` plus
    ``per_row`` for each row of the legend free of the figure's height. ``legend``: ``bbox_to_anchor``, ``fontsize``."""
    fig.legend(handles, labels, loc="lower center", ncol=ncol, frameon=False, **legend)
    return titled(fig, title, rect=(0, bottom + per_row * -(-len(labels) // ncol), 1, 1))


def _shared_legend(fig: plt.Figure, axes: Sequence[plt.Axes], title: str) -> plt.Figure:
    """One legend right of the panels, with every label of every panel once, and the title."""
    seen: dict[str, Any] = {}
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    axes[-1].legend(list(seen.values()), list(seen), fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    return titled(fig, title)


def _figure(nrows: int, ncols: int, figsize: tuple[float, float], white: bool = False, **subplots: Any) -> tuple[plt.Figure, np.ndarray]:
    """A new figure in the package's style (``white``: no grid lines, for maps), its panels always a 2-D array."""
    style()
    if white:
        sns.set_style("white")
    return plt.subplots(nrows, ncols, figsize=figsize, squeeze=False, **subplots)


def _grid(n: int, ncols: int, width: float, height: float, extra_height: float = 0.0, **figure: Any) -> tuple[plt.Figure, np.ndarray]:
    """:func:`_figure` with panels for ``n`` plots, at most ``ncols`` to a row, each ``width`` × ``height`` inches, and
    ``extra_height`` for the title and legend; the panels past ``n`` are the caller's to hide."""
    ncols = max(1, min(ncols, n))
    nrows = max(1, -(-n // ncols))
    return _figure(nrows, ncols, (width * ncols, height * nrows + extra_height), **figure)


def _seed_lines(
    ax: plt.Axes, rows: pd.DataFrame, y: str, *fmt: str, label: Optional[str] = None, seed_label: Optional[str] = None, **line: Any
) -> None:
    """One line of ``y`` over training per seed of ``rows``, in seed order. ``label`` names the first line only (one
    legend entry for them all), ``seed_label`` every line, followed by its seed."""
    for i, (seed, g) in enumerate(rows.groupby("seed")):
        g = g.sort_values("timesteps")
        name = f"{seed_label}{seed}" if seed_label is not None else (label if i == 0 else None)
        ax.plot(g.timesteps, g[y], *fmt, label=name, **line)


def _mean_band(ax: plt.Axes, curve: pd.DataFrame, band_alpha: float, **line: Any) -> None:
    """A curve's mean over seeds (:func:`shadowrl.report.analysis.curve`) as a line, its ± std as a band of its colour."""
    ax.plot(curve.timesteps, curve["mean"], **line)
    ax.fill_between(curve.timesteps, curve["mean"] - curve["std"], curve["mean"] + curve["std"], color=line["color"], alpha=band_alpha)


PAPER_PANEL = {"return_mean": "return", "goal_rate": "goal_rate"}
"""Our metric -> the panel of the paper's figures that plots it."""


def _paper_curve(curves: pd.DataFrame, experiment: str, policy: str, panel: str) -> pd.DataFrame:
    """The paper's curve of ``policy`` in ``experiment`` on ``panel``, from the first of its figures that plots it."""
    c = curves[(curves.experiment == experiment) & (curves.policy == policy) & (curves.panel == panel)]
    return c[c.figure == sorted(c.figure)[0]].sort_values("step") if len(c) else c


def learning_curves(
    eval_df: pd.DataFrame,
    curves: Sequence[tuple[str, str, str]],
    title: str,
    metrics: Sequence[str] = ("return_mean", "goal_rate"),
    baseline_from: Sequence[tuple[str, str]] = (),
    paper: Optional[pd.DataFrame] = None,
) -> plt.Figure:
    """One panel per metric; each curve ``(experiment, policy, label)`` is its mean over seeds (bold), every seed thin
    (a split between seeds shows instead of hiding in a band) and a faint ± std band. ``baseline_from``: π^b dashed,
    one ``(experiment, label)`` per reward the curves use, so each curve has π^b under its own reward. ``paper``
    (:func:`shadowrl.report.paper.load_curves`) adds the paper's curve of each (experiment, policy) it plots, dotted
    with crosses, up to a little past our budget, and a diamond at the right edge where it ends (7.8·10⁵ steps)."""
    fig, axes = _grid(len(metrics), len(metrics), 5.2, 3.9)
    colors = sns.color_palette("colorblind", len(curves))
    our_end = float(eval_df.timesteps.max()) if len(eval_df) else 1.0
    paper_edge = 1.4 * our_end  # where the paper's last evaluation is marked, past a separator
    for ax, metric in zip(axes[0], metrics):
        with_paper = paper is not None and metric in PAPER_PANEL
        for (exp, pol, label), color in zip(curves, colors):
            _seed_lines(ax, eval_df[(eval_df.experiment == exp) & (eval_df.policy == pol)], metric, color=color, linewidth=0.7, alpha=0.45)
            _mean_band(ax, analysis.curve(eval_df, exp, pol, metric), 0.08, marker="o", markersize=3, color=color, linewidth=2.0, label=label)
            if with_paper and not (pc := _paper_curve(paper, exp, pol, PAPER_PANEL[metric])).empty:
                near = pc[pc.step <= 1.25 * our_end]
                paper_line = {"color": color, "markersize": 5, "capsize": 2}
                ax.errorbar(
                    near.step, near["mean"], yerr=near["error"], linestyle=":", marker="x", linewidth=1.2, label=f"{label} (paper)", **paper_line
                )
                last = pc.iloc[-1]
                ax.errorbar([paper_edge], [last["mean"]], yerr=[last["error"]], marker="D", **paper_line)
        for (exp, label), dash in zip(baseline_from, ("--", "-.", ":")):
            c = analysis.curve(eval_df, exp, "baseline", metric)
            ax.plot(c.timesteps, c["mean"], dash, color="black", linewidth=1.2, label=label)
        steps_axis(ax)
        if with_paper:
            ax.axvline(our_end * 1.31, color="grey", linewidth=0.6)
            ax.text(paper_edge, 1.0, "paper\nend", transform=ax.get_xaxis_transform(), ha="center", va="top", fontsize=7, color="grey")
            # our steps up to the separator, then one tick for the paper's last evaluation
            ticks = [t for t in ax.get_xticks() if 0 <= t <= 1.15 * our_end]
            ax.set_xticks(ticks + [paper_edge])
            ax.set_xticklabels([_thousands(t) for t in ticks] + [_thousands(int(paper.step.max()))])
            ax.set_xlim(-0.04 * paper_edge, 1.05 * paper_edge)
        ax.set_ylabel(METRIC_LABEL.get(metric, metric))
        if metric in ("goal_rate", "agent_share"):
            ax.set_ylim(-0.05, 1.05)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if paper is not None:
        handles.append(Line2D([], [], color="grey", marker="D", linestyle="none"))
        labels.append("paper's last evaluation (7.8·10⁵ steps)")
    return _legend_below(fig, handles, labels, title, min(3, len(labels)), bottom=0.03, per_row=0.06, bbox_to_anchor=(0.5, -0.02), fontsize=9)


def training_curves(
    train_df: pd.DataFrame, experiments: Sequence[tuple[str, str]], column: str, title: str, share_window: bool = False
) -> plt.Figure:
    """A training-time quantity (e.g. cumulative regret, agent share) per experiment, mean ± std."""
    fig, [[ax]] = _figure(1, 1, (9.0, 4.2))
    for (exp, label), color in zip(experiments, sns.color_palette("colorblind", len(experiments))):
        c = analysis.rolling_share(train_df, exp) if share_window else analysis.training_curve(train_df, exp, column)
        _mean_band(ax, c, 0.2, color=color, label=label)
    steps_axis(ax)
    ax.set_ylabel(METRIC_LABEL.get(column, column) + (" (training, windowed)" if share_window else ""))
    if column == "cumulative_regret":
        ax.axhline(0.0, color="black", linewidth=0.8)
    if share_window:
        ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    return titled(fig, title, ax=ax)


def lambda_sweep(table: pd.DataFrame, title: str) -> plt.Figure:
    """Final return, goal rate and agent share of pi^c against lambda, error bars = std over seeds."""
    fig, axes = _figure(1, 3, (13, 3.6))
    for ax, metric in zip(axes[0], ("return_mean", "goal_rate", "agent_share")):
        ax.errorbar(table["lambda"], table[f"{metric}_mean"], yerr=table[f"{metric}_std"], marker="o", capsize=4)
        ax.set_xlabel(r"regularisation strength $\lambda$")
        ax.set_ylabel(METRIC_LABEL[metric] + r" of $\pi^c$")
        if metric != "return_mean":
            ax.set_ylim(-0.05, 1.05)
    return titled(fig, title)


def _decorate_scenario(ax: plt.Axes, scenario: dict[str, Any], epsilon: float) -> None:
    if scenario.get("obstacle") is not None:
        (x1, y1), (x2, y2) = scenario["obstacle"]
        ax.plot([x1, x2], [y1, y2], color="red", linewidth=4, solid_capstyle="round", label="obstacle")
    gx, gy = scenario["goal"]
    ax.add_patch(Circle((gx, gy), 0.3, fill=False, color="green", linewidth=2))
    ax.add_patch(Circle((gx, gy), epsilon, fill=True, color="green"))
    ax.plot([gx], [gy], "o", color="green", markersize=6, label=rf"goal ($\epsilon$={epsilon:g}; circle for visibility)")


def _map(fig: plt.Figure, ax: plt.Axes, grid: DecisionGrid, values: np.ndarray, title: str, colorbar: dict[str, Any], **image: Any) -> Any:
    """``values`` over the grid's positions under ``title``, its colour bar (``colorbar``: its options) beside it."""
    im = ax.imshow(values, origin="lower", extent=(grid.xs[0], grid.xs[-1], grid.ys[0], grid.ys[-1]), **image)
    ax.set_title(title)
    return fig.colorbar(im, ax=ax, fraction=0.046, **colorbar)


def decision_heatmap(grid: DecisionGrid, epsilon: float, title: str) -> plt.Figure:
    """Three panels: the paper's ratio, the difference the switch compares, and who acts."""
    fig, [axes] = _figure(1, 3, (16, 5.0), white=True)
    # Colour range around 1 from the data (98th percentile of |ratio - 1|, at most 1), so small ratios show.
    spread = float(np.clip(np.nanpercentile(np.abs(grid.ratio - 1.0), 98), 1e-3, 1.0))
    ratio, norm = np.clip(grid.ratio, 1.0 - spread, 1.0 + spread), TwoSlopeNorm(vcenter=1.0, vmin=1.0 - spread, vmax=1.0 + spread)
    ratio_bar = {"label": rf"$Q(s,a^a)/Q(s,a^b)$ (clipped to 1 ± {spread:.2g})"}
    _map(fig, axes[0], grid, ratio, "paper's criterion: ratio", ratio_bar, cmap="RdBu_r", norm=norm)
    lim = float(np.nanpercentile(np.abs(grid.difference), 98)) or 1.0
    title_1, norm = f"difference (switch: agent if > margin {grid.margin:g})", TwoSlopeNorm(vcenter=0.0, vmin=-lim, vmax=lim)
    _map(fig, axes[1], grid, grid.difference, title_1, {"label": r"$Q(s,a^a)-Q(s,a^b)$"}, cmap="RdBu_r", norm=norm)
    # 0 baseline, 1 agent, 2 the same action either way (who acts is rounding noise there)
    who = np.where(grid.same_action, 2.0, grid.agent_acts.astype(float))
    colours = ListedColormap(["#d9d9d9", "#e66101", "#ffffff"])
    cbar = _map(fig, axes[2], grid, who, "who acts (dashed: baseline gets stuck inside)", {"ticks": [1 / 3, 1, 5 / 3]}, cmap=colours, vmin=0, vmax=2)
    cbar.ax.set_yticklabels(["baseline", "agent", "same action"])
    axes[2].contour(grid.xs, grid.ys, grid.baseline_blocked.astype(float), levels=[0.5], colors="black", linestyles="--", linewidths=1.2)
    for ax in axes:
        _decorate_scenario(ax, grid.scenario, epsilon)
        ax.set(xlabel="agent x", ylabel="agent y", xlim=(0, 10), ylim=(0, 10))
    handles, labels = axes[0].get_legend_handles_labels()
    return _legend_below(fig, handles, labels, title, 2, bottom=0.06)


def scenarios_grid(
    scenarios: Sequence[dict[str, Any]], paths: Sequence[np.ndarray], outcomes: Sequence[str], epsilon: float, title: str
) -> plt.Figure:
    """Small multiples of scenarios with the baseline's path and its outcome."""
    fig, axes = _grid(len(scenarios), 4, 3.2, 3.3, white=True)
    for ax, sc, path, outcome in zip(axes.ravel(), scenarios, paths, outcomes):
        draw_scenario(ax, sc, epsilon=epsilon, path=path)
        ax.set_title(outcome, fontsize=9)
    for ax in axes.ravel()[len(scenarios) :]:
        ax.axis("off")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    return _legend_below(fig, handles, labels, title, 3, bottom=0.05)


def episode_arrows(scenario: dict[str, Any], steps: Sequence[dict[str, Any]], epsilon: float, title: str) -> plt.Figure:
    """Paper Fig. 1b: one episode of pi^c; executed actions solid, the alternatives dashed, colour = who acted."""
    fig, [[ax]] = _figure(1, 1, (6, 6), white=True)
    _decorate_scenario(ax, scenario, epsilon)
    colors = {"agent": "#e66101", "baseline": "#5e3c99"}
    for st in steps:
        x, y = st["position"]
        who, other_who = ("agent", "baseline") if st["agent_acted"] else ("baseline", "agent")
        chosen, other = st[f"{who}_action"], st[f"{other_who}_action"]
        ax.annotate(
            "",
            xy=(x + other[0], y + other[1]),
            xytext=(x, y),
            arrowprops={"arrowstyle": "->", "linestyle": "--", "color": colors[other_who], "alpha": 0.6, "linewidth": 1.0},
        )
        ax.annotate("", xy=(x + chosen[0], y + chosen[1]), xytext=(x, y), arrowprops={"arrowstyle": "-|>", "color": colors[who], "linewidth": 1.8})
    pos = np.array([s["position"] for s in steps] + [steps[-1]["next_position"]])  # an episode has a step at least
    ax.plot(pos[:, 0], pos[:, 1], "o", color="black", markersize=3)
    ax.plot([pos[0, 0]], [pos[0, 1]], "s", color="black", markersize=7, label="start")
    for who, color in colors.items():
        ax.plot([], [], "-", color=color, linewidth=2, label=f"{who}'s action, ran")
        ax.plot([], [], "--", color=color, linewidth=1, label=f"{who}'s proposal, not run")
    ax.set(xlim=(0, 10), ylim=(0, 10), aspect="equal", xlabel="x", ylabel="y")
    ax.legend(fontsize=8, loc="upper left")
    return titled(fig, title, ax=ax)


def bar_summary(summary: pd.DataFrame, metric: str, title: str) -> plt.Figure:
    """Final ``metric`` per experiment and policy, mean ± std over seeds."""
    fig, [[ax]] = _figure(1, 1, (10, 0.45 * summary.experiment.nunique() + 1.5))
    exps = list(dict.fromkeys(summary.experiment))
    pols = [p for p in ("agent", "baseline", "combined") if p in set(summary.policy)]
    h = 0.8 / len(pols)
    for k, (pol, color) in enumerate(zip(pols, sns.color_palette("colorblind", len(pols)))):
        d = summary[summary.policy == pol].set_index("experiment").reindex(exps)
        ax.barh(np.arange(len(exps)) + k * h, d[f"{metric}_mean"], height=h, xerr=d[f"{metric}_std"], color=color, label=POLICY_LABEL[pol], capsize=2)
    ax.set_yticks(np.arange(len(exps)) + 0.4 - h / 2)
    ax.set_yticklabels(exps, fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel(METRIC_LABEL.get(metric, metric) + " (final)")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)  # outside: bars can reach 1.0
    return titled(fig, title, ax=ax)


def margin_tradeoff(tradeoff: pd.DataFrame, title: str, share_target: float = 0.1) -> plt.Figure:
    """π^c's goal rate against its agent share as the decision margin grows: a thin line per seed, the mean bold and
    labelled with the margins; π^b's goal rate dashed, the paper's "over 90 % baseline steps" shaded."""
    fig, [[ax]] = _figure(1, 1, (8.0, 5.2))
    ax.axvspan(0, share_target, color="grey", alpha=0.12, label=f"agent share < {share_target:.0%}\n(paper: over 90 % baseline steps)")
    for seed, g in tradeoff.groupby("seed"):
        g = g.sort_values("margin")
        ax.plot(g.agent_share, g.goal_rate, marker=".", linewidth=0.8, alpha=0.5, label=f"seed {seed}")
    mean = tradeoff.groupby("margin")[["agent_share", "goal_rate", "baseline_goal_rate"]].mean().reset_index()
    ax.plot(mean.agent_share, mean.goal_rate, marker="o", color="black", linewidth=2, label="mean over seeds")
    for _, r in mean.iterrows():
        ax.annotate(f"{r.margin:g}", (r.agent_share, r.goal_rate), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.axhline(mean.baseline_goal_rate.iloc[0], color="black", linestyle="--", linewidth=1, label=r"$\pi^b$")
    ax.set_xlabel(r"agent share of test steps of $\pi^c$")
    ax.set_ylabel(r"goal-reaching rate of $\pi^c$")
    ax.set_xlim(-0.02, max(0.8, float(tradeoff.agent_share.max()) + 0.05))
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8, loc="lower right", frameon=True, ncol=2)
    return titled(fig, title, ax=ax)


def eta_tradeoff(table: pd.DataFrame, title: str, share_target: float) -> plt.Figure:
    """π^c's goal rate against its agent share as the deployment threshold η rises (:mod:`shadowrl.report.eta_tradeoff`),
    one line per seed, a panel per experiment; π^b's goal rate dashed, ``share_target`` dotted."""
    experiments = list(dict.fromkeys(table.experiment))
    fig, axes = _figure(1, len(experiments), (4.5 * len(experiments), 3.4))
    for ax, experiment in zip(axes[0], experiments):
        g = table[table.experiment == experiment]
        for seed, s in g.groupby("seed"):
            s = s.sort_values("eta")
            (line,) = ax.plot(s.agent_share, s.goal_rate, marker=".", lw=1, label=f"seed {seed}")
            for end in (s.iloc[0], s.iloc[-1]):  # which way η rises along the line
                ax.annotate(
                    f"η={end.eta:g}", (end.agent_share, end.goal_rate), fontsize=6, color=line.get_color(), xytext=(3, 3), textcoords="offset points"
                )
        ax.axhline(float(g.baseline_goal_rate.mean()), color="k", ls="--", lw=1, label="π^b")
        ax.axvline(share_target, color="grey", ls=":", lw=1)
        ax.set_xlabel(f"agent share (test set; dotted: {share_target:.0%})")
        ax.set_title(experiment, fontsize=9)
        ax.legend(fontsize=7, loc="lower right")  # per panel: the panels need not hold the same seeds
    axes[0][0].set_ylabel("π^c goal rate")
    return titled(fig, title, fontsize=10)


def variant_curves(study_df: pd.DataFrame, experiments: Sequence[str], title: str) -> plt.Figure:
    """π^c's learning curves of every variant of a study, a row per experiment, goal rate and agent share: each seed a
    thin line in its variant's colour, π^b dotted."""
    fig, axes = _figure(len(experiments), 2, (11, 2.8 * len(experiments)), sharex=True)
    variants = list(dict.fromkeys(study_df.variant))
    colors = dict(zip(variants, sns.color_palette("colorblind", len(variants))))
    for row, exp in zip(axes, experiments):
        d = study_df[(study_df.experiment == exp)]
        for ax, metric in zip(row, ("goal_rate", "agent_share")):
            for variant in variants:
                runs = d[(d.variant == variant) & (d.policy == "combined")]
                _seed_lines(ax, runs, metric, color=colors[variant], alpha=0.8, label=variant, linewidth=1.0)
            if metric == "goal_rate":
                b = d[d.policy == "baseline"].groupby("timesteps").goal_rate.mean()
                ax.plot(b.index, b.values, ":", color="black", linewidth=1.2, label=r"$\pi^b$")
            ax.set_ylim(-0.05, 1.05)
            ax.set_ylabel(("goal rate" if metric == "goal_rate" else "agent share") + r" of $\pi^c$")
            ax.set_title(exp, fontsize=9)
            steps_axis(ax)
    for ax in axes[:-1].ravel():
        ax.set_xlabel("")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    return _legend_below(fig, handles, labels, title, min(4, len(labels)), bottom=0.03, per_row=0.03, bbox_to_anchor=(0.5, -0.01), fontsize=8)


def variant_grid(study_df: pd.DataFrame, experiments: Sequence[str], title: str, control: str, stages: dict[str, str], ncols: int = 4) -> plt.Figure:
    """A panel per variant of a screen (readable with many variants, where one panel with all is not): π^c's goal rate
    of each run (colour: experiment), the control's runs of the same seeds dashed and faint, π^b dotted; ``stages``
    (variant -> a few words) under each panel's name says where the variant stands."""
    variants = [v for v in dict.fromkeys(study_df.variant) if v != control]
    colors = dict(zip(experiments, sns.color_palette("colorblind", len(experiments))))
    fig, axes = _grid(len(variants), ncols, 3.3, 2.75, 0.8, sharex=True, sharey=True)
    nrows, ncols = axes.shape
    ctrl = study_df[(study_df.variant == control) & (study_df.policy == "combined")]
    base = study_df[study_df.policy == "baseline"].groupby("timesteps").goal_rate.mean()
    for ax, variant in zip(axes.ravel(), variants):
        d = study_df[(study_df.variant == variant) & (study_df.policy == "combined")]
        for exp in experiments:
            _seed_lines(ax, ctrl[ctrl.experiment == exp], "goal_rate", "--", color=colors[exp], linewidth=0.8, alpha=0.35)
            _seed_lines(ax, d[d.experiment == exp], "goal_rate", color=colors[exp], linewidth=1.2, alpha=0.9)
        ax.plot(base.index, base.values, ":", color="black", linewidth=1.0)
        n = d.groupby(["experiment", "seed"]).ngroups
        runs = f"{n} run{'s' if n != 1 else ''}"
        ax.set_title(f"{variant}\n{runs} · {stages[variant]}", fontsize=9)
        ax.set_ylim(-0.05, 1.05)
        steps_axis(ax)
    for ax in axes.ravel()[len(variants) :]:
        ax.set_visible(False)
    for i, ax in enumerate(axes.ravel()):
        # the x label under the lowest visible panel of each column
        ax.set_xlabel("training steps" if i + ncols >= len(variants) else "")
        ax.set_ylabel(r"goal rate of $\pi^c$" if i % ncols == 0 else "")
        ax.xaxis.set_tick_params(labelbottom=i + ncols >= len(variants))
    handles = [Line2D([], [], color=colors[e], linewidth=1.5, label=e) for e in experiments]
    handles += [
        Line2D([], [], color="grey", linestyle="--", alpha=0.6, label=control),
        Line2D([], [], color="black", linestyle=":", label=r"$\pi^b$"),
    ]
    labels = [h.get_label() for h in handles]
    return _legend_below(fig, handles, labels, title, 3, bottom=0.07 if nrows > 1 else 0.14, bbox_to_anchor=(0.5, 0.0), fontsize=8)


def decision_probe(probes: pd.DataFrame, title: str, saturated: float) -> plt.Figure:
    """The decision entry while it trains, per run and seed: its pre-tanh value (dotted: the saturation bounds), the
    share of probe states where the agent would act, and which side the critic prefers."""
    runs = list(dict.fromkeys(probes.run))
    colors = dict(zip(runs, sns.color_palette("colorblind", len(runs))))
    styles = ("-", "--", ":", "-.")
    panels = (
        ("pre_tanh_mean", "decision before tanh or clamp (mean)"),
        ("agent_share", "states where the agent acts"),
        ("q_act_preferred_share", "states where the critic\nprefers acting (Q(+1) > Q(-1))"),
    )
    fig, axes = _figure(1, len(panels), (15, 4.4))
    for ax, (col, label) in zip(axes[0], panels):
        for run in runs:
            for i, (seed, g) in enumerate(probes[probes.run == run].groupby("seed")):
                ax.plot(g.timesteps, g[col], styles[i % len(styles)], color=colors[run], linewidth=1.3, label=f"{_run_label(run)}, seed {seed}")
        if col == "pre_tanh_mean":
            for y in (-saturated, saturated):
                ax.axhline(y, color="grey", linestyle=":", linewidth=1)
            ax.set_yscale("symlog", linthresh=1.0)
        else:
            ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel(label)
        steps_axis(ax)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    return _legend_below(fig, handles, labels, title, min(4, len(labels)), bottom=0.04, per_row=0.045, bbox_to_anchor=(0.5, -0.02), fontsize=8)


def _run_label(run: str) -> str:
    """``PROFILE/EXPERIMENT-VARIANT`` as ``VARIANT: EXPERIMENT`` (the profile stands in for a run without a variant),
    with the ``agent_decision_`` every probed run shares left out, so the legend stays short."""
    from shadowrl.experiments.profiles import VARIANT_SEP

    profile, _, name = run.rpartition("/")
    experiment, _, variant = name.partition(VARIANT_SEP)
    return f"{variant or profile or experiment}: {experiment.removeprefix('agent_decision_')}"


_FAMILY_COLOURS = ((0, 1, 2, 4), (6, 3, 9, 7))
"""Indices into seaborn's 10-colour "colorblind" palette: the peers (blue, orange, green, purple), then shadow mode
(pink, vermilion, sky blue, grey). Its tan and yellow come last: tan sits between orange and vermilion, yellow is
pale on white."""


def arm_styles(arms: Sequence[str], shadow: Collection[str] = ()) -> dict[str, dict[str, Any]]:
    """Per arm: ``color``, ``linestyle`` and ``marker``; shadow-mode arms (``shadow``) solid with circles, the peers
    dashed with squares, each family its own colours, so that two arms are told apart by style where colours are close."""
    palette = sns.color_palette("colorblind", 10)
    spare = [i for i in range(10) if i not in sum(_FAMILY_COLOURS, ())]
    out, used = {}, [0, 0]
    for arm in arms:
        family = int(arm in shadow)
        order = list(_FAMILY_COLOURS[family]) + spare + list(_FAMILY_COLOURS[1 - family])
        out[arm] = {"color": palette[order[used[family] % len(order)]], "linestyle": "-" if family else "--", "marker": "o" if family else "s"}
        used[family] += 1
    return out


def peer_regret(regret: pd.DataFrame, title: str, shadow: Collection[str] = ()) -> plt.Figure:
    """Cumulative regret over training per arm (:func:`arm_styles`), a panel per setting: the mean bold, each seed thin."""
    settings = list(dict.fromkeys(regret.setting))
    fig, axes = _grid(len(settings), len(settings), 6.2, 4.2)
    styles = arm_styles(list(dict.fromkeys(regret.arm)), shadow)
    for ax, setting in zip(axes[0], settings):
        for arm, g in regret[regret.setting == setting].groupby("arm", sort=False):
            line = {"color": styles[arm]["color"], "linestyle": styles[arm]["linestyle"]}
            grid = np.linspace(0, g.timesteps.max(), 60)
            series = []
            for _, s in g.groupby("seed"):
                s = s.sort_values("timesteps")
                idx = np.searchsorted(s.timesteps.to_numpy(), grid, side="right") - 1
                vals = np.where(idx >= 0, s.cumulative_regret.to_numpy()[np.clip(idx, 0, None)], 0.0)
                ax.plot(grid, vals, **line, linewidth=0.6, alpha=0.4)
                series.append(vals)
            ax.plot(grid, np.mean(series, axis=0), **line, linewidth=2, label=arm)
        ax.axhline(0, color="black", linewidth=0.8)
        ax.set_title(setting, fontsize=10)
        ax.set_ylabel("cumulative regret vs. baseline")
        ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: _thousands(y, ",.0f")))
        steps_axis(ax)
    return _shared_legend(fig, axes[0], title)


def peer_tradeoff(seeds: dict[str, pd.DataFrame], title: str, shadow: Collection[str] = ()) -> plt.Figure:
    """Final deployed goal rate against cumulative regret, a point per seed (:func:`arm_styles`), each arm's mean a
    black-edged X."""
    settings = list(dict.fromkeys(k.split("|", 1)[0] for k in seeds))
    fig, axes = _grid(len(settings), len(settings), 6.2, 4.2)
    styles = arm_styles(list(dict.fromkeys(k.split("|", 1)[1] for k in seeds)), shadow)
    for ax, setting in zip(axes[0], settings):
        for key, s in seeds.items():
            st, arm = key.split("|", 1)
            if st != setting:
                continue
            ax.scatter(s.cumulative_regret, s.goal_rate, color=styles[arm]["color"], marker=styles[arm]["marker"], label=arm, s=28)
            ax.scatter([s.cumulative_regret.mean()], [s.goal_rate.mean()], color=styles[arm]["color"], marker="X", s=90, edgecolor="black")
        base = next(iter(v.baseline_goal_rate.mean() for k, v in seeds.items() if k.startswith(setting + "|")))
        ax.axhline(base, color="black", linestyle="--", linewidth=1, label=r"$\pi^b$")
        ax.axvline(0, color="grey", linewidth=0.8)
        ax.set(xlabel="cumulative regret while learning (lower is better)", ylabel="deployed goal rate", ylim=(-0.03, 1.03), title=setting)
        ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: _thousands(x, ",.0f")))
        ax.xaxis.set_major_locator(MaxNLocator(5))  # wide regret ranges: fewer ticks, so labels never touch
    return _shared_legend(fig, axes[0], title)


def jsrl_horizons(horizons: pd.DataFrame, title: str) -> plt.Figure:
    """The jump-start curriculum's guide horizon over training per seed, a panel per setting: whether and when it
    reached 0 (the agent alone, which JSRL deploys). Seeds often share a schedule: each line is offset by at most ±0.8."""
    settings = list(dict.fromkeys(horizons.setting))
    fig, axes = _grid(len(settings), len(settings), 6.2, 3.6)
    for ax, setting in zip(axes[0], settings):
        d = horizons[horizons.setting == setting]
        seeds = sorted(d.seed.unique())
        colors = dict(zip(seeds, sns.color_palette("colorblind", len(seeds))))
        offsets = np.linspace(-0.8, 0.8, len(seeds)) if len(seeds) > 1 else [0.0]
        for seed, offset in zip(seeds, offsets):
            g = d[d.seed == seed].sort_values("timesteps")
            # the horizon is h until the first evaluation, next_h after each one, to the end of training
            xs = np.concatenate([[0], g.timesteps.to_numpy(), [g.total_steps.iloc[0]]])
            ys = np.concatenate([[g.h.iloc[0]], g.next_h.to_numpy(), [g.next_h.iloc[-1]]])
            ax.step(xs, ys + offset, where="post", color=colors[seed], linewidth=1.4, alpha=0.85, label=f"seed {seed}")
        ax.set(ylabel="guide horizon h (steps)", title=setting, ylim=(-1, None))
        steps_axis(ax)
    return _shared_legend(fig, axes[0], title)


def beside_paper(grid: DecisionGrid, epsilon: float, paper_png: str, title: str) -> plt.Figure:
    """The paper's Fig. 5 (left, as rendered from its PDF) beside our ratio map on the same layout (right), both viridis."""
    fig, [axes] = _figure(1, 2, (13, 5.0), white=True, gridspec_kw={"width_ratios": [1.15, 1]})
    axes[0].imshow(plt.imread(paper_png))
    axes[0].axis("off")
    axes[0].set_title("paper, Fig. 5 (rendered from its PDF)")
    _map(fig, axes[1], grid, grid.ratio, "ours (white line: where the switch changes hands)", {"label": r"$Q(s,a^a)/Q(s,a^b)$"}, cmap="viridis")
    axes[1].contour(grid.xs, grid.ys, grid.agent_acts.astype(float), levels=[0.5], colors="white", linewidths=1.0)
    _decorate_scenario(axes[1], grid.scenario, epsilon)
    axes[1].set(xlim=(0, 10), ylim=(0, 10), xlabel="X", ylabel="Y")
    return titled(fig, title)


def calibration(
    per_seed: pd.DataFrame,
    table: pd.DataFrame,
    curves: pd.DataFrame,
    policies: dict[str, str],
    title: str,
    label: str = "ours",
    control: Optional[pd.DataFrame] = None,
    control_label: str = "",
) -> plt.Figure:
    """Our seeds beside the paper's curve (mean, ± 1 std shaded, the criterion's ± 2 std band dashed), a panel per
    calibration experiment, the judged steps marked; ``control``: the same seeds under other settings, grey and dotted."""
    experiments = list(policies)
    fig, axes = _grid(len(experiments), len(experiments), 5.5, 3.6)
    for ax, exp in zip(axes[0], experiments):
        if len(per_seed):
            _seed_lines(ax, per_seed[per_seed.experiment == exp], "goal_rate", seed_label=f"{label}, seed ", linewidth=1.0, alpha=0.85)
        if control is not None and len(control):
            _seed_lines(ax, control[control.experiment == exp], "goal_rate", ":", color="grey", linewidth=1.0, label=control_label)
        paper = _paper_curve(curves, exp, policies[exp], "goal_rate")
        paper = paper[paper.step <= 300_000]
        ax.plot(paper.step, paper["mean"], "o-", color="black", linewidth=1.6, label="paper (mean)")
        low, high = (paper["mean"] - paper.error).clip(0), (paper["mean"] + paper.error).clip(upper=1)
        ax.fill_between(paper.step, low, high, color="black", alpha=0.12, label="paper ± 1 std")
        ax.plot(paper.step, (paper["mean"] - 2 * paper.error).clip(0), "--", color="black", linewidth=0.8, label="band: ± 2 std")
        ax.plot(paper.step, (paper["mean"] + 2 * paper.error).clip(upper=1), "--", color="black", linewidth=0.8)
        judged = table[(table.experiment == exp) & table.judged].step.unique() if len(table) else []
        for step in judged:
            ax.axvline(step, color="grey", linewidth=0.5, linestyle=":")
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("goal rate")
        ax.set_title(f"{exp} ({'π^a' if policies[exp] == 'agent' else 'π^c'})", fontsize=9)
        steps_axis(ax)
        ax.legend(fontsize=7, loc="upper left")
    return titled(fig, title, fontsize=9)


BREACH_HIDDEN = 50.0
"""A panel whose largest gap exceeds its deepest breach of the budget this many times shows it on a symmetric log scale:
on a linear one, a breach of a few hundred under a gain of a few hundred thousand is a flat line."""


def budget_traces(traces: pd.DataFrame, alpha: float, order: Optional[Sequence[str]] = None) -> plt.Figure:
    """The harm budget per seed (issue 49): the cumulative training return minus π^b's from the same starts (solid),
    against the budget line ``-alpha·|π^b's|`` (dashed), a panel per air, in ``order`` (its table's) or sorted."""
    present = set(traces["air"])
    airs = [a for a in order if a in present] if order is not None else sorted(present)
    fig, axes = _grid(len(airs), 4, 4.6, 3.4)  # four to a row, so each stays readable as candidates are added
    for ax in axes.flat[len(airs) :]:
        ax.set_visible(False)
    for ax, where in zip(axes.flat, airs):
        mine = traces[traces["air"] == where]
        for i, (seed, g) in enumerate(mine.groupby("seed")):
            colour = f"C{i}"
            ax.plot(g.episode, g.gap, color=colour, linewidth=1.0, label=f"seed {seed}")
            ax.plot(g.episode, g.line, "--", color=colour, linewidth=0.8)
        ax.axhline(0, color="grey", linewidth=0.6)
        ax.set_xlabel("training episode")
        ax.set_ylabel("cumulative return minus π^b's")
        breach = float((mine.gap - mine.line).min())
        hidden = breach < 0 and mine.gap.abs().max() > BREACH_HIDDEN * -breach  # a gain this large would hide the breach
        if hidden:
            ax.set_yscale("symlog", linthresh=-breach)
        ax.set_title(f"{where} (symmetric log scale)" if hidden else where, fontsize=10)
        handles, _ = ax.get_legend_handles_labels()
        budget = Line2D([], [], linestyle="--", color="grey", linewidth=0.8, label=f"budget line -{alpha:g}·|π^b's| (each seed's colour)")
        ax.legend(handles=[*handles, budget], fontsize=7, loc="best")
    title = f"Cumulative training return minus π^b's from the same starts, per seed; dashed: the budget line -{alpha:g}·|π^b's|"
    return titled(fig, title, fontsize=10)
