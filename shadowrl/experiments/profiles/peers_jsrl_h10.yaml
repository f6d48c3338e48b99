name: peers_jsrl_h10
description: >-
  Follow-up to the peers (issue 14; criterion in decision 0015 (docs/decisions/0015-jump-start-rl.md), "What H = 50 means on this task",
  written before any of these runs): the jump-start curriculum with H = 10, the baseline's longest
  successful episode on this task, in 10 stages (10, 9, ..., 0), against the peers profile's H = 50.
  Same budget, seeds and test set as the peers profile.
experiments: [peer_jsrl_curriculum_sparse_eps002, peer_jsrl_curriculum_dense_eps02]
defaults:
  total_steps: 100000
  eval_every: 5000
  test_episodes: 100
  seeds: [0, 1, 2, 3, 4]
variants:
  h10: {jsrl_max_horizon: 10, jsrl_stages: 10}
