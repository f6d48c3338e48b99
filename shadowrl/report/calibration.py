"""Calibration against the paper past 10⁵ steps (issue 25): our seeds beside the paper's curve on its grid.

The criterion was written before the runs (docs/decisions.md, "Calibration past 10⁵ steps"): at each judged
grid step, one of our seeds is *in*, *below* or *above* the band of the paper's mean ± 2 standard deviations
(its error bars are the std over its 5 seeds), read from that seed's ``eval.csv`` row at exactly that step.
"""

from __future__ import annotations

import itertools
from typing import Optional

import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis
from shadowrl.report import paper as paper_curves
from shadowrl.report.study import run_file

PROFILE = "calibration"
GRID = (60_000, 120_000, 180_000, 240_000, 300_000)
"""The paper's evaluation grid up to our budget."""
JUDGED = (180_000, 240_000, 300_000)
"""Where the paper's agent-only curve has left zero (mean >= 0.09); the earlier steps are shown, not judged."""
BAND_WIDTH = 2.0
"""The band is the paper's mean ± this many of its standard deviations, clipped to [0, 1]."""
QUORUM = 2
"""Seeds (of 3) that must lie in (below, above) the band at a judged step."""
AGENT, Q_SWITCH = "agent_only_dense_eps02", "q_switch_plain_sparse_eps002"
POLICY = {AGENT: "agent", Q_SWITCH: "combined"}
"""Which of our policies each calibration experiment sets against the paper's curve (its Fig. 2 π^a, its Fig. 4 π^c)."""


def _position(value: float, low: float, high: float) -> str:
    return "below" if value < low else "above" if value > high else "in"


def calibration_table(data_dir: str, curves: Optional[pd.DataFrame] = None) -> pd.DataFrame:
    """One row per (experiment, grid step, seed that has reached it): our goal rate, the paper's mean and std,
    the band, and where the seed lies. Empty while no calibration run is done."""
    prof = profiles.load(PROFILE)
    done = analysis.done_runs(prof, data_dir)
    if not done:
        return pd.DataFrame()
    curves = paper_curves.load_curves(data_dir) if curves is None else curves
    rows = []
    for experiment, seed, path in done:
        ev = run_file(path, "eval.csv")
        ours = ev[ev.policy == POLICY[experiment]].set_index("timesteps").goal_rate
        for step in GRID:
            mean, std, paper_step = paper_curves.paper_value(curves, experiment, POLICY[experiment], "goal_rate", step)
            if paper_step != step or step not in ours.index:
                continue
            low, high = max(0.0, mean - BAND_WIDTH * std), min(1.0, mean + BAND_WIDTH * std)
            value = float(ours.loc[step])
            rows.append(
                {
                    "experiment": experiment,
                    "step": step,
                    "seed": seed,
                    "goal rate": value,
                    "paper mean": mean,
                    "paper std": std,
                    "band low": low,
                    "band high": high,
                    "position": _position(value, low, high),
                    "judged": step in JUDGED,
                }
            )
    return pd.DataFrame(rows)


POSITIONS = ("in", "below", "above")


def _rule(counts: dict[int, dict[str, int]]) -> str:
    """The pre-declared rule on complete counts: per judged step, how many seeds lie in, below and above the band."""
    if all(counts[s].get("in", 0) >= QUORUM for s in JUDGED):
        return "tracks the paper"
    for side in ("below", "above"):
        if sum(counts[s].get(side, 0) >= QUORUM for s in JUDGED) >= 2:
            return f"{side} the paper"
    return "partly"


def _completions(missing: int) -> list[dict[str, int]]:
    """Every way ``missing`` seeds can fall in, below or above the band at one step (as counts)."""
    return [{"in": i, "below": b, "above": missing - i - b} for i in range(missing + 1) for b in range(missing + 1 - i)]


def possible_verdicts(table: pd.DataFrame, experiment: str, seeds_expected: int = 3) -> set[str]:
    """The verdicts the rule can still give, over every position the seeds not yet at a judged step may take there."""
    g = table[(table.experiment == experiment) & table.judged] if len(table) else table
    have = {s: (g[g.step == s].position.value_counts().to_dict() if len(g) else {}) for s in JUDGED}
    outcomes = {
        s: [{p: have[s].get(p, 0) + extra[p] for p in POSITIONS} for extra in _completions(seeds_expected - sum(have[s].values()))] for s in JUDGED
    }
    verdicts: set[str] = set()
    for combo in itertools.product(*(outcomes[s] for s in JUDGED)):
        verdicts.add(_rule(dict(zip(JUDGED, combo))))
    return verdicts


def verdict(table: pd.DataFrame, experiment: str, seeds_expected: int = 3) -> str:
    """The pre-declared verdict for one experiment: tracks / below / above the paper / partly; before every seed
    is in, the verdict if the seeds in hand already fix it (whatever the rest give), else interim with what is open."""
    g = table[(table.experiment == experiment) & table.judged] if len(table) else table
    seeds = sorted(set(g.seed)) if len(g) else []
    complete = len(seeds) == seeds_expected and all((g.step == s).sum() == seeds_expected for s in JUDGED)
    still = possible_verdicts(table, experiment, seeds_expected)  # one verdict when every seed is in
    if complete:
        return next(iter(still))
    reached = f"{len(seeds)} of {seeds_expected} seeds have reached the judged steps" + (
        f" ({', '.join(f'{int((g.step == s).sum())} at {s:,}' for s in JUDGED)})" if len(g) else ""
    )
    if len(still) == 1:
        return f"{next(iter(still))}, decided early: {reached}, and no position of the rest can change the verdict"
    order = ["tracks the paper", "below the paper", "above the paper", "partly"]
    return f"interim: {reached}; still open: {' or '.join(v for v in order if v in still)}"


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per experiment and grid step: the paper's mean and std, its band, our seeds' values, and how many lie in, below
    and above it (numbers as numbers; :func:`render_summary` shows them)."""
    if table.empty:
        return table
    rows = []
    for (experiment, step), g in table.groupby(["experiment", "step"], sort=True):
        r = g.iloc[0]
        rows.append(
            {
                "experiment": experiment,
                "step": int(step),
                "judged": bool(r.judged),
                **{column: r[column] for column in ("paper mean", "paper std", "band low", "band high")},
                "ours per seed": ", ".join(f"{v:.2f}" for v in g.sort_values("seed")["goal rate"]),
                **{f"seeds {p}": int((g.position == p).sum()) for p in POSITIONS},
                "seeds": len(g),
            }
        )
    return pd.DataFrame(rows)


def render_summary(numbers: pd.DataFrame) -> pd.DataFrame:
    """:func:`summary` as read: the paper's "mean ± std", its band "low-high", the seeds "in / below / above of n"."""
    if numbers.empty:
        return numbers
    n = numbers
    counts = [" / ".join(str(int(r[f"seeds {p}"])) for p in POSITIONS) + f" of {int(r.seeds)}" for _, r in n.iterrows()]
    return pd.DataFrame(
        {
            "experiment": n.experiment,
            "step": n.step.map("{:,}".format),
            "judged": n.judged.map({True: "yes", False: "no"}),
            "paper": [analysis.format_mean_std(m, s) for m, s in zip(n["paper mean"], n["paper std"])],
            "band": [f"{lo:.2f}-{hi:.2f}" for lo, hi in zip(n["band low"], n["band high"])],
            "ours per seed": n["ours per seed"],
            "seeds in / below / above": counts,
        }
    )


CURVES = {"agent": "Fig. 2 π^a, dense ε = 0.2", "combined": "Fig. 4 π^c, plain Q rule"}
"""The paper's curve that each of our policies is set against."""


def verdict_table(table: pd.DataFrame) -> pd.DataFrame:
    """Per calibration experiment: the paper's curve it is set against and its verdict (:func:`verdict`)."""
    return pd.DataFrame([{"experiment": e, "paper curve": CURVES[POLICY[e]], "verdict": verdict(table, e)} for e in POLICY])


def verdict_lines(table: pd.DataFrame) -> list[str]:
    return [f"`{r.experiment}` (the paper's {r['paper curve']}): **{r.verdict}**" for _, r in verdict_table(table).iterrows()]


READINGS = {
    "both below": "both below the paper: a part they share, DDPG's settings (learning rate, noise, update cadence) or the "
    "evaluation (test-set draw, goal detection), is harder or weaker than the paper's",
    AGENT + " below": "only the agent alone below: the dense reward's shaping or the ε = 0.2 goal, since the Q-switch run shares "
    "the learner and the evaluation",
    Q_SWITCH + " below": "only the Q switch below: the plain Q rule as implemented (actor bootstrap, one critic) or the sparse "
    "reward, not DDPG in general",
    "above": "above the paper: our task is easier than the paper's (obstacle placement, start distribution), or our evaluation more lenient",
}
"""What a miss would say, as docs/decisions.md ("Calibration past 10⁵ steps") wrote it before the runs."""


def reading(table: pd.DataFrame) -> str:
    """The pre-written reading that the two verdicts select (:data:`READINGS`); says so while a verdict is still open."""
    final = {e: possible_verdicts(table, e) for e in POLICY}
    if any(len(v) != 1 for v in final.values()):
        return (
            'What the verdicts say is read once both are final (docs/decisions.md, "Calibration past 10⁵ steps", its bullet "What a miss would say").'
        )
    verdicts = {e: next(iter(v)) for e, v in final.items()}
    below = [e for e in POLICY if verdicts[e] == "below the paper"]
    lines = []
    if len(below) == 2:
        lines.append(READINGS["both below"])
    elif below:
        lines.append(READINGS[below[0] + " below"])
    above = [e for e in POLICY if verdicts[e] == "above the paper"]
    if above:
        lines.append(f"{' and '.join(f'`{e}`' for e in above)} {READINGS['above']}")
    for e in POLICY:
        if verdicts[e] == "tracks the paper":
            lines.append(f"`{e}` tracks the paper: no miss to read")
        elif verdicts[e] == "partly":
            lines.append(f"`{e}` partly: the rule finds neither a match nor a miss, and no reading was written for that")
    return (
        'What the verdicts say, by the readings written before the runs (docs/decisions.md, "Calibration past 10⁵ steps", its bullet "What a miss would say"): '
        + "; ".join(lines)
        + "."
    )


def per_seed_curves(data_dir: str) -> pd.DataFrame:
    """Every evaluation row of the done calibration runs (for the figure), with ``experiment`` and ``seed``."""
    prof = profiles.load(PROFILE)
    done = analysis.done_runs(prof, data_dir)
    if not done:
        return pd.DataFrame()
    frames = [run_file(p, "eval.csv").assign(experiment=e, seed=s) for e, s, p in done]
    df = pd.concat(frames, ignore_index=True)
    return df[[POLICY[e] == p for e, p in zip(df.experiment, df.policy)]]


__all__ = [
    "GRID",
    "JUDGED",
    "READINGS",
    "calibration_table",
    "per_seed_curves",
    "possible_verdicts",
    "reading",
    "render_summary",
    "summary",
    "verdict",
    "verdict_lines",
    "verdict_table",
]
