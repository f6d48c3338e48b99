name: earned_confirm
description: >-
  The held-out confirmation of candidate E, the residual proposal once π^b's own flights hold 20 failures (issue 49;
  decision 0047 (docs/decisions/0047-candidate-e-confirmation.md), written before these runs, by decision 0037's
  goals): fresh seeds 5-9 and a test set the choice never saw (reset seeds 2,000,000+), on the lander in wind and in
  calm air at the choice runs' budget (10^5 steps, 250 paired starts), reach-avoid (sparse, ε = 0.02) at the reduced
  budget, and Pendulum + PD, Mountain Car + energy pumping and pc-gym's CSTR + PI at the further systems' budget
  (10^4 steps, [64, 64] networks), 100 paired starts each.
experiments: [pendulum_earned_evidence_residual, mountain_car_earned_evidence_residual, cstr_earned_evidence_residual,
              lunar_earned_evidence_residual, lunar_calm_earned_evidence_residual, reach_earned_evidence_residual]
defaults:
  total_steps: 100000
  eval_every: 20000
  test_episodes: 250
  seeds: [5, 6, 7, 8, 9]
  test_seed_offset: 2000000
  net_arch: [256, 256]
overrides:
  reach_earned_evidence_residual: {test_episodes: 100}
  pendulum_earned_evidence_residual: {total_steps: 10000, eval_every: 2000, test_episodes: 100, net_arch: [64, 64]}
  mountain_car_earned_evidence_residual: {total_steps: 10000, eval_every: 2000, test_episodes: 100, net_arch: [64, 64]}
  cstr_earned_evidence_residual: {total_steps: 10000, eval_every: 2000, test_episodes: 100, net_arch: [64, 64]}
