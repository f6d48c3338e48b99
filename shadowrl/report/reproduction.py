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
from typing import Callable, Optional, Union

import numpy as np
import pandas as pd

from shadowrl.report import analysis, study
from shadowrl.report import paper as paper_curves
from shadowrl.report.spec import PerSeed, Table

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
NOT_TESTABLE = "not testable at this budget"
"""The verdict where the paper's own curve does not yet satisfy the claim at our step: not reproducing it there says
nothing against the paper (issue 50)."""
VERDICT_ORDER = ("reproduced", "partly", "not reproduced", "contradicted", NOT_TESTABLE)
HEATMAP_MARGIN = 0.1
"""Heatmap claim, per seed: agent share where the baseline is stuck minus elsewhere must exceed this."""
EARLY_FRACTION = 0.2
""""Early in training": the first 20 % of learner steps."""


def headline_policy(experiment: str) -> str:
    """The policy a claim (or a notebook's finding) is about: pi^a for agent-only runs, pi^c for the shadow-mode runs."""
    return "agent" if experiment.startswith("agent_only") else "combined"


TREND_WINDOW = 0.2
"""Fraction of training in each of the two windows the learning trend compares."""


def trend_table(eval_df: pd.DataFrame, window: float = TREND_WINDOW) -> pd.DataFrame:
    """For each claim's experiment: is its headline policy's goal rate still rising at the end of training?"""
    rows = [analysis.learning_trend(eval_df, e, headline_policy(e), window) for e in CLAIM_EXPERIMENTS]
    df = pd.DataFrame([r for r in rows if r.get("seeds")])
    return df.round({f"{m}_{k}": d for m, d in (("goal_rate", 3), ("return_mean", 1)) for k in ("before", "last", "change")})


PER_SEED = Table(
    "per_seed_final",
    "Final evaluation of each claim's policy, seed by seed (:func:`shadowrl.report.tables.per_seed_final` writes it, with its runs' facts).",
    tuple(PerSeed(m, ".1f" if m == "return_mean" else ".2f", m) for m in ("goal_rate", "return_mean", "final_distance", "agent_share")),
)
"""The final metrics listed seed by seed in the report, one row per claim's experiment and headline policy."""


SIGNATURE_TOLERANCE = 0.01
"""A policy "matches" a constant action when its final distance and collision rate are both this close."""


def constant_action_per_seed(eval_df: pd.DataFrame, experiment: str, signatures: pd.DataFrame) -> list[str]:
    """Per seed, the constant action (a row of ``signatures``: ``action``, ``final_distance``, ``collision_rate`` on the
    same test scenarios) that pi^a's final evaluation matches, or "-": what a policy that ignores its observation looks
    like, evidence of a saturated actor, not proof."""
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
    """:data:`PER_SEED` for each claim's experiment that has run; with ``signatures`` (experiment -> its constant actions'
    signatures), the constant action pi^a matches per seed."""
    final = analysis.final_evals(eval_df)  # once here; constant_action_per_seed's own final_evals keeps these rows as they are
    groups = []
    for exp in CLAIM_EXPERIMENTS:
        rows = final[(final.experiment == exp) & (final.policy == headline_policy(exp))]
        if len(rows):
            groups.append(({"experiment": exp, "policy": headline_policy(exp)}, rows))
    table = PER_SEED.numbers(groups)
    shown = {keys["experiment"] for keys, _ in groups}
    matched = {e: ", ".join(constant_action_per_seed(final, e, s)) for e, s in (signatures or {}).items() if e in shown}
    if matched:
        table["pi^a constant action"] = table.experiment.map(matched)
    return table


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


@dataclass(frozen=True)
class Cell:
    """A per-seed vector as a measured sentence shows it: ``{cell}`` is its spread, ``{cell.mean:.2f}`` and
    ``{cell.std:.1f}`` its mean and std on the claim's seeds."""

    vector: np.ndarray
    spread: str

    @property
    def mean(self) -> float:
        return float(np.nanmean(self.vector))

    @property
    def std(self) -> float:
        return float(np.nanstd(self.vector))

    def __format__(self, spec: str) -> str:
        return format(self.spread, spec)


class Arm:
    """One experiment of a claim, on the seeds its experiments share: ``arm.combined`` is the arm read for one of
    :data:`POLICIES`, ``arm.combined.goal_rate`` that policy's final evaluation as a per-seed vector (NaN where a seed has
    none), ``arm.early_share`` the agent share of the first :data:`EARLY_FRACTION` of training. With ``text``, each is a
    :class:`Cell`, whose spread is "mean ± std" over the experiment's seeds."""

    POLICIES = ("agent", "combined", "baseline")

    def __init__(
        self, final: pd.DataFrame, experiment: str, seeds: list[int], train: pd.DataFrame, text: bool = False, policy: Optional[str] = None
    ) -> None:
        self.rows, self.experiment, self.seeds, self.train, self.text = final[final.experiment == experiment], experiment, seeds, train, text
        self.policy = policy

    def __getattr__(self, name: str) -> Union[Arm, np.ndarray, Cell]:
        policy = vars(self).get("policy")  # vars: no recursion before __init__ has set it
        if policy is None and name in Arm.POLICIES:
            return Arm(self.rows, self.experiment, self.seeds, self.train, self.text, name)
        if policy is None or name.startswith("_"):
            raise AttributeError(name)
        values = self.rows[self.rows.policy == policy].set_index("seed")[name]
        vector = values.reindex(self.seeds).to_numpy(dtype=float)
        if not self.text:
            return vector
        return Cell(vector, analysis.format_spread(values, 1 if name == "return_mean" else 2) if len(values) else "n/a")

    def _training(self, per_seed: pd.Series, digits: int = 2) -> Union[np.ndarray, Cell]:
        """A per-seed reading of the training log, on the arm's seeds."""
        vector = per_seed.reindex(self.seeds).to_numpy(dtype=float)
        return Cell(vector, analysis.format_spread(pd.Series(vector), digits)) if self.text else vector

    @property
    def early_share(self) -> Union[np.ndarray, Cell]:
        return self._training(pd.Series(analysis.early_agent_share(self.train, self.experiment, self.seeds, EARLY_FRACTION), self.seeds))

    @property
    def late_share(self) -> Union[np.ndarray, Cell]:
        """The agent share of the last :data:`EARLY_FRACTION` of training steps."""
        runs = self.train[self.train.experiment == self.experiment].groupby("seed")
        return self._training(pd.Series({seed: share_after(g, 1 - EARLY_FRACTION) for seed, g in runs}, dtype=float))

    @property
    def regret(self) -> Union[np.ndarray, Cell]:
        """Each run's cumulative regret at its last training episode."""
        return self._training(self.train[self.train.experiment == self.experiment].groupby("seed").cumulative_regret.last(), 0)


def _paper_text(curves: Optional[pd.DataFrame], parts: tuple[tuple[str, str, str, str], ...], step: Optional[int]) -> str:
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


@dataclass(frozen=True)
class ClaimSpec:
    """One claim of the results section, declared; :func:`claims` judges it on the seeds its ``experiments`` share.

    ``conditions``, ``opposite`` and ``across_seeds`` are functions of one :class:`Arm` per experiment (``a``, ``b``);
    ``measured`` is a template of the same arms as text (``{a.combined.goal_rate}``); ``paper`` names the paper's curves
    its two paper columns show, ``(label, experiment, policy, metric)``, and ``paper_test`` is the claim's test on their
    means at our step (then the arms): the paper's own curve must satisfy the claim there for a miss to count."""

    claim: str
    experiments: tuple[str, ...]
    measured: str
    rule: str
    conditions: Callable[..., list[np.ndarray]]
    opposite: Callable[..., np.ndarray]
    opposite_rule: str
    paper: tuple[tuple[str, str, str, str], ...] = ()
    paper_test: Optional[Callable[..., bool]] = None
    across_seeds: Optional[Callable[..., bool]] = None
    early: bool = False
    """Reads the training log (``arm.early_share``): judged only where the log has every experiment."""
    held_out_defaults: bool = False
    """The default rule's "does not quite reach": with :func:`defaults_reach_claim` given, it reads the two defaults on
    held-out seeds, as the summary does; the paper's columns stay the claim's."""
    reading: str = "literal"
    """Which reading of the paper the claim judges: ``literal`` (the paper's) or ``default`` (this package's default rule);
    the summary shows each in its own columns."""
    base: str = ""
    """The claim as the summary names it, one row for both readings (a claim judged once per reading); else the claim."""
    profile: str = "reduced"
    """Where a claim is judged on its own profile's runs (:mod:`shadowrl.report.more_claims`)."""

    def judge(self, final: pd.DataFrame, train: pd.DataFrame, curves: Optional[pd.DataFrame] = None) -> Claim:
        """The claim on ``final`` (:func:`shadowrl.report.analysis.final_evals`), at its first experiment's last step."""
        seeds = sorted(set.intersection(*(set(final[final.experiment == e].seed) for e in self.experiments)))
        arms = [Arm(final, e, seeds, train) for e in self.experiments]
        texts = dict(zip("ab", (Arm(final, e, seeds, train, text=True) for e in self.experiments)))
        step = final[final.experiment == self.experiments[0]].timesteps.max()
        paper: dict[str, object] = {}
        if self.paper:
            paper = {"paper_budget": _paper_text(curves, self.paper, step), "paper_final": _paper_text(curves, self.paper, None)}
        if self.paper_test is not None and curves is not None:
            means = [paper_curves.paper_value(curves, e, p, m, step)[0] for _, e, p, m in self.paper]
            paper["paper_holds"] = None if np.isnan(means).any() else bool(self.paper_test(means, *arms))
        return Claim(
            self.claim,
            self.measured.format(**texts),
            self.rule,
            self.conditions(*arms),
            self.opposite(*arms),
            self.opposite_rule,
            across_seeds=None if self.across_seeds is None else bool(self.across_seeds(*arms)),
            seeds=seeds,
            **paper,
        )


SHARE = f"agent share < {1 - BASELINE_STEPS:.1f}"
"""The rule's words for "over 90 % baseline steps"."""
PLAIN_Q, AD_LAM2 = "q_switch_plain_sparse_eps002", "agent_decision_sparse_eps002_lam2"
Q_RULES = (
    (PLAIN_Q, "literal", "the paper's plain rule"),
    ("q_switch_sparse_eps002", "default", "this package's default rule: DDPG with two critics, twin-minimum, critic target on the combined policy"),
)
"""The Q switch's claims, each judged twice: the paper's plain rule first, then this package's default rule as its own rows."""
REACH_CLAIM = "The Q switch does not quite reach agent decision."
"""The claim whose default column compares two learners, so it reads both defaults, on the same seeds."""

CLAIMS = (
    ClaimSpec(
        "Agent-only (no shadow mode) with a sparse reward fails at both ε.",
        ("agent_only_sparse_eps002", "agent_only_sparse_eps02"),
        "π^a goal rate ε=0.02: {a.agent.goal_rate}; ε=0.2: {b.agent.goal_rate}",
        f"per seed: goal rate of pi^a <= {FAIL_GOAL_RATE} at each ε",
        lambda a, b: [a.agent.goal_rate <= FAIL_GOAL_RATE, b.agent.goal_rate <= FAIL_GOAL_RATE],
        lambda a, b: (a.agent.goal_rate >= a.baseline.goal_rate) | (b.agent.goal_rate >= b.baseline.goal_rate),
        "pi^a reaches pi^b's goal rate at some ε",
        paper=(("ε=0.02:", "agent_only_sparse_eps002", "agent", "goal_rate"), ("ε=0.2:", "agent_only_sparse_eps02", "agent", "goal_rate")),
        paper_test=lambda p, a, b: p[0] <= FAIL_GOAL_RATE and p[1] <= FAIL_GOAL_RATE,
    ),
    ClaimSpec(
        "Agent-only with a dense reward moves toward the goal but misses it, worse at ε=0.02.",
        ("agent_only_dense_eps002", "agent_only_dense_eps02"),
        "final distance ε=0.02: {a.agent.final_distance}, ε=0.2: {b.agent.final_distance} (start {a.agent.start_distance.mean:.2f}); "
        "goal rate ε=0.02: {a.agent.goal_rate}, ε=0.2: {b.agent.goal_rate}",
        "per seed: final < start distance at both ε; goal rate below pi^b at both; ε=0.02 below ε=0.2",
        lambda a, b: [
            (a.agent.final_distance < a.agent.start_distance) & (b.agent.final_distance < a.agent.start_distance),
            (a.agent.goal_rate < a.baseline.goal_rate) & (b.agent.goal_rate < a.baseline.goal_rate),
            a.agent.goal_rate < b.agent.goal_rate,
        ],
        lambda a, b: (a.agent.final_distance >= a.agent.start_distance) & (b.agent.final_distance >= a.agent.start_distance),
        "pi^a ends no nearer the goal than it starts, at both ε",
        paper=(("goal rate ε=0.02:", "agent_only_dense_eps002", "agent", "goal_rate"), ("ε=0.2:", "agent_only_dense_eps02", "agent", "goal_rate")),
        paper_test=lambda p, a, b: p[0] < p[1] and p[1] < np.nanmean(a.baseline.goal_rate),
    ),
    ClaimSpec(
        "Agent decision with a sparse reward (λ=0) collapses to π^b.",
        ("agent_decision_sparse_eps002",),
        "π^c goal rate {a.combined.goal_rate} vs π^b {a.baseline.goal_rate.mean:.2f}; agent share {a.combined.agent_share}",
        f"per seed: abs(goal rate - pi^b) <= {MATCH}; {SHARE}",
        lambda a: [np.abs(a.combined.goal_rate - a.baseline.goal_rate) <= MATCH, a.combined.agent_share < 1 - BASELINE_STEPS],
        lambda a: a.combined.goal_rate > a.baseline.goal_rate + MATCH,
        f"pi^c beats pi^b by more than {MATCH}",
    ),
    ClaimSpec(
        "Agent decision, dense reward, ε=0.2: π^c beats π^b with over 90 % baseline steps.",
        ("agent_decision_dense_eps02",),
        "π^c return {a.combined.return_mean} vs π^b {a.baseline.return_mean.mean:.1f} (dense reward); goal rate {a.combined.goal_rate} "
        "vs {a.baseline.goal_rate.mean:.2f}; agent share {a.combined.agent_share}",
        f"per seed: pi^c return > pi^b return; {SHARE}",
        lambda a: [a.combined.return_mean > a.baseline.return_mean, a.combined.agent_share < 1 - BASELINE_STEPS],
        lambda a: a.combined.return_mean < a.baseline.return_mean,
        "pi^c return below pi^b's",
        paper=(("return", "agent_decision_dense_eps02", "combined", "return"), ("goal rate", "agent_decision_dense_eps02", "combined", "goal_rate")),
        paper_test=lambda p, a: p[0] > np.nanmean(a.baseline.return_mean),
    ),
    ClaimSpec(
        "λ=2 makes sparse ε=0.02 trainable (π^c above π^b) and lowers the variance.",
        (AD_LAM2, "agent_decision_sparse_eps002"),
        "π^c goal rate λ=2: {a.combined.goal_rate}, λ=0: {b.combined.goal_rate}, π^b {a.baseline.goal_rate.mean:.2f}; "
        "return std over seeds λ=2: {a.combined.return_mean.std:.1f}, λ=0: {b.combined.return_mean.std:.1f}",
        "per seed: goal rate > pi^b and > the same seed's lambda=0; across seeds: return std below lambda=0's",
        lambda a, b: [a.combined.goal_rate > a.baseline.goal_rate, a.combined.goal_rate > b.combined.goal_rate],
        lambda a, b: a.combined.goal_rate < a.baseline.goal_rate,
        "pi^c_reg below pi^b",
        across_seeds=lambda a, b: np.nanstd(a.combined.return_mean) < np.nanstd(b.combined.return_mean),
        paper=(("goal rate", AD_LAM2, "combined", "goal_rate"),),
        paper_test=lambda p, a, b: p[0] > np.nanmean(a.baseline.goal_rate),
    ),
    *(
        ClaimSpec(
            f"Q switch, sparse ε=0.02 ({label}): π^c beats π^b with over 90 % baseline steps.",
            (e,),
            "π^c goal rate {a.combined.goal_rate} vs π^b {a.baseline.goal_rate.mean:.2f}; agent share {a.combined.agent_share}",
            f"per seed: goal rate > pi^b; {SHARE}",
            lambda a: [a.combined.goal_rate > a.baseline.goal_rate, a.combined.agent_share < 1 - BASELINE_STEPS],
            lambda a: a.combined.goal_rate < a.baseline.goal_rate,
            "pi^c goal rate below pi^b's",
            paper=(("goal rate (plain rule)", PLAIN_Q, "combined", "goal_rate"),),
            paper_test=lambda p, a: p[0] > np.nanmean(a.baseline.goal_rate),
            reading=reading,
            base="Q switch, sparse ε=0.02: π^c beats π^b with over 90 % baseline steps.",
        )
        for e, reading, label in Q_RULES
    ),
    *(
        ClaimSpec(
            f"The Q switch ({label.split(':')[0]}) uses more agent actions early in training than agent decision.",
            (e, AD_LAM2),
            f"agent share of the first {EARLY_FRACTION:.0%} of training steps: Q switch {{a.early_share}}, "
            "agent decision (the paper's tanh reading, λ=2) {b.early_share}",
            "per seed: early training agent share, Q switch > agent decision (sparse, eps=0.02, lambda=2)",
            lambda a, b: [a.early_share > b.early_share],
            lambda a, b: a.early_share < b.early_share,
            "Q switch's early share below agent decision's",
            early=True,
            reading=reading,
            base="The Q switch uses more agent actions early in training than agent decision.",
        )
        for e, reading, label in Q_RULES
    ),
    *(
        ClaimSpec(
            f"The Q switch ({label.split(':')[0]}) does not quite reach agent decision.",
            (e, AD_LAM2),
            "π^c return Q switch {a.combined.return_mean}; agent decision λ=2 {b.combined.return_mean}",
            "per seed: Q-switch return < agent decision's, and above pi^b's (a viable option)",
            lambda a, b: [a.combined.return_mean < b.combined.return_mean, a.combined.return_mean > a.baseline.return_mean],
            lambda a, b: a.combined.return_mean > b.combined.return_mean,
            "Q-switch return above agent decision's",
            paper=(("return Q switch", PLAIN_Q, "combined", "return"), ("agent decision", AD_LAM2, "combined", "return")),
            paper_test=lambda p, a, b: p[0] < p[1] and p[0] > np.nanmean(a.baseline.return_mean),
            held_out_defaults=reading == "default",
            reading=reading,
            base=REACH_CLAIM,
        )
        for e, reading, label in Q_RULES
    ),
)
"""The results section's claims but the heatmap's, in the table's order."""
HEATMAP_CLAIM = "In the decision heatmap the agent acts behind the obstacle, the baseline elsewhere."
SUMMARY_ROWS = {spec.claim: (spec.base or spec.claim, spec.reading) for spec in CLAIMS} | {HEATMAP_CLAIM: (HEATMAP_CLAIM, "default")}
"""Each claim's row of the summary and the reading it fills there; the heatmap's reads the default rule's saved models
(the plain-rule runs keep none)."""


def heatmap_claim(heatmap_seed_stats: pd.DataFrame) -> Claim:
    """The agent acts behind the obstacle, the baseline elsewhere: from the decision heatmap's per-seed shares (one row
    per seed with ``agent_share_blocked`` and ``agent_share_free``, averaged over its scenarios)."""
    hs = heatmap_seed_stats.sort_values("seed")
    margin = (hs.agent_share_blocked - hs.agent_share_free).to_numpy(dtype=float)
    scen = int(hs["scenarios"].iloc[0]) if "scenarios" in hs else 1
    return Claim(
        HEATMAP_CLAIM,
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


def claims(
    eval_df: pd.DataFrame,
    train_df: pd.DataFrame,
    heatmap_seed_stats: Optional[pd.DataFrame] = None,
    curves: Optional[pd.DataFrame] = None,
    defaults_reach: Optional[Claim] = None,
) -> list[Claim]:
    """Every claim of the results section whose experiments have run (:data:`CLAIMS`, then the heatmap's). ``curves``: the
    paper's (:func:`shadowrl.report.paper.load_curves`); ``defaults_reach`` (:func:`defaults_reach_claim`): the default
    rule's "does not quite reach agent decision" then compares the two defaults on held-out seeds."""
    final, out = analysis.final_evals(eval_df), []
    for spec in CLAIMS:
        if not set(spec.experiments) <= set(final.experiment) or (spec.early and not set(spec.experiments) <= set(train_df.experiment)):
            continue
        claim = spec.judge(final, train_df, curves)
        if spec.held_out_defaults and defaults_reach is not None:
            claim = dataclasses.replace(defaults_reach, claim=claim.claim, paper_budget=claim.paper_budget, paper_final=claim.paper_final)
        out.append(claim)
    if heatmap_seed_stats is not None and len(heatmap_seed_stats):
        out.append(heatmap_claim(heatmap_seed_stats))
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


def share_after(run: pd.DataFrame, fraction: float, learner_only: bool = False) -> float:
    """The agent's share of one run's training steps after the first ``fraction`` of them; ``learner_only``: of the
    steps where the switch decides (the baseline prefix's left out)."""
    run = run[run.timesteps > fraction * run.timesteps.max()]
    steps = run.length - run.prefix_length if learner_only else run.length
    return run.agent_steps.sum() / max(1, steps.sum())


SHARE_CLAIMS = ("agent_decision_dense_eps02", "agent_decision_sparse_eps002_lam2", "q_switch_plain_sparse_eps002", "q_switch_sparse_eps002")
"""The experiments behind "over 90 % baseline steps"."""


def agent_share_definitions(eval_df: pd.DataFrame, train_df: pd.DataFrame, last_fraction: float = 0.2) -> pd.DataFrame:
    """The agent share behind "over 90 % baseline steps" under every definition the paper's words admit: pi^c's test
    steps at the final evaluation (deployment), and its training steps with and without the baseline prefix, over the
    whole run and its last ``last_fraction``. Per definition ``D``: its mean and std over seeds and the seeds below 0.1
    (columns ``D``, ``D std``, ``D below 0.1``, ``D below 0.1 of``)."""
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
                with_p.append(share_after(g, window))
                without_p.append(share_after(g, window, learner_only=True))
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


NO_RUNS_YET = "no runs yet"
NOT_IN_SCOPE = "not in its runs (scope)"
"""A claim's cell for a variant with no run of its experiments: still to come, or never planned (every run it plans is done)."""

AD_CLAIM_EXPERIMENT = {spec.claim: spec.experiments[0] for spec in CLAIMS if spec.experiments[0].startswith("agent_decision")}
"""The agent-decision claims, each with the confirmation experiment whose π^c it reads."""


DEFAULTS_PROFILES = {"q": ("q_heldout", "q_switch_sparse_eps002"), "agent": ("ad_confirm", "agent_decision_sparse_eps002_lam2")}
"""Where the two defaults ran side by side: held-out seeds 5-9 and the held-out test set, sparse ε = 0.02 (agent decision
with λ = 2, the experiment of the paper's comparison; the variant is the library's default form)."""


def check_default_arm(config: "ExperimentConfig") -> None:  # type: ignore[name-defined]  # noqa: F821
    """Raise unless ``config`` trains the package's default learner of its switch (a "default" column must never read a
    paper-reading arm): the Q switch with the combined-policy target and the twin minimum; agent decision with the bounded
    decision (``decision_gradient="inverting_linear"``)."""
    default_q = config.q is not None and config.q.bootstrap == "switch" and config.q.reduction == "min"
    if not (default_q or (config.agent is not None and config.agent.decision_gradient == "inverting_linear")):
        raise ValueError(f"a default column reads {config.name!r}, which is not the package's default {config.switch!r} learner")


def defaults_reach_claim(eval_df: pd.DataFrame, q_config: "ExperimentConfig", ad_config: "ExperimentConfig") -> Claim:  # type: ignore[name-defined]  # noqa: F821
    """ "The Q switch does not quite reach agent decision", judged between the two defaults on the seeds both ran.

    ``eval_df``: the ``eval.csv`` rows of both runs, with ``experiment`` named as the configs are; the rule is the claim's
    own (:data:`CLAIMS`)."""
    for config in (q_config, ad_config):
        check_default_arm(config)
    reach = next(spec for spec in CLAIMS if spec.held_out_defaults)
    measured = "π^c return Q switch {a.combined.return_mean}; agent decision {b.combined.return_mean} (both defaults, held-out seeds)"
    spec = dataclasses.replace(reach, claim=REACH_CLAIM, experiments=(q_config.name, ad_config.name), measured=measured, paper=(), paper_test=None)
    return spec.judge(analysis.final_evals(eval_df), pd.DataFrame(columns=["experiment"]))


def summary_table(
    claims: pd.DataFrame,
    confirm: pd.DataFrame,
    confirm_claims: pd.DataFrame,
    default_variant: str,
    defaults_reach: Optional[Claim] = None,
    literal: Optional[pd.DataFrame] = None,
) -> pd.DataFrame:
    """One row per claim: the paper's number, ours with the paper's reading and with the package's default, a verdict each.

    ``claims``: the reproduction table (a Q-switch claim once per rule). ``confirm``, ``confirm_claims``: the agent-decision
    confirmation on held-out seeds and its claims' verdicts (:func:`shadowrl.report.screening.claim_verdict_rows`), read
    for ``default_variant``. An agent-only claim (no switch) has the same runs under both headings. ``defaults_reach``:
    the default column of the claim that compares the two switches ("—" without it: never the paper-reading arm).
    ``literal``: :func:`literal_claims`; a claim found there reads it in the paper's column (an agent-only claim moves the
    package's runs to the default column)."""
    rows: dict[str, dict[str, str]] = {}
    for r in claims.itertuples(index=False):
        base, reading = SUMMARY_ROWS[r.claim]
        rows.setdefault(base, {"claim": base, "paper (final, 7.8·10⁵ steps)": r._4}).update(_reading(reading, r.measured, r.verdict, r._2))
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
        reach = defaults_reach
        seeds = "—" if reach is None else f"{reach.row()['seeds where it holds']}, held-out seeds"
        rows[REACH_CLAIM].update(
            _reading("default", "—", "—", seeds) if reach is None else _reading("default", reach.measured, reach.verdict(), seeds)
        )
    read = [] if literal is None else [(SUMMARY_ROWS[r.claim], r) for r in literal.itertuples(index=False)]
    literal_rows = {base: r for (base, reading), r in read if reading == "literal"}
    for row in rows.values():
        agent_only, lit = row["claim"].startswith("Agent-only"), literal_rows.get(row["claim"])
        if agent_only:  # no switch: the same runs under both headings, or the package's settings where the paper's reading ran
            ours = row["ours, literal"] if lit is not None else "the same runs (no switch)"
            row.update(_reading("default", ours, row["verdict, literal"], row["seeds, literal"]))
        if lit is not None:  # a shadow arm's default column is the library default's own runs, kept
            row.update(_reading("literal", f"{lit.measured} ({LITERAL_AGENT_ONLY if agent_only else LITERAL_SHADOW})", lit.verdict, lit._2))
    columns = ["claim", "paper (final, 7.8·10⁵ steps)", *(f"{kind}, {short}" for short in READINGS for kind in ("ours", "verdict", "seeds"))]
    out = pd.DataFrame(list(rows.values())).reindex(columns=columns).fillna("—")
    return out.rename(
        columns={f"{kind}, {short}": f"{kind}, {reading}" for short, reading in READINGS.items() for kind in ("ours", "verdict", "seeds")}
    )


def _reading(short: str, ours: str, verdict: str, seeds: str) -> dict[str, str]:
    """One reading's three cells of a :func:`summary_table` row (``short``: its key in :data:`READINGS`)."""
    return {f"ours, {short}": ours, f"verdict, {short}": verdict, f"seeds, {short}": seeds}


LITERAL_PROFILES = ("paper_literal", "paper_literal_shadow")
"""The literal column's runs under the paper's reading of DDPG: the agent alone (decision 0036) and the shadow arms
(decision 0048 (docs/decisions/0048-literal-shadow-arms.md))."""
LITERAL_AGENT_ONLY = "SB3 2.2.1's DDPG, no π^b prefix; profile `paper_literal`"
LITERAL_SHADOW = "SB3 2.2.1's DDPG; profile `paper_literal_shadow`"


def literal_claims(data_dir: str, curves: Optional[pd.DataFrame] = None) -> Optional[pd.DataFrame]:
    """The claims under the paper's reading of DDPG (issue 50), from the experiments of :data:`LITERAL_PROFILES` whose
    every seed is in: a claim appears once all of its experiments are (``claims`` builds only those it has); ``None``
    while no experiment is complete."""
    evals, trains = zip(*(analysis.complete_rows(name, data_dir) for name in LITERAL_PROFILES))
    if not any(len(e) for e in evals):
        return None
    return reproduction_table(pd.concat(evals, ignore_index=True), pd.concat(trains, ignore_index=True), None, curves)


READINGS = {"literal": "the paper's reading", "default": "the package's default"}
"""The summary's two readings (their short keys inside :func:`summary_table`): each has an ``ours, R`` column, a
``verdict, R`` column (the word) and a ``seeds, R`` column (where it holds)."""


def render_summary(summary: pd.DataFrame) -> pd.DataFrame:
    """:func:`summary_table` as read: each reading's verdict and seeds in one cell, "verdict: seeds" ("—" where none)."""
    shown = summary.copy()
    for reading in READINGS.values():
        shown[f"verdict, {reading}"] = [w if d == "—" else f"{w}: {d}" for w, d in zip(summary[f"verdict, {reading}"], summary[f"seeds, {reading}"])]
    return shown.drop(columns=[f"seeds, {reading}" for reading in READINGS.values()])
