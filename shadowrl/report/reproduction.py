"""The reproduction table: each claim of the paper's results section, our number, and a verdict.

Verdict rules are fixed here, before looking at results, so the table cannot be argued into
shape. Every claim's conditions are judged **per seed** (seeds pair across experiments by their
number), and so is its *opposite*, the statement our data would make if it said the reverse:

- *reproduced*: every condition holds in at least ``study.SEED_QUORUM`` of the seeds (4 of 5), and the
  claim's across-seed condition, if it has one (a variance), holds too;
- *contradicted*: the opposite holds in at least ``study.SEED_QUORUM`` of the seeds;
- *partly*: the whole claim holds in at least one seed, or one of its conditions in a quorum;
- *not reproduced*: none of these.

A mean over seeds that split into two groups says little, so the table reports "k of n seeds"
beside each mean. Numbers are final test-set evaluations, mean ± std over seeds.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Optional

import numpy as np
import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis, study
from shadowrl.report import paper as paper_curves

CLAIM_EXPERIMENTS = (
    "agent_only_sparse_eps002",
    "agent_only_sparse_eps02",
    "agent_only_dense_eps002",
    "agent_only_dense_eps02",
    "agent_decision_sparse_eps002",
    "agent_decision_dense_eps02",
    "agent_decision_sparse_eps002_lam2",
    "q_switch_sparse_eps002",
    "q_switch_plain_sparse_eps002",
)
FAIL_GOAL_RATE = 0.05
"""Goal rate at or below which a policy "fails"."""
BASELINE_STEPS = 0.9
"""The paper's "over 90 % baseline steps": agent share below 0.1."""
MATCH = 0.05
"""Goal rates within this of each other "match" (collapse to pi^b)."""
"""Fraction of seeds in which a claim (or its opposite) must hold: 4 of 5."""
NOT_TESTABLE = "not testable at this budget"
"""The verdict where the paper's own curve does not yet satisfy the claim at our step: not reproducing it there says
nothing against the paper (issue 50)."""
VERDICT_ORDER = ("reproduced", "partly", "not reproduced", "contradicted", NOT_TESTABLE)
HEATMAP_MARGIN = 0.1
"""Heatmap claim, per seed: agent share where the baseline is stuck minus elsewhere must exceed this."""
EARLY_FRACTION = 0.2
""""Early in training": the first 20 % of learner steps."""


TREND_POLICY = {e: ("agent" if e.startswith("agent_only") else "combined") for e in CLAIM_EXPERIMENTS}
"""The policy each claim is about: pi^a for agent-only runs, pi^c for the shadow-mode runs."""
TREND_WINDOW = 0.2
"""Fraction of training in each of the two windows the learning trend compares."""


def trend_table(eval_df: pd.DataFrame, window: float = TREND_WINDOW) -> pd.DataFrame:
    """For each claim's experiment: is its headline policy's goal rate still rising at the end of training?"""
    rows = [analysis.learning_trend(eval_df, e, TREND_POLICY[e], window) for e in CLAIM_EXPERIMENTS]
    df = pd.DataFrame([r for r in rows if r.get("seeds")])
    return df.round({f"{m}_{k}": d for m, d in (("goal_rate", 3), ("return_mean", 1)) for k in ("before", "last", "change")})


PER_SEED_METRICS = ("goal_rate", "return_mean", "final_distance", "agent_share")
"""The final metrics listed seed by seed in the report."""


SIGNATURE_TOLERANCE = 0.01
"""A policy "matches" a constant action when its final distance and collision rate are both this close."""


def constant_action_matches(eval_df: pd.DataFrame, experiment: str, signatures: pd.DataFrame) -> str:
    """Per seed, the constant action pi^a's final evaluation matches, or "-", as one string in seed order.

    See :func:`constant_action_per_seed`.
    """
    return ", ".join(constant_action_per_seed(eval_df, experiment, signatures))


def constant_action_per_seed(eval_df: pd.DataFrame, experiment: str, signatures: pd.DataFrame) -> list[str]:
    """Per seed, the constant action whose test-set signature pi^a's final evaluation matches, or "-".

    ``signatures`` has one row per constant action (columns ``action``, ``final_distance``,
    ``collision_rate``), measured on the same test scenarios. A match on both the mean final distance
    and the collision rate over the whole test set is what a policy that ignores its observation
    and outputs that action looks like; it is evidence of a saturated actor, not proof.
    """
    final = analysis.final_evals(eval_df)
    agent = final[(final.experiment == experiment) & (final.policy == "agent")].sort_values("seed")
    out = []
    for _, row in agent.iterrows():
        hit = signatures[
            ((signatures.final_distance - row.final_distance).abs() <= SIGNATURE_TOLERANCE)
            & ((signatures.collision_rate - row.collision_rate).abs() <= SIGNATURE_TOLERANCE)
        ]
        out.append(str(hit.action.iloc[0]) if len(hit) else "-")
    return out


def per_seed_table(eval_df: pd.DataFrame, signatures: Optional[dict[str, pd.DataFrame]] = None) -> pd.DataFrame:
    """For each claim's experiment and headline policy: every seed's final goal rate, return, distance, agent share.

    With ``signatures`` (experiment -> constant-action signatures on its test set), a last column
    names, per seed, the constant action pi^a's final evaluation matches (see ``constant_action_matches``).
    """
    final = analysis.final_evals(eval_df)  # once here; the helpers' own final_evals keeps these rows as they are
    rows = []
    for exp in CLAIM_EXPERIMENTS:
        pol = TREND_POLICY[exp]
        if final[(final.experiment == exp) & (final.policy == pol)].empty:
            continue
        row = {
            "experiment": exp,
            "policy": pol,
            **{m: analysis.per_seed_values(final, exp, pol, m, 1 if m == "return_mean" else 2) for m in PER_SEED_METRICS},
        }
        if signatures is not None and exp in signatures:
            row["pi^a constant action"] = constant_action_matches(final, exp, signatures[exp])
        rows.append(row)
    return pd.DataFrame(rows)


@dataclass
class Claim:
    """One claim with its per-seed evidence; ``verdict`` applies the module's rules."""

    claim: str
    measured: str
    rule: str
    conditions: list[np.ndarray]
    """One boolean array per condition, one entry per seed."""
    opposite: np.ndarray
    opposite_rule: str
    across_seeds: Optional[bool] = None
    """A condition on all seeds together (a variance), or None."""
    paper_budget: str = "not plotted"
    paper_final: str = "not plotted"
    seeds: list[int] = field(default_factory=list)
    paper_holds: Optional[bool] = None
    """Whether the paper's own curve satisfies the claim at our step (its evaluation nearest it, set against our π^b's
    mean where the claim needs π^b, which the paper never plots); None: the paper does not plot what the claim needs."""

    @property
    def n(self) -> int:
        return len(self.seeds)

    @property
    def holds(self) -> np.ndarray:
        return np.logical_and.reduce(self.conditions) if self.conditions else np.zeros(0, dtype=bool)

    def verdict(self) -> str:
        if self.n == 0:
            return "no data"
        quorum = study.quorum(self.n)
        if self.holds.sum() >= quorum and self.across_seeds is not False:
            return "reproduced"
        if self.paper_holds is False:
            return NOT_TESTABLE
        if self.opposite.sum() >= quorum:
            return "contradicted"
        if self.holds.sum() >= 1 or any(c.sum() >= quorum for c in self.conditions) or self.across_seeds:
            return "partly"
        return "not reproduced"

    def row(self) -> dict[str, str]:
        seeds_txt = f"{int(self.holds.sum())} of {self.n}" + (f" (opposite: {int(self.opposite.sum())})" if self.opposite.any() else "")
        return {
            "claim": self.claim,
            "measured": self.measured,
            "seeds where it holds": seeds_txt,
            "paper at our budget": self.paper_budget,
            "paper final": self.paper_final,
            "verdict": self.verdict(),
            "rule": f"{self.rule}; opposite: {self.opposite_rule}",
        }


class _Finals:
    """Final evaluations as per-seed vectors on the seeds common to the experiments a claim uses."""

    def __init__(self, eval_df: pd.DataFrame) -> None:
        self.final = analysis.final_evals(eval_df)
        self.steps = self.final.groupby("experiment").timesteps.max().to_dict()

    def has(self, *exps: str) -> bool:
        return all(e in self.steps for e in exps)

    def seeds(self, *exps: str) -> list[int]:
        sets = [set(self.final[self.final.experiment == e].seed) for e in exps]
        return sorted(set.intersection(*sets)) if sets else []

    def vec(self, exp: str, pol: str, metric: str, seeds: list[int]) -> np.ndarray:
        f = self.final[(self.final.experiment == exp) & (self.final.policy == pol)].set_index("seed")[metric]
        return f.reindex(seeds).to_numpy(dtype=float)

    def fmt(self, exp: str, pol: str, metric: str, digits: int = 2) -> str:
        v = self.final[(self.final.experiment == exp) & (self.final.policy == pol)][metric]
        return analysis.format_spread(v, digits) if len(v) else "n/a"


def _paper_text(curves: Optional[pd.DataFrame], parts: list[tuple[str, str, str, str]], step: Optional[int]) -> str:
    """The paper's value(s) at ``step`` (nearest evaluation) or its last evaluation, ``label mean ± error (at step)``."""
    if curves is None:
        return "not extracted"
    out = []
    for label, exp, pol, metric in parts:
        mean, err, at = paper_curves.paper_value(curves, exp, pol, metric, step)
        if at < 0:
            out.append(f"{label} not plotted".strip())
        else:
            digits = 1 if metric == "return" else 2
            out.append(f"{label} {mean:.{digits}f} ± {err:.{digits}f} ({at / 1e5:g}·10⁵)".strip())
    return "; ".join(out)


def claims(
    eval_df: pd.DataFrame,
    train_df: pd.DataFrame,
    heatmap_seed_stats: Optional[pd.DataFrame] = None,
    curves: Optional[pd.DataFrame] = None,
    defaults_reach: Optional[Claim] = None,
) -> list[Claim]:
    """Every claim of the results section, judged per seed (see the module docstring).

    ``heatmap_seed_stats`` has one row per seed with ``agent_share_blocked`` and ``agent_share_free``
    (averaged over the heatmap scenarios); ``curves`` are the paper's extracted curves
    (:func:`shadowrl.report.paper.load_curves`) for the two paper columns. ``defaults_reach``
    (:func:`defaults_reach_claim`): the default rule's "does not quite reach agent decision" then compares the two
    defaults on held-out seeds, not the default Q rule with the paper's tanh agent decision (two readings).
    """
    F = _Finals(eval_df)
    out: list[Claim] = []

    def paper(parts: list[tuple[str, str, str, str]], exp_for_step: str) -> tuple[str, str]:
        return _paper_text(curves, parts, F.steps.get(exp_for_step)), _paper_text(curves, parts, None)

    def at_budget(exp: str, pol: str, metric: str, exp_for_step: str) -> float:
        """The paper's mean at its evaluation nearest our final step (NaN where it has no such curve)."""
        if curves is None:
            return float("nan")
        return paper_curves.paper_value(curves, exp, pol, metric, F.steps.get(exp_for_step))[0]

    def paper_holds(*values: float, test: bool) -> Optional[bool]:
        """The claim's test on the paper's own numbers; None where one of them is missing."""
        return None if any(np.isnan(v) for v in values) else bool(test)

    # 1. agent-only sparse fails at both epsilon.
    e1, e2 = "agent_only_sparse_eps002", "agent_only_sparse_eps02"
    if F.has(e1, e2):
        sd = F.seeds(e1, e2)
        g1, g2 = F.vec(e1, "agent", "goal_rate", sd), F.vec(e2, "agent", "goal_rate", sd)
        b1, b2 = F.vec(e1, "baseline", "goal_rate", sd), F.vec(e2, "baseline", "goal_rate", sd)
        pb, pf = paper([("ε=0.02:", e1, "agent", "goal_rate"), ("ε=0.2:", e2, "agent", "goal_rate")], e1)
        out.append(
            Claim(
                "Agent-only (no shadow mode) with a sparse reward fails at both ε.",
                f"π^a goal rate ε=0.02: {F.fmt(e1, 'agent', 'goal_rate')}; ε=0.2: {F.fmt(e2, 'agent', 'goal_rate')}",
                f"per seed: goal rate of pi^a <= {FAIL_GOAL_RATE} at each ε",
                [g1 <= FAIL_GOAL_RATE, g2 <= FAIL_GOAL_RATE],
                (g1 >= b1) | (g2 >= b2),
                "pi^a reaches pi^b's goal rate at some ε",
                paper_holds=paper_holds(
                    p1 := at_budget(e1, "agent", "goal_rate", e1),
                    p2 := at_budget(e2, "agent", "goal_rate", e1),
                    test=p1 <= FAIL_GOAL_RATE and p2 <= FAIL_GOAL_RATE,
                ),
                paper_budget=pb,
                paper_final=pf,
                seeds=sd,
            )
        )

    # 2. agent-only dense moves toward the goal but misses it, worse at 0.02.
    e1, e2 = "agent_only_dense_eps002", "agent_only_dense_eps02"
    if F.has(e1, e2):
        sd = F.seeds(e1, e2)
        start = F.vec(e1, "agent", "start_distance", sd)
        d1, d2 = F.vec(e1, "agent", "final_distance", sd), F.vec(e2, "agent", "final_distance", sd)
        g1, g2 = F.vec(e1, "agent", "goal_rate", sd), F.vec(e2, "agent", "goal_rate", sd)
        b = F.vec(e1, "baseline", "goal_rate", sd)
        pb, pf = paper([("goal rate ε=0.02:", e1, "agent", "goal_rate"), ("ε=0.2:", e2, "agent", "goal_rate")], e1)
        out.append(
            Claim(
                "Agent-only with a dense reward moves toward the goal but misses it, worse at ε=0.02.",
                f"final distance ε=0.02: {F.fmt(e1, 'agent', 'final_distance')}, ε=0.2: {F.fmt(e2, 'agent', 'final_distance')} "
                f"(start {np.nanmean(start):.2f}); goal rate ε=0.02: {F.fmt(e1, 'agent', 'goal_rate')}, ε=0.2: {F.fmt(e2, 'agent', 'goal_rate')}",
                "per seed: final < start distance at both ε; goal rate below pi^b at both; ε=0.02 below ε=0.2",
                [(d1 < start) & (d2 < start), (g1 < b) & (g2 < b), g1 < g2],
                (d1 >= start) & (d2 >= start),
                "pi^a ends no nearer the goal than it starts, at both ε",
                paper_holds=paper_holds(
                    p1 := at_budget(e1, "agent", "goal_rate", e1), p2 := at_budget(e2, "agent", "goal_rate", e1), test=p1 < p2 and p2 < np.nanmean(b)
                ),
                paper_budget=pb,
                paper_final=pf,
                seeds=sd,
            )
        )

    # 3. agent decision, sparse, lambda 0: collapses to pi^b.
    e = "agent_decision_sparse_eps002"
    if F.has(e):
        sd = F.seeds(e)
        g, b, share = F.vec(e, "combined", "goal_rate", sd), F.vec(e, "baseline", "goal_rate", sd), F.vec(e, "combined", "agent_share", sd)
        out.append(
            Claim(
                "Agent decision with a sparse reward (λ=0) collapses to π^b.",
                f"π^c goal rate {F.fmt(e, 'combined', 'goal_rate')} vs π^b {np.nanmean(b):.2f}; agent share {F.fmt(e, 'combined', 'agent_share')}",
                f"per seed: abs(goal rate - pi^b) <= {MATCH}; agent share < {1 - BASELINE_STEPS:.1f}",
                [np.abs(g - b) <= MATCH, share < 1 - BASELINE_STEPS],
                g > b + MATCH,
                f"pi^c beats pi^b by more than {MATCH}",
                seeds=sd,
            )
        )

    # 4. agent decision, dense, eps 0.2: beats pi^b with > 90 % baseline steps.
    e = "agent_decision_dense_eps02"
    if F.has(e):
        sd = F.seeds(e)
        r, rb = F.vec(e, "combined", "return_mean", sd), F.vec(e, "baseline", "return_mean", sd)
        share = F.vec(e, "combined", "agent_share", sd)
        pb, pf = paper([("return", e, "combined", "return"), ("goal rate", e, "combined", "goal_rate")], e)
        out.append(
            Claim(
                "Agent decision, dense reward, ε=0.2: π^c beats π^b with over 90 % baseline steps.",
                f"π^c return {F.fmt(e, 'combined', 'return_mean', 1)} vs π^b {np.nanmean(rb):.1f} (dense reward); goal rate "
                f"{F.fmt(e, 'combined', 'goal_rate')} vs {np.nanmean(F.vec(e, 'baseline', 'goal_rate', sd)):.2f}; agent share {F.fmt(e, 'combined', 'agent_share')}",
                f"per seed: pi^c return > pi^b return; agent share < {1 - BASELINE_STEPS:.1f}",
                [r > rb, share < 1 - BASELINE_STEPS],
                r < rb,
                "pi^c return below pi^b's",
                paper_holds=paper_holds(p := at_budget(e, "combined", "return", e), test=p > np.nanmean(rb)),
                paper_budget=pb,
                paper_final=pf,
                seeds=sd,
            )
        )

    # 5. lambda = 2 makes sparse eps 0.02 trainable and lowers the variance.
    e2, e0 = "agent_decision_sparse_eps002_lam2", "agent_decision_sparse_eps002"
    if F.has(e2, e0):
        sd = F.seeds(e2, e0)
        g2, g0, b = F.vec(e2, "combined", "goal_rate", sd), F.vec(e0, "combined", "goal_rate", sd), F.vec(e2, "baseline", "goal_rate", sd)
        s2, s0 = float(np.nanstd(F.vec(e2, "combined", "return_mean", sd))), float(np.nanstd(F.vec(e0, "combined", "return_mean", sd)))
        pb, pf = paper([("goal rate", e2, "combined", "goal_rate")], e2)
        out.append(
            Claim(
                "λ=2 makes sparse ε=0.02 trainable (π^c above π^b) and lowers the variance.",
                f"π^c goal rate λ=2: {F.fmt(e2, 'combined', 'goal_rate')}, λ=0: {F.fmt(e0, 'combined', 'goal_rate')}, π^b {np.nanmean(b):.2f}; "
                f"return std over seeds λ=2: {s2:.1f}, λ=0: {s0:.1f}",
                "per seed: goal rate > pi^b and > the same seed's lambda=0; across seeds: return std below lambda=0's",
                [g2 > b, g2 > g0],
                g2 < b,
                "pi^c_reg below pi^b",
                across_seeds=s2 < s0,
                paper_holds=paper_holds(p := at_budget(e2, "combined", "goal_rate", e2), test=p > np.nanmean(b)),
                paper_budget=pb,
                paper_final=pf,
                seeds=sd,
            )
        )

    # 6-8. Q switch: the paper's plain rule first, then this package's default rule as its own rows.
    q_rules = (
        ("q_switch_plain_sparse_eps002", "the paper's plain rule"),
        ("q_switch_sparse_eps002", "this package's default rule: DDPG with two critics, twin-minimum, critic target on the combined policy"),
    )
    for e, label in q_rules:
        if not F.has(e):
            continue
        sd = F.seeds(e)
        g, b, share = F.vec(e, "combined", "goal_rate", sd), F.vec(e, "baseline", "goal_rate", sd), F.vec(e, "combined", "agent_share", sd)
        pb, pf = paper([("goal rate (plain rule)", "q_switch_plain_sparse_eps002", "combined", "goal_rate")], e)
        out.append(
            Claim(
                f"Q switch, sparse ε=0.02 ({label}): π^c beats π^b with over 90 % baseline steps.",
                f"π^c goal rate {F.fmt(e, 'combined', 'goal_rate')} vs π^b {np.nanmean(b):.2f}; agent share {F.fmt(e, 'combined', 'agent_share')}",
                f"per seed: goal rate > pi^b; agent share < {1 - BASELINE_STEPS:.1f}",
                [g > b, share < 1 - BASELINE_STEPS],
                g < b,
                "pi^c goal rate below pi^b's",
                paper_holds=paper_holds(p := at_budget("q_switch_plain_sparse_eps002", "combined", "goal_rate", e), test=p > np.nanmean(b)),
                paper_budget=pb,
                paper_final=pf,
                seeds=sd,
            )
        )
    ad = "agent_decision_sparse_eps002_lam2"
    for e, label in q_rules:
        if not F.has(e, ad) or not {e, ad} <= set(train_df.experiment):
            continue
        sd = F.seeds(e, ad)
        eq, ea = analysis.early_agent_share(train_df, e, sd, EARLY_FRACTION), analysis.early_agent_share(train_df, ad, sd, EARLY_FRACTION)
        out.append(
            Claim(
                f"The Q switch ({label.split(':')[0]}) uses more agent actions early in training than agent decision.",
                f"agent share of the first {EARLY_FRACTION:.0%} of training steps: Q switch {analysis.format_mean_std(np.nanmean(eq), np.nanstd(eq))}, "
                f"agent decision (the paper's tanh reading, λ=2) {analysis.format_mean_std(np.nanmean(ea), np.nanstd(ea))}",
                "per seed: early training agent share, Q switch > agent decision (sparse, eps=0.02, lambda=2)",
                [eq > ea],
                eq < ea,
                "Q switch's early share below agent decision's",
                seeds=sd,
            )
        )
    for e, label in q_rules:
        if not F.has(e, ad):
            continue
        sd = F.seeds(e, ad)
        rq, ra, rb = F.vec(e, "combined", "return_mean", sd), F.vec(ad, "combined", "return_mean", sd), F.vec(e, "baseline", "return_mean", sd)
        pb, pf = paper([("return Q switch", "q_switch_plain_sparse_eps002", "combined", "return"), ("agent decision", ad, "combined", "return")], e)
        if defaults_reach is not None and e == DEFAULTS_PROFILES["q"][1]:
            # the default rule's row reads the two defaults on held-out seeds, as the summary does; the paper's columns stay the claim's
            name = f"The Q switch ({label.split(':')[0]}) does not quite reach agent decision."
            out.append(dataclasses.replace(defaults_reach, claim=name, paper_budget=pb, paper_final=pf))
            continue
        out.append(
            Claim(
                f"The Q switch ({label.split(':')[0]}) does not quite reach agent decision.",
                f"π^c return Q switch {F.fmt(e, 'combined', 'return_mean', 1)}; agent decision λ=2 {F.fmt(ad, 'combined', 'return_mean', 1)}",
                "per seed: Q-switch return < agent decision's, and above pi^b's (a viable option)",
                [rq < ra, rq > rb],
                rq > ra,
                "Q-switch return above agent decision's",
                paper_holds=paper_holds(
                    pq := at_budget("q_switch_plain_sparse_eps002", "combined", "return", e),
                    pa := at_budget(ad, "combined", "return", e),
                    test=pq < pa and pq > np.nanmean(rb),
                ),
                paper_budget=pb,
                paper_final=pf,
                seeds=sd,
            )
        )

    # 9. Heatmap: the agent acts behind the obstacle, the baseline elsewhere.
    if heatmap_seed_stats is not None and len(heatmap_seed_stats):
        hs = heatmap_seed_stats.sort_values("seed")
        margin = (hs.agent_share_blocked - hs.agent_share_free).to_numpy(dtype=float)
        scen = int(hs["scenarios"].iloc[0]) if "scenarios" in hs else 1
        out.append(
            Claim(
                "In the decision heatmap the agent acts behind the obstacle, the baseline elsewhere.",
                f"agent acts on {hs.agent_share_blocked.mean():.0%} of positions where the baseline gets stuck, {hs.agent_share_free.mean():.0%} "
                f"elsewhere, of the positions where the two actions differ (mean over {scen} scenario(s)); margin per seed {', '.join(f'{m:+.2f}' for m in margin)}",
                f"per seed: agent share where the baseline is stuck minus elsewhere > {HEATMAP_MARGIN}",
                [margin > HEATMAP_MARGIN],
                margin < -HEATMAP_MARGIN,
                f"margin below -{HEATMAP_MARGIN}",
                paper_budget="image only (Fig. 5)",
                paper_final="image only (Fig. 5)",
                seeds=[int(s) for s in hs.seed],
            )
        )
    return out


def reproduction_table(
    eval_df: pd.DataFrame,
    train_df: pd.DataFrame,
    heatmap_seed_stats: Optional[pd.DataFrame] = None,
    curves: Optional[pd.DataFrame] = None,
    defaults_reach: Optional[Claim] = None,
) -> pd.DataFrame:
    """One row per claim: measured, k of n seeds, the paper at our budget and at its end, verdict, rule."""
    return pd.DataFrame([c.row() for c in claims(eval_df, train_df, heatmap_seed_stats, curves, defaults_reach)])


SHARE_CLAIMS = ("agent_decision_dense_eps02", "agent_decision_sparse_eps002_lam2", "q_switch_plain_sparse_eps002", "q_switch_sparse_eps002")
"""The experiments behind "over 90 % baseline steps"."""


def agent_share_definitions(eval_df: pd.DataFrame, train_df: pd.DataFrame, last_fraction: float = 0.2) -> pd.DataFrame:
    """The agent share behind "over 90 % baseline steps" under every definition the paper's words admit.

    - ``test``: steps of pi^c on the test set at the final evaluation (deployment);
    - ``training, with prefix``: all training steps, baseline-prefix steps included;
    - ``training, without prefix``: learner steps only (where the switch decides);
    each over the whole run and over its last ``last_fraction``. Per definition ``D``: its mean and std over seeds, and
    the seeds below 0.1 (the claim holds under that definition in k of n seeds), as numbers (columns ``D``, ``D std``,
    ``D below 0.1``, ``D below 0.1 of``); :func:`render_share_definitions` shows each as one cell.
    """
    final = analysis.final_evals(eval_df)
    rows = []
    for exp in SHARE_CLAIMS:
        f = final[(final.experiment == exp) & (final.policy == "combined")].sort_values("seed")
        tr = train_df[train_df.experiment == exp]
        if f.empty or tr.empty:
            continue
        row: dict[str, object] = {"experiment": exp}
        vals: dict[str, list[float]] = {"test (pi^c, final)": list(f.agent_share)}
        for window, label in ((0.0, "whole run"), (1 - last_fraction, f"last {last_fraction:.0%}")):
            with_p, without_p = [], []
            for _, g in tr.groupby("seed"):
                g = g[g.timesteps > window * g.timesteps.max()]
                with_p.append(g.agent_steps.sum() / max(1, g.length.sum()))
                without_p.append(g.agent_steps.sum() / max(1, (g.length - g.prefix_length).sum()))
            vals[f"training with prefix, {label}"] = with_p
            vals[f"training without prefix, {label}"] = without_p
        for name, v in vals.items():
            arr = pd.Series(v, dtype=float)
            row.update(analysis.spread_cells(name, arr))
            row.update(analysis.count_cells(name + BELOW_TENTH, (arr < 1 - BASELINE_STEPS).sum(), len(arr)))
        rows.append(row)
    return pd.DataFrame(rows)


BELOW_TENTH = " below 0.1"
"""The suffix of :func:`agent_share_definitions`' count columns: seeds whose share is below 0.1 under that definition."""


def render_share_definitions(numbers: pd.DataFrame) -> pd.DataFrame:
    """:func:`agent_share_definitions` as read: each definition as one "mean ± std (k of n < 0.1)" cell."""
    if numbers.empty:
        return numbers
    shown = numbers[["experiment"]].copy()
    for name in [c for c in numbers.columns[1:] if not c.endswith((analysis.STD, BELOW_TENTH, BELOW_TENTH + analysis.OF))]:
        count = name + BELOW_TENTH
        shown[name] = [
            f"{analysis.spread_text(m, s)} ({analysis.count_text(k, n)} < 0.1)"
            for m, s, k, n in zip(numbers[name], numbers[name + analysis.STD], numbers[count], numbers[count + analysis.OF])
        ]
    return shown


PAPER_RULE = " (the paper's plain rule)"
DEFAULT_RULE_PREFIX = " (this package's default rule"
DEFAULT_MODEL_CLAIMS = ("In the decision heatmap",)
"""Claims judged on the default rule's saved models only (the plain-rule runs keep none)."""
NO_RUNS_YET = "no runs yet"
NOT_IN_SCOPE = "not in its runs (scope)"
"""A claim's cell for a variant with no run of its experiments: still to come, or never planned (every run it plans is done)."""

AD_CLAIM_EXPERIMENT = {
    "Agent decision with a sparse reward (λ=0) collapses to π^b.": "agent_decision_sparse_eps002",
    "Agent decision, dense reward, ε=0.2: π^c beats π^b with over 90 % baseline steps.": "agent_decision_dense_eps02",
    "λ=2 makes sparse ε=0.02 trainable (π^c above π^b) and lowers the variance.": "agent_decision_sparse_eps002_lam2",
}
"""The agent-decision claims, each with the confirmation experiment whose π^c it reads."""


def _base_claim(claim: str) -> tuple[str, str]:
    """(the claim without its reading, ``paper`` or ``default``)."""
    if PAPER_RULE in claim:
        return claim.replace(PAPER_RULE, ""), "paper"
    if DEFAULT_RULE_PREFIX in claim:
        start = claim.index(DEFAULT_RULE_PREFIX)
        return claim[:start] + claim[claim.index(")", start) + 1 :], "default"
    return claim, ("default" if claim.startswith(DEFAULT_MODEL_CLAIMS) else "paper")


REACH_CLAIM = "The Q switch does not quite reach agent decision."
"""The claim whose default column compares two learners, so it reads both defaults, on the same seeds."""
DEFAULTS_PROFILES = {"q": ("q_heldout", "q_switch_sparse_eps002"), "agent": ("ad_confirm", "agent_decision_sparse_eps002_lam2")}
"""Where the two defaults ran side by side: held-out seeds 5-9 and the held-out test set, sparse ε = 0.02 (agent decision
with λ = 2, the experiment of the paper's comparison; the variant is the library's default form)."""


def check_default_arm(config: "ExperimentConfig") -> None:  # type: ignore[name-defined]  # noqa: F821
    """Raise unless ``config`` trains the package's default learner of its switch (a "default" column must never read a
    paper-reading arm): the Q switch with the combined-policy target and the twin minimum; agent decision with the bounded
    decision (``decision_gradient="inverting_linear"``)."""
    if config.q is not None:
        ok = config.q.bootstrap == "switch" and config.q.reduction == "min"
    elif config.agent is not None:
        ok = config.agent.decision_gradient == "inverting_linear"
    else:
        ok = False
    if not ok:
        raise ValueError(f"a default column reads {config.name!r}, which is not the package's default {config.switch!r} learner")


def defaults_reach_claim(eval_df: pd.DataFrame, q_config: "ExperimentConfig", ad_config: "ExperimentConfig") -> Claim:  # type: ignore[name-defined]  # noqa: F821
    """ "The Q switch does not quite reach agent decision", judged between the two defaults on the seeds both ran.

    ``eval_df``: the ``eval.csv`` rows of both runs, with ``experiment`` named as the configs are."""
    for config in (q_config, ad_config):
        check_default_arm(config)
    F = _Finals(eval_df)
    q, ad = q_config.name, ad_config.name
    sd = F.seeds(q, ad)
    rq, ra, rb = F.vec(q, "combined", "return_mean", sd), F.vec(ad, "combined", "return_mean", sd), F.vec(q, "baseline", "return_mean", sd)
    return Claim(
        REACH_CLAIM,
        f"π^c return Q switch {F.fmt(q, 'combined', 'return_mean', 1)}; agent decision {F.fmt(ad, 'combined', 'return_mean', 1)} "
        "(both defaults, held-out seeds)",
        "per seed: Q-switch return < agent decision's, and above pi^b's (a viable option)",
        [rq < ra, rq > rb],
        rq > ra,
        "Q-switch return above agent decision's",
        seeds=sd,
    )


def summary_table(
    claims: pd.DataFrame,
    confirm: pd.DataFrame,
    confirm_claims: pd.DataFrame,
    default_variant: str,
    defaults_reach: Optional[Claim] = None,
    literal: Optional[pd.DataFrame] = None,
) -> pd.DataFrame:
    """One row per claim: the paper's number, ours with the paper's reading and with the package's default, a verdict each.

    ``claims``: the reproduction table (seeds 0-4 at the shipped budget; a Q-switch claim appears once per rule).
    ``confirm`` and ``confirm_claims``: the agent-decision confirmation (held-out seeds 5-9) and its claims' verdicts
    (:func:`shadowrl.report.screening.claim_verdict_rows`), whose
    ``default_variant`` is the learner the library defaults to. A claim with no switch to choose (agent only)
    has the same run under both headings. ``defaults_reach``: :func:`defaults_reach_claim`, the default column of
    the claim that compares the two switches (without it, that cell is "—": never the paper-reading arm).
    ``literal``: :func:`literal_claims`, the claims under the paper's reading of DDPG; a claim found there reads it in
    the paper's column, and an agent-only claim moves the package's runs to the default column.
    """
    rows: dict[str, dict[str, str]] = {}
    for r in claims.itertuples(index=False):
        base, reading = _base_claim(r.claim)
        row = rows.setdefault(base, {"claim": base, "paper (final, 7.8·10⁵ steps)": r._4})
        row[f"ours, {reading}"] = r.measured
        row[f"verdict, {reading}"], row[f"seeds, {reading}"] = r.verdict, r._2
    variant_rows = confirm[confirm.variant == default_variant] if len(confirm) else confirm
    verdicts = confirm_claims[confirm_claims.variant == default_variant].set_index("claim")
    for base, experiment in AD_CLAIM_EXPERIMENT.items():
        if base not in rows or variant_rows.empty:
            continue
        got = variant_rows[variant_rows.experiment == experiment]
        if len(got):
            g = got.iloc[0]
            goal = analysis.spread_text(g["π^c goal rate"], g["π^c goal rate" + analysis.STD])
            rows[base]["ours, default"] = f"π^c goal rate {goal} vs π^b {g['π^b goal rate']:.2f} (held-out seeds; {default_variant})"
        else:
            rows[base]["ours, default"] = f"not run with `{default_variant}` (its confirmation covers the two experiments of Fig. 3)"
        if base in verdicts.index:
            rows[base]["verdict, default"], rows[base]["seeds, default"] = verdicts.verdict[base], f"{verdicts.seeds[base]}, held-out seeds"
    if REACH_CLAIM in rows:
        row = rows[REACH_CLAIM]
        row["ours, default"], row["verdict, default"], row["seeds, default"] = (
            ("—", "—", "—")
            if defaults_reach is None
            else (defaults_reach.measured, defaults_reach.verdict(), f"{defaults_reach.row()['seeds where it holds']}, held-out seeds")
        )
    read = [] if literal is None else [(_base_claim(r.claim), r) for r in literal.itertuples(index=False)]
    literal_rows = {base: r for (base, reading), r in read if reading == "paper"}
    for row in rows.values():
        agent_only, lit = row["claim"].startswith("Agent-only"), literal_rows.get(row["claim"])
        if agent_only and lit is not None:  # the paper's reading ran: the package's settings move to the default column
            row["ours, default"], row["verdict, default"], row["seeds, default"] = row["ours, paper"], row["verdict, paper"], row["seeds, paper"]
        elif agent_only:
            row["ours, default"], row["verdict, default"], row["seeds, default"] = (
                "the same runs (no switch)",
                row["verdict, paper"],
                row["seeds, paper"],
            )
        if lit is not None:  # a shadow arm's default column is the library default's own runs, kept
            row["ours, paper"] = f"{lit.measured} ({LITERAL_AGENT_ONLY if agent_only else LITERAL_SHADOW})"
            row["verdict, paper"], row["seeds, paper"] = lit.verdict, lit._2
    columns = [
        "claim",
        "paper (final, 7.8·10⁵ steps)",
        "ours, paper",
        "verdict, paper",
        "seeds, paper",
        "ours, default",
        "verdict, default",
        "seeds, default",
    ]
    out = pd.DataFrame(list(rows.values())).reindex(columns=columns).fillna("—")
    return out.rename(
        columns={f"{kind}, {short}": f"{kind}, {reading}" for short, reading in READINGS.items() for kind in ("ours", "verdict", "seeds")}
    )


LITERAL_PROFILES = ("paper_literal", "paper_literal_shadow")
"""The literal column's runs under the paper's reading of DDPG: the agent alone (decision 0036) and the shadow arms
(decision 0048 (docs/decisions/0048-literal-shadow-arms.md))."""
LITERAL_AGENT_ONLY = "SB3 2.2.1's DDPG, no π^b prefix; profile `paper_literal`"
LITERAL_SHADOW = "SB3 2.2.1's DDPG; profile `paper_literal_shadow`"


def literal_claims(data_dir: str, curves: Optional[pd.DataFrame] = None) -> Optional[pd.DataFrame]:
    """The claims under the paper's reading of DDPG (issue 50), from the experiments of :data:`LITERAL_PROFILES` whose
    every seed is in: a claim appears once all of its experiments are (``claims`` builds only those it has); ``None``
    while no experiment is complete."""
    evals, trains = [], []
    for name in LITERAL_PROFILES:
        prof = profiles.load(name)
        done = {(e, s) for e, s, _ in analysis.done_runs(prof, data_dir)}
        for group in prof.names():
            if all((group, s) in done for s in prof.config(group).seeds):
                plain = prof.split(group)[0]
                evals.append(analysis.load_eval(name, [group], data_dir).assign(experiment=plain))
                trains.append(analysis.load_train(name, [group], data_dir).assign(experiment=plain))
    if not evals:
        return None
    return reproduction_table(pd.concat(evals, ignore_index=True), pd.concat(trains, ignore_index=True), None, curves)


READINGS = {"paper": "the paper's reading", "default": "the package's default"}
"""The summary's two readings (their short keys inside :func:`summary_table`): each has an ``ours, R`` column, a
``verdict, R`` column (the word) and a ``seeds, R`` column (where it holds)."""


def render_summary(summary: pd.DataFrame) -> pd.DataFrame:
    """:func:`summary_table` as read: each reading's verdict and seeds in one cell, "verdict: seeds" ("—" where none)."""
    shown = summary.copy()
    for reading in READINGS.values():
        shown[f"verdict, {reading}"] = [w if d == "—" else f"{w}: {d}" for w, d in zip(summary[f"verdict, {reading}"], summary[f"seeds, {reading}"])]
    return shown.drop(columns=[f"seeds, {reading}" for reading in READINGS.values()])
