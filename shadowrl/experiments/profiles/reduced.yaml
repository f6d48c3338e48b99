name: reduced
description: The budget of the results shipped in data/ (1e5 steps, 5 seeds; the paper uses 8e5).
defaults:
  total_steps: 100000
  eval_every: 5000
  test_episodes: 100
  seeds: [0, 1, 2, 3, 4]
