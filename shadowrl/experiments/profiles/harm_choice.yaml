name: harm_choice
description: >-
  The do-no-harm choice runs (issue 39): each candidate switch on the lunar lander in calm air (π^b near-optimal,
  where shadow mode as written did harm) and in wind (π^b crashes a third of its episodes), on the choice seeds 0-2
  and the choice test set (reset seeds 1,000,000+). The first candidate, in the order and by the rule that
  decision 0031 (docs/decisions/0031-do-no-harm-by-design.md) wrote before these runs, that passes is confirmed on seeds 5-9.
closed: 'the rule chose its safe rule (floor) on the runs made: no candidate could still pass the gain, and the runs left are of candidates it had put out or passed over (decision 0031)'
experiments: [lunar_calm_harm_residual, lunar_harm_residual, lunar_calm_harm_lcb, lunar_harm_lcb,
              lunar_calm_harm_residual_lcb, lunar_harm_residual_lcb, lunar_calm_harm_bc, lunar_harm_bc,
              lunar_calm_harm_calibrated, lunar_harm_calibrated,
              lunar_calm_harm_capped, lunar_harm_capped, lunar_calm_harm_capped_agree, lunar_harm_capped_agree,
              lunar_calm_harm_floor, lunar_harm_floor, lunar_calm_harm_floor_mean, lunar_harm_floor_mean]
defaults:
  total_steps: 100000
  eval_every: 10000
  test_episodes: 50
  seeds: [0, 1, 2]
  net_arch: [256, 256]
