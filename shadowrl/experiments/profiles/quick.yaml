name: quick
description: Every experiment in about 20 minutes on 2 cores, for teaching. Curves are short and noisy.
defaults:
  total_steps: 12000
  eval_every: 2000
  test_episodes: 50
  seeds: [0, 1]
