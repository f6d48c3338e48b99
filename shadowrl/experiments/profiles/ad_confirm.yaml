# Written by scripts/choose_ad_variants.py from the ad_screen results: the screen's choice. The rules are in docs/decisions.md.
name: ad_confirm
description: 'Confirmation of the agent-decision variant(s) td3_invert_linear, twin_min_invert_linear from the ad_screen screen
  (its choice, or its leader confirmed early; the header says which, the rules are in docs/decisions.md): every agent-decision
  experiment, fresh seeds, a test set the screen never saw.'
experiments:
- agent_decision_dense_eps02
- agent_decision_sparse_eps002
- agent_decision_sparse_eps002_lam0p5
- agent_decision_sparse_eps002_lam1
- agent_decision_sparse_eps002_lam2
- agent_decision_sparse_eps002_lam4
defaults:
  total_steps: 100000
  eval_every: 5000
  test_episodes: 100
  seeds:
  - 5
  - 6
  - 7
  - 8
  - 9
  test_seed_offset: 2000000
variants:
  td3_invert_linear:
    algo: td3
    decision_gradient: inverting_linear
  twin_min_invert_linear:
    n_critics: 2
    decision_gradient: inverting_linear
    # Added 2026-12-18 (issue 25, section 3): the eta trade-off needs these models. The two runs done before this
    # line were rerun with it; their eval.csv did not come out identical, because this machine rounds differently
    # (decision 0012 (docs/decisions/0012-confirming-the-chosen-variant.md); the replaced runs are in data/previous_machines/).
    save_model: true
variant_experiments:
  # Narrowed 2026-12-17, before its remaining runs (decision 0012 (docs/decisions/0012-confirming-the-chosen-variant.md)): the DDPG form
  # is judged on the two experiments the paper plots in Fig. 3 (issue 25).
  twin_min_invert_linear: [agent_decision_dense_eps02, agent_decision_sparse_eps002_lam2]
