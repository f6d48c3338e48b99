name: peers_ad
description: >-
  The peers comparison's agent-decision arm with the best screened variant known when the peers runs
  start (issue 14: "agent decision with the best variant known when you get there"): td3_invert_linear,
  the ad_screen leader (complete, ranked first by the pre-declared criterion; not yet confirmed on held-out
  seeds). Same budget, seeds and test set as the peers profile. The shipped reading stays in the table beside it.
experiments: [agent_decision_sparse_eps002_lam2, agent_decision_dense_eps02]
defaults:
  total_steps: 100000
  eval_every: 5000
  test_episodes: 100
  seeds: [0, 1, 2, 3, 4]
variants:
  # the same fields as in ad_screen.yaml
  td3_invert_linear: {algo: td3, decision_gradient: inverting_linear}
