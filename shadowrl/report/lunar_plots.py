"""The lunar-lander study's figures: learning curves per arm and seed, the deployed policies, the paired reading, and
one start flown by each arm. The tables and the claims are :mod:`shadowrl.report.lunar_lander`'s; this module only
draws what it computes (or the run files it reads)."""

from __future__ import annotations

import textwrap
from typing import Sequence

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.lines import Line2D

from shadowrl.experiments import profiles
from shadowrl.report import analysis, lunar_lander, plots
from shadowrl.report.lunar_lander import PAIRED_SE, SHADOW_ARMS, deployed_policy, done_frames, label, seeds_in


def learning_curves(profile: str, data_dir: str, figures_dir: str):
    """Per arm, each seed's deployed test return against learner steps (thin lines), with π^b's (dashed);
    below, the share of training episodes that crashed (per 10 % of the run) with π^b's from the same starts."""
    prof = profiles.load(profile)
    ev, tr = done_frames(profile, data_dir, "eval.csv"), done_frames(profile, data_dir, "train.csv")
    names = [e for e in prof.names() if len(ev) and (ev.experiment == e).any()]
    if not names:
        return None
    fig, axes = plt.subplots(2, len(names), figsize=(max(4.5, 3.0 * len(names)), 5.2), sharey="row", squeeze=False)
    budget = max(prof.config(e).total_steps for e in names)
    bins = np.linspace(0, budget, 11)
    # one colour per seed in every panel, so a seed reads alike across the arms
    colour = {seed: f"C{i}" for i, seed in enumerate(sorted(set(ev.seed)))}
    for col, experiment in enumerate(names):
        top, bottom = axes[0][col], axes[1][col]
        d = ev[ev.experiment == experiment]
        for seed, g in d[d.policy == deployed_policy(experiment)].groupby("seed"):
            top.plot(g.timesteps, g.return_mean, lw=1, color=colour[seed])
        base = d[d.policy == "baseline"].groupby("timesteps").return_mean.mean()
        top.plot(base.index, base.values, "k--", lw=1)
        top.set_title(textwrap.fill(label(experiment, prof), 34), fontsize=8)
        t = tr[tr.experiment == experiment]
        for seed, g in t.groupby("seed"):
            window = pd.cut(g.timesteps, bins, include_lowest=True)
            bottom.plot(bins[1:], (g.collisions > 0).groupby(window, observed=False).mean().to_numpy(), lw=1, marker=".", ms=3, color=colour[seed])
            if "baseline_collisions" in g:
                bottom.plot(bins[1:], (g.baseline_collisions > 0).groupby(window, observed=False).mean().to_numpy(), ":", lw=0.8, color=colour[seed])
        for ax in (top, bottom):  # one step axis for both rows, so their ticks line up
            ax.set_xlim(0, budget)
        bottom.set_ylim(-0.02, 1.02)
        plots.steps_axis(top, None)
        plots.steps_axis(bottom, "learner steps")
    axes[0][0].set_ylabel("test return (deployed)")
    axes[1][0].set_ylabel("crashed training episodes\n(dotted: π^b, same starts)")
    handles = [Line2D([], [], color=c, lw=1, label=f"seed {seed}") for seed, c in colour.items()]
    axes[0][-1].legend(handles=[*handles, Line2D([], [], color="k", ls="--", lw=1, label="π^b")], fontsize=7)
    done, total = len(ev[["experiment", "seed"]].drop_duplicates()), prof.planned_runs()  # the done runs, already read above
    title = f"Lunar lander: {analysis.run_facts(prof, names, data_dir)}" + ("" if done == total else f"; {done} of {total} runs landed")
    return plots.save_figure(plots.titled(fig, title, fontsize=10), f"{prof.name}_curves", figures_dir)


def _seed_rows(seeds: list[int]) -> dict[int, float]:
    """Each seed's small offset within an arm's row, so seeds with equal values stay apart instead of hiding one another."""
    return {seed: 0.12 * (j - (len(seeds) - 1) / 2) for j, seed in enumerate(seeds)}


def _seed_legend(ax, seeds: list[int], **where) -> None:
    """A legend of the seeds' colours (``C0``, ``C1``, ... in seed order, as the dots are drawn)."""
    handles = [Line2D([], [], ls="", marker="o", ms=4, color=f"C{j}", label=f"seed {seed}") for j, seed in enumerate(seeds)]
    ax.legend(handles=handles, fontsize=7, **where)


def deployed(runs: pd.DataFrame, profile: str, figures_dir: str):
    """Each seed's final deployed return and crash rate per arm, beside π^b's (one dot per seed, coloured by seed)."""
    if runs.empty:
        return None
    prof = profiles.load(profile)
    names = [e for e in prof.names() if (runs.experiment == e).any()]
    # arms down the side, so a long name (an arm with its chosen fix) stays readable; each seed in its colour (as in
    # the learning curves) and at its offset in the arm's row (:func:`_seed_rows`: crash rates over 50 episodes tie often)
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 1.2 + 0.55 * (len(names) + 1)), sharey=True)
    seeds = sorted(set(runs.seed))
    offset = _seed_rows(seeds)
    for i, experiment in enumerate(names):
        g = runs[runs.experiment == experiment]
        y = i + g.seed.map(offset).to_numpy(float)
        colours = [f"C{seeds.index(seed)}" for seed in g.seed]
        left.scatter(g["return"], y, s=14, c=colours)
        right.scatter(g["crash"], y, s=14, c=colours)
    base = runs.groupby("seed")[["baseline_return", "baseline_crash"]].first()
    for ax, col in ((left, "baseline_return"), (right, "baseline_crash")):
        ax.scatter(base[col], np.full(len(base), len(names)), s=14, color="k")
        ax.axvline(base[col].mean(), color="k", ls=":", lw=0.8)  # π^b's level, to read every arm against
        ax.grid(axis="x", alpha=0.3)
    _seed_legend(right, seeds, loc="best")
    left.set_yticks(range(len(names) + 1), [textwrap.fill(label(e, prof), 40) for e in names] + ["π^b"], fontsize=8)
    left.invert_yaxis()  # the axes share y: once, for both
    left.set_xlabel("final test return")
    right.set_xlabel("final test crash rate")
    title = f"Lunar lander, profile {prof.name}: the deployed policy of each seed"
    return plots.save_figure(plots.titled(fig, title, fontsize=10), f"{prof.name}_deployed", figures_dir)


def paired_plot(result: dict, figures_dir: str):
    """Each shadow-arm seed's paired return difference π^c − π^b (``result``'s, from
    :func:`shadowrl.report.lunar_lander.report`) with ± ``PAIRED_SE`` standard errors, wind and calm side by side: where
    the bar crosses zero, π^c and π^b are not told apart."""
    panels = [(air, result.get(name)) for air, name in (("wind", "lunar_lander_paired"), ("calm air", "lunar_lander_calm_paired"))]
    panels = [(air, t) for air, t in panels if t is not None and len(t)]
    if not panels:
        return None
    arms = list(dict.fromkeys(a for _, t in panels for a in t.arm))
    fig, axes = plt.subplots(1, len(panels), figsize=(5.0 * len(panels), 1.4 + 0.5 * len(arms)), squeeze=False)
    seeds = sorted({int(x) for _, t in panels for x in t.seed})
    offset = _seed_rows(seeds)
    for ax, (air, t) in zip(axes[0], panels):
        for row in t.itertuples():
            y, colour = arms.index(row.arm) + offset[int(row.seed)], f"C{seeds.index(int(row.seed))}"
            ax.errorbar(row.return_difference, y, xerr=PAIRED_SE * row.return_difference_se, fmt="o", ms=4, lw=1, capsize=2, color=colour)
        ax.axvline(0.0, color="k", ls=":", lw=0.8)
        ax.set_yticks(range(len(arms)), [textwrap.fill(a, 34) for a in arms], fontsize=8)
        ax.set_ylim(len(arms) - 0.5, -0.5)
        ax.set_xlabel(f"π^c − π^b, test return (± {PAIRED_SE:g} s.e., same starts)")
        ax.set_title(air, fontsize=9)
        ax.grid(axis="x", alpha=0.3)
    for ax in axes[0][1:]:
        ax.set_yticklabels([])
    _seed_legend(axes[0][-1], seeds, loc="center left", bbox_to_anchor=(1.0, 0.5))  # outside: no bar hides behind it
    title = "Lunar lander: the saved π^c against π^b, start by start on the held-out test set"
    return plots.save_figure(plots.titled(fig, title, fontsize=10), "lunar_lander_paired", figures_dir)


def _fly(policy, config, reset_seed: int) -> tuple[list[np.ndarray], list[bool], str]:
    """One episode of ``policy`` (``obs -> (action, agent_acted)``, batched) from ``reset_seed``, rendered by the env
    (``rgb_array``): its frames, who acted at each step, and the outcome."""
    from shadowrl.tasks import lunar_lander as task

    env = task.make_env(config.task_options, render_mode="rgb_array")
    obs, _ = env.reset(seed=reset_seed)
    images, acted, done_ep, info = [], [], False, {}
    while not done_ep:
        action, agent_acted = policy(obs[None])  # batched in, batched out
        images.append(env.render())
        acted.append(bool(agent_acted[0]))
        obs, _, term, trunc, info = env.step(np.asarray(action[0], dtype=np.float32))
        done_ep = term or trunc
    env.close()
    return images, acted, str(info.get("outcome", "?"))


def episode_strip(
    data_dir: str,
    figures_dir: str,
    experiments: Sequence[str] = tuple(SHADOW_ARMS),
    reset_seed: int = 2_000_000,
    frames: int = 8,
):
    """One episode in wind from the same start (``reset_seed``), one row each: π^b alone, then π^c of each of
    ``experiments`` that has a saved model. Rendered by the env itself (``rgb_array``), ``frames`` frames per row, each
    framed in the colour of who acted at that step (orange: the agent, blue: π^b). All rows read one seed, the first
    that every arm with a model has run, so the agents compared were trained alike."""
    from shadowrl.report.models import load_model
    from shadowrl.shadow.combined import CombinedPolicy
    from shadowrl.tasks import lunar_lander as task

    prof = profiles.load(lunar_lander.WIND_PROFILE)  # read at call time: a test points it at a tiny profile
    if isinstance(experiments, str) or not experiments or any(e not in SHADOW_ARMS for e in experiments):
        raise ValueError(
            f"experiments (episode_experiments in notebook 11): must be a list of shadow arms, the arms with a π^c "
            f"({', '.join(SHADOW_ARMS)}); got {experiments!r}"
        )
    for name, value, least in (("reset_seed (episode_reset_seed in notebook 11)", reset_seed, 0), ("frames", frames, 1)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
            raise ValueError(f"{name}: must be an integer >= {least}, got {value!r}")
    done = pd.DataFrame(analysis.done_runs(prof, data_dir), columns=["experiment", "seed", "path"])
    shown = [e for e in experiments if (done.experiment == e).any()]
    if not shown:
        return None
    common = seeds_in(done, *shown)  # where the arms share no seed, the first arm alone
    shown = shown if common else shown[:1]
    seed = common[0] if common else seeds_in(done, shown[0])[0]
    rows = []
    for experiment in shown:
        model, config = load_model(prof, experiment, seed, data_dir)
        policy = CombinedPolicy(model, baseline=task.HeuristicPilot(), switch=config.switch, deterministic=True, **config.decision_options())
        if not rows:  # π^b from the same start, clipped to the same action bounds
            rows.append(("π^b alone", *_fly(policy.baseline_policy(), config, reset_seed)))
        rows.append((f"π^c, {label(experiment, prof)}", *_fly(policy, config, reset_seed)))
    fig = plt.figure(figsize=(1.9 * frames, 1.75 * len(rows) + 0.3), layout="constrained")
    for subfig, (name, images, acted, outcome) in zip(fig.subfigures(len(rows), 1), rows):
        share = "" if name == "π^b alone" else f", the agent acting in {np.mean(acted):.0%} of them"
        subfig.suptitle(f"{name}: {outcome} after {len(images)} steps{share}", fontsize=9)
        picks = np.linspace(0, len(images) - 1, frames).round().astype(int)
        for ax, i in zip(subfig.subplots(1, frames), picks):
            ax.imshow(images[i])
            colour = "tab:orange" if acted[i] else "tab:blue"
            for spine in ax.spines.values():
                spine.set(edgecolor=colour, linewidth=4)
            ax.set(xticks=[], yticks=[])
            ax.set_title(f"step {i}: {'agent' if acted[i] else 'π^b'}", fontsize=8, color=colour)
    fig.suptitle(
        f"Lunar lander in wind, one episode from reset seed {reset_seed:,} (the first of the held-out test set), models of "
        f"seed {seed}. Frames: orange where the agent's action ran, blue where the pilot's did",
        fontsize=10,
    )
    return plots.save_figure(fig, "lunar_lander_episode", figures_dir)
