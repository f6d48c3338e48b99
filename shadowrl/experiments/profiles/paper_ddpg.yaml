name: paper_ddpg
description: >-
  The paper's DDPG as the paper ran it (issue 50, decision 0036 (docs/decisions/0036-paper-ddpg-reading.md), written before
  these runs): SB3 2.2.1's own DDPG defaults (the last release before the paper's figures were drawn, 2023-12-11):
  no action noise, 100 warm-up steps, one update per episode with as many gradient steps as steps collected,
  batch 100 and [400, 300]. The agent alone flies without the baseline prefix ("DDPG without shadow mode"); the
  Q switch keeps it (episodes start with a random-length baseline prefix, paper Sec. 4.2). Calibration seeds 5-7
  and the held-out test set, to 3e5 steps, every 5,000 steps, so the paper's grid is among the evaluations. The
  controls are the shipped calibration runs (the package's settings, data/calibration/).
experiments: [agent_only_dense_eps02, q_switch_plain_sparse_eps002]
defaults:
  total_steps: 300000
  eval_every: 5000
  test_episodes: 100
  seeds: [5, 6, 7]
  test_seed_offset: 2000000
overrides:
  agent_only_dense_eps02: {t_train: {dist: none}}
variants:
  sb3_2_2: {train_freq: 1, train_freq_unit: episode, gradient_steps: -1, batch_size: 100, learning_starts: 100, net_arch: [400, 300], action_noise: 0.0}
