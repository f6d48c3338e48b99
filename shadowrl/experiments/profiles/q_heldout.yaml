name: q_heldout
description: >-
  Held-out confirmation of the default Q rule, which was chosen on seeds 0-1 of the reduced profile
  (docs/q_switch.md): fresh seeds 5-9, a test set the choice never saw (scenario seeds 2,000,000+),
  the reduced budget. Models are kept for the evaluation-time margin trade-off.
experiments: [q_switch_sparse_eps002]
defaults:
  total_steps: 100000
  eval_every: 5000
  test_episodes: 100
  seeds: [5, 6, 7, 8, 9]
  test_seed_offset: 2000000
