"""What every study of the report shares: its progress and the command for what is missing, the k-of-n quorum,
and when a switch counts as frozen. One place, so that a study's document and its tests read the same rule."""

from __future__ import annotations

import math
from typing import Iterable, Optional

import pandas as pd

SEED_QUORUM = 0.8
"""A claim holds (or its opposite does) in at least this share of its seeds: 4 of 5 (``reproduction.Claim``)."""

FROZEN_EVALS = 3
"""A switch is frozen when its test-set agent share is exactly 0 (or exactly 1) at each of its last three evaluations."""


def quorum(n: int) -> int:
    """The number of seeds, of ``n``, a claim needs: :data:`SEED_QUORUM` of them, rounded up (4 of 5)."""
    return math.ceil(SEED_QUORUM * n)


def frozen_at(agent_share: pd.Series) -> Optional[float]:
    """0 or 1 where the last :data:`FROZEN_EVALS` evaluations' agent shares (in time order) are all that value, else ``None``."""
    tail = agent_share.iloc[-FROZEN_EVALS:]
    if len(tail) == FROZEN_EVALS:
        for value in (0.0, 1.0):
            if bool((tail == value).all()):
                return value
    return None


def sweep_command(profile: str, experiments: Iterable[str] = (), seeds: Iterable[int] = (), data_dir: Optional[str] = None) -> str:
    """The runner's command that makes a profile's missing runs (the report never trains)."""
    seeds, experiments = list(seeds), list(experiments)
    return (
        f"python -m shadowrl sweep --profile {profile}"
        + (f" --data-dir {data_dir}" if data_dir else "")
        + (f" --seeds {' '.join(map(str, seeds))}" if seeds else "")
        + (f" --experiments {' '.join(experiments)}" if experiments else "")
    )


def make_the_rest(profile: str, done: int, total: int, experiments: Iterable[str] = ()) -> str:
    """``""`` when every run is done, else "; make the rest with `COMMAND`" (a document's progress sentence ends on it)."""
    return "" if done == total else f"; make the rest with `{sweep_command(profile, experiments)}`"
