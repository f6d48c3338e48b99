"""Load results from ``data/`` and turn them into the numbers of figures and tables.

Everything a notebook shows is computed here, so the tests cover it; notebooks only call and plot.
"""

from __future__ import annotations

import os
from typing import Any, Callable, Iterable, Optional, Sequence

import numpy as np
import pandas as pd

from shadowrl.experiments import cache, profiles, registry
from shadowrl.experiments.plan import plan
from shadowrl.report.study import complete_experiments, run_file, sweep_command
from shadowrl.report.study import done_runs as done_runs


class MissingResultsError(RuntimeError):
    """Raised when runs a notebook needs are not in the cache and training was not allowed."""


def check_results(profile: str, experiments: Sequence[str], data_dir: str) -> list[tuple[str, int, str]]:
    """``(experiment, seed, run folder)`` of every run of ``experiments`` at ``profile``, in their order; raises
    :class:`MissingResultsError` unless each is done.

    The report reads files and never trains: the error names each missing run and the commands that make
    them (training when asked is the runner's job: ``make sweep``, or ``make figures TRAIN=1``).
    """
    prof = profiles.load(profile)
    runs = plan(prof, list(experiments), data_dir)
    missing = [f"{run.key} ({state})" for run, state in runs if state != "done"]
    if missing:
        cmd = sweep_command(prof.name, experiments, data_dir=data_dir)
        raise MissingResultsError(
            f"{len(missing)} run(s) not done for profile {prof.name!r}: {', '.join(missing)}. Nothing was trained. "
            f"Make them with:\n  {cmd}\nor regenerate with training: make figures PROFILE={prof.name} TRAIN=1"
        )
    return [(run.key.experiment, run.key.seed, cache.run_dir(data_dir, run.key)) for run, _ in runs]


def load_eval(profile: str, experiments: Iterable[str], data_dir: str = "data") -> pd.DataFrame:
    """All ``eval.csv`` rows of the runs, each of which must be done, with ``experiment`` and ``seed`` columns added."""
    frames = [run_file(p, "eval.csv").assign(experiment=n, seed=s) for n, s, p in check_results(profile, list(experiments), data_dir)]
    return pd.concat(frames, ignore_index=True)


def load_train(profile: str, experiments: Iterable[str], data_dir: str = "data") -> pd.DataFrame:
    """All ``train.csv`` rows of the runs, each of which must be done, with ``experiment`` and ``seed`` columns added."""
    frames = [run_file(p, "train.csv").assign(experiment=n, seed=s) for n, s, p in check_results(profile, list(experiments), data_dir)]
    return pd.concat(frames, ignore_index=True)


def load_meta(profile: str, experiments: Iterable[str], data_dir: str = "data") -> pd.DataFrame:
    """One row per run from ``meta.json``: wall time, steps/s, commit, host."""
    rows = []
    for name, seed, path in check_results(profile, list(experiments), data_dir):
        m = cache.read_meta(path)
        numbers = {k: m[k] for k in ("wall_time_s", "steps", "steps_per_s")}
        rows.append({"experiment": name, "seed": seed, **numbers, "git_commit": m.get("git_commit"), "host": m.get("host")})
    return pd.DataFrame(rows)


def final_evals(eval_df: pd.DataFrame) -> pd.DataFrame:
    """The last evaluation of every run (experiment, seed, policy)."""
    last = eval_df.groupby(["experiment", "seed"])["timesteps"].transform("max")
    return eval_df[eval_df.timesteps == last].reset_index(drop=True)


def mean_std(grouped: Any) -> pd.DataFrame:
    """Each column's mean and population std (ddof=0, as every table here) per group: ``C_mean`` and ``C_std``."""
    return pd.concat([grouped.mean().add_suffix("_mean"), grouped.std(ddof=0).add_suffix("_std")], axis=1)


def summary_table(
    eval_df: pd.DataFrame, metrics: Sequence[str] = ("return_mean", "goal_rate", "agent_share", "collision_rate", "final_distance")
) -> pd.DataFrame:
    """Final performance per experiment and policy: mean and population std over seeds of each metric (:func:`mean_std`)."""
    final = final_evals(eval_df)
    agg = mean_std(final.groupby(["experiment", "policy"])[list(metrics)])
    agg["seeds"] = final.groupby(["experiment", "policy"]).seed.nunique()
    agg["timesteps"] = final.groupby(["experiment", "policy"]).timesteps.max()
    return agg.reset_index()


def interquartile_mean(scores: np.ndarray) -> float:
    """rliable's ``aggregate_iqm`` (SciPy's 25 % ``trim_mean`` over all scores), computed the same way in NumPy.

    The bootstrap calls it once per resample; SciPy's argument checking made it 40 % of ``make figures``
    (measured with cProfile on notebook 08). ``tests/test_analysis.py`` checks it against rliable's.
    """
    flat = np.asarray(scores, dtype=float).ravel()
    low = int(0.25 * flat.size)
    high = flat.size - low
    return float(np.mean(np.partition(flat, (low, high - 1))[low:high]))


def iqm_table(eval_df: pd.DataFrame, metric: str = "goal_rate", reps: int = 2000, seed: int = 0) -> pd.DataFrame:
    """Interquartile mean of a final metric over seeds, with a 95 % stratified bootstrap CI (rliable)."""
    from rliable import library as rly

    final = final_evals(eval_df)
    scores = {(e, p): g.sort_values("seed")[metric].to_numpy()[:, None] for (e, p), g in final.groupby(["experiment", "policy"])}
    np.random.seed(seed)  # rliable's bootstrap draws from NumPy's global generator
    point, ci = rly.get_interval_estimates(scores, lambda x: np.array([interquartile_mean(x)]), reps=reps)
    columns = ["experiment", "policy", f"{metric}_iqm", f"{metric}_ci_low", f"{metric}_ci_high"]
    return pd.DataFrame([(e, p, float(point[e, p][0]), float(ci[e, p][0, 0]), float(ci[e, p][1, 0])) for e, p in scores], columns=columns)


def curve(eval_df: pd.DataFrame, experiment: str, policy: str, metric: str) -> pd.DataFrame:
    """Mean and std over seeds of ``metric`` at each evaluation step."""
    d = eval_df[(eval_df.experiment == experiment) & (eval_df.policy == policy)]
    g = d.groupby("timesteps")[metric]
    return pd.DataFrame({"timesteps": g.mean().index, "mean": g.mean().values, "std": g.std(ddof=0).values, "seeds": g.count().values})


def training_curve(train_df: pd.DataFrame, experiment: str, column: str, grid: Optional[np.ndarray] = None, points: int = 50) -> pd.DataFrame:
    """A per-episode training column on a common step grid: mean and std over seeds.

    Each seed's series is held constant between episodes (step interpolation), since e.g. the
    cumulative regret only changes when an episode ends.
    """
    d = train_df[train_df.experiment == experiment]
    if grid is None:
        grid = np.linspace(0, d.timesteps.max(), points)
    series = []
    for _, g in d.groupby("seed"):
        g = g.sort_values("timesteps")
        idx = np.searchsorted(g.timesteps.to_numpy(), grid, side="right") - 1
        vals = np.where(idx >= 0, g[column].to_numpy()[np.clip(idx, 0, None)], np.nan if column != "cumulative_regret" else 0.0)
        series.append(vals)
    arr = np.array(series, dtype=float)
    return pd.DataFrame({"timesteps": grid, "mean": np.nanmean(arr, axis=0), "std": np.nanstd(arr, axis=0), "seeds": len(series)})


def rolling_share(train_df: pd.DataFrame, experiment: str, window: int = 2000, points: int = 50) -> pd.DataFrame:
    """Agent share of training steps in windows of ``window`` learner steps, mean and std over seeds."""
    d = train_df[train_df.experiment == experiment]
    edges = np.linspace(0, d.timesteps.max(), points + 1)
    out = []
    for _, g in d.groupby("seed"):
        bins = np.digitize(g.timesteps, edges[1:-1])
        agent = np.bincount(bins, weights=g.agent_steps, minlength=points)
        steps = np.bincount(bins, weights=g.length, minlength=points)
        out.append(np.where(steps > 0, agent / np.maximum(steps, 1), np.nan))
    arr = np.array(out)
    mid = 0.5 * (edges[1:] + edges[:-1])
    return pd.DataFrame({"timesteps": mid, "mean": np.nanmean(arr, axis=0), "std": np.nanstd(arr, axis=0), "seeds": len(out)})


def early_agent_share(train_df: pd.DataFrame, experiment: str, seeds: Sequence[int], fraction: float = 0.2) -> np.ndarray:
    """Agent share of training steps in the first ``fraction`` of training, one value per seed in ``seeds`` (NaN without rows)."""
    out = []
    for seed in seeds:
        g = train_df[(train_df.experiment == experiment) & (train_df.seed == seed)]
        early = g[g.timesteps <= fraction * g.timesteps.max()]
        out.append(early.agent_steps.sum() / max(1, early.length.sum()) if len(g) else np.nan)
    return np.array(out, dtype=float)


RISING = 0.05
"""A goal-rate change between the last two windows above this counts as "rising" (below minus it, "falling")."""


def learning_trend(eval_df: pd.DataFrame, experiment: str, policy: str, window: float = 0.2) -> dict[str, float | str]:
    """Is a learning curve still moving at the end of the budget?

    Compares the mean over seeds of the evaluations in the last ``window`` of training with those in
    the window before it, for the goal rate and the return. Averaging over several evaluations per
    window keeps one noisy evaluation from deciding the label.
    """
    d = eval_df[(eval_df.experiment == experiment) & (eval_df.policy == policy)]
    if d.empty:
        return {"experiment": experiment, "policy": policy, "seeds": 0}
    end = d.timesteps.max()
    last = d[d.timesteps > (1 - window) * end]
    before = d[(d.timesteps > (1 - 2 * window) * end) & (d.timesteps <= (1 - window) * end)]
    out: dict[str, float | str] = {
        "experiment": experiment,
        "policy": policy,
        "seeds": int(d.seed.nunique()),
        "window_steps": f"{int((1 - 2 * window) * end):,}-{int((1 - window) * end):,} -> {int((1 - window) * end):,}-{int(end):,}",
    }
    for metric in ("goal_rate", "return_mean"):
        # per-seed window means first, so a seed with more evaluations in a window does not weigh more
        b = before.groupby("seed")[metric].mean().mean()
        a = last.groupby("seed")[metric].mean().mean()
        out[f"{metric}_before"], out[f"{metric}_last"], out[f"{metric}_change"] = float(b), float(a), float(a - b)
    change = out["goal_rate_change"]
    out["trend"] = "rising" if change > RISING else ("falling" if change < -RISING else "flat")
    return out


def lambda_sweep_table(eval_df: pd.DataFrame) -> pd.DataFrame:
    """Final pi^c metrics per lambda (mean, std over seeds), for the regularisation sweep."""
    rows = []
    final = final_evals(eval_df)
    for lam in registry.LAMBDA_SWEEP:
        name = registry.lambda_experiment(lam)
        f = final[(final.experiment == name) & (final.policy == "combined")]
        if len(f):
            metrics = ("return_mean", "goal_rate", "agent_share")
            spreads = {f"{m}_{s}": f[m].mean() if s == "mean" else f[m].std(ddof=0) for m in metrics for s in ("mean", "std")}
            rows.append({"lambda": lam, "experiment": name, "seeds": f.seed.nunique(), **spreads})
    return pd.DataFrame(rows)


def format_spread(values: pd.Series, digits: int = 2) -> str:
    """Mean ± population std over seeds; a single seed is its value alone (a "± 0.00" would claim a spread
    that was never measured)."""
    return spread_text(*spread(values), digits)


STD = " std"
"""A numeric table's column ``X std`` holds the population std over seeds of column ``X``'s mean (empty for one seed);
rendering joins the two as ``X``'s "mean ± std" cell (:func:`render_spreads`)."""


def spread(values: pd.Series) -> tuple[float, float]:
    """Mean and population std over seeds; the std is NaN for a single seed (no spread was measured)."""
    return float(values.mean()), (float("nan") if len(values) == 1 else float(values.std(ddof=0)))


def spread_cells(column: str, values: pd.Series) -> dict[str, float]:
    """A numeric table's two cells for ``column``: the mean over seeds and its ``std`` (:func:`spread`)."""
    mean, std = spread(values)
    return {column: mean, column + STD: std}


def spread_text(mean: float, std: float, digits: int = 2) -> str:
    """One "mean ± std" cell; a NaN std (one seed) renders the value alone."""
    return f"{mean:.{digits}f}" if pd.isna(std) else f"{mean:.{digits}f} ± {std:.{digits}f}"


def render_spreads(numbers: pd.DataFrame, digits: dict[str, int]) -> pd.DataFrame:
    """The table as read: each column ``X`` of ``digits`` with its ``X std`` as one "mean ± std" cell, the std columns dropped."""
    shown = numbers.copy()
    for column, d in digits.items():
        shown[column] = [spread_text(m, s, d) for m, s in zip(numbers[column], numbers[column + STD])]
    return shown.drop(columns=[c + STD for c in digits])


OF = " of"
"""A numeric table's column ``X of`` holds how many seeds (or runs) column ``X``'s count is out of."""


def count_cells(column: str, k: int, n: int) -> dict[str, int]:
    """A numeric table's two cells for a count over seeds: ``k`` and the ``n`` it is out of (rendered "k of n")."""
    return {column: int(k), column + OF: int(n)}


def count_text(k: int, n: int) -> str:
    """One "k of n" cell."""
    return f"{int(k)} of {int(n)}"


def render_beside(numbers: pd.DataFrame, pairs: dict[str, tuple[str, str, str]]) -> pd.DataFrame:
    """The table as read: each ``shown: (ours, theirs, spec)`` of ``pairs`` as one "ours (theirs)" cell, both formatted by
    ``spec``, in the place of ``ours``; the two number columns dropped (the lander's tables put π^b's number in brackets)."""
    shown = numbers.copy()
    for name, (ours, theirs, spec) in pairs.items():
        shown.insert(shown.columns.get_loc(ours), name, [f"{a:{spec}} ({b:{spec}})" for a, b in zip(numbers[ours], numbers[theirs])])
        shown = shown.drop(columns=[ours, theirs])
    return shown


def render_numbers(
    numbers: pd.DataFrame, spreads: dict[str, int], counts: Sequence[str] = (), fixed: Optional[dict[str, int]] = None
) -> pd.DataFrame:
    """A numeric table as read: each count ``X`` of ``counts`` with its ``X of`` as one "k of n" cell, each column of
    ``fixed`` at its digits, each spread of ``spreads`` as "mean ± std" at its digits (one seed: its value alone); an
    empty table as it is. A row without the count (an arm still running) keeps an empty cell; the others read as whole
    numbers, though the empty cell has made the column a float one."""
    if numbers.empty:
        return numbers
    shown = numbers.copy()
    for column in counts:
        shown[column] = [count_text(k, n) if pd.notna(k) else float("nan") for k, n in zip(numbers[column], numbers[column + OF])]
    shown = shown.drop(columns=[c + OF for c in counts])
    for column, digits in (fixed or {}).items():
        shown[column] = shown[column].map(f"{{:.{digits}f}}".format)
    return render_spreads(shown, spreads)


def compact_markdown(table: pd.DataFrame, **to_markdown: object) -> str:
    """``table.to_markdown(index=False)`` without the padding that aligns its columns in the source: the same table on
    GitHub, with the same cells, in fewer bytes (the README and REPRODUCTION.md have byte budgets, issue 50)."""
    align = {(True, False): ":--", (False, True): "--:", (True, True): ":-:", (False, False): "---"}
    lines = []
    for i, line in enumerate(table.to_markdown(index=False, **to_markdown).split("\n")):
        cells = [c.strip() for c in line.strip()[1:-1].split("|")]
        if len(cells) != len(table.columns):
            raise ValueError(f"compact_markdown: a cell of line {i} holds '|': {line!r}")
        if i == 1:
            cells = [align[(c.startswith(":"), c.endswith(":"))] for c in cells]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_table(
    df: pd.DataFrame, name: str, tables_dir: str, caption: str = "", render: Optional[Callable[[pd.DataFrame], pd.DataFrame]] = None
) -> list[str]:
    """Write ``df`` as CSV, Markdown and LaTeX (``name.csv``, ``.md``, ``.tex``); returns the paths.

    With ``render``, ``df`` holds numbers: the CSV keeps them, for the code that reads the table back, and the
    Markdown and LaTeX show ``render(df)``, the table as a reader sees it."""
    os.makedirs(tables_dir, exist_ok=True)
    paths = [os.path.join(tables_dir, f"{name}.{ext}") for ext in ("csv", "md", "tex")]
    df.to_csv(paths[0], index=False)
    shown = df if render is None else render(df)
    with open(paths[1], "w") as f:
        if caption:
            f.write(f"{caption}\n\n")
        f.write(shown.to_markdown(index=False) + "\n")
    with open(paths[2], "w") as f:
        f.write(shown.to_latex(index=False, caption=caption or None, label=f"tab:{name}", escape=True))
    return paths


def run_facts(profile: str, experiments: Sequence[str], data_dir: str) -> str:
    """ "profile P, N seeds, S steps" for figure titles, read from the profile."""
    prof = profiles.load(profile)
    cfgs = [prof.config(e) for e in experiments]
    seeds = sorted({len(c.seeds) for c in cfgs})
    steps = sorted({c.total_steps for c in cfgs})
    return f"profile {prof.name}, {'/'.join(map(str, seeds))} seeds, {'/'.join(f'{s:,}' for s in steps)} steps"


def complete_rows(name: str, data_dir: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The ``eval.csv`` and ``train.csv`` rows of a profile's experiments whose every seed is in
    (:func:`shadowrl.report.study.complete_experiments`), each named by its plain experiment (a variant's suffix
    dropped); empty frames while none is complete."""
    prof, evals, trains = profiles.load(name), [], []
    for group in complete_experiments(prof, data_dir):
        plain = prof.split(group)[0]
        evals.append(load_eval(name, [group], data_dir).assign(experiment=plain))
        trains.append(load_train(name, [group], data_dir).assign(experiment=plain))
    empty = pd.DataFrame(columns=["experiment", "seed", "timesteps", "policy"])
    return (pd.concat(evals, ignore_index=True), pd.concat(trains, ignore_index=True)) if evals else (empty, empty)
