"""Summarise a study written by study_q_switch.py: one Markdown row per variant, mean ± std over seeds.

Feeds docs/q_switch.md (its tables).

    python scripts/summarize_study.py data/studies/q_switch
"""

import glob
import os
import sys

import pandas as pd


def main(root: str) -> None:
    rows = []
    for vdir in sorted(glob.glob(os.path.join(root, "*"))):
        runs = [d for d in sorted(glob.glob(os.path.join(vdir, "seed_*"))) if os.path.exists(os.path.join(d, "DONE"))]
        if not runs:
            continue
        if "combined" not in set(pd.read_csv(os.path.join(runs[0], "eval.csv")).policy):
            print(f"skip {os.path.basename(vdir)}: no combined policy (no shadow mode)", file=sys.stderr)
            continue
        stats = []
        for d in runs:
            ev, tr = pd.read_csv(os.path.join(d, "eval.csv")), pd.read_csv(os.path.join(d, "train.csv"))
            last = ev[ev.timesteps == ev.timesteps.max()].set_index("policy")
            early = tr[tr.timesteps <= 10_000]
            late = tr[tr.timesteps > tr.timesteps.max() - 10_000]
            stats.append(
                {
                    "goal_c": last.loc["combined", "goal_rate"],
                    "goal_b": last.loc["baseline", "goal_rate"],
                    "ret_c": last.loc["combined", "return_mean"],
                    "ret_b": last.loc["baseline", "return_mean"],
                    "share_test": last.loc["combined", "agent_share"],
                    "share_early": early.agent_steps.sum() / max(1, early.length.sum()),
                    "share_late": late.agent_steps.sum() / max(1, late.length.sum()),
                    "regret": tr.cumulative_regret.iloc[-1],
                    "steps": int(ev.timesteps.max()),
                }
            )
        s = pd.DataFrame(stats)
        ms = lambda c, d=2: f"{s[c].mean():.{d}f} ± {s[c].std(ddof=0):.{d}f}"  # noqa: E731
        rows.append(
            {
                "variant": os.path.basename(vdir),
                "seeds": len(s),
                "steps": s.steps.max(),
                "π^c goal rate": ms("goal_c"),
                "π^b goal rate": f"{s.goal_b.mean():.2f}",
                "π^c return": ms("ret_c", 1),
                "π^b return": f"{s.ret_b.mean():.1f}",
                "agent share (test)": ms("share_test"),
                "agent share, training, first 10k": ms("share_early"),
                "agent share, training, last 10k": ms("share_late"),
                "cumulative regret": ms("regret", 0),
                "per-seed π^c goal rate": " ".join(f"{g:.2f}" for g in s.goal_c),
            }
        )
    print(pd.DataFrame(rows).to_markdown(index=False))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "data/studies/q_switch")
