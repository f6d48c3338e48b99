"""Which machine this is, in the words ``meta.json`` records, so that estimates can prefer runs made here."""

from __future__ import annotations

import platform


def cpu_model() -> str:
    """This machine's CPU model: ``/proc/cpuinfo``'s model name where there is one, else what ``platform`` knows."""
    try:
        with open("/proc/cpuinfo") as f:
            model = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), "")
    except OSError:
        model = ""
    return model or platform.processor() or platform.machine()
