"""Measure the training counterfactual of the shipped lander runs again, without training (decision 0028
(docs/decisions/0028-lander-counterfactual-noise-defect.md); :mod:`shadowrl.experiments.counterfactual` says how and what it checks).

Every finished run of the lander's profiles, and the records of candidates stopped early (``data/lunar_fix/stopped``),
get the counterfactual columns of ``train.csv`` measured again, with the provenance in ``meta.json``. A record that
already says it flies in the episode's noise (trained since the mend, or measured again) is skipped unless ``--all``,
so running it again after new runs land measures only those.

    python scripts/remeasure_counterfactual.py [--data-dir data] [--dry-run] [--all]
"""

from __future__ import annotations

import argparse
import os
import subprocess

import pandas as pd

from shadowrl.experiments import profiles
from shadowrl.experiments.counterfactual import in_episode_noise, record_meta, remeasure

LANDER_PROFILES = ("lunar_choice", "lunar_fix", "lunar_lander", "lunar_lander_calm")
STOPPED = "stopped"


def _commit() -> str:
    return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()


def run_folders(data_dir: str):
    """``(folder, config or None, seed or None)`` for every finished run and every stopped record of the lander."""
    for name in LANDER_PROFILES:
        profile = profiles.load(name)
        root = os.path.join(data_dir, name)
        if not os.path.isdir(root):
            continue
        for experiment in sorted(os.listdir(root)):
            if experiment == STOPPED:
                for stopped in sorted(os.listdir(os.path.join(root, STOPPED))):
                    for seed_dir in sorted(os.listdir(os.path.join(root, STOPPED, stopped))):
                        yield os.path.join(root, STOPPED, stopped, seed_dir), profile.config(stopped), int(seed_dir.split("_")[1])
                continue
            for seed_dir in sorted(os.listdir(os.path.join(root, experiment))):
                folder = os.path.join(root, experiment, seed_dir)
                if seed_dir.startswith("seed_") and os.path.exists(os.path.join(folder, "DONE")):
                    yield folder, None, None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data-dir", default="data")
    parser.add_argument("--dry-run", action="store_true", help="check and report, write nothing")
    parser.add_argument("--all", action="store_true", help="also check the records that already fly in the episode's noise")
    args = parser.parse_args()
    commit = _commit()
    rows = []
    for folder, config, seed in run_folders(args.data_dir):
        if not args.all and in_episode_noise(record_meta(folder)):
            continue
        found = remeasure(folder, config, seed, commit=commit, write=not args.dry_run)
        rows.append(
            {
                "run": os.path.relpath(folder, args.data_dir),
                "episodes": found.episodes,
                "rows changed": found.changed,
                "π^b flew throughout (repeat exactly)": found.baseline_flew_throughout,
                "cumulative regret before": round(found.cumulative_regret_before, 1),
                "after": round(found.cumulative_regret_after, 1),
            }
        )
        print(rows[-1], flush=True)
    print(pd.DataFrame(rows).to_markdown(index=False))


if __name__ == "__main__":
    main()
