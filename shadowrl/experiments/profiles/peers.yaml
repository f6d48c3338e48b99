name: peers
description: >-
  Shadow mode's peers on the same task (issue 14): jump-start RL (curriculum and random horizon),
  residual RL, and the Q switch with a dense reward, at the reduced budget (1e5 steps, 5 seeds) in two
  settings (sparse eps=0.02, dense eps=0.2). Compared with the reduced profile's agent-only, Q-switch
  and agent-decision runs of the same settings.
experiments: [peer_jsrl_curriculum_sparse_eps002, peer_jsrl_random_sparse_eps002, peer_residual_sparse_eps002,
              peer_jsrl_curriculum_dense_eps02, peer_jsrl_random_dense_eps02, peer_residual_dense_eps02,
              q_switch_dense_eps02, q_switch_plain_dense_eps02]
defaults:
  total_steps: 100000
  eval_every: 5000
  test_episodes: 100
  seeds: [0, 1, 2, 3, 4]
