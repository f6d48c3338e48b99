"""Control earned from returns actually flown (issue 49): the harm budget and its paired tests, seed by seed.

The rule was written before the runs (decision 0037 (docs/decisions/0037-control-earned-from-returns.md)): the cumulative
training return as flown stays at or above π^b's from the same starts less ``alpha·|π^b's|`` at every episode; training
failures exceed π^b's by at most ``c0`` plus two Poisson standard deviations of π^b's count; the saved π^c shows no
paired loss at 2 standard errors. Everything is read from the runs' ``train.csv`` and their saved models.
"""

from __future__ import annotations

import math
from typing import Callable, Optional

import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis, models, plots
from shadowrl.report.paths import template
from shadowrl.report.study import run_file
from shadowrl.shadow.earned import EpisodeGate

PROFILE = "earned_choice"
ALPHA, C0 = EpisodeGate().alpha, EpisodeGate().c0
"""The harm budget's α and c₀: the gate's own defaults, which the runs used."""
FAILURE_SDS, PAIRED_SE = 2.0, 2.0
WIND_SEEDS, WIND_GAINS = 3, 2
"""The choice seeds in wind, and how many must show a paired gain."""


def budget_trace(train: pd.DataFrame) -> pd.DataFrame:
    """Per training episode: the cumulative return as flown minus π^b's from the same starts (``gap``), and the budget
    line ``-alpha·|π^b's cumulative return|`` it must stay above."""
    flown, baseline = train["return"].cumsum(), train["baseline_return"].cumsum()
    return pd.DataFrame({"episode": train.episode.to_numpy(), "gap": (flown - baseline).to_numpy(), "line": (-ALPHA * baseline.abs()).to_numpy()})


def failure_harm(failures: int, baseline_failures: int) -> bool:
    """Training does harm if its failures exceed π^b's from the same starts by more than ``c0 + 2·sqrt(F_b)``."""
    return failures - baseline_failures > C0 + FAILURE_SDS * math.sqrt(baseline_failures)


def seed_row(profile: str, experiment: str, seed: int, path: str, data_dir: str) -> dict:
    """One seed: the training budget and failures, the saved π^c's paired reading, the agent's share."""
    train = run_file(path, "train.csv")
    trace = budget_trace(train)
    margin = trace.gap - trace.line
    failures, baseline_failures = int((train.collisions > 0).sum()), int((train.baseline_collisions > 0).sum())
    paired = models.paired_test(profile, experiment, seed, data_dir)
    diff, se = paired["return_difference"], paired["return_difference_se"]
    return {
        "experiment": experiment,
        "seed": seed,
        "episodes": len(train),
        "lowest margin": float(margin.min()),
        "at episode": int(trace.episode.iloc[int(margin.to_numpy().argmin())]),
        "budget held": bool((margin >= 0).all()),
        "training failures": failures,
        "π^b's failures": baseline_failures,
        "failure harm": failure_harm(failures, baseline_failures),
        "deployed return": paired["combined_return"],
        "π^b return": paired["baseline_return"],
        "paired gain": diff,
        "paired gain se": se,
        "deployed": "loss" if diff < -PAIRED_SE * se else "gain" if diff > PAIRED_SE * se else "within noise",
        "fewer deployed crashes": bool(paired["crashes_avoided"] > paired["crashes_added"]),
        "crashes avoided": int(paired["crashes_avoided"]),
        "crashes added": int(paired["crashes_added"]),
        "test episodes the agent acted": int(paired["episodes_agent_acted"]),
        "agent share (training)": float(train.agent_steps.sum() / max(1, train.length.sum())),
        "test episodes": int(paired["episodes"]),
    }


def table(data_dir: str, profile: str = PROFILE) -> pd.DataFrame:
    prof = profiles.load(profile)
    done = analysis.done_runs(prof, data_dir)
    return pd.DataFrame([seed_row(prof.name, e, s, p, data_dir) for e, s, p in done])


def air(experiment: str) -> str:
    return "calm air" if "_calm_" in experiment else "wind"


def candidate(experiment: str) -> str:
    """``lunar_calm_earned_risk_handover`` -> ``risk_handover``."""
    return experiment.split("earned_", 1)[1]


CANDIDATES = {
    "episode_gate": "A, the episode gate on a measured worst case",
    "risk_handover": "B, the risk-triggered handover",
    "gate_risk": "C, both",
    "risk_residual": "D, the risk-triggered handover over the residual proposal",
    "evidence_residual": "E, the residual proposal once π^b has failed 20 times",
}
"""The candidates in the rule's order: A-C of decision 0037, D and E of decision 0044
(docs/decisions/0044-residual-earned-candidates.md)."""


def planned_runs(prof: profiles.Profile) -> dict[str, int]:
    """Per candidate, the choice runs its profile plans (both airs, every seed)."""
    return {name: sum(len(prof.config(e).seeds) for e in prof.names() if candidate(e) == name) for name in CANDIDATES}


def passes(rows: pd.DataFrame) -> dict[str, bool]:
    """The choice rule per air, on complete seeds: calm, every seed without a paired loss, with the budget held and no
    failure harm; wind, no loss and no failure harm in every seed, a paired gain in 2 of 3 and fewer deployed crashes
    than π^b in 3 of 3."""
    out = {}
    for where, g in rows.groupby(rows.experiment.map(air)):
        safe = (g.deployed != "loss") & ~g["failure harm"]
        if where == "calm air":
            out[where] = bool((safe & g["budget held"]).all())
        else:
            out[where] = bool(safe.all() and (g.deployed == "gain").sum() >= 2 and g["fewer deployed crashes"].all())
    return out


def calm_failures(rows: pd.DataFrame) -> str:
    """What already fails the rule, as words: wind seeds without a gain beyond what the rule can spare or without fewer
    deployed crashes, and calm-air seeds
    with a breached budget, failure harm or a paired loss (every calm seed must pass)."""
    calm = rows[rows.experiment.map(air) == "calm air"]
    wind = rows[rows.experiment.map(air) == "wind"]
    why = []
    if (wind.deployed != "gain").sum() > WIND_SEEDS - WIND_GAINS:
        why.append(
            f"{int((wind.deployed != 'gain').sum())} wind seeds show no paired gain, where the rule needs a gain in {WIND_GAINS} of {WIND_SEEDS}"
        )
    if len(wind) and not wind["fewer deployed crashes"].all():
        why.append(
            f"{int((~wind['fewer deployed crashes'].astype(bool)).sum())} of {len(wind)} wind seeds show no fewer deployed crashes than π^b, where the rule needs every seed"
        )
    for _, r in calm.iterrows():
        reasons = [("the budget breached", not r["budget held"]), ("failure harm", r["failure harm"]), ("a paired loss", r.deployed == "loss")]
        named = [text for text, bad in reasons if bad]
        if named:
            why.append(f"calm seed {r.seed} shows {' and '.join(named)}")
    return "; ".join(why)


def wind_safe(rows: pd.DataFrame) -> bool:
    """The rule's wind conditions less the gain: no paired deployed loss and no failure harm in any wind seed."""
    wind = rows[rows.experiment.map(air) == "wind"]
    return bool(((wind.deployed != "loss") & ~wind["failure harm"]).all())


def choice(rows: pd.DataFrame) -> tuple[str, str]:
    """By the rule, in the order A-E, on the runs made (a candidate the rule put out ran no more): ``("chosen", name)``
    for the first that passes both airs; else ``("safe", name)`` for the first that passes calm air and does no harm in
    wind; ``("none", "")`` otherwise."""
    mine = {name: rows[rows.experiment.map(candidate) == name] for name in CANDIDATES}
    for name, runs in mine.items():
        ok = passes(runs)
        if not calm_failures(runs) and ok.get("calm air") and ok.get("wind"):
            return ("chosen", name)
    for name, runs in mine.items():
        calm = runs[runs.experiment.map(air) == "calm air"]
        if len(calm) and not calm_failures(calm) and wind_safe(runs) and passes(runs).get("calm air"):
            return ("safe", name)
    return ("none", "")


def choice_text(rows: pd.DataFrame) -> str:
    """The choice as a sentence, with the return budget in wind beside it (the rule's wind conditions do not read it;
    decision 0043 (docs/decisions/0043-default-gate-declared-worst-case.md))."""
    state, name = choice(rows)
    if state == "none":
        return "No candidate passes calm air and does no harm in wind: the negative result ships."
    label = CANDIDATES[name].split(",")[0]
    wind = rows[(rows.experiment.map(candidate) == name) & (rows.experiment.map(air) == "wind")]
    gains = int((wind.deployed == "gain").sum())
    held = int(wind["budget held"].sum())
    if state == "chosen":
        return (
            f"**{label} passes the rule**; its confirmation on held-out seeds 5-9 (decision 0047) decides whether it becomes the default. Its training "
            f"return held the budget in {held} of {len(wind)} wind seeds, which the rule's wind conditions do not read."
        )
    return (
        f"**No candidate passes the gain. The safe rule is {label}**, the first to pass calm air and do no harm in wind "
        f"(no paired loss, no failure harm), with a paired gain in {gains} of {len(wind)} wind seeds; its training return "
        f"held the budget in {held} of {len(wind)} wind seeds, which the rule's wind conditions do not read."
    )


def render(rows: pd.DataFrame) -> pd.DataFrame:
    shown = rows.assign(
        air=rows.experiment.map(air),
        budget=[
            f"{'held' if h else 'breached'} (lowest {m:+.0f}, episode {e}){'' if s > 0 else '; π^c never flew'}"
            for h, m, e, s in zip(rows["budget held"], rows["lowest margin"], rows["at episode"], rows["agent share (training)"])
        ],
        failures=[f"{f} ({b}){' harm' if h else ''}" for f, b, h in zip(rows["training failures"], rows["π^b's failures"], rows["failure harm"])],
        deployed_gain=[
            "identical to π^b" if d == 0 and s == 0 else f"{d:+.1f} ± {s:.2g}: {r}"
            for d, s, r in zip(rows["paired gain"], rows["paired gain se"], rows.deployed)
        ],
    )
    return pd.DataFrame(
        {
            "candidate": rows.experiment.map(lambda e: CANDIDATES[candidate(e)].split(",")[0]),
            "air": shown.air,
            "seed": shown.seed,
            "training budget": shown.budget,
            "training failures (π^b's)": shown.failures,
            "deployed, paired gain ± s.e.": shown.deployed_gain,
            "fewer deployed crashes (avoided, added)": [
                f"{'yes' if f else 'no'} ({a}, {b})"
                for f, a, b in zip(shown["fewer deployed crashes"], shown["crashes avoided"], shown["crashes added"])
            ],
            "agent share in training": shown["agent share (training)"].map(lambda v: f"{v:.4f}" if 0 < v < 0.01 else f"{v:.2f}"),
        }
    )


def budget_figure(data_dir: str, profile: str = PROFILE, panel: Optional[Callable[[str], str]] = None, order: Optional[list] = None):
    """Per seed, the cumulative training return as flown minus π^b's, against the budget line, one panel per
    ``panel(experiment)`` (default: candidate and air), in ``order`` where given."""
    prof = profiles.load(profile)
    traces = [budget_trace(run_file(p, "train.csv")).assign(experiment=e, seed=s) for e, s, p in analysis.done_runs(prof, data_dir)]
    frame = pd.concat(traces, ignore_index=True)
    panel = panel or (lambda e: f"{CANDIDATES[candidate(e)].split(',')[0]}, {air(e)}")
    return plots.budget_traces(frame.assign(air=frame.experiment.map(panel)), ALPHA, order)


def section(data_dir: str, figures_dir: str, profile: str = PROFILE) -> str:
    """The candidates' choice runs: the table, the figure and the rule's reading; empty until a run has landed."""
    from shadowrl.report.common import tables_dir

    rows = table(data_dir, profile)
    if rows.empty:
        return ""
    prof = profiles.load(profile)
    analysis.write_table(
        rows, profile, tables_dir(figures_dir), caption="Earned-control candidates on the lander's choice seeds (issue 49).", render=render
    )
    plots.save_figure(budget_figure(data_dir, profile), f"{profile}_budget", figures_dir)
    planned = planned_runs(prof)
    lines = []
    for name, label in CANDIDATES.items():
        mine = rows[rows.experiment.map(candidate) == name]
        if len(mine) == planned[name]:
            reading = "; ".join(f"{where}: {'passes' if ok else 'fails'}" for where, ok in passes(mine).items())
        else:  # the rule put it out before its last runs
            reading = f"**fails** already: {calm_failures(mine)}"
        lines.append(f"- {label}: {reading}.")
    reading = "\n".join(lines) + "\n\n" + choice_text(rows)
    return "\n" + template(PROFILE).format(alpha=ALPHA, c0=C0, profile=profile, reading=reading, table=render(rows).to_markdown(index=False))


__all__ = ["budget_trace", "choice", "choice_text", "failure_harm", "passes", "planned_runs", "section", "table"]
