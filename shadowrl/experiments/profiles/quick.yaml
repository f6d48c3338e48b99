name: quick
description: Every experiment in about 8 minutes on 2 cores from nothing (0.25 core-hours measured, environment.md), for teaching. Smaller networks ([64, 64]) and 15k steps, so curves are short and noisy; not the shipped reference results.
defaults:
  total_steps: 15000
  eval_every: 2500
  test_episodes: 50
  seeds: [0, 1]
  net_arch: [64, 64]
