name: paper_budget
description: >-
  The paper's own budget for the paper's own readings (issue 50, item 4; decision 0045
  (docs/decisions/0045-paper-budget-runs.md), written before these runs): the literal arms behind claims 3-8 and the
  agent alone (dense ε = 0.2, no prefix) under the paper's reading of DDPG (SB3 2.2.1's defaults, as in paper_ddpg) to
  7.8e5 steps, the end of the paper's curves, evaluated on the paper's grid (every 6e4 steps). Held-out seeds 5-7 and
  the held-out test set, as paper_ddpg. About 2 hours per run on one core here; run after the earned-control choice runs.
experiments: [agent_only_dense_eps02, agent_decision_sparse_eps002, agent_decision_dense_eps02, agent_decision_sparse_eps002_lam2, q_switch_plain_sparse_eps002]
defaults:
  total_steps: 780000
  eval_every: 60000
  test_episodes: 100
  seeds: [5, 6, 7]
  test_seed_offset: 2000000
overrides:
  agent_only_dense_eps02: {t_train: {dist: none}}
variants:
  sb3_2_2: {train_freq: 1, train_freq_unit: episode, gradient_steps: -1, batch_size: 100, learning_starts: 100, net_arch: [400, 300], action_noise: 0.0}
