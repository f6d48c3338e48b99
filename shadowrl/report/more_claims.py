"""The paper's remaining claims (issue 50), by the rules decision 0039 (docs/decisions/0039-paper-remaining-claims.md) wrote
before the numbers were computed: regret during training, π^c against π^a, the agent's share over training, and a
variety of systems. The first three are declared as the results section's claims are (a
:class:`~shadowrl.report.reproduction.ClaimSpec` on one profile's runs) and judged seed by seed by the same rules."""

from __future__ import annotations

import pandas as pd

from shadowrl.report import analysis
from shadowrl.report.reproduction import Claim, ClaimSpec
from shadowrl.report.spec import Study

BEYOND_REACH_AVOID = ("Pendulum + PD", "Mountain Car + energy pumping", "lunar lander, calm air", "lunar lander, wind")
"""The do-no-harm table's systems other than reach-avoid (claim 4)."""
AGENT_ALONE = "agent_only_sparse_eps002"
Q_READINGS = (("literal", "q_switch_plain_sparse_eps002", "the plain Q switch"), ("default", "q_switch_sparse_eps002", "the default Q rule"))
PI_C_READINGS = (
    ("literal", "reduced", "agent_decision_dense_eps02", "`reduced`, seeds 0-4"),
    ("default", "ad_confirm", "agent_decision_dense_eps02-twin_min_invert_linear", "`ad_confirm`, held-out seeds 5-9"),
)

CLAIMS = (
    *(
        ClaimSpec(
            f"Regret during training stays low ({label}).",
            (arm, AGENT_ALONE),
            "cumulative regret {a.regret} against the agent alone's {b.regret}",
            "per seed: the shadow arm's cumulative training regret below the agent alone's (sparse ε=0.02, same seed)",
            lambda a, b: [a.regret < b.regret],
            lambda a, b: a.regret > b.regret,
            "above the agent alone's",
            reading=reading,
        )
        for reading, arm, label in Q_READINGS
    ),
    *(
        ClaimSpec(
            f"π^c outperforms π^a (agent decision, dense ε=0.2; {label}).",
            (experiment,),
            "goal rate π^c {a.combined.goal_rate}, π^a {a.agent.goal_rate}",
            "per seed: π^c's final goal rate above the same model's agent alone's",
            lambda a: [a.combined.goal_rate > a.agent.goal_rate],
            lambda a: a.combined.goal_rate < a.agent.goal_rate,
            "π^a above π^c",
            reading=reading,
            profile=profile,
        )
        for reading, profile, experiment, label in PI_C_READINGS
    ),
    *(
        ClaimSpec(
            f"The agent takes over an increasing share of states ({label}).",
            (arm,),
            "agent share of training steps, first 20 %: {a.early_share}; last 20 %: {a.late_share}",
            "per seed: the agent's share in the last 20 % of training steps above the first 20 %'s",
            lambda a: [a.late_share > a.early_share],
            lambda a: a.late_share < a.early_share,
            "the last fifth's share below the first's",
            reading=reading,
        )
        for reading, arm, label in Q_READINGS
    ),
)
"""The remaining claims judged on runs, in the table's order."""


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
    rows = []
    for claim in CLAIMS:
        evals, train = (load(claim.profile, claim.experiments, data_dir) for load in (analysis.load_eval, analysis.load_train))
        rows.append({"reading": claim.reading, **claim.judge(analysis.final_evals(evals), train).row()})
    rows.append({"reading": "default", **systems_claim(tables_dir).row()})
    return pd.DataFrame(rows)[["reading", "claim", "measured", "seeds where it holds", "verdict", "rule"]]


def fill(data_dir: str, figures_dir: str, **_: object) -> dict[str, str]:
    """``tables/more_claims`` and the template's values; after the do-no-harm study, whose table the systems' claim reads."""
    from shadowrl.report.common import tables_dir

    shown = table(data_dir, tables_dir(figures_dir))
    analysis.write_table(shown, "more_claims", tables_dir(figures_dir), caption="The paper's remaining claims (issue 50).")
    rules = "\n".join(f"- {claim}: {rule}." for claim, rule in dict(zip(shown.claim, shown.rule)).items())
    return {"table": shown.drop(columns=["rule"]).to_markdown(index=False), "rules": rules}


STUDY = Study("more_claims", (), fill, shipped_only=True, document="more_claims", after="calibration", link="the paper's remaining claims")
