"""Calibration against the paper past 10⁵ steps (issue 25): our seeds beside the paper's curve on its grid.

The criterion was written before the runs (decision 0017 (docs/decisions/0017-calibration-past-1e5-steps.md)): at each judged
grid step, one of our seeds is *in*, *below* or *above* the band of the paper's mean ± 2 standard deviations
(its error bars are the std over its 5 seeds), read from that seed's ``eval.csv`` row at exactly that step.
"""

from __future__ import annotations

from typing import Any, Callable, Iterator, Optional

import numpy as np
import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.report import analysis, plots, reproduction, study
from shadowrl.report import paper as paper_curves
from shadowrl.report.common import tables_dir
from shadowrl.report.paths import sentences, template
from shadowrl.report.spec import PerSeed, Rows, Study, Table, Value
from shadowrl.report.study import done_runs, eval_rows, run_file, runs_done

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
CURVES = {"agent": "Fig. 2 π^a, dense ε = 0.2", "combined": "Fig. 4 π^c, plain Q rule"}
"""The paper's curve that each of our policies is set against."""


def _position(value: float, low: float, high: float) -> str:
    return "below" if value < low else "above" if value > high else "in"


def per_seed_curves(data_dir: str, profile: str = PROFILE) -> pd.DataFrame:
    """Every evaluation row of the done runs of the policy each experiment sets against the paper (:data:`POLICY`)."""
    df = eval_rows(profiles.load(profile), data_dir)
    return df[[POLICY[e] == p for e, p in zip(df.experiment, df.policy)]]


def calibration_table(data_dir: str, curves: Optional[pd.DataFrame] = None, profile: str = PROFILE) -> pd.DataFrame:
    """One row per (experiment, grid step, seed that has reached it): our goal rate, the paper's mean and std,
    the band, and where the seed lies. ``profile``: the calibration's, or another with the same experiments as variants
    (``paper_ddpg``); ``experiment`` is then the variant's experiment."""
    curves = paper_curves.load_curves(data_dir) if curves is None else curves
    rows = []
    for (experiment, seed), g in per_seed_curves(data_dir, profile).groupby(["experiment", "seed"], sort=False):
        ours = g.set_index("timesteps").goal_rate
        for step in GRID:
            mean, std, paper_step = paper_curves.paper_value(curves, experiment, POLICY[experiment], "goal_rate", step)
            if paper_step == step and step in ours.index:
                low, high, value = max(0.0, mean - BAND_WIDTH * std), min(1.0, mean + BAND_WIDTH * std), float(ours.loc[step])
                band = {"paper mean": mean, "paper std": std, "band low": low, "band high": high}
                position = {"position": _position(value, low, high), "judged": step in JUDGED}
                rows.append({"experiment": experiment, "step": step, "seed": seed, "goal rate": value, **band, **position})
    return pd.DataFrame(rows)


def by_step(table: pd.DataFrame, control: Optional[pd.DataFrame] = None) -> Iterator[tuple[dict, Rows]]:
    """The groups of a calibration table (:func:`calibration_table`): per experiment and grid step, its seeds' rows;
    with ``control`` (the calibration runs' own table beside another reading's), each group carries the control seeds'
    goal rates at that step as ``control``."""
    for (experiment, step), g in table.groupby(["experiment", "step"], sort=True):
        if control is not None:
            theirs = control[(control.experiment == experiment) & (control.step == step)].sort_values("seed")["goal rate"]
            g = g.assign(control=", ".join(f"{v:.2f}" for v in theirs))
        yield {"experiment": experiment}, g


def _same(column: str) -> Callable[[Rows], Any]:
    """A cell that is the same on each of a grid step's rows: the step, the paper's number and its band there."""
    return lambda g: g[column].iloc[0]


def _seeds(position: str) -> Callable[[Rows], int]:
    return lambda g: int((g.position == position).sum())


GRID_COLUMNS = (
    Value("step", _same("step"), spec=","),
    Value("judged", _same("judged"), shown=lambda r: "yes" if r.judged else "no"),
    Value("paper mean", _same("paper mean"), shown=lambda r: analysis.spread_text(r["paper mean"], r["paper std"])),
    Value("paper std", _same("paper std")),
    Value("band low", _same("band low"), shown=lambda r: f"{r['band low']:.3f}-{r['band high']:.3f}"),
    Value("band high", _same("band high")),
)
"""What every calibration table opens with after the experiment, shown as the paper's "mean ± std" and its band
"low-high" at three decimals: goal rates on 100 test starts are whole hundredths, so a seed on the band's printed edge
reads in or out as the table says."""
GRID_SHOWN = {"hidden": ("paper std", "band high"), "labels": (("paper mean", "paper"), ("band low", "band"))}

SUMMARY = Table(
    "calibration",
    "Our seeds against the paper's mean ± 2 std on its grid (issue 25).",
    (
        *GRID_COLUMNS,
        PerSeed("goal rate", name="ours per seed"),
        Value(
            "seeds in", _seeds("in"), shown=lambda r: f"{int(r['seeds in'])} / {int(r['seeds below'])} / {int(r['seeds above'])} of {int(r.seeds)}"
        ),
        Value("seeds below", _seeds("below")),
        Value("seeds above", _seeds("above")),
        Value("seeds", len),
    ),
    hidden=(*GRID_SHOWN["hidden"], "seeds below", "seeds above", "seeds"),
    labels=(*GRID_SHOWN["labels"], ("seeds in", "seeds in / below / above")),
)
"""Per experiment and grid step: the paper's number and band, our seeds' values, and how many lie in, below and above it."""

DDPG_TABLE = Table(
    "paper_ddpg",
    "The calibration curves under the paper's reading of DDPG (SB3 2.2.1's defaults) and under the package's settings, same seeds (issue 50).",
    (
        *GRID_COLUMNS,
        PerSeed("goal rate", name="paper's reading per seed"),
        Value("package's settings per seed", _same("control")),
        Value("seeds in", _seeds("in"), shown=lambda r: analysis.count_text(r["seeds in"], r.seeds)),
        Value("seeds", len),
    ),
    hidden=(*GRID_SHOWN["hidden"], "seeds"),
    labels=(
        *GRID_SHOWN["labels"],
        ("paper's reading per seed", "paper's reading (SB3 2.2.1), per seed"),
        ("package's settings per seed", "package's settings, per seed"),
        ("seeds in", "paper's reading in the band"),
    ),
)
"""The calibration grid under the paper's reading of DDPG (:func:`by_step` with the calibration runs as ``control``)."""


def verdict(table: pd.DataFrame, experiment: str, seeds_expected: int = 3) -> str:
    """The pre-declared verdict for one experiment: *tracks the paper* where :data:`QUORUM` seeds are in the band at every
    judged step, *below* (*above*) where they are below (above) at two or more, *partly* otherwise. It needs every seed
    at every judged step: the calibration and the paper's DDPG reading are closed with all of them there (before, their
    study was its progress line), so a table with fewer is an error, not an interim verdict."""
    g = table[(table.experiment == experiment) & table.judged] if len(table) else table
    reached = [int((g.step == s).sum()) if len(g) else 0 for s in JUDGED]
    if reached != [seeds_expected] * len(JUDGED):
        raise ValueError(f"{experiment}: {min(reached)} of {seeds_expected} seeds have reached every judged step; the calibration is closed with all")
    counts = [g[g.step == s].position.value_counts() for s in JUDGED]
    if all(c.get("in", 0) >= QUORUM for c in counts):
        return "tracks the paper"
    for side in ("below", "above"):
        if sum(c.get(side, 0) >= QUORUM for c in counts) >= 2:
            return f"{side} the paper"
    return "partly"


READINGS = sentences("calibration_readings")
"""What a miss would say, as decision 0017 (docs/decisions/0017-calibration-past-1e5-steps.md) wrote it before the runs
(``templates/calibration_readings.md``): a miss below by the experiments below (both, or which one), any other verdict
by itself, named per experiment; and the paragraph they make (``reading``)."""


def reading(table: pd.DataFrame) -> str:
    """The pre-written readings that the two verdicts select (:data:`READINGS`)."""
    verdicts = {e: verdict(table, e) for e in POLICY}
    below = [e for e, v in verdicts.items() if v == "below the paper"]
    lines = [READINGS["both below"]] if len(below) == 2 else [READINGS[e + " below"] for e in below]
    lines += [f"`{e}` {READINGS[v]}" for e, v in verdicts.items() if v != "below the paper"]
    return READINGS["reading"].format(lines="; ".join(lines))


# ---------------------------------------------------------------------- the paper's DDPG reading (issue 50)
PAPER_DDPG = "paper_ddpg"
"""The profile that runs both calibration curves under SB3 2.2.1's own DDPG defaults (decision 0036
(docs/decisions/0036-paper-ddpg-reading.md)); its controls are the calibration runs above (the package's settings, the same seeds)."""
FLAT_AT_MOST = 0.05
"""A seed is *flat* where its goal rate is at most this at every judged step (the clipped band counts it as in)."""
FLAT_QUORUM = 2
"""A "tracks the paper" with this many flat seeds (of 3) reads "flat, below the paper's mean"."""
FLAT = "flat, below the paper's mean"
DDPG_READINGS = sentences("paper_ddpg_readings")
"""What each outcome says, keyed "experiment verdict", as decision 0036 (docs/decisions/0036-paper-ddpg-reading.md) wrote it
before the runs (``templates/paper_ddpg_readings.md``); *flat* reads as *below*; an outcome without a line is reported
as it is (``no reading``); ``line`` is the sentence per experiment that says it."""


def flat_seeds(table: pd.DataFrame, experiment: str) -> list[int]:
    """The seeds whose goal rate is at most :data:`FLAT_AT_MOST` at every judged step (all of them reached)."""
    g = table[(table.experiment == experiment) & table.judged]
    return sorted(int(seed) for seed, r in g.groupby("seed") if len(r) == len(JUDGED) and (r["goal rate"] <= FLAT_AT_MOST).all())


def ddpg_verdict(table: pd.DataFrame, experiment: str) -> str:
    """The calibration rule on the paper's reading, with the flat count: "tracks" on mostly flat seeds is no match."""
    v = verdict(table, experiment)
    return FLAT if v == "tracks the paper" and len(flat_seeds(table, experiment)) >= FLAT_QUORUM else v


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


def deploys_baseline(data_dir: str, experiment: str, share: float = 0.01) -> list[int]:
    """The seeds of the paper's-reading run of ``experiment`` whose final π^c is π^b: the same test return as π^b's,
    with the agent acting on under ``share`` of the steps (a seed "in the band" that way learned nothing of its own)."""
    prof = profiles.load(PAPER_DDPG)
    out = []
    for _, seed, path in done_runs(prof, data_dir, [n for n in prof.names() if prof.split(n)[0] == experiment]):
        final = run_file(path, "eval.csv")
        final = final[final.timesteps == final.timesteps.max()].set_index("policy")
        if (
            "combined" in final.index
            and np.isclose(final.return_mean["combined"], final.return_mean["baseline"])
            and final.agent_share["combined"] < share
        ):
            out.append(int(seed))
    return out


def ddpg_verdicts(data_dir: str, table: pd.DataFrame) -> tuple[pd.DataFrame, list[str]]:
    """Per experiment (``table``: :func:`calibration_table` of :data:`PAPER_DDPG`): the verdict, the seeds run and planned
    and those whose π^c is π^b (:func:`deploys_baseline`), as a table; and as a line, the verdict, its flat seeds, any seed
    frozen at a constant action (and whether that is π^b's), and the reading written before the runs."""
    prof, per_seed = profiles.load(PAPER_DDPG), per_seed_curves(data_dir, PAPER_DDPG)
    rows, lines = [], []
    for experiment in POLICY:
        v, as_baseline = ddpg_verdict(table, experiment), deploys_baseline(data_dir, experiment)
        seeds = sorted(set(table[table.experiment == experiment].seed))
        planned = sum(len(prof.config(n).seeds) for n in prof.names() if prof.split(n)[0] == experiment)
        rows.append(
            {
                "experiment": experiment,
                "verdict": v,
                "seeds": len(seeds),
                "planned": planned,
                "seeds deploying π^b": ", ".join(map(str, as_baseline)) or "none",
            }
        )
        frozen = "; ".join(
            f"seed {s} deploys one constant return from {step:,} steps on"
            + (", π^b's (the agent acts on under 1 % of the steps)" if s in as_baseline else "")
            for s in seeds
            if (step := constant_from(per_seed, experiment, s)) is not None
        )
        says = DDPG_READINGS.get(f"{experiment} {'below the paper' if v == FLAT else v}", DDPG_READINGS["no reading"])
        flat = analysis.count_text(len(flat_seeds(table, experiment)), len(seeds))
        fields = {"experiment": experiment, "curve": CURVES[POLICY[experiment]], "verdict": v, "flat": flat, "says": says}
        lines.append(DDPG_READINGS["line"].format(**fields, frozen=f" ({frozen})" if frozen else ""))
    return pd.DataFrame(rows), lines


def shadow_sentence(data_dir: str, literal: Optional[pd.DataFrame], claims: Optional[pd.DataFrame] = None) -> str:
    """Decision 0048's shadow arms under the paper's DDPG: which claims read them, or their progress until one is in;
    once every run is in and ``claims`` (the shipped runs' claims table) is given, each claim's verdict under both DDPG
    settings and what the two say (:func:`shadow_settings`)."""
    prof = profiles.load(SHADOW_PROFILE)
    read = [] if literal is None else [c for c in literal.claim if not c.startswith("Agent-only")]
    if not analysis.done_runs(prof, data_dir):
        return ""
    where = (
        f"reads them for {len(read)} claim{'s' if len(read) != 1 else ''}" if read else "reads a shadow claim from them once all of its runs are in"
    )
    done, total = study.progress(prof, data_dir)
    lead = (
        " Each claim under both settings, on seeds 0-4 at 10⁵ steps with the π^b prefix, and what that says, as decision 0048"
        " wrote it before the runs (a verdict read from the paper's curve alone is neither outcome):\n\n"
    )
    table = "" if done < total or literal is None or claims is None else lead + shadow_settings(claims, literal).to_markdown(index=False)
    return (
        f" The literal shadow arms under the paper's DDPG (decision 0048 (docs/decisions/0048-literal-shadow-arms.md); prefix kept): "
        f"the literal column {where} (profile `{prof.name}`: {runs_done(prof, data_dir)}).{table}"
    )


def shadow_settings(claims: pd.DataFrame, literal: pd.DataFrame) -> pd.DataFrame:
    """Each literal shadow claim's verdict under the package's DDPG settings (``claims``: the shipped runs' claims
    table, :func:`reproduction.reproduction_table`, as REPRODUCTION.md shows it; the same seeds and prefix) and under the
    paper's (``literal``), and what that says, as decision 0048 wrote it before the runs: a
    verdict that stays says the settings do not decide the claim at 10⁵, one that changes says they do. A claim *not
    testable at this budget* under both is read from the paper's curve before any seed, so neither outcome applies
    (decision 0050 (docs/decisions/0050-literal-shadow-settings-shown-beside.md), amending 0048)."""
    ours = claims.set_index("claim")
    rows = []
    for r in literal[~literal.claim.str.startswith("Agent-only")].itertuples(index=False):
        before, seeds = ours.verdict[r.claim], ours.loc[r.claim, "seeds where it holds"]
        fixed = before == r.verdict == reproduction.NOT_TESTABLE  # read from the paper's curve first: no run can move it
        says = DDPG_READINGS["shadow fixed" if fixed else "shadow stays" if before == r.verdict else "shadow changes"]
        rows.append(
            {"claim": r.claim, "package's DDPG settings": f"{before}: {seeds}", "the paper's DDPG": f"{r.verdict}: {r._2}", "what it says": says}
        )
    return pd.DataFrame(rows)


SHADOW_PROFILE = "paper_literal_shadow"
LITERAL_FINAL = {"goal rate": "goal_rate", "agent share": "agent_share"}
"""``tables/literal_final_performance``'s metrics: the literal shadow arms' final test-set means, each with its std."""


def literal_final(data_dir: str, figures_dir: str) -> None:
    """``tables/literal_final_performance``: the literal shadow arms' final test-set performance under the paper's DDPG,
    by plain experiment (the README's first finding reads it)."""
    prof = profiles.load(SHADOW_PROFILE)
    summary = analysis.summary_table(analysis.complete_rows(prof.name, data_dir)[0], tuple(LITERAL_FINAL.values()))
    numbers = pd.DataFrame({"experiment": summary.experiment, "policy": summary.policy, "seeds": summary.seeds, "steps": summary.timesteps})
    for column, metric in LITERAL_FINAL.items():
        numbers[column], numbers[column + analysis.STD] = summary[f"{metric}_mean"], summary[f"{metric}_std"]
    caption = f"The literal shadow arms' final test-set performance under SB3 2.2.1's DDPG, mean ± std over seeds; {analysis.run_facts(prof.name, prof.names(), data_dir)}."
    render = lambda n: analysis.render_spreads(n, dict.fromkeys(LITERAL_FINAL, 2))  # noqa: E731
    analysis.write_table(numbers, "literal_final_performance", tables_dir(figures_dir), caption=caption, render=render)


def paper_ddpg_section(
    data_dir: str, figures_dir: str, curves: pd.DataFrame, control: pd.DataFrame, literal: pd.DataFrame, claims: Optional[pd.DataFrame] = None
) -> str:
    """The calibration's two curves under the paper's reading of DDPG (issue 50; decision 0036
    (docs/decisions/0036-paper-ddpg-reading.md)), beside the package's settings on the same seeds (``control``, the
    calibration runs' table, as the calibration section read it); ``literal``: the claims the literal column reads
    (:func:`reproduction.literal_claims`, as the summary read it; profile ``paper_literal`` is closed, every claim of its
    runs in)."""
    prof = profiles.load(PAPER_DDPG)
    table = calibration_table(data_dir, curves, PAPER_DDPG)
    shown = DDPG_TABLE.write(DDPG_TABLE.numbers(by_step(table, control)), figures_dir)
    title = f"The paper's DDPG reading: {analysis.run_facts(PAPER_DDPG, prof.names(), data_dir)}"
    control_curves = {"control": per_seed_curves(data_dir), "control_label": "package's settings (calibration runs)"}
    fig = plots.calibration(per_seed_curves(data_dir, PAPER_DDPG), table, curves, POLICY, title, label="paper's reading", **control_curves)
    plots.save_figure(fig, "paper_ddpg", figures_dir)
    verdicts, lines = ddpg_verdicts(data_dir, table)
    shadow = profiles.load(SHADOW_PROFILE)
    if study.progress(shadow, data_dir)[0] == shadow.planned_runs():
        literal_final(data_dir, figures_dir)
    caption = "The calibration rule on the paper's reading of DDPG (issue 50)."
    analysis.write_table(verdicts, "paper_ddpg_verdicts", tables_dir(figures_dir), caption=caption)
    return "\n" + template("paper_ddpg").format(
        progress=runs_done(prof, data_dir),
        flat_at_most=FLAT_AT_MOST,
        flat_quorum=FLAT_QUORUM,
        flat=FLAT,
        lines="\n".join(f"- {line}" for line in lines),
        agent_only="; ".join(f'"{c}"' for c in literal.claim if c.startswith("Agent-only")),
        literal_progress=runs_done(profiles.load("paper_literal"), data_dir),
        shadow=shadow_sentence(data_dir, literal, claims),
        table=shown.to_markdown(index=False),
    )


def fill(
    data_dir: str,
    figures_dir: str,
    curves: Optional[pd.DataFrame] = None,
    literal: Optional[pd.DataFrame] = None,
    claims: Optional[pd.DataFrame] = None,
    **_: object,
) -> dict[str, str]:
    """The calibration's tables and figure, the paper's DDPG reading beside it, and the template's values (``curves``:
    the paper's, :func:`shadowrl.report.paper.load_curves`; ``literal``: the claims the literal column reads,
    :func:`shadowrl.report.reproduction.literal_claims`, as the summary read them; ``claims``: the shipped runs' claims
    table, as REPRODUCTION.md shows it)."""
    if curves is None:
        raise ValueError("data/paper/curves.csv is missing: the calibration compares our seeds with the paper's curves")
    table = calibration_table(data_dir, curves)
    shown = SUMMARY.write(SUMMARY.numbers(by_step(table)), figures_dir)
    verdicts = pd.DataFrame([{"experiment": e, "paper curve": CURVES[POLICY[e]], "verdict": verdict(table, e)} for e in POLICY])
    caption = "Calibration past 10⁵ steps: the verdict per experiment, by the rule of docs/decisions.md (issue 25)."
    analysis.write_table(verdicts, "calibration_verdicts", tables_dir(figures_dir), caption=caption)
    title = f"Calibration: {analysis.run_facts(PROFILE, list(POLICY), data_dir)}"
    plots.save_figure(plots.calibration(per_seed_curves(data_dir), table, curves, POLICY, title), "calibration", figures_dir)
    return {
        "status": runs_done(profiles.load(PROFILE), data_dir) + ".",
        "verdicts": "\n".join(f"- `{r.experiment}` (the paper's {r['paper curve']}): **{r.verdict}**" for _, r in verdicts.iterrows()),
        "reading": reading(table),
        "table": "\n" + shown.to_markdown(index=False),
        "paper_ddpg": paper_ddpg_section(data_dir, figures_dir, curves, table, literal, claims),
    }


STUDY = Study("calibration", (PROFILE,), fill, document="calibration", after="agent_decision",
              link="the calibration past 10⁵ steps and the paper's DDPG reading")  # fmt: skip
