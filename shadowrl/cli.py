"""Command line: ``python -m shadowrl {list,status,config,sweep,figures} --help``."""

from __future__ import annotations

import argparse
import os
import sys
from typing import Callable, Optional

from rich.console import Console
from rich.table import Table

from shadowrl.experiments import plan, profiles, registry, sweep


def _experiments(value: str) -> str:
    """An experiment name; ``EXPERIMENT-VARIANT`` names of a study profile are checked against the profile later."""
    exp = value.partition(profiles.VARIANT_SEP)[0]
    if exp not in registry.ALL_EXPERIMENTS:
        raise argparse.ArgumentTypeError(f"unknown experiment {value!r}; known: {', '.join(registry.ALL_EXPERIMENTS)}")
    return value


def _profile(value: str) -> profiles.Profile:
    """A profile name or YAML path, loaded here once (and passed on loaded), with the loader's error message."""
    try:
        return profiles.load(value)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse type: an integer >= ``minimum``, with an error that says so."""

    def parse(value: str) -> int:
        try:
            n = int(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}, got {value!r}") from None
        if n < minimum:
            raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}, got {n}")
        return n

    return parse


def _positive_minutes(value: str) -> float:
    try:
        minutes = float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of minutes > 0, got {value!r}") from None
    if not minutes > 0 or minutes == float("inf"):
        raise argparse.ArgumentTypeError(f"must be a number of minutes > 0, got {value!r}")
    return minutes


_positive_int = _int_at_least(1)
_seed = _int_at_least(0)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m shadowrl", description="Reinforcement learning in shadow mode: experiments and figures.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(p: argparse.ArgumentParser, profile_default: Optional[str] = "reduced") -> None:
        p.add_argument(
            "--profile",
            type=_profile,
            default=profile_default,
            help=f"budget profile: {', '.join(profiles.available())} or a YAML path (default: %(default)s)",
        )
        p.add_argument("--experiments", nargs="+", type=_experiments, metavar="NAME", help="experiments to include (default: all; see `list`)")
        p.add_argument("--data-dir", default="data", help="results cache directory (default: %(default)s)")

    def seeds(p: argparse.ArgumentParser) -> None:
        p.add_argument("--seeds", nargs="+", type=_seed, metavar="N", help="only these of the profile's seeds (default: all)")

    sub.add_parser("list", help="list named experiments and profiles", description="List named experiments and profiles.")

    p = sub.add_parser("status", help="show which runs of a profile are done", description="Show the cache status of every run.")
    common(p)
    p.add_argument("--all", action="store_true", help="one row per profile with runs in the data folder: done, missing, stale, corrupt")
    seeds(p)

    p = sub.add_parser("config", help="print an experiment's config at a profile", description="Print the resolved config.")
    p.add_argument("experiment", type=_experiments)
    p.add_argument("--profile", type=_profile, default="reduced", help="budget profile (default: %(default)s)")

    p = sub.add_parser(
        "sweep", help="train every missing run (resumable)", description="Train every missing run of a profile; finished runs are skipped."
    )
    common(p)
    seeds(p)
    p.add_argument(
        "--workers", type=_positive_int, default=os.cpu_count() or 1, help="parallel runs, one torch thread each (default: cores = %(default)s)"
    )
    p.add_argument("--backend", choices=sweep.BACKENDS, default="local", help="local processes or Ray tasks (default: %(default)s)")
    p.add_argument("--ray-address", default=None, help="Ray cluster address, e.g. 'auto'; default starts a local Ray")
    p.add_argument(
        "--time-limit",
        type=_positive_minutes,
        default=None,
        metavar="MINUTES",
        help="start only runs expected to finish within MINUTES of the sweep's start (from the profile's done runs, those made on this machine's CPU model where there are any); "
        "runs in flight always finish, the rest are left for the next sweep (local backend)",
    )
    p.add_argument(
        "--stop-after",
        type=_positive_minutes,
        default=None,
        metavar="MINUTES",
        help="MINUTES after the sweep's start, the runs in flight save their training state and stop, and no run starts; "
        "the same command resumes each where it stopped, with the same numbers (local backend)",
    )

    p = sub.add_parser(
        "figures",
        help="regenerate figures and tables with papermill",
        description="Execute every notebook with papermill and write figures/ and figures/tables/.",
    )
    common(p, profile_default=profiles.SHIPPED_PROFILE)
    p.add_argument("--notebooks", nargs="+", metavar="NAME", help="notebook files or name prefixes (default: all in notebooks/)")
    p.add_argument(
        "--train",
        action="store_true",
        help="train missing or stale runs first (default: never train; fail naming the runs and the command that makes them)",
    )
    p.add_argument("--workers", type=_positive_int, default=os.cpu_count() or 1, help="parallel runs if --train needs to train")
    p.add_argument("--build-dir", default="build/notebooks", help="where executed notebooks go (default: %(default)s)")
    p.add_argument(
        "--figures-dir",
        default=None,
        help=f"where figures and tables go (default: figures/ for the shipped profile {profiles.SHIPPED_PROFILE!r}, figures/PROFILE/ for any other)",
    )
    p.add_argument("--timeout", type=_positive_int, default=1800, help="per-cell execution timeout in seconds (default: %(default)s)")
    return parser


def main(argv: Optional[list[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return _run(args)
    except ValueError as exc:  # a bad name or value that only the profile can judge (e.g. EXPERIMENT-VARIANT)
        parser.exit(2, f"{parser.prog}: error: {exc}\n")


def _run(args: argparse.Namespace) -> int:
    console = Console()
    if args.command == "list":
        from shadowrl import tasks

        table = Table("task", "options (defaults)", "description", title="tasks")
        for task in tasks.TASKS.values():
            table.add_row(task.name, ", ".join(f"{k}={v}" for k, v in task.defaults.items()), task.description)
        console.print(table)
        table = Table(title="experiments")
        table.add_column("experiment", no_wrap=True)
        for col in ("task", "switch", "options", "extra"):
            table.add_column(col)
        for c in registry.ALL_EXPERIMENTS.values():
            extra = {
                "agent": f"lambda={c.agent.lam:g}" if c.agent else "",
                "q": f"{c.q.bootstrap} target, {c.q.reduction}, margin {c.q.margin:g}" if c.q else "",
                "none": f"peer: {c.peer.kind}" if c.peer else "",
            }[c.switch]
            defaults = c.task_spec.defaults
            changed = ", ".join(
                f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                for k, v in c.task_options.items()
                if v != defaults[k] or k in ("reward", "epsilon")
            )
            table.add_row(c.name, c.task, c.switch, changed, extra)
        console.print(table)
        table = Table("profile", "steps/run", "seeds", "total steps", "description", title="profiles")
        table.columns[0].no_wrap = True
        for name in profiles.available():
            prof = profiles.load(name)
            cfg = prof.configs()[0]
            table.add_row(name, f"{cfg.total_steps:,}", str(len(cfg.seeds)), f"{prof.total_steps():,}", prof.description)
        console.print(table)
        return 0
    if args.command == "config":
        import yaml

        console.print(yaml.safe_dump(profiles.load(args.profile).config(args.experiment).to_dict(), sort_keys=False))
        return 0
    if args.command == "status" and args.all:
        table = Table("profile", "runs", "done", "missing", "stale", "corrupt", "state", title=f"every profile with runs in {args.data_dir}")
        stale_anywhere = 0
        for name in profiles.available():
            prof = profiles.load(name)
            states = [state for _, state in plan.plan(prof, None, args.data_dir)]
            if not any(state != "missing" for state in states):
                continue
            n = {k: states.count(k) for k in ("done", "missing", "stale", "corrupt")}
            stale_anywhere += n["stale"] + n["corrupt"]
            table.add_row(
                name,
                str(len(states)),
                *(str(n[k]) for k in ("done", "missing", "stale", "corrupt")),
                "complete" if n["done"] == len(states) else f"closed: {prof.closed}" if prof.closed else "in progress",
            )
        console.print(table)
        console.print("nothing stale or corrupt" if not stale_anywhere else f"[red]{stale_anywhere} stale or corrupt run(s)[/red]")
        return 1 if stale_anywhere else 0
    if args.command == "status":
        prof = profiles.load(args.profile)
        expected = plan.expected_wall_times(prof, args.data_dir)
        table = Table(title=f"profile {prof.name} in {args.data_dir}")
        # The run's name folds where the console is narrow (a log, a pipe: 80 columns); its state never drops out.
        table.add_column("run", overflow="fold")
        table.add_column("status", no_wrap=True, min_width=7)
        table.add_column("expected min", no_wrap=True, justify="right")
        counts: dict[str, int] = {}
        todo_s = 0.0
        for run, state in plan.plan(prof, args.experiments, args.data_dir, args.seeds):
            est = expected.get(run.key.experiment) if state != "done" else None
            table.add_row(str(run.key), state, "" if est is None else f"{est / 60:.0f}")
            todo_s += est or 0.0
            counts[state] = counts.get(state, 0) + 1
        console.print(table)
        console.print(", ".join(f"{k}: {v}" for k, v in sorted(counts.items())))
        if todo_s:
            console.print(
                f"expected for the runs left: {todo_s / 3600:.1f} core-hours (mean wall time of the profile's done runs; "
                "an experiment without one counts the profile's mean; a profile with none, its steps at the mean steps/s of "
                "every finished run in the data folder)"
            )
        return 0
    if args.command == "sweep":
        result = sweep.sweep(
            args.profile,
            args.experiments,
            args.workers,
            args.backend,
            args.data_dir,
            args.ray_address,
            seeds=args.seeds,
            time_limit_s=None if args.time_limit is None else 60 * args.time_limit,
            stop_after_s=None if args.stop_after is None else 60 * args.stop_after,
        )
        return 0 if result.ok else 1
    if args.command == "figures":
        from shadowrl.notebooks import regenerate

        return regenerate(
            profile=args.profile,
            notebooks=args.notebooks,
            data_dir=args.data_dir,
            build_dir=args.build_dir,
            figures_dir=args.figures_dir,
            train_missing=args.train,
            workers=args.workers,
            timeout=args.timeout,
        )
    return 2  # pragma: no cover


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
