"""Parallel sweeps over (experiment, seed): local worker processes or Ray tasks, resumable.

Each run is one process with one torch thread (throughput scales with cores, not threads). Runs
that are done are skipped; missing, stale and corrupt ones are (re)trained, with a log line each.
A failed run is reported with its traceback and the others go on; the sweep then reports failure.
Runs start longest expected first, so the last ones in flight are short and no worker idles long.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from typing import Any, Callable, Optional

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
)
from stable_baselines3.common.callbacks import BaseCallback

from shadowrl.experiments import cache, checkpoint, profiles
from shadowrl.experiments.cache import RunKey
from shadowrl.experiments.config import ExperimentConfig
from shadowrl.experiments.execute import _git_commit, execute
from shadowrl.experiments.plan import Run, expected_wall_times, plan

BACKENDS = ("local", "ray")
REPORT_EVERY = 250
LOG_EVERY_S = 60.0


@dataclass
class SweepResult:
    finished: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    deferred: list[str] = field(default_factory=list)
    """Runs not started because they were expected to end past the time limit; the same command resumes them."""
    paused: list[str] = field(default_factory=list)
    """Runs stopped at the stop time after saving their training state; the same command resumes each from there."""
    steps: int = 0
    wall_time_s: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.failed


def longest_first(runs: list[Run], expected_s: dict[str, float]) -> list[Run]:
    """``runs`` by expected wall time (:func:`expected_wall_times`), longest first; ties, and every run when
    there is no estimate yet, keep the plan's order.

    Each worker takes the next run when its last one ends, so a long run started last keeps one worker busy
    while the others idle; longest first (LPT scheduling) leaves the short runs for the end. Each run's
    numbers depend only on its config and seed, so the order changes when runs land, never what they give."""
    return sorted(runs, key=lambda run: -expected_s.get(run.key.experiment, 0.0))


class _Reporter(BaseCallback):
    """Sends ``(run, steps done)`` to the sweep's progress display every ``REPORT_EVERY`` steps."""

    def __init__(self, run: str, put: Callable[[tuple[str, int]], None]) -> None:
        super().__init__()
        self.run, self.put = run, put

    def _on_step(self) -> bool:
        if self.num_timesteps % REPORT_EVERY == 0:
            try:
                self.put((self.run, self.num_timesteps))
            except Exception:  # progress is best effort; never fail a run for it
                pass
        return True


def _execute(
    data_dir: str,
    key: RunKey,
    config_dict: dict[str, Any],
    put: Optional[Callable[[Any], None]],
    commit: Optional[str],
    stop_at: Optional[float] = None,
) -> dict[str, Any]:
    import torch

    torch.set_num_threads(1)
    config = ExperimentConfig.from_dict(config_dict)
    reporter = _Reporter(str(key), put) if put is not None else None
    return execute(data_dir, key, config, progress=reporter, commit=commit, stop_at=stop_at)


_PROGRESS: Any = None
"""The progress queue of a local worker process, set by :func:`_worker_init`."""


def _worker_init(queue: Any = None) -> None:
    """Worker processes die with the sweep: on Linux ask the kernel to SIGKILL us when the parent dies.

    Without this, killing the sweep (``kill PID``, ``kill -9``) leaves workers training on as orphans.
    The progress queue comes in here, at process start, so the sweep needs no ``multiprocessing.Manager``
    (a server process of its own that outlived a killed sweep, and kept its resource tracker alive).
    """
    import ctypes
    import signal
    import sys

    global _PROGRESS
    _PROGRESS = queue
    if queue is not None:
        queue.cancel_join_thread()  # progress is best effort: never block a worker's exit on unread reports
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
        except OSError:  # pragma: no cover - no libc: fall back to the default behaviour
            pass


def _worker(
    data_dir: str, key: RunKey, config_dict: dict[str, Any], queue: Any, commit: Optional[str], stop_at: Optional[float] = None
) -> dict[str, Any]:
    """One run in a worker process (local) or Ray task; ``queue`` (or the worker's own) receives progress reports."""
    queue = queue if queue is not None else _PROGRESS
    return _execute(data_dir, key, config_dict, queue.put_nowait if queue is not None else None, commit, stop_at)


class _Display:
    """One rich live display: overall bar with counts, steps/s and ETA, plus one bar per running run."""

    def __init__(self, console: Console, runs: list[Run]) -> None:
        self.console = console
        self.total_steps = sum(r.config.total_steps for r in runs)
        self.steps_of = {str(r.key): r.config.total_steps for r in runs}
        self.progress = Progress(
            TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), console=console, transient=False
        )
        self.overall = self.progress.add_task("sweep", total=self.total_steps)
        self.tasks: dict[str, Any] = {}
        self.done_steps: dict[str, int] = {}
        self.finished_runs: set[str] = set()
        self.start = time.time()
        self._last_log = self.start
        self.counts = {"done": 0, "running": 0, "failed": 0, "deferred": 0, "paused": 0, "left": len(runs)}

    def __enter__(self) -> "_Display":
        self.progress.__enter__()
        self._refresh()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.progress.__exit__(*exc)

    def started(self, run: str) -> None:
        self.counts["running"] += 1
        self.counts["left"] -= 1
        self.tasks[run] = self.progress.add_task(f"  {run}", total=self.steps_of[run])
        self._refresh()

    def update(self, run: str, steps: int) -> None:
        if run not in self.tasks and run not in self.finished_runs:
            self.started(run)  # Ray: a run counts as running from its first report
        if run in self.tasks:
            self.progress.update(self.tasks[run], completed=steps)
            self.done_steps[run] = steps
            self._refresh()

    def finished(self, run: str, ok: Optional[bool]) -> None:
        """``ok`` None: deferred by the time limit, never started, or paused at the stop time (its steps leave the total)."""
        self.finished_runs.add(run)
        if run in self.tasks:
            self.counts["running"] -= 1
        else:
            self.counts["left"] -= 1
        if ok is None:
            self.counts["paused" if run in self.tasks else "deferred"] += 1
            self.total_steps -= self.steps_of[run]
            self.done_steps.pop(run, None)
            if run in self.tasks:
                self.progress.remove_task(self.tasks.pop(run))
            self.progress.update(self.overall, total=self.total_steps)
            self._refresh()
            return
        self.counts["done" if ok else "failed"] += 1
        self.done_steps[run] = self.steps_of[run] if ok else self.done_steps.get(run, 0)
        if run in self.tasks:
            self.progress.remove_task(self.tasks.pop(run))
        self._refresh()

    def _refresh(self) -> None:
        steps = sum(self.done_steps.values())
        elapsed = max(time.time() - self.start, 1e-9)
        rate = steps / elapsed
        eta = (self.total_steps - steps) / rate if rate > 0 else float("nan")
        eta_txt = time.strftime("%H:%M:%S", time.gmtime(eta)) if eta == eta else "--:--:--"
        c = self.counts
        deferred = f" · deferred {c['deferred']}" if c["deferred"] else ""
        deferred += f" · paused {c['paused']}" if c["paused"] else ""
        text = f"done {c['done']} · running {c['running']} · failed {c['failed']}{deferred} · left {c['left']} · {rate:,.0f} steps/s · ETA {eta_txt}"
        self.progress.update(self.overall, completed=steps, description=text)
        # Not a terminal (a log file, CI, a cluster job): no live bars, so a status line every minute.
        if not self.console.is_terminal and time.time() - self._last_log >= LOG_EVERY_S:
            self._last_log = time.time()
            self.console.log(text)


def sweep(
    profile: str,
    experiments: Optional[list[str]] = None,
    workers: Optional[int] = None,
    backend: str = "local",
    data_dir: str = "data",
    ray_address: Optional[str] = None,
    console: Optional[Console] = None,
    seeds: Optional[list[int]] = None,
    time_limit_s: Optional[float] = None,
    stop_after_s: Optional[float] = None,
) -> SweepResult:
    """Train every missing run of ``experiments`` (default: all) and ``seeds`` (default: the profile's) at ``profile``.

    ``stop_after_s``: this many seconds after the sweep's start, the runs in flight save their training state and stop,
    and no run starts; the same command resumes each where it stopped (:mod:`shadowrl.experiments.checkpoint`), so a
    run longer than a session is made over several. Every run saves its state every few minutes anyway, so a killed
    sweep loses at most that much of each run.

    ``time_limit_s``: start a run only if it is expected to end within this many seconds of the sweep's start
    (:func:`expected_wall_times`; a run with no estimate, which only happens when ``data_dir`` has no finished
    run at all, starts). Runs in flight always finish, so a session
    that must end by a given time loses no half-trained run; the runs left over are ``result.deferred``.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if time_limit_s is not None:
        if isinstance(time_limit_s, bool) or not isinstance(time_limit_s, (int, float)) or not time_limit_s > 0:
            raise ValueError(f"time_limit_s must be a number of seconds > 0, got {time_limit_s!r}")
        if backend != "local":
            raise ValueError("time_limit_s: only the local backend starts runs one by one (Ray gets every run at once)")
    if stop_after_s is not None:
        if isinstance(stop_after_s, bool) or not isinstance(stop_after_s, (int, float)) or not stop_after_s > 0:
            raise ValueError(f"stop_after_s must be a number of seconds > 0, got {stop_after_s!r}")
        if backend != "local":
            raise ValueError("stop_after_s: only the local backend stops its runs (Ray gets every run at once)")
    workers = (os.cpu_count() or 1) if workers is None else workers
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    console = console or Console(stderr=True)
    prof = profiles.load(profile)
    for tmp in cache.clean_temporaries(data_dir):
        console.log(f"removed temporary directory of a killed run: {tmp}")
    result = SweepResult()
    todo: list[Run] = []
    for run, state in plan(prof, experiments, data_dir, seeds):
        if state == "done":
            result.skipped.append(str(run.key))
            console.log(f"skip {run.key} (done)")
        else:
            console.log(f"run  {run.key} ({state}{_resume_note(run, data_dir)})")
            todo.append(run)
    expected = expected_wall_times(prof, data_dir) if todo else {}
    todo = longest_first(todo, expected)
    start = time.time()
    if todo:
        if backend == "local":
            deadline = None if time_limit_s is None else start + time_limit_s
            stop_at = None if stop_after_s is None else start + stop_after_s
            _run_local(
                todo, workers, data_dir, console, result, expected, deadline, refresh=lambda: expected_wall_times(prof, data_dir), stop_at=stop_at
            )
        else:
            _run_ray(todo, workers, data_dir, ray_address, console, result)
    result.wall_time_s = time.time() - start
    console.log(
        f"sweep {prof.name}: {len(result.finished)} trained, {len(result.skipped)} skipped, {len(result.failed)} failed "
        + (f", {len(result.deferred)} deferred past the time limit (rerun the same command to resume) " if result.deferred else "")
        + (f", {len(result.paused)} paused at the stop time (rerun the same command to resume them) " if result.paused else "")
        + f"in {result.wall_time_s:.0f} s"
    )
    for run, tb in result.failed.items():
        console.log(f"[red]FAILED {run}[/red]\n{tb}")
    return result


def _resume_note(run: Run, data_dir: str) -> str:
    """What a run's checkpoint, if it has one, will do: resume the run, or nothing (written under another config, code,
    CPU or packages: the run starts again)."""
    folder = checkpoint.resume_dir(cache.run_dir(data_dir, run.key))
    info = checkpoint.read_info(cache.run_dir(data_dir, run.key))
    if info is None:
        return ""
    if checkpoint.matches(folder, checkpoint.fingerprint(run.config)):
        return f"; resumes from its checkpoint at step {info['steps']:,}"
    return f"; its checkpoint at step {info['steps']:,} was written under another config, code, CPU or packages: it starts again"


def _record(result: SweepResult, display: _Display, console: Console, run: Run, meta: Optional[dict], error: Optional[BaseException]) -> None:
    name = str(run.key)
    if error is None and meta is not None and "paused" in meta:
        result.paused.append(name)
        console.log(f"pause {name}: {meta['paused']}")
        display.finished(name, None)
        return
    if error is None:
        assert meta is not None
        result.finished.append(name)
        result.steps += int(meta["steps"])
        console.log(f"done {name}: {meta['steps_per_s']:.0f} steps/s, {meta['wall_time_s']:.0f} s")
    else:
        cause = getattr(error, "__cause__", None)
        tb = str(cause) if cause is not None and "Traceback" in str(cause) else "".join(traceback.format_exception(error))
        result.failed[name] = tb
        console.log(f"[red]fail {name}: {type(error).__name__}: {error}[/red]")
    display.finished(name, error is None)


def _run_local(
    todo: list[Run],
    workers: int,
    data_dir: str,
    console: Console,
    result: SweepResult,
    expected_s: dict[str, float],
    deadline: Optional[float] = None,
    refresh: Optional[Callable[[], dict[str, float]]] = None,
    stop_at: Optional[float] = None,
) -> None:
    """Run ``todo`` in order on ``workers`` processes; with a ``deadline`` (epoch seconds), start only the runs
    that ``expected_s`` says end by it (a run with no estimate starts). ``refresh()`` gives the estimates again
    after each run that lands: the sweep's own runs are the best measure of this machine (an experiment with no
    done run at the start borrows the profile's mean, which may come from a faster machine). At ``stop_at`` the
    runs in flight pause (:func:`shadowrl.experiments.execute.execute`) and none starts."""

    def fits(run: Run) -> bool:
        if stop_at is not None and time.time() >= stop_at:
            return False
        expected = expected_s.get(run.key.experiment)
        return deadline is None or expected is None or time.time() + expected <= deadline

    commit = _git_commit()
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    with _Display(console, todo) as display:
        with ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=ctx, initializer=_worker_init, initargs=(queue,)) as pool:
            pending: dict[Future, Run] = {}
            queue_iter = iter(todo)

            def submit_next() -> None:
                for run in queue_iter:  # the first run that fits the time budget; a longer one left over may not
                    if not fits(run):
                        result.deferred.append(str(run.key))
                        if stop_at is not None and time.time() >= stop_at:
                            console.log(f"defer {run.key}: the stop time has passed")
                        else:
                            assert deadline is not None
                            left = max(0.0, deadline - time.time())
                            console.log(
                                f"defer {run.key}: expected {expected_s[run.key.experiment] / 60:.0f} min, {left / 60:.0f} min left of the time limit"
                            )
                        display.finished(str(run.key), None)
                        continue
                    pending[pool.submit(_worker, data_dir, run.key, run.config.to_dict(), None, commit, stop_at)] = run
                    expected = expected_s.get(run.key.experiment)
                    console.log(f"start {run.key}" + (f" (expected {expected / 60:.0f} min)" if expected is not None else ""))
                    display.started(str(run.key))
                    return

            for _ in range(min(workers, len(todo))):
                submit_next()
            while pending:
                done, _ = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                _drain(queue, display)
                for fut in done:
                    run = pending.pop(fut)
                    error = fut.exception()
                    _record(result, display, console, run, None if error else fut.result(), error)
                    if refresh is not None and deadline is not None and error is None:
                        expected_s.update(refresh())
                    submit_next()


def _drain(queue: Any, display: "_Display") -> None:
    """Show every progress report waiting in ``queue`` (a ``multiprocessing.Queue``: ``empty()`` may lag, so get until Empty)."""
    import queue as queue_module

    while True:
        try:
            display.update(*queue.get_nowait())
        except queue_module.Empty:
            return


def _run_ray(todo: list[Run], workers: int, data_dir: str, address: Optional[str], console: Console, result: SweepResult) -> None:
    try:
        import ray
        from ray.util.queue import Queue
    except ImportError:
        raise RuntimeError("the Ray backend needs the optional extra: pip install '.[ray]'") from None
    started_here = not ray.is_initialized()
    if started_here:
        kwargs: dict[str, Any] = {"address": address, "include_dashboard": False, "log_to_driver": False}
        if address is None:
            kwargs["num_cpus"] = workers
        ray.init(**kwargs)
    try:
        data_dir = os.path.abspath(data_dir)
        commit = _git_commit()
        queue = Queue()
        remote = ray.remote(num_cpus=1, max_retries=2)(_worker)
        with _Display(console, todo) as display:
            refs = {}
            for run in todo:
                refs[remote.remote(data_dir, run.key, run.config.to_dict(), queue, commit)] = run
            pending = list(refs)
            while pending:
                done, pending = ray.wait(pending, num_returns=1, timeout=0.5)
                while not queue.empty():
                    display.update(*queue.get_nowait())
                for ref in done:
                    run = refs[ref]
                    try:
                        meta, error = ray.get(ref), None
                    except Exception as exc:  # RayTaskError carries the remote traceback
                        meta, error = None, exc
                    _record(result, display, console, run, meta, error)
    finally:
        if started_here:
            ray.shutdown()
