name: mountain_car
description: >-
  Today's defaults on issue 39's further system, picked here and tuned by nobody here: Gymnasium's
  MountainCarContinuous-v0 flown by the energy-pumping controller (near-optimal, the reward comes at the flag).
  Both switches as the library builds them by default, and the agent alone, at 1e4 steps, seeds 5-9, 20 starts of
  a held-out test set, with [64, 64] networks as on Pendulum (the observation is 2-D). Feeds the do-no-harm table.
experiments: [mountain_car_q_switch, mountain_car_agent_decision, mountain_car_agent_only]
defaults:
  total_steps: 10000
  eval_every: 1000
  test_episodes: 20
  seeds: [5, 6, 7, 8, 9]
  test_seed_offset: 2000000
  net_arch: [64, 64]
