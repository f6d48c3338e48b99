"""The "what we found" cells of the notebooks: sentences generated from the results, never typed.

Each function returns Markdown (an ``IPython.display.Markdown`` when IPython is there), so a notebook ends with what
its data say at whatever profile it ran, and a number never goes stale. A finding's text is a template
(``templates/findings_NAME.md``); the code counts what fills it.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np
import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis, screening
from shadowrl.report.paths import sentences, template
from shadowrl.report.reproduction import VERDICT_ORDER, headline_policy

POLICY_NAME = {"agent": "π^a", "combined": "π^c", "baseline": "π^b"}


def _found(name: str, rows: Optional[Sequence[dict]] = None, **fields: Any) -> Any:
    """``templates/findings_NAME.md`` filled with ``fields``, less the file's last newline, as Markdown. ``rows``: one
    bullet per row, its fields filled into the sentence ``NAME`` of ``templates/findings_rows.md`` (the template's ``{rows}``)."""
    if rows is not None:
        line = sentences("findings_rows")[name]
        fields["rows"] = "\n".join(line.format(**row) for row in rows)
    return _markdown(template(f"findings_{name}").removesuffix("\n").format(**fields))


def _markdown(text: str) -> Any:
    try:
        from IPython.display import Markdown

        return Markdown(text)
    except ImportError:  # pragma: no cover - IPython ships with the notebooks' kernel
        return text


def experiment_row(final: pd.DataFrame, exp: str) -> dict[str, Any]:
    """One experiment's fields of its ``final`` sentence: the headline policy's final goal rate, seeds above pi^b, and
    for π^c the agent share and the seeds that end as π^b exactly."""
    pol = headline_policy(exp)
    f = final[(final.experiment == exp) & (final.policy == pol)].sort_values("seed")
    b = final[(final.experiment == exp) & (final.policy == "baseline")].set_index("seed").goal_rate.reindex(f.seed)
    exact = int(((f.agent_share == 0) & np.isclose(f.goal_rate.to_numpy(), b.to_numpy())).sum())
    return {
        "experiment": exp,
        "policy": POLICY_NAME[pol],
        "goal": analysis.format_spread(f.goal_rate),
        "per_seed": ", ".join(f"{v:.2f}" for v in f.goal_rate),
        "baseline": b.mean(),
        "above": int((f.goal_rate.to_numpy() > b.to_numpy()).sum()),
        "seeds": len(f),
        "share": f"; agent share {analysis.format_spread(f.agent_share)}" if pol == "combined" else "",
        "exact": f"; {exact} seed(s) end as π^b exactly (agent share 0)" if pol == "combined" and exact else "",
    }


def final_results(profile: str, data_dir: str, experiments: Sequence[str]) -> Any:
    """Bullet list: per experiment, what its final test-set evaluation says, seed by seed."""
    final = analysis.final_evals(analysis.load_eval(profile, list(experiments), data_dir))
    rows = [experiment_row(final, e) for e in experiments]
    return _found("final", rows, profile=profiles.load(profile).name, steps=int(final.timesteps.max()))


def baseline_findings(table: pd.DataFrame) -> Any:
    """Notebook 1: the baseline's goal rate per epsilon and the share of scenarios that block it."""
    return _found("baseline", table.to_dict("records"))


def regret_findings(table: pd.DataFrame, train_df: pd.DataFrame) -> Any:
    """Notebook 7: per experiment, the sign of the final cumulative regret, seed by seed."""
    final = train_df.sort_values("episode").groupby(["experiment", "seed"]).tail(1)
    per_experiment = final.groupby("experiment", sort=False).cumulative_regret.agg(mean="mean", below=lambda r: int((r < 0).sum()), seeds="size")
    return _found("regret", per_experiment.reset_index().to_dict("records"))


def verdict_findings(table: pd.DataFrame) -> Any:
    """Notebook 8: how many claims got each verdict, and which reproduced or were contradicted."""
    counts = table.verdict.value_counts()
    rows = [{"verdict": v, "claim": claim} for v in ("reproduced", "contradicted") for claim in table[table.verdict == v].claim]
    return _found("verdicts", rows, counts=", ".join(f"{counts.get(v, 0)} {v}" for v in VERDICT_ORDER), total=len(table))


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
    """Notebook 9: the leading variant by the pre-declared criterion, those that qualify, the rule's choice and the staged
    screen. The screen is closed with its choice made: a table still open, or choosing none, is an error (an empty one is
    a smoke regeneration without its runs)."""
    if table.empty:
        return _markdown(f"**What we found**: nothing in this data folder ({note}).")
    chosen = screening.final_choice(table)
    if not chosen:
        raise ValueError(f"the screen {screening.SCREEN_PROFILE!r} is closed and chose its variants; this table is still open or chooses none")
    lead = table[table.stage == "complete"].iloc[0]  # screening.summary gives every row its stage, complete ones first
    # the staged screen's stopped variants, each stage's label (templates/findings_stages.md) keyed by its stage's start
    stopped = {label: list(table[table.stage.str.startswith(start)].variant) for start, label in sentences("findings_stages").items()}
    return _found(
        "screening",
        note=note,
        lead=lead.variant,
        k=screening.k_text(lead),
        frozen=analysis.count_text(lead[screening.FROZEN], lead[screening.FROZEN + analysis.OF]),
        runs=int(lead.runs),
        qualified=_names(table[table.qualifies].variant),
        chosen=" and ".join(f"`{v}`" for v in chosen),
        stages="".join(f" {label}: {_names(names)}." for label, names in stopped.items() if names),
    )


def _names(variants: Sequence[str]) -> str:
    return ", ".join(f"`{v}`" for v in variants)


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
