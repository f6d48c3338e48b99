name: paper_literal_shadow
description: >-
  The literal column's shadow arms under the paper's reading of DDPG (issue 50, item 3; decision 0048
  (docs/decisions/0048-literal-shadow-arms.md), written before these runs): the four shadow-mode experiments behind
  claims 3-8 in the paper's literal reading, under SB3 2.2.1's own DDPG defaults (variant sb3_2_2, as paper_literal),
  with the paper's π^b prefix, at the shipped budget (1e5 steps, seeds 0-4, the reduced profile's test set).
experiments: [agent_decision_sparse_eps002, agent_decision_dense_eps02, agent_decision_sparse_eps002_lam2, q_switch_plain_sparse_eps002]
defaults:
  total_steps: 100000
  eval_every: 5000
  test_episodes: 100
  seeds: [0, 1, 2, 3, 4]
variants:
  sb3_2_2: {train_freq: 1, train_freq_unit: episode, gradient_steps: -1, batch_size: 100, learning_starts: 100, net_arch: [400, 300], action_noise: 0.0}
