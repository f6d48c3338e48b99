"""The "what we found" cells of the notebooks: sentences generated from the results, never typed.

Each function returns Markdown (an ``IPython.display.Markdown`` when IPython is there), so a notebook ends with what
its data say at whatever profile it ran, and a number never goes stale. A finding's text is a template
(``templates/findings_NAME.md``); the code counts what fills it.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis, screening
from shadowrl.report.paths import template
from shadowrl.report.reproduction import VERDICT_ORDER, headline_policy

POLICY_NAME = {"agent": "π^a", "combined": "π^c", "baseline": "π^b"}


def _found(name: str, **fields: Any) -> Any:
    """``templates/findings_NAME.md`` filled with ``fields``, less the file's last newline, as Markdown."""
    return _markdown(template(f"findings_{name}").removesuffix("\n").format(**fields))


def _markdown(text: str) -> Any:
    try:
        from IPython.display import Markdown

        return Markdown(text)
    except ImportError:  # pragma: no cover - IPython ships with the notebooks' kernel
        return text


def experiment_sentence(final: pd.DataFrame, exp: str) -> str:
    """One experiment: the headline policy's final goal rate, seeds above pi^b, agent share, frozen seeds."""
    pol = headline_policy(exp)
    f = final[(final.experiment == exp) & (final.policy == pol)].sort_values("seed")
    b = final[(final.experiment == exp) & (final.policy == "baseline")].set_index("seed").goal_rate.reindex(f.seed)
    above = int((f.goal_rate.to_numpy() > b.to_numpy()).sum())
    text = (
        f"- `{exp}`: {POLICY_NAME[pol]} goal rate {analysis.format_spread(f.goal_rate)} "
        f"(seeds: {', '.join(f'{v:.2f}' for v in f.goal_rate)}) against π^b {b.mean():.2f}; above π^b in {above} of {len(f)} seeds"
    )
    if pol == "combined":
        exact = int(((f.agent_share == 0) & np.isclose(f.goal_rate.to_numpy(), b.to_numpy())).sum())
        text += f"; agent share {analysis.format_spread(f.agent_share)}"
        if exact:
            text += f"; {exact} seed(s) end as π^b exactly (agent share 0)"
    return text + "."


def final_results(profile: str, data_dir: str, experiments: Sequence[str]) -> Any:
    """Bullet list: per experiment, what its final test-set evaluation says, seed by seed."""
    final = analysis.final_evals(analysis.load_eval(profile, list(experiments), data_dir))
    lines = "\n".join(experiment_sentence(final, e) for e in experiments)
    return _found("final", profile=profiles.load(profile).name, steps=int(final.timesteps.max()), experiments=lines)


def baseline_findings(table: pd.DataFrame) -> Any:
    """Notebook 1: the baseline's goal rate per epsilon and the share of scenarios that block it."""
    rows = [
        f"- ε = {r.epsilon:g}: π^b reaches the goal in {r.goal_rate:.0%} of the {int(r.test_episodes)} test scenarios "
        f"(mean return {r.return_mean:.1f}); {int(r.obstacle_scenarios)} scenarios have an obstacle."
        for r in table.itertuples()
    ]
    return _found("baseline", epsilons="\n".join(rows))


def regret_findings(table: pd.DataFrame, train_df: pd.DataFrame) -> Any:
    """Notebook 7: per experiment, the sign of the final cumulative regret, seed by seed."""
    final = train_df.sort_values("episode").groupby(["experiment", "seed"]).tail(1)
    lines = [
        f"- `{exp}`: {g.cumulative_regret.mean():,.0f} on average; below zero in {int((g.cumulative_regret < 0).sum())} of {len(g)} seeds."
        for exp, g in final.groupby("experiment", sort=False)
    ]
    return _found("regret", experiments="\n".join(lines))


def verdict_findings(table: pd.DataFrame) -> Any:
    """Notebook 8: how many claims got each verdict, and which reproduced or were contradicted."""
    counts = table.verdict.value_counts()
    claims = [f"- *{v}*: {claim}" for v in ("reproduced", "contradicted") for claim in table[table.verdict == v].claim]
    return _found("verdicts", counts=", ".join(f"{counts.get(v, 0)} {v}" for v in VERDICT_ORDER), rows=len(table), claims="\n".join(claims))


def heatmap_findings(seed_stats: pd.DataFrame, margin: float) -> Any:
    """Notebook 6: per seed, the agent's share where the baseline is stuck against elsewhere, over several scenarios."""
    m = (seed_stats.agent_share_blocked - seed_stats.agent_share_free).to_numpy()
    return _found(
        "heatmap",
        scenarios=int(seed_stats.scenarios.iloc[0]),
        blocked=seed_stats.agent_share_blocked.mean(),
        free=seed_stats.agent_share_free.mean(),
        margin=margin,
        above=int((m > margin).sum()),
        seeds=len(m),
        margins=", ".join(f"{v:+.2f}" for v in m),
    )


def screening_findings(table: pd.DataFrame, note: str) -> Any:
    """Notebook 9: the leading variant by the pre-declared criterion, whether any qualifies yet, and the staged screen.
    The screen is closed: it has a complete variant to lead (none without its runs: a smoke regeneration)."""
    if table.empty:
        return _markdown(f"**What we found**: nothing in this data folder ({note}).")
    lead = table[table.stage == "complete"].iloc[0]  # screening.summary gives every row its stage, complete ones first
    qualified = list(table[table.qualifies].variant)
    rest = [
        f"Qualified for confirmation: {', '.join(f'`{v}`' for v in qualified)}."
        if qualified
        else "No variant qualifies yet (a complete variant with k >= 3 of 6, above the control's)."
    ]
    chosen = screening.final_choice(table)
    if chosen is not None:
        rest.append(
            f"The screen is finished; its rule chose {' and '.join(f'`{v}`' for v in chosen)} for confirmation "
            "(the best qualifying variant, and the second only at the same k)."
            if chosen
            else "The screen is finished and no variant qualifies: nothing to confirm."
        )
    for label, start in (
        ("Dropped at the probe (Δ ≤ 0 in both probe runs; not screened further, which is not the same as 'does not work')", "dropped at the probe"),
        ("Out of reach (cannot reach the complete leader's k whatever its missing runs show; not run further)", "out of reach"),
    ):
        names = list(table[table.stage.str.startswith(start)].variant)
        if names:
            rest.append(f"{label}: {', '.join(f'`{v}`' for v in names)}.")
    frozen = analysis.count_text(lead[screening.FROZEN], lead[screening.FROZEN + analysis.OF])
    return _found("screening", note=note, lead=lead.variant, k=screening.k_text(lead), frozen=frozen, runs=int(lead.runs), rest=" ".join(rest))


def confirmation_findings(table: pd.DataFrame, note: str) -> Any:
    """Notebook 9: the confirmation's verdict per variant (the note carries it)."""
    return _found("confirmation", note=note)


def probe_findings(table: pd.DataFrame) -> Any:
    """Notebook 9: what the decision probe shows, run by run (generated from its table; none without the probes: a smoke
    regeneration)."""
    if table.empty:
        return _markdown("**Decision probe**: no probe runs in this data folder.")
    first = table[table["first saturated at step"] != "never"]
    percent = {c: table[c].mul(100).round() for c in ("saturated at the end", "agent acts (probe states)", "critic prefers acting")}
    acts, prefers, saturated = percent["agent acts (probe states)"], percent["critic prefers acting"], percent["saturated at the end"] == 100
    against = table[saturated & (((acts == 0) & (prefers >= 50)) | ((acts == 100) & (prefers < 50)))]
    cases = [
        f"{r.run} seed {r.seed}: agent acts in {r['agent acts (probe states)']:.0%} of the states, critic prefers acting in "
        f"{r['critic prefers acting']:.0%}"
        for _, r in against.iterrows()
    ]
    same = table["same run as the cached one"].value_counts()
    uncached = same.get("no cached run", 0)
    return _found(
        "probe",
        saturated=len(first),
        runs=len(table),
        first=f", first at step {', '.join(sorted(set(first['first saturated at step'])))}" if len(first) else "",
        left=int((first["left saturation at step"] != "never").sum()),
        frozen=int(saturated.sum()),
        against=len(against),
        cases=f" ({'; '.join(cases)})" if cases else "",
        same=same.get("yes", 0),
        uncached=f" ({uncached} without a cached run to compare)" if uncached else "",
    )
