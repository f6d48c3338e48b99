"""Controlled comparison of Q-switch variants (sparse reward, epsilon=0.02), several seeds each.

Feeds docs/q_switch.md (the comparison behind the default Q rule; data/studies/q_switch).

    python scripts/study_q_switch.py --steps 50000 --seeds 0 1 2 --out data/studies/q_switch

Each (variant, seed) trains with :func:`shadowrl.experiments.train.train_run` in its own process
with one torch thread, and writes eval.csv/train.csv to OUT/VARIANT/seed_N. Finished runs
(with a DONE marker) are skipped, so the study resumes.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
from concurrent.futures import ProcessPoolExecutor, as_completed

VARIANTS = {
    "paper_plain": {"q_bootstrap": "actor", "q_margin": 0.0},
    "switch_target": {"q_bootstrap": "switch", "q_margin": 0.0},
    "switch_target_margin10": {"q_bootstrap": "switch", "q_margin": 10.0},
    "margin10": {"q_bootstrap": "actor", "q_margin": 10.0},
    # Pessimism over twin critics: the actor climbs Q1 only, the decision takes min(Q1, Q2).
    "twin_min": {"q_bootstrap": "actor", "q_reduction": "min", "n_critics": 2},
    "switch_target_twin_min": {"q_bootstrap": "switch", "q_reduction": "min", "n_critics": 2},
    # Does storing the baseline-prefix transitions help? (same rule as switch_target_margin10)
    "switch_target_margin10_store_prefix": {"q_bootstrap": "switch", "q_margin": 10.0, "store_prefix": True},
    # The prefix length distribution (default: uniform 0..20).
    "switch_target_margin10_no_prefix": {"q_bootstrap": "switch", "q_margin": 10.0, "t_train": {"dist": "none"}},
    "switch_target_margin10_prefix50": {"q_bootstrap": "switch", "q_margin": 10.0, "t_train": {"dist": "uniform", "low": 0, "high": 50}},
}


def _run(variant: str, seed: int, steps: int, out: str) -> str:
    import torch

    torch.set_num_threads(1)
    from shadowrl.experiments.config import ExperimentConfig
    from shadowrl.experiments.train import train_run

    cfg = ExperimentConfig.from_dict(
        dict(
            name=f"qstudy_{variant}",
            switch="q",
            task_options={"reward": "sparse", "epsilon": 0.02},
            total_steps=steps,
            eval_every=5000,
            **VARIANTS[variant],
        )
    )
    final = os.path.join(out, variant, f"seed_{seed}")
    tmp = final + ".tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    meta = train_run(cfg, seed, tmp)
    from shadowrl.experiments.cache import _git_commit, _versions

    with open(os.path.join(tmp, "meta.json"), "w") as f:
        json.dump({"config": cfg.to_dict(), "seed": seed, "git_commit": _git_commit(), "versions": _versions(), **meta}, f, indent=1)
    shutil.rmtree(final, ignore_errors=True)
    os.replace(tmp, final)
    open(os.path.join(final, "DONE"), "w").close()
    return f"{variant} seed {seed}: {meta['steps_per_s']:.0f} steps/s"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--steps", type=int, default=50_000)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    p.add_argument("--workers", type=int, default=os.cpu_count())
    p.add_argument("--out", default="data/studies/q_switch")
    a = p.parse_args()
    jobs = [(v, s) for s in a.seeds for v in a.variants if not os.path.exists(os.path.join(a.out, v, f"seed_{s}", "DONE"))]
    with ProcessPoolExecutor(a.workers) as pool:
        futures = [pool.submit(_run, v, s, a.steps, a.out) for v, s in jobs]
        for fut in as_completed(futures):
            print(fut.result(), flush=True)


if __name__ == "__main__":
    main()
