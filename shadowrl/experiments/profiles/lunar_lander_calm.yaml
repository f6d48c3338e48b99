name: lunar_lander_calm
description: >-
  The lunar lander in calm air (issue 27), where Gymnasium's heuristic pilot is near-optimal: plain RL and the
  two shadow arms, at the wind study's budget, on held-out seeds 5-9 and the held-out test set. Shadow mode must
  make nothing worse here, in training or in deployment (decision 0021 (docs/decisions/0021-lunar-lander.md)).
experiments: [lunar_calm_agent_only, lunar_calm_q_switch, lunar_calm_agent_decision]
defaults:
  total_steps: 100000
  eval_every: 10000
  test_episodes: 50
  seeds: [5, 6, 7, 8, 9]
  test_seed_offset: 2000000
  net_arch: [256, 256]
# The Q switch runs the fix the rule chose on the calm choice seeds 0-2 (profile lunar_fix: candidate 2, a margin of 5 % of
# π^b's return, held claim 4 in 3 of 3), number for number in both airs (decision 0024 (docs/decisions/0024-lander-choice-runs-and-fix-rule.md)).
# tests/test_lunar_lander.py holds this override to the rule's choice.
overrides:
  lunar_calm_q_switch: {q_margin: 14.16}
