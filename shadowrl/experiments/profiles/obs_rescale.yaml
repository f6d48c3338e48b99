name: obs_rescale
description: >-
  Study, not shipped figures: the reduced budget with the networks' input rescaled to [-1, 1]
  (obs_rescale), stopped at 5e4 steps; compared with the reduced runs' evaluation at 5e4 steps
  (decision 0006 (docs/decisions/0006-observations-not-rescaled.md)).
defaults:
  total_steps: 50000
  eval_every: 5000
  test_episodes: 100
  seeds: [0, 1, 2, 3, 4]
  obs_rescale: true
closed: 'a study of two experiments at 5e4 steps, stopped there; the others were never planned (decision 0006 (docs/decisions/0006-observations-not-rescaled.md))'
