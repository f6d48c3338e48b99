"""Tasks: for each system, its env, its baseline, its options and its metrics (the middle layer).

The method (``shadowrl.shadow``, ``peers``, controllers, evaluation) knows no task; the runner picks one by
``ExperimentConfig.task`` and passes ``task_options`` through :meth:`Task.options`, which names any bad option.
"""

from __future__ import annotations

from shadowrl.tasks import cstr, lunar_lander, mountain_car, pendulum, reach_avoid
from shadowrl.tasks.base import Task

TASKS: dict[str, Task] = {task.name: task for task in (reach_avoid.TASK, pendulum.TASK, lunar_lander.TASK, mountain_car.TASK, cstr.TASK)}
DEFAULT_TASK = reach_avoid.TASK.name


def get(name: str) -> Task:
    """The registered task ``name``; an unknown one raises ``ValueError`` with the known names."""
    try:
        return TASKS[name]
    except (KeyError, TypeError):
        raise ValueError(f"ExperimentConfig.task must be one of {sorted(TASKS)}, got {name!r}") from None


__all__ = ["DEFAULT_TASK", "TASKS", "Task", "get"]
