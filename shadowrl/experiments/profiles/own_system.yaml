name: own_system
description: >-
  The library's defaults on a system this package did not design (issue 26): Gymnasium's Pendulum-v1 with a
  torque-limited PD controller that cannot swing the pendulum up. Both switches with the package's defaults and
  with the paper's readings, and the agent alone, at 1e4 steps, seeds 5-9, 20 start states of the held-out test
  set, with [64, 64] networks (Pendulum's 3-D observation needs no more; 4x the throughput of [256, 256] here). The rule that reads it (which agent-decision form the library makes its default) is in docs/decisions.md.
experiments: [pendulum_agent_decision_ddpg_twin, pendulum_agent_decision_td3, pendulum_agent_decision_paper,
              pendulum_q_switch, pendulum_q_switch_plain, pendulum_agent_only]
defaults:
  total_steps: 10000
  eval_every: 1000
  test_episodes: 20
  seeds: [5, 6, 7, 8, 9]
  test_seed_offset: 2000000
  net_arch: [64, 64]
