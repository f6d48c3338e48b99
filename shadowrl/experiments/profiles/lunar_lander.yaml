name: lunar_lander
description: >-
  Shadow mode on a system and a controller nobody here wrote (issue 27): Gymnasium's LunarLanderContinuous-v3 in
  wind at its documented maximum, flown by Gymnasium's heuristic pilot. Plain RL, the Q switch (default rule with the
  margin chosen on the choice seeds),
  agent decision (AgentDecisionTD3), residual RL and jump-start RL, all TD3 with rl-baselines3-zoo's settings,
  on held-out seeds 5-9 and the held-out test set (reset seeds 2,000,000+). The claims and their rules are in
  decision 0021 (docs/decisions/0021-lunar-lander.md), written before the runs.
experiments: [lunar_agent_only, lunar_q_switch, lunar_agent_decision, lunar_residual, lunar_jsrl_curriculum]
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
  lunar_q_switch: {q_margin: 14.16}
