"""Regenerate every figure and table: execute the notebooks with papermill's Python API.

Each notebook gets its parameters (profile, data and output folders, whether it may train) from
here, runs with the project's kernel in its own folder, and is written to a build folder; the
source notebooks are never overwritten. A failed notebook is kept for inspection, named with
its failing cell, and makes the whole job fail.
"""

from __future__ import annotations

import glob
import os
import time
from typing import Any, Optional, Sequence

from rich.console import Console

from shadowrl.experiments import profiles

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NOTEBOOK_DIR = os.path.join(ROOT, "notebooks")
KERNEL = "shadowrl"
PARAMETERS = ("profile", "data_dir", "figures_dir", "train_missing", "workers")


def validate_parameters(profile: Any, data_dir: Any, figures_dir: Any, train_missing: Any, workers: Any) -> None:
    """Check the common notebook parameters; a bad one raises ``ValueError`` naming it."""
    if not isinstance(profile, str):
        raise ValueError(f"notebook parameter 'profile' must be a profile name or YAML path, got {profile!r}")
    try:
        profiles.load(profile)
    except ValueError as exc:
        raise ValueError(f"notebook parameter 'profile': {exc}") from None
    for name, value in (("data_dir", data_dir), ("figures_dir", figures_dir)):
        if not (isinstance(value, str) and value):
            raise ValueError(f"notebook parameter {name!r} must be a non-empty path string, got {value!r}")
    if not isinstance(train_missing, bool):
        raise ValueError(f"notebook parameter 'train_missing' must be True or False, got {train_missing!r}")
    if not (isinstance(workers, int) and not isinstance(workers, bool) and workers >= 1):
        raise ValueError(f"notebook parameter 'workers' must be an integer >= 1, got {workers!r}")


def prepare(
    profile: Any, data_dir: Any, figures_dir: Any, train_missing: Any, workers: Any, experiments: Optional[Sequence[str]] = None
) -> profiles.Profile:
    """A notebook's first call: check its parameters, make sure the runs it needs are done, and return the
    profile, loaded once, for the notebook to pass on."""
    from shadowrl.report.analysis import check_results

    validate_parameters(profile, data_dir, figures_dir, train_missing, workers)
    _inline_figures()
    if experiments:
        if train_missing:  # the runner trains when asked; the report below only reads
            from shadowrl.experiments.sweep import sweep

            result = sweep(profile, list(experiments), workers=workers, data_dir=data_dir)
            if not result.ok:
                raise RuntimeError(f"training failed for: {', '.join(result.failed)}")
        check_results(profile, list(experiments), data_dir)
    return profiles.load(profile)


def _inline_figures() -> None:
    """In a Jupyter kernel, figures go inline, whatever ``MPLBACKEND`` says (CI and the test suite set ``Agg``,
    which would leave "<Figure size ...>" text where a figure belongs, in JupyterLab and in papermill's output)."""
    try:
        from IPython import get_ipython
    except ImportError:
        return
    shell = get_ipython()
    if shell is not None and getattr(shell, "kernel", None) is not None:
        shell.run_line_magic("matplotlib", "inline")


TUTORIAL = "00_tutorial.ipynb"
"""Trains live, so ``make figures`` leaves it out; ``make tutorial`` (``--notebooks 00``) runs it."""


def discover(selection: Optional[Sequence[str]] = None) -> list[str]:
    """Source notebooks in reading order, optionally filtered by file name or name prefix.

    Without a selection: every figure notebook, not the tutorial (it trains; the main job never does).
    """
    found = sorted(glob.glob(os.path.join(NOTEBOOK_DIR, "[0-9][0-9]_*.ipynb")))
    if not selection:
        return [p for p in found if os.path.basename(p) != TUTORIAL]
    chosen = []
    for sel in selection:
        matches = [p for p in found if os.path.basename(p) == sel or os.path.basename(p).startswith(sel) or os.path.abspath(sel) == p]
        if not matches:
            raise ValueError(f"--notebooks: no notebook matches {sel!r}; available: {', '.join(os.path.basename(p) for p in found)}")
        chosen.extend(m for m in matches if m not in chosen)
    return chosen


def kernel_name() -> str:
    """The project's kernel if it is registered (``make venv`` does), else this interpreter's python3."""
    from jupyter_client.kernelspec import find_kernel_specs

    return KERNEL if KERNEL in find_kernel_specs() else "python3"


def default_figures_dir(profile: str) -> str:
    """``figures/`` for the shipped profile; ``figures/PROFILE/`` for any other, so it never overwrites the shipped outputs."""
    name = profiles.load(profile).name
    return os.path.join("figures") if name == profiles.SHIPPED_PROFILE else os.path.join("figures", name)


def kernel_cwd(folder: str) -> dict[str, Any]:
    """papermill's keyword that starts the kernel in ``folder`` (nbclient's ``resources["metadata"]["path"]``).

    Not papermill's ``cwd=``: that one ``chdir``s the calling process, which the side-by-side threads share, so two
    notebooks run at once left the process in ``notebooks/`` and a later relative path (``data``) wrote below it."""
    return {"resources": {"metadata": {"path": folder}}}


def preflight(profile: str, data_dir: str) -> list[str]:
    """Every run the notebooks need that is not done, as ``"PROFILE/EXPERIMENT/seed_N (state)"``."""
    from shadowrl.experiments.plan import plan

    prof = profiles.load(profile)
    return [f"{run.key} ({state})" for run, state in plan(prof, None, data_dir) if state != "done"]


def regenerate(
    profile: "str | profiles.Profile" = "reduced",
    notebooks: Optional[Sequence[str]] = None,
    data_dir: str = "data",
    build_dir: str = "build/notebooks",
    figures_dir: Optional[str] = None,
    train_missing: bool = False,
    workers: int = 1,
    timeout: int = 1800,
    console: Optional[Console] = None,
) -> int:
    """Execute the notebooks; returns a process exit code (0 when all succeeded).

    Never trains unless ``train_missing``: without it, missing or stale runs stop the job before any notebook
    runs, with the runs named and the command that makes them. With it, the whole job first trains what is missing
    (a selection of ``notebooks`` trains inside them instead). Notebooks that only read run ``workers`` side by side.
    """
    import papermill as pm

    console = console or Console(stderr=True)
    profile = profiles.load(profile)  # loaded once; the notebooks get its name (or path) as their parameter
    paths = discover(notebooks)
    figures_dir = figures_dir or default_figures_dir(profile)
    if not train_missing and not notebooks:
        todo = preflight(profile, data_dir)
        if todo:
            shown = ", ".join(todo[:12]) + (f" and {len(todo) - 12} more" if len(todo) > 12 else "")
            console.log(
                f"[red]{len(todo)} run(s) of profile {profile.name!r} are not done: {shown}.[/red]\n"
                f"Nothing was trained. Make them with `make sweep PROFILE={profile.name}` "
                f"(python -m shadowrl sweep --profile {profile.reference} --data-dir {data_dir}), or train while regenerating "
                f"with `make figures PROFILE={profile.name} TRAIN=1`."
            )
            return 1
    if train_missing and not notebooks:
        # The whole job with TRAIN=1: what is missing trains once, up front, with `workers` processes; then every
        # notebook only reads, side by side (a notebook that trained would have to run alone).
        from shadowrl.experiments.sweep import sweep

        if not sweep(profile, workers=int(workers), data_dir=data_dir, console=console).ok:
            console.log(f"[red]training the missing runs of profile {profile.name!r} failed (see above); no notebook ran[/red]")
            return 1
        train_missing = False
    params = {
        "profile": profile.reference,
        "data_dir": os.path.abspath(data_dir),
        "figures_dir": os.path.abspath(figures_dir),
        "train_missing": bool(train_missing),
        "workers": int(workers),
    }
    validate_parameters(**params)
    out_dir = os.path.abspath(os.path.join(build_dir, profile.name))
    os.makedirs(out_dir, exist_ok=True)
    kernel = kernel_name()

    def execute(src: str) -> Optional[str]:
        """Run one notebook; its name when it failed, else None."""
        out = os.path.join(out_dir, os.path.basename(src))
        start = time.time()
        console.log(f"executing {os.path.relpath(src, ROOT)} (profile {params['profile']}, kernel {kernel})")
        try:
            pm.execute_notebook(
                src,
                out,
                parameters=params,
                log_output=False,
                report_mode=False,
                **kernel_cwd(os.path.dirname(src)),
                **papermill_options(timeout, kernel),
            )
        except pm.PapermillExecutionError as exc:
            console.log(
                f"[red]FAILED {os.path.basename(src)} in cell {exc.exec_count} ({exc.ename}: {exc.evalue}); executed notebook kept at {out}[/red]"
            )
            return os.path.basename(src)
        console.log(f"done {os.path.basename(src)} in {time.time() - start:.0f} s -> {os.path.relpath(out, os.getcwd())}")
        return None

    # Notebooks that only read run side by side, one kernel per worker: each writes its own figures and tables (where two
    # write the same table, they write the same bytes). Notebooks that may train run one at a time, so no run is made twice.
    side_by_side = min(int(workers), len(paths)) if not train_missing else 1
    if side_by_side > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(max_workers=side_by_side) as pool:
            failures = [name for name in pool.map(execute, paths) if name]
    else:
        failures = [name for name in map(execute, paths) if name]
    if failures:
        console.log(f"[red]{len(failures)} notebook(s) failed: {', '.join(failures)}[/red]")
        return 1
    from shadowrl.report import readme
    from shadowrl.report.document import report_path, writes_readme

    # every run of the job, a subset too: REPRODUCTION.md is written here only, from what the notebooks wrote
    readme.fill_reproduction(os.path.join(params["figures_dir"], "tables"), profile.name, report_path(profile.reference, params["figures_dir"]))
    if not notebooks and writes_readme(profile, params["figures_dir"]):
        readme.update(os.path.join(params["figures_dir"], "tables"), profile.name)
        readme.update_using(os.path.join(params["figures_dir"], "tables"))
        from shadowrl.report import decisions

        decisions.write_index(os.path.dirname(readme.USING))
        console.log("README.md and docs/using.md: generated numbers rewritten from figures/tables/; docs/decisions.md from the records")
        ship_executed(out_dir, EXECUTED_DIR, {params["data_dir"]: "../data", params["figures_dir"]: "../figures"})
        console.log(f"executed copies with their outputs: {os.path.relpath(EXECUTED_DIR, os.getcwd())}")
    console.log(f"all {len(paths)} notebooks done; figures in {params['figures_dir']}")
    return 0


EXECUTED_DIR = os.path.join(NOTEBOOK_DIR, "executed")
"""Where ``make figures`` ships the executed figure notebooks, outputs and all, so a reader on a code host sees them."""
VOLATILE_METADATA = ("papermill", "execution")
"""Per-run metadata papermill and nbclient write (timestamps, durations): dropped, so a second run writes the same bytes."""


def scrubbed(path: str, paths: dict[str, str]) -> Any:
    """An executed notebook as shipped: no per-run metadata, and every absolute path in ``paths`` (data and figures
    folders) written as the relative path a reader's checkout has. papermill's injected-parameters cell goes when it
    only restates the parameters cell's defaults with absolute paths."""
    import nbformat

    nb = nbformat.read(path, as_version=4)
    for key in VOLATILE_METADATA:
        nb.metadata.pop(key, None)
    cells = []
    for cell in nb.cells:
        for key in VOLATILE_METADATA:
            cell.metadata.pop(key, None)
        cells.append(cell)
    nb.cells = cells
    text = nbformat.writes(nb)
    for absolute, relative in sorted(paths.items(), key=lambda kv: -len(kv[0])):
        text = text.replace(absolute, relative)
    nb = nbformat.reads(text, as_version=4)
    defaults = next((c.source for c in nb.cells if "parameters" in c.metadata.get("tags", [])), "")
    injected = [c for c in nb.cells if "injected-parameters" in c.metadata.get("tags", [])]
    if injected and all(line in defaults.splitlines() for line in injected[0].source.splitlines() if line and not line.startswith("#")):
        nb.cells = [c for c in nb.cells if c is not injected[0]]
    return nb


def ship_executed(build_dir: str, dest: str, paths: dict[str, str]) -> list[str]:
    """Write each executed notebook of ``build_dir`` to ``dest``, :func:`scrubbed`; returns the written paths."""
    import nbformat

    os.makedirs(dest, exist_ok=True)
    written = []
    for src in sorted(glob.glob(os.path.join(build_dir, "[0-9][0-9]_*.ipynb"))):
        out = os.path.join(dest, os.path.basename(src))
        text = nbformat.writes(scrubbed(src, paths))
        with open(out + ".part", "w") as f:
            f.write(text if text.endswith("\n") else text + "\n")
        os.replace(out + ".part", out)
        written.append(out)
    return written


IOPUB_TIMEOUT_S = 60
"""How long a finished cell may take to deliver its output. papermill raises after nbclient's default of 4 s
(nteract/papermill#426), which a figure cell can exceed on a machine busy with a sweep: measured here, the
tutorial's deploy cell failed that way under ``nice -n 19`` beside two sweep workers."""


def papermill_options(execution_timeout: Optional[int], kernel: Optional[str] = None) -> dict[str, Any]:
    """How every notebook run of the package calls papermill (the regeneration, and the tests that run the tutorial): the
    package's kernel, a time limit per cell (None: none) so a stuck cell fails with its number instead of hanging, the
    output wait of :data:`IOPUB_TIMEOUT_S`, and an encrypted kernel connection where pyzmq offers one."""
    return {
        "kernel_name": kernel or kernel_name(),
        "execution_timeout": execution_timeout,
        "progress_bar": False,
        "iopub_timeout": IOPUB_TIMEOUT_S,
        "config": _kernel_config(),
    }


def _kernel_config() -> Any:
    """Encrypt the kernel's local connection where pyzmq can (CurveZMQ, offered by the kernelspec): ipykernel 7.3+
    otherwise prints a warning about unencrypted TCP for every notebook ``make figures`` runs."""
    import zmq
    from traitlets.config import Config

    return Config({"KernelManager": {"transport_encryption": "auto"}}) if zmq.has("curve") else Config()


def check_tutorial_parameters(
    switch: Any,
    train_steps: Any,
    net_arch: Any,
    q_margin: Any,
    eta: Any,
    lam: Any,
    prefix_high: Any,
    seed: Any,
    agent_critics: Any = 1,
    decision_gradient: Any = "plain",
    agent_algo: Any = "ddpg",
    train_log: Any = "train.csv",
) -> None:
    """The tutorial's parameters, each checked with an error that names it."""
    from shadowrl.experiments.settings import is_int as _int
    from shadowrl.experiments.settings import is_num as _num

    if switch not in TUTORIAL_SWITCHES:
        raise ValueError(f"tutorial parameter 'switch' must be one of {TUTORIAL_SWITCHES}, got {switch!r}")
    if not (_int(train_steps) and train_steps >= 1):
        raise ValueError(f"tutorial parameter 'train_steps' must be an integer >= 1, got {train_steps!r}")
    if not (isinstance(net_arch, (list, tuple)) and net_arch and all(_int(n) and n >= 1 for n in net_arch)):
        raise ValueError(f"tutorial parameter 'net_arch' must be a non-empty list of integers >= 1, got {net_arch!r}")
    if not (_num(q_margin) and q_margin >= 0):
        raise ValueError(f"tutorial parameter 'q_margin' must be a number >= 0, got {q_margin!r}")
    if not (_num(eta) and 0 <= eta <= 1):
        raise ValueError(f"tutorial parameter 'eta' must be a number in [0, 1], got {eta!r}")
    if not (_num(lam) and lam >= 0):
        raise ValueError(f"tutorial parameter 'lam' must be a number >= 0, got {lam!r}")
    if not (_int(prefix_high) and prefix_high >= 0):
        raise ValueError(f"tutorial parameter 'prefix_high' must be an integer >= 0 (0: no prefix), got {prefix_high!r}")
    if not (_int(seed) and seed >= 0):
        raise ValueError(f"tutorial parameter 'seed' must be an integer >= 0, got {seed!r}")
    if agent_critics not in (1, 2) or isinstance(agent_critics, bool):
        raise ValueError(f"tutorial parameter 'agent_critics' must be 1 (DDPG's single critic) or 2 (twin minimum), got {agent_critics!r}")
    from shadowrl.shadow.agent_switch import DECISION_GRADIENTS

    if decision_gradient not in DECISION_GRADIENTS:
        raise ValueError(f"tutorial parameter 'decision_gradient' must be one of {DECISION_GRADIENTS}, got {decision_gradient!r}")
    if agent_algo not in TUTORIAL_AGENT_ALGOS:
        raise ValueError(f"tutorial parameter 'agent_algo' must be one of {TUTORIAL_AGENT_ALGOS}, got {agent_algo!r}")
    if not (isinstance(train_log, str) and train_log.endswith(".csv")):
        raise ValueError(f"tutorial parameter 'train_log' must be a path ending in .csv, got {train_log!r}")


TUTORIAL_SWITCHES = ("q", "agent", "residual", "jsrl")
"""The tutorial's two switches, and two peers with no switch: residual RL (exercise 11) and jump-start RL (12)."""

TUTORIAL_AGENT_ALGOS = ("ddpg", "td3")
"""The SB3 algorithms the tutorial's agent switch can train (TD3: target smoothing and delayed actor updates)."""
