name: paper
description: The paper's budget, 8e5 steps and 5 seeds per experiment. A cluster job (use --backend ray).
defaults:
  total_steps: 800000
  eval_every: 20000
  test_episodes: 100
  seeds: [0, 1, 2, 3, 4]
