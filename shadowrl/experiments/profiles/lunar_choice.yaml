name: lunar_choice
description: >-
  The lunar lander's choice runs (issue 27): the two shadow arms in calm air, where Gymnasium's heuristic pilot
  is near-optimal, on seeds 0-2 and the choice test set (reset seeds 1,000,000+). If π^c or training does worse
  than π^b there in any seed, the fix is chosen on these seeds before the shown runs (decision 0021
  (docs/decisions/0021-lunar-lander.md)). Budget and networks by the rule there, from benchmarks/lunar_lander_budget.py.
experiments: [lunar_calm_q_switch, lunar_calm_agent_decision]
defaults:
  total_steps: 100000
  eval_every: 10000
  test_episodes: 50
  seeds: [0, 1, 2]
  net_arch: [256, 256]
