"""Shadow mode's peers on the same task: jump-start RL and residual RL (issue 14).

They know no specific env, like the shadow-mode parts: any Gymnasium env with a Box action space and
any batched controller.

- :mod:`shadowrl.peers.residual`: residual RL (Johannink et al. 2019; Silver et al. 2018), the executed
  action is ``clip(a^b + a^r)`` with the residual ``a^r`` learned by any SB3 algorithm, started at zero.
- :mod:`shadowrl.peers.jump_start`: jump-start RL (Uchendu et al., ICML 2023), the guide (our baseline)
  acts for the first ``h`` steps of an episode, then the agent; the guide's steps go into the replay
  buffer; ``h`` follows a curriculum (shortened whenever evaluation stays within a tolerance of the
  best so far) or is drawn at random per episode. The deployed policy is the agent alone.
"""

from shadowrl.peers.jump_start import (
    JumpStartCurriculum,
    JumpStartDDPG,
    JumpStartTD3,
    jump_start_return,
)
from shadowrl.peers.residual import ResidualWrapper, residual_policy, zero_residual

__all__ = ["JumpStartCurriculum", "JumpStartDDPG", "JumpStartTD3", "ResidualWrapper", "jump_start_return", "residual_policy", "zero_residual"]
