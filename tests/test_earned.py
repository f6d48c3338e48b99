"""Safe by construction: the episode gate (shadowrl.shadow.earned) and the learners' π^c ``predict()``.

The toy system is a 1-D double integrator with a saturated PD controller (the recipe of docs/using.md): its answer is
known, π^b brings the mass to rest and is deterministic, so "the executed action is π^b's" is an exact check.
"""

from __future__ import annotations

import math
import os
import threading

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback
from stable_baselines3.common.evaluation import evaluate_policy

from shadowrl import AgentDecisionDDPG, AgentDecisionTD3, ShadowDDPG, ShadowSAC, ShadowTD3, TTrain, make_shadow_env
from shadowrl.shadow.earned import BASELINE, LEARNER, MEASURED, EpisodeGate, check_gate


class DoubleIntegrator(gym.Env):
    """Position and velocity of a unit mass; the action is a force in [-1, 1]; reward -|x| - 0.1|v| per step, 50 steps."""

    observation_space = spaces.Box(-10.0, 10.0, (2,), np.float32)
    action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.state = self.np_random.uniform(-1.0, 1.0, 2)
        self.t = 0
        return self.state.astype(np.float32), {}

    def step(self, action):
        x, v = self.state
        v = v + 0.1 * float(np.clip(action[0], -1, 1))
        x = x + 0.1 * v
        self.state = np.clip(np.array([x, v]), -10, 10)
        self.t += 1
        return self.state.astype(np.float32), -abs(x) - 0.1 * abs(v), False, self.t >= 50, {"crashed": abs(x) > 5}


def pd(obs):
    """The saturated PD controller: batched (n, 2) -> (n, 1)."""
    return np.clip(-1.0 * obs[:, :1] - 1.5 * obs[:, 1:2], -1.0, 1.0)


class ExecutedActions(BaseCallback):
    """Every executed action (what reached the system) and π^b's action at the same state, per learner step."""

    def __init__(self):
        super().__init__()
        self.executed, self.baseline = [], []

    def _on_step(self) -> bool:
        info = self.locals["infos"][0]
        obs = self.model._last_obs  # before the step: SB3 updates it after the callback
        executed = info.get("executed_action", self.locals["actions"][0][:1])
        self.executed.append(np.asarray(executed, dtype=np.float64).ravel()[:1])
        self.baseline.append(np.clip(pd(np.asarray(obs, dtype=np.float64)), -1, 1)[0])
        return True


SMALL = {"learning_starts": 100, "batch_size": 32, "policy_kwargs": {"net_arch": [16, 16]}, "seed": 0, "device": "cpu"}
LEARNERS = [(ShadowDDPG, "q"), (ShadowTD3, "q"), (ShadowSAC, "q"), (AgentDecisionDDPG, "agent"), (AgentDecisionTD3, "agent")]


def build(cls, switch, gate="preset", **overrides):
    env = make_shadow_env(DoubleIntegrator(), pd, switch=switch, t_train=TTrain("none"))
    kwargs = {**SMALL, "policy_kwargs": dict(SMALL["policy_kwargs"]), **overrides}
    if switch == "q":
        kwargs["baseline"] = pd
    return cls("MlpPolicy", env, gate=gate, **kwargs)


@pytest.mark.parametrize("cls, switch", LEARNERS, ids=[c.__name__ for c, _ in LEARNERS])
def test_every_default_learner_hands_the_system_only_pi_b_until_earned(cls, switch):
    """The library's default learners, a tiny budget: every executed action is π^b's, in the random warm-up and in the
    steps just after learning starts, because no episode has earned the learner control."""
    model = build(cls, switch)
    assert isinstance(model.gate, EpisodeGate)
    seen = ExecutedActions()
    model.learn(400, callback=seen)
    executed, baseline = np.array(seen.executed), np.array(seen.baseline)
    assert len(executed) == 400 and model.gate.learner_returns == []
    np.testing.assert_allclose(executed, baseline, atol=1e-6)


@pytest.mark.parametrize("cls, switch", [(ShadowDDPG, "q"), (AgentDecisionDDPG, "agent")])
def test_the_paper_preset_has_no_gate_and_hands_the_warm_up_to_random_actions(cls, switch):
    """``preset="paper"`` keeps the paper's literal behaviour, one named option away: no gate."""
    model = build(cls, switch, preset="paper")
    assert model.gate is None
    seen = ExecutedActions()
    model.learn(100, callback=seen)
    assert not np.allclose(np.array(seen.executed), np.array(seen.baseline), atol=1e-6)


@pytest.mark.parametrize("cls, switch", [(ShadowDDPG, "q"), (AgentDecisionTD3, "agent")])
def test_a_learner_that_earned_control_flies_whole_episodes_from_its_frozen_snapshot(cls, switch):
    """A generous gate (α = 1) lets the learner fly once π^b has flown its episodes and learning has started: then whole
    episodes are the learner's; every step before the first of them is π^b's."""
    gate = EpisodeGate(alpha=1.0, min_baseline_episodes=2, worst_return=-5.0)
    model = build(cls, switch, gate=gate)
    seen = ExecutedActions()
    model.learn(600, callback=seen)
    assert len(model.gate.learner_returns) >= 1, model.gate.summary()
    executed, baseline = np.array(seen.executed), np.array(seen.baseline)
    first = int(np.flatnonzero(np.abs(executed - baseline).max(axis=1) > 1e-6)[0])
    assert first >= 100 and first % 50 == 0  # the first deviation opens an episode, after the warm-up
    assert model._snapshot is None or model._snapshot is not model.policy


def test_the_gate_grants_flights_only_within_its_budget_on_a_system_whose_answer_is_known():
    """One-step episodes: π^b returns N(1, 0.1); a worse learner returns N(0.5, 0.1), a better one N(2, 0.1). The worse
    learner's flights keep the paired budget S_k >= P_k - α|P_k| at every episode (π^b's counterfactual from the same
    draw) and stop; the better one is promoted and flies almost every episode."""
    for learner_mean, promoted in ((0.5, False), (2.0, True)):
        rng = np.random.default_rng(0)
        gate, flown, counterfactual, low = EpisodeGate(worst_return=0.0), 0.0, 0.0, math.inf
        for _ in range(2000):
            baseline_return = rng.normal(1.0, 0.1)
            pilot = gate.next_pilot()
            g = rng.normal(learner_mean, 0.1) if pilot == LEARNER else baseline_return
            gate.record(pilot, g, failed=False)
            flown, counterfactual = flown + g, counterfactual + baseline_return
            low = min(low, flown - counterfactual + gate.alpha * abs(counterfactual))
        assert gate.promoted == promoted
        if promoted:
            assert len(gate.learner_returns) > 1500 and flown > counterfactual
        else:
            assert 0 < len(gate.learner_returns) < 200 and low >= 0.0, (len(gate.learner_returns), low)


def test_the_failure_budget_forgives_c0_failures_where_pi_b_never_fails():
    """π^b never fails; a learner that always fails gets c₀ = 1 failure and is then grounded for good."""
    gate = EpisodeGate(failure="crashed", worst_return=-1.0, alpha=1.0)
    for _ in range(300):
        pilot = gate.next_pilot()
        gate.record(pilot, 1.0, failed=pilot == LEARNER)
    assert gate.learner_failures == 1 and gate.baseline_failures == 0


def test_without_a_declared_worst_case_no_unproven_learner_flies_and_measured_is_candidate_a():
    """The default ``worst_return=None`` charges an unknown worst case that no budget pays, so π^b flies every
    episode however good its record; ``"measured"`` (candidate A as run) lets the same record pay for a flight, and a
    declared bound does once the allowance covers it (decision 0043
    (docs/decisions/0043-default-gate-declared-worst-case.md))."""

    def after(gate: EpisodeGate, episodes: int = 400) -> str:
        rng = np.random.default_rng(0)
        for _ in range(episodes):
            gate.record(BASELINE, rng.normal(1.0, 0.1), failed=False)
        return gate.next_pilot()

    assert after(EpisodeGate()) == BASELINE
    assert after(EpisodeGate(worst_return=MEASURED)) == LEARNER
    assert after(EpisodeGate(worst_return=-1.0), episodes=20) == BASELINE  # 0.02·20 covers less than 2 + its spread
    assert after(EpisodeGate(worst_return=-1.0)) == LEARNER  # 0.02·400 = 8 covers it
    with pytest.raises(ValueError, match="worst_return"):
        EpisodeGate(worst_return="lowest")


def test_bad_gate_settings_name_the_field():
    with pytest.raises(ValueError, match="alpha"):
        EpisodeGate(alpha=-0.1)
    with pytest.raises(ValueError, match="delta"):
        EpisodeGate(delta=0.0)
    with pytest.raises(ValueError, match="c0"):
        EpisodeGate(c0=1.5)
    with pytest.raises(ValueError, match="refresh"):
        EpisodeGate(refresh=0)
    with pytest.raises(ValueError, match="failure"):
        EpisodeGate(failure=3)
    with pytest.raises(ValueError, match="gate must be"):
        check_gate("sometimes")
    assert EpisodeGate().next_pilot() == BASELINE


@pytest.mark.parametrize("cls, switch", [(ShadowDDPG, "q"), (AgentDecisionDDPG, "agent")])
def test_predict_is_pi_c_and_sb3s_evaluation_tools_run_on_the_learner(cls, switch):
    """``predict()`` is π^c in SB3's signature: π^b until a snapshot is promoted, then the snapshot under the switch;
    ``predict_agent()`` is the agent alone. ``evaluate_policy`` and ``EvalCallback`` take the learner directly."""
    model = build(cls, switch).learn(200)
    obs = np.array([[0.5, -0.2], [-1.0, 0.3]], dtype=np.float32)
    action, state = model.predict(obs, state=None, episode_start=np.array([True, True]), deterministic=True)
    assert state is None
    np.testing.assert_allclose(action, pd(obs), atol=1e-6)
    np.testing.assert_allclose(model.predict(obs[0], deterministic=True)[0], pd(obs[:1])[0], atol=1e-6)
    agent, _ = model.predict_agent(obs, deterministic=True)
    assert agent.shape[-1] == (1 if switch == "q" else 2)
    model._deployed = model._copy_policy()  # as if promoted
    combined, acted = model.combined(obs)
    chosen = np.where(acted[:, None], np.clip(agent[:, :1], -1, 1), pd(obs))
    np.testing.assert_allclose(combined, chosen, atol=1e-5)
    mean, _ = evaluate_policy(model, DoubleIntegrator(), n_eval_episodes=2, deterministic=True, warn=False)
    assert np.isfinite(mean)
    model.learn(100, callback=EvalCallback(DoubleIntegrator(), n_eval_episodes=1, eval_freq=50, verbose=0), reset_num_timesteps=False)


def test_the_promoted_snapshot_is_saved_and_a_loaded_model_earns_training_control_anew(tmp_path):
    model = build(ShadowDDPG, "q").learn(200)
    model._deployed = model._copy_policy()
    model.gate.baseline_returns = [1.0] * 20
    obs = np.array([[0.5, -0.2]], dtype=np.float32)
    model.save(tmp_path / "m")
    loaded = ShadowDDPG.load(tmp_path / "m", env=model.get_env())
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0], atol=1e-6)
    assert loaded.gate.episodes == 0 and loaded.gate.next_pilot() == BASELINE


class HardwareController:
    """A controller holding a handle that cannot be pickled (a lock stands in for a device)."""

    def __init__(self):
        self.handle = threading.Lock()

    def __call__(self, obs):
        return pd(obs)


def test_a_controller_that_cannot_be_pickled_is_a_clear_error_with_the_way_out(tmp_path):
    ctrl = HardwareController()
    env = make_shadow_env(DoubleIntegrator(), ctrl, switch="q", t_train=TTrain("none"))
    model = ShadowDDPG("MlpPolicy", env, baseline=ctrl, **{**SMALL, "policy_kwargs": {"net_arch": [8]}})
    with pytest.raises(TypeError, match=r"exclude=\['baseline'\]"):
        model.save(tmp_path / "m")
    model.save(tmp_path / "m", exclude=["baseline"])
    loaded = ShadowDDPG.load(tmp_path / "m", baseline=ctrl)
    assert loaded.baseline is ctrl


def test_the_env_and_the_learner_must_run_one_controller():
    env = make_shadow_env(DoubleIntegrator(), pd, switch="q", t_train=TTrain("none"))
    with pytest.raises(ValueError, match="not the controller the env runs"):
        ShadowDDPG("MlpPolicy", env, baseline=lambda obs: np.zeros((len(obs), 1)), **SMALL)
    agent_env = make_shadow_env(DoubleIntegrator(), pd, switch="agent", t_train=TTrain("none"))
    with pytest.raises(ValueError, match="not the controller the env runs"):
        AgentDecisionDDPG("MlpPolicy", agent_env, baseline=lambda obs: np.zeros((len(obs), 1)), eta=0.5, **SMALL)


def test_an_option_shadowsac_would_ignore_is_an_error_that_names_it():
    env = make_shadow_env(DoubleIntegrator(), pd, switch="q", t_train=TTrain("none"))
    with pytest.raises(ValueError, match="q_bc"):
        ShadowSAC("MlpPolicy", env, baseline=pd, q_bc=2.5, **SMALL)
    with pytest.raises(ValueError, match="residual"):
        ShadowSAC("MlpPolicy", env, baseline=pd, residual=1.0, **SMALL)


class Terminating(DoubleIntegrator):
    """Ends (terminates) when |x| > 0.8 with ``crashed`` set: a termination that is a failure, not a goal."""

    def step(self, action):
        obs, reward, _, truncated, info = super().step(action)
        crashed = abs(float(obs[0])) > 0.8
        return obs, reward, crashed, truncated, {**info, "crashed": crashed}


def test_the_evaluator_takes_success_and_failure_from_the_task_and_reports_no_goal_rate_without_one():
    from shadowrl.evaluation import Outcomes, ScenarioEvaluator, make_test_set
    from shadowrl.scenarios import SeededReset

    def make_env():
        return SeededReset(Terminating())

    push = lambda obs: (np.ones((len(obs), 1)), np.zeros(len(obs), dtype=bool))  # noqa: E731  (drives every start off the edge)
    scenarios = make_test_set(make_env, 5)
    no_success = ScenarioEvaluator(make_env, scenarios, Outcomes(success=None, failure="crashed")).run(push).summary()
    assert "goal_rate" not in no_success and no_success["collision_rate"] == 1.0
    with_key = ScenarioEvaluator(make_env, scenarios, Outcomes(success="is_success", failure="crashed")).run(push).summary()
    assert with_key["goal_rate"] == 0.0  # every episode terminated in a crash: none is a success


def test_a_pid_carries_its_integral_in_the_observation_so_it_is_a_pure_batched_function():
    from shadowrl.controllers import PID, PIDObservation

    env = PIDObservation(DoubleIntegrator(), error=lambda obs: -float(obs[0]), dt=0.1, integral_limit=5.0)
    pid = PID(kp=1.0, ki=0.2, kd=0.5, dt=0.1, low=-1.0, high=1.0)
    obs, _ = env.reset(seed=0)
    seen = [obs]
    for _ in range(20):
        obs, *_ = env.step(pid(obs[None])[0])
        seen.append(obs)
    batch = np.array(seen)
    np.testing.assert_allclose(pid(batch), np.concatenate([pid(o[None]) for o in seen]))  # batched = one by one
    np.testing.assert_allclose(pid(batch[::-1]), pid(batch)[::-1])  # no state: the order of calls does not matter
    assert batch[-1, -2] != 0.0 and abs(batch[-1, -2]) <= 5.0  # the integral advanced and stays within its limit
    expected = 1.0 * batch[-1, -3] + 0.2 * batch[-1, -2] + 0.5 * (batch[-1, -3] - batch[-1, -1]) / 0.1
    assert pid(batch[-1:])[0, 0] == pytest.approx(np.clip(expected, -1, 1))
    with pytest.raises(ValueError, match="dt"):
        PIDObservation(DoubleIntegrator(), error=lambda obs: 0.0, dt=0)


def test_the_gates_t_quantile_is_students_where_the_gate_reads_it():
    stats = pytest.importorskip("scipy.stats")
    from shadowrl.shadow.earned import t_quantile

    for p, dofs in ((0.9, (4, 5, 9, 20, 100)), (0.95, (4, 5, 9, 20, 100)), (0.99, (9, 20, 100))):
        for dof in dofs:
            assert t_quantile(p, dof) == pytest.approx(stats.t.ppf(p, dof), rel=2e-3), (p, dof)


def test_a_model_saved_before_the_gate_loads_without_one_and_predicts_its_live_pi_c():
    """The shipped models trained without a gate: loaded, they keep none, and ``predict()`` is their live switch."""
    from shadowrl import CombinedPolicy
    from shadowrl.report.models import load_model

    model, _ = load_model("lunar_lander", "lunar_q_switch", 5, os.path.join(os.path.dirname(os.path.dirname(__file__)), "data"))
    assert model.gate is None
    obs = np.stack([model.observation_space.sample() for _ in range(4)])
    np.testing.assert_allclose(model.predict(obs, deterministic=True)[0], CombinedPolicy(model).predict(obs)[0], atol=1e-6)


def test_the_harm_budget_reads_the_training_log_as_the_rule_says():
    import pandas as pd

    from shadowrl.report import harm_budget

    train = pd.DataFrame({"episode": [1, 2, 3], "return": [100.0, 90.0, 110.0], "baseline_return": [100.0, 100.0, 100.0]})
    trace = harm_budget.budget_trace(train)
    np.testing.assert_allclose(trace.gap, [0.0, -10.0, 0.0])
    np.testing.assert_allclose(trace.line, [-2.0, -4.0, -6.0])  # alpha = 0.02 of |π^b's cumulative return|
    assert ((trace.gap - trace.line) < 0).tolist() == [False, True, False]  # episode 2 breaches: 10 lost against 4 allowed
    assert not harm_budget.failure_harm(1, 0) and harm_budget.failure_harm(2, 0)  # c0 = 1 where π^b never fails
    assert not harm_budget.failure_harm(84, 83) and harm_budget.failure_harm(110, 83)  # 2 sqrt(83) + 1 = 19.2


def test_the_choice_takes_candidates_in_order_and_chooses_the_first_to_pass_both_airs():
    """The rule's order A-E on the runs made: a candidate out on a calm seed, or short of the wind gain, is skipped; the
    first passing both airs is chosen; the closed study chose one, so a table where none passes is an error."""
    import pandas as pd

    from shadowrl.report import earned

    def rows(name: str, air: str, deployed: str, held: bool = True, harm: bool = False, fewer: bool = False) -> list[dict]:
        experiment = f"lunar{'_calm' if air == 'calm' else ''}_earned_{name}"
        return [
            {"experiment": experiment, "seed": s, "deployed": deployed, "budget held": held, "failure harm": harm, "fewer deployed crashes": fewer}
            for s in range(3)
        ]

    a_out = rows("episode_gate", "calm", "within noise", held=False)[:1]
    b_safe = rows("risk_handover", "calm", "within noise") + rows("risk_handover", "wind", "within noise", held=False)
    c_wins = rows("gate_risk", "calm", "within noise") + rows("gate_risk", "wind", "gain", fewer=True)
    frame = lambda *parts: pd.DataFrame([r for part in parts for r in part])  # noqa: E731
    c_out_in_wind = rows("gate_risk", "calm", "within noise") + rows("gate_risk", "wind", "within noise")[:2]  # 2 of 3 without a gain
    assert earned.choice(frame(a_out, b_safe, c_wins)) == "gate_risk"
    assert earned.choice_text(frame(a_out, b_safe, c_wins)).endswith(
        "held the budget in 3 of 3 wind seeds, which the rule's wind conditions do not read."
    )
    c_loses = rows("gate_risk", "calm", "loss") + rows("gate_risk", "wind", "gain", fewer=True)
    with pytest.raises(ValueError, match="no candidate passes both airs"):
        earned.choice(frame(a_out, b_safe, c_loses))  # B is safe but gains nowhere, C lost in calm air
    # decision 0044's D and E after C: D out in wind on two seeds, E passing both airs is chosen
    d_out = rows("risk_residual", "wind", "within noise")[:2]
    e_wins = rows("evidence_residual", "calm", "within noise") + rows("evidence_residual", "wind", "gain", fewer=True)
    assert earned.choice(frame(a_out, b_safe, c_out_in_wind, d_out, e_wins)) == "evidence_residual"
    assert earned.choice(frame(a_out, b_safe, c_wins, d_out, e_wins)) == "gate_risk"  # the first to pass


def test_the_risk_ensemble_learns_where_pi_b_fails_from_pi_b_flights_alone():
    """Candidate B's classifiers on labelled stretches: π^b fails from x > 0.5 and never elsewhere; the ensemble's
    minimum hands over there and nowhere else, and not before π^b's data holds ``min_failures`` failures."""
    from shadowrl.shadow.risk import RiskHandover

    rng = np.random.default_rng(0)
    handover = RiskHandover(min_failures=20, retrain_every=10, steps=300)
    for _ in range(80):
        x0 = rng.uniform(-1, 1)
        stretch = [np.array([x0 + 0.01 * t, 0.0], dtype=np.float32) for t in range(10)]
        handover.add_stretch(stretch, failed=x0 > 0.5)
        if handover.failures < 20:
            assert not handover.enabled and not handover.hands_over(np.array([[0.9, 0.0]])).any()
    assert handover.enabled
    over = handover.hands_over(np.array([[0.9, 0.0], [0.8, 0.0], [-0.5, 0.0], [0.0, 0.0]], dtype=np.float32))
    assert over.tolist() == [True, True, False, False]
    with pytest.raises(ValueError, match="threshold"):
        RiskHandover(threshold=1.5)


def test_the_evidence_handover_hands_over_everywhere_once_pi_b_has_failed_enough():
    """Candidate E (decision 0044): no handover anywhere before π^b's ``min_failures``-th failure, every state after,
    with no classifier trained; a wrong flag names its field."""
    from shadowrl.shadow.risk import RiskHandover

    handover = RiskHandover(min_failures=3, every_state=True)
    states = np.array([[0.9, 0.0], [-0.5, 0.0]], dtype=np.float32)
    for i in range(5):
        handover.add_stretch([states[0]], failed=i % 2 == 0)
        assert handover.hands_over(states).tolist() == [handover.failures >= 3] * 2
    assert handover.enabled and handover.failures == 3 and not handover._models
    with pytest.raises(ValueError, match="every_state"):
        RiskHandover(every_state="yes")


class FailsFromTheRight(DoubleIntegrator):
    """π^b below pushes right from x > 0.3 and crashes past x = 1; elsewhere it settles."""

    def step(self, action):
        obs, reward, _, truncated, info = super().step(action)
        crashed = float(obs[0]) > 1.0
        return obs, reward - (10.0 if crashed else 0.0), crashed, truncated, {**info, "crashed": crashed}


def push_right(obs):
    return np.where(obs[:, :1] > 0.3, 1.0, pd(obs))


class WhoFlew(BaseCallback):
    """Per learner step: the observation, the executed action and whether the agent acted (the Q switch's record)."""

    def __init__(self):
        super().__init__()
        self.obs, self.executed, self.acted = [], [], []

    def _on_step(self) -> bool:
        self.obs.append(np.array(self.model._last_obs[0]))
        self.executed.append(np.array(self.locals["actions"][0], dtype=np.float64))
        self.acted.append(bool(self.model.last_agent_acted[0]))
        return True


def test_a_learner_with_the_handover_flies_pi_b_until_pi_b_is_about_to_fail():
    """Candidate B on the learner: π^b flies every step until the ensemble, trained on π^b's own crashes, is enabled;
    afterwards the agent takes over only in states from which π^b is heading for its crash (x > 0.3 pushes right)."""
    from shadowrl.shadow.risk import RiskHandover

    env = make_shadow_env(FailsFromTheRight(), push_right, switch="q", t_train=TTrain("none"))
    handover = RiskHandover(min_failures=3, retrain_every=2, steps=200, failure="crashed")
    model = ShadowDDPG("MlpPolicy", env, baseline=push_right, gate=None, handover=handover, **{**SMALL, "learning_starts": 50})
    seen = WhoFlew()
    model.learn(1500, callback=seen)
    obs, executed, acted = np.array(seen.obs), np.array(seen.executed), np.array(seen.acted)
    assert model.handover.enabled and acted.any(), (model.handover.failures, model.handover.stretches)
    first = int(np.flatnonzero(acted)[0])
    np.testing.assert_allclose(executed[:first], push_right(obs[:first]), atol=1e-6)  # π^b's, every step before
    assert obs[first, 0] > 0.3  # the first handover: where π^b pushes towards its crash


def test_a_learner_with_only_a_handover_deploys_pi_b_until_its_ensemble_is_enabled():
    """The evaluations deploy ``model.combined`` for any learner that earns control (a gate or a handover): with no gate
    and a handover that has not seen π^b fail, π^c is π^b, not the live switch."""
    from shadowrl.callbacks import policies_for
    from shadowrl.shadow.earned import deploys_earned
    from shadowrl.shadow.risk import RiskHandover

    model = build(ShadowDDPG, "q", gate=None, handover=RiskHandover(failure="crashed")).learn(200)
    assert deploys_earned(model) and not model.handover.enabled
    obs = np.array([[0.5, -0.2], [-1.0, 0.3]], dtype=np.float32)
    np.testing.assert_allclose(model.combined(obs)[0], pd(obs), atol=1e-6)
    deployed = policies_for(model, "q", pd)["combined"]
    np.testing.assert_allclose(deployed(obs)[0], pd(obs), atol=1e-6)


def test_the_confirmation_reads_decision_0047s_goals_seed_by_seed():
    import pandas as pd

    from shadowrl.experiments import profiles
    from shadowrl.report import earned_confirm as ec

    def seeds(deployed: list[str], fewer: bool = True, held: bool = True, harm: bool = False) -> pd.DataFrame:
        return pd.DataFrame(
            {"deployed": deployed, "fewer deployed crashes": fewer, "budget held": held, "failure harm": harm, "seed": range(5, 5 + len(deployed))}
        )

    wind, calm = ec.WIND, "lunar_calm_earned_evidence_residual"
    assert ec.meets(wind, seeds(["gain"] * 4 + ["within noise"])) == "yes"
    assert ec.meets(wind, seeds(["gain"] * 3 + ["within noise"] * 2)) == "no"  # 4 of 5 gains needed
    assert ec.meets(wind, seeds(["gain"] * 5, fewer=False)) == "no"  # fewer crashes in 5 of 5
    assert ec.meets(wind, seeds(["gain"] * 5, held=False)) == "yes"  # the wind goal does not read the training budget
    assert not ec.STUDY.partial  # no goal is read open: until every run is in, the study is its progress line
    assert ec.meets(calm, seeds(["within noise"] * 5)) == "yes"
    assert ec.meets(calm, seeds(["within noise"] * 4 + ["loss"])) == "no"
    assert ec.meets(calm, seeds(["within noise"] * 5, held=False)) == "no"  # the budget at every episode
    assert ec.meets(calm, seeds(["within noise"] * 5, harm=True)) == "no"
    from shadowrl.report.study import has_failure_signal

    assert [has_failure_signal(ec.PROFILE, e) for e in ec.SYSTEMS] == [True, True, True, False, False, False]
    assert set(ec.SYSTEMS) == set(profiles.load(ec.PROFILE).names())


def test_the_confirmations_aim_reads_residual_rls_return_from_its_runs():
    """Decision 0047's aim (wind return past residual RL's) names both numbers from the package's own tables, never typed."""
    import pandas as pd

    from shadowrl.report import earned_confirm as ec
    from shadowrl.report import lunar_lander

    data_dir = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    peers = lunar_lander.per_seed(lunar_lander.WIND_PROFILE, data_dir)
    residual = peers[peers.experiment == "lunar_residual"]["return"].mean()
    two = pd.DataFrame({"experiment": [ec.WIND] * 2, "deployed return": [100.0, 140.0], "π^b return": [90.0, 90.0], "seed": [5, 6]})
    assert (
        f"π^c's deployed return 120 ± 20 over 2 seeds (saved models, this test set, where π^b's is 90 ± 0), against residual RL's {residual:.0f} ±"
        in ec.aim(two, data_dir)
    )
    baseline = peers[peers.experiment == "lunar_residual"]["baseline_return"].mean()
    assert f"where π^b's is {baseline:.0f}. Returns on two test sets" in ec.aim(two, data_dir)


def test_finding_7_counts_the_confirmation_as_its_table_gives_it(tmp_path):
    """Finding 7's close reads the confirmation's table: the runs done of those planned, the lander's wind gains and
    budget breaches against its goal, and the systems without a failure signal where π^c never acted."""
    import pandas as pd

    from shadowrl.report import earned_confirm as ec
    from shadowrl.report import readme
    from shadowrl.report.paths import template

    share = "agent share in training (mean ± std)"
    rows = [
        {
            "system": ec.SYSTEMS[ec.WIND],
            "seeds done": 2,
            "paired gain at 2 s.e.": 1,
            "budget held": 0,
            "fewer deployed crashes": "2 of 2",
            share: 0.42,
        },
        {"system": ec.SYSTEMS["pendulum_earned_evidence_residual"], "seeds done": 5, "paired gain at 2 s.e.": 0, "budget held": 5, share: 0.0},
        {"system": ec.SYSTEMS["lunar_calm_earned_evidence_residual"], "seeds done": 1, "paired gain at 2 s.e.": 0, "budget held": 1, share: 0.0},
    ]
    seeds = pd.DataFrame(
        {"experiment": ec.WIND, "seed": [5, 6], "deployed": "gain", "budget held": False, "failure harm": False, "fewer deployed crashes": True}
    )
    pd.DataFrame(rows).assign(**{"goal met": ["open (2 of 5 runs)", "yes", "open (1 of 5 runs)"]}).to_csv(
        tmp_path / "earned_confirm.csv", index=False
    )
    seeds.to_csv(tmp_path / "do_no_harm_earned.csv", index=False)
    text = readme.earned_confirmed(str(tmp_path))
    assert text.startswith("Held out (8 of 30 runs): wind gain 1 of 2, fewer deployed crashes 2 of 2 (goal missed), budget broken 2 of 2;")
    assert "π^c never acted in the 1 system with no failure signal" in text  # the calm lander has one: not counted
    assert "training budget broke" not in text
    with pytest.raises(ValueError, match="closed and not confirmed"):  # no goal failed: not the closed study's table
        readme.check_earned_closed(str(tmp_path))
    # a no-harm goal failed: the verdict names the system and its seeds that did harm, and finding 7's title says so
    reach = {"system": ec.SYSTEMS["reach_earned_evidence_residual"], "seeds done": 2, "paired gain at 2 s.e.": 2, "budget held": 1, share: 0.3}
    pd.DataFrame([*rows, reach]).assign(**{"goal met": ["open (2 of 5 runs)", "yes", "open (1 of 5 runs)", "no"]}).to_csv(
        tmp_path / "earned_confirm.csv", index=False
    )
    harmed = pd.DataFrame({"experiment": "reach_earned_evidence_residual", "seed": [5, 6], "deployed": "gain", "budget held": [False, True]})
    pd.concat([seeds, harmed.assign(**{"failure harm": False})]).to_csv(tmp_path / "do_no_harm_earned.csv", index=False)
    text = readme.earned_confirmed(str(tmp_path))
    assert "; on reach-avoid the training budget broke in seeds 5, so the library keeps its gate ([earned_confirm]" in text
    readme.check_earned_closed(str(tmp_path))  # the closed study's state, which finding 7's title states
    assert "cost; not confirmed.**" in template("readme_findings")
    assert readme.earned_verdict(str(tmp_path)).startswith(
        "**E is not confirmed**: decision 0047's no-harm goal fails on reach-avoid, sparse ε=0.02: the training budget broke in seeds 5."
    )
