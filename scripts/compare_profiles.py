"""Compare two profiles' runs of the same experiments at one training step, seed by seed.

Feeds decision 0006 (docs/decisions/0006-observations-not-rescaled.md).

    python scripts/compare_profiles.py --profiles reduced obs_rescale --step 50000 \
        --experiments agent_decision_dense_eps02

For each (experiment, seed, profile): the evaluation at ``--step`` of pi^a (goal rate, final
distance, the constant corner action it matches, if any) and of pi^c (goal rate, agent share),
then a count per profile of seeds whose pi^a matches a corner action and whose pi^c decision is
saturated (agent share exactly 0 or 1). A run longer than ``--step`` is read at that evaluation:
the runs are deterministic on CPU, and a longer budget changes nothing before ``--step`` (the
replay buffer is not full yet and the learning rate is constant).
"""

from __future__ import annotations

import argparse

import pandas as pd

from shadowrl.experiments import profiles as profile_configs
from shadowrl.report import analysis, reproduction, tables


def compare(profiles: list[str], experiments: list[str], step: int, data_dir: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    rows = []
    signatures: dict[tuple[int, float], pd.DataFrame] = {}  # the same test set is measured once
    for prof in profiles:
        try:
            ev = analysis.load_eval(prof, experiments, data_dir)
        except analysis.MissingResultsError as exc:
            raise SystemExit(f"--profiles {prof}: {exc}") from None
        profile = profile_configs.load(prof)
        ev = ev[ev.timesteps <= step]
        short = ev.groupby(["experiment", "seed"]).timesteps.max()
        if (short < step).any():
            raise SystemExit(f"--step {step}: some {prof!r} runs have no evaluation there (last: {short.min()})")
        for exp in experiments:
            sub = ev[ev.experiment == exp]
            config = profile.config(exp)
            key = (config.test_episodes, config.option("epsilon"))
            if key not in signatures:
                signatures[key] = tables.constant_action_signatures(config.test_episodes, [config.option("epsilon")])
            matches = reproduction.constant_action_per_seed(sub, exp, signatures[key])
            final = analysis.final_evals(sub).set_index(["seed", "policy"])
            for seed, match in zip(sorted(sub.seed.unique()), matches):
                agent = final.loc[(seed, "agent")]
                combined = final.loc[(seed, "combined")] if (seed, "combined") in final.index else None  # none without shadow mode
                rows.append(
                    {
                        "experiment": exp,
                        "profile": prof,
                        "seed": seed,
                        "π^a goal rate": agent.goal_rate,
                        "π^a final distance": round(agent.final_distance, 2),
                        "π^a constant action": match,
                        "π^c goal rate": None if combined is None else combined.goal_rate,
                        "π^c agent share": None if combined is None else round(combined.agent_share, 2),
                    }
                )
    per_seed = pd.DataFrame(rows)
    share = per_seed["π^c agent share"]
    # no decision to saturate without shadow mode: NaN there, not 0
    saturated = share.isin([0.0, 1.0]).astype(float).where(share.notna())
    summary = (
        per_seed.assign(corner=per_seed["π^a constant action"] != "-", decision_saturated=saturated)
        .groupby(["experiment", "profile"], sort=False)
        .agg(
            seeds=("seed", "size"),
            corner_seeds=("corner", "sum"),
            decision_saturated_seeds=("decision_saturated", lambda v: v.sum() if v.notna().any() else float("nan")),
            agent_goal_rate=("π^a goal rate", "mean"),
            agent_final_distance=("π^a final distance", "mean"),
            combined_goal_rate=("π^c goal rate", "mean"),
        )
        .round(2)
        .reset_index()
    )
    return per_seed, summary


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--profiles", nargs=2, required=True, help="two profile names, e.g. reduced obs_rescale")
    p.add_argument("--experiments", nargs="+", required=True)
    p.add_argument("--step", type=int, required=True, help="training step of the evaluation to compare")
    p.add_argument("--data-dir", default="data")
    args = p.parse_args()
    if args.step < 1:
        p.error("--step must be >= 1")
    per_seed, summary = compare(args.profiles, args.experiments, args.step, args.data_dir)
    print(per_seed.to_markdown(index=False))
    print()
    print(summary.to_markdown(index=False))


if __name__ == "__main__":
    main()
