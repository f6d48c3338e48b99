"""Is a rerun's difference from a committed run the code's or the machine's? (issue 25, the determinism check)

Trains the first ``--steps`` learner steps of one shipped run with the code of each ``--commit`` (a git worktree
per commit, imported from there) on this machine, and prints the evaluations at step 0, beside the committed
``eval.csv`` rows at step 0. If every commit prints the same numbers and they differ from the committed ones, the
code is not the cause: this machine rounds differently from the one that made the run.

    python scripts/rerun_probe.py --profile ad_confirm --experiment agent_decision_dense_eps02-twin_min_invert_linear \
        --seed 5 --commit b77568c --commit HEAD --committed-at 6e131ed
"""

from __future__ import annotations

import argparse
import io
import os
import subprocess
import sys
import tempfile

import pandas as pd

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_CHILD = r"""
import os, sys, tempfile, torch
torch.set_num_threads(1)
import pandas as pd
from shadowrl.experiments import profiles
from shadowrl.experiments.train import train_run
profile, experiment, seed, steps = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
config = profiles.load(profile).config(experiment).replace(total_steps=steps, eval_every=steps)
out = tempfile.mkdtemp()
train_run(config, seed, out)
ev = pd.read_csv(os.path.join(out, "eval.csv"))
print(ev[ev.timesteps == 0][["policy", "return_mean", "agent_share"]].to_csv(index=False))
"""


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", required=True)
    parser.add_argument("--experiment", required=True)
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--commit", action="append", required=True, help="code to run (repeatable)")
    parser.add_argument("--committed-at", required=True, help="commit whose data/ holds the run to compare with")
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args(argv)
    path = f"data/{args.profile}/{args.experiment}/seed_{args.seed}/eval.csv"
    shown = subprocess.run(["git", "show", f"{args.committed_at}:{path}"], cwd=ROOT, capture_output=True, text=True, check=False)
    if shown.returncode:
        parser.error(f"--committed-at {args.committed_at}: no {path} there ({shown.stderr.strip()})")
    shipped = pd.read_csv(io.StringIO(shown.stdout))
    rows = [shipped[shipped.timesteps == 0][["policy", "return_mean", "agent_share"]].assign(source=f"committed at {args.committed_at}")]
    for commit in args.commit:
        tree = tempfile.mkdtemp(prefix="probe_")
        subprocess.run(["git", "worktree", "add", "--detach", tree, commit], cwd=ROOT, check=True, capture_output=True)
        try:
            env = {**os.environ, "PYTHONPATH": tree, "OMP_NUM_THREADS": "1"}
            done = subprocess.run(
                [sys.executable, "-c", _CHILD, args.profile, args.experiment, str(args.seed), str(args.steps)],
                cwd=tree,
                env=env,
                capture_output=True,
                text=True,
                check=False,
            )
            if done.returncode:
                raise RuntimeError(f"commit {commit}: {done.stderr[-2000:]}")
            rows.append(pd.read_csv(io.StringIO(done.stdout)).assign(source=f"code at {commit}, this machine"))
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", tree], cwd=ROOT, capture_output=True, check=False)
    table = pd.concat(rows, ignore_index=True)
    with pd.option_context("display.precision", 15, "display.width", 200):
        print(table.pivot(index="source", columns="policy", values="return_mean").to_string())
    return 0


if __name__ == "__main__":
    sys.exit(main())
