"""The throughput benchmark compares what its rows name: the plain-rule Q switch has plain DDPG's networks."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from shadowrl.shadow.q_switch import Q_SWITCH_PRESETS, QSwitchRule


def _bench():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_throughput.py"
    spec = importlib.util.spec_from_file_location("bench_throughput", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _shapes(module) -> list[tuple[int, ...]]:
    return [tuple(p.shape) for p in module.parameters()]


def test_plain_rule_row_has_plain_ddpg_networks_and_the_paper_rule():
    built = {name: make() for name, make in _bench().variants([8, 8]).items()}
    plain, q_plain = built["plain DDPG"], built["Q switch, plain rule"]
    assert q_plain.q_rule == QSwitchRule()
    assert q_plain.critic.n_critics == plain.critic.n_critics == 1
    assert _shapes(q_plain.critic) == _shapes(plain.critic)
    assert _shapes(q_plain.actor) == _shapes(plain.actor)
    default = built["Q switch, default (twin min, 2 critics)"]
    preset = Q_SWITCH_PRESETS["default"]
    assert (default.q_rule.bootstrap, default.q_rule.reduction, default.critic.n_critics) == (
        preset["q_bootstrap"],
        preset["q_reduction"],
        preset["n_critics"],
    )
    margin = built["Q switch, switch target + margin"]
    assert (margin.q_rule.bootstrap, margin.q_rule.margin, margin.critic.n_critics) == ("switch", 10.0, 1)


def test_results_are_appended_under_one_header_with_where_they_were_measured(tmp_path):
    import pandas as pd

    bench, out = _bench(), str(tmp_path / "sweep_scaling.csv")
    bench._append(out, ["one_worker_steps_per_s", "scaling_ratio"], [["75.10", "0.9420"]])
    bench._append(out, ["one_worker_steps_per_s", "scaling_ratio"], [["70.00", "0.9100"], ["71.00", "0.9200"]])
    table = pd.read_csv(out)
    assert list(table.columns) == ["one_worker_steps_per_s", "scaling_ratio", "machine", "commit", "date"]
    assert list(table.scaling_ratio) == [0.942, 0.91, 0.92] and table.commit.notna().all()
    assert bench._beside("benchmarks/results/throughput.csv", "switch_work.csv") == "benchmarks/results/switch_work.csv"
