"""Calibration against the paper past 10⁵ steps (issue 25): our seeds beside the paper's curve on its grid.

The criterion was written before the runs (decision 0017 (docs/decisions/0017-calibration-past-1e5-steps.md)): at each judged
grid step, one of our seeds is *in*, *below* or *above* the band of the paper's mean ± 2 standard deviations
(its error bars are the std over its 5 seeds), read from that seed's ``eval.csv`` row at exactly that step.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np
import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis, plots
from shadowrl.report import paper as paper_curves
from shadowrl.report.common import tables_dir
from shadowrl.report.paths import template
from shadowrl.report.spec import Study
from shadowrl.report.study import done_runs, run_file, runs_done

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


def calibration_table(data_dir: str, curves: Optional[pd.DataFrame] = None, profile: str = PROFILE) -> pd.DataFrame:
    """One row per (experiment, grid step, seed that has reached it): our goal rate, the paper's mean and std,
    the band, and where the seed lies. ``profile``: the calibration's, or another with the same experiments as variants
    (``paper_ddpg``); ``experiment`` is then the variant's experiment."""
    prof = profiles.load(profile)
    curves = paper_curves.load_curves(data_dir) if curves is None else curves
    rows = []
    for name, seed, path in analysis.done_runs(prof, data_dir):
        experiment = prof.split(name)[0]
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


def verdict(table: pd.DataFrame, experiment: str, seeds_expected: int = 3) -> str:
    """The pre-declared verdict for one experiment (tracks / below / above the paper / partly), which needs every seed at
    every judged step: the calibration and the paper's DDPG reading are closed with all of them there (before, their
    study was its progress line), so a table with fewer is an error, not an interim verdict."""
    g = table[(table.experiment == experiment) & table.judged] if len(table) else table
    reached = [int((g.step == s).sum()) if len(g) else 0 for s in JUDGED]
    if reached != [seeds_expected] * len(JUDGED):
        raise ValueError(f"{experiment}: {min(reached)} of {seeds_expected} seeds have reached every judged step; the calibration is closed with all")
    return _rule({s: g[g.step == s].position.value_counts().to_dict() for s in JUDGED})


def _grid(table: pd.DataFrame, cells: Callable[[str, int, pd.DataFrame], dict]) -> pd.DataFrame:
    """One row per experiment and grid step of ``table`` (:func:`calibration_table`): what every calibration table opens
    with, the experiment, the step, whether it is judged and the paper's number and band there (the same on each of the
    group's rows), then ``cells(experiment, step, rows)``."""
    rows = []
    for (experiment, step), g in table.groupby(["experiment", "step"], sort=True):
        r = g.iloc[0]
        paper = {column: r[column] for column in ("paper mean", "paper std", "band low", "band high")}
        rows.append({"experiment": experiment, "step": int(step), "judged": bool(r.judged), **paper, **cells(experiment, step, g)})
    return pd.DataFrame(rows)


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per experiment and grid step: the paper's mean and std, its band, our seeds' values, and how many lie in, below
    and above it (numbers as numbers; :func:`render_summary` shows them)."""

    def cells(experiment: str, step: int, g: pd.DataFrame) -> dict:
        return {"ours per seed": _per_seed(g), **{f"seeds {p}": int((g.position == p).sum()) for p in POSITIONS}, "seeds": len(g)}

    return _grid(table, cells)


def _per_seed(g: pd.DataFrame) -> str:
    return ", ".join(f"{v:.2f}" for v in g.sort_values("seed")["goal rate"])


def render_summary(numbers: pd.DataFrame) -> pd.DataFrame:
    """:func:`summary` as read: the paper's "mean ± std", its band "low-high", the seeds "in / below / above of n"."""
    n = numbers
    counts = [" / ".join(str(int(r[f"seeds {p}"])) for p in POSITIONS) + f" of {int(r.seeds)}" for _, r in n.iterrows()]
    return pd.DataFrame({**_grid_cells(n), "ours per seed": n["ours per seed"], "seeds in / below / above": counts})


def _grid_cells(n: pd.DataFrame) -> dict[str, list]:
    """The columns every calibration table opens with: the experiment, the grid step, whether it is judged, the
    paper's "mean ± std" and its band "low-high", at three decimals: goal rates on 100 test starts are whole hundredths, so
    a seed on the band's printed edge reads in or out as the table says."""
    return {
        "experiment": n.experiment,
        "step": n.step.map("{:,}".format),
        "judged": n.judged.map({True: "yes", False: "no"}),
        "paper": [analysis.spread_text(m, sd) for m, sd in zip(n["paper mean"], n["paper std"])],
        "band": [f"{lo:.3f}-{hi:.3f}" for lo, hi in zip(n["band low"], n["band high"])],
    }


CURVES = {"agent": "Fig. 2 π^a, dense ε = 0.2", "combined": "Fig. 4 π^c, plain Q rule"}
"""The paper's curve that each of our policies is set against."""


def verdict_table(table: pd.DataFrame) -> pd.DataFrame:
    """Per calibration experiment: the paper's curve it is set against and its verdict (:func:`verdict`)."""
    return pd.DataFrame([{"experiment": e, "paper curve": CURVES[POLICY[e]], "verdict": verdict(table, e)} for e in POLICY])


READINGS = {
    "both below": "both below the paper: a part they share, DDPG's settings (learning rate, noise, update cadence) or the "
    "evaluation (test-set draw, goal detection), is harder or weaker than the paper's",
    AGENT + " below": "only the agent alone below: the dense reward's shaping or the ε = 0.2 goal, since the Q-switch run shares "
    "the learner and the evaluation",
    Q_SWITCH + " below": "only the Q switch below: the plain Q rule as implemented (actor bootstrap, one critic) or the sparse "
    "reward, not DDPG in general",
    "above": "above the paper: our task is easier than the paper's (obstacle placement, start distribution), or our evaluation more lenient",
}
"""What a miss would say, as decision 0017 (docs/decisions/0017-calibration-past-1e5-steps.md) wrote it before the runs."""


def reading(table: pd.DataFrame) -> str:
    """The pre-written reading that the two verdicts select (:data:`READINGS`)."""
    verdicts = {e: verdict(table, e) for e in POLICY}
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
        'What the verdicts say, by the readings written before the runs (decision 0017 (docs/decisions/0017-calibration-past-1e5-steps.md), its bullet "What a miss would say"): '
        + "; ".join(lines)
        + "."
    )


def per_seed_curves(data_dir: str, profile: str = PROFILE) -> pd.DataFrame:
    """Every evaluation row of the done calibration runs (for the figure), with ``experiment`` and ``seed``."""
    prof = profiles.load(profile)
    frames = [run_file(p, "eval.csv").assign(experiment=prof.split(e)[0], seed=s) for e, s, p in analysis.done_runs(prof, data_dir)]
    df = pd.concat(frames, ignore_index=True)
    return df[[POLICY[e] == p for e, p in zip(df.experiment, df.policy)]]


# ---------------------------------------------------------------------- the paper's DDPG reading (issue 50)
PAPER_DDPG = "paper_ddpg"
"""The profile that runs both calibration curves under SB3 2.2.1's own DDPG defaults (decision 0036
(docs/decisions/0036-paper-ddpg-reading.md)); its controls are the calibration runs above (the package's settings, the same seeds)."""
FLAT_AT_MOST = 0.05
"""A seed is *flat* where its goal rate is at most this at every judged step (the clipped band counts it as in)."""
FLAT_QUORUM = 2
"""A "tracks the paper" with this many flat seeds (of 3) reads "flat, below the paper's mean"."""
FLAT = "flat, below the paper's mean"
DDPG_READINGS = {
    (AGENT, "tracks the paper"): "the DDPG settings explain the gap: the literal column runs under the paper's reading, "
    "and the package's settings are a deviation that makes the agent alone stronger than the paper's",
    (AGENT, "above the paper"): "the settings are not the main cause: what is left is the task (obstacle placement, "
    "starts) or the evaluation, and nothing more is searched",
    (AGENT, "below the paper"): "the paper's agent lies between the two readings: the settings are a main cause, but "
    "neither reading matches; the literal column still runs under the paper's reading, and every literal agent-only "
    "verdict says that its agent alone is weaker than the paper's",
    (Q_SWITCH, "tracks the paper"): "the shipped calibration's miss came from the settings",
    (Q_SWITCH, "below the paper"): "the plain rule as implemented is weaker than the paper's, whatever DDPG's settings",
}
"""What each outcome says, as decision 0036 (docs/decisions/0036-paper-ddpg-reading.md) wrote it before the runs; *flat* reads
as *below*; an outcome without a line is reported as it is."""


def flat_seeds(table: pd.DataFrame, experiment: str) -> list[int]:
    """The seeds whose goal rate is at most :data:`FLAT_AT_MOST` at every judged step (all of them reached)."""
    g = table[(table.experiment == experiment) & table.judged]
    return sorted(int(seed) for seed, r in g.groupby("seed") if len(r) == len(JUDGED) and (r["goal rate"] <= FLAT_AT_MOST).all())


def ddpg_verdict(table: pd.DataFrame, experiment: str) -> str:
    """The calibration rule on the paper's reading, with the flat count: "tracks" on mostly flat seeds is no match."""
    v = verdict(table, experiment)
    return FLAT if v == "tracks the paper" and len(flat_seeds(table, experiment)) >= FLAT_QUORUM else v


def ddpg_reading(experiment: str, verdict_text: str) -> str:
    """The pre-written line the verdict selects; a verdict without a line says so."""
    key = "below the paper" if verdict_text == FLAT else verdict_text
    return DDPG_READINGS.get((experiment, key), "no reading was written for this outcome; reported as it is")


def constant_from(curves: pd.DataFrame, experiment: str, seed: int) -> Optional[int]:
    """The first evaluation step from which the seed's deployed return never changes again (a constant action, as a
    saturated actor gives), if that is before its last evaluation; else None."""
    g = curves[(curves.experiment == experiment) & (curves.seed == seed)].sort_values("timesteps")
    values = g.return_mean.to_numpy()
    if len(values) < 3:
        return None
    differs = np.flatnonzero(values != values[-1])
    first = int(differs[-1]) + 1 if len(differs) else 0
    return int(g.timesteps.iloc[first]) if first < len(values) - 1 else None


def ddpg_comparison(ours: pd.DataFrame, control: pd.DataFrame) -> pd.DataFrame:
    """Per experiment and grid step: the paper's mean and std, the band, our seeds under the paper's reading (``ours``,
    :func:`calibration_table` of :data:`PAPER_DDPG`) and under the package's settings (``control``, the calibration
    runs' own :func:`calibration_table`, the same seeds), numbers as numbers."""

    def cells(experiment: str, step: int, g: pd.DataFrame) -> dict:
        return {
            "paper's reading per seed": _per_seed(g),
            "package's settings per seed": _per_seed(control[(control.experiment == experiment) & (control.step == step)]),
            "seeds in": int((g.position == "in").sum()),
            "seeds": len(g),
        }

    return _grid(ours, cells)


def render_ddpg_comparison(numbers: pd.DataFrame) -> pd.DataFrame:
    """:func:`ddpg_comparison` as read, its grid columns as :func:`render_summary` shows them."""
    n = numbers
    return pd.DataFrame(
        {
            **_grid_cells(n),
            "paper's reading (SB3 2.2.1), per seed": n["paper's reading per seed"],
            "package's settings, per seed": n["package's settings per seed"],
            "paper's reading in the band": [f"{i} of {k}" for i, k in zip(n["seeds in"], n.seeds)],
        }
    )


def deploys_baseline(data_dir: str, experiment: str, share: float = 0.01) -> list[int]:
    """The seeds of the paper's-reading run of ``experiment`` whose final π^c is π^b: the same test return as π^b's,
    with the agent acting on under ``share`` of the steps (a seed "in the band" that way learned nothing of its own)."""
    prof = profiles.load(PAPER_DDPG)
    out = []
    for name, seed, path in done_runs(prof, data_dir, [n for n in prof.names() if prof.split(n)[0] == experiment]):
        final = run_file(path, "eval.csv")
        final = final[final.timesteps == final.timesteps.max()].set_index("policy")
        if (
            "combined" in final.index
            and np.isclose(final.return_mean["combined"], final.return_mean["baseline"])
            and final.agent_share["combined"] < share
        ):
            out.append(int(seed))
    return out


def ddpg_verdicts(table: pd.DataFrame, as_baseline: dict[str, list[int]]) -> pd.DataFrame:
    """Per experiment (``table``: :func:`calibration_table` of :data:`PAPER_DDPG`): the verdict, the seeds run
    and planned, and the seeds whose π^c is π^b (``as_baseline``, :func:`deploys_baseline`; "none" where none is)."""
    prof = profiles.load(PAPER_DDPG)
    rows = []
    for experiment in POLICY:
        mine = table[table.experiment == experiment]
        names = [n for n in prof.names() if prof.split(n)[0] == experiment]
        rows.append(
            {
                "experiment": experiment,
                "verdict": ddpg_verdict(table, experiment),
                "seeds": int(mine.seed.nunique()),
                "planned": sum(len(prof.config(n).seeds) for n in names),
                "seeds deploying π^b": ", ".join(str(seed) for seed in as_baseline[experiment]) or "none",
            }
        )
    return pd.DataFrame(rows)


def ddpg_verdict_lines(data_dir: str, table: pd.DataFrame, as_baseline: dict[str, list[int]]) -> list[str]:
    """Per experiment: the verdict, its flat seeds, any seed frozen at a constant action (and whether that is π^b's,
    ``as_baseline``), and its reading."""
    per_seed = per_seed_curves(data_dir, PAPER_DDPG)
    lines = []
    for experiment in POLICY:
        v = ddpg_verdict(table, experiment)
        flat = flat_seeds(table, experiment)
        seeds = sorted(set(table[table.experiment == experiment].seed))
        frozen = {s: constant_from(per_seed, experiment, s) for s in seeds}
        baseline_text = ", π^b's (the agent acts on under 1 % of the steps)"
        frozen_text = "; ".join(
            f"seed {s} deploys one constant return from {step:,} steps on{baseline_text if s in as_baseline[experiment] else ''}"
            for s, step in frozen.items()
            if step is not None
        )
        lines.append(
            f"`{experiment}` (the paper's {CURVES[POLICY[experiment]]}), under the paper's reading: **{v}**; flat seeds "
            f"{analysis.count_text(len(flat), len(seeds))}{' (' + frozen_text + ')' if frozen_text else ''}. "
            f"What it says, as written before the runs: {ddpg_reading(experiment, v)}."
        )
    return lines


def literal_sentence(data_dir: str, literal: pd.DataFrame) -> str:
    """Which agent-only claims the literal column reads under the paper's DDPG (``literal``:
    :func:`reproduction.literal_claims`, as the summary read it; profile ``paper_literal`` is closed, every claim of
    its runs in), then decision 0048's shadow arms."""
    named = "; ".join(f'"{c}"' for c in literal.claim if c.startswith("Agent-only"))
    return (
        f"The literal column reads the paper's DDPG, without the prefix, for {named}; the package's settings move to the "
        f"default column (profile `paper_literal`: {runs_done(profiles.load('paper_literal'), data_dir)})." + shadow_sentence(data_dir, literal)
    )


def shadow_sentence(data_dir: str, literal: Optional[pd.DataFrame]) -> str:
    """Decision 0048's shadow arms under the paper's DDPG: which claims read them, or their progress until one is in."""
    prof = profiles.load("paper_literal_shadow")
    read = [] if literal is None else [c for c in literal.claim if not c.startswith("Agent-only")]
    if not analysis.done_runs(prof, data_dir):
        return ""
    where = (
        f"reads them for {len(read)} claim{'s' if len(read) != 1 else ''}" if read else "reads a shadow claim from them once all of its runs are in"
    )
    return (
        f" The literal shadow arms under the paper's DDPG (decision 0048 (docs/decisions/0048-literal-shadow-arms.md); prefix kept): "
        f"the literal column {where} (profile `{prof.name}`: {runs_done(prof, data_dir)})."
    )


def paper_ddpg_section(data_dir: str, figures_dir: str, curves: pd.DataFrame, control: pd.DataFrame, literal: pd.DataFrame) -> str:
    """The calibration's two curves under the paper's reading of DDPG (issue 50; decision 0036
    (docs/decisions/0036-paper-ddpg-reading.md)), beside the package's settings on the same seeds (``control``, the
    calibration runs' table, as the calibration section read it)."""
    table = calibration_table(data_dir, curves, PAPER_DDPG)
    numbers = ddpg_comparison(table, control)
    prof = profiles.load(PAPER_DDPG)
    analysis.write_table(
        numbers,
        "paper_ddpg",
        tables_dir(figures_dir),
        caption="The calibration curves under the paper's reading of DDPG (SB3 2.2.1's defaults) and under the package's settings, same seeds (issue 50).",
        render=render_ddpg_comparison,
    )
    fig = plots.calibration(
        per_seed_curves(data_dir, PAPER_DDPG),
        table,
        curves,
        POLICY,
        f"The paper's DDPG reading: {analysis.run_facts(PAPER_DDPG, prof.names(), data_dir)}",
        label="paper's reading",
        control=per_seed_curves(data_dir),
        control_label="package's settings (calibration runs)",
    )
    plots.save_figure(fig, "paper_ddpg", figures_dir)
    as_baseline = {e: deploys_baseline(data_dir, e) for e in POLICY}
    analysis.write_table(
        ddpg_verdicts(table, as_baseline),
        "paper_ddpg_verdicts",
        tables_dir(figures_dir),
        caption="The calibration rule on the paper's reading of DDPG (issue 50).",
    )
    return "\n" + template("paper_ddpg").format(
        progress=runs_done(prof, data_dir),
        flat_at_most=FLAT_AT_MOST,
        flat_quorum=FLAT_QUORUM,
        flat=FLAT,
        lines="\n".join(f"- {line}" for line in ddpg_verdict_lines(data_dir, table, as_baseline)),
        literal=literal_sentence(data_dir, literal),
        table=render_ddpg_comparison(numbers).to_markdown(index=False),
    )


def fill(
    data_dir: str, figures_dir: str, curves: Optional[pd.DataFrame] = None, literal: Optional[pd.DataFrame] = None, **_: object
) -> dict[str, str]:
    """The calibration's tables and figure, the paper's DDPG reading beside it, and the template's values (``curves``:
    the paper's, :func:`shadowrl.report.paper.load_curves`; ``literal``: the claims the literal column reads,
    :func:`shadowrl.report.reproduction.literal_claims`, as the summary read them)."""
    if curves is None:
        raise ValueError("data/paper/curves.csv is missing: the calibration compares our seeds with the paper's curves")
    table = calibration_table(data_dir, curves)
    numbers = summary(table)
    caption = "Our seeds against the paper's mean ± 2 std on its grid (issue 25)."
    analysis.write_table(numbers, "calibration", tables_dir(figures_dir), caption=caption, render=render_summary)
    caption = "Calibration past 10⁵ steps: the verdict per experiment, by the rule of docs/decisions.md (issue 25)."
    verdicts = verdict_table(table)
    analysis.write_table(verdicts, "calibration_verdicts", tables_dir(figures_dir), caption=caption)
    title = f"Calibration: {analysis.run_facts(PROFILE, list(POLICY), data_dir)}"
    plots.save_figure(plots.calibration(per_seed_curves(data_dir), table, curves, POLICY, title), "calibration", figures_dir)
    return {
        "status": runs_done(profiles.load(PROFILE), data_dir) + ".",
        "verdicts": "\n".join(f"- `{r.experiment}` (the paper's {r['paper curve']}): **{r.verdict}**" for _, r in verdicts.iterrows()),
        "reading": reading(table),
        "table": "\n" + render_summary(numbers).to_markdown(index=False),
        "paper_ddpg": paper_ddpg_section(data_dir, figures_dir, curves, table, literal),
    }


STUDY = Study("calibration", (PROFILE,), fill, document="calibration", after="agent_decision",
              link="the calibration past 10⁵ steps and the paper's DDPG reading")  # fmt: skip
