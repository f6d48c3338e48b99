"""One function per figure or table of the notebooks: load results, compute, plot, save.

Each returns what it drew (a figure, a table) so a notebook shows it, and writes files to
``figures_dir`` (PDF and PNG) or ``figures_dir/tables`` (CSV, Markdown, LaTeX).
"""

from __future__ import annotations

import math
import os
from typing import Any, Optional, Sequence

import gymnasium as gym
import numpy as np
import pandas as pd

import shadowrl
from shadowrl.report import analysis, plots
from shadowrl.tasks.reach_avoid.baseline import go_to_goal
from shadowrl.evaluation import ScenarioEvaluator, make_test_set
from shadowrl.experiments import profiles, registry
from shadowrl.experiments.cache import RunKey, run_dir
from shadowrl.tasks.reach_avoid.decision_map import SAME_ACTION_TOL, decision_grid
from shadowrl.report import paper as paper_curves
from shadowrl.report.models import load_model, stored_evaluation
from shadowrl.report.reproduction import (
    CLAIM_EXPERIMENTS, SEED_QUORUM, SIGNATURE_TOLERANCE, TREND_WINDOW, agent_share_definitions, per_seed_table,
    reproduction_table, trend_table,
)
from shadowrl.shadow.combined import CombinedPolicy, baseline_policy

DEFAULT_HEATMAP_SCENARIO = {"agent": (2.0, 5.0), "goal": (7.5, 5.0), "obstacle": ((5.5, 3.5), (5.5, 6.5))}
PAPER_FIG5_SCENARIO = {"agent": (2.0, 2.0), "goal": (9.75, 0.4), "obstacle": ((5.0, 0.0), (5.0, 5.1))}
"""The layout of the paper's Fig. 5 as read off its rendered image (red bar at x=5 from y=0 to about 5.1; goal
circle near (9.75, 0.4)); the agent position is irrelevant to a map over all positions."""


def _tables(figures_dir: str) -> str:
    return os.path.join(figures_dir, "tables")


def _env_fn(epsilon: float, reward: str = "sparse"):
    return lambda: gym.make(shadowrl.ENV_ID, epsilon=epsilon, reward=reward)


def _unit_policy():
    return baseline_policy(go_to_goal, -np.ones(2), np.ones(2))


# ---------------------------------------------------------------- notebook 1: environment
def baseline_goal_rates(figures_dir: str, test_episodes: int = 100, epsilons: Sequence[float] = (0.02, 0.2)) -> pd.DataFrame:
    """pi^b on the default test set for each epsilon (sparse reward), as a table."""
    rows = []
    for eps in epsilons:
        scenarios = make_test_set(_env_fn(eps), test_episodes)
        s = ScenarioEvaluator(_env_fn(eps), scenarios).run(_unit_policy()).summary()
        rows.append({"epsilon": eps, "test_episodes": test_episodes, "goal_rate": s["goal_rate"], "return_mean": s["return_mean"],
                     "return_std": s["return_std"], "collision_rate": s["collision_rate"],
                     "obstacle_scenarios": sum(sc["obstacle"] is not None for sc in scenarios)})
    df = pd.DataFrame(rows)
    analysis.write_table(df, "baseline_goal_rates", _tables(figures_dir), caption="Go-to-goal baseline on the fixed test set (sparse reward).")
    return df


def scenario_gallery(figures_dir: str, n: int = 8, epsilon: float = 0.02, seed_offset: int = 1_000_000):
    """The first ``n`` test scenarios with the baseline's path: where it gets stuck and why."""
    env = _env_fn(epsilon)()
    scenarios, paths, outcomes = [], [], []
    for i in range(n):
        obs, _ = env.reset(seed=seed_offset + i)
        done, info = False, {}
        while not done:
            obs, r, term, trunc, info = env.step(go_to_goal(obs[None])[0].astype(np.float32))
            done = term or trunc
        scenarios.append(env.unwrapped.get_scenario())
        paths.append(np.array(env.unwrapped._path))
        outcomes.append("baseline reaches goal" if info.get("is_goal_reached") else "baseline stuck at obstacle" if scenarios[-1]["obstacle"] else "no obstacle")
    fig = plots.scenarios_grid(scenarios, paths, outcomes, epsilon, f"Test scenarios 0-{n - 1} with the go-to-goal baseline's path (ε={epsilon:g})")
    plots.save_figure(fig, "env_scenarios", figures_dir)
    return fig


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
    analysis.write_table(df, "reward_examples", _tables(figures_dir), caption="Sparse and dense rewards (ε=0.2) for example steps.")
    return df


def combined_episode(profile: str, data_dir: str, figures_dir: str, seed: int = 0, scenario: Optional[dict] = None, experiment: str = registry.HEATMAP_EXPERIMENT):
    """Paper Fig. 1b: one episode of the trained combined agent, chosen and alternative actions."""
    model, config = load_model(profile, experiment, seed, data_dir)
    policy = CombinedPolicy(model)
    scenario = scenario or DEFAULT_HEATMAP_SCENARIO
    env = _env_fn(config.option("epsilon"))()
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
    title = (f"One episode of $\\pi^c$ ({experiment}, seed {seed}): {outcome} in {len(steps)} steps, agent acts in {share:.0%}\n"
             f"{analysis.run_facts(profile, [experiment], data_dir)}")
    fig = plots.episode_arrows(scenario, steps, config.option("epsilon"), title)
    plots.save_figure(fig, "fig1b_combined_episode", figures_dir)
    return fig


# ---------------------------------------------------------------- notebooks 2-7: results
def paper_curves_or_none(data_dir: str) -> Optional[pd.DataFrame]:
    """The paper's extracted curves (``data/paper/curves.csv``), or None where the file is absent."""
    try:
        return paper_curves.load_curves(data_dir)
    except FileNotFoundError:
        return None


def fig2_agent_only(profile: str, data_dir: str, figures_dir: str):
    exps = list(registry.FIGURES["fig2_agent_only"])
    df = analysis.load_eval(profile, exps, data_dir)
    curves = [(e, "agent", e.replace("agent_only_", "").replace("_eps002", ", ε=0.02").replace("_eps02", ", ε=0.2")) for e in exps]
    fig = plots.learning_curves(df, curves, f"Fig. 2: DDPG without shadow mode ($\\pi^a$): mean (bold), seeds (thin); {analysis.run_facts(profile, exps, data_dir)}",
                                metrics=("return_mean", "goal_rate", "final_distance"), paper=paper_curves_or_none(data_dir),
                                baseline_from=[("agent_only_sparse_eps002", r"$\pi^b$, sparse reward"), ("agent_only_dense_eps002", r"$\pi^b$, dense reward")])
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
    if variant is None:
        df, facts, name = analysis.load_eval(profile, exps, data_dir), analysis.run_facts(profile, exps, data_dir), "fig3_agent_decision"
    else:
        from shadowrl.report import screening

        df, facts = screening.variant_eval(data_dir, variant)
        curves, name = [c for c in curves if c[0] in set(df.experiment)], f"fig3_agent_decision_{variant}"
    fig = plots.learning_curves(df, curves, f"Fig. 3: control authority by agent: mean (bold), seeds (thin); {facts}",
                                metrics=("return_mean", "goal_rate", "agent_share"), paper=paper_curves_or_none(data_dir),
                                baseline_from=[("agent_decision_dense_eps02", r"$\pi^b$, dense reward (ε=0.2)"),
                                               ("agent_decision_sparse_eps002", r"$\pi^b$, sparse reward (ε=0.02)")])
    plots.save_figure(fig, name, figures_dir)
    return fig


def lambda_sweep(profile: str, data_dir: str, figures_dir: str, variant: Optional[str] = None):
    """The λ sweep from ``profile``; with ``variant``, from that confirmed agent-decision variant (``ad_confirm``)."""
    exps = list(registry.FIGURES["lambda_sweep"])
    if variant is None:
        df, facts, name = analysis.load_eval(profile, exps, data_dir), analysis.run_facts(profile, exps, data_dir), "lambda_sweep"
    else:
        from shadowrl.report import screening

        df, facts = screening.variant_eval(data_dir, variant)
        df, name = df[df.experiment.isin(exps)], f"lambda_sweep_{variant}"
    table = analysis.lambda_sweep_table(df)
    fig = plots.lambda_sweep(table, f"Regularisation sweep, agent decision, sparse ε=0.02 (final, mean ± std); {facts}")
    plots.save_figure(fig, name, figures_dir)
    analysis.write_table(table.round(3), name, _tables(figures_dir), caption=f"Final pi^c against lambda; {facts}.")
    return fig, table


def fig4_q_switch(profile: str, data_dir: str, figures_dir: str):
    exps = list(registry.FIGURES["fig4_q_switch"])
    df = analysis.load_eval(profile, exps, data_dir)
    curves = [
        ("q_switch_sparse_eps002", "combined", r"$\pi^c$ Q switch (our default rule)"),
        ("q_switch_plain_sparse_eps002", "combined", r"$\pi^c$ Q switch (paper's plain rule)"),
        ("agent_only_sparse_eps002", "agent", r"$\pi^a$ (no shadow mode)"),
    ]
    fig = plots.learning_curves(df, curves, f"Fig. 4: control authority by Q-value, sparse ε=0.02: mean (bold), seeds (thin); {analysis.run_facts(profile, exps, data_dir)}",
                                metrics=("return_mean", "goal_rate", "agent_share"), baseline_from="q_switch_sparse_eps002",
                                paper=paper_curves_or_none(data_dir))
    plots.save_figure(fig, "fig4_q_switch", figures_dir)
    tr = analysis.load_train(profile, exps, data_dir)
    share = plots.training_curves(
        tr, [("q_switch_sparse_eps002", "Q switch (default rule)"), ("q_switch_plain_sparse_eps002", "Q switch (plain rule)"),
             ("agent_decision_sparse_eps002_lam2", "agent decision, λ=2")],
        "agent_share", f"Agent share of training steps, sparse ε=0.02; {analysis.run_facts(profile, exps, data_dir)}", share_window=True)
    plots.save_figure(share, "fig4_agent_share_training", figures_dir)
    return fig, share


HEATMAP_GRID = 81
"""Grid points per axis of the decision map; notebooks 06 and 08 share it so their numbers agree."""


def _decision_grid(profile: str, data_dir: str, seed: int, scenario: Optional[dict], grid_size: int):
    config = profiles.load(profile).config(registry.HEATMAP_EXPERIMENT)
    model = load_model(profile, registry.HEATMAP_EXPERIMENT, seed, data_dir)[0]
    return decision_grid(CombinedPolicy(model), scenario or DEFAULT_HEATMAP_SCENARIO, config.option("epsilon"), n=grid_size)


def heatmap_stats(profile: str, data_dir: str, scenario: Optional[dict] = None, grid_size: int = HEATMAP_GRID) -> pd.DataFrame:
    """Decision-map statistics per seed on one scenario (as in ``fig5_heatmap``), each a stored evaluation."""
    exp = registry.HEATMAP_EXPERIMENT
    rows = []
    for seed in profiles.load(profile).config(exp).seeds:
        arguments = {"scenario": scenario or DEFAULT_HEATMAP_SCENARIO, "grid_size": int(grid_size), "same_action_tol": SAME_ACTION_TOL}
        row = stored_evaluation(profile, exp, seed, data_dir, "decision_map_scenario", arguments,
                                lambda seed=seed: _decision_grid(profile, data_dir, seed, scenario, grid_size).stats())
        rows.append({"seed": seed, **{k: float(row[k]) for k in GRID_STATS}})
    return pd.DataFrame(rows)


GRID_STATS = ("agent_share_blocked", "agent_share_free", "blocked_fraction", "same_action_fraction", "same_action_max_abs_dq",
              "ratio_reading_agrees", "q_baseline_negative")
"""The columns of :meth:`DecisionGrid.stats`, in the table's order."""


HEATMAP_SCENARIOS = 5
"""Scenarios the heatmap claim is judged over: the first test scenarios in which the baseline gets stuck."""


def blocked_test_scenarios(epsilon: float, n: int = HEATMAP_SCENARIOS, seed_offset: int = 1_000_000, search: int = 100) -> list[dict]:
    """The first ``n`` test scenarios whose obstacle stops the baseline from its start position."""
    from shadowrl.tasks.reach_avoid.decision_map import baseline_blocked

    out = []
    for sc in make_test_set(_env_fn(epsilon), search, seed_offset=seed_offset):
        if sc["obstacle"] is None:
            continue
        if baseline_blocked(sc, np.array([sc["agent"]]), go_to_goal, epsilon)[0]:
            out.append(sc)
        if len(out) == n:
            break
    return out


def heatmap_seed_stats(profile: str, data_dir: str, n_scenarios: int = HEATMAP_SCENARIOS, grid_size: int = 41,
                       experiment: str = registry.HEATMAP_EXPERIMENT) -> pd.DataFrame:
    """Per seed, the decision map's agent share where the baseline is stuck and elsewhere, averaged over
    ``n_scenarios`` test scenarios in which the baseline gets stuck (not one picked scenario). Each seed's row
    is a stored evaluation of its saved model (:func:`shadowrl.report.models.stored_evaluation`)."""
    config = profiles.load(profile).config(experiment)
    epsilon = config.option("epsilon")

    def compute(seed: int) -> dict[str, Any]:
        scenarios = blocked_test_scenarios(epsilon, n_scenarios, seed_offset=config.test_seed_offset)
        policy = CombinedPolicy(load_model(profile, experiment, seed, data_dir)[0])
        st = pd.DataFrame([decision_grid(policy, sc, epsilon, n=grid_size).stats() for sc in scenarios])
        return {"agent_share_blocked": st.agent_share_blocked.mean(), "agent_share_free": st.agent_share_free.mean(), "scenarios": len(scenarios)}

    rows = []
    for seed in config.seeds:
        arguments = {"n_scenarios": int(n_scenarios), "grid_size": int(grid_size), "same_action_tol": SAME_ACTION_TOL}
        row = stored_evaluation(profile, experiment, seed, data_dir, "decision_map", arguments, lambda seed=seed: compute(seed))
        blocked, free = float(row["agent_share_blocked"]), float(row["agent_share_free"])
        rows.append({"seed": seed, "agent_share_blocked": blocked, "agent_share_free": free, "margin": blocked - free, "scenarios": int(row["scenarios"])})
    return pd.DataFrame(rows)


def fig5_heatmap(profile: str, data_dir: str, figures_dir: str, seed: int = 0, scenario: Optional[dict] = None, grid_size: int = HEATMAP_GRID):
    """Decision heatmap of the Q-switch model of ``seed``; also returns stats over all seeds."""
    exp = registry.HEATMAP_EXPERIMENT
    config = profiles.load(profile).config(exp)
    if seed not in config.seeds:
        raise ValueError(f"notebook parameter 'seed' must be one of {list(config.seeds)}, got {seed!r}")
    stats = heatmap_stats(profile, data_dir, scenario, grid_size)
    fig = plots.decision_heatmap(_decision_grid(profile, data_dir, seed, scenario, grid_size), config.option("epsilon"), f"Fig. 5: Q-switch decision over agent positions ({exp}, seed {seed}); {analysis.run_facts(profile, [exp], data_dir)}")
    plots.save_figure(fig, "fig5_decision_heatmap", figures_dir)
    analysis.write_table(stats.round(3), "heatmap_stats", _tables(figures_dir), caption=f"Decision map statistics per seed ({grid_size}×{grid_size} grid); the agent shares leave out the positions where both actions agree within {SAME_ACTION_TOL:g} (same_action_fraction).")
    return fig, stats


def regret(profile: str, data_dir: str, figures_dir: str):
    exps = ["q_switch_sparse_eps002", "q_switch_plain_sparse_eps002", "agent_decision_sparse_eps002_lam2", "agent_decision_sparse_eps002",
            "agent_decision_dense_eps02", "agent_only_sparse_eps002", "agent_only_dense_eps02"]
    tr = analysis.load_train(profile, exps, data_dir)
    fig = plots.training_curves(tr, [(e, e) for e in exps], "cumulative_regret",
                                f"Training-time regret against the baseline on the same scenarios; {analysis.run_facts(profile, exps, data_dir)}")
    plots.save_figure(fig, "regret", figures_dir)
    final = tr.sort_values("episode").groupby(["experiment", "seed"]).tail(1)
    table = final.groupby("experiment").agg(cumulative_regret_mean=("cumulative_regret", "mean"), cumulative_regret_std=("cumulative_regret", "std"),
                                            episodes_mean=("episode", "mean"), seeds=("seed", "nunique")).reset_index().round(1)
    analysis.write_table(table, "regret", _tables(figures_dir), caption="Cumulative regret at the end of training (reward lost vs. baseline).")
    return fig, table


# ---------------------------------------------------------------- notebook 8: tables
def summary_tables(profile: str, data_dir: str, figures_dir: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    exps = list(registry.EXPERIMENTS)
    ev = analysis.load_eval(profile, exps, data_dir)
    summary = analysis.summary_table(ev)
    pretty = pd.DataFrame({
        "experiment": summary.experiment, "policy": summary.policy, "seeds": summary.seeds, "steps": summary.timesteps,
        "return": [analysis.format_mean_std(m, s, 1) for m, s in zip(summary.return_mean_mean, summary.return_mean_std.fillna(0))],
        "goal rate": [analysis.format_mean_std(m, s) for m, s in zip(summary.goal_rate_mean, summary.goal_rate_std.fillna(0))],
        "agent share": [analysis.format_mean_std(m, s) for m, s in zip(summary.agent_share_mean, summary.agent_share_std.fillna(0))],
    })
    analysis.write_table(pretty, "final_performance", _tables(figures_dir), caption=f"Final test-set performance, mean ± std over seeds; {analysis.run_facts(profile, exps, data_dir)}.")
    iqm = analysis.iqm_table(ev, "goal_rate").round(3)
    analysis.write_table(iqm, "final_goal_rate_iqm", _tables(figures_dir), caption="Final goal rate: IQM over seeds with 95 % stratified bootstrap CI (rliable).")
    fig = plots.bar_summary(summary, "goal_rate", f"Final goal rate per experiment; {analysis.run_facts(profile, exps, data_dir)}")
    plots.save_figure(fig, "final_goal_rates", figures_dir)
    return pretty, iqm


from shadowrl.report.paths import PAPER_INPUTS, REPO_FIGURES  # noqa: E402
REPORT_TEMPLATE = """# Reproduction report

Generated by `notebooks/08_summary_tables.ipynb` (`shadowrl.report.figures.reproduction`) from the results in
`data/{profile}/` and the paper's curves in `data/paper/`; do not edit by hand, rerun `make figures PROFILE={profile}`.

## In short

One row per claim of the paper's results section: the paper's final number; ours with the paper's literal
reading ({facts}); ours with the package's default (the Q switch's default rule on the same seeds; for
agent decision, `{default_variant}` on held-out seeds 5-9 and the held-out test set); and the verdict of each,
with the seeds where the claim holds (and, in brackets, where its opposite does). "—": not measured (the
plain rule keeps no saved models for the heatmap). Table `figures/tables/reproduction_summary.md`; the detail follows.

{summary}

**Budget: {facts}.** The paper trains for 8·10⁵ steps per run. Numbers are final test-set evaluations
on {test_episodes} fixed scenarios, mean ± std over seeds (population std, ddof=0).

**Verdicts** (rules fixed in `shadowrl/report/reproduction.py`, column "rule"). Each claim is judged seed by
seed, and so is its opposite. *reproduced*: the claim holds in at least {quorum_pct} of the seeds (and its
across-seed condition, where it has one, holds); *contradicted*: the opposite holds in at least {quorum_pct}
of the seeds; *partly*: the claim holds in at least one seed, or one of its conditions in {quorum_pct} of
them; *not reproduced*: none of these. "seeds where it holds" counts the seeds (and, in brackets, the
seeds where the opposite holds).

**The paper's columns** come from its own figures, read exactly from the vector graphics of the PDF
(`scripts/extract_paper_curves.py`, `data/paper/curves.csv`, mean ± the error bar it draws): *paper
at our budget* is its evaluation nearest our final step (its grid starts at 6·10⁴ and steps by 6·10⁴),
*paper final* its last evaluation (7.8·10⁵). The paper plots the Q switch with its plain rule only.

**The paper never plots π^b.** Its "beats π^b" claims rest on a number it does not show, for a
baseline whose goal rate depends on an obstacle placement it does not give. So the paper's columns can
say whether *its* π^c learns, not whether it beats *its* π^b, and a paper curve can be set against our
π^b (goal rate {baseline_goal:.2f} on our test set) only as far as the two tasks are the same.

## The claims

{table}

## "Over 90 % baseline steps": which share?

The paper never plots the agent share. Its sentences are about the *combined policy* ("The resulting
combined policy π^c relies heavily on the baseline, using its action in over 90 % of the steps"; "a
combined policy which chooses the baseline action in over 90 % of steps"), so this report reads the
share as the one of π^c's test-time steps, and the claims above use it. The training-time shares are
the other readings the words admit: over all training steps with the baseline prefix, and over the
learner steps alone, each for the whole run and its last 20 %. Each cell: mean ± std, and the seeds in
which the share is below 0.1.

{share_table}

## Choose on one set of seeds, show on another: the default Q rule on held-out seeds

{heldout}

## Agent decision: the screen of readings, and the variant confirmed on held-out seeds

{agent_decision}

## Still learning at this budget?

For the policy each claim is about (π^a for agent-only runs, π^c otherwise): the goal rate and the
return averaged over the evaluations in the last {window_pct} of training and in the {window_pct} before,
mean over seeds. "rising" means the goal rate gained more than {rising} between the two windows,
"falling" that it lost more, "flat" otherwise (rule in `shadowrl/report/analysis.py`, `learning_trend`).
A claim that fails on a rising curve may hold with more steps; one that fails on a flat curve is
less likely to.

{trend}

## Seed by seed

Final test-set evaluation of each claim's policy for every seed, in seed order. A mean over five
seeds can hide a split: some seeds that work and some that collapse. One collapse is an actor that
outputs the same saturated action whatever it observes. The last column checks π^a's final
evaluation for it: the four corner actions (±1, ±1), run on the same test scenarios, leave a
signature of mean final distance and collision rate (below); a seed whose π^a matches one within
{tolerance} on both is named with that action, "-" otherwise.

{signatures}

{per_seed}

{calibration}
## Compute

One core per run, from every run's `meta.json`:

{compute}

Every profile with runs in `data/` (the studies, confirmations and peers besides the shipped one):

{compute_profiles}
"""

HELDOUT_TEMPLATE = """The default rule was chosen on seeds 0 and 1 of `reduced` (docs/q_switch.md). Profile `q_heldout`
trains it on seeds 5-9 and tests it on scenarios no choice saw; every cell below evaluates the saved
final models, each seed set on both test sets. Criterion, fixed before the runs: π^c above π^b on the
held-out test set in at least {quorum} of 5 held-out seeds, with the held-out mean inside the range of
seeds 0-4.

{table}

{verdict}

**Margin trade-off** (`figures/margin_tradeoff.png`): the held-out models on the held-out test set, with
the decision margin raised at evaluation time only (no retraining). {tradeoff}

{tradeoff_table}"""


def heldout_confirmation(data_dir: str, figures_dir: str) -> tuple[pd.DataFrame, str, pd.DataFrame, str]:
    """The held-out check of the default Q rule and its margin trade-off (table, verdict, trade-off, sentence).

    Writes ``tables/heldout_q_switch`` and, once the held-out runs exist, ``margin_tradeoff`` (figure and table).
    """
    from shadowrl.report import confirmation

    table, verdict = confirmation.heldout_table(data_dir)
    tradeoff = confirmation.margin_tradeoff(data_dir)
    sentence = confirmation.tradeoff_summary(tradeoff)
    if not table.empty:
        analysis.write_table(table, "heldout_q_switch", _tables(figures_dir), caption="Default Q rule: selection seeds and held-out seeds on both test sets (saved final models).")
    if not tradeoff.empty:
        fig = plots.margin_tradeoff(tradeoff, "Held-out Q-switch models (seeds 5-9, held-out test set): decision margin raised at evaluation time")
        plots.save_figure(fig, "margin_tradeoff", figures_dir)
        summary = tradeoff.groupby("margin")[["goal_rate", "agent_share", "baseline_goal_rate"]].agg(["mean", "std"]).round(3)
        summary.columns = [f"{a}_{b}" for a, b in summary.columns]
        analysis.write_table(summary.reset_index(), "margin_tradeoff", _tables(figures_dir), caption="pi^c against the decision margin (evaluation only).")
    return table, verdict, tradeoff, sentence


def agent_share_table(profile: str, data_dir: str, figures_dir: str) -> pd.DataFrame:
    """The agent share under each reading of "over 90 % baseline steps" (see ``agent_share_definitions``)."""
    from shadowrl.report.reproduction import SHARE_CLAIMS

    exps = list(SHARE_CLAIMS)
    table = agent_share_definitions(analysis.load_eval(profile, exps, data_dir), analysis.load_train(profile, exps, data_dir))
    analysis.write_table(table, "agent_share_definitions", _tables(figures_dir), caption=f"Agent share by definition; {analysis.run_facts(profile, exps, data_dir)}.")
    return table


def report_path(profile: str, figures_dir: str) -> str:
    """Where the report goes: beside ``figures_dir`` for the shipped profile (``figures/`` -> the repository's
    ``REPRODUCTION.md``), inside it for any other (``figures/quick/REPRODUCTION.md``), so no profile
    overwrites the shipped report."""
    if profiles.load(profile).name == profiles.SHIPPED_PROFILE:
        return os.path.join(os.path.dirname(os.path.abspath(figures_dir)), "REPRODUCTION.md")
    return os.path.join(figures_dir, "REPRODUCTION.md")


def writes_readme(profile: str, figures_dir: str) -> bool:
    """Only the shipped profile, regenerated into the repository's own figures/, rewrites the README's numbers."""
    return profiles.load(profile).name == profiles.SHIPPED_PROFILE and os.path.abspath(figures_dir) == REPO_FIGURES


DEFAULT_AGENT_DECISION_VARIANT = "td3_invert_linear"
"""The ``ad_confirm`` variant that is the library's agent-decision default (``AgentDecisionTD3``; the rule that
picks it is in docs/decisions.md, "The library's defaults")."""


def reproduction(profile: str, data_dir: str, figures_dir: str, heatmap_seed_stats: Optional[pd.DataFrame] = None) -> pd.DataFrame:
    """The reproduction table, and the report at :func:`report_path` (the root ``REPRODUCTION.md`` for the shipped
    profile). The README's generated numbers follow once every notebook has run (``notebooks.regenerate``).

    ``heatmap_seed_stats``: :func:`heatmap_seed_stats` (one row per seed, over several scenarios).
    """
    exps = list(CLAIM_EXPERIMENTS)
    ev = analysis.load_eval(profile, exps, data_dir)
    tr = analysis.load_train(profile, exps, data_dir)
    curves = paper_curves_or_none(data_dir)
    table = reproduction_table(ev, tr, heatmap_seed_stats, curves)
    prof = profiles.load(profile)
    facts = analysis.run_facts(profile, exps, data_dir)
    analysis.write_table(table, "reproduction", _tables(figures_dir), caption=f"Claims of the paper's results section at {facts}.")
    test_episodes = prof.config(exps[0]).test_episodes
    per_seed, signature_table = per_seed_final(profile, data_dir, figures_dir, ev)
    share = agent_share_table(profile, data_dir, figures_dir)
    compute = compute_table(profile, data_dir, figures_dir)
    trend = trend_table(ev)  # the notebook's learning_trend() writes it as a table
    held, verdict, tradeoff, sentence = heldout_confirmation(data_dir, figures_dir)
    if held.empty:
        heldout = verdict
    else:
        tsum = tradeoff.groupby("margin")[["goal_rate", "agent_share"]].mean().round(3).reset_index()
        heldout = HELDOUT_TEMPLATE.format(quorum=math.ceil(SEED_QUORUM * 5), table=held.to_markdown(index=False), verdict=verdict,
                                          tradeoff=sentence, tradeoff_table=tsum.to_markdown(index=False))
    from shadowrl.report import screening
    from shadowrl.report.reproduction import summary_table

    confirm_table, confirm_verdicts, _, _ = screening.confirmation(data_dir)
    summary = summary_table(table, confirm_table, confirm_verdicts, DEFAULT_AGENT_DECISION_VARIANT)
    analysis.write_table(summary, "reproduction_summary", _tables(figures_dir),
                         caption="The paper's claims: the paper's number, ours with its literal reading and with the package's default.")
    agent_decision = agent_decision_section(data_dir)
    calibration_text = calibration_section(data_dir, figures_dir, curves)
    final = analysis.final_evals(ev)
    baseline_goal = float(final[(final.experiment == "agent_only_sparse_eps002") & (final.policy == "baseline")].goal_rate.mean())
    report = REPORT_TEMPLATE.format(profile=prof.name, facts=facts, table=table.to_markdown(index=False), test_episodes=test_episodes,
                                    compute=compute.to_markdown(index=False), compute_profiles=compute_by_profile(data_dir, figures_dir).to_markdown(index=False), trend=trend.to_markdown(index=False),
                                    per_seed=per_seed.to_markdown(index=False), tolerance=SIGNATURE_TOLERANCE,
                                    signatures=signature_table.round(3).to_markdown(index=False), quorum_pct=f"{SEED_QUORUM:.0%}",
                                    window_pct=f"{TREND_WINDOW:.0%}", rising=analysis.RISING, share_table=share.to_markdown(index=False),
                                    heldout=heldout, baseline_goal=baseline_goal, summary=summary.to_markdown(index=False),
                                    default_variant=DEFAULT_AGENT_DECISION_VARIANT, calibration=calibration_text,
                                    agent_decision=agent_decision)
    # the whole text first, then one write: a failure above leaves the old report in place
    with open(report_path(profile, figures_dir), "w") as f:
        f.write(report)
    return table


AGENT_DECISION_TEMPLATE = """The claims above use the shipped agent-decision runs: {frozen} of their {runs} runs end frozen (test-set
agent share exactly 0 or exactly 1 at each of the last three evaluations: {at_baseline} at π^b, {taken_over} with the agent). The paper's text
admits several implementations (issue 12); each is a variant of the study profile `{study}`, screened on
seeds 0-2 at {screen_steps:,} steps against the `{shipped}` run of the same seed read at the same step, by a
criterion written before the runs (docs/decisions.md, "Agent decision: screening the readings"; details and
per-seed curves in notebook 09). {screen_note}.

{screen_table}

**Confirmation** (`{confirm}`: the screen's choice, or its leader confirmed early, on seeds 5-9, the held-out
test set, every agent-decision experiment; criterion in docs/decisions.md). {confirm_note}

{confirm_tables}"""


def _screen_table(table: pd.DataFrame) -> str:
    """The screen's summary for the report: short stages, and the reasons below the table."""
    from shadowrl.report import screening

    if not len(table):
        return ""
    compact, reasons = screening.compact_stages(table[screening.SUMMARY_COLUMNS])
    return compact.to_markdown(index=False) + ("\n\nWhy each stage:\n\n" + reasons if reasons else "")


def agent_decision_section(data_dir: str) -> str:
    """The REPRODUCTION.md section on the agent-decision screen and confirmation, generated from the study runs."""
    from shadowrl.report import screening

    prof = profiles.load(screening.SCREEN_PROFILE)
    try:
        table, note, _ = screening.study_summary(prof, data_dir)
    except analysis.MissingResultsError as exc:
        return f"The screen needs the `{profiles.SHIPPED_PROFILE}` runs as its control: {exc}"
    shipped = [n for n, c in registry.EXPERIMENTS.items() if c.switch == "agent"]
    shipped_runs = screening.per_run(analysis.load_eval(profiles.SHIPPED_PROFILE, shipped, data_dir).assign(variant="shipped"))
    confirm_table, verdicts, _, confirm_note = screening.confirmation(data_dir, screen=table)
    confirm_tables = "" if confirm_table.empty else confirm_table.to_markdown(index=False) + "\n\n" + verdicts.to_markdown(index=False)
    return AGENT_DECISION_TEMPLATE.format(
        frozen=int(shipped_runs.frozen.sum()), runs=len(shipped_runs), at_baseline=int((shipped_runs.frozen_at == "π^b").sum()),
        taken_over=int((shipped_runs.frozen_at == "agent").sum()),
        study=prof.name, screen_steps=max(prof.config(n).total_steps for n in prof.names()), shipped=profiles.SHIPPED_PROFILE,
        screen_note=note[0].upper() + note[1:], screen_table=_screen_table(table),
        confirm=screening.CONFIRM_PROFILE, confirm_note=confirm_note, confirm_tables=confirm_tables).rstrip() + "\n"


CALIBRATION_TEMPLATE = """## Calibration past 10⁵ steps

Our agent-only DDPG (dense, ε = 0.2) and plain Q switch (sparse, ε = 0.02) run to 3·10⁵ steps on held-out seeds
5-7 and the held-out test set (profile `calibration`), beside the paper's Fig. 2 and Fig. 4 curves on its grid.
The criterion was written before the runs (docs/decisions.md, "Calibration past 10⁵ steps"): at each judged step
(1.8·10⁵, 2.4·10⁵, 3·10⁵) a seed is in, below or above the paper's mean ± 2 std (clipped to [0, 1]); *tracks the
paper* if at least 2 of 3 seeds are in the band at every judged step, *below* (*above*) if at least 2 of 3 are
below (above) at two or more judged steps, *partly* otherwise. {status}

{verdicts}
{table}
"""


def calibration_section(data_dir: str, figures_dir: str, curves: Optional[pd.DataFrame]) -> str:
    """REPRODUCTION.md's calibration section (issue 25): table, figure and the pre-declared verdict, from the runs there are."""
    from shadowrl.report import calibration

    if curves is None:
        return "## Calibration past 10⁵ steps\n\nThe paper's curves (`data/paper/curves.csv`) are missing, so there is nothing to calibrate against.\n"
    prof = profiles.load(calibration.PROFILE)
    done, total = len(analysis.done_runs(prof, data_dir)), sum(len(prof.config(n).seeds) for n in prof.names())
    status = (f"{done} of {total} runs are done" + ("." if done == total else
              f"; make the rest with `python -m shadowrl sweep --profile {prof.name}` (about 1 core-hour each here)."))
    table = calibration.calibration_table(data_dir, curves)
    if table.empty:
        return CALIBRATION_TEMPLATE.format(status=status, verdicts="No run has landed yet.", table="")
    summary = calibration.summary(table)
    analysis.write_table(summary, "calibration", _tables(figures_dir), caption="Our seeds against the paper's mean ± 2 std on its grid (issue 25).")
    fig = plots.calibration(calibration.per_seed_curves(data_dir), table, curves, calibration.POLICY,
                            f"Calibration: {analysis.run_facts(calibration.PROFILE, list(calibration.POLICY), data_dir)}")
    plots.save_figure(fig, "calibration", figures_dir)
    return CALIBRATION_TEMPLATE.format(status=status, verdicts="\n".join(f"- {line}" for line in calibration.verdict_lines(table)),
                                       table="\n" + summary.to_markdown(index=False) + "\n\nFigure `figures/calibration.png`: every seed's "
                                             "curve beside the paper's mean, its ± 1 std and the ± 2 std band.\n")


def _default_placement(config) -> bool:
    """Is the config's reach-avoid env the default one but for its reward and ε?"""
    from shadowrl.tasks import reach_avoid

    return all(config.task_options[k] == v for k, v in reach_avoid.OPTIONS.items() if k not in reach_avoid.LEGACY_FIELDS)


def per_seed_final(profile: str, data_dir: str, figures_dir: str, eval_df: Optional[pd.DataFrame] = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Each claim's final numbers seed by seed, with the constant action pi^a matches (and the signatures used)."""
    exps = list(CLAIM_EXPERIMENTS)
    ev = analysis.load_eval(profile, exps, data_dir) if eval_df is None else eval_df
    prof = profiles.load(profile)
    signature_table = constant_action_signatures(prof.config(exps[0]).test_episodes, sorted({prof.config(e).option("epsilon") for e in exps}))
    # the signatures are of the default obstacle placement; an experiment with its own gets no match column
    signatures = {e: signature_table[signature_table.epsilon == prof.config(e).option("epsilon")] for e in exps if _default_placement(prof.config(e))}
    per_seed = per_seed_table(ev, signatures)
    analysis.write_table(per_seed, "per_seed_final", _tables(figures_dir),
                         caption=f"Final evaluation of each claim's policy, seed by seed, at {analysis.run_facts(profile, exps, data_dir)}.")
    return per_seed, signature_table


SATURATED_ACTIONS = ((1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0))


def constant_action_signatures(test_episodes: int, epsilons: Sequence[float]) -> pd.DataFrame:
    """Mean final distance and collision rate of each constant corner action on the test set, per ε.

    A trained pi^a that ends with the same two numbers has, in effect, stopped looking at its input.
    """
    rows = []
    for eps in epsilons:
        evaluator = ScenarioEvaluator(_env_fn(eps), make_test_set(_env_fn(eps), test_episodes))
        for a in SATURATED_ACTIONS:
            action = np.asarray(a)
            s = evaluator.run(lambda obs, action=action: (np.tile(action, (len(obs), 1)), np.ones(len(obs), dtype=bool))).summary()
            rows.append({"epsilon": eps, "action": f"({a[0]:+g}, {a[1]:+g})", "final_distance": s["final_distance"],
                         "collision_rate": s["collision_rate"], "goal_rate": s["goal_rate"]})
    return pd.DataFrame(rows)


def learning_trend(profile: str, data_dir: str, figures_dir: str) -> pd.DataFrame:
    """Whether each claim's learning curve is still rising at the end of the budget (see ``trend_table``)."""
    exps = list(CLAIM_EXPERIMENTS)
    trend = trend_table(analysis.load_eval(profile, exps, data_dir))
    analysis.write_table(trend, "learning_trend", _tables(figures_dir),
                         caption=f"Goal rate and return in the last two {TREND_WINDOW:.0%} windows of training; {analysis.run_facts(profile, exps, data_dir)}.")
    return trend


def _short_commits(commits: pd.Series) -> str:
    return ", ".join(sorted({str(c)[:7] for c in commits}))


def compute_table(profile: str, data_dir: str, figures_dir: str) -> pd.DataFrame:
    """Core-hours and wall time per experiment, read from every run's meta.json."""
    meta = analysis.load_meta(profile, list(registry.EXPERIMENTS), data_dir)
    table = meta.groupby("experiment").agg(runs=("seed", "count"), steps_per_run=("steps", "mean"), steps_total=("steps", "sum"), wall_time_s_mean=("wall_time_s", "mean"),
                                           core_hours=("wall_time_s", lambda s: s.sum() / 3600), steps_per_s_mean=("steps_per_s", "mean"),
                                           commits=("git_commit", _short_commits)).reset_index()
    # The TOTAL row averages over all runs where the column is per run, and sums where it is a total.
    total = pd.DataFrame([{"experiment": "TOTAL", "runs": table.runs.sum(), "steps_per_run": meta.steps.mean(), "steps_total": meta.steps.sum(),
                           "wall_time_s_mean": meta.wall_time_s.mean(), "core_hours": table.core_hours.sum(),
                           "steps_per_s_mean": meta.steps_per_s.mean(), "commits": _short_commits(meta.git_commit)}])
    table = pd.concat([table, total], ignore_index=True).round(2)
    analysis.write_table(table, "compute", _tables(figures_dir), caption="Compute per experiment (one core per run), from meta.json.")
    return table


def compute_by_profile(data_dir: str, figures_dir: str) -> pd.DataFrame:
    """Core-hours of every profile with finished runs in ``data_dir`` (the shipped one, the studies, the
    confirmations, the peers), read from each done run's meta.json; a TOTAL row sums them."""
    rows = []
    for name in profiles.available():
        prof = profiles.load(name)
        done = analysis.done_runs(prof, data_dir)
        if not done:
            continue
        metas = [analysis.run_meta(path) for _, _, path in done]
        rows.append({"profile": prof.name, "runs done": len(done), "runs in profile": sum(len(prof.config(n).seeds) for n in prof.names()),
                     "steps_total": int(sum(m["steps"] for m in metas)), "core_hours": sum(m["wall_time_s"] for m in metas) / 3600})
    table = pd.DataFrame(rows)
    if len(table):
        table = pd.concat([table, pd.DataFrame([{"profile": "TOTAL", "runs done": table["runs done"].sum(), "runs in profile": table["runs in profile"].sum(),
                                                 "steps_total": table.steps_total.sum(), "core_hours": table.core_hours.sum()}])], ignore_index=True).round(2)
    analysis.write_table(table, "compute_by_profile", _tables(figures_dir), caption="Compute per profile (one core per run), from the meta.json of every done run.")
    return table


def ratio_reading_sentence(stats: pd.DataFrame) -> str:
    """A generated sentence on the paper's ratio reading of Fig. 5 against the switch's real rule, per seed."""
    agree = ", ".join(f"{v:.0%}" for v in stats.ratio_reading_agrees)
    neg = ", ".join(f"{v:.0%}" for v in stats.q_baseline_negative)
    return (f"Q(s,a^b) < 0 at {neg} of the grid positions (seeds {', '.join(map(str, stats.seed))}); the ratio reading "
            f"'agent acts where Q(s,a^a)/Q(s,a^b) > 1' agrees with the switch's decision at {agree} of them.")


def reproduction_table_from_file(figures_dir: str) -> pd.DataFrame:
    """The reproduction table that :func:`reproduction` wrote into ``figures_dir/tables``."""
    return pd.read_csv(os.path.join(_tables(figures_dir), "reproduction.csv"))


def fig5_beside_paper(profile: str, data_dir: str, figures_dir: str, seed: int = 0, grid_size: int = HEATMAP_GRID):
    """The paper's Fig. 5 beside our Q-switch ratio map of ``seed`` on the paper's layout (``PAPER_FIG5_SCENARIO``)."""
    exp = registry.HEATMAP_EXPERIMENT
    config = profiles.load(profile).config(exp)
    grid = decision_grid(CombinedPolicy(load_model(profile, exp, seed, data_dir)[0]), PAPER_FIG5_SCENARIO, config.option("epsilon"), n=grid_size)
    paper_png = paper_curves.fig5_image(data_dir)
    fig = plots.beside_paper(grid, config.option("epsilon"), paper_png, f"Fig. 5 beside ours ({exp}, seed {seed}); {analysis.run_facts(profile, [exp], data_dir)}")
    plots.save_figure(fig, "fig5_beside_paper", figures_dir)
    return fig
