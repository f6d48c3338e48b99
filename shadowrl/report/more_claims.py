"""The paper's remaining claims (issue 50), by the rules decision 0039 (docs/decisions/0039-paper-remaining-claims.md) wrote
before the numbers were computed: regret during training, π^c against π^a, the agent's share over training, and a
variety of systems. Each is a :class:`~shadowrl.report.reproduction.Claim`, judged seed by seed."""

from __future__ import annotations

import numpy as np
import pandas as pd

from shadowrl.report import analysis
from shadowrl.report.reproduction import Claim
from shadowrl.report.spec import Study

SHARE_WINDOW = 0.2
"""The first and the last fifth of the run's training steps, whose agent shares claim 3 compares."""
BEYOND_REACH_AVOID = ("Pendulum + PD", "Mountain Car + energy pumping", "lunar lander, calm air", "lunar lander, wind")
"""The do-no-harm table's systems other than reach-avoid (claim 4)."""


def _share(train: pd.DataFrame, last: bool) -> float:
    end = train.timesteps.max()
    part = train[train.timesteps > (1 - SHARE_WINDOW) * end] if last else train[train.timesteps <= SHARE_WINDOW * end]
    return float(part.agent_steps.sum() / max(1, part.length.sum()))


def regret_claim(data_dir: str, arm: str, label: str) -> Claim:
    train = analysis.load_train("reduced", [arm, "agent_only_sparse_eps002"], data_dir)
    regret = train.groupby(["seed", "experiment"]).cumulative_regret.last().unstack()  # each run's final cumulative regret
    seeds, ours, theirs = list(regret.index), regret[arm].to_numpy(), regret["agent_only_sparse_eps002"].to_numpy()
    return Claim(
        f"Regret during training stays low ({label}).",
        f"cumulative regret {analysis.format_spread(pd.Series(ours), 0)} against the agent alone's {analysis.format_spread(pd.Series(theirs), 0)}",
        "per seed: the shadow arm's cumulative training regret below the agent alone's (sparse ε=0.02, same seed)",
        [ours < theirs],
        ours > theirs,
        "above the agent alone's",
        seeds=seeds,
    )


def pi_c_claim(profile: str, experiment: str, label: str, data_dir: str) -> Claim:
    final = analysis.final_evals(analysis.load_eval(profile, [experiment], data_dir)).pivot(index="seed", columns="policy", values="goal_rate")
    seeds, c, a = list(final.index), final["combined"].to_numpy(), final["agent"].to_numpy()
    return Claim(
        f"π^c outperforms π^a (agent decision, dense ε=0.2; {label}).",
        f"goal rate π^c {analysis.format_spread(pd.Series(c), 2)}, π^a {analysis.format_spread(pd.Series(a), 2)}",
        "per seed: π^c's final goal rate above the same model's agent alone's",
        [c > a],
        c < a,
        "π^a above π^c",
        seeds=seeds,
    )


def share_claim(data_dir: str, experiment: str, label: str) -> Claim:
    runs = dict(list(analysis.load_train("reduced", [experiment], data_dir).groupby("seed")))
    seeds = sorted(runs)
    first, last = (np.array([_share(runs[s], last=window) for s in seeds]) for window in (False, True))
    return Claim(
        f"The agent takes over an increasing share of states ({label}).",
        f"agent share of training steps, first 20 %: {analysis.format_spread(pd.Series(first), 2)}; last 20 %: {analysis.format_spread(pd.Series(last), 2)}",
        "per seed: the agent's share in the last 20 % of training steps above the first 20 %'s",
        [last > first],
        last < first,
        "the last fifth's share below the first's",
        seeds=seeds,
    )


class SystemsClaim(Claim):
    """Claim 4's own rule: contradicted where any system shows the opposite, reproduced only where all hold."""

    def verdict(self) -> str:
        if self.opposite.any():
            return "contradicted"
        return "reproduced" if self.holds.all() else "partly" if self.holds.any() else "not reproduced"


def systems_claim(tables_dir: str) -> Claim:
    harm = pd.read_csv(f"{tables_dir}/do_no_harm.csv")
    rows = harm[harm.task.isin(BEYOND_REACH_AVOID) & harm.arm.str.startswith("Q switch")].set_index("task").reindex(list(BEYOND_REACH_AVOID))
    worse, n = rows["π^c worse than π^b"].to_numpy(dtype=float), rows["seeds compared"].to_numpy(dtype=float)
    return SystemsClaim(
        "Readily deployed on a wide variety of systems (the default Q rule; on the lander on TD3 with a margin).",
        "; ".join(f"{t}: π^c worse than π^b in {int(w)} of {int(k)}" for t, w, k in zip(rows.index, worse, n)),
        "per system beyond reach-avoid: π^c worse than π^b in no seed",
        [worse == 0],
        worse > n / 2,
        "π^c worse than π^b in a majority of the system's seeds",
        seeds=list(range(len(rows))),
    )


def table(data_dir: str, tables_dir: str) -> pd.DataFrame:
    """One row per claim and reading: the measured numbers, the seeds (or systems) where it holds, the verdict."""
    claims = (
        ("literal", regret_claim(data_dir, "q_switch_plain_sparse_eps002", "the plain Q switch")),
        ("default", regret_claim(data_dir, "q_switch_sparse_eps002", "the default Q rule")),
        ("literal", pi_c_claim("reduced", "agent_decision_dense_eps02", "`reduced`, seeds 0-4", data_dir)),
        ("default", pi_c_claim("ad_confirm", "agent_decision_dense_eps02-twin_min_invert_linear", "`ad_confirm`, held-out seeds 5-9", data_dir)),
        ("literal", share_claim(data_dir, "q_switch_plain_sparse_eps002", "the plain Q switch")),
        ("default", share_claim(data_dir, "q_switch_sparse_eps002", "the default Q rule")),
        ("default", systems_claim(tables_dir)),
    )
    rows = pd.DataFrame([{"reading": reading, **claim.row()} for reading, claim in claims])
    return rows[["reading", "claim", "measured", "seeds where it holds", "verdict", "rule"]]


def fill(data_dir: str, figures_dir: str, **_: object) -> dict[str, str]:
    """``tables/more_claims`` and the template's values; after the do-no-harm study, whose table the systems' claim reads."""
    from shadowrl.report.common import tables_dir

    shown = table(data_dir, tables_dir(figures_dir))
    analysis.write_table(shown, "more_claims", tables_dir(figures_dir), caption="The paper's remaining claims (issue 50).")
    rules = "\n".join(f"- {claim}: {rule}." for claim, rule in dict(zip(shown.claim, shown.rule)).items())
    return {"table": shown.drop(columns=["rule"]).to_markdown(index=False), "rules": rules}


STUDY = Study("more_claims", (), fill, shipped_only=True, document="more_claims", after="calibration", link="the paper's remaining claims")
