"""The agent-decision screening's criterion (docs/decisions.md), on synthetic eval rows."""

from __future__ import annotations

import pandas as pd

from shadowrl import screening
from shadowrl.screening import CONTROL

DENSE, SPARSE, LAM2 = "agent_decision_dense_eps02", "agent_decision_sparse_eps002", "agent_decision_sparse_eps002_lam2"
STEPS = (40_000, 45_000, 50_000)


def _rows(variant: str, exp: str, seed: int, goal: float, shares: tuple[float, float, float], base: float = 0.5) -> list[dict]:
    rows = []
    for t, share in zip(STEPS, shares):
        rows.append(dict(variant=variant, experiment=exp, seed=seed, timesteps=t, policy="combined", goal_rate=goal, agent_share=share))
        rows.append(dict(variant=variant, experiment=exp, seed=seed, timesteps=t, policy="baseline", goal_rate=base, agent_share=0.0))
    return rows


def _variant(name: str, goals: dict[tuple[str, int], float], shares=(0.3, 0.2, 0.1)) -> list[dict]:
    return [r for (exp, seed), g in goals.items() for r in _rows(name, exp, seed, g, shares)]


def _full(name: str, good: set[tuple[str, int]], shares=(0.3, 0.2, 0.1)) -> list[dict]:
    return _variant(name, {(e, s): 0.9 if (e, s) in good else 0.5 for e in (DENSE, SPARSE, LAM2) for s in (0, 1, 2)}, shares)


def test_per_run_delta_and_frozen():
    df = pd.DataFrame(_rows("v", DENSE, 0, 0.8, (0.2, 0.1, 0.0)) + _rows("v", DENSE, 1, 0.5, (0.0, 0.0, 0.0))
                      + _rows("v", DENSE, 2, 0.0, (1.0, 1.0, 1.0)) + _rows("v", LAM2, 0, 0.5, (1.0, 0.0, 0.0)))
    runs = screening.per_run(df).set_index(["experiment", "seed"])
    assert runs.loc[(DENSE, 0), "delta"] == 0.8 - 0.5
    assert list(runs.frozen) == [False, True, True, False]  # frozen only when all of the last three are 0, or all 1


def test_summary_qualification_needs_complete_k3_and_beating_the_control():
    good3 = {(DENSE, 0), (DENSE, 2), (LAM2, 1)}
    rows = (_full(CONTROL, set(), shares=(0.0, 0.0, 0.0)) + _full("winner", good3) + _full("two", {(DENSE, 0), (LAM2, 0)})
            + _variant("partial", {(DENSE, 0): 0.9, (DENSE, 1): 0.9, (DENSE, 2): 0.9}))
    table = screening.summary(pd.DataFrame(rows), expected_runs=9, variants=["winner", "two", "partial", "unstarted"]).set_index("variant")
    assert bool(table.loc["winner", "qualifies"]) and table.loc["winner", "k (ranked runs above π^b)"] == "3 of 6"
    assert not table.loc["two", "qualifies"]  # k = 2 < 3
    assert not table.loc["partial", "qualifies"]  # 3 of 3 ranked runs above, but not complete
    assert not table.loc[CONTROL, "qualifies"]
    assert table.loc[CONTROL, "frozen runs"] == "9 of 9"
    assert table.loc["unstarted", "stage"] == "not started" and table.loc["unstarted", "runs"] == 0
    assert list(table.index[:2]) == ["winner", "two"]  # complete variants first, by k


def test_stage_of_the_staged_screen():
    def stage(goals):
        return screening.stage(screening.per_run(pd.DataFrame(_variant("v", goals))), expected_runs=9)

    assert stage({(DENSE, 0): 0.9}) == "probe running (1 of 2)"
    assert stage({(DENSE, 0): 0.5, (LAM2, 0): 0.2}).startswith("dropped at the probe (0 of 2")
    assert stage({(DENSE, 0): 0.5, (LAM2, 0): 0.7}).startswith("passed the probe (1 of 2); stage 2: 2 of 9")
    assert stage({(DENSE, 1): 0.9, (LAM2, 1): 0.9}) == "probe running (0 of 2)"  # the probe is seed 0's runs
    assert stage({(e, s): 0.5 for e in (DENSE, SPARSE, LAM2) for s in (0, 1, 2)}) == "complete"
