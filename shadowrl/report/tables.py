"""Notebook 8: the summary tables (final performance, agent shares, per seed, learning trend, compute)."""

from __future__ import annotations

import functools
import os
from typing import Optional, Sequence

import numpy as np
import pandas as pd

from shadowrl.evaluation import ScenarioEvaluator, make_test_set
from shadowrl.experiments import cache, profiles, registry
from shadowrl.report import analysis, plots
from shadowrl.report.common import reach_avoid_env, tables_dir
from shadowrl.report.reproduction import (
    CLAIM_EXPERIMENTS,
    SHARE_CLAIMS,
    TREND_WINDOW,
    agent_share_definitions,
    per_seed_table,
    render_share_definitions,
    trend_table,
)
from shadowrl.report.spec import Study

FINAL_PERFORMANCE_METRICS = {"return": ("return_mean", 1), "goal rate": ("goal_rate", 2), "agent share": ("agent_share", 2)}
"""``final_performance``'s columns: the evaluation metric each holds (a mean over seeds, with its ``std``), and its digits."""


def render_final_performance(numbers: pd.DataFrame) -> pd.DataFrame:
    """``final_performance`` as read: "mean ± std" cells."""
    return analysis.render_spreads(numbers, {column: digits for column, (_, digits) in FINAL_PERFORMANCE_METRICS.items()})


def summary_tables(profile: str, data_dir: str, figures_dir: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    exps = list(registry.EXPERIMENTS)
    ev = analysis.load_eval(profile, exps, data_dir)
    summary = analysis.summary_table(ev)
    numbers = pd.DataFrame({"experiment": summary.experiment, "policy": summary.policy, "seeds": summary.seeds, "steps": summary.timesteps})
    for column, (metric, _) in FINAL_PERFORMANCE_METRICS.items():
        numbers[column] = summary[f"{metric}_mean"]
        numbers[column + analysis.STD] = summary[f"{metric}_std"].fillna(0)  # one seed: "± 0.00", as this table always showed
    facts = analysis.run_facts(profile, exps, data_dir)
    caption = f"Final test-set performance, mean ± std over seeds; {facts}."
    analysis.write_table(numbers, "final_performance", tables_dir(figures_dir), caption=caption, render=render_final_performance)
    iqm = analysis.iqm_table(ev, "goal_rate").round(3)
    analysis.write_table(
        iqm, "final_goal_rate_iqm", tables_dir(figures_dir), caption="Final goal rate: IQM over seeds with 95 % stratified bootstrap CI (rliable)."
    )
    plots.save_figure(plots.bar_summary(summary, "goal_rate", f"Final goal rate per experiment; {facts}"), "final_goal_rates", figures_dir)
    return render_final_performance(numbers), iqm


def agent_share_table(profile: str, data_dir: str, figures_dir: str) -> pd.DataFrame:
    """The agent share under each reading of "over 90 % baseline steps" (see ``agent_share_definitions``)."""
    exps = list(SHARE_CLAIMS)
    numbers = agent_share_definitions(analysis.load_eval(profile, exps, data_dir), analysis.load_train(profile, exps, data_dir))
    caption = f"Agent share by definition; {analysis.run_facts(profile, exps, data_dir)}."
    analysis.write_table(numbers, "agent_share_definitions", tables_dir(figures_dir), caption=caption, render=render_share_definitions)
    return render_share_definitions(numbers)


def _default_placement(config) -> bool:
    """Is the config's reach-avoid env the default one but for its reward and ε?"""
    from shadowrl.tasks import reach_avoid

    return all(config.task_options[k] == v for k, v in reach_avoid.OPTIONS.items() if k not in reach_avoid.LEGACY_FIELDS)


def per_seed_final(profile: str, data_dir: str, figures_dir: str, eval_df: Optional[pd.DataFrame] = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Each claim's final numbers seed by seed, with the constant action pi^a matches (and the signatures used)."""
    exps = list(CLAIM_EXPERIMENTS)
    ev = analysis.load_eval(profile, exps, data_dir) if eval_df is None else eval_df
    prof = profiles.load(profile)
    epsilons = sorted({prof.config(e).option("epsilon") for e in exps})
    signature_table = constant_action_signatures(prof.config(exps[0]).test_episodes, epsilons, data_dir)
    # the signatures are of the default obstacle placement; an experiment with its own gets no match column
    signatures = {e: signature_table[signature_table.epsilon == prof.config(e).option("epsilon")] for e in exps if _default_placement(prof.config(e))}
    per_seed = per_seed_table(ev, signatures)
    analysis.write_table(
        per_seed,
        "per_seed_final",
        tables_dir(figures_dir),
        caption=f"Final evaluation of each claim's policy, seed by seed, at {analysis.run_facts(profile, exps, data_dir)}.",
    )
    return per_seed, signature_table


SATURATED_ACTIONS = ((1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0))
SIGNATURE_FIELDS = ("final_distance", "collision_rate", "goal_rate")
"""What a constant action's signature keeps of its test-set summary."""


def constant_action_signatures(test_episodes: int, epsilons: Sequence[float], data_dir: Optional[str] = None) -> pd.DataFrame:
    """Mean final distance and collision rate of each constant corner action on the test set, per ε.

    A trained pi^a that ends with the same two numbers has, in effect, stopped looking at its input. With ``data_dir``
    each row is computed once and kept as data beside π^b's evaluations (:func:`models.stored_baseline_evaluation`):
    each costs 20,000 env steps, and they depend on nothing but the env and its test set.
    """
    return _signatures(int(test_episodes), tuple(float(e) for e in epsilons), data_dir).copy()


@functools.lru_cache(maxsize=8)
def _signatures(test_episodes: int, epsilons: tuple[float, ...], data_dir: Optional[str]) -> pd.DataFrame:
    """Memoised: the report asks for the same signatures twice per kernel."""
    from shadowrl.report.models import stored_baseline_evaluation

    rows = []
    for eps in epsilons:
        for a in SATURATED_ACTIONS:

            def fly(eps: float = eps, action: np.ndarray = np.asarray(a)) -> dict[str, float]:
                evaluator = ScenarioEvaluator(reach_avoid_env(eps), make_test_set(reach_avoid_env(eps), test_episodes))
                s = evaluator.run(lambda obs: (np.tile(action, (len(obs), 1)), np.ones(len(obs), dtype=bool))).summary()
                return {k: float(s[k]) for k in SIGNATURE_FIELDS}

            label = f"({a[0]:+g}, {a[1]:+g})"
            arguments = {"epsilon": eps, "episodes": test_episodes}
            s = fly() if data_dir is None else stored_baseline_evaluation("reach_avoid", f"constant action {label}", arguments, fly, data_dir)
            rows.append({"epsilon": eps, "action": label, **{k: s[k] for k in SIGNATURE_FIELDS}})
    return pd.DataFrame(rows)


def learning_trend(profile: str, data_dir: str, figures_dir: str) -> pd.DataFrame:
    """Whether each claim's learning curve is still rising at the end of the budget (see ``trend_table``)."""
    exps = list(CLAIM_EXPERIMENTS)
    trend = trend_table(analysis.load_eval(profile, exps, data_dir))
    analysis.write_table(
        trend,
        "learning_trend",
        tables_dir(figures_dir),
        caption=f"Goal rate and return in the last two {TREND_WINDOW:.0%} windows of training; {analysis.run_facts(profile, exps, data_dir)}.",
    )
    return trend


def _short_commits(commits: pd.Series) -> str:
    return ", ".join(sorted({str(c)[:7] for c in commits}))


COMPUTE_COLUMNS = {
    "runs": ("seed", "count"),
    "steps_per_run": ("steps", "mean"),
    "steps_total": ("steps", "sum"),
    "wall_time_s_mean": ("wall_time_s", "mean"),
    "core_hours": ("wall_time_s", lambda s: s.sum() / 3600),
    "steps_per_s_mean": ("steps_per_s", "mean"),
    "commits": ("git_commit", _short_commits),
}
"""``compute``'s columns, each aggregated over the runs of an experiment, and over all runs for the TOTAL row: a mean
where the column is per run, a sum where it is a total."""


def compute_table(profile: str, data_dir: str, figures_dir: str) -> pd.DataFrame:
    """Core-hours and wall time per experiment, read from every run's meta.json, and a TOTAL row over all runs."""
    meta = analysis.load_meta(profile, list(registry.EXPERIMENTS), data_dir)
    groups = (meta.groupby("experiment"), meta.assign(experiment="TOTAL").groupby("experiment"))
    table = pd.concat([g.agg(**COMPUTE_COLUMNS).reset_index() for g in groups], ignore_index=True).round(2)
    analysis.write_table(table, "compute", tables_dir(figures_dir), caption="Compute per experiment (one core per run), from meta.json.")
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
        metas = [cache.read_meta(path) for _, _, path in done]
        rows.append(
            {
                "profile": prof.name,
                "runs done": len(done),
                "runs in profile": prof.planned_runs(),
                "steps_total": int(sum(m["steps"] for m in metas)),
                "core_hours": sum(m["wall_time_s"] for m in metas) / 3600,
            }
        )
    table = pd.DataFrame(rows)
    if len(table):
        total = {"profile": "TOTAL", **{column: table[column].sum() for column in table.columns[1:]}}
        table = pd.concat([table, pd.DataFrame([total])], ignore_index=True).round(2)
    analysis.write_table(
        table, "compute_by_profile", tables_dir(figures_dir), caption="Compute per profile (one core per run), from the meta.json of every done run."
    )
    return table


def reproduction_table_from_file(figures_dir: str) -> pd.DataFrame:
    """The reproduction table that :func:`reproduction` wrote into ``figures_dir/tables``."""
    return pd.read_csv(os.path.join(tables_dir(figures_dir), "reproduction.csv"))


def fill_compute(data_dir: str, figures_dir: str, prof: Optional[profiles.Profile] = None, **_: object) -> dict[str, str]:
    """The compute study's tables (``tables/compute``, ``compute_by_profile``) as its template shows them."""
    return {
        "compute": compute_table(prof, data_dir, figures_dir).to_markdown(index=False),
        "compute_profiles": compute_by_profile(data_dir, figures_dir).to_markdown(index=False),
    }


STUDY = Study("study_compute", (), fill_compute, document="compute", after="earned_confirm", link="compute")
