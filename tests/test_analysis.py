"""The numbers behind figures and the reproduction table, on synthetic results with known answers."""

import os

import numpy as np
import pandas as pd
import pytest

from shadowrl.report import analysis
from shadowrl.report.reproduction import reproduction_table


def eval_rows(exp, seed, policy, goal, ret, share, steps=(0, 100), start=7.0, final=1.0):
    return [
        {
            "experiment": exp,
            "seed": seed,
            "policy": policy,
            "timesteps": t,
            "goal_rate": goal if t == steps[-1] else 0.0,
            "return_mean": ret if t == steps[-1] else -100.0,
            "agent_share": share,
            "collision_rate": 0.0,
            "start_distance": start,
            "final_distance": final if t == steps[-1] else start,
            "return_std": 1.0,
            "episodes": 10,
        }
        for t in steps
    ]


def test_final_evals_and_summary():
    rows = eval_rows("a", 0, "combined", 0.6, 200, 0.05) + eval_rows("a", 1, "combined", 0.8, 300, 0.07)
    df = pd.DataFrame(rows)
    final = analysis.final_evals(df)
    assert set(final.timesteps) == {100}
    s = analysis.summary_table(df)
    assert s.goal_rate_mean.iloc[0] == 0.7 and s.seeds.iloc[0] == 2
    assert np.isclose(s.goal_rate_std.iloc[0], np.std([0.6, 0.8]))


def test_training_curve_holds_values_between_episodes():
    tr = pd.DataFrame({"experiment": "a", "seed": [0, 0, 1, 1], "timesteps": [10, 30, 20, 40], "cumulative_regret": [1.0, 3.0, 2.0, 6.0]})
    c = analysis.training_curve(tr, "a", "cumulative_regret", grid=np.array([0, 10, 25, 40]))
    np.testing.assert_allclose(c["mean"], [0.0, 0.5, 1.5, 4.5])  # seed 1 is 0 before its first episode


def synthetic(claims_hold: bool):
    good = claims_hold
    rows = []
    base_goal, base_ret = 0.5, 200.0
    for seed in range(3):
        jitter = 0.01 * seed
        for exp in ("agent_only_sparse_eps002", "agent_only_sparse_eps02", "agent_only_dense_eps002", "agent_only_dense_eps02"):
            goal = 0.0 if "sparse" in exp else (0.1 if exp.endswith("002") else 0.3)
            if not good:
                goal = 0.9
            rows += eval_rows(exp, seed, "agent", goal, 0.0, 1.0, final=2.0 if exp.endswith("002") else 1.0)
            rows += eval_rows(exp, seed, "baseline", base_goal, base_ret, 0.0)
        for exp, goal, ret, share in [
            ("agent_decision_sparse_eps002", base_goal, base_ret, 0.0),
            ("agent_decision_dense_eps02", 0.7, 300.0, 0.05),
            ("agent_decision_sparse_eps002_lam2", 0.8 + jitter, 350.0 + 10 * seed, 0.05),
            ("q_switch_sparse_eps002", 0.7, 300.0, 0.05),
            ("q_switch_plain_sparse_eps002", 0.7, 300.0, 0.05),
        ]:
            if exp == "agent_decision_sparse_eps002":
                ret = base_ret + (100 * seed if good else 0)  # larger spread than lambda=2 when the claim holds
            rows += eval_rows(exp, seed, "combined", goal, ret, share)
            rows += eval_rows(exp, seed, "baseline", base_goal, base_ret, 0.0)
    ev = pd.DataFrame(rows)
    tr_rows = []
    for seed in range(3):
        for exp, share in (
            ("q_switch_sparse_eps002", 0.5 if good else 0.0),
            ("q_switch_plain_sparse_eps002", 0.5 if good else 0.0),
            ("agent_decision_sparse_eps002_lam2", 0.1),
        ):
            for t in (10, 20, 90, 100):
                tr_rows.append({"experiment": exp, "seed": seed, "timesteps": t, "agent_steps": int(100 * share), "length": 100})
    return ev, pd.DataFrame(tr_rows)


def _heatmap(blocked, free):
    return pd.DataFrame({"seed": range(len(blocked)), "agent_share_blocked": blocked, "agent_share_free": free, "scenarios": 5})


def test_reproduction_table_verdicts_follow_the_rules():
    ev, tr = synthetic(True)
    table = reproduction_table(ev, tr, _heatmap([0.8] * 3, [0.1] * 3))
    assert len(table) == 12  # nine claims; the three Q-switch claims with both rules
    assert (table.verdict == "reproduced").all(), table[table.verdict != "reproduced"][["claim", "measured"]].to_string()
    assert (table["seeds where it holds"].str.startswith("3 of 3")).all()
    ev, tr = synthetic(False)
    table = reproduction_table(ev, tr, _heatmap([0.1, 0.1, 0.5], [0.6, 0.6, 0.1]))
    by_claim = dict(zip(table.claim.str[:30], table.verdict))
    # pi^a reaches pi^b's goal rate in every seed: the data say the opposite of "fails"
    assert by_claim["Agent-only (no shadow mode) wi"] == "contradicted"
    # heatmap: the margin holds in one seed of three, its opposite in two (below the 80 % quorum)
    assert table.verdict.iloc[-1] == "partly" and table["seeds where it holds"].iloc[-1] == "1 of 3 (opposite: 2)"


def test_verdicts_count_seeds_not_means():
    """Two seeds far above pi^b and three at zero: a mean can look fine; the seed count says partly."""
    from shadowrl.report.reproduction import Claim

    yes = np.array([True, True, False, False, False])
    c = Claim("c", "m", "r", [yes], ~yes, "o", seeds=list(range(5)))
    assert c.verdict() == "partly" and c.row()["seeds where it holds"] == "2 of 5 (opposite: 3)"
    assert Claim("c", "m", "r", [np.array([True] * 4 + [False])], np.zeros(5, bool), "o", seeds=list(range(5))).verdict() == "reproduced"
    assert Claim("c", "m", "r", [np.ones(5, bool)], np.zeros(5, bool), "o", across_seeds=False, seeds=list(range(5))).verdict() == "partly"
    assert Claim("c", "m", "r", [np.zeros(5, bool)], np.array([True] * 4 + [False]), "o", seeds=list(range(5))).verdict() == "contradicted"
    assert Claim("c", "m", "r", [np.zeros(5, bool)], np.zeros(5, bool), "o", seeds=list(range(5))).verdict() == "not reproduced"


def test_decision_map_reads_the_env_for_observations_and_the_baseline(blocked_scenario):
    """The decision map repeats neither the observation layout nor the dynamics: both come from the env."""
    from shadowrl.tasks.reach_avoid import ReachAvoidEnv, go_to_goal
    from shadowrl.tasks.reach_avoid.decision_map import (
        baseline_blocked,
        scenario_observations,
    )

    xs = ys = np.linspace(0.0, 10.0, 5)
    obs = scenario_observations(blocked_scenario, xs, ys, epsilon=0.2)
    env = ReachAvoidEnv(epsilon=0.2)
    first = env.reset(options={**blocked_scenario, "agent": (0.0, 0.0)})[0]
    np.testing.assert_array_equal(obs[0], first)
    starts = np.array([[2.0, 5.0], [7.0, 5.0], [2.0, 9.5]])  # behind the wall; past it; above it, yet its diagonal meets the wall
    np.testing.assert_array_equal(baseline_blocked(blocked_scenario, starts, go_to_goal, 0.2), [True, False, True])


def test_learning_trend_labels_rising_flat_and_falling_curves():
    steps = np.arange(0, 101, 10)
    rows = []
    for exp, slope in (("up", 0.01), ("flat", 0.0), ("down", -0.01)):
        for seed in range(2):
            for t in steps:
                rows.append(
                    {
                        "experiment": exp,
                        "seed": seed,
                        "policy": "combined",
                        "timesteps": t,
                        "goal_rate": 0.5 + slope * t,
                        "return_mean": 100 + slope * 100 * t,
                    }
                )
    df = pd.DataFrame(rows)
    up = analysis.learning_trend(df, "up", "combined")
    # windows (60, 80] and (80, 100]: means of t = 70, 80 and t = 90, 100
    assert np.isclose(up["goal_rate_before"], 0.5 + 0.01 * 75) and np.isclose(up["goal_rate_last"], 0.5 + 0.01 * 95)
    assert np.isclose(up["goal_rate_change"], 0.2) and up["trend"] == "rising"
    assert analysis.learning_trend(df, "flat", "combined")["trend"] == "flat"
    assert analysis.learning_trend(df, "down", "combined")["trend"] == "falling"
    assert analysis.learning_trend(df, "missing", "combined")["seeds"] == 0


def test_per_seed_table_lists_each_seed_in_order():
    """A split between seeds (two work, one collapses) must show seed by seed, in seed order."""
    from shadowrl.report.reproduction import per_seed_table

    rows = []
    for seed, goal in ((2, 0.0), (0, 0.9), (1, 0.8)):  # rows out of seed order on purpose
        rows += eval_rows("q_switch_sparse_eps002", seed, "combined", goal, 100.0 * seed, 0.5, final=0.1 + seed)
        rows += eval_rows("q_switch_sparse_eps002", seed, "baseline", 0.5, 10.0, 0.0)
    table = per_seed_table(pd.DataFrame(rows))
    assert list(table.experiment) == ["q_switch_sparse_eps002"]  # claims without results are left out
    row = table.iloc[0]
    assert row.policy == "combined"
    assert row.goal_rate == "0.90, 0.80, 0.00"
    assert row.return_mean == "0.0, 100.0, 200.0"
    assert row.final_distance == "0.10, 1.10, 2.10"


def test_constant_action_matches_need_distance_and_collisions_to_agree():
    from shadowrl.report.reproduction import constant_action_per_seed

    signatures = pd.DataFrame({"action": ["(+1, +1)", "(-1, +1)"], "final_distance": [5.80, 9.34], "collision_rate": [0.24, 0.0]})
    rows = []
    for seed, final, coll in ((0, 9.343, 0.0), (1, 5.80, 0.10), (2, 5.795, 0.24), (3, 4.0, 0.0)):
        rows += [{**r, "collision_rate": coll} for r in eval_rows("x", seed, "agent", 0.0, -100.0, 1.0, final=final)]
    # seed 1 matches the distance of (+1, +1) but not its collisions; seed 3 matches nothing
    assert constant_action_per_seed(pd.DataFrame(rows), "x", signatures) == ["(-1, +1)", "-", "(+1, +1)", "-"]
    assert ", ".join(constant_action_per_seed(pd.DataFrame(rows), "x", signatures)) == "(-1, +1), -, (+1, +1), -"


def test_format_spread_shows_no_spread_for_one_seed():
    import pandas as pd

    from shadowrl.report import analysis

    assert analysis.format_spread(pd.Series([0.95])) == "0.95"
    assert analysis.format_spread(pd.Series([0.9, 1.0])) == "0.95 ± 0.05"
    assert analysis.format_spread(pd.Series([1234.0, 1236.0]), 0) == "1235 ± 1"


def test_compute_by_profile_agrees_with_the_per_experiment_table(tmp_path):
    """The shipped profile's row is the per-experiment table's TOTAL; every row counts only done runs."""
    import os

    from shadowrl.report import tables

    data = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    by_profile = tables.compute_by_profile(data, str(tmp_path)).set_index("profile")
    per_experiment = tables.compute_table("reduced", data, str(tmp_path)).set_index("experiment")
    assert by_profile.loc["reduced", "core_hours"] == per_experiment.loc["TOTAL", "core_hours"]
    assert by_profile.loc["reduced", "runs done"] == per_experiment.loc["TOTAL", "runs"] == 60
    assert (by_profile["runs done"] <= by_profile["runs in profile"]).all()
    rows = by_profile.drop("TOTAL")
    assert abs(by_profile.loc["TOTAL", "core_hours"] - rows.core_hours.sum()) <= 0.005 * len(rows)  # rounded to 0.01 per row
    assert (tmp_path / "tables" / "compute_by_profile.md").exists()


def test_decision_map_counts_positions_with_the_same_action_as_neither():
    """Where both actions agree (within SAME_ACTION_TOL) who acts changes nothing and is rounding noise:
    the shares are taken over the other positions, and the fraction of such positions is reported."""
    import numpy as np

    from shadowrl.tasks.reach_avoid.decision_map import DecisionGrid

    acts = np.array([[True, False], [True, True]])
    grid = DecisionGrid(
        xs=np.arange(2.0),
        ys=np.arange(2.0),
        q_agent=np.array([[2.0, 1.0], [3.0, 3.0]]),
        q_baseline=np.ones((2, 2)),
        agent_acts=acts,
        baseline_blocked=np.array([[True, True], [False, False]]),
        scenario={},
        margin=0.0,
        same_action=np.array([[False, False], [True, False]]),
    )
    st = grid.stats()
    assert st["agent_share_blocked"] == 0.5 and st["agent_share_free"] == 1.0  # the free same-action position is not counted
    assert st["same_action_fraction"] == 0.25 and st["blocked_fraction"] == 0.5


def test_decision_map_of_a_shipped_model_marks_exactly_the_agreeing_actions():
    import os

    import numpy as np

    from shadowrl.report.common import DEFAULT_HEATMAP_SCENARIO
    from shadowrl.report.models import load_model
    from shadowrl.shadow.combined import CombinedPolicy
    from shadowrl.tasks.reach_avoid.decision_map import (
        SAME_ACTION_TOL,
        decision_grid,
        scenario_observations,
    )

    data = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    model, config = load_model("reduced", "q_switch_sparse_eps002", 0, data)
    policy = CombinedPolicy(model)
    grid = decision_grid(policy, DEFAULT_HEATMAP_SCENARIO, config.option("epsilon"), n=21)
    d = policy.decision(scenario_observations(DEFAULT_HEATMAP_SCENARIO, grid.xs, grid.ys, config.option("epsilon")))
    gap = np.abs(d["agent_action"] - d["baseline_action"]).max(axis=1).reshape(grid.same_action.shape)
    assert grid.same_action.any() and (~grid.same_action).any()
    assert (grid.same_action == (gap <= SAME_ACTION_TOL)).all()
    assert np.abs(grid.difference[grid.same_action]).max() < 0.1  # where the actions agree, so do their Q values


def test_interquartile_mean_is_rliables():
    from rliable import metrics

    rng = np.random.default_rng(0)
    for scores in (
        rng.random((5, 1)),
        rng.integers(0, 3, (7, 1)).astype(float),
        rng.random((4, 3)),
        np.array([[0.5]]),
        np.array([[0.0], [1.0], [1.0], [1.0], [0.2], [0.9]]),
    ):
        assert analysis.interquartile_mean(scores) == pytest.approx(float(metrics.aggregate_iqm(scores)), rel=1e-12, abs=1e-15)
    assert analysis.interquartile_mean(np.array([1.0, 2.0, 3.0, 100.0])) == 2.5  # the two middle values of four


def test_a_study_is_read_once_its_runs_are_in_and_is_one_line_before():
    """study.waiting: a finished study's runs are in (every planned run; or, for one that ended short of its plan by its
    own rule or a closed profile, some); a study still running, or not in the data folder, is its one progress line."""
    from shadowrl.report import study

    data = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    assert study.waiting(data, "own_system", "lunar_lander", "ad_screen") == ""  # complete, complete, closed
    assert study.waiting(data, "harm_choice", some=True) == ""  # 16 of 54: the rule decided on them
    assert study.waiting(data, "harm_choice") == ""  # and its profile is closed
    assert study.waiting("no_such_folder", "own_system", "ad_screen") == (
        "`own_system`: 0 of 30 runs done; `python -m shadowrl sweep --profile own_system` resumes.\n\n"
        "`ad_screen`: 0 of 198 runs done; `python -m shadowrl sweep --profile ad_screen` resumes."
    )


def test_a_default_column_never_reads_a_paper_reading_arm():
    """The "does not quite reach" row compares the two defaults (issue 40): the agent-decision arm the paper reads
    (λ = 2, a tanh decision) is refused, and the held-out defaults give the comparison on the same seeds."""
    from shadowrl.experiments import profiles
    from shadowrl.report import reproduction

    paper_ad = profiles.load("reduced").config("agent_decision_sparse_eps002_lam2")
    default_q = profiles.load("q_heldout").config("q_switch_sparse_eps002")
    default_ad = profiles.load("ad_confirm").config("agent_decision_sparse_eps002_lam2-twin_min_invert_linear")
    with pytest.raises(ValueError, match="not the package's default 'agent' learner"):
        reproduction.check_default_arm(paper_ad)
    with pytest.raises(ValueError, match="not the package's default 'q' learner"):
        reproduction.check_default_arm(profiles.load("reduced").config("q_switch_plain_sparse_eps002"))
    rows = []
    for seed in range(5):
        for exp, ret in ((default_q.name, 400.0 + seed), (default_ad.name, 470.0)):
            rows += [
                {"experiment": exp, "seed": seed, "timesteps": 100, "policy": "combined", "return_mean": ret},
                {"experiment": exp, "seed": seed, "timesteps": 100, "policy": "baseline", "return_mean": 200.0},
            ]
    df = pd.DataFrame(rows)
    claim = reproduction.defaults_reach_claim(df, default_q, default_ad)
    assert claim.verdict() == "reproduced" and "agent decision 470.0" in claim.measured
    with pytest.raises(ValueError, match="not the package's default"):
        reproduction.defaults_reach_claim(df.replace(default_ad.name, paper_ad.name), default_q, paper_ad)


def test_the_stored_constant_action_signatures_are_what_the_env_flies_today(tmp_path):
    """The corner actions' signatures are read from ``data/baseline_evaluations/reach_avoid.csv`` (each costs 20,000 env
    steps); the stored rows must still be what the env gives, and computing them into an empty folder stores them once."""
    from shadowrl.report import tables
    from shadowrl.report.models import BASELINE_EVALUATIONS

    shipped = tables.constant_action_signatures(100, [0.02], "data")
    fresh = tables.constant_action_signatures(100, [0.02], str(tmp_path))  # an empty data folder: computed now
    pd.testing.assert_frame_equal(fresh, shipped)
    stored = pd.read_csv(tmp_path / BASELINE_EVALUATIONS / "reach_avoid.csv")
    assert len(stored) == 4 and stored.key.is_unique


def test_a_rendered_table_keeps_its_numbers_in_the_csv(tmp_path):
    """Tables stay numeric until rendered: the CSV, which later code reads, holds the numbers; the Markdown and LaTeX
    hold the cells as a reader sees them ("mean ± std", one seed's value alone)."""
    numbers = pd.DataFrame({"arm": ["a", "b"], **analysis.spread_cells("return", pd.Series([1.0, 3.0])), "seeds": [2, 1]}).assign(
        **{"return": [2.0, 5.0], "return std": [1.0, float("nan")]}
    )
    analysis.write_table(numbers, "t", str(tmp_path), render=lambda df: analysis.render_spreads(df, {"return": 1}))
    back = pd.read_csv(tmp_path / "t.csv")
    assert back["return"].tolist() == [2.0, 5.0] and back["return std"].iloc[0] == 1.0 and pd.isna(back["return std"].iloc[1])
    markdown = (tmp_path / "t.md").read_text()
    assert "2.0 ± 1.0" in markdown and "| 5.0 " in markdown and "std" not in markdown
    assert analysis.format_spread(pd.Series([0.5])) == "0.50" and analysis.format_spread(pd.Series([1.0, 3.0]), 1) == "2.0 ± 1.0"


def test_the_tables_the_readme_reads_hold_numbers_not_text():
    """The README's findings read numbers from these tables, never a number parsed back out of a rendered cell."""
    import os

    from shadowrl.report.reproduction import READINGS, VERDICT_ORDER

    tables = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "figures", "tables")
    read = lambda name: pd.read_csv(os.path.join(tables, f"{name}.csv"))  # noqa: E731
    perf = read("final_performance")
    assert all(pd.api.types.is_float_dtype(perf[c]) for c in ("goal rate", "goal rate std", "return", "agent share"))
    harm = read("do_no_harm")
    assert all(pd.api.types.is_integer_dtype(harm[c]) for c in ("π^c worse than π^b", "π^c better", "seeds compared"))
    calm = read("lunar_lander_calm")
    assert pd.api.types.is_float_dtype(calm["deployed return"]) and pd.api.types.is_float_dtype(calm["π^b return"])
    assert pd.api.types.is_numeric_dtype(read("lunar_lander_calm_paired").episodes_agent_acted)
    summary = read("reproduction_summary")
    for reading in READINGS.values():
        assert set(summary[f"verdict, {reading}"]) <= set(VERDICT_ORDER) | {"—"}
    probe = read("decision_probe")
    assert all(pd.api.types.is_float_dtype(probe[c]) for c in ("saturated at the end", "critic prefers acting"))


def test_counts_render_as_whole_numbers_beside_a_row_still_running():
    """An arm still running has no count, which makes the column float; the others still read "5 of 5", not "5.0 of 5.0"."""
    numbers = pd.DataFrame([analysis.count_cells("seeds above π^b", 5, 5), {}])
    shown = analysis.render_numbers(numbers, {}, ("seeds above π^b",))
    assert shown["seeds above π^b"].iloc[0] == "5 of 5" and pd.isna(shown["seeds above π^b"].iloc[1])
    assert list(shown.columns) == ["seeds above π^b"]
    table = pd.DataFrame([{"arm": "a", **analysis.spread_cells("return", pd.Series([1.0, 3.0])), "π^b": 0.5, **analysis.count_cells("k", 1, 2)}])
    shown = analysis.render_numbers(table, {"return": 1}, ("k",), {"π^b": 2})
    assert shown.iloc[0].to_dict() == {"arm": "a", "return": "2.0 ± 1.0", "π^b": "0.50", "k": "1 of 2"}
    assert analysis.render_numbers(table.iloc[:0], {"return": 1}).empty


def test_pi_b_renders_in_brackets_beside_its_number_and_the_csv_keeps_both():
    """The lander's tables read "ours (π^b's)"; the numbers stay two columns until rendered, in the first one's place."""
    numbers = pd.DataFrame({"arm": ["a"], "return": [283.4], "π^b return": [97.6], "crashes": [3], "π^b crashes": [0], "seed": [5]})
    shown = analysis.render_beside(numbers, {"return (π^b)": ("return", "π^b return", ".0f"), "crashes (π^b)": ("crashes", "π^b crashes", "")})
    assert shown.iloc[0].to_dict() == {"arm": "a", "return (π^b)": "283 (98)", "crashes (π^b)": "3 (0)", "seed": 5}
    tables = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "figures", "tables")
    for name, columns in (("lunar_fix", ("return", "π^b crash", "training crashes")), ("lunar_phases", ("crashed", "π^b return"))):
        shipped = pd.read_csv(os.path.join(tables, f"{name}.csv"))
        assert all(pd.api.types.is_numeric_dtype(shipped[c]) for c in columns), name


def test_the_share_definitions_the_calibration_and_the_screen_hold_numbers():
    from shadowrl.report.reproduction import BELOW_TENTH, render_share_definitions

    definition = "test (pi^c, final)"
    numbers = pd.DataFrame(
        [{"experiment": "e", **analysis.spread_cells(definition, pd.Series([0.0, 0.2])), **analysis.count_cells(definition + BELOW_TENTH, 1, 2)}]
    )
    assert render_share_definitions(numbers).iloc[0].to_dict() == {"experiment": "e", definition: "0.10 ± 0.10 (1 of 2 < 0.1)"}
    tables = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "figures", "tables")
    shares = pd.read_csv(os.path.join(tables, "agent_share_definitions.csv"))
    assert pd.api.types.is_float_dtype(shares[definition]) and pd.api.types.is_integer_dtype(shares[definition + BELOW_TENTH])
    calibration = pd.read_csv(os.path.join(tables, "calibration.csv"))
    assert all(pd.api.types.is_numeric_dtype(calibration[c]) for c in ("step", "paper mean", "band low", "seeds in", "seeds"))
    screen = pd.read_csv(os.path.join(tables, "screening_ad_screen.csv"))
    counts = ("k (ranked runs above π^b)", "frozen runs of", "frozen at π^b", "agent share (all runs)", "agent share (all runs) std")
    assert all(pd.api.types.is_numeric_dtype(screen[c]) for c in counts)
