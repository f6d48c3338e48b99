"""Diagnostic (seed 0, a choice seed): what the shadow arms do during TD3's 10^4 random warm-up steps in calm air."""
import sys, tempfile, torch, pandas as pd
torch.set_num_threads(1)
from shadowrl.experiments import registry
from shadowrl.experiments.train import train_run
for name in sys.argv[1:]:
    config = registry.get(name).replace(total_steps=10000, eval_every=10000, test_episodes=5, seeds=(0,), net_arch=(256, 256), save_model=False)
    with tempfile.TemporaryDirectory() as d:
        train_run(config, 0, d)
        tr = pd.read_csv(f"{d}/train.csv")
    print(name, "episodes", len(tr), "crashed", int((tr.collisions > 0).sum()), "pi^b crashed from same starts", int((tr.baseline_collisions > 0).sum()),
          "mean agent share", round(tr.agent_share.mean(), 3), "mean return", round(tr["return"].mean(), 1), "pi^b", round(tr.baseline_return.mean(), 1),
          "landed", int(tr.goal_reached.sum()), "pi^b landed", int(tr.baseline_goal_reached.sum()), flush=True)
