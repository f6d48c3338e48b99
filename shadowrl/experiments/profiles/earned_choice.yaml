name: earned_choice
description: >-
  The earned-control choice runs (issue 49): each candidate on the lunar lander in calm air (π^b near-optimal) and in
  wind (π^b crashes about 40 % of its episodes), on the choice seeds 0-2 and the choice test set (reset seeds
  1,000,000+), 250 test starts so that a +20 paired gain is visible at 2 s.e. The first candidate that passes, by the
  rule decision 0037 (docs/decisions/0037-control-earned-from-returns.md) wrote before these runs, is confirmed on
  seeds 5-9.
experiments: [lunar_calm_earned_episode_gate, lunar_earned_episode_gate, lunar_calm_earned_risk_handover, lunar_earned_risk_handover,
              lunar_calm_earned_gate_risk, lunar_earned_gate_risk,
              lunar_earned_risk_residual, lunar_earned_evidence_residual, lunar_calm_earned_risk_residual, lunar_calm_earned_evidence_residual]
defaults:
  total_steps: 100000
  eval_every: 20000
  test_episodes: 250
  seeds: [0, 1, 2]
  net_arch: [256, 256]
closed: 'the rule chose E on the runs made; the runs left are of A and D, which it put out before them (decisions 0040 and 0044)'
