import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
import yaml
from rich.console import Console

from shadowrl.cli import main as cli_main
from shadowrl.experiments import cache, profiles, registry
from shadowrl.experiments.config import ExperimentConfig, field_docs
from shadowrl.experiments.plan import plan
from shadowrl.experiments.sweep import sweep

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TWO = ["agent_only_sparse_eps002", "q_switch_sparse_eps002"]


@pytest.mark.parametrize(
    "field, value",
    [
        ("switch", "both"),
        ("algo", "a2c"),
        ("task", "cartpole"),
        ("task_options", {"reward": "shaped"}),
        ("task_options", {"epsilon": 0}),
        ("task_options", {"goal_radius": 0.1}),
        ("lam", -1),
        ("eta", 2),
        ("jsrl_stages", 0),
        ("residual_scale", -1.0),
        ("batch_size", 0),
        ("n_critics", 0),
        ("net_arch", [0]),
        ("total_steps", 0),
        ("eval_every", 1.5),
        ("test_episodes", -3),
        ("seeds", [1, 1]),
        ("seeds", []),
        ("q_margin", -1),
        ("q_bootstrap", "x"),
        ("gamma", 0),
        ("tau", 2),
        ("learning_rate", 0),
        ("action_noise", -0.1),
        ("name", "a b"),
        ("t_train", {"dist": "weird"}),
        ("t_train", {"lo": 1}),
        ("save_model", "yes"),
        ("obs_rescale", 1),
    ],
)
def test_config_errors_name_the_field(field, value):
    """By the flat name a profile, the CLI and ``meta.json`` use (each setting checked where it applies)."""
    where = {"lam": {"switch": "agent"}, "eta": {"switch": "agent"}, "jsrl_stages": {"switch": "none", "peer": "jsrl_curriculum"}}
    where["residual_scale"] = {"switch": "none", "peer": "residual"}
    with pytest.raises(ValueError, match=f"ExperimentConfig.{field}"):
        ExperimentConfig.from_dict({"name": "x", **where.get(field, {}), field: value})


def test_a_config_holds_the_settings_of_what_it_runs_only():
    """Grouped settings (issue 41): SB3's own, the Q switch's, the agent switch's, the peer's. A switch's group is filled
    with its defaults where that switch runs and cannot be set where it does not; flat names build the same config."""
    from shadowrl.experiments.settings import AgentSwitchSettings, PeerSettings, QSwitchSettings, SB3Settings

    q = ExperimentConfig(name="x", switch="q", q=QSwitchSettings(margin=3.0), sb3=SB3Settings(batch_size=64))
    assert q == ExperimentConfig.from_dict({"name": "x", "switch": "q", "q_margin": 3.0, "batch_size": 64})
    assert q.agent is None and q.peer is None and q.q_rule.margin == 3.0
    assert ExperimentConfig(name="x", switch="agent").agent == AgentSwitchSettings() and ExperimentConfig(name="x", switch="agent").q is None
    with pytest.raises(ValueError, match=r"ExperimentConfig.q must be None unless switch='q'"):
        ExperimentConfig(name="x", switch="agent", q=QSwitchSettings())
    with pytest.raises(ValueError, match=r"ExperimentConfig.agent must be None unless switch='agent'"):
        ExperimentConfig(name="x", switch="none", agent=AgentSwitchSettings(lam=1.0))
    with pytest.raises(ValueError, match=r"ExperimentConfig.peer must be None unless switch='none'"):
        ExperimentConfig(name="x", switch="q", peer=PeerSettings("residual"))
    with pytest.raises(ValueError, match=r"ExperimentConfig.jsrl_max_horizon must be 50 \(its default\) unless a peer is set"):
        ExperimentConfig.from_dict({"name": "x", "switch": "none", "jsrl_max_horizon": 10})
    assert q.replace(q_margin=1.0).q.margin == 1.0 and q.replace(q=QSwitchSettings(reduction="min")).q.reduction == "min"


def test_the_flat_form_lists_every_setting_once_in_its_order():
    """``to_dict`` (meta.json, the hash, ``show``) keeps the order and names of the fields before they were grouped."""
    from shadowrl.experiments.config import FLAT_ORDER, TOP_LEVEL
    from shadowrl.experiments.settings import FLAT

    assert len(FLAT_ORDER) == len(set(FLAT_ORDER)) and set(FLAT_ORDER) == set(TOP_LEVEL) | set(FLAT)
    for config in registry.ALL_EXPERIMENTS.values():
        assert list(config.to_dict()) == list(FLAT_ORDER) and ExperimentConfig.from_dict(config.to_dict()) == config


def test_task_errors_name_the_task_the_option_and_the_known_values():
    with pytest.raises(
        ValueError,
        match=r"ExperimentConfig.task must be one of \['cstr', 'lunar_lander', 'mountain_car', 'pendulum', 'reach_avoid'\], got 'cartpole'",
    ):
        ExperimentConfig(name="x", task="cartpole")
    with pytest.raises(ValueError, match=r"task 'reach_avoid' has no option\(s\) \['goal_radius'\]; known: \[.*'epsilon'"):
        ExperimentConfig(name="x", task_options={"goal_radius": 0.1})
    with pytest.raises(ValueError, match="task_options of task 'reach_avoid': epsilon must be a finite number > 0"):
        ExperimentConfig(name="x", task_options={"epsilon": -1})
    with pytest.raises(ValueError, match="task 'pendulum' has no option"):
        ExperimentConfig(name="x", task="pendulum", task_options={"epsilon": 0.2})


def test_task_options_merge_on_replace_and_legacy_configs_still_load():
    cfg = registry.get("agent_decision_dense_eps02")
    assert cfg.task == "reach_avoid" and cfg.option("epsilon") == 0.2 and cfg.option("reward") == "dense"
    moved = cfg.replace(task_options={"obstacle_prob": 0.5})
    assert moved.option("epsilon") == 0.2 and moved.option("obstacle_prob") == 0.5
    assert cfg.replace(task="pendulum").task_options == {"g": 10.0, "k_p": 2.0, "k_d": 0.5}
    # the meta.json of a run made before tasks existed
    legacy = {k: v for k, v in cfg.to_dict().items() if k not in ("task", "task_options")}
    legacy.update(reward="dense", epsilon=0.2, env_kwargs={})
    assert ExperimentConfig.from_dict(legacy) == cfg


def test_ppo_is_not_allowed_with_q_switch():
    with pytest.raises(ValueError, match="algo"):
        ExperimentConfig(name="x", switch="q", algo="ppo")


def test_every_field_is_documented():
    import dataclasses

    from shadowrl.experiments.config import FLAT_ORDER

    docs = field_docs()
    assert list(docs) == list(FLAT_ORDER) and all(docs.values())
    assert "returns" not in docs and {f.name for f in dataclasses.fields(ExperimentConfig)} - {"sb3", "q", "agent", "peer", "explicit"} <= set(docs)


def test_config_roundtrip_and_replace():
    cfg = registry.get("q_switch_sparse_eps002")
    assert ExperimentConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ValueError, match="unknown ExperimentConfig field"):
        cfg.replace(steps=10)


def test_registry_covers_the_paper():
    names = set(registry.EXPERIMENTS)
    for fig, needed in registry.FIGURES.items():
        assert set(needed) <= names, fig
    assert registry.get(registry.HEATMAP_EXPERIMENT).save_model
    with pytest.raises(ValueError, match="unknown experiment"):
        registry.get("nope")


@pytest.mark.parametrize("name", ["smoke", "quick", "reduced", "paper", "obs_rescale"])
def test_profiles_load(name):
    prof = profiles.load(name)
    assert len(prof.configs()) == len(registry.EXPERIMENTS)
    if name == "paper":
        assert prof.config("q_switch_sparse_eps002").total_steps == 800_000 and len(prof.config("q_switch_sparse_eps002").seeds) == 5
    if name == "obs_rescale":
        assert all(c.obs_rescale for c in prof.configs())
    if name == "reduced":
        assert prof.config("q_switch_sparse_eps002").total_steps >= 100_000 and len(prof.config("q_switch_sparse_eps002").seeds) == 5


def test_planned_runs_count_every_run_group_or_one_variants(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(
        "name: p\nexperiments: [agent_decision_dense_eps02, agent_decision_sparse_eps002]\ndefaults: {seeds: [5, 6, 7]}\n"
        "overrides: {agent_decision_sparse_eps002: {seeds: [5]}}\n"
        "variants: {a: {algo: td3}, b: {n_critics: 2}}\nvariant_experiments: {b: [agent_decision_dense_eps02]}\n"
    )
    prof = profiles.load(str(path))
    # a: both experiments (3 + 1 seeds); b: the dense one alone (3)
    assert (prof.planned_runs(), prof.planned_runs("a"), prof.planned_runs("b")) == (7, 4, 3)
    with pytest.raises(ValueError, match="no variant 'c'"):
        prof.planned_runs("c")


@pytest.mark.parametrize(
    "content, message",
    [
        ("name: x\ndefaults: {total_steps: -5}\n", "total_steps"),
        ("name: x\ndefault: {}\n", "unknown key"),
        ("defaults: {}\n", "missing key 'name'"),
        ("name: x\ndefaults: {}\noverrides: {nope: {}}\n", "unknown experiment"),
        ("name: x\ndefaults: {stepz: 1}\n", "stepz"),
        ("name: [x\n", "invalid YAML"),
    ],
)
def test_bad_profile_yaml(tmp_path, content, message):
    path = tmp_path / "p.yaml"
    path.write_text(content)
    with pytest.raises(ValueError, match=message):
        profiles.load(str(path))


def test_smoke_sweep_then_resume_skips_done_runs(tmp_path, capsys):
    data = str(tmp_path / "data")
    result = sweep("smoke", TWO, workers=2, data_dir=data)
    assert result.ok and len(result.finished) == 2
    prof = profiles.load("smoke")
    assert [s for _, s in plan(prof, TWO, data)] == ["done", "done"]
    run = os.path.join(data, "smoke", "q_switch_sparse_eps002", "seed_0")
    meta = json.load(open(os.path.join(run, "meta.json")))
    assert meta["config"]["name"] == "q_switch_sparse_eps002" and meta["steps"] == 300 and meta["torch_threads"] == 1
    assert meta["cpu_model"] and meta["cpu_capability"] == __import__("torch").backends.cpu.get_cpu_capability()
    assert {"git_commit", "versions", "host", "wall_time_s", "steps_per_s"} <= set(meta)
    assert meta["counterfactual"] == "reset seed and episode noise"  # a run of the mended logger says so (report.lunar_lander)
    assert os.path.exists(os.path.join(run, "model.zip"))  # save_model experiment
    assert not os.path.exists(os.path.join(data, "smoke", "agent_only_sparse_eps002", "seed_0", "model.zip"))
    # Corrupt one run: the rerun trains only that one.
    os.remove(os.path.join(run, "eval.csv"))
    assert cache.status(data, cache.RunKey("smoke", "q_switch_sparse_eps002", 0), prof.config("q_switch_sparse_eps002")) == "corrupt"
    result = sweep("smoke", TWO, workers=1, data_dir=data)
    assert result.finished == ["smoke/q_switch_sparse_eps002/seed_0"] and result.skipped == ["smoke/agent_only_sparse_eps002/seed_0"]
    err = capsys.readouterr().err
    assert "skip smoke/agent_only_sparse_eps002/seed_0 (done)" in err and "run  smoke/q_switch_sparse_eps002/seed_0 (corrupt)" in err


def test_time_limit_defers_the_runs_expected_to_end_past_it(tmp_path, capsys):
    """A sweep that must end in time starts only the runs its done runs say will fit; the next sweep resumes the rest."""
    from shadowrl.experiments.plan import expected_wall_times

    data = str(tmp_path / "data")
    prof = tmp_path / "two_seeds.yaml"
    prof.write_text(
        yaml.safe_dump({"name": "budget", "defaults": {**yaml.safe_load(open(profiles.load("smoke").path))["defaults"], "seeds": [0, 1]}})
    )
    assert expected_wall_times(profiles.load(str(prof)), data) == {}
    assert sweep(str(prof), TWO, workers=1, data_dir=data, seeds=[0]).ok
    slow = os.path.join(data, "budget", TWO[0], "seed_0", "meta.json")
    meta = json.load(open(slow))
    json.dump({**meta, "wall_time_s": 10_000.0}, open(slow, "w"))  # as if the first experiment's runs took hours
    expected = expected_wall_times(profiles.load(str(prof)), data)
    assert expected[TWO[0]] == 10_000.0 and expected[TWO[1]] < 600
    capsys.readouterr()
    assert cli_main(["status", "--profile", str(prof), "--data-dir", data, "--seeds", "1", "--experiments", *TWO]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "expected min" in out and " 167 " in out and "expected for the runs left: 2.8 core-hours" in out
    wide = Console(stderr=True, width=400)  # one log line per message, unwrapped
    result = sweep(str(prof), TWO, workers=1, data_dir=data, time_limit_s=600, console=wide)
    assert result.ok and result.deferred == [f"budget/{TWO[0]}/seed_1"] and result.finished == [f"budget/{TWO[1]}/seed_1"]
    err = capsys.readouterr().err
    assert f"defer budget/{TWO[0]}/seed_1: expected 167 min" in err and "1 deferred past the time limit" in err
    result = sweep(str(prof), TWO, workers=1, data_dir=data)  # no limit: the deferred run trains
    assert result.finished == [f"budget/{TWO[0]}/seed_1"] and not result.deferred


def test_runs_start_longest_expected_first(tmp_path, capsys):
    """With done runs to estimate from, the longest expected run starts first; with none, the plan's order holds."""
    data = str(tmp_path / "data")
    prof = tmp_path / "two_seeds.yaml"
    prof.write_text(yaml.safe_dump({"name": "order", "defaults": {**yaml.safe_load(open(profiles.load("smoke").path))["defaults"], "seeds": [0, 1]}}))
    result = sweep(str(prof), TWO, workers=1, data_dir=data, seeds=[0])
    assert result.finished == [f"order/{name}/seed_0" for name in TWO]  # no estimate yet: plan order
    slow = os.path.join(data, "order", TWO[1], "seed_0", "meta.json")
    json.dump({**json.load(open(slow)), "wall_time_s": 10_000.0}, open(slow, "w"))
    wide = Console(stderr=True, width=400)
    capsys.readouterr()
    result = sweep(str(prof), TWO, workers=1, data_dir=data, seeds=[1], console=wide)
    assert result.finished == [f"order/{name}/seed_1" for name in reversed(TWO)]
    assert f"start order/{TWO[1]}/seed_1 (expected 167 min)" in capsys.readouterr().err
    # A profile with no done run of its own (a follow-up's first sweep) is estimated from every finished run's throughput,
    # so a time limit holds for it too.
    from shadowrl.experiments.plan import expected_wall_times

    fresh = tmp_path / "fresh.yaml"
    fresh.write_text(prof.read_text().replace("name: order", "name: fresh"))
    rates = [json.load(open(os.path.join(data, "order", name, f"seed_{seed}", "meta.json")))["steps_per_s"] for name in TWO for seed in (0, 1)]
    expected = expected_wall_times(profiles.load(str(fresh)), data)
    assert expected and all(v == pytest.approx(300 / (sum(rates) / len(rates))) for v in expected.values())
    result = sweep(str(fresh), TWO, workers=1, data_dir=data, seeds=[0], time_limit_s=1e-3)
    assert not result.finished and len(result.deferred) == 2


def _finished_run(data, profile, experiment, seed, hashed_config=None, **meta):
    """A finished run's files without training: ``DONE`` (with ``hashed_config``'s hash, if given), stand-ins for its
    results, and ``meta.json`` holding ``meta``: enough for the sweep's estimates, which read only these."""
    run = data / profile / experiment / f"seed_{seed}"
    run.mkdir(parents=True)
    (run / cache.DONE).write_text(json.dumps({"config_hash": cache.config_hash(hashed_config) if hashed_config else ""}))
    for name in ("eval.csv", "train.csv", "model.zip"):
        (run / name).write_text("x")
    (run / "meta.json").write_text(json.dumps(meta))


def test_a_first_sweep_is_estimated_from_runs_of_its_own_task_and_algorithm(tmp_path):
    """A profile with no done run borrows the throughput of finished runs that share its task and algorithm; a
    lunar-lander TD3 step costs several reach-avoid DDPG steps, so the mean of every run would promise too much."""
    from shadowrl.experiments.plan import expected_wall_times

    data = tmp_path / "data"

    def finished(profile, experiment, task, algo, rate):
        _finished_run(data, profile, experiment, 0, steps_per_s=rate, config={"task": task, "algo": algo})

    finished("reduced", "agent_only_dense_eps02", "reach_avoid", "ddpg", 100.0)
    lunar = profiles.load("lunar_lander")
    assert all(v == pytest.approx(c.total_steps / 100.0) for c, v in zip(lunar.configs(), expected_wall_times(lunar, str(data)).values()))
    finished("lunar_choice", "lunar_calm_q_switch", "lunar_lander", "td3", 20.0)
    finished("lunar_choice", "lunar_calm_agent_decision", "lunar_lander", "td3", 30.0)
    expected = expected_wall_times(lunar, str(data))
    assert set(expected) == set(lunar.names()) and all(v == pytest.approx(c.total_steps / 25.0) for c, v in zip(lunar.configs(), expected.values()))


def test_estimates_read_the_runs_made_on_this_machine_where_there_are_any(tmp_path):
    """A sweep on a new machine is estimated from the runs made on its CPU model once it has one, not from the
    mean over machines: after a machine twice as fast, that mean would defer runs that fit the time limit."""
    from shadowrl.experiments import machine
    from shadowrl.experiments.plan import expected_wall_times

    data = tmp_path / "data"
    lunar = profiles.load("lunar_lander")
    first, other = lunar.names()[0], lunar.names()[1]

    def done(profile, experiment, seed, cpu_model, wall_time_s, steps_per_s):
        # the profile's own runs carry its config hash, so the cache counts them done; the others are only read for throughput
        _finished_run(
            data,
            profile,
            experiment,
            seed,
            profiles.load(profile).config(experiment) if profile == lunar.name else None,
            cpu_model=cpu_model,
            wall_time_s=wall_time_s,
            steps_per_s=steps_per_s,
            config={"task": "lunar_lander", "algo": "td3"},
        )

    # a first sweep: the throughput of another profile's runs of the same task and algorithm
    done("lunar_choice", "lunar_calm_q_switch", 0, "old machine", 5000.0, 20.0)
    assert expected_wall_times(lunar, str(data), cpu_model="new machine") == {name: pytest.approx(100_000 / 20.0) for name in lunar.names()}
    done("lunar_choice", "lunar_calm_q_switch", 1, "new machine", 2500.0, 40.0)
    assert expected_wall_times(lunar, str(data), cpu_model="new machine") == {name: pytest.approx(100_000 / 40.0) for name in lunar.names()}
    assert expected_wall_times(lunar, str(data), cpu_model="old machine") == {name: pytest.approx(100_000 / 20.0) for name in lunar.names()}
    # the profile's own runs: per experiment, and the rest from the profile's runs, both read on this machine first
    done(lunar.name, first, 5, "old machine", 3000.0, 33.0)
    assert expected_wall_times(lunar, str(data), cpu_model="new machine") == {name: 3000.0 for name in lunar.names()}
    done(lunar.name, first, 6, "new machine", 1200.0, 83.0)
    done(lunar.name, other, 5, "old machine", 2800.0, 36.0)
    expected = expected_wall_times(lunar, str(data), cpu_model="new machine")
    assert expected[first] == 1200.0 and expected[other] == 2800.0 and expected[lunar.names()[2]] == 1200.0
    expected = expected_wall_times(lunar, str(data), cpu_model="old machine")
    assert expected[first] == 3000.0 and expected[other] == 2800.0 and expected[lunar.names()[2]] == 2900.0
    done(lunar.name, other, 6, machine.cpu_model(), 600.0, 160.0)  # the default is this machine's model, as meta.json has it
    assert expected_wall_times(lunar, str(data))[other] == 600.0


def test_time_limit_reads_the_estimates_again_as_runs_land(tmp_path, monkeypatch):
    """A run that lands updates the estimates (here: from "instant" to a day), so the next run is deferred."""
    from shadowrl.experiments import sweep as sweep_module

    calls = []

    def estimates(prof, data_dir):
        calls.append(1)
        return {name: (1e-3 if len(calls) == 1 else 86_400.0) for name in prof.names()}

    monkeypatch.setattr(sweep_module, "expected_wall_times", estimates)
    result = sweep("smoke", TWO, workers=1, data_dir=str(tmp_path / "data"), seeds=[0], time_limit_s=3600)
    assert len(result.finished) == 1 and len(result.deferred) == 1 and len(calls) == 2


def test_time_limit_is_checked(capsys):
    for bad in (0, -5, "10", True):
        with pytest.raises(ValueError, match="time_limit_s"):
            sweep("smoke", TWO, workers=1, time_limit_s=bad)
    with pytest.raises(ValueError, match="time_limit_s: only the local backend"):
        sweep("smoke", TWO, workers=1, backend="ray", time_limit_s=60)
    for value in ("0", "soon", "inf"):
        with pytest.raises(SystemExit) as exc:
            cli_main(["sweep", "--profile", "smoke", "--time-limit", value])
        assert exc.value.code == 2 and "--time-limit" in capsys.readouterr().err


def test_changed_config_marks_run_stale(tmp_path):
    data = str(tmp_path / "data")
    sweep("smoke", TWO[:1], workers=1, data_dir=data)
    path = tmp_path / "smoke2.yaml"
    cfg = yaml.safe_load(open(profiles.load("smoke").path))
    cfg["defaults"]["learning_rate"] = 5e-4
    path.write_text(yaml.safe_dump(cfg))
    assert [s for _, s in plan(profiles.load(str(path)), TWO[:1], data)] == ["stale"]
    # Turning on save_model changes the config too: the run is stale (retrained), not "corrupt".
    cfg = yaml.safe_load(open(profiles.load("smoke").path))
    cfg.setdefault("overrides", {}).setdefault(TWO[0], {})["save_model"] = not profiles.load("smoke").config(TWO[0]).save_model
    path.write_text(yaml.safe_dump(cfg))
    assert [s for _, s in plan(profiles.load(str(path)), TWO[:1], data)] == ["stale"]


def test_failed_run_is_reported_and_others_finish(tmp_path, monkeypatch):
    data = str(tmp_path / "data")
    # A file where one run's experiment folder must go: that run fails inside its worker, when it writes.
    os.makedirs(os.path.join(data, "smoke"))
    with open(os.path.join(data, "smoke", "q_switch_sparse_eps002"), "w") as f:
        f.write("in the way")
    result = sweep("smoke", TWO, workers=2, data_dir=data)
    assert not result.ok and list(result.failed) == ["smoke/q_switch_sparse_eps002/seed_0"]
    assert "q_switch_sparse_eps002" in result.failed["smoke/q_switch_sparse_eps002/seed_0"]
    assert result.finished == ["smoke/agent_only_sparse_eps002/seed_0"]
    assert cli_main(["sweep", "--profile", "smoke", "--experiments", *TWO, "--data-dir", data, "--workers", "1"]) == 1


def test_a_task_option_a_profile_gets_wrong_is_an_error_at_load_naming_it(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        yaml.safe_dump(
            {
                "name": "smoke",
                "defaults": yaml.safe_load(open(profiles.load("smoke").path))["defaults"],
                "overrides": {"q_switch_sparse_eps002": {"task_options": {"obstacle_prob": 7}}},
            }
        )
    )
    with pytest.raises(ValueError, match=r"experiment 'q_switch_sparse_eps002'.*obstacle_prob must lie in \[0, 1\]"):
        profiles.load(str(bad))


def _wait_for(predicate, timeout):
    end = time.time() + timeout
    while time.time() < end:
        if predicate():
            return True
        time.sleep(0.2)
    return False


def test_kill_9_never_leaves_a_done_but_incomplete_run(tmp_path):
    """SIGKILL the whole sweep (workers too) mid-run; the cache stays consistent and resumes."""
    data = str(tmp_path / "data")
    prof = tmp_path / "slow.yaml"
    prof.write_text(
        yaml.safe_dump(
            {
                "name": "killtest",
                "defaults": {
                    "total_steps": 1500,
                    "eval_every": 500,
                    "test_episodes": 3,
                    "seeds": [0, 1],
                    "learning_starts": 50,
                    "batch_size": 16,
                    "net_arch": [16, 16],
                },
            }
        )
    )
    exps = ["agent_only_sparse_eps002"]
    cmd = [sys.executable, "-m", "shadowrl", "sweep", "--profile", str(prof), "--experiments", *exps, "--data-dir", data, "--workers", "1"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    first = os.path.join(data, "killtest", exps[0], "seed_0")
    try:
        assert _wait_for(lambda: os.path.isdir(first), 240), "first run never finished"
        # Kill while the second run is in its temporary directory.
        tmp_parent = os.path.dirname(first)
        _wait_for(lambda: any(d.startswith(".seed_1.tmp-") for d in os.listdir(tmp_parent)), 60)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    # SIGKILL is delivered at once but a worker freeing torch's memory can take a moment to exit; the resumed
    # sweep rightly leaves a live process's directory alone, so wait until every killed worker is gone.
    tmp_pids = [int(d.rpartition("-")[2]) for d in os.listdir(os.path.dirname(first)) if ".tmp-" in d]
    assert _wait_for(lambda: not any(cache._alive(pid) for pid in tmp_pids), 60), "a killed worker never exited"
    config = profiles.load(str(prof)).config(exps[0])
    states = {seed: cache.status(data, cache.RunKey("killtest", exps[0], seed), config) for seed in (0, 1)}
    assert states[0] == "done" and states[1] in ("missing", "done")
    for seed, state in states.items():
        if state == "done":
            path = cache.run_dir(data, cache.RunKey("killtest", exps[0], seed))
            assert len(pd.read_csv(os.path.join(path, "eval.csv"))) > 0
    result = sweep(str(prof), exps, workers=1, data_dir=data)
    assert result.ok and "killtest/agent_only_sparse_eps002/seed_0" in result.skipped
    assert all(cache.status(data, cache.RunKey("killtest", exps[0], s), config) == "done" for s in (0, 1))
    assert not any(".tmp-" in d for d in os.listdir(os.path.dirname(first)))


@pytest.mark.ray
def test_ray_backend_smoke(tmp_path):
    pytest.importorskip("ray")
    data = str(tmp_path / "data")
    result = sweep("smoke", TWO, workers=2, backend="ray", data_dir=data)
    assert result.ok and sorted(result.finished) == sorted(f"smoke/{e}/seed_0" for e in TWO)


def test_cli_help_and_bad_flags(capsys):
    for args in (["--help"], ["sweep", "--help"], ["figures", "--help"], ["status", "--help"]):
        with pytest.raises(SystemExit) as exc:
            cli_main(args)
        assert exc.value.code == 0
    for args, word in (
        (["sweep", "--profile", "huge"], "unknown profile"),
        (["sweep", "--workers", "0"], "--workers"),
        (["sweep", "--experiments", "fig9"], "unknown experiment"),
        (["sweep", "--backend", "slurm"], "--backend"),
    ):
        with pytest.raises(SystemExit) as exc:
            cli_main(args)
        assert exc.value.code == 2 and word in capsys.readouterr().err


def test_cli_list_and_status(tmp_path, capsys):
    assert cli_main(["list"]) == 0
    assert "q_switch_sparse_eps002" in capsys.readouterr().out
    assert cli_main(["status", "--profile", "smoke", "--data-dir", str(tmp_path)]) == 0
    assert "missing" in capsys.readouterr().out
    # Long run names on an 80-column console (a pipe): each run's state is still printed.
    prof = profiles.load("ad_confirm")
    assert cli_main(["status", "--profile", "ad_confirm", "--data-dir", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.count("│ missing") == sum(len(prof.config(n).seeds) for n in prof.names())


def test_workers_die_with_a_killed_sweep(tmp_path):
    """SIGKILL only the sweep's main process: its workers must not train on as orphans."""
    data = str(tmp_path / "data")
    prof = tmp_path / "slow.yaml"
    prof.write_text(
        yaml.safe_dump(
            {
                "name": "orphan",
                "defaults": {
                    "total_steps": 5000,
                    "eval_every": 5000,
                    "test_episodes": 3,
                    "seeds": [0],
                    "learning_starts": 50,
                    "batch_size": 16,
                    "net_arch": [16, 16],
                },
            }
        )
    )
    cmd = [
        sys.executable,
        "-m",
        "shadowrl",
        "sweep",
        "--profile",
        str(prof),
        "--experiments",
        "agent_only_sparse_eps002",
        "--data-dir",
        data,
        "--workers",
        "1",
    ]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    parent = os.path.join(data, "orphan", "agent_only_sparse_eps002")
    assert _wait_for(lambda: os.path.isdir(parent) and any(d.startswith(".seed_0.tmp-") for d in os.listdir(parent)), 120)
    worker_pid = int([d for d in os.listdir(parent) if d.startswith(".seed_0.tmp-")][0].rsplit("-", 1)[1])
    children = _descendants(proc.pid)
    assert worker_pid in children, (worker_pid, children)
    proc.kill()
    proc.wait(timeout=30)
    assert _wait_for(lambda: not cache._alive(worker_pid), 30), "worker outlived the sweep"
    # every process the sweep started (workers, the resource tracker, any server) dies with it
    assert _wait_for(lambda: not [p for p in children if cache._alive(p)], 30), {p: _cmdline(p) for p in children if cache._alive(p)}


def _descendants(pid: int) -> set[int]:
    """Every live descendant of ``pid``, from /proc."""
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    parents[int(entry)] = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
    out, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in parents.items() if pp in frontier} - out
        out |= frontier
    return out


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline") as f:
            return f.read().replace("\0", " ")
    except OSError:
        return "?"


def test_shipped_runs_stay_done_under_the_current_code():
    """A changed default would mark shipped runs stale (and, with TRAIN=1, retrain them): every one must be done."""
    from shadowrl.experiments.plan import plan

    data = os.path.join(ROOT, "data")
    for name in ("reduced", "quick"):
        states = {}
        for run, state in plan(profiles.load(name), None, data):
            states.setdefault(state, []).append(str(run.key))
        assert set(states) == {"done"}, {k: v[:5] for k, v in states.items() if k != "done"}


def test_seeds_narrow_a_plan_and_unknown_seeds_are_an_error(tmp_path, capsys):
    prof = profiles.load("ad_screen")
    names = ["agent_decision_dense_eps02-td3", "agent_decision_sparse_eps002_lam2-clip"]
    keys = [str(run.key) for run, _ in plan(prof, names, str(tmp_path), seeds=[0])]
    assert keys == [f"ad_screen/{n}/seed_0" for n in names]
    assert len(plan(prof, names, str(tmp_path))) == 6
    with pytest.raises(ValueError, match=r"seeds: \[7\] not in profile 'ad_screen'"):
        plan(prof, names, str(tmp_path), seeds=[0, 7])
    with pytest.raises(SystemExit):
        cli_main(["sweep", "--profile", "ad_screen", "--seeds", "-1", "--data-dir", str(tmp_path)])
    assert "--seeds: must be an integer >= 0" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli_main(["sweep", "--profile", "ad_screen", "--seeds", "9", "--data-dir", str(tmp_path), "--experiments", names[0]])
    assert "seeds: [9] not in profile" in capsys.readouterr().err


def test_every_shipped_run_keeps_its_config_hash():
    """The presets moved into ExperimentConfig (issue 41) and the do-no-harm fields were added: every run shipped in
    data/ is still done under its profile, so no config hash changed."""
    import glob

    from shadowrl.experiments import cache, profiles
    from shadowrl.experiments.plan import plan

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    done = stale = 0
    for path in sorted(glob.glob(os.path.join(root, "shadowrl", "experiments", "profiles", "*.yaml"))):
        for run, state in plan(profiles.load(os.path.basename(path)[:-5]), None, os.path.join(root, "data")):
            if os.path.exists(os.path.join(cache.run_dir(os.path.join(root, "data"), run.key), cache.DONE)):
                done, stale = done + (state == "done"), stale + (state != "done")
    assert done >= 350 and stale == 0, (done, stale)


@pytest.mark.parametrize("preset", ["default", "paper"])
@pytest.mark.parametrize("switch, algo", [("q", "ddpg"), ("q", "td3"), ("agent", "ddpg"), ("agent", "td3")])
def test_the_runner_and_the_library_build_the_same_learner_for_each_preset(preset, switch, algo):
    """One source of defaults (issue 41): ExperimentConfig(preset=...) trains the learner the library's class builds with
    the same preset, switch setting for switch setting."""
    import gymnasium as gym

    from shadowrl import AgentDecisionDDPG, AgentDecisionTD3, ShadowDDPG, ShadowTD3, make_shadow_env
    from shadowrl.experiments.train import build_model, training_env
    from shadowrl.tasks import pendulum

    config = ExperimentConfig(name="p", task="pendulum", switch=switch, algo=algo, preset=preset, net_arch=(8,), total_steps=10)
    runner = build_model(config, 0, training_env(config))
    controller = pendulum.TASK.make_baseline(config.task_options)
    env = make_shadow_env(gym.make("Pendulum-v1"), controller, switch=switch)
    if switch == "q":
        library = {"ddpg": ShadowDDPG, "td3": ShadowTD3}[algo]("MlpPolicy", env, baseline=controller, preset=preset)
        assert runner.q_rule == library.q_rule and runner.warmup == library.warmup
        assert (runner.residual, runner.q_bc, runner.q_calibrated, runner.q_floor, runner.q_floor_error, runner.store_prefix) == (
            library.residual,
            library.q_bc,
            library.q_calibrated,
            library.q_floor,
            library.q_floor_error,
            library.store_prefix,
        )
    else:
        library = {"ddpg": AgentDecisionDDPG, "td3": AgentDecisionTD3}[algo]("MlpPolicy", env, preset=preset)
        assert (runner.decision_gradient, runner.warmup, runner.decision_init) == (library.decision_gradient, library.warmup, library.decision_init)
    assert runner.critic.n_critics == library.critic.n_critics and type(runner) is type(library)


def test_a_preset_that_does_not_apply_is_an_error_that_names_the_field():
    with pytest.raises(ValueError, match="ExperimentConfig.preset"):
        ExperimentConfig(name="x", switch="none", preset="default")
    with pytest.raises(ValueError, match="ExperimentConfig.preset"):
        ExperimentConfig(name="x", switch="q", preset="best")
    explicit = ExperimentConfig.from_dict({"name": "x", "switch": "q", "q_bootstrap": "switch", "q_reduction": "min", "n_critics": 2})
    from shadowrl.experiments.cache import config_hash

    assert config_hash(ExperimentConfig(name="x", switch="q", preset="default")) == config_hash(explicit)
    assert ExperimentConfig.from_dict({"name": "x", "switch": "q", "preset": "default", "q_margin": 3.0}).q.margin == 3.0  # set by hand wins


def test_a_value_set_by_hand_wins_over_the_preset_even_where_it_equals_the_default():
    """Issue 51's trap: ``preset="default"`` with ``q_bootstrap="actor"`` (the paper's value, also the field's default)
    set by hand stays ``"actor"``, in the runner (YAML's flat form and ``replace``) as in the library's class; the
    preset fills only what was not set, and a changed preset refills it."""
    from shadowrl import ShadowDDPG, make_shadow_env
    from shadowrl.tasks import pendulum

    by_hand = ExperimentConfig.from_dict({"name": "x", "switch": "q", "preset": "default", "q_bootstrap": "actor"})
    assert by_hand.q.bootstrap == "actor" and by_hand.q.reduction == "min"  # the rest is the preset's
    base = ExperimentConfig(name="x", switch="q", preset="default")
    assert base.q.bootstrap == "switch"
    assert base.replace(q_bootstrap="actor").q.bootstrap == "actor"
    assert base.replace(q_bootstrap="actor").replace(q_margin=1.0).q.bootstrap == "actor"  # explicitness survives replace
    paper = base.replace(preset="paper")
    assert (paper.q.bootstrap, paper.q.reduction) == ("actor", "q1")  # what the old preset filled, the new one refills
    assert ExperimentConfig.from_dict(by_hand.to_dict()).q == by_hand.q  # meta.json's round trip keeps every value
    import gymnasium as gym

    controller = pendulum.TASK.make_baseline(pendulum.TASK.options({}))
    env = make_shadow_env(gym.make("Pendulum-v1"), controller, switch="q")
    assert ShadowDDPG("MlpPolicy", env, baseline=controller, preset="default", q_bootstrap="actor").q_rule.bootstrap == "actor"


@pytest.mark.parametrize(
    "fields, named",
    [
        ({"q_bc": -1.0}, "q_bc"),
        ({"q_residual": 1.0, "switch": "agent"}, "q_residual"),
        ({"q_calibrated": 0.0}, "q_calibrated"),
        ({"q_floor": float("nan"), "switch": "q"}, "q_floor"),
        ({"q_floor": 0.0, "switch": "agent"}, "q_floor"),
        ({"q_floor_error": "episode", "switch": "q"}, "q_floor_error"),
        ({"q_floor": 0.0, "q_floor_error": "batch", "switch": "q"}, "q_floor_error"),
        ({"q_k": 2.0}, "q_k"),
        ({"q_margin": 1.0, "switch": "agent"}, "q_margin"),
        ({"q_reduction": "min", "switch": "none"}, "q_reduction"),
        ({"lam": 2.0, "switch": "q"}, "lam"),
        ({"eta": 0.7, "switch": "none"}, "eta"),
        ({"warmup": "learned", "switch": "agent"}, "warmup"),
    ],
)
def test_a_setting_that_does_not_apply_is_an_error_that_names_it(fields, named):
    with pytest.raises(ValueError, match=f"ExperimentConfig.{named}"):
        ExperimentConfig.from_dict({"name": "x", **fields})


def test_a_profile_is_parsed_once_per_process_until_its_file_changes(tmp_path):
    """Issue 51: one CLI call or ``make figures`` parses each profile once, however many studies read it."""
    from shadowrl.experiments import profiles

    assert profiles.load("smoke") is profiles.load("smoke")
    path = tmp_path / "mine.yaml"
    path.write_text("name: mine\ndefaults: {total_steps: 100}\n")
    first = profiles.load(str(path))
    assert profiles.load(str(path)) is first
    path.write_text("name: mine\ndefaults: {total_steps: 200}\n")
    assert profiles.load(str(path)).defaults["total_steps"] == 200


def test_an_experiment_named_without_its_variant_gets_an_error_that_names_the_variants():
    from shadowrl.experiments import profiles

    with pytest.raises(ValueError, match=r"its variants here: q_switch_plain_sparse_eps002-sb3_2_2"):
        profiles.load("paper_ddpg").split("q_switch_plain_sparse_eps002")
