"""Gymnasium's lunar lander, unchanged, as a task: its options, its pilot, its outcomes, and a tiny run."""

import json
import os
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

from shadowrl.columns import worse_than_baseline
from shadowrl.evaluation import ScenarioEvaluator, make_test_set
from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.settings import QSwitchSettings, SB3Settings
from shadowrl.shadow.combined import baseline_policy
from shadowrl.tasks import lunar_lander

pytest.importorskip("Box2D")


def test_options_outside_gymnasiums_documented_ranges_name_the_field():
    with pytest.raises(ValueError, match=r"task_options of task 'lunar_lander': option 'wind_power' must be a number in \[0, 20\]"):
        ExperimentConfig(name="x", task="lunar_lander", task_options={"wind_power": 25.0})
    with pytest.raises(ValueError, match="option 'gravity'"):
        ExperimentConfig(name="x", task="lunar_lander", task_options={"gravity": 0.0})
    with pytest.raises(ValueError, match="has no option"):
        ExperimentConfig(name="x", task="lunar_lander", task_options={"wind": 1.0})
    calm = ExperimentConfig(name="x", task="lunar_lander", task_options={"enable_wind": False})
    assert calm.task_options == {**lunar_lander.OPTIONS, "enable_wind": False}


def test_the_pilot_is_gymnasiums_heuristic_unchanged():
    from gymnasium.envs.box2d.lunar_lander import heuristic

    env = gym.make(lunar_lander.ENV_ID, enable_wind=True, wind_power=20.0, turbulence_power=2.0)
    pilot = lunar_lander.HeuristicPilot()
    obs, _ = env.reset(seed=10_000)
    for _ in range(50):
        ours = pilot(obs[None])[0]
        np.testing.assert_array_equal(ours, heuristic(env.unwrapped, obs))
        obs, *_ = env.step(ours.astype(np.float32))


def test_the_batched_pilot_is_gymnasiums_heuristic_row_for_row():
    """On observations of wind episodes (flown by the pilot with random actions mixed in, so legs touch and lift
    off) and on random ones, the batched pilot and Gymnasium's heuristic give the same actions, bit for bit."""
    from gymnasium.envs.box2d.lunar_lander import heuristic

    env = gym.make(lunar_lander.ENV_ID, enable_wind=True, wind_power=20.0, turbulence_power=2.0)
    rng, seen = np.random.default_rng(0), []
    for seed in range(6):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            seen.append(obs)
            action = heuristic(env.unwrapped, obs) if rng.random() < 0.7 else env.action_space.sample()
            obs, _, terminated, truncated, _ = env.step(np.asarray(action, dtype=np.float32))
            done = terminated or truncated
    random = rng.normal(size=(2000, 8)).astype(np.float32)
    random[:, 6:] = rng.integers(0, 2, (2000, 2))
    obs = np.concatenate([np.array(seen), random])
    assert ((obs[:, 6] != 0) | (obs[:, 7] != 0)).sum() > 100 and (np.abs(obs[:, 0] * 0.5 + obs[:, 2]) > 0.4).sum() > 100
    one_by_one = lunar_lander.HeuristicPilot(batched=False)(obs)
    np.testing.assert_array_equal(lunar_lander.HeuristicPilot()(obs), one_by_one)
    np.testing.assert_array_equal(one_by_one, np.stack([heuristic(env.unwrapped, row) for row in obs]))


def test_outcomes_come_from_the_envs_own_terminal_signals():
    options = lunar_lander.TASK.options({})
    make_env = lunar_lander.TASK.env_factory(options)
    pilot = lunar_lander.TASK.baseline(options)
    seen = set()
    for seed in range(10_000, 10_008):
        env = make_env()
        obs, _ = env.reset(seed=seed)
        done, reward, info = False, 0.0, {}
        while not done:
            obs, reward, terminated, truncated, info = env.step(pilot(obs[None])[0].astype(np.float32))
            done = terminated or truncated
        seen.add(info["outcome"])
        if info["outcome"] == "crashed":
            assert reward == -100 and info["crashed"] and not info["is_success"]
        elif info["outcome"] == "landed":
            assert reward == 100 and info["is_success"] and not info["crashed"]  # the terminal reward replaces the shaping
        else:
            assert truncated and not info["is_success"] and not info["crashed"]
    assert {"crashed", "landed"} <= seen  # in wind the pilot does both within these 8 episodes


class _EndsAtOnce(gym.Env):
    """A lander stand-in whose first step ends the episode in a given state of Gymnasium's two terminal tests."""

    observation_space = gym.spaces.Box(-np.inf, np.inf, (8,), np.float32)
    action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

    def __init__(self, game_over: bool, awake: bool, x: float = 0.0) -> None:
        self.game_over, self.lander, self.x = game_over, SimpleNamespace(awake=awake), x

    def reset(self, *, seed=None, options=None):
        return np.zeros(8, np.float32), {}

    def step(self, action):
        terminated = self.game_over or abs(self.x) >= 1.0 or not self.lander.awake
        return np.array([self.x, 0, 0, 0, 0, 0, 0, 0], np.float32), 0.0, terminated, False, {}


@pytest.mark.parametrize(
    "game_over, awake, x, outcome",
    [
        (True, True, 0.0, "crashed"),
        (False, True, 1.0, "crashed"),
        (False, False, 0.0, "landed"),
        (True, False, 0.0, "landed"),  # both tests hold: Gymnasium's +100 comes last and wins, so it is a landing
    ],
)
def test_an_outcome_follows_gymnasiums_order_of_terminal_rewards(game_over, awake, x, outcome):
    env = lunar_lander.LanderOutcome(_EndsAtOnce(game_over, awake, x))
    env.reset()
    info = env.step(np.zeros(2, np.float32))[4]
    assert info["outcome"] == outcome and info["is_success"] == (outcome == "landed") and info["crashed"] == (outcome == "crashed")


def test_the_test_set_replays_each_start_exactly():
    make_env = lunar_lander.TASK.env_factory({})
    scenarios = make_test_set(make_env, 3, seed_offset=10_000)
    assert scenarios == [{"seed": 10_000}, {"seed": 10_001}, {"seed": 10_002}]
    evaluator = ScenarioEvaluator(make_env, scenarios, lunar_lander.TASK.outcomes)
    pi_b = baseline_policy(lunar_lander.HeuristicPilot(), np.full(2, -1.0), np.ones(2))
    first, again = evaluator.run(pi_b).summary(), evaluator.run(pi_b).summary()
    evaluator.close()
    assert first["episodes"] == 3
    assert {k: v for k, v in first.items() if v == v} == {k: v for k, v in again.items() if v == v}  # NaN: no distance on this task


def test_a_tiny_shadow_run_on_the_lander_writes_its_logs(tmp_path):
    import pandas as pd

    from shadowrl.experiments.train import train_run

    config = ExperimentConfig(
        name="lander_q",
        task="lunar_lander",
        switch="q",
        q=QSwitchSettings(bootstrap="switch", reduction="min"),
        sb3=SB3Settings(n_critics=2, learning_starts=100, batch_size=32),
        total_steps=300,
        eval_every=300,
        test_episodes=2,
        net_arch=(16, 16),
    )
    train_run(config, 0, str(tmp_path))
    ev = pd.read_csv(tmp_path / "eval.csv")
    assert set(ev.policy) == {"agent", "baseline", "combined"} and ev.timesteps.max() == 300
    train = pd.read_csv(tmp_path / "train.csv")
    assert {"return", "baseline_return", "regret", "collisions", "goal_reached"} <= set(train.columns)


@pytest.mark.parametrize(
    "name", ["lunar_agent_only", "lunar_q_switch", "lunar_agent_decision", "lunar_residual", "lunar_jsrl_curriculum", "lunar_calm_q_switch"]
)
def test_every_arm_of_the_study_trains_with_its_own_settings(tmp_path, name):
    """The study's arms as the registry has them (TD3, rl-zoo's settings, updates at episode ends), at a tiny budget."""
    import pandas as pd

    from shadowrl.experiments import registry
    from shadowrl.experiments.runfiles import MODEL_FILE
    from shadowrl.experiments.train import train_run

    guide = {"jsrl_max_horizon": 20, "jsrl_stages": 2} if registry.get(name).peer_kind == "jsrl_curriculum" else {}
    config = registry.get(name).replace(
        total_steps=400, eval_every=400, test_episodes=1, learning_starts=100, batch_size=32, net_arch=(16, 16), **guide
    )
    assert config.algo == "td3" and config.sb3.train_freq_unit == "episode" and config.sb3.gradient_steps == -1
    train_run(config, 0, str(tmp_path))
    ev = pd.read_csv(tmp_path / "eval.csv")
    assert ev.timesteps.max() >= 400 and "baseline" in set(ev.policy)
    assert (tmp_path / MODEL_FILE).exists() == (config.switch in ("q", "agent"))  # the shadow arms keep their model
    assert config.task_options["enable_wind"] == ("calm" not in name)


def _runs(**columns):
    """Synthetic per-seed rows of report.lunar_lander.per_seed (seeds 5-9), defaults a plain, harmless run."""
    import pandas as pd

    base = {
        "seed": [5, 6, 7, 8, 9],
        "episodes": 50.0,
        "return": 200.0,
        "return_std": 20.0,
        "crash": 0.1,
        "baseline_return": 130.0,
        "baseline_return_std": 180.0,
        "baseline_crash": 0.25,
        "train_crashes": 10,
        "baseline_train_crashes": 20,
        "cumulative_regret": 100.0,
        "regret_per_episode": 1.0,
        "baseline_counterfactual_return": 280.0,
    }
    return pd.DataFrame({**base, **columns})


def test_the_claims_follow_the_rules_written_before_the_runs():
    import pandas as pd

    from shadowrl.report import lunar_lander as report

    wind = pd.concat(
        [_runs(experiment=e) for e in report.SHADOW_ARMS]
        + [_runs(experiment=e, cumulative_regret=[500.0, 500.0, 500.0, 50.0, 500.0]) for e in report.PEER_ARMS],
        ignore_index=True,
    )
    calm = pd.concat(
        [
            _runs(
                experiment="lunar_calm_q_switch",
                **{"return": [280.0, 280.0, 280.0, 280.0, 0.0]},
                baseline_return=285.0,
                baseline_return_std=16.8,
                return_std=16.8,
                crash=0.0,
                baseline_crash=0.0,
                train_crashes=0,
                baseline_train_crashes=0,
            ),
            _runs(
                experiment="lunar_calm_agent_decision",
                baseline_return=285.0,
                crash=0.0,
                baseline_crash=0.0,
                train_crashes=5,
                baseline_train_crashes=0,
            ),
        ],
        ignore_index=True,
    )
    table = report.claims_table(wind, calm).set_index("claim")
    # the claims name each arm as the wind profile runs it (with the fix the rule chose, where it applies one)
    q, ad = report.label("lunar_q_switch", report.WIND_PROFILE), report.label("lunar_agent_decision", report.WIND_PROFILE)
    assert table.loc[f"{q}: π^c beats π^b in wind (return and crash rate)", "verdict"] == "reproduced"
    assert table.loc[f"{q}: while learning, crashes no more than π^b alone", "seeds where it holds"] == "5 of 5"
    # seed 8: every peer's regret (50) is below the shadow arm's (100), the opposite there; 4 of 5 still reproduces
    regret = table.loc[f"{q}: lower regret than every peer"]
    assert regret["seeds where it holds"] == "4 of 5 (opposite: 1)" and regret.verdict == "reproduced"
    # calm: 280 against 285 is within two standard errors (4.75); a return of 0 is not (seed 9)
    calm_q = table.loc[f"{q}: calm air, no worse than π^b in deployment and in training"]
    assert calm_q["seeds where it holds"] == "4 of 5 (opposite: 1)" and calm_q.verdict == "reproduced"
    # agent decision crashes 5 times in calm training where π^b never does: the opposite in every seed
    assert table.loc[f"{ad}: calm air, no worse than π^b in deployment and in training", "verdict"] == "contradicted"


def test_the_choice_rule_names_each_choice_run_where_claim_4_fails():
    """The choice runs decide whether the shown runs need a fix: claim 4 in every seed 0-2 of both shadow arms."""
    import pandas as pd

    from shadowrl.report import lunar_lander as report

    def calm(experiment, **columns):
        harmless = dict(
            seed=[0, 1, 2],
            baseline_return=285.0,
            return_std=16.8,
            baseline_return_std=16.8,
            crash=0.0,
            baseline_crash=0.0,
            train_crashes=0,
            baseline_train_crashes=0,
            **{"return": 284.0},
        )
        return _runs(**{**harmless, **columns}).assign(experiment=experiment)

    every = pd.concat([calm("lunar_calm_q_switch"), calm("lunar_calm_agent_decision")], ignore_index=True)
    with pytest.raises(ValueError, match="the choice rule holds in all 6 choice runs, .*; the study is closed"):
        report.choice_rule(every)  # the shipped choice runs failed it and the fix rule took over: holding is no state of the study
    crashing = pd.concat([calm("lunar_calm_q_switch", train_crashes=[0, 3, 0]), calm("lunar_calm_agent_decision")], ignore_index=True)
    assert report.choice_rule(crashing) == {  # the section's template says "**The choice rule fails** in 1 of 6 choice runs: ..."
        "choice_failing": "1",
        "choice_runs": "6",
        "choice_failures": "Q switch (default rule) seed 1 (training crashes at most π^b's)",
    }


def test_the_deployed_plot_keeps_seeds_with_equal_values_apart(tmp_path):
    """Crash rates over 50 episodes tie often: each seed gets its own colour and row offset, so no dot hides another."""
    import matplotlib

    matplotlib.use("Agg")
    import pandas as pd

    from shadowrl.report import lunar_lander as report
    from shadowrl.report import lunar_plots as plots

    runs = pd.concat([_runs(experiment="lunar_q_switch"), _runs(experiment="lunar_agent_only", crash=[0.2, 0.2, 0.3, 0.2, 0.4])], ignore_index=True)
    fig = plots.deployed(runs, report.WIND_PROFILE, str(tmp_path))
    left, right = fig.axes
    for ax, column in ((left, "return"), (right, "crash")):
        for dots in ax.collections[:2]:  # the two arms' rows; every seed's value is equal in one of them
            points = dots.get_offsets()
            assert len(points) == 5 and len({tuple(p) for p in points.tolist()}) == 5, column
            assert len({tuple(c) for c in dots.get_facecolors().tolist()}) == 5, column
    assert [t.get_text() for t in right.get_legend().get_texts()] == [f"seed {s}" for s in (5, 6, 7, 8, 9)]
    assert (tmp_path / "lunar_lander_deployed.png").exists()


def test_the_report_reads_real_runs_and_draws_them(tmp_path, monkeypatch):
    """A tiny wind profile of two arms, one seed: the tables, the figures and the rendered episode of π^c."""
    import pandas as pd
    import yaml

    from shadowrl.experiments.sweep import sweep
    from shadowrl.report import lunar_lander as report
    from shadowrl.report import lunar_plots as plots

    tiny = {"total_steps": 300, "eval_every": 300, "test_episodes": 1, "seeds": [5], "learning_starts": 100, "batch_size": 16, "net_arch": [8]}
    path = tmp_path / "lunar_tiny.yaml"
    path.write_text(yaml.safe_dump({"name": "lunar_tiny", "experiments": ["lunar_q_switch", "lunar_agent_only"], "defaults": tiny}))
    data, figures = str(tmp_path / "data"), str(tmp_path / "figures")
    assert sweep(str(path), workers=1, data_dir=data).ok
    monkeypatch.setattr(report, "WIND_PROFILE", str(path))
    runs = report.per_seed(str(path), data)
    assert sorted(runs.experiment) == ["lunar_agent_only", "lunar_q_switch"] and (runs.train_crashes >= 0).all()
    assert (runs.landing + runs.crash + runs.time_out).round(9).eq(1.0).all()
    table = report.render_arms(report.arm_numbers(runs, str(path)))
    assert list(table.seeds) == ["1 of 1", "1 of 1"]
    share = dict(zip(table.arm, table["agent's share of π^c's test steps"]))  # π^c's own number; plain RL has no π^c
    assert share[report.label("lunar_agent_only", str(path))] == "—"
    q_share = runs.set_index("experiment").agent_share["lunar_q_switch"]
    assert 0.0 <= q_share <= 1.0 and share[report.label("lunar_q_switch", str(path))] == f"{q_share:.2f}"
    assert plots.learning_curves(str(path), data, figures) is not None and plots.deployed(runs, str(path), figures) is not None
    # runs of the mended logger say so themselves: both in the episode's noise (else an error), neither measured again
    assert report.counterfactual_values(data) == {"records": "2", "measured_again": "0", "episodes_checked": "0"}
    strip = plots.episode_strip(data, figures, frames=3)  # π^b, then the one shadow arm the tiny profile runs
    assert [sub.get_suptitle().split(":")[0] for sub in strip.subfigs] == ["π^b alone", f"π^c, {report.label('lunar_q_switch', str(path))}"]
    for bad, field in (
        ({"experiments": ["lunar_agent_only"]}, "experiments"),
        ({"experiments": "lunar_q_switch"}, "experiments"),
        ({"reset_seed": -1}, "reset_seed"),
        ({"frames": 0}, "frames"),
    ):
        with pytest.raises(ValueError, match=field):
            plots.episode_strip(data, figures, **bad)
    phases = report.phase_table(str(path), data)  # every training episode, each in one phase
    assert set(phases.phase) <= set(report.PHASES) and phases.episodes.sum() == sum(
        len(pd.read_csv(os.path.join(data, "lunar_tiny", e, "seed_5", "train.csv"))) for e in ("lunar_q_switch", "lunar_agent_only")
    )
    paired = report.paired_runs(runs, str(path), data)  # the shadow arm only, its π^b the run's own, to the digit
    final = pd.read_csv(os.path.join(data, "lunar_tiny", "lunar_q_switch", "seed_5", "eval.csv")).groupby("policy").last()
    assert list(paired.arm) == [report.label("lunar_q_switch", str(path))] and paired.episodes.tolist() == [1.0]
    assert paired.baseline_return.iloc[0] == final.return_mean["baseline"]
    assert os.path.exists(os.path.join(data, "lunar_tiny", "lunar_q_switch", "seed_5", "evaluations", "paired_test.csv"))
    pd.testing.assert_frame_equal(report.paired_runs(runs, str(path), data), paired)  # read back as stored
    assert plots.paired_plot({"lunar_lander_paired": paired}, figures) is not None
    for name in ("lunar_tiny_curves", "lunar_tiny_deployed", "lunar_lander_episode", "lunar_lander_paired"):
        assert os.path.getsize(os.path.join(figures, f"{name}.png")) > 1000


def test_the_fix_rule_takes_the_first_candidate_that_passes_claim_4_in_every_choice_seed(tmp_path, monkeypatch):
    """docs/decisions.md: a candidate that fails in a seed is out; the first (in the written order) to pass in all is chosen;
    if none does, the shown runs keep the default."""
    import pandas as pd
    import yaml

    from shadowrl.experiments import registry
    from shadowrl.report import lunar_lander as report

    def calm(experiment, seeds=(0, 1, 2), **columns):
        harmless = dict(
            seed=list(seeds),
            baseline_return=285.0,
            return_std=16.8,
            baseline_return_std=16.8,
            crash=0.0,
            baseline_crash=0.0,
            train_crashes=0,
            baseline_train_crashes=0,
            agent_share=0.1,
            **{"return": 284.0},
        )
        return _runs(**{**harmless, **columns}).iloc[: len(seeds)].assign(experiment=experiment)

    agree = "lunar_calm_q_switch_agree"
    with pytest.raises(ValueError, match="candidate lunar_calm_q_switch_agree holds in 2 of 3 seeds and is not out; the study is closed"):
        report.fix_rule(calm(agree, seeds=(0, 1)))  # the study is closed: a candidate still open is an error, not a line
    stopped_all = pd.concat(
        [calm(agree, seeds=(0, 1), train_crashes=[0, 4])]
        + [
            calm(name, seeds=(0,), crash=[0.3])
            for name in ("lunar_calm_q_switch_margin", "lunar_calm_agent_decision_lam", "lunar_calm_agent_decision_start_baseline")
        ]
    )  # every candidate of the closed profile ran
    out = report.fix_rule(stopped_all)
    assert f"{report.label(agree)}: **out**, claim 4 fails in seed 1 (training crashes at most π^b's) (2 of 3 seeds run to the end)." in out
    assert "**Q switch: every candidate is out**, so by the rule the shown runs keep the default, with the failure said. The fallback" in out
    assert "**agent decision: every candidate is out**" in out
    # a second candidate after it (here the plain choice arm stands in for one): the first to pass in every seed is chosen
    second = "lunar_calm_q_switch"
    monkeypatch.setitem(registry.LUNAR_FIX_CANDIDATES, second, ("lunar_calm_q_switch", {}, "a second candidate"))
    path = tmp_path / "fix.yaml"
    path.write_text(yaml.safe_dump({"name": "fix", "experiments": [agree, second], "defaults": {"seeds": [0, 1, 2]}}))
    monkeypatch.setattr(report, "FIX_PROFILE", str(path))
    both = pd.concat([calm(agree, train_crashes=[0, 4, 0], regret_per_episode=30.0), calm(second)], ignore_index=True)
    assert report.fix_rule(both).endswith(
        "**Q switch: chosen, candidate 3: a second candidate**, the first candidate in the written order to pass; "
        "the shown runs (seeds 5-9, below) use it."
    )  # the tmp profile has no agent-decision candidate
    assert report.fix_decision(both)[1] == {"lunar_q_switch": second}
    none = pd.concat([calm(agree, train_crashes=[0, 4, 0], regret_per_episode=30.0), calm(second, crash=[0.0, 0.0, 0.2])], ignore_index=True)
    assert "**Q switch: every candidate is out**" in report.fix_rule(none) and report.fix_decision(none)[1] == {}
    table = report.fix_table(none)
    assert list(table["claim 4"]) == ["fails", "fails", "fails", "holds", "holds", "fails"]  # regret 30 of 280 misses 5 % in every seed
    assert list(table.candidate[:3]) == [report.label(agree)] * 3


def test_the_candidates_numbers_are_the_shipped_evaluations_written_in_the_rule():
    """docs/decisions.md writes candidate 2's margin as 5 % of π^b's mean return on the choice test set: the number in the
    registry must be that share of what the shipped choice runs measured (every run evaluates π^b on the same set)."""
    import glob

    import pandas as pd

    from shadowrl.experiments import registry

    evals = glob.glob(os.path.join(os.path.dirname(os.path.dirname(__file__)), "data", "lunar_choice", "*", "seed_*", "eval.csv"))
    assert evals, "no shipped choice run to read π^b's return from"
    returns = {round(float(pd.read_csv(f).query("policy == 'baseline'").return_mean.iloc[0]), 6) for f in evals}
    assert len(returns) == 1, f"π^b's return on the choice test set differs between runs: {returns}"
    lander = returns.pop()
    _, fields, _ = registry.LUNAR_FIX_CANDIDATES["lunar_calm_q_switch_margin"]
    assert fields["q_margin"] == round(0.05 * lander, 2)
    # agent decision's λ: reach-avoid's confirmed λ = 2 in units of π^b's return (its choice test set, sparse ε = 0.02)
    reach_avoid = glob.glob(
        os.path.join(os.path.dirname(os.path.dirname(__file__)), "data", "reduced", "agent_decision_sparse_eps002_lam2", "seed_*", "eval.csv")
    )
    assert {float(pd.read_csv(f).query("policy == 'baseline'").return_mean.iloc[0]) for f in reach_avoid} == {203.3}
    _, fields, _ = registry.LUNAR_FIX_CANDIDATES["lunar_calm_agent_decision_lam"]
    assert fields["lam"] == round(2.0 * lander / 203.3, 2)


def test_a_candidate_seed_stopped_early_fails_only_when_its_crashes_outrun_the_baselines(tmp_path, monkeypatch):
    """decision 0026 (docs/decisions/0026-lander-failed-candidate-out.md), "Candidate 1 is out": a stopped seed fails when its training crashes so far exceed π^b's from the
    same starts so far plus π^b's in the whole default-rule run of that seed."""
    import pandas as pd
    import yaml

    from shadowrl.report import lunar_lander as report

    def record(path, collisions, baseline_collisions):
        os.makedirs(path)
        pd.DataFrame(
            {"timesteps": np.arange(1, len(collisions) + 1) * 200, "collisions": collisions, "baseline_collisions": baseline_collisions}
        ).to_csv(os.path.join(path, "train.csv"), index=False)

    data = str(tmp_path)
    agree = "lunar_calm_q_switch_agree"
    # seed 0: 3 crashes, π^b 1 so far and 1 in the default run: 3 > 2, failed; seed 1: 2 crashes against 1 + 1: not yet
    record(os.path.join(data, "lunar_fix", "stopped", agree, "seed_0"), [1, 1, 0, 1], [0, 1, 0, 0])
    record(os.path.join(data, "lunar_fix", "stopped", agree, "seed_1"), [1, 1, 0, 0], [0, 1, 0, 0])
    for seed in (0, 1):
        record(os.path.join(data, "lunar_choice", "lunar_calm_q_switch", f"seed_{seed}"), [1, 0, 0], [0, 0, 1])
    stopped = report.fix_stopped(data)
    assert stopped[["seed", "train_crashes", "baseline_train_crashes", "baseline_crashes_default_run", "failed"]].values.tolist() == [
        [0, 3, 1, 1, True],
        [1, 2, 1, 1, False],
    ]
    only_agree = tmp_path / "fix.yaml"  # the closed profile's other candidates ran: here they did not
    only_agree.write_text(yaml.safe_dump({"name": "fix", "experiments": [agree], "defaults": {"seeds": [0, 1, 2]}}))
    monkeypatch.setattr(report, "FIX_PROFILE", str(only_agree))
    text = report.fix_rule(pd.DataFrame(), stopped)
    assert (
        f"- {report.label(agree)}: **out**, claim 4 fails in seed 0 (stopped at 800 steps with 3 training crashes, where π^b "
        "crashed once from the same starts so far and once in the whole default-rule run) (0 of 3 seeds run to the end)."
    ) in text
    monkeypatch.undo()
    assert report.fix_stopped(str(tmp_path / "elsewhere")).empty


def test_the_shown_profiles_run_the_fix_the_rule_chose_and_nothing_else():
    """Whatever the fix rule chose on the calm choice seeds (shipped runs), the shown profiles run it number for number
    in both airs; an arm without a choice runs the registry's settings unchanged (docs/decisions.md)."""
    from shadowrl.experiments import profiles, registry
    from shadowrl.report import lunar_lander as report

    data = os.path.join(os.path.dirname(os.path.dirname(__file__)), "data")
    _, chosen = report.fix_decision(report.per_seed(report.FIX_PROFILE, data), report.fix_stopped(data))
    for shadow in report.SHADOW_ARMS:
        fields = registry.LUNAR_FIX_CANDIDATES[chosen[shadow]][1] if shadow in chosen else {}
        for profile, experiment in ((report.WIND_PROFILE, shadow), (report.CALM_PROFILE, shadow.replace("lunar_", "lunar_calm_"))):
            shown, plain = profiles.load(profile).config(experiment), registry.get(experiment)
            changed = {k: v for k, v in shown.to_dict().items() if v != plain.to_dict()[k] and k not in profiles.load(profile).defaults}
            assert changed == fields, (profile, experiment, changed, fields)


def test_a_shown_arm_that_runs_a_chosen_fix_is_named_by_it(tmp_path):
    import yaml

    from shadowrl.experiments import profiles
    from shadowrl.report import lunar_lander as report

    path = tmp_path / "shown.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "shown",
                "experiments": ["lunar_q_switch", "lunar_agent_decision"],
                "defaults": {"seeds": [5]},
                "overrides": {"lunar_q_switch": {"q_margin": 14.16}, "lunar_agent_decision": {"lam": 1.0}},
            }
        )
    )
    assert report.applied_fix("lunar_q_switch", str(path)) == "lunar_calm_q_switch_margin"
    assert report.label("lunar_q_switch", str(path)) == "Q switch, margin 5 % of π^b's return (the fix chosen on the choice seeds)"
    # an override that is no candidate's change keeps the arm's own name
    assert report.applied_fix("lunar_agent_decision", str(path)) is None
    assert report.label("lunar_agent_decision", str(path)) == report.SHADOW_ARMS["lunar_agent_decision"]
    # a loaded profile names each arm as its path does (the tables pass the loaded one instead of rereading the YAML)
    loaded = profiles.load(str(path))
    assert [report.label(e, loaded) for e in loaded.names()] == [report.label(e, str(path)) for e in loaded.names()]


def test_regret_is_zero_when_the_pilot_flies_every_step(tmp_path):
    """During the warm-up with ``warmup="baseline"`` π^b acts in every step, so each training episode is π^b's own
    from its start, and its counterfactual (π^b alone from the same start) must repeat it exactly."""
    import pandas as pd

    from shadowrl.experiments import registry
    from shadowrl.experiments.train import train_run

    config = registry.get("lunar_q_switch").replace(
        total_steps=1200, eval_every=1200, test_episodes=1, learning_starts=5000, batch_size=16, net_arch=(8,)
    )
    train_run(config, 5, str(tmp_path))
    tr = pd.read_csv(tmp_path / "train.csv")
    assert len(tr) >= 2 and (tr.agent_steps == 0).all()
    # the same steps: training sums the prefix and the rest apart, so equal up to float addition (not the ±100s of other noise)
    np.testing.assert_allclose(tr.regret, 0.0, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(tr.baseline_collisions, tr.collisions)
    np.testing.assert_array_equal(tr.baseline_goal_reached, tr.goal_reached)
    # and the report counts none of them as worse than π^b: float addition is a tie, not a loss
    assert not worse_than_baseline(tr.regret, tr.baseline_return).any()


def test_a_paired_test_compares_the_two_policies_start_by_start():
    """Three starts: π^c gains 30 on one (a crash avoided), loses 10 on one, ties one to the last float bit; the
    difference's standard error is the paired one, and starts that do not match are refused."""
    from shadowrl.evaluation import EpisodeResults
    from shadowrl.report.models import paired_numbers

    def results(returns, crashed, agent_steps):
        n = len(returns)
        return EpisodeResults(
            np.array(returns, float),
            np.full(n, 100),
            np.zeros(n, bool),
            np.array(crashed, int),
            np.array(agent_steps),
            np.full(n, np.nan),
            np.full(n, np.nan),
        )

    c = results([130.0, 90.0, 200.0 + 5e-14], [0, 0, 0], [4, 2, 0])
    b = results([100.0, 100.0, 200.0], [1, 0, 0], [0, 0, 0])
    t = paired_numbers(c, b)
    assert t["return_difference"] == pytest.approx(20.0 / 3) and t["return_difference_se"] == pytest.approx(np.std([30, -10, 0], ddof=1) / np.sqrt(3))
    assert (t["episodes_agent_acted"], t["episodes_better"], t["episodes_worse"]) == (2, 1, 1)
    assert (t["crashes_avoided"], t["crashes_added"]) == (1, 0)
    with pytest.raises(ValueError, match="same starts"):
        paired_numbers(c, results([1.0], [0], [0]))


def test_the_paired_reading_needs_two_standard_errors_and_says_when_the_agent_never_acted(monkeypatch):
    import pandas as pd

    from shadowrl.report import lunar_lander as report
    from shadowrl.report import models

    numbers = {5: (30.0, 10.0, 20), 6: (-30.0, 10.0, 20), 7: (19.0, 10.0, 20), 8: (0.0, 0.0, 0)}  # difference, s.e., episodes acted
    monkeypatch.setattr(
        models,
        "paired_test",
        lambda profile, experiment, seed, data_dir: {
            **{k: 0.0 for k in models.PAIRED_COLUMNS},
            "episodes": 50.0,
            "return_difference": numbers[seed][0],
            "return_difference_se": numbers[seed][1],
            "episodes_agent_acted": float(numbers[seed][2]),
        },
    )
    runs = pd.DataFrame({"experiment": "lunar_q_switch", "seed": list(numbers)})
    paired = report.paired_runs(runs, report.WIND_PROFILE, "unused")
    assert paired.reading.tolist() == ["gain", "loss", "within noise", "identical"]
    q = report.label("lunar_q_switch", report.WIND_PROFILE)  # the paired sentence around these counts is the section template's
    assert report.paired_counts(paired) == f"{q}: a gain in 1 of 4 seeds, a loss in 1, within noise in 1, identical (the agent never acted) in 1"
    assert report.paired_table(paired)["π^c − π^b, return (± s.e.)"].tolist() == ["+30.0 ± 10.0", "-30.0 ± 10.0", "+19.0 ± 10.0", "+0.0 ± 0.0"]


def test_an_episode_is_worse_than_the_baseline_only_beyond_float_noise():
    """An episode π^b flew throughout repeats its counterfactual up to float addition (about 1e-13 on the shipped calm
    Q-switch runs, where that is most episodes) and must not count as a loss; a loss of a thousandth of a point does."""
    regret = np.array([5.7e-14, -5.7e-14, 0.0, 1e-3, 12.0, np.nan])
    base = np.array([287.1, 287.1, 0.0, 287.1, 50.0, np.nan])
    np.testing.assert_array_equal(worse_than_baseline(regret, base), [False, False, False, True, True, False])
    assert worse_than_baseline([2e-9], [0.0]).all()  # near a zero return the tolerance is absolute, 1e-9


def test_remeasuring_an_old_counterfactual_gives_the_new_logger_s_file(tmp_path, monkeypatch):
    """A run logged with the old counterfactual (the reset seed only), once re-measured, is byte for byte the run
    logged with the new one; a re-measured run is left alone; a stored value that is neither is refused."""
    from shadowrl.callbacks import TrainingEpisodeLogger
    from shadowrl.experiments import registry
    from shadowrl.experiments.counterfactual import remeasure
    from shadowrl.experiments.train import train_run

    config = registry.get("lunar_q_switch").replace(
        total_steps=1200, eval_every=1200, test_episodes=1, learning_starts=5000, batch_size=16, net_arch=(8,)
    )
    train_run(config, 5, str(tmp_path / "new"))
    new_logger = TrainingEpisodeLogger._counterfactual
    monkeypatch.setattr(TrainingEpisodeLogger, "_counterfactual", lambda self, scenario, rng_state=None: new_logger(self, scenario))
    train_run(config, 5, str(tmp_path / "old"))
    monkeypatch.undo()
    old_file, new_file = (tmp_path / "old" / "train.csv"), (tmp_path / "new" / "train.csv")
    assert old_file.read_bytes() != new_file.read_bytes()
    found = remeasure(str(tmp_path / "old"), config, 5, commit="test")
    assert found.episodes >= 2 and found.changed >= 1 and found.baseline_flew_throughout == found.episodes
    assert old_file.read_bytes() == new_file.read_bytes()
    assert json.loads((tmp_path / "old" / "remeasured.json").read_text())["counterfactual_remeasured"]["rows_changed"] == found.changed
    logged = new_file.read_bytes()
    again = remeasure(str(tmp_path / "new"), config, 5)
    assert again.changed == 0 and new_file.read_bytes() == logged
    lines = new_file.read_text().splitlines()
    cells = lines[1].split(",")
    cells[lines[0].split(",").index("baseline_return")] = "1.5"
    new_file.write_text("\n".join([lines[0], ",".join(cells), *lines[2:]]) + "\n")
    with pytest.raises(ValueError, match="episode 1: stored counterfactual 1.5 is neither"):
        remeasure(str(tmp_path / "new"), config, 5)


def test_without_the_studys_runs_the_section_is_their_progress_lines(tmp_path):
    """A data folder without the lander's runs (a smoke regeneration): no table, one line per profile, and the frames
    notebook 11 reads are empty."""
    from shadowrl.report import lunar_lander as report

    figures = tmp_path / "figures"
    (figures / "tables").mkdir(parents=True)
    result = report.report(str(tmp_path / "data"), str(figures))
    assert result["wind"].empty and result["calm"].empty and result["phases"].empty
    text = report.section("reduced", str(tmp_path / "data"), str(figures), result)
    assert [line.split("`")[1] for line in text.split("\n\n")] == ["lunar_choice", "lunar_lander", "lunar_lander_calm", "lunar_fix"]
    assert text.startswith("`lunar_choice`: 0 of 6 runs done; `python -m shadowrl sweep --profile lunar_choice` resumes.")
    assert os.listdir(figures / "tables") == ["lunar_lander_summary.md"]
    assert os.listdir(tmp_path / "reproduction") == ["lunar_lander.md"]


def test_the_section_says_which_records_still_carry_the_old_counterfactual(tmp_path):
    from shadowrl.report import lunar_lander as report

    record = tmp_path / "lunar_fix" / "stopped" / "lunar_calm_q_switch_agree" / "seed_0"
    record.mkdir(parents=True)
    (record / "train.csv").write_text("episode\n1\n")
    # the study is closed and every shipped record was mended: one that is not is an error that names it
    stale = "1 of 1 lander records still carry the defective training counterfactual .*: lunar_fix/stopped/lunar_calm_q_switch_agree/seed_0;"
    with pytest.raises(ValueError, match=stale):
        report.counterfactual_values(str(tmp_path))
    (record / "remeasured.json").write_text(json.dumps({"counterfactual_remeasured": {"baseline_flew_throughout": 12}}))
    assert report.counterfactual_values(str(tmp_path)) == {"records": "1", "measured_again": "1", "episodes_checked": "12"}


def test_only_a_task_whose_starts_are_reset_seeds_can_be_measured_again(tmp_path):
    """``seeded_reset_of`` walks the wrapper chain (a wrapper above ``SeededReset`` does not hide it); a reach-avoid
    run, whose starts are scenarios rather than reset seeds, is refused with the task named."""
    from gymnasium.wrappers import TimeLimit

    from shadowrl.experiments import registry
    from shadowrl.experiments.counterfactual import remeasure
    from shadowrl.experiments.runfiles import env_factory
    from shadowrl.scenarios import SeededReset, seeded_reset_of
    from shadowrl.tasks import lunar_lander

    env = TimeLimit(lunar_lander.make_env(lunar_lander.OPTIONS), max_episode_steps=10)
    assert isinstance(seeded_reset_of(env), SeededReset)
    env.close()
    config = registry.get("q_switch_plain_dense_eps02")
    env = env_factory(config)()
    assert seeded_reset_of(env) is None
    env.close()
    with pytest.raises(ValueError, match=r"task 'reach_avoid' has no reset seeds to replay"):
        remeasure(str(tmp_path), config, 5)


def test_the_readme_evaluates_a_shipped_pi_c_again_on_a_new_test_set(capsys):
    """docs/using.md's example, as it stands but on 2 episodes: a shipped shadow-arm model flies a test set of its
    own choosing, and a bad test-set size names the field."""
    import re

    from shadowrl.report.models import evaluate_combined

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    text = open(os.path.join(root, "docs", "using.md")).read()
    block = re.search(r"<!-- BEGIN example: saved-pi-c -->\n```python\n(.*?)```\n<!-- END example: saved-pi-c -->", text, re.S)
    assert block, "docs/using.md lost its saved-π^c example"
    code = block.group(1)
    assert "episodes=20)" in code and '"data"' in code
    namespace: dict = {}
    exec(compile(code.replace("episodes=20)", "episodes=2)").replace('"data"', repr(os.path.join(root, "data"))), "docs/using.md", "exec"), namespace)
    pi_c, pi_b = namespace["pi_c"], namespace["pi_b"]
    assert pi_c["episodes"] == pi_b["episodes"] == 2 and 0.0 <= pi_c["agent_share"] <= 1.0 and pi_b["agent_share"] == 0.0
    assert np.isfinite([pi_c["return_mean"], pi_b["return_mean"]]).all()
    assert capsys.readouterr().out.startswith("π^c: return ")
    for bad in (0, 2.5, True):
        with pytest.raises(ValueError, match="episodes"):
            evaluate_combined("lunar_lander", "lunar_q_switch", 5, os.path.join(root, "data"), test_seed_offset=3_000_000, episodes=bad)


def test_the_stored_baseline_evaluation_is_what_the_pilot_flies_today(tmp_path):
    """π^b's lander table is read from ``data/baseline_evaluations/`` (computed once, not once per notebook); the
    stored row must still be what the pilot flies, and a missing row is computed and added, never changed."""
    import pandas as pd

    from shadowrl.report import lunar_lander as report
    from shadowrl.report.models import BASELINE_EVALUATIONS

    shipped = report.baseline_table("data")
    fresh = report.baseline_table(str(tmp_path))  # an empty data folder: every row computed now
    pd.testing.assert_frame_equal(fresh, shipped)
    stored = pd.read_csv(tmp_path / BASELINE_EVALUATIONS / "lunar_lander.csv")
    assert len(stored) == 3 and stored.key.is_unique
    report.baseline_table(str(tmp_path))
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / BASELINE_EVALUATIONS / "lunar_lander.csv"), stored)
