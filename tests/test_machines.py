"""Shipped runs retrained on another machine, against the copies kept from before (shadowrl/report/machines.py)."""

import os
import shutil

import pandas as pd

from shadowrl.report import machines

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _run(folder, eval_rows, train_rows):
    os.makedirs(folder, exist_ok=True)
    pd.DataFrame(eval_rows).to_csv(os.path.join(folder, "eval.csv"), index=False)
    pd.DataFrame(train_rows).to_csv(os.path.join(folder, "train.csv"), index=False)
    with open(os.path.join(folder, "meta.json"), "w") as f:
        f.write('{"git_commit": "abcdef0123"}')


def _eval(step, combined, baseline=0.5, agent_return=-1.0):
    base = {"return_std": 1.0, "collision_rate": 0.0}
    return [
        {"timesteps": step, "policy": "agent", "return_mean": agent_return, "goal_rate": 0.0, "agent_share": 1.0, **base},
        {"timesteps": step, "policy": "baseline", "return_mean": 1.0, "goal_rate": baseline, "agent_share": 0.0, **base},
        {"timesteps": step, "policy": "combined", "return_mean": 2.0, "goal_rate": combined, "agent_share": 0.4, **base},
    ]


def test_the_first_difference_and_a_flip_of_side_are_found(tmp_path):
    data = str(tmp_path)
    train = [{"episode": e, "timesteps": 10 * e, "return": 1.0, "agent_steps": 2} for e in range(1, 5)]
    drifted = [dict(r, agent_steps=0) if r["episode"] >= 3 else r for r in train]
    _run(os.path.join(data, machines.PREVIOUS_DIR, "p", "exp", "seed_1"), _eval(0, 0.2) + _eval(100, 0.8), train)
    _run(os.path.join(data, "p", "exp", "seed_1"), _eval(0, 0.2) + _eval(100, 0.3, agent_return=-1.5), drifted)
    open(os.path.join(data, "p", "exp", "seed_1", "DONE"), "w").close()
    # a second pair, identical: no difference anywhere
    for root in (os.path.join(data, machines.PREVIOUS_DIR, "p", "exp", "seed_2"), os.path.join(data, "p", "exp", "seed_2")):
        _run(root, _eval(0, 0.2) + _eval(100, 0.9), train)
    open(os.path.join(data, "p", "exp", "seed_2", "DONE"), "w").close()
    table = machines.compare(data).set_index("run")
    first, second = table.loc["p/exp/seed_1"], table.loc["p/exp/seed_2"]
    assert not first["eval.csv identical"] and first["first differing evaluation"] == "step 100, agent"
    assert first["first differing training episode"] == 3 and first["above π^b before"] and not first["above π^b now"]
    assert second["eval.csv identical"] and second["first differing evaluation"] == "" and second["above π^b now"]
    text = machines.summary(machines.compare(data))
    assert "1 of 2 came out with an identical" in text and "In 0 of the 1 that differ" in text and "changed in 1 of 2: p/exp/seed_1" in text
    shutil.rmtree(os.path.join(data, "p", "exp", "seed_2"))  # a replaced run whose rerun has not landed is left out
    assert list(machines.compare(data).run) == ["p/exp/seed_1"]


def test_the_shipped_copies_differ_only_where_a_network_runs():
    """π^b has no network: its evaluations match to the last digit on both machines, so a difference between a
    kept copy and its rerun comes from the networks' rounding, not from the env, the test set or the baseline."""
    from shadowrl.experiments.cache import run_dir

    data = os.path.join(ROOT, "data")
    table = machines.compare(data)
    assert len(machines.previous_runs(data)) >= 2 and len(table) >= 1
    for key in machines.previous_runs(data):
        if str(key) not in set(table.run):
            continue
        before = pd.read_csv(os.path.join(run_dir(os.path.join(data, machines.PREVIOUS_DIR), key), "eval.csv"))
        now = pd.read_csv(os.path.join(run_dir(data, key), "eval.csv"))
        b, n = (df[df.policy == "baseline"].reset_index(drop=True)[machines.NUMBERS] for df in (before, now))
        pd.testing.assert_frame_equal(b, n, check_exact=True)
