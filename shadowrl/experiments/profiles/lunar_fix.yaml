name: lunar_fix
description: >-
  The fix candidates for the lunar lander's shadow arms in calm air (issue 27): the choice runs (profile
  lunar_choice) failed claim 4, do no harm, so each candidate changes one setting of its arm and runs on the
  same choice seeds 0-2 and choice test set. The first candidate that passes claim 4 in all three seeds is
  chosen and confirmed on seeds 5-9 (decision 0024 (docs/decisions/0024-lander-choice-runs-and-fix-rule.md)).
experiments: [lunar_calm_q_switch_agree, lunar_calm_q_switch_margin, lunar_calm_agent_decision_lam,
              lunar_calm_agent_decision_start_baseline]
defaults:
  total_steps: 100000
  eval_every: 10000
  test_episodes: 50
  seeds: [0, 1, 2]
  net_arch: [256, 256]
