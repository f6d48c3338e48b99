"""Choose on one set of seeds, show on another: the held-out check of the default Q rule.

The default Q rule was chosen on seeds 0 and 1 (docs/q_switch.md), which are two of the five seeds
of the ``reduced`` profile. The ``q_heldout`` profile trains it again on seeds 5-9 and evaluates it
on a test set that no choice saw (scenario seeds from 2,000,000). This module reads both, evaluates
the saved models crosswise on the other test set, and sweeps the decision margin at evaluation time
only (no retraining). It reads files and evaluates saved models; it never trains.
"""

from __future__ import annotations

import dataclasses
from functools import partial
from typing import Any, Optional, Sequence

import pandas as pd

from shadowrl.evaluation import TEST_SEED_OFFSET
from shadowrl.experiments import profiles
from shadowrl.report import analysis
from shadowrl.report.common import tables_dir
from shadowrl.report.models import evaluate_combined, stored_evaluation
from shadowrl.report.paths import template
from shadowrl.report.spec import Count, PerSeed, Spread, Table, Value
from shadowrl.report.study import quorum, waiting, write_study_file
from shadowrl.shadow.combined import CombinedPolicy

EXPERIMENT = "q_switch_sparse_eps002"
SELECTION_PROFILE = "reduced"
"""Seeds 0-4; the rule was chosen on seeds 0-1 of these."""
HELDOUT_PROFILE = "q_heldout"
"""Seeds 5-9, held-out test set."""

MARGINS = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0)
"""Decision margins (return units) for the evaluation-time trade-off."""


def evaluate_models(
    profile: str, seeds: Sequence[int], data_dir: str, test_seed_offset: int, margin: Optional[float] = None, experiment: str = EXPERIMENT
) -> pd.DataFrame:
    """pi^c and pi^b of saved Q-switch models on the test set drawn from ``test_seed_offset``, one row per seed.

    ``margin`` replaces the rule's decision margin for this evaluation only. Each row is a stored evaluation
    (:func:`shadowrl.report.models.stored_evaluation`), shipped in the run's folder.
    """
    arguments = {"test_seed_offset": int(test_seed_offset), "margin": None if margin is None else float(margin)}
    rows = []
    for seed in seeds:
        evaluate = partial(_evaluate_model, profile, experiment, seed, data_dir, test_seed_offset, margin)
        row = stored_evaluation(profile, experiment, seed, data_dir, "combined_policy", arguments, evaluate)
        rows.append({"seed": seed, "margin": float(row["margin_used"]), **{k: float(row[k]) for k in EVALUATED}})
    return pd.DataFrame(rows)


EVALUATED = ("goal_rate", "return_mean", "agent_share", "baseline_goal_rate", "baseline_return")
"""What a stored evaluation of π^c keeps (here beside the margin used; the η trade-off's beside its η): its goal rate,
return and agent share, and π^b's on the same starts."""


def evaluated(c: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """:data:`EVALUATED` of π^c's and π^b's numbers (:func:`shadowrl.report.models.evaluate_combined`)."""
    return {**{k: c[k] for k in EVALUATED[:3]}, "baseline_goal_rate": b["goal_rate"], "baseline_return": b["return_mean"]}


def _evaluate_model(profile: str, experiment: str, seed: int, data_dir: str, test_seed_offset: int, margin: Optional[float]) -> dict[str, Any]:
    def with_margin(model: Any) -> CombinedPolicy:
        if margin is not None:
            model.q_rule = dataclasses.replace(model.q_rule, margin=float(margin))
        return CombinedPolicy(model)

    model, c, b = evaluate_combined(profile, experiment, seed, data_dir, test_seed_offset, with_margin)
    return {"margin_used": float(model.q_rule.margin), **evaluated(c, b)}


HELDOUT = Table(
    "heldout_q_switch",
    "Default Q rule: selection seeds and held-out seeds on both test sets (saved final models).",
    (
        Spread("π^c goal rate", "goal_rate"),
        PerSeed("goal_rate"),
        Count("seeds above π^b", lambda g: (g.goal_rate > g.baseline_goal_rate).sum()),
        Value("π^b goal rate", lambda g: g.baseline_goal_rate.mean(), 2),
        Spread("agent share", "agent_share"),
    ),
)
"""Per seed set and test set: π^c's goal rate (mean, std and per seed), seeds above π^b, π^b's, the agent's share."""
render_heldout = HELDOUT.render


def heldout_table(data_dir: str) -> tuple[pd.DataFrame, str]:
    """The two seed sets side by side, each on both test sets (:data:`HELDOUT`'s numbers), and the verdict of the
    pre-declared criterion.

    Every cell evaluates the saved final models. (The last row of ``eval.csv`` is written at the
    final step's callback, one gradient step before the model is saved, so it can differ a little.) Without the
    held-out runs in ``data_dir``: an empty table, and their one progress line.
    """
    if wait := waiting(data_dir, HELDOUT_PROFILE):
        return pd.DataFrame(), wait
    sel, held = (profiles.load(p).config(EXPERIMENT) for p in (SELECTION_PROFILE, HELDOUT_PROFILE))
    sel_seeds, held_seeds = (f"{min(c.seeds)}-{max(c.seeds)}" for c in (sel, held))
    default_ts, held_ts = f"default (seeds {TEST_SEED_OFFSET:,}+)", f"held out (seeds {held.test_seed_offset:,}+)"
    cells = [  # (seeds, rule chosen on them, test set) and the saved models' evaluations there
        ((sel_seeds, "on seeds 0-1 of these", default_ts), evaluate_models(SELECTION_PROFILE, sel.seeds, data_dir, TEST_SEED_OFFSET)),
        ((sel_seeds, "on seeds 0-1 of these", held_ts), evaluate_models(SELECTION_PROFILE, sel.seeds, data_dir, held.test_seed_offset)),
        ((held_seeds, "no", held_ts), evaluate_models(HELDOUT_PROFILE, held.seeds, data_dir, held.test_seed_offset)),
        ((held_seeds, "no", default_ts), evaluate_models(HELDOUT_PROFILE, held.seeds, data_dir, TEST_SEED_OFFSET)),
    ]
    table = HELDOUT.numbers((dict(zip(("seeds", "rule chosen on them", "test set"), keys)), df) for keys, df in cells)
    sel_default, held_held = cells[0][1], cells[2][1]
    k = int((held_held.goal_rate > held_held.baseline_goal_rate).sum())
    need = quorum(len(held_held))  # confirmed if pi^c beats pi^b on the held-out test set in 4 of 5 held-out seeds
    lo, hi = sel_default.goal_rate.min(), sel_default.goal_rate.max()
    in_range = lo <= held_held.goal_rate.mean() <= hi
    ok = k >= need and in_range
    verdict = (
        f"**{'confirmed' if ok else 'not confirmed'}**: π^c beats π^b on the held-out test set in {k} of {len(held_held)} held-out seeds "
        f"(criterion: at least {need}); held-out mean goal rate {held_held.goal_rate.mean():.2f}, "
        f"{'inside' if in_range else 'outside'} the range of seeds {sel_seeds} on the default test set ({lo:.2f}-{hi:.2f})."
    )
    return table, verdict


def margin_tradeoff(data_dir: str, margins: Sequence[float] = MARGINS) -> pd.DataFrame:
    """Held-out models on the held-out test set with the decision margin raised at evaluation time only."""
    cfg = profiles.load(HELDOUT_PROFILE).config(EXPERIMENT)
    return pd.concat([evaluate_models(HELDOUT_PROFILE, cfg.seeds, data_dir, cfg.test_seed_offset, margin=m) for m in margins], ignore_index=True)


def tradeoff_summary(tradeoff: pd.DataFrame, share_target: float = 0.1) -> str:
    """One generated sentence: the best mean goal rate among margins whose mean agent share is below the target."""
    g = tradeoff.groupby("margin")[["goal_rate", "agent_share", "baseline_goal_rate"]].mean().reset_index()
    base = float(g.baseline_goal_rate.iloc[0])
    zero = g.iloc[0]
    under = g[g.agent_share < share_target]  # some margin does, on the closed study's models
    best = under.loc[under.goal_rate.idxmax()]
    return (
        f"At margin {zero.margin:g} π^c reaches {zero.goal_rate:.2f} with agent share {zero.agent_share:.2f}. The best margin with a mean "
        f"agent share under {share_target:.0%} is {best.margin:g}: goal rate {best.goal_rate:.2f}, agent share {best.agent_share:.2f} "
        f'(π^b: {base:.2f}), so the paper\'s "over 90 % baseline steps" {"comes" if best.goal_rate > base else "does not come"} '
        f"with a goal rate above π^b's."
    )


def heldout_confirmation(data_dir: str, figures_dir: str, profile: str) -> tuple[pd.DataFrame, str, pd.DataFrame, str]:
    """The held-out check of the default Q rule and its margin trade-off (table, verdict, trade-off, sentence).

    Writes ``tables/heldout_q_switch`` and ``margin_tradeoff`` (figure and table), and the study file
    ``reproduction/heldout_q_switch.md``: notebook 05 computes it, so it is the file's one writer. Without the
    held-out runs in ``data_dir``: empty tables, and their one progress line as the verdict and the study's text.
    """
    from shadowrl.report import plots

    table, verdict = heldout_table(data_dir)
    tradeoff, sentence, text = table, "", verdict
    if not table.empty:
        tradeoff = margin_tradeoff(data_dir)
        sentence = tradeoff_summary(tradeoff)
        HELDOUT.write(table, figures_dir)
        fig = plots.margin_tradeoff(tradeoff, "Held-out Q-switch models (seeds 5-9, held-out test set): decision margin raised at evaluation time")
        plots.save_figure(fig, "margin_tradeoff", figures_dir)
        columns = ["goal_rate", "agent_share", "baseline_goal_rate"]
        summary = analysis.mean_std(tradeoff.groupby("margin")[columns]).round(3)[[f"{c}_{s}" for c in columns for s in ("mean", "std")]]
        analysis.write_table(
            summary.reset_index(), "margin_tradeoff", tables_dir(figures_dir), caption="pi^c against the decision margin (evaluation only)."
        )
        text = template("heldout_q_switch").format(
            quorum=quorum(5),
            table=render_heldout(table).to_markdown(index=False),
            verdict=verdict,
            tradeoff=sentence,
            tradeoff_table=tradeoff.groupby("margin")[["goal_rate", "agent_share"]].mean().round(3).reset_index().to_markdown(index=False),
        )
    write_study_file(profile, figures_dir, "heldout_q_switch", template("study_heldout_q_switch").format(heldout=text))
    return table, verdict, tradeoff, sentence
