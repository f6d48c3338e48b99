"""What both switches share without either importing the other: the check of a named option, and the warm-up choices."""

from __future__ import annotations


def check_choice(name: str, value: str, allowed: tuple[str, ...]) -> str:
    """``value`` if it is one of ``allowed``, else a ``ValueError`` that names the option and what it may be."""
    if value not in allowed:
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
    return value


WARMUPS = ("switch", "baseline")
"""Who acts during SB3's random warm-up (``learning_starts``): ``switch``, the switch decides as on any step (an
untrained switch hands the system random actions); ``baseline``, π^b acts until learning starts."""
