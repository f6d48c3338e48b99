"""The README's numbers, generated from the tables so they cannot go stale.

The README holds blocks between ``<!-- BEGIN generated: NAME -->`` and ``<!-- END generated: NAME -->``;
:func:`update` rewrites each block from the shipped tables in ``figures/tables/`` (notebook 08 calls
it for the shipped profile), and ``tests/test_regeneration.py`` checks that the committed README
equals what the tables give. Text outside the blocks is hand-written and carries no numbers.
"""

from __future__ import annotations

import os
import re

import pandas as pd

from shadowrl.report.paths import REPO_ROOT as ROOT

README = os.path.join(ROOT, "README.md")


def _read(tables_dir: str, name: str) -> pd.DataFrame:
    return pd.read_csv(os.path.join(tables_dir, f"{name}.csv"))


def status_block(tables_dir: str, profile: str) -> str:
    """The status paragraph: budget, compute, the Q switch's headline numbers, the verdict counts."""
    compute = _read(tables_dir, "compute")
    total = compute[compute.experiment == "TOTAL"].iloc[0]
    repro = _read(tables_dir, "reproduction")
    counts = repro.verdict.value_counts()
    verdicts = ", ".join(f"{counts.get(v, 0)} {v}" for v in ("reproduced", "partly", "not reproduced", "contradicted"))
    perf = _read(tables_dir, "final_performance").set_index(["experiment", "policy"])
    q = perf.loc[("q_switch_sparse_eps002", "combined")]
    plain = perf.loc[("q_switch_plain_sparse_eps002", "combined")]
    base = perf.loc[("q_switch_sparse_eps002", "baseline")]
    steps = int(total.steps_per_run)
    return (
        f"**Status:** the results shipped in `data/` and plotted by `make figures` are at the `{profile}` profile: "
        f"{int(total.runs)} runs of {steps:,} steps ({total.core_hours:.1f} core-hours measured from their `meta.json`; "
        f"the paper trains 8·10⁵ steps). Of the {len(repro)} rows of the reproduction table: {verdicts}. "
        f"The Q switch with this package's default rule reaches a goal rate of {q['goal rate']} against π^b's "
        f"{base['goal rate'].split(' ')[0]}, with an agent share of {q['agent share']} of the test steps (the paper: under 0.1); "
        f"with the paper's plain rule, {plain['goal rate']}. Agent decision is where the package and the paper part most: "
        f"see REPRODUCTION.md, seed by seed." + screening_sentence(tables_dir)
    )


def screening_sentence(tables_dir: str) -> str:
    """Where the agent-decision screen stands (notebook 09's table), or nothing if it has no table."""
    path = os.path.join(tables_dir, "screening_ad_screen.csv")
    if not os.path.exists(path):
        return ""
    df = pd.read_csv(path)
    if "stage" not in df:
        return ""
    variants = df[df.stage != "control"]
    qualified = list(variants[variants.qualifies].variant)
    complete = int((variants.stage == "complete").sum())
    dropped = int(variants.stage.str.startswith("dropped").sum())
    reach = int(variants.stage.str.startswith("out of reach").sum())
    return (f" A screen of {len(variants)} variants (readings of the paper's agent decision; issue 12, notebook 09) has {int(variants.runs.sum())} runs: "
            f"{complete} variant{'s' if complete != 1 else ''} complete, {dropped} dropped at the probe"
            + (f", {reach} out of reach of the complete leader" if reach else "") + "; qualified (k ≥ 3 of 6, above the control): "
            + (", ".join(f"`{v}`" for v in qualified) if qualified else "none yet") + "." + _choice(df) + confirmation_sentence(tables_dir))


def _choice(table: pd.DataFrame) -> str:
    """Once the screen is finished: the variant(s) its rule chose (``table``: the screen's summary, as written)."""
    from shadowrl.report import screening

    chosen = screening.final_choice(table)
    if chosen is None:
        return ""
    return (f" The screen is finished; its rule chose {' and '.join(f'`{v}`' for v in chosen)}." if chosen
            else " The screen is finished and no variant qualifies.")


def confirmation_sentence(tables_dir: str) -> str:
    """Where the held-out confirmation stands (notebook 09's ``confirmation_ad_confirm`` table), or nothing."""
    path = os.path.join(tables_dir, "confirmation_ad_confirm.csv")
    if not os.path.exists(path):
        return ""
    df = pd.read_csv(path)
    parts = []
    for variant, g in df.groupby("variant", sort=False):
        counts = "; ".join(f"{e}: {k} seeds (goal rate {c} against {b:.2f})"
                           for e, k, c, b in zip(g.experiment, g["seeds above π^b"], g["π^c goal rate"], g["π^b goal rate"]))
        parts.append(f"`{variant}`, π^c above π^b in {counts}")
    return (f" On held-out seeds 5-9 and a held-out test set (profile `ad_confirm`, {int(df.seeds.sum())} runs so far; "
            "criterion and verdict in notebook 09): " + " · ".join(parts) + ".")


def baseline_block(tables_dir: str) -> str:
    """The table of the baseline's goal rate per epsilon."""
    df = _read(tables_dir, "baseline_goal_rates")
    rows = "\n".join(f"| {r.epsilon:g} | {r.goal_rate:.2f} | {r.return_mean:.1f} |" for r in df.itertuples())
    blocked = 1 - float(df.goal_rate.iloc[0])
    return (f"| ε | goal rate of the go-to-goal baseline | mean return |\n|---|---|---|\n{rows}\n\n"
            f"The baseline lands exactly on the goal whenever nothing blocks it, so ε does not change its goal rate;\n"
            f"it fails in the {blocked:.0%} of scenarios where the obstacle is in its way.")


def peers_block(tables_dir: str) -> str:
    """Which method wins on what, from the peers notebook's generated summary."""
    with open(os.path.join(tables_dir, "peers_summary.md")) as f:
        summary = f.read().strip()
    from shadowrl.report.comparison import HORIZON_FOLLOWUP_PROFILE

    with open(os.path.join(tables_dir, f"{HORIZON_FOLLOWUP_PROFILE}_summary.md")) as f:
        followup = f.read().strip()
    return ("Shadow mode against jump-start RL, residual RL and plain RL on the same task and budget "
            "(`notebooks/10_peers.ipynb`, table `figures/tables/peers.md`):\n\n" + summary
            + "\n\nFollow-up: the jump-start curriculum with a guide horizon of at most H = 10, the baseline's longest "
            "successful episode here, against the shipped H = 50 (rule written before its runs: docs/decisions.md, "
            f"\"What H = 50 means on this task\"; table `figures/tables/{HORIZON_FOLLOWUP_PROFILE}.md`):\n\n" + followup)


def blocks(tables_dir: str, profile: str) -> dict[str, str]:
    return {"status": status_block(tables_dir, profile), "baseline": baseline_block(tables_dir), "peers": peers_block(tables_dir)}


def render(text: str, generated: dict[str, str]) -> str:
    """``text`` with every generated block replaced; a block named in ``generated`` but absent is an error."""
    for name, body in generated.items():
        pattern = re.compile(rf"(<!-- BEGIN generated: {name} -->).*?(<!-- END generated: {name} -->)", re.S)
        if not pattern.search(text):
            raise ValueError(f"README has no generated block {name!r}")
        text = pattern.sub(lambda m: f"{m.group(1)}\n{body}\n{m.group(2)}", text)
    return text


def update(tables_dir: str, profile: str, path: str = README) -> str:
    """Rewrite the README's generated blocks from ``tables_dir``; returns the new text."""
    with open(path) as f:
        text = render(f.read(), blocks(tables_dir, profile))
    with open(path, "w") as f:
        f.write(text)
    return text
