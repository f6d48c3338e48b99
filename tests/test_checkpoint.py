"""A run stopped between rollouts and resumed from its checkpoint ends with the files of a run that ran through."""

from __future__ import annotations

import itertools
import json
import os

import pytest
from stable_baselines3.common.callbacks import BaseCallback
from test_training_logs import tiny as training_logs_tiny

from shadowrl.experiments import checkpoint
from shadowrl.experiments.cache import DONE, RunKey, run_dir
from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.execute import execute
from shadowrl.experiments.train import train_run

FILES = ("eval.csv", "train.csv")


def tiny(switch: str, **kw) -> ExperimentConfig:
    """test_training_logs' 400-step run, evaluated every 100 steps: a pause falls between evaluations and mid-episode."""
    return ExperimentConfig.from_dict({**training_logs_tiny(switch, **kw).to_dict(), "eval_every": 100, "test_episodes": 2})


EPISODES = {"train_freq": 1, "train_freq_unit": "episode", "gradient_steps": -1}
"""SB3 2.2's update schedule (one rollout per episode, then as many gradient steps as steps), as the paper's-budget runs train."""

CASES = [  # (switch, options, the rollout it pauses at: a step past the warm-up, or the start of the third episode; rollouts between saves)
    ("agent", {"lam": 1.0}, 130, 50),
    ("q", {"q_bootstrap": "switch"}, 130, 50),
    ("q", {"q_bootstrap": "switch", **EPISODES}, 3, 2),
]


@pytest.fixture
def steps_clock(monkeypatch):
    """The checkpointer's clock moves one second per rollout, so saves and stops fall at fixed rollouts, not at the
    machine's speed."""
    ticks = itertools.count()
    monkeypatch.setattr(checkpoint.Checkpointer, "clock", staticmethod(lambda: float(next(ticks))))


def _same_files(a, b) -> None:
    for name in FILES:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


@pytest.mark.parametrize("switch, extra, pause, every", CASES)
def test_a_paused_run_resumes_to_the_files_of_one_that_ran_through(tmp_path, steps_clock, switch, extra, pause, every):
    config = tiny(switch, **extra)
    through = train_run(config, seed=3, out_dir=str(tmp_path / "through"))
    saves = tmp_path / "checkpoint"
    with pytest.raises(checkpoint.RunPaused, match="the same command resumes it"):
        train_run(config, seed=3, out_dir=str(tmp_path / "part1"), checkpoint_dir=str(saves), stop_at=float(pause), checkpoint_every_s=every)
    info = json.loads((saves / checkpoint.INFO_FILE).read_text())
    assert 0 < info["steps"] < config.total_steps
    # the second part saves again on its way: saving changes nothing either
    meta = train_run(config, seed=3, out_dir=str(tmp_path / "part2"), checkpoint_dir=str(saves), checkpoint_every_s=every)
    _same_files(tmp_path / "through", tmp_path / "part2")
    assert meta["steps"] == through["steps"] >= config.total_steps  # an update schedule by episode ends its last episode
    assert [(s["from_step"], s.get("to_step")) for s in meta["segments"]] == [(0, info["steps"]), (info["steps"], None)]


class _Kill(BaseCallback):
    """Stands for ``kill -9`` at a given step: the run stops with rows written after its last checkpoint."""

    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        if self.num_timesteps == self.at:
            raise KeyboardInterrupt
        return True


def test_a_killed_run_resumes_from_its_last_checkpoint(tmp_path, steps_clock):
    config = tiny("agent", lam=1.0)
    train_run(config, seed=5, out_dir=str(tmp_path / "through"))
    saves = tmp_path / "checkpoint"
    with pytest.raises(KeyboardInterrupt):
        train_run(config, seed=5, out_dir=str(tmp_path / "killed"), callback=_Kill(330), checkpoint_dir=str(saves), checkpoint_every_s=40.0)
    saved_at = json.loads((saves / checkpoint.INFO_FILE).read_text())["steps"]
    assert 0 < saved_at < 330, "the kill falls after a checkpoint, with rows written since"
    assert len(os.listdir(saves)) == 2 + len(FILES), "one checkpoint kept: its state, its record and each CSV as far as it was"
    train_run(config, seed=5, out_dir=str(tmp_path / "resumed"), checkpoint_dir=str(saves))
    _same_files(tmp_path / "through", tmp_path / "resumed")


def test_a_checkpoint_of_another_config_is_not_resumed(tmp_path, steps_clock):
    saves = tmp_path / "checkpoint"
    with pytest.raises(checkpoint.RunPaused):
        train_run(tiny("q", q_bootstrap="switch", q_margin=1.0), seed=2, out_dir=str(tmp_path / "other"), checkpoint_dir=str(saves), stop_at=20.0)
    config = tiny("q", q_bootstrap="switch")
    assert not checkpoint.matches(str(saves), checkpoint.fingerprint(config))
    meta = train_run(config, seed=2, out_dir=str(tmp_path / "fresh"), checkpoint_dir=str(saves))
    assert "segments" not in meta, "it trained from step 0"
    train_run(config, seed=2, out_dir=str(tmp_path / "through"))
    _same_files(tmp_path / "through", tmp_path / "fresh")


def test_execute_pauses_without_landing_and_lands_on_resume(tmp_path, steps_clock):
    data, key, config = str(tmp_path / "data"), RunKey("p", "t_q", 1), tiny("q", q_bootstrap="switch")
    paused = execute(data, key, config, stop_at=130.0)
    final = run_dir(data, key)
    assert "paused" in paused and not os.path.exists(final), "a paused run has no folder under its name"
    assert checkpoint.read_info(final)["steps"] > 0
    assert not [d for d in os.listdir(os.path.dirname(final)) if ".tmp-" in d], "its temporary folder is gone"
    meta = execute(data, key, config)
    assert os.path.exists(os.path.join(final, DONE)) and not os.path.exists(checkpoint.resume_dir(final))
    assert meta["started_utc"] == meta["segments"][0]["started_utc"] and len(meta["segments"]) == 2
    assert meta["wall_time_s"] == pytest.approx(sum(s["wall_time_s"] for s in meta["segments"]))


def test_stop_after_must_be_positive():
    from shadowrl.experiments.sweep import sweep

    with pytest.raises(ValueError, match="stop_after_s"):
        sweep("smoke", stop_after_s=0)


def test_the_code_hash_ignores_docstrings_and_the_report_but_not_code(tmp_path):
    import shutil

    import shadowrl

    package = tmp_path / "shadowrl"
    shutil.copytree(os.path.dirname(shadowrl.__file__), package, ignore=shutil.ignore_patterns("__pycache__"))
    before = checkpoint.code_hash(str(package))
    module = package / "shadow" / "q_switch.py"
    source = module.read_text()
    module.write_text(source.replace('"""', '"""A docstring edited. ', 1) + "\n# a comment\n")
    (package / "report" / "plots.py").write_text("x = 1\n")
    assert checkpoint.code_hash(str(package)) == before
    module.write_text(source + "\nCHANGED = 1\n")
    assert checkpoint.code_hash(str(package)) != before


@pytest.mark.parametrize("written, full", [(37, False), (50, True)])
def test_the_replay_buffer_is_saved_as_far_as_it_is_filled_and_rebuilt_bit_for_bit(written, full):
    """A paused checkpoint is committed (decision 0049), so it keeps only the rows written and the next observations
    that are not the next row's observation (an episode's end), and rebuilds SB3's arrays exactly, wrap-around included."""
    import gymnasium as gym
    import numpy as np
    from stable_baselines3.common.buffers import ReplayBuffer

    buffer = ReplayBuffer(50, gym.spaces.Box(-1, 1, (3,)), gym.spaces.Box(-1, 1, (2,)), device="cpu")
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(1, 3)).astype(np.float32)
    for step in range(written + (20 if full else 0)):
        end = step % 7 == 6
        nxt = rng.normal(size=(1, 3)).astype(np.float32)
        buffer.add(obs, nxt, rng.uniform(-1, 1, (1, 2)), np.array([1.0]), np.array([end]), [{}])
        obs = rng.normal(size=(1, 3)).astype(np.float32) if end else nxt
    assert buffer.full == full
    before = {k: v.copy() for k, v in vars(buffer).items() if isinstance(v, np.ndarray)}
    kept, record = checkpoint._compact(buffer)
    assert buffer.next_observations is None and len(buffer.observations) == (50 if full else written)
    assert 0 < len(record["next"][0]) < len(buffer.observations)  # episode ends (and the wrap) only
    checkpoint._expand(buffer, record)
    for name, array in before.items():
        assert getattr(buffer, name).dtype == array.dtype and getattr(buffer, name).tobytes() == array.tobytes(), name
    assert set(kept) == set(before)
