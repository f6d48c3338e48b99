"""The calibration verdict (issue 25) follows the rule written before its runs (docs/decisions.md)."""

import pandas as pd
import pytest

from shadowrl.report import calibration
from shadowrl.report.calibration import JUDGED


def _table(values_by_step, experiment="agent_only_dense_eps02", mean=0.3, std=0.1):
    rows = []
    for step, values in values_by_step.items():
        for seed, v in zip((5, 6, 7), values):
            low, high = max(0.0, mean - 2 * std), min(1.0, mean + 2 * std)
            rows.append(
                {
                    "experiment": experiment,
                    "step": step,
                    "seed": seed,
                    "goal rate": v,
                    "paper mean": mean,
                    "paper std": std,
                    "band low": low,
                    "band high": high,
                    "position": calibration._position(v, low, high),
                    "judged": step in JUDGED,
                }
            )
    return pd.DataFrame(rows)


@pytest.mark.parametrize(
    "values, expected",
    [
        ({s: (0.3, 0.25, 0.05) for s in JUDGED}, "tracks the paper"),  # 2 of 3 in the band [0.1, 0.5] at every judged step
        ({s: (0.0, 0.05, 0.3) for s in JUDGED}, "below the paper"),
        ({JUDGED[0]: (0.9, 0.8, 0.3), JUDGED[1]: (0.9, 0.8, 0.3), JUDGED[2]: (0.3, 0.3, 0.3)}, "above the paper"),
        ({JUDGED[0]: (0.0, 0.0, 0.3), JUDGED[1]: (0.3, 0.3, 0.0), JUDGED[2]: (0.9, 0.9, 0.3)}, "partly"),
    ],
)
def test_verdict_follows_the_declared_rule(values, expected):
    assert calibration.verdict(_table(values), "agent_only_dense_eps02") == expected


def test_an_incomplete_calibration_gets_no_verdict():
    """No verdict before every seed reached every judged step, however the seeds in hand lie: the study is closed with all
    of them there (before, it was its progress line), so fewer is an error."""
    above = _table({s: (0.9, 0.9, 0.3) for s in JUDGED})
    with pytest.raises(ValueError, match="2 of 3 seeds have reached every judged step; the calibration is closed"):
        calibration.verdict(above[above.seed != 7], "agent_only_dense_eps02")
    assert calibration.verdict(above, "agent_only_dense_eps02") == "above the paper"
    with pytest.raises(ValueError, match="0 of 3 seeds"):
        calibration.verdict(pd.DataFrame(), "q_switch_plain_sparse_eps002")


def test_summary_lists_every_seed_and_the_band():
    numbers = calibration.SUMMARY.numbers(calibration.by_step(_table({JUDGED[0]: (0.3, 0.0, 0.9)})))
    first = numbers.iloc[0]
    assert first["band low"] == pytest.approx(0.1) and (first["seeds in"], first["seeds below"], first["seeds above"], first.seeds) == (1, 1, 1, 3)
    row = calibration.SUMMARY.render(numbers).iloc[0]
    assert (row["band"], row["ours per seed"], row["seeds in / below / above"]) == ("0.100-0.500", "0.30, 0.00, 0.90", "1 / 1 / 1 of 3")
    assert (row.step, row.judged) == (f"{JUDGED[0]:,}", "yes")


def _both(agent_values, q_values):
    return pd.concat([_table(agent_values, calibration.AGENT), _table(q_values, calibration.Q_SWITCH)], ignore_index=True)


ABOVE, BELOW, IN, PARTLY = (
    {s: (0.9, 0.9, 0.3) for s in JUDGED},
    {s: (0.0, 0.0, 0.3) for s in JUDGED},
    {s: (0.3, 0.3, 0.0) for s in JUDGED},
    {JUDGED[0]: (0.0, 0.0, 0.3), JUDGED[1]: (0.3, 0.3, 0.0), JUDGED[2]: (0.9, 0.9, 0.3)},
)


@pytest.mark.parametrize(
    "agent, q_switch, says, not_says",
    [
        (BELOW, BELOW, [calibration.READINGS["both below"]], ["only the"]),
        (BELOW, IN, [calibration.READINGS[calibration.AGENT + " below"], f"`{calibration.Q_SWITCH}` tracks the paper"], ["both below"]),
        (
            ABOVE,
            BELOW,
            [calibration.READINGS[calibration.Q_SWITCH + " below"], f"`{calibration.AGENT}` " + calibration.READINGS["above the paper"]],
            ["both below", "only the agent"],
        ),
        (ABOVE, PARTLY, [f"`{calibration.AGENT}` above", f"`{calibration.Q_SWITCH}` partly"], ["below"]),
        (IN, IN, [f"`{calibration.AGENT}` tracks", f"`{calibration.Q_SWITCH}` tracks"], ["below", "above the paper:"]),
    ],
)
def test_the_reading_is_the_one_written_before_the_runs_for_those_verdicts(agent, q_switch, says, not_says):
    text = calibration.reading(_both(agent, q_switch))
    assert text.startswith("What the verdicts say, by the readings written before the runs")
    for part in says:
        assert part in text
    for part in not_says:
        assert part not in text


def test_a_seed_in_the_band_by_deploying_pi_b_is_named():
    """paper_ddpg's plain Q switch, seed 7: its π^c's final test return is π^b's, with the agent on under 1 % of the
    steps, so 'in the band' there is π^b's goal rate; the report names it, and names no agent-only seed."""
    import os

    from shadowrl.report import calibration

    data = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    assert calibration.deploys_baseline(data, "q_switch_plain_sparse_eps002") == [7]
    assert calibration.deploys_baseline(data, "agent_only_dense_eps02") == []


def test_the_literal_column_reads_the_papers_ddpg_once_a_pair_of_agent_only_arms_is_in():
    """Issue 50: an agent-only claim found in the literal runs' claims reads them in the paper's column, with their own
    verdict and seeds; the package's runs move to the default column; the other claims keep their columns."""
    from shadowrl.report import reproduction

    claims = pd.read_csv("figures/tables/reproduction.csv")
    empty = pd.DataFrame(columns=["variant", "experiment"])
    before = reproduction.summary_table(claims, empty, pd.DataFrame(columns=["variant", "claim", "verdict", "seeds"]), "v")
    sparse = next(c for c in claims.claim if c.startswith("Agent-only") and "sparse" in c)
    literal = claims[claims.claim == sparse].assign(measured="π^a goal rate 0.00", verdict="reproduced")
    literal.iloc[0, 2] = "5 of 5"
    after = reproduction.summary_table(claims, empty, pd.DataFrame(columns=["variant", "claim", "verdict", "seeds"]), "v", literal=literal)
    old, new = before.set_index("claim").loc[sparse], after.set_index("claim").loc[sparse]
    assert new["ours, the paper's reading"] == f"π^a goal rate 0.00 ({reproduction.LITERAL_AGENT_ONLY})"
    assert (new["verdict, the paper's reading"], new["seeds, the paper's reading"]) == ("reproduced", "5 of 5")
    assert new["ours, the package's default"] == old["ours, the paper's reading"]
    assert new["verdict, the package's default"] == old["verdict, the paper's reading"]
    untouched = after.claim != sparse
    pd.testing.assert_frame_equal(after[untouched].reset_index(drop=True), before[untouched].reset_index(drop=True))


def test_a_shadow_claim_under_the_papers_ddpg_changes_the_papers_column_only():
    """Issue 50 (decision 0048): a shadow-mode claim found in the literal runs reads them in the paper's column; its
    default column stays the library default's own runs."""
    from shadowrl.report import reproduction

    claims = pd.read_csv("figures/tables/reproduction.csv")
    empty = pd.DataFrame(columns=["variant", "experiment"])
    none = pd.DataFrame(columns=["variant", "claim", "verdict", "seeds"])
    before = reproduction.summary_table(claims, empty, none, "v")
    plain = next(c for c in claims.claim if c.startswith("Q switch, sparse") and "plain rule" in c)
    literal = claims[claims.claim == plain].assign(measured="π^c goal rate 0.12", verdict="not reproduced")
    after = reproduction.summary_table(claims, empty, none, "v", literal=literal)
    q = next(c for c in before.claim if c.startswith("Q switch, sparse"))
    old, new = before.set_index("claim").loc[q], after.set_index("claim").loc[q]
    assert new["ours, the paper's reading"] == f"π^c goal rate 0.12 ({reproduction.LITERAL_SHADOW})"
    assert new["verdict, the paper's reading"] == "not reproduced"
    assert (new["ours, the package's default"], new["verdict, the package's default"]) == (
        old["ours, the package's default"],
        old["verdict, the package's default"],
    )
    assert new["ours, the paper's reading"] != old["ours, the paper's reading"]


def test_the_literal_claims_read_only_complete_experiments_of_both_literal_profiles():
    """An experiment of ``paper_literal`` or ``paper_literal_shadow`` counts once every seed is in: the shipped data's
    complete sparse pair gives its claim, and the dense pair, still training, gives none."""
    import os

    from shadowrl.report import reproduction

    data = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    literal = reproduction.literal_claims(data)
    assert literal is not None
    assert any(c.startswith("Agent-only (no shadow mode) with a sparse") for c in literal.claim)
    dense_done = all(
        os.path.exists(os.path.join(data, "paper_literal", f"agent_only_dense_{e}-sb3_2_2", f"seed_{s}", "DONE"))
        for e in ("eps002", "eps02")
        for s in range(5)
    )
    assert any(c.startswith("Agent-only with a dense") for c in literal.claim) == dense_done


def test_the_literal_shadow_arms_progress_is_said_once_a_run_is_in(monkeypatch, tmp_path):
    """Decision 0048's shadow arms: no sentence before their first run; then their progress, and which claims read them."""
    import pandas as pd

    assert calibration.shadow_sentence(str(tmp_path), None) == ""  # no run in: nothing said
    monkeypatch.setattr(calibration.analysis, "done_runs", lambda prof, data_dir: [("x", 0, "somewhere")])
    monkeypatch.setattr(calibration, "runs_done", lambda prof, data_dir: "1 of 20 runs are done")
    monkeypatch.setattr(calibration.study, "progress", lambda prof, data_dir: (1, 20))  # the settings table waits for all 20
    text = calibration.shadow_sentence("data", None)
    assert "reads a shadow claim from them once all of its runs are in (profile `paper_literal_shadow`: 1 of 20 runs are done)." in text
    one = pd.DataFrame({"claim": ["Agent-only x", "Q switch, sparse ε=0.02 (the paper's plain rule): y"]})
    assert "the literal column reads them for 1 claim (" in calibration.shadow_sentence("data", one)


def test_each_literal_shadow_claim_says_whether_the_ddpg_settings_decide_it():
    """Decision 0048's outcomes, written before the runs: a literal shadow claim whose verdict stays under the paper's
    DDPG says the settings do not decide it at 10⁵; one that changes says they do; one the paper's curve fixes (not
    testable at this budget under both) is neither."""
    import os

    from shadowrl.report import calibration, reproduction
    from shadowrl.report.common import paper_curves_or_none

    data = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
    curves = paper_curves_or_none(data)
    shipped = pd.read_csv(os.path.join(os.path.dirname(data), "figures", "tables", "reproduction.csv"))  # as REPRODUCTION.md shows it
    table = calibration.shadow_settings(shipped, reproduction.literal_claims(data, curves))
    assert len(table) == 6 and not table.claim.str.startswith("Agent-only").any()
    for row in table.itertuples(index=False):
        before, after = row[1].split(":")[0], row[2].split(":")[0]
        key = "shadow fixed" if before == after == reproduction.NOT_TESTABLE else "shadow stays" if before == after else "shadow changes"
        assert row[3] == calibration.DDPG_READINGS[key], row
    assert table["what it says"].nunique() == 3  # the shipped runs hold both outcomes, and verdicts the paper's curve fixes
