name: paper_literal
description: >-
  The four agent-only arms of the paper's Fig. 2 in its literal reading (issue 50; decision 0036
  (docs/decisions/0036-paper-ddpg-reading.md), "What follows"): DDPG without shadow mode, so no baseline prefix, under SB3 2.2.1's own DDPG defaults (no
  action noise, 100 warm-up steps, one update per episode with as many gradient steps as steps, batch 100, [400, 300]),
  at the shipped budget (1e5 steps, seeds 0-4, the reduced profile's test set). The literal column's agent-only
  verdicts read these runs once they are in.
experiments: [agent_only_sparse_eps002, agent_only_sparse_eps02, agent_only_dense_eps002, agent_only_dense_eps02]
defaults:
  total_steps: 100000
  eval_every: 5000
  test_episodes: 100
  seeds: [0, 1, 2, 3, 4]
overrides:
  agent_only_sparse_eps002: {t_train: {dist: none}}
  agent_only_sparse_eps02: {t_train: {dist: none}}
  agent_only_dense_eps002: {t_train: {dist: none}}
  agent_only_dense_eps02: {t_train: {dist: none}}
variants:
  sb3_2_2: {train_freq: 1, train_freq_unit: episode, gradient_steps: -1, batch_size: 100, learning_starts: 100, net_arch: [400, 300], action_noise: 0.0}
