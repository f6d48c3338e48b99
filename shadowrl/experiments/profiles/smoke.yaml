name: smoke
description: Seconds per run, tiny networks. For tests and CI only; its numbers mean nothing.
defaults:
  total_steps: 300
  eval_every: 150
  test_episodes: 5
  seeds: [0]
  learning_starts: 50
  batch_size: 32
  net_arch: [16, 16]
