name: ad_screen
description: >-
  Screening of agent-decision readings (issue 12, decision 0009 (docs/decisions/0009-agent-decision-screening.md)):
  3 experiments x seeds 0-2 x 5e4 steps per variant. The control is the reduced profile's run of the
  same experiment and seed read at 5e4 steps (deterministic, so exact). The screen is staged (a probe of
  seed 0 first) and ran in the order below; python scripts/choose_ad_variants.py prints its ranking and choice.
experiments: [agent_decision_dense_eps02, agent_decision_sparse_eps002, agent_decision_sparse_eps002_lam2]
defaults:
  total_steps: 50000
  eval_every: 5000
  test_episodes: 100
  seeds: [0, 1, 2]
variants:
  # 7: clipped double Q alone (DDPG, two critics, min in the target; no smoothing, no delay)
  twin_min: {n_critics: 2}
  # 7: SB3 TD3 (twin min + target-policy smoothing + delayed actor)
  td3: {algo: td3}
  # 7 with 1, 8, 2, 6, 3: TD3 with the probability reading in training, the observation rescaled for the
  # networks, labelled baseline transitions, inverted gradients, its own noise on the decision entry
  td3_bernoulli: {algo: td3, decision_rule: bernoulli}
  td3_rescale: {algo: td3, obs_rescale: true}
  td3_labelled: {algo: td3, store_prefix: true}
  td3_invert: {algo: td3, decision_gradient: inverting}
  td3_dnoise04: {algo: td3, decision_noise: 0.4}
  # 7 alone (twin_min) with 8, 3 and 6: added 2026-12-16 before their runs, since twin_min rather than
  # full TD3 is the part of reading 7 that qualified (decision 0010 (docs/decisions/0010-staged-screening-probe-first.md))
  twin_min_rescale: {n_critics: 2, obs_rescale: true}
  twin_min_dnoise04: {n_critics: 2, decision_noise: 0.4}
  twin_min_invert: {n_critics: 2, decision_gradient: inverting}
  # 6 in Hausknecht & Stone's own form (no tanh on the decision entry; inverted gradients bound it), with 7:
  # added 2026-12-16 before their runs, after the probe showed tanh saturation (docs/decisions.md)
  td3_invert_linear: {algo: td3, decision_gradient: inverting_linear}
  twin_min_invert_linear: {n_critics: 2, decision_gradient: inverting_linear}
  # 8 as the issue words it, "obs_rescale combined with the best of the above": the leader td3_invert_linear
  # with the observation rescaled; added 2026-12-16 (second session) before its runs
  td3_invert_linear_rescale: {algo: td3, decision_gradient: inverting_linear, obs_rescale: true}
  # 4: the literal "truncation" mapping, and eta
  clip: {decision_map: clip}
  eta025: {eta: 0.25}
  eta075: {eta: 0.75}
  # 5: SB3 2.0-2.2 defaults (train every episode, as many gradient steps, batch 100, [400, 300], no noise)
  sb3_2_0: {train_freq: 1, train_freq_unit: episode, gradient_steps: -1, batch_size: 100, learning_starts: 100, net_arch: [400, 300], action_noise: 0.0}
  # 2: labelled baseline transitions in the buffer (a^b, a_decision = 0), with the shipped and a longer prefix
  labelled: {store_prefix: true}
  labelled_long: {store_prefix: true, t_train: {dist: uniform, low: 0, high: 50}}
  # 6, 1, 3 alone (single critic)
  invert: {decision_gradient: inverting}
  bernoulli: {decision_rule: bernoulli}
  dnoise04: {decision_noise: 0.4}
closed: 'the staged screen finished; the runs left cannot change its choice (decision 0010 (docs/decisions/0010-staged-screening-probe-first.md))'
