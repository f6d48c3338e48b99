"""The reproduction table: each claim of the paper's results section, our number, and a verdict.

Verdict rules are fixed here, before looking at results, so the table cannot be argued into
shape. "reproduced" means every condition of the claim holds on the mean over seeds; "partly"
means some do; "not reproduced" means none do. Numbers are final test-set evaluations,
mean ± std over seeds.
"""

from __future__ import annotations

from typing import Optional

import pandas as pd

from shadowrl import analysis

CLAIM_EXPERIMENTS = (
    "agent_only_sparse_eps002", "agent_only_sparse_eps02", "agent_only_dense_eps002", "agent_only_dense_eps02",
    "agent_decision_sparse_eps002", "agent_decision_dense_eps02", "agent_decision_sparse_eps002_lam2",
    "q_switch_sparse_eps002", "q_switch_plain_sparse_eps002",
)
FAIL_GOAL_RATE = 0.05
"""Goal rate at or below which a policy "fails"."""
BASELINE_STEPS = 0.9
"""The paper's "over 90 % baseline steps": agent share below 0.1."""
MATCH = 0.05
"""Goal rates within this of each other "match" (collapse to pi^b)."""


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
        hit = signatures[((signatures.final_distance - row.final_distance).abs() <= SIGNATURE_TOLERANCE)
                         & ((signatures.collision_rate - row.collision_rate).abs() <= SIGNATURE_TOLERANCE)]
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
        row = {"experiment": exp, "policy": pol,
               **{m: analysis.per_seed_values(final, exp, pol, m, 1 if m == "return_mean" else 2) for m in PER_SEED_METRICS}}
        if signatures is not None and exp in signatures:
            row["pi^a constant action"] = constant_action_matches(final, exp, signatures[exp])
        rows.append(row)
    return pd.DataFrame(rows)


def _verdict(conditions: list[bool]) -> str:
    if all(conditions):
        return "reproduced"
    return "partly" if any(conditions) else "not reproduced"


def reproduction_table(eval_df: pd.DataFrame, train_df: pd.DataFrame, heatmap_stats: Optional[dict[str, float]] = None) -> pd.DataFrame:
    final = analysis.final_evals(eval_df)

    def stat(exp: str, pol: str, metric: str) -> tuple[float, float]:
        v = final[(final.experiment == exp) & (final.policy == pol)][metric]
        return (float(v.mean()), float(v.std(ddof=0))) if len(v) else (float("nan"), float("nan"))

    def fmt(exp: str, pol: str, metric: str, label: str) -> str:
        m, s = stat(exp, pol, metric)
        return f"{label} {analysis.format_mean_std(m, s)}"

    base = stat("agent_only_sparse_eps002", "baseline", "goal_rate")[0]
    rows = []

    # 1. agent-only sparse fails at both epsilon.
    g002, g02 = stat("agent_only_sparse_eps002", "agent", "goal_rate")[0], stat("agent_only_sparse_eps02", "agent", "goal_rate")[0]
    rows.append(("Agent-only (no shadow mode) with a sparse reward fails at both ε.",
                 f"{fmt('agent_only_sparse_eps002', 'agent', 'goal_rate', 'goal rate ε=0.02:')}; {fmt('agent_only_sparse_eps02', 'agent', 'goal_rate', 'ε=0.2:')}",
                 [g002 <= FAIL_GOAL_RATE, g02 <= FAIL_GOAL_RATE], f"goal rate of pi^a <= {FAIL_GOAL_RATE} at each ε"))

    # 2. agent-only dense moves toward the goal but misses it, worse at 0.02.
    d_start, _ = stat("agent_only_dense_eps002", "agent", "start_distance")
    d002, _ = stat("agent_only_dense_eps002", "agent", "final_distance")
    d02, _ = stat("agent_only_dense_eps02", "agent", "final_distance")
    gd002, gd02 = stat("agent_only_dense_eps002", "agent", "goal_rate")[0], stat("agent_only_dense_eps02", "agent", "goal_rate")[0]
    rows.append(("Agent-only with a dense reward moves toward the goal but misses it, worse at ε=0.02.",
                 f"final distance ε=0.02: {d002:.2f}, ε=0.2: {d02:.2f} (start {d_start:.2f}); "
                 f"{fmt('agent_only_dense_eps002', 'agent', 'goal_rate', 'goal rate ε=0.02:')}, {fmt('agent_only_dense_eps02', 'agent', 'goal_rate', 'ε=0.2:')}",
                 [d002 < d_start and d02 < d_start, gd002 < base and gd02 < base, gd002 < gd02],
                 "final < start distance at both ε; goal rate below pi^b at both; ε=0.02 below ε=0.2"))

    # 3. agent decision, sparse: collapses to pi^b.
    gc, share = stat("agent_decision_sparse_eps002", "combined", "goal_rate")[0], stat("agent_decision_sparse_eps002", "combined", "agent_share")[0]
    rows.append(("Agent decision with a sparse reward (λ=0) collapses to π^b.",
                 f"{fmt('agent_decision_sparse_eps002', 'combined', 'goal_rate', 'π^c goal rate')} vs π^b {base:.2f}; "
                 f"{fmt('agent_decision_sparse_eps002', 'combined', 'agent_share', 'agent share')}",
                 [abs(gc - base) <= MATCH, share < 1 - BASELINE_STEPS], f"abs(goal rate - pi^b) <= {MATCH}; agent share < {1 - BASELINE_STEPS:.1f}"))

    # 4. agent decision, dense, eps 0.2: beats pi^b with > 90 % baseline steps.
    gb02 = stat("agent_decision_dense_eps02", "baseline", "goal_rate")[0]
    rb02 = stat("agent_decision_dense_eps02", "baseline", "return_mean")[0]
    gc, rc = stat("agent_decision_dense_eps02", "combined", "goal_rate")[0], stat("agent_decision_dense_eps02", "combined", "return_mean")[0]
    share = stat("agent_decision_dense_eps02", "combined", "agent_share")[0]
    rows.append(("Agent decision, dense reward, ε=0.2: π^c beats π^b with over 90 % baseline steps.",
                 f"{fmt('agent_decision_dense_eps02', 'combined', 'return_mean', 'π^c return')} vs π^b {rb02:.1f}; goal rate {gc:.2f} vs {gb02:.2f}; "
                 f"{fmt('agent_decision_dense_eps02', 'combined', 'agent_share', 'agent share')}",
                 [rc > rb02, share < 1 - BASELINE_STEPS], "pi^c return > pi^b return; agent share < 0.1"))

    # 5. lambda = 2 makes sparse eps 0.02 trainable and lowers the variance.
    g2, s2 = stat("agent_decision_sparse_eps002_lam2", "combined", "goal_rate")
    g0, s0 = stat("agent_decision_sparse_eps002", "combined", "goal_rate")
    r2s = stat("agent_decision_sparse_eps002_lam2", "combined", "return_mean")[1]
    r0s = stat("agent_decision_sparse_eps002", "combined", "return_mean")[1]
    rows.append(("λ=2 makes sparse ε=0.02 trainable (π^c above π^b) and lowers the variance.",
                 f"π^c goal rate λ=2: {analysis.format_mean_std(g2, s2)}, λ=0: {analysis.format_mean_std(g0, s0)}, π^b {base:.2f}; "
                 f"return std over seeds λ=2: {r2s:.1f}, λ=0: {r0s:.1f}",
                 [g2 > base, g2 > g0, r2s < r0s], "goal rate > pi^b and > lambda=0; return std over seeds below lambda=0's"))

    # 6. Q switch, sparse: beats pi^b with > 90 % baseline steps (our default rule and the plain rule).
    for exp, label in (("q_switch_sparse_eps002", "our default rule"), ("q_switch_plain_sparse_eps002", "the paper's plain rule")):
        gq, share = stat(exp, "combined", "goal_rate")[0], stat(exp, "combined", "agent_share")[0]
        rows.append((f"Q switch, sparse ε=0.02 ({label}): π^c beats π^b with over 90 % baseline steps.",
                     f"{fmt(exp, 'combined', 'goal_rate', 'π^c goal rate')} vs π^b {base:.2f}; {fmt(exp, 'combined', 'agent_share', 'agent share')}",
                     [gq > base, share < 1 - BASELINE_STEPS], "goal rate > pi^b; agent share < 0.1"))

    # 7. Q switch uses more agent actions early than the agent decision.
    eq, eqs = analysis.early_agent_share(train_df, "q_switch_sparse_eps002")
    ea, eas = analysis.early_agent_share(train_df, "agent_decision_sparse_eps002_lam2")
    rows.append(("The Q switch uses more agent actions early in training than agent decision.",
                 f"agent share of the first 20 % of training steps: Q switch {analysis.format_mean_std(eq, eqs)}, agent decision (λ=2) {analysis.format_mean_std(ea, eas)}",
                 [eq > ea], "early training agent share, Q switch > agent decision (sparse, eps=0.02)"))

    # 8. Q switch does not quite reach agent decision.
    rq = stat("q_switch_sparse_eps002", "combined", "return_mean")[0]
    ra = stat("agent_decision_sparse_eps002_lam2", "combined", "return_mean")[0]
    rows.append(("The Q switch does not quite reach agent decision.",
                 f"{fmt('q_switch_sparse_eps002', 'combined', 'return_mean', 'π^c return Q switch')}; {fmt('agent_decision_sparse_eps002_lam2', 'combined', 'return_mean', 'agent decision λ=2')}",
                 [rq < ra, rq > stat("q_switch_sparse_eps002", "baseline", "return_mean")[0]],
                 "Q-switch return < agent decision's; and still above pi^b's (a viable option)"))

    # 9. Heatmap: the agent acts behind the obstacle.
    if heatmap_stats is not None:
        b, f = heatmap_stats["agent_share_blocked"], heatmap_stats["agent_share_free"]
        rows.append(("In the decision heatmap the agent acts behind the obstacle, the baseline elsewhere.",
                     f"agent acts on {b:.0%} of positions where the baseline gets stuck, {f:.0%} elsewhere",
                     [b > 0.5, f < 0.5], "agent share > 0.5 where the baseline is stuck and < 0.5 elsewhere"))

    return pd.DataFrame(
        [{"claim": c, "measured": m, "verdict": _verdict(conds), "rule": rule} for c, m, conds, rule in rows]
    )
