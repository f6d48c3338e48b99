name: calibration
description: >-
  Calibration against the paper past the reduced budget (issue 25): the paper's Fig. 2/3 agent-only curve
  (dense, eps=0.2) and its Fig. 4 plain Q switch (sparse, eps=0.02) to 3e5 steps, on held-out seeds 5-7 and
  the held-out test set (scenario seeds 2,000,000+). Every 5,000 steps, so the paper's grid (multiples of
  6e4) is among the evaluations. The criterion is in docs/decisions.md, written before the runs.
experiments: [agent_only_dense_eps02, q_switch_plain_sparse_eps002]
defaults:
  total_steps: 300000
  eval_every: 5000
  test_episodes: 100
  seeds: [5, 6, 7]
  test_seed_offset: 2000000
