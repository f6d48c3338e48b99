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


VERDICTS = ("reproduced", "partly", "not reproduced", "contradicted")


def _verdict_counts(column: pd.Series) -> str:
    words = column[column != "—"].str.split(":").str[0]
    counts = words.value_counts()
    return ", ".join(f"{counts.get(v, 0)} {v}" for v in VERDICTS) + f" (of {len(words)})"


def status_block(tables_dir: str, profile: str) -> str:
    """The status table: what ships, the verdicts under each reading, and the headline numbers of each switch."""
    compute = _read(tables_dir, "compute")
    total = compute[compute.experiment == "TOTAL"].iloc[0]
    summary = _read(tables_dir, "reproduction_summary")
    perf = _read(tables_dir, "final_performance").set_index(["experiment", "policy"])
    q = perf.loc[("q_switch_sparse_eps002", "combined")]
    plain = perf.loc[("q_switch_plain_sparse_eps002", "combined")]
    base = perf.loc[("q_switch_sparse_eps002", "baseline")]
    ad = perf.loc[("agent_decision_sparse_eps002_lam2", "combined")]
    rows = [
        ("shipped results", f"profile `{profile}`: {int(total.runs)} runs of {int(total.steps_per_run):,} steps, {total.core_hours:.1f} core-hours "
                            "from their `meta.json` (the paper trains 8·10⁵ steps)"),
        ("the paper's claims, its literal reading", _verdict_counts(summary["verdict, the paper's reading"])),
        ("the paper's claims, the package's default", _verdict_counts(summary["verdict, the package's default"])),
        ("Q switch, default rule (sparse ε=0.02)", f"π^c goal rate {q['goal rate']} against π^b's {base['goal rate'].split(' ')[0]}; agent share "
                                                   f"{q['agent share']} of the test steps (the paper: under 0.1)"),
        ("Q switch, the paper's plain rule", f"π^c goal rate {plain['goal rate']}"),
        ("agent decision, the paper's reading (λ=2)", f"π^c goal rate {ad['goal rate']} (the decision freezes: REPRODUCTION.md, seed by seed)"),
    ]
    rows += screening_rows(tables_dir) + calibration_rows(tables_dir)
    body = "\n".join(f"| {what} | {value} |" for what, value in rows)
    return "| | |\n|:--|:--|\n" + body + "\n\nThe claims one by one: REPRODUCTION.md, \"In short\"."


def screening_rows(tables_dir: str) -> list[tuple[str, str]]:
    """Where the agent-decision screen and its held-out confirmation stand (notebook 09's tables), or nothing."""
    path = os.path.join(tables_dir, "screening_ad_screen.csv")
    if not os.path.exists(path):
        return []
    df = pd.read_csv(path)
    if "stage" not in df:
        return []
    variants = df[df.stage != "control"]
    qualified = list(variants[variants.qualifies].variant)
    complete = int((variants.stage == "complete").sum())
    dropped = int(variants.stage.str.startswith("dropped").sum())
    reach = int(variants.stage.str.startswith("out of reach").sum())
    screen = (f"{len(variants)} readings, {int(variants.runs.sum())} runs (notebook 09): {complete} complete, {dropped} dropped at the probe"
              + (f", {reach} out of reach of the complete leader" if reach else "") + "; qualified: "
              + (", ".join(f"`{v}`" for v in qualified) if qualified else "none yet") + "." + _choice(df))
    return [("agent-decision screen (seeds 0-2)", screen.strip())] + confirmation_rows(tables_dir)


def calibration_rows(tables_dir: str) -> list[tuple[str, str]]:
    """The calibration past 10⁵ steps (issue 25): each experiment's verdict against the paper's curve, or nothing yet."""
    path = os.path.join(tables_dir, "calibration_verdicts.csv")
    if not os.path.exists(path):
        return []
    df = pd.read_csv(path)
    return [("calibration to 3·10⁵ steps (held-out seeds 5-7)",
             "; ".join(f"`{r.experiment}` against the paper's {r['paper curve']}: {r.verdict}" for _, r in df.iterrows())
             + " (REPRODUCTION.md, \"Calibration past 10⁵ steps\")")]


def _choice(table: pd.DataFrame) -> str:
    """Once the screen is finished: the variant(s) its rule chose (``table``: the screen's summary, as written)."""
    from shadowrl.report import screening

    chosen = screening.final_choice(table)
    if chosen is None:
        return ""
    return (f" Its rule chose {' and '.join(f'`{v}`' for v in chosen)}." if chosen else " No variant qualifies.")


def confirmation_rows(tables_dir: str) -> list[tuple[str, str]]:
    """One row per variant of the held-out confirmation (notebook 09's ``confirmation_ad_confirm`` table)."""
    path = os.path.join(tables_dir, "confirmation_ad_confirm.csv")
    if not os.path.exists(path):
        return []
    df = pd.read_csv(path)
    rows = []
    for variant, g in df.groupby("variant", sort=False):
        counts = "; ".join(f"{e}: {k} seeds ({c} against {b:.2f})"
                           for e, k, c, b in zip(g.experiment, g["seeds above π^b"], g["π^c goal rate"], g["π^b goal rate"]))
        rows.append((f"agent decision `{variant}`, held-out seeds 5-9", f"π^c above π^b in {counts}; {int(g.seeds.sum())} runs"))
    return rows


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


def _summary_block(tables_dir: str, name: str, missing: str) -> str:
    """A generated summary of ``tables_dir`` (``NAME_summary.md``), or ``missing`` before it exists."""
    path = os.path.join(tables_dir, f"{name}_summary.md")
    if not os.path.exists(path):
        return missing
    with open(path) as f:
        return f.read().strip()


def own_system_block(tables_dir: str) -> str:
    """The library's defaults against the paper's readings on Pendulum + PD (notebook 08's ``own_system_summary``)."""
    return _summary_block(tables_dir, "own_system", "No `own_system` run has landed yet (`make sweep PROFILE=own_system`).")


def lunar_lander_block(tables_dir: str) -> str:
    """The lunar-lander study: π^b, runs done, the arms and the claims (``lunar_lander_summary``, notebooks 08 and 11)."""
    return _summary_block(tables_dir, "lunar_lander", "No lunar-lander table has been generated yet (`make figures`).")


def blocks(tables_dir: str, profile: str) -> dict[str, str]:
    return {"status": status_block(tables_dir, profile), "baseline": baseline_block(tables_dir), "peers": peers_block(tables_dir),
            "own-system": own_system_block(tables_dir), "lunar-lander": lunar_lander_block(tables_dir)}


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
