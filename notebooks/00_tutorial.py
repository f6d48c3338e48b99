# ---
# jupyter:
#   jupytext:
#     cell_metadata_filter: tags,-all
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
#   kernelspec:
#     display_name: Python (shadowrl)
#     language: python
#     name: shadowrl
# ---

# %% [markdown]
# # 0. Tutorial: reinforcement learning in shadow mode, by hand
#
# An RL agent learns on a running system *beside* the controller that already runs it, the **baseline**. At every
# step a **switch** decides whose action runs, so the system keeps working while the agent is still bad. This
# notebook builds the pieces one at a time, trains an agent live (about a minute on 2 cores), and deploys the
# result. Change the parameters in the next cell and run everything again (*Run > Run All Cells*); the exercises
# at the end say what to try and what to look at.

# %% tags=["parameters"]
# The first five are set by the package's driver (`make tutorial`, papermill) and are not used here: leave them.
profile = "reduced"
data_dir = "../data"
figures_dir = "../figures"
train_missing = False
workers = 2
# Yours to change (the exercises at the end say what to try):
switch = "q"
train_steps = 10_000
net_arch = [64, 64]
q_margin = 0.0
eta = 0.5
lam = 0.0
prefix_high = 20
seed = 0
agent_critics = 1
decision_gradient = "plain"
agent_algo = "ddpg"
gate = None  # the switch alone, as the paper trains it; "episode": the library's default, π^b flies until control is earned
train_log = "../build/tutorial_train.csv"  # one row per training episode: return, regret against the baseline

# %%
import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
import torch as th

import shadowrl
from shadowrl import AgentDecisionDDPG, AgentDecisionTD3, CombinedPolicy, ShadowDDPG, TTrain, go_to_goal, make_shadow_env
from shadowrl.notebooks import check_tutorial_parameters

check_tutorial_parameters(switch=switch, train_steps=train_steps, net_arch=net_arch, q_margin=q_margin, eta=eta, lam=lam,
                          prefix_high=prefix_high, seed=seed, agent_critics=agent_critics, decision_gradient=decision_gradient,
                          agent_algo=agent_algo, train_log=train_log)
th.set_num_threads(1)

# %% [markdown]
# ## 1. The system and its baseline
# A point in $[0, 10]^2$ must reach a goal; a line-segment obstacle may lie in the way. The baseline steps straight
# at the goal. Here is a scenario where that fails: the baseline walks into the wall and stays there.

# %%
env = gym.make(shadowrl.ENV_ID, epsilon=0.2, reward="sparse")
stuck = {"agent": (2.0, 5.0), "goal": (8.0, 5.0), "obstacle": ((5.0, 3.0), (5.0, 7.0))}
obs, info = env.reset(options=stuck)
path = [obs[:2].copy()]
for t in range(100):
    action = go_to_goal(obs[None])[0]           # the baseline: a batched controller, (n, 9) -> (n, 2)
    obs, reward, terminated, truncated, info = env.step(action.astype(np.float32))
    path.append(obs[:2].copy())
    if terminated or truncated:
        break
print(f"baseline: goal reached = {info['is_goal_reached']}, final distance {info['distance']:.2f}, steps {t + 1}")


# %%
def draw(scenario, path, acted=None, title=""):
    fig, ax = plt.subplots(figsize=(4.2, 4.2))
    (x1, y1), (x2, y2) = scenario["obstacle"]
    ax.plot([x1, x2], [y1, y2], color="red", linewidth=3, label="obstacle")
    ax.add_patch(plt.Circle(scenario["goal"], 0.3, color="green", fill=False, linewidth=2))
    path = np.asarray(path)
    ax.plot(path[:, 0], path[:, 1], color="grey", linewidth=0.8)
    if acted is None:
        ax.scatter(path[:, 0], path[:, 1], s=12, color="black", label="baseline")
    else:
        acted = np.asarray(acted, dtype=bool)
        ax.scatter(path[:-1][~acted, 0], path[:-1][~acted, 1], s=14, color="tab:blue", label="baseline acted")
        ax.scatter(path[:-1][acted, 0], path[:-1][acted, 1], s=14, color="tab:orange", label="agent acted")
    ax.set(xlim=(0, 10), ylim=(0, 10), aspect="equal", title=title)
    ax.legend(fontsize=7, loc="upper left")
    return fig


draw(stuck, path, title="the baseline alone");

# %% [markdown]
# ## 2. The two switches, by hand, on one state
# **Control authority by Q-value** (paper Sec. 4.1.2): the agent's action runs if the critic rates it higher,
# $Q(s, a^a) > Q(s, a^b) + m$. **Control authority by agent** (Sec. 4.1.1): the agent outputs one more number,
# $a_{decision} \in [0, 1]$, and its action runs if $a_{decision} > \eta$.
#
# Both are computed here from a fresh, untrained model, so the numbers are arbitrary; the point is what is compared.

# %%
state = env.reset(options=stuck)[0]
a_b = go_to_goal(state[None])[0]

# the library's default rule: two critics, the combined policy in the critic's target (preset="paper": the plain rule)
q_model = ShadowDDPG("MlpPolicy", gym.make(shadowrl.ENV_ID), baseline=go_to_goal, q_margin=q_margin, seed=seed, device="cpu",
                     policy_kwargs={"net_arch": net_arch})
print(q_model.q_rule, "| critics:", q_model.critic.n_critics)
a_a = q_model.predict_agent(state, deterministic=True)[0]  # the agent alone (q_model.predict is π^c as deployed)
with th.no_grad():
    s = th.as_tensor(state[None])
    # the critic takes scaled actions in [-1, 1] and returns one value per twin critic; the rule takes their minimum
    q_agent = min(q.item() for q in q_model.critic(s, th.as_tensor(q_model.policy.scale_action(a_a[None]), dtype=th.float32)))
    q_base = min(q.item() for q in q_model.critic(s, th.as_tensor(q_model.policy.scale_action(a_b[None]), dtype=th.float32)))
print(f"a^a = {a_a.round(2)}, a^b = {a_b.round(2)}")
print(f"Q switch: Q(s,a^a) = {q_agent:.3f}, Q(s,a^b) = {q_base:.3f}, margin {q_margin} -> "
      f"{'agent' if q_agent > q_base + q_margin else 'baseline'} acts")

# %% [markdown]
# For agent decision the tutorial starts from the paper's reading, `preset="paper"` (DDPG, one critic, a tanh decision),
# so that exercises 7-10 can add the library's fixes one at a time; `AgentDecisionDDPG("MlpPolicy", env)` with no
# preset is the library's default, with both fixes.

# %%
from stable_baselines3 import DDPG  # noqa: E402

agent_env = make_shadow_env(gym.make(shadowrl.ENV_ID), go_to_goal, switch="agent", eta=eta, lam=lam)
print("action space of the agent-decision env:", agent_env.action_space, "(the last entry is the decision)")
a_model = AgentDecisionDDPG("MlpPolicy", agent_env, preset="paper", seed=seed, device="cpu", policy_kwargs={"net_arch": net_arch})
raw = a_model.predict(state, deterministic=True)[0]
a_decision = (raw[-1] + 1) / 2                 # the raw output in [-1, 1] mapped to [0, 1]
print(f"agent switch: a^a = {raw[:-1].round(2)}, a_decision = {a_decision:.3f}, eta = {eta} -> "
      f"{'agent' if a_decision > eta else 'baseline'} acts; penalty -lambda*|a^a - a^b| = {-lam * np.linalg.norm(raw[:-1] - a_b):.3f}")

# %% [markdown]
# The decision entry is the actor's last output, squashed by tanh like the others. Far from 0, tanh passes almost
# none of the critic's gradient back, so a decision that drifted far to one side cannot come back however much the
# critic prefers the other side. Here is the gradient on the pre-activation for a loss that wants the decision
# higher, at 0.5 and at 12: with tanh, and with the final layer of exercise 8 (no tanh on the decision, a clamp in
# the forward pass, and Hausknecht & Stone's inverted gradient, which past a bound points back inside). A gradient
# step subtracts the gradient: a negative value raises the pre-activation, a positive one lowers it, and 0 leaves it.

# %%
from shadowrl.networks import InvertingLinear  # noqa: E402

for name, layer in (("tanh", th.tanh), ("inverting_linear", InvertingLinear((2,)))):
    x = th.tensor([[0.0, 0.0, 0.5], [0.0, 0.0, 12.0]], requires_grad=True)
    (-layer(x)[:, 2].sum()).backward()           # minimising -decision: the gradient says which way it moves
    print(f"{name:17s} d loss / d pre-activation at 0.5 and 12: {x.grad[:, 2].numpy().round(4)}")

# %% [markdown]
# ## 3. The training env
# `make_shadow_env` wraps any Gymnasium env: a **baseline prefix** of random length $t_{train} \sim U\{0..h\}$ runs
# the baseline first (so episodes start where the baseline takes the system), then the switch. For the Q switch
# the decision lives in the algorithm (`ShadowDDPG`); for the agent switch a wrapper adds the decision action.

# %%
t_train = TTrain("uniform", 0, prefix_high) if prefix_high > 0 else TTrain("none")
if switch == "residual":  # exercise 11: a peer, not shadow mode; the agent's action is a correction added to a^b
    from shadowrl import BaselinePrefix
    from shadowrl.peers import ResidualWrapper, residual_policy, zero_residual

    train_env = ResidualWrapper(BaselinePrefix(gym.make(shadowrl.ENV_ID, epsilon=0.2), go_to_goal, t_train), go_to_goal)
elif switch == "jsrl":  # exercise 12: a peer; the same prefix, but its steps are stored, and the agent alone is deployed
    from shadowrl import BaselinePrefix
    from shadowrl.peers import JumpStartDDPG

    train_env = BaselinePrefix(gym.make(shadowrl.ENV_ID, epsilon=0.2), go_to_goal, t_train, record=True)
else:
    # eta and lam configure the agent switch only; the Q switch's env is the prefix alone
    agent_options = {"eta": eta, "lam": lam} if switch == "agent" else {}
    train_env = make_shadow_env(gym.make(shadowrl.ENV_ID, epsilon=0.2), go_to_goal, switch=switch, t_train=t_train, **agent_options)
print(train_env)

# %% [markdown]
# ## 4. Train live
# Every 1,000 steps the log prints the agent's share of the last 1,000 steps and the cumulative **regret**: what the
# system lost against the baseline alone on the same scenarios (negative: the agent already earns more).

# %%
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402

from shadowrl.callbacks import TrainingEpisodeLogger  # noqa: E402


class Watch(BaseCallback):
    """Prints who acted recently and the regret so far, every ``every`` steps."""

    def __init__(self, regret_logger, every=1000):
        super().__init__()
        self.regret_logger, self.every, self.agent_steps = regret_logger, every, 0

    def _on_step(self):
        acted = self.locals["infos"][0].get("agent_acted")
        if acted is None:  # the Q switch decides inside the algorithm; jump-start RL has no switch: the agent acts
            acted = bool(self.model.last_agent_acted[0]) if hasattr(self.model, "last_agent_acted") else True
        self.agent_steps += int(acted)
        if self.num_timesteps % self.every == 0:
            print(f"step {self.num_timesteps:6d}: agent share {self.agent_steps / self.every:.2f}, "
                  f"cumulative regret {self.regret_logger.cumulative_regret:9.1f} after {self.regret_logger.episodes} episodes")
            self.agent_steps = 0
        return True


from stable_baselines3.common.noise import NormalActionNoise  # noqa: E402

# SB3's DDPG and TD3 explore only if given noise: Gaussian noise of std 0.1 on every action entry (the decision too),
# as in the shipped runs
n_actions = train_env.action_space.shape[0]
common = {"seed": seed, "device": "cpu", "learning_starts": 500, "batch_size": 128, "buffer_size": max(train_steps, 1000),
          "action_noise": NormalActionNoise(np.zeros(n_actions), np.full(n_actions, 0.1))}
if switch == "q":  # the library's default rule, as in section 2
    model = ShadowDDPG("MlpPolicy", train_env, baseline=go_to_goal, q_margin=q_margin, gate=gate, policy_kwargs={"net_arch": net_arch}, **common)
elif switch == "residual":
    model = DDPG("MlpPolicy", train_env, policy_kwargs={"net_arch": net_arch}, **common)
    zero_residual(model)  # the last actor layer at zero: before any update the system runs the baseline exactly
elif switch == "jsrl":  # JumpStartDDPG adds the guide's (the baseline's) prefix steps to the replay buffer
    model = JumpStartDDPG("MlpPolicy", train_env, policy_kwargs={"net_arch": net_arch}, **common)
else:
    # the paper's reading, with the fixes as arguments: agent_critics = 2, two critics and the minimum in the target
    # (exercise 7); decision_gradient, the decision entry's final layer without tanh (exercise 8); agent_algo = "td3" (10)
    algo = {"ddpg": AgentDecisionDDPG, "td3": AgentDecisionTD3}[agent_algo]
    model = algo("MlpPolicy", train_env, preset="paper", decision_gradient=decision_gradient, gate=gate,
                 policy_kwargs={"net_arch": net_arch, "n_critics": agent_critics}, **common)
regret = TrainingEpisodeLogger(lambda: gym.make(shadowrl.ENV_ID, epsilon=0.2), go_to_goal, train_log)
model.learn(train_steps, callback=[regret, Watch(regret, every=min(1000, train_steps))], progress_bar=True);

# %% [markdown]
# ## 5. Deploy: the combined policy on the scenario where the baseline got stuck
# `CombinedPolicy` is $\pi^c$: the trained agent, the baseline and the switch, deterministic. After the default
# 10,000 steps the agent may not have learned this scenario yet; exercise 6 trains longer.

# %%
if switch == "residual":  # what residual RL deploys: clip(a^b + a^r) at every step, no switch
    deployed, name = residual_policy(model, go_to_goal, env.action_space.low, env.action_space.high), "residual RL"
elif switch == "jsrl":  # what jump-start RL deploys: the agent alone, from the first step (guide horizon 0)
    def deployed(obs):
        return np.clip(model.predict(obs, deterministic=True)[0], -1, 1), np.ones(len(obs), dtype=bool)

    name = "jump-start RL"
elif gate is not None:  # what the gate has earned: its promoted snapshot, or π^b until one is promoted
    deployed, name = model.combined, "pi^c (gated)"
else:
    deployed, name = CombinedPolicy(model, baseline=go_to_goal, switch=switch, eta=eta).predict, "pi^c"
obs, _ = env.reset(options=stuck)
path, acted = [obs[:2].copy()], []
for t in range(100):
    action, agent_acted = deployed(obs[None])
    obs, reward, terminated, truncated, info = env.step(action[0].astype(np.float32))
    path.append(obs[:2].copy())
    acted.append(bool(agent_acted[0]))
    if terminated or truncated:
        break
print(f"{name}: goal reached = {info['is_goal_reached']}, agent acted in {np.mean(acted):.0%} of {len(acted)} steps")
draw(stuck, path, acted, title=f"{name} after {train_steps:,} steps" + (f" ({switch} switch)" if switch in ("q", "agent") else ""));

# %% [markdown]
# ## Exercises
# Predict first, then change the parameter cell, run all cells, and check.
#
# 1. **A margin for the Q switch.** Set `q_margin = 20`. *Predict:* who acts more often? *Look at:* the agent share
#    in the training log, and the colours of the deployed path. (The margin gives ties to the baseline.)
#
#    <details><summary>What to expect</summary>With a margin of 20 the agent must beat π^b by 20 in return units, about a tenth of an episode's return here, so ties and small gains go to the baseline: the agent share falls, and the deployed path is mostly blue. A margin trades the agent's gains for the baseline's safety; on the lunar lander a margin of 5 % of π^b's return did no harm only because it handed over almost nothing (REPRODUCTION.md's lunar-lander study).</details>
# 2. **Switch off the prefix.** Set `prefix_high = 0`. *Predict:* does the regret grow faster or slower early on?
#    *Look at:* the cumulative regret in the log over the first few thousand steps.
#
#    <details><summary>What to expect</summary>Without a prefix every episode starts where the scenario starts, and the untrained agent acts from step 0 on the Q switch's near-ties, so the regret grows faster early on. With the prefix the baseline has already moved the point before the switch decides.</details>
# 3. **Control authority by agent.** Set `switch = "agent"`. *Predict:* does $a_{decision}$ leave its starting side
#    of $\eta$? *Look at:* the agent share in the log: a share stuck at 0.00 or 1.00 is the frozen decision the
#    shipped results show (`notebooks/09_agent_decision_screening`).
#
#    <details><summary>What to expect</summary>At this budget the decision usually leaves its side of η only briefly or not at all: a share stuck at 0.00 (π^c is π^b) or 1.00 (the agent took over) is the frozen decision, which the shipped runs of the paper's reading show in most seeds.</details>
# 4. **The pull towards the baseline.** With `switch = "agent"`, set `lam = 2`. *Predict:* the agent's action moves
#    towards $a^b$. *Look at:* the penalty in section 2 and the deployed path.
#
#    <details><summary>What to expect</summary>The penalty pulls the agent's action towards a^b, so the printed penalty is the price of a large difference, and the deployed path moves more like the baseline's; on the shipped runs λ did not unfreeze the paper's tanh decision.</details>
# 5. **The threshold.** With `switch = "agent"`, set `eta = 0.9`. *Predict:* the baseline acts more. *Look at:* the
#    agent share, and which side of $\eta$ the untrained $a_{decision}$ starts on in section 2.
#
#    <details><summary>What to expect</summary>With η = 0.9 the decision must be near 1 for the agent to act, so the baseline acts more; whether the untrained decision starts above or below η (section 2) decides much of the early share.</details>
# 6. **Train longer.** Set `train_steps = 30_000` (about three times as long). *Predict:* does the deployed $\pi^c$
#    now get around the wall? *Look at:* the regret in the log (negative: the system already earns more than with
#    the baseline alone) and the colours of the deployed path.
#
#    <details><summary>What to expect</summary>Once the Q switch has learned the scenario, the agent acts in the stuck part of the path (orange) and the baseline elsewhere, and the regret turns negative. Whether 30,000 steps are enough depends on the seed (the shipped runs beat π^b in every seed at 10⁵ steps), so try two seeds before you trust the difference.</details>
# 7. **Two critics for the agent switch.** With `switch = "agent"`, set `agent_critics = 2`: DDPG with two critics
#    and the smaller of their two values in the target. *Predict:* the decision entry is chosen by maximising the
#    same critic that values it, so a single critic overrates the agent's own action; does the agent take over
#    less often now? *Look at:* the agent share in the log, and compare with exercise 3. (In the screen of
#    `notebooks/09_agent_decision_screening`, this change alone was the first variant to qualify.)
#
#    <details><summary>What to expect</summary>Two critics and their minimum lower the over-rating of the agent's own action, so the agent takes over less; in the shipped screen this change alone was the first to qualify.</details>
# 8. **A decision that cannot saturate.** With `switch = "agent"`, set `decision_gradient = "inverting_linear"`.
#    *Predict:* from the gradient printed in section 2, can the decision still freeze at one side? *Look at:* the
#    agent share in the log: does it stay between 0 and 1, and move? Compare with exercise 3. (The decision probe
#    in notebook 09 shows the same thing over training, run by run.)
#
#    <details><summary>What to expect</summary>No: the inverted gradient points back inside the bounds, so the decision cannot saturate; the share stays between 0 and 1 and moves over training.</details>
# 9. **Both fixes together.** With `switch = "agent"`, set `agent_critics = 2` and
#    `decision_gradient = "inverting_linear"`. *Predict:* exercise 7 attacks the critic's bias towards the agent's
#    own action, exercise 8 the saturated decision; which failure of exercise 3 does each remove? *Look at:* the
#    agent share in the log, and the deployed path. (This is the variant `twin_min_invert_linear`, one of the two the
#    screen in notebook 09 chose for confirmation on held-out seeds.)
#
#    <details><summary>What to expect</summary>Exercise 7 removes the critic's bias towards the agent's own action, exercise 8 the saturated decision; together they are `twin_min_invert_linear`, the library's default (`AgentDecisionDDPG()` with no preset), confirmed on held-out seeds.</details>
# 10. **The rest of TD3.** Set `agent_algo = "td3"` with `agent_critics = 2` and `decision_gradient = "inverting_linear"`.
#    TD3 adds two things to exercise 9: noise on the target action and an actor updated every second step.
#    *Predict:* does the agent share settle sooner, or later? *Look at:* the agent share in the log against exercise 9.
#    (This is `td3_invert_linear`, the screen's first choice; notebook 09 shows it on held-out seeds.)
#
#    <details><summary>What to expect</summary>Compare the two logs; at this budget one seed shows little, so run both twice. `td3_invert_linear` was the screen's first choice and beat π^b on every held-out seed, as did exercise 9's form.</details>
# 11. **A peer: residual RL.** Set `switch = "residual"`. This is not shadow mode: there is no switch, the agent
#    learns a correction $a^r$ and the system runs $\mathrm{clip}(a^b + a^r)$ at every step (Johannink et al.
#    2019). The correction starts at zero, so the untrained agent runs the baseline exactly. *Predict:* does the
#    regret early in training stay near 0, as with the Q switch? On the stuck scenario, $a^b$ points straight into
#    the wall: can a learned correction get around it in this budget? *Look at:* the regret in the log and the
#    deployed path, against the Q switch's. (Notebook 10 sets the shipped residual runs beside shadow mode.)
#
#    <details><summary>What to expect</summary>The correction starts at zero, so early regret stays near 0 as with the Q switch; a^b points into the wall on the stuck scenario, and at this budget the correction rarely gets around it (the shipped residual runs do not on the sparse task).</details>
# 12. **A peer: jump-start RL.** Set `switch = "jsrl"` (Uchendu et al. 2023, with the random horizon). The same
#    baseline prefix as shadow mode, $h \sim U\{0..\text{prefix\_high}\}$, but two things differ: the baseline's
#    prefix steps go into the replay buffer, and what is deployed is the agent alone, with no baseline and no
#    switch. *Predict:* during training the agent acts after the prefix in every episode; is the regret in the log
#    closer to exercise 11's or to the Q switch's? Does the agent alone get around the wall? *Look at:* the regret
#    and the deployed path (all orange: the agent acts at every step).
#
#    <details><summary>What to expect</summary>The agent acts after the prefix in every episode and is deployed alone, so its regret is closer to plain RL's than to the Q switch's, and at this budget the agent alone rarely gets around the wall.</details>
# 13. **Control earned, not granted.** Set `gate = "episode"`, the library's default (`shadowrl.shadow.earned`): at
#    each episode's start a gate decides who flies all of it, from the returns actually flown, and π^c may fly only
#    while its losses against π^b stay within 2 % of π^b's value. *Predict:* in 10,000 steps, does the agent fly at
#    all? What does the deployed path look like? *Look at:* the agent share in the training log, `model.gate.summary()`,
#    and the deployed path. Then set `train_steps = 60_000` and look again.
#
#    <details><summary>What to expect</summary>On this task π^b's returns straddle zero, so 2 % of its value is almost nothing to spend: the gate keeps π^b flying, the agent share stays 0 and π^c deploys as π^b. Safe by construction, and the price of a budget relative to π^b's return (docs/using.md, "Control earned from returns actually flown").</details>
